//! The robot's link transforms (foxglove.FrameTransforms) from the URDF's kinematic tree.
//!
//! Owns [`Kinematics`]: every URDF joint as (parent link, child link, origin, axis, kind),
//! read once from the URDF text the simulator loads, and the per-sample parent → child
//! transforms for a configuration q (rad) and gripper width (m). Revolute joints take q by
//! the robot model's joint order, the two finger joints half the gripper width each (the
//! second mimics the first), fixed joints their origin. Frame ids are the URDF link names, so
//! Foxglove's URDF layer draws the robot on them. Must not compute dynamics or touch the
//! robot crate's merged model (that one folds fixed links away).

use nalgebra::{UnitQuaternion, Vector3};
use serde_json::{Value, json};

use crate::Error;
use crate::time::stamp;

#[derive(Clone, Debug)]
enum Kind {
    /// Index into q.
    Revolute(usize),
    /// Translation along the axis by half the gripper width.
    Finger,
    Fixed,
}

#[derive(Clone, Debug)]
struct Joint {
    parent: String,
    child: String,
    origin_m: Vector3<f64>,
    origin_rot: UnitQuaternion<f64>,
    axis: Vector3<f64>,
    kind: Kind,
}

/// The URDF's joint tree, ready to turn (q, gripper width) into frame transforms.
#[derive(Clone, Debug)]
pub struct Kinematics {
    joints: Vec<Joint>,
    root: String,
}

impl Kinematics {
    /// Parse `urdf` (the text the simulator loads); revolute joints are matched by name to
    /// `joint_names` (the model's order of q).
    pub fn from_urdf(urdf: &str, joint_names: &[String]) -> Result<Kinematics, Error> {
        let robot = urdf_rs::read_from_string(urdf).map_err(|e| Error::Urdf(e.to_string()))?;
        let mut joints = Vec::with_capacity(robot.joints.len());
        for j in &robot.joints {
            let kind = match j.joint_type {
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    match joint_names.iter().position(|n| *n == j.name) {
                        Some(i) => Kind::Revolute(i),
                        None => {
                            return Err(Error::Urdf(format!(
                                "revolute joint `{}` is not one of the model's joints",
                                j.name
                            )));
                        }
                    }
                }
                urdf_rs::JointType::Prismatic => Kind::Finger,
                _ => Kind::Fixed,
            };
            let [r, p, y] = j.origin.rpy.0;
            let axis = Vector3::from(j.axis.xyz.0);
            joints.push(Joint {
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin_m: Vector3::from(j.origin.xyz.0),
                origin_rot: UnitQuaternion::from_euler_angles(r, p, y),
                axis: if axis.norm() > 0.0 {
                    axis.normalize()
                } else {
                    Vector3::z()
                },
                kind,
            });
        }
        let root = joints
            .iter()
            .map(|j| j.parent.as_str())
            .find(|p| !joints.iter().any(|j| j.child == *p))
            .unwrap_or("base")
            .to_string();
        Ok(Kinematics { joints, root })
    }

    /// The frame every other frame hangs from (`panda_link0`, the robot base = scene frame).
    pub fn root_frame(&self) -> &str {
        &self.root
    }

    /// Number of transforms per message (one per URDF joint).
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Parent → child pose of every joint: (parent, child, translation m, rotation).
    pub fn poses(
        &self,
        q_rad: &[f64; 7],
        gripper_width_m: f64,
    ) -> impl Iterator<Item = (&str, &str, Vector3<f64>, UnitQuaternion<f64>)> + '_ {
        let q = *q_rad;
        self.joints.iter().map(move |j| {
            let (t, r) = match j.kind {
                Kind::Revolute(i) => (
                    j.origin_m,
                    j.origin_rot
                        * UnitQuaternion::from_axis_angle(
                            &nalgebra::Unit::new_normalize(j.axis),
                            q[i],
                        ),
                ),
                Kind::Finger => (
                    j.origin_m + j.origin_rot * (j.axis * (0.5 * gripper_width_m)),
                    j.origin_rot,
                ),
                Kind::Fixed => (j.origin_m, j.origin_rot),
            };
            (j.parent.as_str(), j.child.as_str(), t, r)
        })
    }

    /// One foxglove.FrameTransforms message at simulated time `t_s`.
    pub fn message(&self, t_s: f64, q_rad: &[f64; 7], gripper_width_m: f64) -> Value {
        let ts = stamp(t_s);
        let transforms: Vec<Value> = self
            .poses(q_rad, gripper_width_m)
            .map(|(parent, child, t, r)| {
                json!({
                    "timestamp": ts,
                    "parent_frame_id": parent,
                    "child_frame_id": child,
                    "translation": {"x": t.x, "y": t.y, "z": t.z},
                    "rotation": {"x": r.i, "y": r.j, "z": r.k, "w": r.w},
                })
            })
            .collect();
        json!({ "transforms": transforms })
    }

    /// Pose of `link` in the root frame (composing the chain), for tests and the scene.
    pub fn link_in_root(
        &self,
        link: &str,
        q_rad: &[f64; 7],
        gripper_width_m: f64,
    ) -> Option<(Vector3<f64>, UnitQuaternion<f64>)> {
        let poses: Vec<_> = self.poses(q_rad, gripper_width_m).collect();
        let mut chain = Vec::new();
        let mut cur = link;
        while cur != self.root {
            let p = poses.iter().find(|p| p.1 == cur)?;
            chain.push((p.2, p.3));
            cur = p.0;
        }
        let mut t = Vector3::zeros();
        let mut r = UnitQuaternion::identity();
        for (ti, ri) in chain.iter().rev() {
            t += r * ti;
            r *= ri;
        }
        Some((t, r))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rtlplan_robot::{Data, Model, PANDA_URDF, kinematics::forward_kinematics};

    /// Differential: the URDF chain composed here puts the TCP where the robot crate's own
    /// forward kinematics (merged model) does, for random configurations.
    #[test]
    fn tcp_matches_robot_forward_kinematics() {
        let model = Model::panda().unwrap();
        let k = Kinematics::from_urdf(PANDA_URDF, &model.joint_names).unwrap();
        assert_eq!(k.root_frame(), "panda_link0");
        let mut data = Data::new();
        let mut seed = 7u64;
        for _ in 0..50 {
            let mut q = [0.0; 7];
            for (i, v) in q.iter_mut().enumerate() {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
                *v = model.q_min_rad[i] + u * (model.q_max_rad[i] - model.q_min_rad[i]);
            }
            forward_kinematics(&model, &mut data, &nalgebra::SVector::from(q));
            let (t, r) = k.link_in_root(&model.tip_frame, &q, 0.08).unwrap();
            assert!(
                (t - data.tip_pos_m).norm() < 1e-9,
                "q {q:?}: {t} vs {}",
                data.tip_pos_m
            );
            let dr = (r.to_rotation_matrix().matrix() - data.tip_rot).norm();
            assert!(dr < 1e-9, "rotation differs by {dr}");
        }
    }

    #[test]
    fn fingers_open_by_half_the_width_each() {
        let model = Model::panda().unwrap();
        let k = Kinematics::from_urdf(PANDA_URDF, &model.joint_names).unwrap();
        let q = [0.0; 7];
        let (l, _) = k.link_in_root("panda_leftfinger", &q, 0.06).unwrap();
        let (r, _) = k.link_in_root("panda_rightfinger", &q, 0.06).unwrap();
        assert!(((l - r).norm() - 0.06).abs() < 1e-12);
        let m = k.message(1.5, &q, 0.06);
        assert_eq!(m["transforms"].as_array().unwrap().len(), k.len());
        assert_eq!(
            m["transforms"][0]["timestamp"],
            json!({"sec": 1, "nsec": 500_000_000})
        );
    }

    #[test]
    fn unknown_revolute_joint_is_an_error() {
        let err = Kinematics::from_urdf(PANDA_URDF, &["j1".to_string()]).unwrap_err();
        assert!(err.to_string().contains("panda_joint1"), "{err}");
    }
}
