//! The immutable Panda model: a 7-joint revolute chain parsed from URDF with urdf-rs, fixed
//! bodies merged into their parent's inertia, the tool frame (TCP) offset, joint limits.
//! Owns parsing and validation; must not hold any per-tick state (that is [`crate::Data`]).

use std::collections::{HashMap, HashSet};

use nalgebra::{Matrix3, Vector3};
use urdf_rs::JointType;

use crate::error::ModelError;
use crate::spatial::{Inertia, Pose};
use crate::{NJ, Vector7};

/// The Panda + Franka Hand URDF written for this project (also served to the browser).
pub const PANDA_URDF: &str = include_str!("../urdf/panda.urdf");

/// Standard gravity used everywhere (m/s²), as in the Pinocchio reference values.
pub const GRAVITY_M_PER_S2: f64 = 9.81;

/// What to load from a URDF.
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// The frame (link name) the Jacobian and FK refer to.
    pub tip_frame: String,
    /// Links whose whole subtree is left out (e.g. `panda_hand` for the bare arm).
    pub exclude_subtrees: Vec<String>,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            tip_frame: "panda_hand_tcp".into(),
            exclude_subtrees: Vec::new(),
        }
    }
}

impl LoadOptions {
    /// The bare arm up to the flange, as in PANDA.md §6's "arm only" reference values.
    pub fn arm_only() -> Self {
        LoadOptions {
            tip_frame: "panda_link8".into(),
            exclude_subtrees: vec!["panda_hand".into()],
        }
    }
}

/// Gripper finger travel read from the URDF's prismatic joints (per finger).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerLimits {
    pub max_opening_m: f64,
    pub speed_m_per_s: f64,
}

/// Immutable robot description; cheap to share, cloned only when a payload is attached.
#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    pub joint_names: [String; NJ],
    /// Placement of joint i's frame in body i−1's frame (body −1 = base) at q_i = 0.
    pub joint_placement: [Pose; NJ],
    /// Unit rotation axis of joint i in body i's frame.
    pub joint_axis: [Vector3<f64>; NJ],
    /// Inertia of body i (link i plus every fixed link merged into it), in body i's frame.
    pub body_inertia: [Inertia; NJ],
    pub tip_frame: String,
    /// Tip (TCP) frame in body 6's frame.
    pub tip_placement: Pose,
    pub q_min_rad: Vector7,
    pub q_max_rad: Vector7,
    pub v_max_rad_per_s: Vector7,
    pub tau_max_nm: Vector7,
    pub fingers: Option<FingerLimits>,
    /// Gravity acceleration in the base frame (m/s²).
    pub gravity_m_per_s2: Vector3<f64>,
}

fn check_finite(element: &str, field: &'static str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::InvalidValue {
            element: element.to_string(),
            field,
            value,
            expected: "a finite number",
        })
    }
}

fn pose_of(element: &str, p: &urdf_rs::Pose) -> Result<Pose, ModelError> {
    for (field, v) in [
        ("origin.x", p.xyz[0]),
        ("origin.y", p.xyz[1]),
        ("origin.z", p.xyz[2]),
        ("origin.roll", p.rpy[0]),
        ("origin.pitch", p.rpy[1]),
        ("origin.yaw", p.rpy[2]),
    ] {
        check_finite(element, field, v)?;
    }
    Ok(Pose::from_xyz_rpy(p.xyz.0, p.rpy.0))
}

fn inertia_of(link: &urdf_rs::Link) -> Result<Inertia, ModelError> {
    let name = format!("link `{}`", link.name);
    let i = &link.inertial;
    let m = check_finite(&name, "mass", i.mass.value)?;
    if m < 0.0 {
        return Err(ModelError::InvalidValue {
            element: name,
            field: "mass",
            value: m,
            expected: "a non-negative mass (kg)",
        });
    }
    let t = &i.inertia;
    for (field, v) in [
        ("ixx", t.ixx),
        ("iyy", t.iyy),
        ("izz", t.izz),
        ("ixy", t.ixy),
        ("ixz", t.ixz),
        ("iyz", t.iyz),
    ] {
        check_finite(&name, field, v)?;
    }
    let tensor = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    if m > 0.0 {
        // Physical consistency: positive semi-definite with the triangle inequality.
        let eig = tensor.symmetric_eigenvalues();
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        let tol = 1e-12;
        if eig.min() < -tol || a + b < c - tol || a + c < b - tol || b + c < a - tol {
            return Err(ModelError::InvalidValue {
                element: name,
                field: "inertia",
                value: eig.min(),
                expected: "a physically consistent inertia tensor (PSD, triangle inequality)",
            });
        }
    }
    let origin = pose_of(&name, &i.origin)?;
    let local = Inertia {
        mass_kg: m,
        com_m: Vector3::zeros(),
        inertia_com_kg_m2: tensor,
    };
    Ok(local.transformed(&origin))
}

impl Model {
    /// The embedded Panda with the Franka Hand, TCP as tip frame.
    pub fn panda() -> Result<Model, ModelError> {
        Model::from_urdf_str(PANDA_URDF, &LoadOptions::default())
    }

    /// The embedded Panda without the hand, flange (`panda_link8`) as tip frame.
    pub fn panda_arm_only() -> Result<Model, ModelError> {
        Model::from_urdf_str(PANDA_URDF, &LoadOptions::arm_only())
    }

    /// Parse and validate a URDF text.
    pub fn from_urdf_str(text: &str, options: &LoadOptions) -> Result<Model, ModelError> {
        let robot =
            urdf_rs::read_from_string(text).map_err(|e| ModelError::Parse(e.to_string()))?;
        Model::from_urdf(&robot, options)
    }

    /// Build the model from a parsed URDF.
    pub fn from_urdf(robot: &urdf_rs::Robot, options: &LoadOptions) -> Result<Model, ModelError> {
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(ModelError::Duplicate {
                    kind: "link",
                    name: l.name.clone(),
                });
            }
        }
        let mut joint_names = HashSet::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        for (ji, j) in robot.joints.iter().enumerate() {
            if !joint_names.insert(j.name.as_str()) {
                return Err(ModelError::Duplicate {
                    kind: "joint",
                    name: j.name.clone(),
                });
            }
            let find = |name: &str| {
                link_index
                    .get(name)
                    .copied()
                    .ok_or_else(|| ModelError::UnknownLink {
                        joint: j.name.clone(),
                        link: name.to_string(),
                    })
            };
            let p = find(&j.parent.link)?;
            let c = find(&j.child.link)?;
            if parent_joint[c].is_some() {
                return Err(ModelError::SeveralParents {
                    link: j.child.link.clone(),
                });
            }
            parent_joint[c] = Some(ji);
            children[p].push(ji);
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&i| parent_joint[i].is_none())
            .collect();
        let root = match roots.as_slice() {
            [] => return Err(ModelError::NoRoot),
            [r] => *r,
            many => {
                return Err(ModelError::SeveralRoots(
                    many.iter().map(|&i| robot.links[i].name.clone()).collect(),
                ));
            }
        };

        // Depth-first walk; every link gets the body it is rigidly attached to (None = base)
        // and its pose in that body's frame. A tree with one root and one parent per link
        // cannot have a cycle reaching the root, but unreachable cycles are caught below.
        struct Visit {
            link: usize,
            body: Option<usize>,
            pose_in_body: Pose,
        }
        let excluded: HashSet<&str> = options
            .exclude_subtrees
            .iter()
            .map(String::as_str)
            .collect();
        let mut stack = vec![Visit {
            link: root,
            body: None,
            pose_in_body: Pose::identity(),
        }];
        let mut placements: Vec<Pose> = Vec::new();
        let mut axes: Vec<Vector3<f64>> = Vec::new();
        let mut names: Vec<String> = Vec::new();
        let mut inertias: Vec<Inertia> = Vec::new();
        let mut q_min = Vec::new();
        let mut q_max = Vec::new();
        let mut v_max = Vec::new();
        let mut tau_max = Vec::new();
        let mut fingers: Option<FingerLimits> = None;
        let mut frame_of: HashMap<&str, (Option<usize>, Pose)> = HashMap::new();
        while let Some(Visit {
            link,
            body,
            pose_in_body,
        }) = stack.pop()
        {
            let l = &robot.links[link];
            frame_of.insert(l.name.as_str(), (body, pose_in_body));
            let inertia = inertia_of(l)?;
            if let Some(b) = body
                && inertia.mass_kg > 0.0
            {
                inertias[b] = inertias[b].combined(&inertia.transformed(&pose_in_body));
            }
            for &ji in &children[link] {
                let j = &robot.joints[ji];
                let child = link_index[j.child.link.as_str()];
                if excluded.contains(j.child.link.as_str()) {
                    continue;
                }
                let jname = format!("joint `{}`", j.name);
                let origin = pose_of(&jname, &j.origin)?;
                match j.joint_type {
                    JointType::Fixed | JointType::Prismatic => {
                        if j.joint_type == JointType::Prismatic {
                            // Gripper finger: locked at its zero position for the dynamics
                            // (two symmetric fingers keep their joint CoM fixed anyway).
                            let upper = check_finite(&jname, "limit.upper", j.limit.upper)?;
                            let lower = check_finite(&jname, "limit.lower", j.limit.lower)?;
                            let vel = check_finite(&jname, "limit.velocity", j.limit.velocity)?;
                            if upper < lower || vel <= 0.0 {
                                return Err(ModelError::InvalidValue {
                                    element: jname,
                                    field: "limit",
                                    value: upper - lower,
                                    expected: "upper >= lower and velocity > 0",
                                });
                            }
                            fingers = Some(FingerLimits {
                                max_opening_m: upper,
                                speed_m_per_s: vel,
                            });
                        }
                        stack.push(Visit {
                            link: child,
                            body,
                            pose_in_body: pose_in_body.compose(&origin),
                        });
                    }
                    JointType::Revolute | JointType::Continuous => {
                        let expected_parent = names.len().checked_sub(1);
                        if body != expected_parent {
                            return Err(ModelError::Branch {
                                joint: j.name.clone(),
                                parent: l.name.clone(),
                            });
                        }
                        let a = Vector3::from(j.axis.xyz.0);
                        for (k, f) in ["axis.x", "axis.y", "axis.z"].into_iter().enumerate() {
                            check_finite(&jname, f, a[k])?;
                        }
                        if a.norm() < 1e-9 {
                            return Err(ModelError::InvalidValue {
                                element: jname,
                                field: "axis",
                                value: a.norm(),
                                expected: "a non-zero axis",
                            });
                        }
                        let (lo, hi) = if j.joint_type == JointType::Continuous {
                            (f64::NEG_INFINITY, f64::INFINITY)
                        } else {
                            let lo = check_finite(&jname, "limit.lower", j.limit.lower)?;
                            let hi = check_finite(&jname, "limit.upper", j.limit.upper)?;
                            if lo >= hi {
                                return Err(ModelError::InvalidValue {
                                    element: jname,
                                    field: "limit.upper",
                                    value: hi,
                                    expected: "upper > lower",
                                });
                            }
                            (lo, hi)
                        };
                        let vel = check_finite(&jname, "limit.velocity", j.limit.velocity)?;
                        let eff = check_finite(&jname, "limit.effort", j.limit.effort)?;
                        if vel <= 0.0 || eff <= 0.0 {
                            return Err(ModelError::InvalidValue {
                                element: jname,
                                field: if vel <= 0.0 {
                                    "limit.velocity"
                                } else {
                                    "limit.effort"
                                },
                                value: if vel <= 0.0 { vel } else { eff },
                                expected: "a positive limit",
                            });
                        }
                        placements.push(pose_in_body.compose(&origin));
                        axes.push(a.normalize());
                        names.push(j.name.clone());
                        inertias.push(Inertia::zero());
                        q_min.push(lo);
                        q_max.push(hi);
                        v_max.push(vel);
                        tau_max.push(eff);
                        stack.push(Visit {
                            link: child,
                            body: Some(names.len() - 1),
                            pose_in_body: Pose::identity(),
                        });
                    }
                    ref other => {
                        return Err(ModelError::UnsupportedJoint {
                            joint: j.name.clone(),
                            kind: format!("{other:?}").to_lowercase(),
                        });
                    }
                }
            }
        }
        if names.len() != NJ {
            return Err(ModelError::JointCount {
                found: names.len(),
                expected: NJ,
            });
        }
        let (tip_body, tip_placement) =
            *frame_of
                .get(options.tip_frame.as_str())
                .ok_or_else(|| ModelError::MissingFrame {
                    frame: options.tip_frame.clone(),
                })?;
        if tip_body != Some(NJ - 1) {
            return Err(ModelError::FrameNotOnLastBody {
                frame: options.tip_frame.clone(),
            });
        }
        let arr = |v: &[Pose]| -> [Pose; NJ] { std::array::from_fn(|i| v[i]) };
        Ok(Model {
            name: robot.name.clone(),
            joint_names: std::array::from_fn(|i| names[i].clone()),
            joint_placement: arr(&placements),
            joint_axis: std::array::from_fn(|i| axes[i]),
            body_inertia: std::array::from_fn(|i| inertias[i]),
            tip_frame: options.tip_frame.clone(),
            tip_placement,
            q_min_rad: Vector7::from_column_slice(&q_min),
            q_max_rad: Vector7::from_column_slice(&q_max),
            v_max_rad_per_s: Vector7::from_column_slice(&v_max),
            tau_max_nm: Vector7::from_column_slice(&tau_max),
            fingers,
            gravity_m_per_s2: Vector3::new(0.0, 0.0, -GRAVITY_M_PER_S2),
        })
    }

    /// This model with a payload rigidly attached at the tip (inertia given in the tip
    /// frame), e.g. a grasped object. Called on grasp events, not per tick.
    pub fn with_payload(&self, payload_in_tip: &Inertia) -> Model {
        let mut m = self.clone();
        let last = NJ - 1;
        m.body_inertia[last] =
            m.body_inertia[last].combined(&payload_in_tip.transformed(&self.tip_placement));
        m
    }

    /// Total mass of the moving bodies (kg).
    pub fn moving_mass_kg(&self) -> f64 {
        self.body_inertia.iter().map(|b| b.mass_kg).sum()
    }

    /// Clamp a configuration into the joint position limits.
    pub fn clamp_configuration(&self, q: &Vector7) -> Vector7 {
        q.zip_zip_map(&self.q_min_rad, &self.q_max_rad, |x, lo, hi| {
            x.clamp(lo, hi)
        })
    }

    /// The usual "home" configuration `[0, −π/4, 0, −3π/4, 0, π/2, π/4]`.
    pub fn home_configuration() -> Vector7 {
        use std::f64::consts::PI;
        Vector7::from_column_slice(&[
            0.0,
            -PI / 4.0,
            0.0,
            -3.0 * PI / 4.0,
            0.0,
            PI / 2.0,
            PI / 4.0,
        ])
    }
}
