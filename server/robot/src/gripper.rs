//! The Franka Hand as the simulator sees it: finger width moving towards open/closed, grasp
//! of a nearby object when the fingers reach it, release, and the fall of a released object
//! to the support below (no bounce). Owns gripper and object states; must not touch the arm
//! dynamics (the simulator attaches the held object's mass on a grasp event).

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
                        // Come to rest flat, keeping the heading.
                        let yaw = o.orientation.euler_angles().2;
                        o.orientation = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
                        let h = 0.5 * o.extent_along_m(&Vector3::z());
                        o.position_m.z = support + h;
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
}
