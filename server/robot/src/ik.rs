//! Inverse kinematics for start poses: damped least squares on the TCP pose error, with a
//! null-space pull towards the seed posture and joint limits respected. Not a per-tick path
//! (scenarios call it once), but it allocates nothing either.

use nalgebra::{Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::Vector7;
use crate::data::Data;
use crate::kinematics::kinematics_and_jacobian;
use crate::model::Model;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IkConfig {
    pub max_iterations: usize,
    /// DLS damping λ (m / rad).
    pub damping: f64,
    pub tolerance_m: f64,
    pub tolerance_rad: f64,
    /// Largest joint step per iteration (rad).
    pub max_step_rad: f64,
    /// Pull towards the seed posture in the null space (per iteration, fraction).
    pub posture_gain: f64,
    /// Keep this far inside the joint limits (rad).
    pub limit_margin_rad: f64,
}

impl Default for IkConfig {
    fn default() -> Self {
        IkConfig {
            max_iterations: 500,
            damping: 0.02,
            tolerance_m: 1e-6,
            tolerance_rad: 1e-5,
            max_step_rad: 0.2,
            posture_gain: 0.05,
            limit_margin_rad: 0.02,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    #[error("IK input {what} is not finite")]
    NonFinite { what: &'static str },
    #[error(
        "IK did not converge after {iterations} iterations: position error {position_error_m:.2e} m, orientation error {orientation_error_rad:.2e} rad (target unreachable?)"
    )]
    NotConverged {
        iterations: usize,
        position_error_m: f64,
        orientation_error_rad: f64,
    },
}

/// Pose error [p_target − p; rotation vector of R_target Rᵀ] at the current kinematics.
fn pose_error(
    data: &Data,
    target_pos_m: &Vector3<f64>,
    target_rot: &UnitQuaternion<f64>,
) -> Vector6<f64> {
    let r = target_rot.to_rotation_matrix()
        * Rotation3::from_matrix_unchecked(data.tip_rot.transpose());
    let rv = UnitQuaternion::from_rotation_matrix(&r).scaled_axis();
    let dp = target_pos_m - data.tip_pos_m;
    Vector6::new(dp.x, dp.y, dp.z, rv.x, rv.y, rv.z)
}

/// A configuration placing the TCP at `target_pos_m` with `target_rot`, starting from
/// `q_seed` (rad).
pub fn solve_tcp_pose(
    model: &Model,
    data: &mut Data,
    target_pos_m: &Vector3<f64>,
    target_rot: &UnitQuaternion<f64>,
    q_seed: &Vector7,
    config: &IkConfig,
) -> Result<Vector7, IkError> {
    if !target_pos_m.iter().all(|x| x.is_finite()) {
        return Err(IkError::NonFinite {
            what: "target position",
        });
    }
    if !target_rot.coords.iter().all(|x| x.is_finite()) {
        return Err(IkError::NonFinite {
            what: "target orientation",
        });
    }
    if !q_seed.iter().all(|x| x.is_finite()) {
        return Err(IkError::NonFinite {
            what: "seed configuration",
        });
    }
    let margin = Vector7::repeat(config.limit_margin_rad);
    let lo = model.q_min_rad + margin;
    let hi = model.q_max_rad - margin;
    let clamp = |q: &Vector7| q.zip_zip_map(&lo, &hi, |x, l, h| x.clamp(l, h));
    let posture = clamp(q_seed);
    let mut q = posture;
    let mut err = Vector6::zeros();
    for _ in 0..config.max_iterations {
        kinematics_and_jacobian(model, data, &q);
        err = pose_error(data, target_pos_m, target_rot);
        let ep = err.fixed_rows::<3>(0).norm();
        let er = err.fixed_rows::<3>(3).norm();
        if ep <= config.tolerance_m && er <= config.tolerance_rad {
            return Ok(q);
        }
        let j = data.jacobian;
        let a = j * j.transpose() + Matrix6::identity() * (config.damping * config.damping);
        let Some(ch) = a.cholesky() else { break };
        let mut dq = j.transpose() * ch.solve(&err);
        // The damped projector leaks, so the posture pull only shapes the approach and is
        // dropped near the target, where it would bias the solution.
        if ep + er > 1e-3 {
            let y = (posture - q) * config.posture_gain;
            dq += y - j.transpose() * ch.solve(&(j * y));
        }
        let n = dq.amax();
        if n > config.max_step_rad {
            dq *= config.max_step_rad / n;
        }
        q = clamp(&(q + dq));
    }
    Err(IkError::NotConverged {
        iterations: config.max_iterations,
        position_error_m: err.fixed_rows::<3>(0).norm(),
        orientation_error_rad: err.fixed_rows::<3>(3).norm(),
    })
}
