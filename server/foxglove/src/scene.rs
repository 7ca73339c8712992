//! The scene as foxglove.SceneUpdate: what the dashboard's 3D view draws.
//!
//! Owns [`SceneDrawing`]: the static part (the scene's solids, the board, the safety sets)
//! built once from the [`Description`], and per sample the dynamic part (the stain's detected
//! box, the object, the target x*, the reach's shrinking ball). Every message first deletes
//! all entities and then lists the complete scene, so any single message (a seek, a late
//! subscriber) shows the scene as it was at that time. Coordinates: the robot base frame.
//! Must not compute geometry beyond placing primitives.

use nalgebra::{UnitQuaternion, Vector3};
use serde_json::{Value, json};

use rtlplan_robot::Shape;
use rtlplan_robot::SolidRole;
use rtlplan_runtime::Description;
use rtlplan_runtime::frame::object;
use rtlplan_runtime::record::TraceRow;
use rtlplan_runtime::scenario::SafetySet;

use crate::time::stamp;

#[derive(Clone, Copy)]
struct Rgba(f64, f64, f64, f64);

const SUPPORT: Rgba = Rgba(0.85, 0.85, 0.8, 1.0);
const OBSTACLE: Rgba = Rgba(0.6, 0.45, 0.35, 0.9);
const BOARD: Rgba = Rgba(0.97, 0.97, 0.97, 1.0);
const SAFETY: Rgba = Rgba(0.9, 0.2, 0.2, 0.15);
const STAIN: Rgba = Rgba(0.35, 0.2, 0.1, 0.9);
const OBJECT: Rgba = Rgba(0.2, 0.4, 0.9, 1.0);
const TARGET: Rgba = Rgba(0.1, 0.8, 0.2, 1.0);
const REACH: Rgba = Rgba(1.0, 0.75, 0.0, 0.25);

/// One primitive: (entity id, kind, pose, size, colour).
struct Prim {
    id: String,
    kind: &'static str,
    position_m: [f64; 3],
    orientation: UnitQuaternion<f64>,
    size_m: [f64; 3],
    color: Rgba,
}

impl Prim {
    fn new(
        id: impl Into<String>,
        kind: &'static str,
        p: [f64; 3],
        size: [f64; 3],
        c: Rgba,
    ) -> Prim {
        Prim {
            id: id.into(),
            kind,
            position_m: p,
            orientation: UnitQuaternion::identity(),
            size_m: size,
            color: c,
        }
    }

    fn entity(&self, ts: &Value, frame: &str) -> Value {
        let o = self.orientation;
        let shape = json!({
            "pose": {
                "position": {"x": self.position_m[0], "y": self.position_m[1], "z": self.position_m[2]},
                "orientation": {"x": o.i, "y": o.j, "z": o.k, "w": o.w},
            },
            "size": {"x": self.size_m[0], "y": self.size_m[1], "z": self.size_m[2]},
            "color": {"r": self.color.0, "g": self.color.1, "b": self.color.2, "a": self.color.3},
        });
        let mut cubes = Vec::new();
        let mut spheres = Vec::new();
        let mut cylinders = Vec::new();
        match self.kind {
            "cube" => cubes.push(shape),
            "sphere" => spheres.push(shape),
            _ => {
                let mut c = shape;
                c["bottom_scale"] = json!(1.0);
                c["top_scale"] = json!(1.0);
                cylinders.push(c);
            }
        }
        json!({
            "timestamp": ts,
            "frame_id": frame,
            "id": self.id,
            "lifetime": {"sec": 0, "nsec": 0},
            "frame_locked": false,
            "metadata": [],
            "arrows": [], "cubes": cubes, "spheres": spheres, "cylinders": cylinders,
            "lines": [], "triangles": [], "texts": [], "models": [],
        })
    }
}

/// Rotation taking +z to `dir`.
fn z_to(dir: Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), &dir).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}

/// The static scene of a session and the dynamic part of each sample.
pub struct SceneDrawing {
    frame: String,
    fixed: Vec<Prim>,
    /// Half extents of the scenario's object (the first one), if any.
    object_half_m: Option<[f64; 3]>,
    board_z_m: Option<f64>,
}

impl SceneDrawing {
    pub fn new(d: &Description, frame: &str) -> SceneDrawing {
        let mut fixed = Vec::new();
        for s in &d.scene.world.solids {
            let c = match s.role {
                SolidRole::Support => SUPPORT,
                SolidRole::Obstacle => OBSTACLE,
            };
            let id = format!("solid/{}", s.name);
            match &s.shape {
                // A half-space: a 2 m square, 1 cm thick, just below its plane.
                Shape::Plane { point_m, normal } => {
                    let n = Vector3::from(*normal).normalize();
                    let p = Vector3::from(*point_m) - n * 0.005;
                    let mut prim = Prim::new(id, "cube", p.into(), [2.0, 2.0, 0.01], c);
                    prim.orientation = z_to(n);
                    fixed.push(prim);
                }
                Shape::Box {
                    center_m,
                    half_extents_m: h,
                } => fixed.push(Prim::new(
                    id,
                    "cube",
                    *center_m,
                    [2.0 * h[0], 2.0 * h[1], 2.0 * h[2]],
                    c,
                )),
                Shape::Sphere { center_m, radius_m } => {
                    let dm = 2.0 * radius_m;
                    fixed.push(Prim::new(id, "sphere", *center_m, [dm; 3], c));
                }
                Shape::Capsule { a_m, b_m, radius_m } => {
                    let (a, b) = (Vector3::from(*a_m), Vector3::from(*b_m));
                    let dm = 2.0 * radius_m;
                    let mut body = Prim::new(
                        format!("{id}/body"),
                        "cylinder",
                        ((a + b) * 0.5).into(),
                        [dm, dm, (b - a).norm()],
                        c,
                    );
                    body.orientation = z_to(b - a);
                    fixed.push(body);
                    fixed.push(Prim::new(format!("{id}/a"), "sphere", *a_m, [dm; 3], c));
                    fixed.push(Prim::new(format!("{id}/b"), "sphere", *b_m, [dm; 3], c));
                }
                Shape::Cylinder {
                    center_m,
                    radius_m,
                    half_height_m,
                } => {
                    let dm = 2.0 * radius_m;
                    fixed.push(Prim::new(
                        id,
                        "cylinder",
                        *center_m,
                        [dm, dm, 2.0 * half_height_m],
                        c,
                    ));
                }
            }
        }
        if let Some(b) = &d.scene.board {
            fixed.push(Prim::new(
                "board",
                "cube",
                [b.center_m[0], b.center_m[1], b.surface_z_m - 0.005],
                [b.size_m[0], b.size_m[1], 0.01],
                BOARD,
            ));
        }
        for set in &d.safety {
            let id = format!("safety/{}", set.name());
            match set {
                SafetySet::Plane {
                    point_m, normal, ..
                } => {
                    let n = Vector3::from(*normal).normalize();
                    let mut prim = Prim::new(id, "cube", *point_m, [1.5, 1.5, 0.002], SAFETY);
                    prim.orientation = z_to(n);
                    fixed.push(prim);
                }
                SafetySet::Box { min_m, max_m, .. } => {
                    let c = [0, 1, 2].map(|i| 0.5 * (min_m[i] + max_m[i]));
                    let s = [0, 1, 2].map(|i| max_m[i] - min_m[i]);
                    let mut prim = Prim::new(id, "cube", c, s, SAFETY);
                    prim.color.3 = 0.05;
                    fixed.push(prim);
                }
                SafetySet::Sphere {
                    center_m, radius_m, ..
                } => fixed.push(Prim::new(
                    id,
                    "sphere",
                    *center_m,
                    [2.0 * radius_m; 3],
                    SAFETY,
                )),
            }
        }
        SceneDrawing {
            frame: frame.to_string(),
            fixed,
            object_half_m: d.scene.world.objects.first().map(|o| o.half_extents_m),
            board_z_m: d.scene.board.as_ref().map(|b| b.surface_z_m),
        }
    }

    /// The complete scene at sample `r`.
    pub fn message(&self, r: &TraceRow) -> Value {
        let ts = stamp(r.t_s);
        let mut dynamic = Vec::with_capacity(4);
        if r.stain_present || r.stain_detected {
            let b = r.stain_box_m;
            let z = self.board_z_m.unwrap_or(0.0) + 0.001;
            dynamic.push(Prim::new(
                "stain",
                "cube",
                [0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]), z],
                [
                    (b[2] - b[0]).abs().max(1e-3),
                    (b[3] - b[1]).abs().max(1e-3),
                    0.002,
                ],
                STAIN,
            ));
        }
        if let Some(h) = self.object_half_m
            && r.object_state != object::NONE
        {
            dynamic.push(Prim::new(
                "object",
                "cube",
                r.object_pos_m,
                h.map(|v| 2.0 * v),
                OBJECT,
            ));
        }
        if r.behaviour >= 0 {
            dynamic.push(Prim::new("target", "sphere", r.target_m, [0.02; 3], TARGET));
        }
        if r.reach_active {
            let dm = 2.0 * r.reach_radius_m;
            dynamic.push(Prim::new(
                "reach_ball",
                "sphere",
                r.reach_center_m,
                [dm; 3],
                REACH,
            ));
        }
        let entities: Vec<Value> = self
            .fixed
            .iter()
            .chain(&dynamic)
            .map(|p| p.entity(&ts, &self.frame))
            .collect();
        json!({
            "deletions": [{"timestamp": ts, "type": 1, "id": ""}],
            "entities": entities,
        })
    }
}
