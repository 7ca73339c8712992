//! The Franka Hand as the simulator sees it: finger width moving towards open/closed, grasp
//! of a nearby object when the fingers reach it, release, and the fall of a released object
//! to the support below (no bounce). Owns gripper and object states; must not touch the arm
//! dynamics (the simulator attaches the held object's mass on a grasp event).
//!
//! Where a released object comes to rest: flat on the highest support below its centre (its
//! centre of mass decides which support holds it, as it decides whether a real eraser tips
//! off a board's edge), then raised until its contact pad ([`ObjectSpec::pad_radius_m`])
//! is inside no solid. The raise stands in for the tilt the flat rest does not model: an
//! eraser dropped with its centre 3 mm past the whiteboard's edge landed flat on the table
//! with its pad 18 mm inside the board's side, and the re-grasp made that pad the tool
//! sphere, so the contact and the verifier saw the tool 18.4 mm in the board outside any
//! push (whiteboard soak seeds 865, 949). Resting there, the pad is free, so a grasp never
//! switches the tool sphere into a solid.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::scene::{ObjectSpec, Scene};
use crate::spatial::Pose;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperCommand {
    #[default]
    Open,
    Close,
}

/// Observable gripper state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GripperState {
    pub command: GripperCommand,
    /// Distance between the fingers (m).
    pub width_m: f64,
    /// Index into the scene's objects of the object held, if any.
    pub held_object: Option<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectPhase {
    Resting,
    Held,
    Falling,
}

/// One object's pose and phase.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectState {
    pub spec: ObjectSpec,
    pub position_m: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    pub phase: ObjectPhase,
    pub vz_m_per_s: f64,
    /// Object pose in the TCP frame while held.
    pub grasp_offset: Pose,
}

impl ObjectState {
    pub fn from_spec(spec: &ObjectSpec) -> Self {
        ObjectState {
            spec: spec.clone(),
            position_m: Vector3::from(spec.position_m),
            orientation: UnitQuaternion::identity(),
            phase: ObjectPhase::Resting,
            vz_m_per_s: 0.0,
            grasp_offset: Pose::identity(),
        }
    }

    fn rot(&self) -> Matrix3<f64> {
        self.orientation.to_rotation_matrix().into_inner()
    }

    /// Extent of the box along world direction `dir` (full length, m).
    pub fn extent_along_m(&self, dir: &Vector3<f64>) -> f64 {
        let r = self.rot();
        let h = self.spec.half_extents_m;
        2.0 * (0..3)
            .map(|k| dir.dot(&r.column(k)).abs() * h[k])
            .sum::<f64>()
    }
}

/// What changed in a gripper update.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GripperEvent {
    None,
    Grasped(usize),
    Released(usize),
}

/// Gripper parameters and state.
#[derive(Clone, Debug)]
pub struct Gripper {
    pub max_width_m: f64,
    pub speed_m_per_s: f64,
    pub grasp_tolerance_m: f64,
    pub state: GripperState,
}

impl Gripper {
    pub fn new(max_width_m: f64, speed_m_per_s: f64, grasp_tolerance_m: f64) -> Self {
        Gripper {
            max_width_m,
            speed_m_per_s,
            grasp_tolerance_m,
            state: GripperState {
                command: GripperCommand::Open,
                width_m: max_width_m,
                held_object: None,
            },
        }
    }

    /// Advance by `dt_s` with the TCP at `tcp` (base frame); moves held/falling objects.
    pub fn update(
        &mut self,
        dt_s: f64,
        tcp: &Pose,
        objects: &mut [ObjectState],
        scene: &Scene,
    ) -> GripperEvent {
        let mut event = GripperEvent::None;
        match self.state.command {
            GripperCommand::Open => {
                if let Some(i) = self.state.held_object.take() {
                    let o = &mut objects[i];
                    o.phase = ObjectPhase::Falling;
                    o.vz_m_per_s = 0.0;
                    event = GripperEvent::Released(i);
                }
                self.state.width_m =
                    (self.state.width_m + self.speed_m_per_s * dt_s).min(self.max_width_m);
            }
            GripperCommand::Close => {
                if self.state.held_object.is_none() {
                    let next = (self.state.width_m - self.speed_m_per_s * dt_s).max(0.0);
                    let closing_dir = tcp.rot.column(1).into_owned();
                    // The first free object between the fingers that the fingers now touch.
                    let touched = objects.iter().enumerate().find_map(|(i, o)| {
                        if o.phase == ObjectPhase::Held {
                            return None;
                        }
                        let w = o.extent_along_m(&closing_dir);
                        let near = (o.position_m - tcp.trans).norm() <= self.grasp_tolerance_m;
                        (near && w <= self.state.width_m + 1e-12 && w >= next).then_some((i, w))
                    });
                    match touched {
                        Some((i, w)) => {
                            let o = &mut objects[i];
                            o.phase = ObjectPhase::Held;
                            o.vz_m_per_s = 0.0;
                            o.grasp_offset = Pose {
                                rot: tcp.rot.transpose() * o.rot(),
                                trans: tcp.rot.transpose() * (o.position_m - tcp.trans),
                            };
                            self.state.width_m = w;
                            self.state.held_object = Some(i);
                            event = GripperEvent::Grasped(i);
                        }
                        None => self.state.width_m = next,
                    }
                }
            }
        }
        let g = crate::model::GRAVITY_M_PER_S2;
        for o in objects.iter_mut() {
            match o.phase {
                ObjectPhase::Held => {
                    let p = tcp.compose(&o.grasp_offset);
                    o.position_m = p.trans;
                    o.orientation = UnitQuaternion::from_rotation_matrix(
                        &Rotation3::from_matrix_unchecked(p.rot),
                    );
                }
                ObjectPhase::Falling => {
                    let half_h = 0.5 * o.extent_along_m(&Vector3::z());
                    // The support it lands on is the highest top below its centre, not below
                    // its bottom: an eraser released while pressed a few mm into the board
                    // rests on the board, it does not fall through it to the table.
                    let centre_before = o.position_m.z;
                    o.vz_m_per_s -= g * dt_s;
                    o.position_m.z += o.vz_m_per_s * dt_s;
                    let support =
                        scene.support_below_m(o.position_m.x, o.position_m.y, centre_before);
                    if o.position_m.z - half_h <= support {
                        // Come to rest flat, keeping the heading, with the pad out of every
                        // solid (see the module doc: an object whose centre is just off a
                        // board's edge rests on the table leaning on the edge, not in it).
                        let yaw = o.orientation.euler_angles().2;
                        o.orientation = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
                        let h = 0.5 * o.extent_along_m(&Vector3::z());
                        o.position_m.z = support + h;
                        o.position_m.z =
                            scene.lift_clear_m(o.position_m.into(), o.spec.pad_radius_m());
                        o.vz_m_per_s = 0.0;
                        o.phase = ObjectPhase::Resting;
                    }
                }
                ObjectPhase::Resting => {}
            }
        }
        event
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An eraser released while pressed 3 mm into the board (its centre 1.7 cm above the
    /// board top, half height 2 cm) rests on the board, not inside it on the table below;
    /// one released off the board lands on the table.
    #[test]
    fn released_object_rests_on_the_support_below_its_centre() {
        let scene = Scene::whiteboard();
        for (x, y, z, rest_z) in [(0.4, 0.2, 0.017, 0.02), (0.2, 0.0, 0.05, 0.0)] {
            let mut objects: Vec<ObjectState> =
                scene.objects.iter().map(ObjectState::from_spec).collect();
            let tcp = Pose {
                rot: Matrix3::identity(),
                trans: Vector3::new(x, y, z),
            };
            objects[0].position_m = tcp.trans;
            objects[0].phase = ObjectPhase::Held;
            let mut g = Gripper::new(0.08, 0.1, 0.04);
            g.state.command = GripperCommand::Close;
            g.state.held_object = Some(0);
            g.state.command = GripperCommand::Open;
            assert_eq!(
                g.update(1e-3, &tcp, &mut objects, &scene),
                GripperEvent::Released(0)
            );
            for _ in 0..2000 {
                g.update(1e-3, &tcp, &mut objects, &scene);
            }
            assert_eq!(objects[0].phase, ObjectPhase::Resting);
            assert!(
                (objects[0].position_m.z - rest_z).abs() < 1e-9,
                "released at z {z}: rests at {}",
                objects[0].position_m.z
            );
        }
    }

    /// Release `object` of `scene` held with its centre at `p` (flat) and let it fall for
    /// 0.4 s (0.78 m); the rest position.
    fn drop_at(scene: &Scene, object: usize, p: [f64; 3]) -> Vector3<f64> {
        let mut objects: Vec<ObjectState> =
            scene.objects.iter().map(ObjectState::from_spec).collect();
        let tcp = Pose {
            rot: Matrix3::identity(),
            trans: Vector3::from(p),
        };
        objects[object].position_m = tcp.trans;
        objects[object].phase = ObjectPhase::Held;
        let mut g = Gripper::new(0.08, 0.1, 0.04);
        g.state.held_object = Some(object);
        g.state.command = GripperCommand::Open;
        for _ in 0..400 {
            g.update(1e-3, &tcp, &mut objects, scene);
        }
        assert_eq!(
            objects[object].phase,
            ObjectPhase::Resting,
            "dropped at {p:?}"
        );
        objects[object].position_m
    }

    /// Depth of the object's pad (at `c`) in the deepest solid of `scene` (m, ≤ 0 when free).
    fn pad_depth(scene: &Scene, object: usize, c: &Vector3<f64>) -> f64 {
        let r = scene.objects[object].pad_radius_m();
        scene
            .solids
            .iter()
            .map(|s| r - s.shape.signed_distance([c.x, c.y, c.z]))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Whiteboard soak seed 949: the eraser released at (0.2468, −0.2894, 0.0272), its centre
    /// 3.2 mm past the board's edge (x = 0.25), fell to the table (centre z = 0) with its pad
    /// 18 mm in the board's side; the re-grasp at 29.7 s made that pad the tool sphere. Now it
    /// rests leaning on the edge, pad free: centre at √(r² − 3.2 mm²) above the board's top
    /// edge (r = 2 cm), 19.7 mm.
    #[test]
    fn an_eraser_dropped_just_past_the_boards_edge_rests_with_its_pad_out_of_the_board() {
        let scene = Scene::whiteboard();
        let c = drop_at(&scene, 0, [0.246774, -0.28936, 0.027165]);
        let r = scene.objects[0].pad_radius_m();
        let expected = (r * r - (0.25f64 - 0.246774).powi(2)).sqrt();
        assert!((c.z - expected).abs() < 1e-6, "rests at z = {}", c.z);
        assert!((c.x - 0.246774).abs() < 1e-12 && (c.y + 0.28936).abs() < 1e-12);
        assert!(
            pad_depth(&scene, 0, &c) < 1e-8,
            "pad {} m in",
            pad_depth(&scene, 0, &c)
        );
        // The old rest (flat on the table) had the pad 18 mm in the board.
        let board = &scene.solids[0].shape;
        assert!(r - board.signed_distance([c.x, c.y, 0.0]) > 0.016);
    }

    /// Wherever an object is released over the whiteboard scene or the mannequin's, its pad
    /// comes to rest inside no solid (the invariant that makes a re-grasp safe), and on the
    /// support below its centre wherever that leaves the pad free (the lift only acts at
    /// edges and slopes). A grid of 3 465 releases over the whiteboard scene and 3 135 over
    /// the mannequin's: the flat rest alone (the old rule) leaves the pad more than 1 mm inside
    /// a solid at 286 and 629 of them (board edges; the towel beside the legs, the arms, the
    /// head and the bowl), counted and asserted so that the test notices if the grid stops
    /// reaching the edges (`cargo test -p rtlplan-robot --lib wherever -- --nocapture`).
    #[test]
    fn wherever_an_object_lands_its_pad_is_in_no_solid() {
        for (scene, xs, ys, z_above, ny) in [
            (Scene::whiteboard(), (0.15, 0.90), (-0.62, 0.62), 0.03, 104),
            (Scene::mannequin(), (0.10, 0.90), (-0.62, 0.80), 0.06, 94),
        ] {
            let r = scene.objects[0].pad_radius_m();
            let h = scene.objects[0].half_extents_m[2];
            let (mut drops, mut lifted, mut old_inside) = (0, 0, 0);
            for i in 0..=32 {
                for j in 0..=ny {
                    let x = xs.0 + (xs.1 - xs.0) * i as f64 / 32.0;
                    let y = ys.0 + (ys.1 - ys.0) * j as f64 / ny as f64;
                    // Released above whatever is under its centre, so that no release
                    // starts inside a solid.
                    let top = scene.lift_clear_m([x, y, scene.support_below_m(x, y, 2.0)], r);
                    let c = drop_at(&scene, 0, [x, y, top + z_above]);
                    drops += 1;
                    let depth = pad_depth(&scene, 0, &c);
                    assert!(
                        depth < 1e-8,
                        "{}: dropped at ({x}, {y}): pad {depth} m in",
                        scene.name
                    );
                    let flat = scene.support_below_m(x, y, top + z_above) + h;
                    assert!(c.z >= flat - 1e-12, "{}: below the support", scene.name);
                    if c.z > flat + 1e-9 {
                        lifted += 1;
                    }
                    if pad_depth(&scene, 0, &Vector3::new(x, y, flat)) > 1e-3 {
                        old_inside += 1;
                    }
                }
            }
            eprintln!(
                "{}: {drops} drops, {lifted} lifted off a flat rest, {old_inside} flat rests with the pad > 1 mm in a solid",
                scene.name
            );
            assert!(old_inside > 20, "{}: the grid misses the edges", scene.name);
            assert!(lifted >= old_inside);
        }
    }
}
