//! Support geometry and graspable objects of a scene, as plain serde data that the
//! simulator (objects come to rest on it), the motion planner's safety constraints (signed
//! distances) and the web view (primitive shapes) all read. Coordinates: robot base frame,
//! metres, z up. Owns geometry queries only; must not know about the robot.

use serde::{Deserialize, Serialize};

/// A primitive solid. Boxes and cylinders are axis-aligned (cylinders vertical).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    /// Half-space below the plane through `point_m` with outward `normal`.
    Plane {
        point_m: [f64; 3],
        normal: [f64; 3],
    },
    Box {
        center_m: [f64; 3],
        half_extents_m: [f64; 3],
    },
    Sphere {
        center_m: [f64; 3],
        radius_m: f64,
    },
    /// Segment `a_m`–`b_m` swept by a sphere of `radius_m`.
    Capsule {
        a_m: [f64; 3],
        b_m: [f64; 3],
        radius_m: f64,
    },
    /// Vertical cylinder (a bowl's outer hull, a post).
    Cylinder {
        center_m: [f64; 3],
        radius_m: f64,
        half_height_m: f64,
    },
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

impl Shape {
    /// Signed distance from `p` to the surface (negative inside), m.
    pub fn signed_distance(&self, p: [f64; 3]) -> f64 {
        match *self {
            Shape::Plane { point_m, normal } => {
                let n = norm(normal);
                dot(sub(p, point_m), normal) / n
            }
            Shape::Box {
                center_m,
                half_extents_m,
            } => {
                let d = sub(p, center_m);
                let q = [
                    d[0].abs() - half_extents_m[0],
                    d[1].abs() - half_extents_m[1],
                    d[2].abs() - half_extents_m[2],
                ];
                let outside = norm([q[0].max(0.0), q[1].max(0.0), q[2].max(0.0)]);
                outside + q[0].max(q[1]).max(q[2]).min(0.0)
            }
            Shape::Sphere { center_m, radius_m } => norm(sub(p, center_m)) - radius_m,
            Shape::Capsule { a_m, b_m, radius_m } => {
                let ab = sub(b_m, a_m);
                let ap = sub(p, a_m);
                let len2 = dot(ab, ab);
                let t = if len2 > 0.0 {
                    (dot(ap, ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let closest = [a_m[0] + t * ab[0], a_m[1] + t * ab[1], a_m[2] + t * ab[2]];
                norm(sub(p, closest)) - radius_m
            }
            Shape::Cylinder {
                center_m,
                radius_m,
                half_height_m,
            } => {
                let d = sub(p, center_m);
                let radial = (d[0] * d[0] + d[1] * d[1]).sqrt() - radius_m;
                let axial = d[2].abs() - half_height_m;
                norm([radial.max(0.0), axial.max(0.0), 0.0]) + radial.max(axial).min(0.0)
            }
        }
    }

    /// Height of the upper surface above (x, y), if the shape covers that point (m).
    pub fn top_z_m(&self, x: f64, y: f64) -> Option<f64> {
        match *self {
            Shape::Plane { point_m, normal } => {
                if normal[2] <= 1e-9 {
                    return None;
                }
                Some(
                    point_m[2]
                        - (normal[0] * (x - point_m[0]) + normal[1] * (y - point_m[1])) / normal[2],
                )
            }
            Shape::Box {
                center_m,
                half_extents_m,
            } => ((x - center_m[0]).abs() <= half_extents_m[0]
                && (y - center_m[1]).abs() <= half_extents_m[1])
                .then_some(center_m[2] + half_extents_m[2]),
            Shape::Sphere { center_m, radius_m } => {
                let r2 =
                    radius_m * radius_m - (x - center_m[0]).powi(2) - (y - center_m[1]).powi(2);
                (r2 >= 0.0).then(|| center_m[2] + r2.sqrt())
            }
            Shape::Capsule { a_m, b_m, radius_m } => {
                // Highest point of the swept sphere above (x, y), sampled along the segment.
                const N: usize = 64;
                let mut best: Option<f64> = None;
                for k in 0..=N {
                    let t = k as f64 / N as f64;
                    let c = [
                        a_m[0] + t * (b_m[0] - a_m[0]),
                        a_m[1] + t * (b_m[1] - a_m[1]),
                        a_m[2] + t * (b_m[2] - a_m[2]),
                    ];
                    let r2 = radius_m * radius_m - (x - c[0]).powi(2) - (y - c[1]).powi(2);
                    if r2 >= 0.0 {
                        let z = c[2] + r2.sqrt();
                        best = Some(best.map_or(z, |b: f64| b.max(z)));
                    }
                }
                best
            }
            Shape::Cylinder {
                center_m,
                radius_m,
                half_height_m,
            } => ((x - center_m[0]).powi(2) + (y - center_m[1]).powi(2) <= radius_m * radius_m)
                .then_some(center_m[2] + half_height_m),
        }
    }
}

/// What a solid is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolidRole {
    /// A surface objects rest on and the tool works on (board, table).
    Support,
    /// Something to keep clear of (mannequin body parts, bowl).
    Obstacle,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solid {
    pub name: String,
    pub role: SolidRole,
    pub shape: Shape,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectKind {
    Eraser,
    Towel,
}

/// A graspable object: an axis-aligned box resting at `position_m` (its centre).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    pub name: String,
    pub kind: ObjectKind,
    pub mass_kg: f64,
    pub half_extents_m: [f64; 3],
    pub position_m: [f64; 3],
}

impl ObjectSpec {
    /// Radius of the object's contact pad while it is held (m): a sphere at the object's
    /// centre, its half height, so that it lies inside the box (the eraser's felt, the
    /// folded towel). The contact model's tool sphere and the landing rule of a released
    /// object ([`crate::gripper`]) both use this one radius.
    pub fn pad_radius_m(&self) -> f64 {
        self.half_extents_m[2]
    }
}

/// A scene: support/obstacle solids, graspable objects and a floor below everything.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub name: String,
    pub solids: Vec<Solid>,
    pub objects: Vec<ObjectSpec>,
    /// Where objects land if nothing else is below them (m).
    pub floor_z_m: f64,
}

/// Error in scene data: what and where.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("scene `{scene}`: {item}: {problem}")]
pub struct SceneError {
    pub scene: String,
    pub item: String,
    pub problem: String,
}

impl Scene {
    /// Highest support top at (x, y) not above `z_max_m`, or the floor (m).
    pub fn support_below_m(&self, x: f64, y: f64, z_max_m: f64) -> f64 {
        self.solids
            .iter()
            .filter_map(|s| s.shape.top_z_m(x, y))
            .filter(|&z| z <= z_max_m)
            .fold(self.floor_z_m, f64::max)
    }

    /// Lowest height z ≥ `c_m[2]` at which a sphere of radius `r_m` centred at
    /// (`c_m[0]`, `c_m[1]`, z) penetrates no solid (m): `c_m[2]` itself when it is already free.
    /// Each solid is convex, so the heights at which it holds the sphere form one interval of
    /// the vertical line: a solid the sphere is in is left by rising to that interval's top
    /// (found by doubling then bisection to 1e-9 m); the passes repeat until no solid holds
    /// it, as rising out of one may enter another above. A sphere within 1e-9 m of free
    /// counts as free (a pad resting on its support touches it). Allocation-free.
    pub fn lift_clear_m(&self, c_m: [f64; 3], r_m: f64) -> f64 {
        const TOUCH_M: f64 = 1e-9;
        let clear =
            |z: f64, s: &Solid| s.shape.signed_distance([c_m[0], c_m[1], z]) >= r_m - TOUCH_M;
        let mut z = c_m[2];
        for _ in 0..=self.solids.len() {
            let Some(s) = self.solids.iter().find(|s| !clear(z, s)) else {
                return z;
            };
            let (mut lo, mut step) = (z, r_m.max(1e-3));
            let mut hi = z + step;
            while !clear(hi, s) {
                lo = hi;
                step *= 2.0;
                hi += step;
                if !hi.is_finite() {
                    return z;
                }
            }
            while hi - lo > TOUCH_M {
                let mid = 0.5 * (lo + hi);
                if clear(mid, s) { hi = mid } else { lo = mid }
            }
            z = hi;
        }
        z
    }

    /// Smallest signed distance from `p` to any solid, with the solid's name.
    pub fn nearest(&self, p: [f64; 3]) -> Option<(&str, f64)> {
        self.solids
            .iter()
            .map(|s| (s.name.as_str(), s.shape.signed_distance(p)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Check every number is finite and sizes are positive.
    pub fn validate(&self) -> Result<(), SceneError> {
        let err = |item: &str, problem: String| SceneError {
            scene: self.name.clone(),
            item: item.to_string(),
            problem,
        };
        let finite = |item: &str, field: &str, v: &[f64]| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(err(item, format!("{field} {v:?} is not finite")))
            }
        };
        let positive = |item: &str, field: &str, v: &[f64]| {
            if v.iter().all(|x| x.is_finite() && *x > 0.0) {
                Ok(())
            } else {
                Err(err(item, format!("{field} {v:?} must be > 0")))
            }
        };
        finite("floor", "floor_z_m", &[self.floor_z_m])?;
        for s in &self.solids {
            let n = s.name.as_str();
            match &s.shape {
                Shape::Plane { point_m, normal } => {
                    finite(n, "point_m", point_m)?;
                    finite(n, "normal", normal)?;
                    if norm(*normal) < 1e-9 {
                        return Err(err(n, "plane normal is zero".into()));
                    }
                }
                Shape::Box {
                    center_m,
                    half_extents_m,
                } => {
                    finite(n, "center_m", center_m)?;
                    positive(n, "half_extents_m", half_extents_m)?;
                }
                Shape::Sphere { center_m, radius_m } => {
                    finite(n, "center_m", center_m)?;
                    positive(n, "radius_m", &[*radius_m])?;
                }
                Shape::Capsule { a_m, b_m, radius_m } => {
                    finite(n, "a_m", a_m)?;
                    finite(n, "b_m", b_m)?;
                    positive(n, "radius_m", &[*radius_m])?;
                }
                Shape::Cylinder {
                    center_m,
                    radius_m,
                    half_height_m,
                } => {
                    finite(n, "center_m", center_m)?;
                    positive(n, "radius_m/half_height_m", &[*radius_m, *half_height_m])?;
                }
            }
        }
        for o in &self.objects {
            let n = o.name.as_str();
            finite(n, "position_m", &o.position_m)?;
            positive(n, "half_extents_m", &o.half_extents_m)?;
            positive(n, "mass_kg", &[o.mass_kg])?;
        }
        Ok(())
    }

    /// The whiteboard scene: the board lies flat, top at z = 0, x ∈ [0.25, 0.70],
    /// y ∈ [−0.50, 0.50] (left half y < 0); a table under it; the eraser on a holder next to
    /// the board near the authors' pick position (0.78, −0.01).
    pub fn whiteboard() -> Scene {
        Scene {
            name: "whiteboard".into(),
            solids: vec![
                Solid {
                    name: "board".into(),
                    role: SolidRole::Support,
                    shape: Shape::Box {
                        center_m: [0.475, 0.0, -0.01],
                        half_extents_m: [0.225, 0.5, 0.01],
                    },
                },
                Solid {
                    name: "eraser_holder".into(),
                    role: SolidRole::Support,
                    shape: Shape::Box {
                        center_m: [0.78, -0.01, -0.01],
                        half_extents_m: [0.06, 0.08, 0.01],
                    },
                },
                Solid {
                    name: "table".into(),
                    role: SolidRole::Support,
                    shape: Shape::Box {
                        center_m: [0.475, 0.0, -0.04],
                        half_extents_m: [0.475, 0.8, 0.02],
                    },
                },
            ],
            objects: vec![ObjectSpec {
                name: "eraser".into(),
                kind: ObjectKind::Eraser,
                mass_kg: 0.08,
                half_extents_m: [0.06, 0.025, 0.02],
                position_m: [0.78, -0.01, 0.02],
            }],
            floor_z_m: -0.9,
        }
    }

    /// The mannequin lying on a table, its wiped parts fitted to the shipped demonstrations
    /// (specs/motions/wipe_{legs,hands,back}.csv; the same solids as specs/mannequin.toml,
    /// whose comment gives the fit): the legs one capsule along y, the arms and the back
    /// capsules under the demonstrated strokes, a low torso slab; the water bowl at the
    /// authors' dip position (0.67, −0.35); the towel beside it.
    pub fn mannequin() -> Scene {
        let table_top = 0.15;
        Scene {
            name: "mannequin".into(),
            solids: vec![
                Solid {
                    name: "table".into(),
                    role: SolidRole::Support,
                    shape: Shape::Box {
                        center_m: [0.5, 0.0, table_top - 0.02],
                        half_extents_m: [0.4, 0.8, 0.02],
                    },
                },
                Solid {
                    name: "legs".into(),
                    role: SolidRole::Obstacle,
                    shape: Shape::Capsule {
                        a_m: [0.448, -0.62, 0.090],
                        b_m: [0.448, 0.0, 0.090],
                        radius_m: 0.142,
                    },
                },
                Solid {
                    name: "torso".into(),
                    role: SolidRole::Obstacle,
                    shape: Shape::Box {
                        center_m: [0.40, 0.30, 0.175],
                        half_extents_m: [0.14, 0.28, 0.025],
                    },
                },
                Solid {
                    name: "back_lower".into(),
                    role: SolidRole::Obstacle,
                    shape: Shape::Capsule {
                        a_m: [0.449, 0.425, 0.300],
                        b_m: [0.510, 0.343, 0.244],
                        radius_m: 0.04,
                    },
                },
                Solid {
                    name: "back_upper".into(),
                    role: SolidRole::Obstacle,
                    shape: Shape::Capsule {
                        a_m: [0.298, 0.513, 0.366],
                        b_m: [0.448, 0.393, 0.311],
                        radius_m: 0.03,
                    },
                },
                Solid {
                    name: "left_arm".into(),
                    role: SolidRole::Obstacle,
                    shape: Shape::Capsule {
                        a_m: [0.210, 0.201, 0.347],
                        b_m: [0.205, 0.498, 0.175],
                        radius_m: 0.035,
                    },
                },
                Solid {
                    name: "right_arm".into(),
                    role: SolidRole::Obstacle,
                    shape: Shape::Capsule {
                        a_m: [0.615, 0.227, 0.515],
                        b_m: [0.609, 0.515, 0.349],
                        radius_m: 0.035,
                    },
                },
                Solid {
                    name: "head".into(),
                    role: SolidRole::Obstacle,
                    shape: Shape::Sphere {
                        center_m: [0.40, 0.68, 0.24],
                        radius_m: 0.09,
                    },
                },
                Solid {
                    name: "bowl".into(),
                    role: SolidRole::Obstacle,
                    shape: Shape::Cylinder {
                        center_m: [0.67, -0.35, table_top + 0.035],
                        radius_m: 0.08,
                        half_height_m: 0.035,
                    },
                },
            ],
            objects: vec![ObjectSpec {
                name: "towel".into(),
                kind: ObjectKind::Towel,
                mass_kg: 0.05,
                half_extents_m: [0.03, 0.03, 0.015],
                position_m: [0.67, -0.18, table_top + 0.015],
            }],
            floor_z_m: -0.9,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whiteboard_matches_canonical_coordinates() {
        let s = Scene::whiteboard();
        s.validate().unwrap();
        assert_eq!(s.support_below_m(0.3, -0.4, 1.0), 0.0);
        assert_eq!(s.support_below_m(0.69, 0.49, 1.0), 0.0);
        // Off the board but over the table.
        assert!((s.support_below_m(0.2, 0.0, 1.0) + 0.02).abs() < 1e-12);
        // TCP at the wiping height is 2 cm above the board.
        let (name, d) = s.nearest([0.5, 0.2, 0.02]).unwrap();
        assert_eq!(name, "board");
        assert!((d - 0.02).abs() < 1e-12);
    }

    #[test]
    fn signed_distances_of_primitives() {
        let b = Shape::Box {
            center_m: [0.0; 3],
            half_extents_m: [1.0, 2.0, 3.0],
        };
        assert!((b.signed_distance([0.0, 0.0, 0.0]) + 1.0).abs() < 1e-12);
        assert!((b.signed_distance([2.0, 0.0, 0.0]) - 1.0).abs() < 1e-12);
        assert!((b.signed_distance([2.0, 3.0, 0.0]) - 2f64.sqrt()).abs() < 1e-12);
        let c = Shape::Capsule {
            a_m: [0.0; 3],
            b_m: [1.0, 0.0, 0.0],
            radius_m: 0.1,
        };
        assert!((c.signed_distance([0.5, 0.3, 0.0]) - 0.2).abs() < 1e-12);
        assert!((c.signed_distance([-0.3, 0.0, 0.0]) - 0.2).abs() < 1e-12);
        assert!((c.top_z_m(0.5, 0.0).unwrap() - 0.1).abs() < 1e-12);
        let cy = Shape::Cylinder {
            center_m: [0.0; 3],
            radius_m: 0.5,
            half_height_m: 1.0,
        };
        assert!((cy.signed_distance([0.0, 0.0, 2.0]) - 1.0).abs() < 1e-12);
        assert!((cy.signed_distance([0.0, 0.0, 0.0]) + 0.5).abs() < 1e-12);
        let p = Shape::Plane {
            point_m: [0.0, 0.0, 1.0],
            normal: [0.0, 0.0, 2.0],
        };
        assert!((p.signed_distance([3.0, 4.0, 1.5]) - 0.5).abs() < 1e-12);
        assert_eq!(p.top_z_m(7.0, 8.0), Some(1.0));
    }

    #[test]
    fn scenes_round_trip_through_json_and_bad_values_are_reported() {
        for s in [Scene::whiteboard(), Scene::mannequin()] {
            s.validate().unwrap();
            let text = serde_json::to_string(&s).unwrap();
            let back: Scene = serde_json::from_str(&text).unwrap();
            assert_eq!(s, back);
        }
        let mut s = Scene::mannequin();
        s.solids[1].shape = Shape::Sphere {
            center_m: [0.0, f64::NAN, 0.0],
            radius_m: 0.1,
        };
        let e = s.validate().unwrap_err();
        assert_eq!(e.item, "legs");
        assert!(e.to_string().contains("center_m"), "{e}");
        assert!(serde_json::from_str::<Scene>(r#"{"name":"x","solids":[{"name":"a","role":"support","shape":{"type":"cone"}}],"objects":[],"floor_z_m":0}"#).is_err());
    }

    /// A sphere on the table beside the mannequin's head rises to where it touches the head
    /// (height from the head's centre √((R + r)² − d²) for a horizontal offset d); one in
    /// the whiteboard's edge and the table below it rises out of both; a free one stays.
    #[test]
    fn a_sphere_in_a_solid_is_lifted_to_where_it_just_touches() {
        let m = Scene::mannequin();
        let (hc, hr, r) = ([0.40, 0.68, 0.24], 0.09, 0.015);
        let d = 0.095;
        let z = m.lift_clear_m([hc[0], hc[1] - d, 0.165], r);
        let expected = hc[2] + ((hr + r) * (hr + r) - d * d).sqrt();
        assert!((z - expected).abs() < 1e-8, "{z} vs {expected}");
        let w = Scene::whiteboard();
        let z = w.lift_clear_m([0.245, 0.0, -0.015], 0.02);
        let expected = (0.02f64 * 0.02 - 0.005 * 0.005).sqrt();
        assert!((z - expected).abs() < 1e-8, "{z} vs {expected}");
        assert_eq!(w.lift_clear_m([0.5, 0.0, 0.05], 0.02), 0.05);
        for s in &w.solids {
            assert!(s.shape.signed_distance([0.245, 0.0, z]) >= 0.02 - 1e-9);
        }
    }

    #[test]
    fn mannequin_shapes_lie_within_the_demo_extents() {
        let s = Scene::mannequin();
        // Every wiping region's top is reachable from above: the point 2 cm above the
        // region's lower z bound at its centre is outside all solids or on the surface.
        for (name, p) in [("legs", [0.40, -0.31, 0.23]), ("back", [0.375, 0.46, 0.46])] {
            let (_, d) = s.nearest(p).unwrap();
            assert!(d > -1e-9, "{name}: inside a solid (d = {d})");
        }
    }
}
