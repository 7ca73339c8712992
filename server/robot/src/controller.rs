//! The passive-DS impedance controller as the authors ran it on the Panda (CONTROLLER.md §2,
//! Kronander & Billard 2016, plain law without energy tank), plus a "teach" mode.
//!
//! Per tick: EE twist from J q̇; linear passive DS F = −D(ẋ_d)(ẋ − ẋ_d) with
//! D = λ2 I + (λ1 − λ2) e1 e1ᵀ; orientation DS towards a settable desired orientation and the
//! angular passive DS; τ_task = Jᵀ[F; M]; null-space posture term through a damped
//! pseudo-inverse projector; Coriolis compensation; then libfranka's low-pass, the torque-rate
//! saturation of the command sent, libfranka's rate limiter and the τ_max clamp (see
//! [`Controller`] for the order and for when the dynamical systems are suspended). Output is
//! the commanded torque *without* gravity: the robot (here [`crate::Sim`]) adds g(q) itself, as
//! the FCI does.
//! Owns the control law and its filter state; must not integrate dynamics.

use nalgebra::{Matrix3, Quaternion, Rotation3, SMatrix, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::data::Data;
use crate::dynamics::{body_inertias_from_kinematics, rnea_from_kinematics, solve_spd};
use crate::kinematics::kinematics_and_jacobian;
use crate::model::Model;
use crate::torque_filter::{clamp_abs, limit_step, lowpass, lowpass_gain};
use crate::{NJ, Vector7};

/// Gains and limits; defaults are the values of the authors' Franka configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Control period (s).
    pub dt_s: f64,
    /// λ1: damping along the desired velocity (N·s/m).
    pub linear_damping_along_n_s_per_m: f64,
    /// λ2: damping orthogonal to it (N·s/m).
    pub linear_damping_orthogonal_n_s_per_m: f64,
    /// Below this ‖ẋ_d‖ the direction is undefined and D = `hold_damping` · I.
    pub zero_velocity_threshold_m_per_s: f64,
    /// Isotropic damping when ‖ẋ_d‖ is below the threshold (N·s/m). The real controller uses
    /// 0.1 and relies on joint friction to stand still; the simulator has no friction, so the
    /// default is λ2, which holds the arm. Set 0.1 to reproduce the real code exactly.
    pub hold_damping_n_s_per_m: f64,
    /// Angular damping eigenvalue (N·m·s/rad).
    pub angular_damping_nm_s_per_rad: f64,
    /// Orientation DS gain k_ori (1/s) and clip of the quaternion error ‖w‖.
    pub orientation_gain_per_s: f64,
    pub orientation_error_clip: f64,
    /// k_ns and the per-joint scale (the authors' hard-coded "museum" setting).
    pub nullspace_stiffness: f64,
    pub nullspace_joint_scale: [f64; NJ],
    /// Posture target q_ns (rad); `None` = the configuration at controller start.
    pub nullspace_posture_rad: Option<[f64; NJ]>,
    /// Damping of the pseudo-inverse (Jᵀ)⁺ used in the null-space projector.
    pub pseudo_inverse_damping: f64,
    /// Add C(q, q̇) q̇ to the command.
    pub coriolis_compensation: bool,
    /// Controller-side saturation of the change per tick of the torque sent (N·m).
    pub torque_rate_limit_nm_per_tick: f64,
    /// Apply that saturation after libfranka's low-pass, to the command sent (default), or
    /// before it, as franka_ros does (see [`Controller`]).
    pub saturate_after_lowpass: bool,
    /// libfranka low-pass cutoff (Hz); ≤ 0 disables the filter.
    pub lowpass_cutoff_hz: f64,
    /// libfranka `limitRate` bound (N·m/s).
    pub max_torque_rate_nm_per_s: f64,
    /// Per-joint torque limit (N·m).
    pub torque_limit_nm: [f64; NJ],
    /// When the torque path lags the law by more than this on any joint (N·m: the rate
    /// limits cannot follow), the law suspends its dynamical systems (linear and angular) and
    /// only damps, until the path has caught up; ≤ 0 never suspends. See [`Controller`].
    pub suspend_lag_nm: f64,
    /// How fast the dynamical systems are suspended (s from full to none) and resumed (s).
    pub suspend_s: f64,
    pub resume_s: f64,
    /// Teach mode: joint damping (N·m·s/rad), gravity compensation only otherwise.
    pub teach_joint_damping_nm_s_per_rad: [f64; NJ],
    /// Teach mode: light TCP damping (N·s/m) so a released arm stops within about a second.
    pub teach_linear_damping_n_s_per_m: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            dt_s: 1e-3,
            linear_damping_along_n_s_per_m: 150.0,
            linear_damping_orthogonal_n_s_per_m: 150.0,
            zero_velocity_threshold_m_per_s: 1e-5,
            hold_damping_n_s_per_m: 150.0,
            angular_damping_nm_s_per_rad: 5.0,
            orientation_gain_per_s: 10.0,
            orientation_error_clip: 0.3,
            nullspace_stiffness: 0.25,
            nullspace_joint_scale: [1e-4, 0.1, 5.0, 1e-4, 1e-4, 1e-4, 1e-4],
            nullspace_posture_rad: None,
            pseudo_inverse_damping: 0.2,
            coriolis_compensation: true,
            torque_rate_limit_nm_per_tick: 1.0,
            saturate_after_lowpass: true,
            lowpass_cutoff_hz: 100.0,
            max_torque_rate_nm_per_s: 1000.0 - 1e-3,
            torque_limit_nm: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0],
            suspend_lag_nm: 5.0,
            suspend_s: 0.02,
            resume_s: 0.1,
            teach_joint_damping_nm_s_per_rad: [3.0, 3.0, 3.0, 3.0, 1.0, 1.0, 1.0],
            teach_linear_damping_n_s_per_m: 15.0,
        }
    }
}

/// A configuration value that cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("controller config: {field} = {value} is invalid, expected {expected}")]
pub struct ConfigError {
    pub field: &'static str,
    pub value: f64,
    pub expected: &'static str,
}

impl ControllerConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let non_neg = |field, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(ConfigError {
                    field,
                    value,
                    expected: "a finite value >= 0",
                })
            }
        };
        if !(self.dt_s.is_finite() && self.dt_s > 0.0) {
            return Err(ConfigError {
                field: "dt_s",
                value: self.dt_s,
                expected: "a positive period",
            });
        }
        non_neg(
            "linear_damping_along_n_s_per_m",
            self.linear_damping_along_n_s_per_m,
        )?;
        non_neg(
            "linear_damping_orthogonal_n_s_per_m",
            self.linear_damping_orthogonal_n_s_per_m,
        )?;
        non_neg(
            "zero_velocity_threshold_m_per_s",
            self.zero_velocity_threshold_m_per_s,
        )?;
        non_neg("hold_damping_n_s_per_m", self.hold_damping_n_s_per_m)?;
        non_neg(
            "angular_damping_nm_s_per_rad",
            self.angular_damping_nm_s_per_rad,
        )?;
        non_neg("orientation_gain_per_s", self.orientation_gain_per_s)?;
        non_neg("orientation_error_clip", self.orientation_error_clip)?;
        non_neg("nullspace_stiffness", self.nullspace_stiffness)?;
        non_neg("pseudo_inverse_damping", self.pseudo_inverse_damping)?;
        non_neg(
            "torque_rate_limit_nm_per_tick",
            self.torque_rate_limit_nm_per_tick,
        )?;
        non_neg("max_torque_rate_nm_per_s", self.max_torque_rate_nm_per_s)?;
        for (field, value) in [("suspend_s", self.suspend_s), ("resume_s", self.resume_s)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError {
                    field,
                    value,
                    expected: "a positive duration",
                });
            }
        }
        if !self.suspend_lag_nm.is_finite() {
            return Err(ConfigError {
                field: "suspend_lag_nm",
                value: self.suspend_lag_nm,
                expected: "a finite value",
            });
        }
        non_neg(
            "teach_linear_damping_n_s_per_m",
            self.teach_linear_damping_n_s_per_m,
        )?;
        if !self.lowpass_cutoff_hz.is_finite() {
            return Err(ConfigError {
                field: "lowpass_cutoff_hz",
                value: self.lowpass_cutoff_hz,
                expected: "a finite value",
            });
        }
        for i in 0..NJ {
            non_neg("nullspace_joint_scale", self.nullspace_joint_scale[i])?;
            non_neg("torque_limit_nm", self.torque_limit_nm[i])?;
            non_neg(
                "teach_joint_damping_nm_s_per_rad",
                self.teach_joint_damping_nm_s_per_rad[i],
            )?;
            if let Some(p) = self.nullspace_posture_rad
                && !p[i].is_finite()
            {
                return Err(ConfigError {
                    field: "nullspace_posture_rad",
                    value: p[i],
                    expected: "finite joint angles",
                });
            }
        }
        Ok(())
    }
}

/// Which law runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Passive-DS impedance control tracking `xdot_ref`.
    #[default]
    Impedance,
    /// Gravity compensation (done by the robot) and light joint damping: hand guiding.
    Teach,
    /// Hand guiding of the position as [`Mode::Teach`], the tool orientation held by the
    /// orientation DS and the angular passive DS at the desired orientation (teach mode with a
    /// tool orientation the teacher sets).
    TeachOriented,
}

/// One tick's input from the motion planner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    pub mode: Mode,
    /// Desired TCP linear velocity ẋ_ref in the base frame (m/s).
    pub xdot_ref_m_per_s: Vector3<f64>,
    /// Planner-scheduled damping (λ1 = λ2 = this, N·s/m), as the real controller accepts.
    pub damping_override_n_s_per_m: Option<f64>,
}

impl Command {
    pub fn velocity(xdot_ref_m_per_s: Vector3<f64>) -> Self {
        Command {
            mode: Mode::Impedance,
            xdot_ref_m_per_s,
            damping_override_n_s_per_m: None,
        }
    }

    pub fn hold() -> Self {
        Command::velocity(Vector3::zeros())
    }

    pub fn teach() -> Self {
        Command {
            mode: Mode::Teach,
            xdot_ref_m_per_s: Vector3::zeros(),
            damping_override_n_s_per_m: None,
        }
    }

    /// [`Mode::TeachOriented`]: hand guiding, the tool held at the desired orientation.
    pub fn teach_oriented() -> Self {
        Command {
            mode: Mode::TeachOriented,
            ..Command::teach()
        }
    }
}

/// A command the controller refuses (non-finite or negative values).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum CommandError {
    #[error("command: xdot_ref component {axis} = {value} is not finite")]
    NonFiniteVelocity { axis: usize, value: f64 },
    #[error("command: damping override {0} must be finite and >= 0 N·s/m")]
    BadDamping(f64),
    #[error("robot state is not finite (q or q̇ contains NaN/inf)")]
    NonFiniteState,
}

/// Terms of the last tick, for logging and tests.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerTerms {
    pub force_n: Vector3<f64>,
    pub moment_nm: Vector3<f64>,
    pub omega_d_rad_per_s: Vector3<f64>,
    /// Command before the rate limits and filter (N·m).
    pub tau_raw_nm: Vector7,
    /// Share of the dynamical systems (ẋ_d, ω_d) in the law: 1 normally, down to 0 while the
    /// torque path lags the law ([`ControllerConfig::suspend_lag_nm`]).
    pub ds_share: f64,
}

/// The TCP pointing straight down (tool z = −z base), x along base x: the wiping pose.
pub fn tool_down_orientation() -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_diagonal(
        &Vector3::new(1.0, -1.0, -1.0),
    )))
}

/// Controller state: desired orientation, posture target, last commanded torque, and the
/// share of the dynamical systems in the law.
///
/// **The torque path, and where it departs from the authors' code.** franka_ros saturates
/// the law's torque change at 1 N·m per tick against the last command (CONTROLLER.md §2.9),
/// and libfranka then low-passes at 100 Hz and applies `limitRate` (§2.10). In that order the
/// low-pass scales every saturated step by g = 0.386, so the command moves at most 386 N·m/s,
/// 2.6 times below the Panda's dτ_max (1000 N·m/s) the saturation is there to respect. Here
/// the saturation bounds the change of the command sent, after the low-pass: it moves at up
/// to 1 N·m per tick ([`ControllerConfig::saturate_after_lowpass`]; false is franka_ros's
/// order). The difference matters after a hard push: the torque that resisted the
/// push must unwind when it ends, and at 386 N·m/s it took about 85 ms, long enough to throw
/// the released arm the other way into the board (whiteboard dense seed 1 000 001: 2.2 m/s,
/// 4 cm into the board after a 42 N push; now 0.25 m/s, no contact).
///
/// **Why the dynamical systems are suspended while the torque path lags.** After a hard push
/// the law asks for torque changes far beyond what the path can deliver, and the path then
/// acts as a delay that grows with the amplitude. Damping alone stays stable behind such a
/// delay (the command slides onto the law's), but the position feedback of the dynamical
/// systems (ẋ_d(x), ω_d(R), and the safety barriers in ẋ_d) turns it into a limit cycle that
/// feeds itself: on whiteboard soak seed 283 the arm swung at the joints' speed limits for
/// 8 s after a 53 N push, the law dissipating 300-430 J/s and the lagging path putting the
/// same back (`tests/push_recovery.rs` keeps that energy ledger). That figure was taken under
/// the simulator's old per-joint speed clamp, which added energy of its own; with the
/// energy-consistent limits ([`crate::limits`]) the authors' law still gains net energy from
/// the lagging path after that push (+11.6 J) but settles within about 1.5 s. So while any joint's sent
/// torque lags the law's by more than [`ControllerConfig::suspend_lag_nm`], the law only
/// damps (the reference velocity and ω_d are scaled down to 0 within `suspend_s`); once the
/// path has caught up they come back within `resume_s`. In tracking the lag stays below the
/// threshold and the law is the authors' exactly.
#[derive(Clone, Debug)]
pub struct Controller {
    config: ControllerConfig,
    lowpass_gain: f64,
    desired_orientation: UnitQuaternion<f64>,
    nullspace_posture: Vector7,
    tau_prev: Vector7,
    terms: ControllerTerms,
    /// Share of the dynamical systems in the law (1 = the authors' law).
    ds_share: f64,
}

impl Controller {
    /// New controller; `q_start` is the posture target unless the config names one.
    pub fn new(config: ControllerConfig, q_start: &Vector7) -> Result<Controller, ConfigError> {
        config.validate()?;
        let posture = config
            .nullspace_posture_rad
            .map(|p| Vector7::from_column_slice(&p))
            .unwrap_or(*q_start);
        Ok(Controller {
            lowpass_gain: lowpass_gain(config.dt_s, config.lowpass_cutoff_hz),
            config,
            desired_orientation: tool_down_orientation(),
            nullspace_posture: posture,
            tau_prev: Vector7::zeros(),
            terms: ControllerTerms {
                ds_share: 1.0,
                ..ControllerTerms::default()
            },
            ds_share: 1.0,
        })
    }

    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    pub fn set_desired_orientation(&mut self, orientation: UnitQuaternion<f64>) {
        self.desired_orientation = orientation;
    }

    pub fn desired_orientation(&self) -> UnitQuaternion<f64> {
        self.desired_orientation
    }

    pub fn set_nullspace_posture(&mut self, q: &Vector7) {
        self.nullspace_posture = *q;
    }

    /// Forget the torque history (the first command after a reset starts from 0, as the FCI
    /// requires).
    pub fn reset(&mut self) {
        self.tau_prev = Vector7::zeros();
        self.ds_share = 1.0;
        self.terms = ControllerTerms {
            ds_share: 1.0,
            ..ControllerTerms::default()
        };
    }

    /// The last commanded torque (N·m, without gravity).
    pub fn last_torque_nm(&self) -> &Vector7 {
        &self.tau_prev
    }

    pub fn terms(&self) -> &ControllerTerms {
        &self.terms
    }

    /// Angular-velocity command of the orientation DS for the current TCP rotation.
    fn orientation_ds(&self, tip_rot: &Matrix3<f64>) -> Vector3<f64> {
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*tip_rot))
            .into_inner();
        let mut qd = self.desired_orientation.into_inner();
        let mut dot = q.coords.dot(&qd.coords);
        if dot < 0.0 {
            qd = -qd;
            dot = -dot;
        }
        // slerp(q, q_d, 0.5)
        let half = if dot > 0.9995 {
            let l = (q.coords + qd.coords) * 0.5;
            Quaternion::from(l / l.norm())
        } else {
            let theta = dot.clamp(-1.0, 1.0).acos();
            let s = (0.5 * theta).sin() / theta.sin();
            Quaternion::from((q.coords + qd.coords) * s)
        };
        let dq = Quaternion::from(half.coords - q.coords);
        let mut w = (dq * q.conjugate()).imag();
        let clip = self.config.orientation_error_clip;
        let n = w.norm();
        if n > clip {
            w *= clip / n;
        }
        let k = self.config.orientation_gain_per_s;
        let shape = (-(0.5 / (4.0 * clip * clip).max(1e-12)) * w.norm_squared()).exp();
        w * (2.0 * k * (1.0 + shape))
    }

    /// One control tick: commanded joint torque (N·m, without gravity) for state (q, q̇).
    /// Uses `data` as workspace (its kinematics end up at `q`).
    pub fn step(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &Vector7,
        v: &Vector7,
        cmd: &Command,
    ) -> Result<Vector7, CommandError> {
        if !q.iter().all(|x| x.is_finite()) {
            return Err(CommandError::NonFiniteState);
        }
        kinematics_and_jacobian(model, data, q);
        self.step_from_kinematics(model, data, q, v, cmd)
    }

    /// [`Controller::step`] when `data` already holds the forward kinematics and tip
    /// Jacobian at `q` (the simulator keeps them current), saving one FK pass per tick.
    pub fn step_from_kinematics(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &Vector7,
        v: &Vector7,
        cmd: &Command,
    ) -> Result<Vector7, CommandError> {
        let coriolis = if self.config.coriolis_compensation {
            body_inertias_from_kinematics(model, data);
            rnea_from_kinematics(model, data, v, &Vector7::zeros(), &Vector3::zeros());
            data.tau_nm
        } else {
            Vector7::zeros()
        };
        self.step_with_coriolis(data, q, v, cmd, &coriolis)
    }

    /// [`Controller::step_from_kinematics`] with C(q, q̇) q̇ already known (the plant's first
    /// RK4 stage computes it at the same state, [`crate::Sim::prepare_step`]); `data` is only
    /// read. Ignored when `coriolis_compensation` is off.
    pub fn step_with_coriolis(
        &mut self,
        data: &Data,
        q: &Vector7,
        v: &Vector7,
        cmd: &Command,
        coriolis_nm: &Vector7,
    ) -> Result<Vector7, CommandError> {
        for (axis, value) in cmd.xdot_ref_m_per_s.iter().enumerate() {
            if !value.is_finite() {
                return Err(CommandError::NonFiniteVelocity {
                    axis,
                    value: *value,
                });
            }
        }
        if let Some(d) = cmd.damping_override_n_s_per_m
            && !(d.is_finite() && d >= 0.0)
        {
            return Err(CommandError::BadDamping(d));
        }
        if !(q.iter().all(|x| x.is_finite()) && v.iter().all(|x| x.is_finite())) {
            return Err(CommandError::NonFiniteState);
        }
        let c = &self.config;
        let coriolis = if c.coriolis_compensation {
            *coriolis_nm
        } else {
            Vector7::zeros()
        };
        let j = data.jacobian;
        let twist: Vector6<f64> = j * v;
        let lin_v = twist.fixed_rows::<3>(0).into_owned();
        let ang_v = twist.fixed_rows::<3>(3).into_owned();

        let tau_raw = match cmd.mode {
            Mode::Teach | Mode::TeachOriented => {
                self.terms.force_n = Vector3::zeros();
                self.terms.moment_nm = Vector3::zeros();
                self.terms.omega_d_rad_per_s = Vector3::zeros();
                let mut wrench = Vector6::zeros();
                wrench
                    .fixed_rows_mut::<3>(0)
                    .copy_from(&(-lin_v * c.teach_linear_damping_n_s_per_m));
                if cmd.mode == Mode::TeachOriented {
                    let omega_d = self.orientation_ds(&data.tip_rot);
                    let moment = (omega_d - ang_v) * c.angular_damping_nm_s_per_rad;
                    wrench.fixed_rows_mut::<3>(3).copy_from(&moment);
                    self.terms.moment_nm = moment;
                    self.terms.omega_d_rad_per_s = omega_d;
                }
                coriolis
                    - Vector7::from_column_slice(&c.teach_joint_damping_nm_s_per_rad)
                        .component_mul(v)
                    + j.transpose() * wrench
            }
            Mode::Impedance => {
                let xd = cmd.xdot_ref_m_per_s;
                let share = self.ds_share;
                let speed = xd.norm();
                let force = if speed < c.zero_velocity_threshold_m_per_s {
                    -lin_v * c.hold_damping_n_s_per_m
                } else {
                    let (l1, l2) = match cmd.damping_override_n_s_per_m {
                        Some(d) => (d, d),
                        None => (
                            c.linear_damping_along_n_s_per_m,
                            c.linear_damping_orthogonal_n_s_per_m,
                        ),
                    };
                    let e1 = xd / speed;
                    let err = lin_v - xd * share;
                    // D (ẋ − ẋ_d) with D = λ2 I + (λ1 − λ2) e1 e1ᵀ.
                    -(err * l2 + e1 * ((l1 - l2) * e1.dot(&err)))
                };
                let omega_d = self.orientation_ds(&data.tip_rot) * share;
                let la = c.angular_damping_nm_s_per_rad;
                let moment = (omega_d - ang_v) * la;
                let mut wrench = Vector6::zeros();
                wrench.fixed_rows_mut::<3>(0).copy_from(&force);
                wrench.fixed_rows_mut::<3>(3).copy_from(&moment);
                let tau_task = j.transpose() * wrench;

                // Null space: y − Jᵀ (J Jᵀ + λ² I)⁻¹ J y, y = K (q_ns − q) − 2√k q̇.
                let k = c.nullspace_stiffness;
                let stiff = Vector7::from_column_slice(&c.nullspace_joint_scale) * k;
                let y = stiff.component_mul(&(self.nullspace_posture - q)) - v * (2.0 * k.sqrt());
                let lam2 = c.pseudo_inverse_damping * c.pseudo_inverse_damping;
                let jjt: SMatrix<f64, 6, 6> =
                    j * j.transpose() + SMatrix::<f64, 6, 6>::identity() * lam2;
                let tau_ns = match solve_spd(&jjt, &(j * y)) {
                    Some(x) => y - j.transpose() * x,
                    None => Vector7::zeros(),
                };
                self.terms.force_n = force;
                self.terms.moment_nm = moment;
                self.terms.omega_d_rad_per_s = omega_d;
                tau_task + tau_ns + coriolis
            }
        };
        self.terms.tau_raw_nm = tau_raw;
        self.terms.ds_share = self.ds_share;
        // The lag of the path behind the law decides the next tick's share ([`Controller`]).
        if c.suspend_lag_nm > 0.0 {
            let lag = (tau_raw - self.tau_prev).amax();
            self.ds_share = if lag > c.suspend_lag_nm {
                (self.ds_share - c.dt_s / c.suspend_s).max(0.0)
            } else {
                (self.ds_share + c.dt_s / c.resume_s).min(1.0)
            };
        }
        let limit = Vector7::from_column_slice(&c.torque_limit_nm);
        // libfranka's low-pass and the saturation of the change sent (or the other way round,
        // as franka_ros), then `limitRate` ([`Controller`]).
        let mut tau = if c.saturate_after_lowpass {
            let t = lowpass(&self.tau_prev, &tau_raw, self.lowpass_gain);
            limit_step(&self.tau_prev, &t, c.torque_rate_limit_nm_per_tick)
        } else {
            let t = limit_step(&self.tau_prev, &tau_raw, c.torque_rate_limit_nm_per_tick);
            lowpass(&self.tau_prev, &t, self.lowpass_gain)
        };
        tau = limit_step(&self.tau_prev, &tau, c.max_torque_rate_nm_per_s * c.dt_s);
        tau = clamp_abs(&tau, &limit);
        self.tau_prev = tau;
        Ok(tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tool_down_is_rx_pi() {
        let r = tool_down_orientation().to_rotation_matrix().into_inner();
        assert!((r * Vector3::z() + Vector3::z()).norm() < 1e-12);
        assert!((r * Vector3::x() - Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn orientation_ds_is_about_ten_times_the_small_rotation_error() {
        let ctl = Controller::new(ControllerConfig::default(), &Vector7::zeros()).unwrap();
        // Current orientation = desired rotated by −0.02 rad about base z: ω_d ≈ +0.2 z.
        let err = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -0.02);
        let current = (err * ctl.desired_orientation())
            .to_rotation_matrix()
            .into_inner();
        let w = ctl.orientation_ds(&current);
        assert!((w - Vector3::new(0.0, 0.0, 0.2)).norm() < 2e-3, "{w}");
    }

    #[test]
    fn linear_force_uses_d_from_the_desired_direction() {
        let model = Model::panda().unwrap();
        let mut data = Data::new();
        let config = ControllerConfig {
            linear_damping_along_n_s_per_m: 150.0,
            linear_damping_orthogonal_n_s_per_m: 60.0,
            ..ControllerConfig::default()
        };
        let q = Model::home_configuration();
        let v = Vector7::from_column_slice(&[0.1, -0.2, 0.05, 0.3, -0.1, 0.2, 0.15]);
        let mut ctl = Controller::new(config, &q).unwrap();
        let xd = Vector3::new(0.08, -0.06, 0.02);
        ctl.step(&model, &mut data, &q, &v, &Command::velocity(xd))
            .unwrap();
        let lin_v = (data.jacobian * v).fixed_rows::<3>(0).into_owned();
        // D = Q diag(λ1, λ2, λ2) Qᵀ with an explicit orthonormal basis (Gram–Schmidt).
        let e1 = xd.normalize();
        let e2 = (Vector3::x() - e1 * e1.x).normalize();
        let e3 = e1.cross(&e2);
        let qm = Matrix3::from_columns(&[e1, e2, e3]);
        let d = qm * Matrix3::from_diagonal(&Vector3::new(150.0, 60.0, 60.0)) * qm.transpose();
        let want = -d * (lin_v - xd);
        assert!(
            (ctl.terms().force_n - want).norm() < 1e-9,
            "{} vs {want}",
            ctl.terms().force_n
        );
        // Below the threshold: isotropic hold damping.
        ctl.step(
            &model,
            &mut data,
            &q,
            &v,
            &Command::velocity(Vector3::new(1e-6, 0.0, 0.0)),
        )
        .unwrap();
        let want = -lin_v * ctl.config().hold_damping_n_s_per_m;
        assert!((ctl.terms().force_n - want).norm() < 1e-9);
        // Bad commands are refused with what is wrong.
        let bad = Command::velocity(Vector3::new(0.0, f64::NAN, 0.0));
        assert!(matches!(
            ctl.step(&model, &mut data, &q, &v, &bad),
            Err(CommandError::NonFiniteVelocity { axis: 1, .. })
        ));
    }

    #[test]
    fn torque_path_limits_rate_and_magnitude() {
        // A huge demanded torque: the output ramps by at most 1 N·m per tick and never
        // exceeds τ_max.
        let model = Model::panda().unwrap();
        let mut data = Data::new();
        let q = Model::home_configuration();
        let mut ctl = Controller::new(ControllerConfig::default(), &q).unwrap();
        let v = Vector7::repeat(-2.0);
        let cmd = Command::velocity(Vector3::new(50.0, 0.0, 0.0));
        let mut prev = Vector7::zeros();
        for _ in 0..300 {
            let tau = ctl.step(&model, &mut data, &q, &v, &cmd).unwrap();
            assert!((tau - prev).amax() <= 1.0 + 1e-12);
            for i in 0..NJ {
                assert!(tau[i].abs() <= ctl.config().torque_limit_nm[i] + 1e-12);
            }
            prev = tau;
        }
        assert!(
            prev.iter().any(|t| t.abs() >= 11.99),
            "limits never reached: {prev}"
        );
    }

    #[test]
    fn config_round_trips_through_json_and_rejects_nan() {
        let c = ControllerConfig::default();
        let s = serde_json::to_string(&c).unwrap();
        let back: ControllerConfig = serde_json::from_str(&s).unwrap();
        assert_eq!(c, back);
        let partial: ControllerConfig =
            serde_json::from_str(r#"{"angular_damping_nm_s_per_rad": 3.0}"#).unwrap();
        assert_eq!(partial.angular_damping_nm_s_per_rad, 3.0);
        assert_eq!(partial.linear_damping_along_n_s_per_m, 150.0);
        let bad = ControllerConfig {
            hold_damping_n_s_per_m: f64::NAN,
            ..ControllerConfig::default()
        };
        let e = bad.validate().unwrap_err();
        assert_eq!(e.field, "hold_damping_n_s_per_m");
    }
}
