//! The simulated Panda: fixed-step rigid-body integration at 1 kHz with the robot-side torque
//! path of the FCI (commanded torque + g(q), clamped to τ_max), joint position stops, velocity
//! limits, an external wrench at the TCP for a duration, the gripper and its objects.
//!
//! Integrator: classic RK4 on (q, q̇) with the motor torque held over the step (zero-order
//! hold, as the real robot holds each 1 ms command), optionally sub-stepped. Chosen because
//! at 1 ms its energy error over 10 s of violent free swinging is ~1e-6 of the exchanged
//! energy (property test), so integrator energy never masks the controller's passivity, and
//! it is amply stable with the controller's damping; it costs four dynamics evaluations
//! (full tick incl. the controller: 2.8–3.2 µs median at load 3, was 4.6 µs). Cheaper: midpoint
//! (2 evaluations, ~7e-4 over the same 10 s) and semi-implicit Euler (1 evaluation, ~0.16
//! over 2 s: not symplectic with a configuration-dependent M). Stops and velocity limits are
//! applied after each step as one projection of q̇ in the kinetic-energy metric
//! ([`crate::limits`]: the inelastic impulse that removes the speed into a stop or over a limit
//! and never adds energy). Contact between the arm and the scene's solids ([`crate::contact`]: soft normal
//! spring-dampers and regularised friction on collision spheres) is evaluated at the step's
//! start and held over it like the motor torque. Deterministic: no
//! randomness, no clock; identical inputs give bit-identical states.
//! Owns the plant; must not compute control (that is [`crate::Controller`]).

use nalgebra::{UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::contact::{ContactConfig, ContactMemory, ContactReport, contact_torques};
use crate::data::Data;
use crate::dynamics::{
    SingularMassMatrix, body_inertias_from_kinematics, crba_from_kinematics,
    forward_dynamics_after_bias, forward_dynamics_after_crba, forward_dynamics_from_kinematics,
    kinetic_energy, potential_energy, rnea_from_kinematics, update_body_inertias,
};
use crate::gripper::{
    Gripper, GripperCommand, GripperEvent, GripperState, ObjectPhase, ObjectState,
};
use crate::kinematics::kinematics_and_jacobian;
use crate::limits::{joint_velocity_bounds, project_velocity};
use crate::model::Model;
use crate::scene::{Scene, SceneError};
use crate::spatial::{Inertia, Pose};
use crate::{NJ, Vector7};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// q̇ += h q̈(q, q̇); q += h q̇ — one dynamics evaluation per sub-step.
    SemiImplicitEuler,
    /// Explicit midpoint (2nd order) — two evaluations per sub-step.
    Midpoint,
    /// Classic 4-stage Runge–Kutta — four evaluations per sub-step.
    #[default]
    Rk4,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Step (s); the controller period.
    pub dt_s: f64,
    /// Integration sub-steps per step (torque held constant across them).
    pub substeps: u32,
    pub integrator: Integrator,
    /// Joint position limits act as inelastic stops.
    pub joint_stops: bool,
    /// Joint speeds are saturated at the URDF velocity limits.
    pub velocity_limits: bool,
    /// The robot adds g(q) to the commanded torque (the FCI does).
    pub gravity_compensation: bool,
    /// Gravity compensation includes a held object (as after franka `setLoad`).
    pub payload_in_gravity_compensation: bool,
    /// Viscous joint friction of the plant (N·m·s/rad); 0 = ideal, as the FCI compensates it.
    pub joint_damping_nm_s_per_rad: [f64; NJ],
    /// Finger-width speed (m/s) of the hand (Franka Hand: up to 0.1 m/s).
    pub gripper_speed_m_per_s: f64,
    /// An object is grasped if its centre is this close to the TCP when the fingers meet it.
    pub grasp_tolerance_m: f64,
    /// Contact between the arm (tool, hand, wrist, elbow) and the scene's solids.
    pub contact: ContactConfig,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            dt_s: 1e-3,
            substeps: 1,
            integrator: Integrator::Rk4,
            joint_stops: true,
            velocity_limits: true,
            gravity_compensation: true,
            payload_in_gravity_compensation: true,
            joint_damping_nm_s_per_rad: [0.0; NJ],
            gripper_speed_m_per_s: 0.1,
            grasp_tolerance_m: 0.03,
            contact: ContactConfig::default(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("sim config: {field} = {value} is invalid, expected {expected}")]
    Config {
        field: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error("joint {joint} position {value} rad is outside [{min}, {max}] or not finite")]
    Configuration {
        joint: usize,
        value: f64,
        min: f64,
        max: f64,
    },
    #[error("{what} component {index} = {value} is not finite")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error("wrench duration {0} s must be finite and >= 0")]
    BadDuration(f64),
    #[error(transparent)]
    Singular(#[from] SingularMassMatrix),
}

fn check_finite(what: &'static str, v: &[f64]) -> Result<(), SimError> {
    match v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        Some((index, &value)) => Err(SimError::NonFinite { what, index, value }),
        None => Ok(()),
    }
}

/// What the workspace already holds at an integration stage's (q, q̇).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Known {
    Nothing,
    /// M and g (the step's first stage: CRBA ran at the step's q).
    MassGravity,
    /// M, g and C q̇ ([`Sim::prepare_step`] ran).
    MassGravityBias,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct ActiveWrench {
    wrench: Vector6<f64>,
    remaining_ticks: u64,
}

/// The plant.
#[derive(Clone, Debug)]
pub struct Sim {
    model: Model,
    /// `model` plus the held object (equal to `model` when nothing is held).
    loaded: Model,
    config: SimConfig,
    data: Data,
    q: Vector7,
    v: Vector7,
    time_s: f64,
    tick: u64,
    tau_motor: Vector7,
    wrench: Option<ActiveWrench>,
    gripper: Gripper,
    objects: Vec<ObjectState>,
    scene: Scene,
    /// What the contacts did in the last step.
    contact: ContactReport,
    /// Kinetic energy the stops and speed limits took out in the last step (J, ≥ 0).
    limits_removed_j: f64,
    /// The face each box contact began on.
    contact_memory: ContactMemory,
    /// `data` also holds M, g and C q̇ of the dynamics model at the current (q, q̇)
    /// ([`Sim::prepare_step`]); cleared by every state change.
    prepared: bool,
}

impl Sim {
    pub fn new(
        model: Model,
        scene: Scene,
        config: SimConfig,
        q0: &Vector7,
    ) -> Result<Sim, SimError> {
        if !(config.dt_s.is_finite() && config.dt_s > 0.0 && config.dt_s <= 0.1) {
            return Err(SimError::Config {
                field: "dt_s",
                value: config.dt_s,
                expected: "0 < dt_s <= 0.1",
            });
        }
        if config.substeps == 0 {
            return Err(SimError::Config {
                field: "substeps",
                value: 0.0,
                expected: ">= 1",
            });
        }
        for (field, v) in [
            ("gripper_speed_m_per_s", config.gripper_speed_m_per_s),
            ("grasp_tolerance_m", config.grasp_tolerance_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::Config {
                    field,
                    value: v,
                    expected: "a positive value",
                });
            }
        }
        for &d in &config.joint_damping_nm_s_per_rad {
            if !(d.is_finite() && d >= 0.0) {
                return Err(SimError::Config {
                    field: "joint_damping_nm_s_per_rad",
                    value: d,
                    expected: "finite values >= 0",
                });
            }
        }
        if let Some((field, value, expected)) = config.contact.invalid() {
            return Err(SimError::Config {
                field,
                value,
                expected,
            });
        }
        scene.validate()?;
        let fingers = model.fingers;
        let (max_width, speed) = match fingers {
            Some(f) => (
                2.0 * f.max_opening_m,
                config.gripper_speed_m_per_s.min(2.0 * f.speed_m_per_s),
            ),
            None => (0.0, config.gripper_speed_m_per_s),
        };
        let mut sim = Sim {
            loaded: model.clone(),
            model,
            gripper: Gripper::new(max_width, speed, config.grasp_tolerance_m),
            config,
            data: Data::new(),
            q: Vector7::zeros(),
            v: Vector7::zeros(),
            time_s: 0.0,
            tick: 0,
            tau_motor: Vector7::zeros(),
            wrench: None,
            objects: scene.objects.iter().map(ObjectState::from_spec).collect(),
            contact_memory: ContactMemory::new(&scene),
            scene,
            contact: ContactReport::default(),
            limits_removed_j: 0.0,
            prepared: false,
        };
        sim.set_state(q0, &Vector7::zeros())?;
        Ok(sim)
    }

    /// Place the arm at (q, q̇) (rad, rad/s); q must be within the joint limits.
    pub fn set_state(&mut self, q: &Vector7, v: &Vector7) -> Result<(), SimError> {
        for i in 0..NJ {
            let (lo, hi) = (self.model.q_min_rad[i], self.model.q_max_rad[i]);
            if !(q[i].is_finite() && q[i] >= lo && q[i] <= hi) {
                return Err(SimError::Configuration {
                    joint: i,
                    value: q[i],
                    min: lo,
                    max: hi,
                });
            }
        }
        check_finite("joint velocity", v.as_slice())?;
        self.q = *q;
        self.v = *v;
        kinematics_and_jacobian(&self.model, &mut self.data, &self.q);
        self.prepared = false;
        Ok(())
    }

    /// Whether the controller's model ([`Sim::control_model`]) has the same inertias as the
    /// plant's in the next step, so the plant's C(q, q̇) q̇ is the controller's too.
    pub fn control_model_is_plant_model(&self) -> bool {
        self.gripper.state.held_object.is_none() || self.config.payload_in_gravity_compensation
    }

    /// Compute the first RK4 stage's q-terms now (M, g and C q̇ of the plant at the current
    /// state) and return the workspace: kinematics, Jacobian, and C q̇ in `tau_nm`. The next
    /// [`Sim::step`] reuses them, so a controller reading them costs no extra RNEA.
    pub fn prepare_step(&mut self) -> &Data {
        let held = self.gripper.state.held_object.is_some();
        let model = if held { &self.loaded } else { &self.model };
        let data = &mut self.data;
        body_inertias_from_kinematics(model, data);
        crba_from_kinematics(model, data);
        rnea_from_kinematics(model, data, &self.v, &Vector7::zeros(), &Vector3::zeros());
        self.prepared = true;
        &self.data
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The model the robot's own gravity/Coriolis compensation uses (with the held object if
    /// `payload_in_gravity_compensation`).
    pub fn control_model(&self) -> &Model {
        if self.config.payload_in_gravity_compensation {
            &self.loaded
        } else {
            &self.model
        }
    }

    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn q(&self) -> &Vector7 {
        &self.q
    }

    pub fn v(&self) -> &Vector7 {
        &self.v
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Workspace holding the kinematics and Jacobian of the current q.
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// Motor torque applied in the last step (command + gravity, clamped), N·m.
    pub fn applied_torque_nm(&self) -> &Vector7 {
        &self.tau_motor
    }

    pub fn tcp_pose(&self) -> Pose {
        Pose {
            rot: self.data.tip_rot,
            trans: self.data.tip_pos_m,
        }
    }

    pub fn tcp_position_m(&self) -> Vector3<f64> {
        self.data.tip_pos_m
    }

    pub fn tcp_orientation(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
            self.data.tip_rot,
        ))
    }

    /// TCP twist [v; ω] (m/s, rad/s) in the base frame.
    pub fn tcp_twist(&self) -> Vector6<f64> {
        self.data.jacobian * self.v
    }

    /// Push on the TCP with `force_n` and `torque_nm` (base frame) for `duration_s`
    /// (rounded to whole steps); replaces any wrench still acting.
    pub fn apply_wrench(
        &mut self,
        force_n: Vector3<f64>,
        torque_nm: Vector3<f64>,
        duration_s: f64,
    ) -> Result<(), SimError> {
        check_finite("force_n", force_n.as_slice())?;
        check_finite("torque_nm", torque_nm.as_slice())?;
        if !(duration_s.is_finite() && duration_s >= 0.0) {
            return Err(SimError::BadDuration(duration_s));
        }
        let mut w = Vector6::zeros();
        w.fixed_rows_mut::<3>(0).copy_from(&force_n);
        w.fixed_rows_mut::<3>(3).copy_from(&torque_nm);
        let ticks = (duration_s / self.config.dt_s).round() as u64;
        self.wrench = (ticks > 0).then_some(ActiveWrench {
            wrench: w,
            remaining_ticks: ticks,
        });
        Ok(())
    }

    /// Kinetic energy the joint stops and speed limits took out of the arm in the last step
    /// (J, ≥ 0: the impulse of [`crate::limits`] never adds any).
    pub fn limits_removed_j(&self) -> f64 {
        self.limits_removed_j
    }

    /// What the contacts with the scene did in the last step (forces N, penetration m).
    pub fn contact(&self) -> &ContactReport {
        &self.contact
    }

    /// The external wrench acting in the next step, if any.
    pub fn active_wrench(&self) -> Option<Vector6<f64>> {
        self.wrench.map(|w| w.wrench)
    }

    pub fn set_gripper(&mut self, command: GripperCommand) {
        self.gripper.state.command = command;
    }

    pub fn gripper(&self) -> &GripperState {
        &self.gripper.state
    }

    pub fn objects(&self) -> &[ObjectState] {
        &self.objects
    }

    /// q̈ at (q, q̇), reusing what `data` already holds at this state.
    fn acceleration(
        model: &Model,
        data: &mut Data,
        q: &Vector7,
        v: &Vector7,
        tau: &Vector7,
        damping: &Vector7,
        known: Known,
    ) -> Result<Vector7, SingularMassMatrix> {
        let tau = tau - damping.component_mul(v);
        match known {
            Known::MassGravityBias => forward_dynamics_after_bias(data, &tau),
            Known::MassGravity => forward_dynamics_after_crba(model, data, v, &tau),
            Known::Nothing => {
                update_body_inertias(model, data, q);
                forward_dynamics_from_kinematics(model, data, v, &tau)
            }
        }
    }

    /// Advance one step `dt_s` under commanded torque `tau_cmd_nm` (without gravity, as sent
    /// to the FCI).
    pub fn step(&mut self, tau_cmd_nm: &Vector7) -> Result<(), SimError> {
        check_finite("commanded torque", tau_cmd_nm.as_slice())?;
        let held = self.gripper.state.held_object.is_some();
        let dynamics_model = if held { &self.loaded } else { &self.model };
        let comp_model = if held && self.config.payload_in_gravity_compensation {
            &self.loaded
        } else {
            &self.model
        };
        // `data` holds the kinematics and Jacobian at q (invariant kept by every state change).
        let data = &mut self.data;
        let prepared = std::mem::take(&mut self.prepared);
        if !prepared {
            body_inertias_from_kinematics(dynamics_model, data);
            crba_from_kinematics(dynamics_model, data);
        }
        let mut tau = *tau_cmd_nm;
        if self.config.gravity_compensation {
            if std::ptr::eq(comp_model, dynamics_model) {
                tau += data.gravity_nm;
            } else {
                // Payload not compensated: the robot's g(q) is the bare model's (rare path).
                let mut scratch = data.clone();
                body_inertias_from_kinematics(comp_model, &mut scratch);
                crba_from_kinematics(comp_model, &mut scratch);
                tau += scratch.gravity_nm;
            }
        }
        tau = tau.zip_map(&self.model.tau_max_nm, |t, l| t.clamp(-l, l));
        self.tau_motor = tau;
        if let Some(w) = &mut self.wrench {
            tau += data.jacobian.transpose() * w.wrench;
            w.remaining_ticks -= 1;
            if w.remaining_ticks == 0 {
                self.wrench = None;
            }
        }
        let tool = match self.gripper.state.held_object {
            Some(i) => (
                self.objects[i].position_m,
                self.objects[i].spec.pad_radius_m(),
            ),
            None => (data.tip_pos_m, self.config.contact.fingertip_radius_m),
        };
        self.contact = contact_torques(
            &self.config.contact,
            &self.scene,
            data,
            &self.v,
            tool,
            &mut self.contact_memory,
            &mut tau,
        );
        let damping = Vector7::from_column_slice(&self.config.joint_damping_nm_s_per_rad);
        let h = self.config.dt_s / self.config.substeps as f64;
        let (mut q, mut v) = (self.q, self.v);
        for sub in 0..self.config.substeps {
            let known = match (sub, prepared) {
                (0, true) => Known::MassGravityBias,
                (0, false) => Known::MassGravity,
                _ => Known::Nothing,
            };
            match self.config.integrator {
                Integrator::SemiImplicitEuler => {
                    let a =
                        Self::acceleration(dynamics_model, data, &q, &v, &tau, &damping, known)?;
                    v += a * h;
                    q += v * h;
                }
                Integrator::Midpoint => {
                    let a1 =
                        Self::acceleration(dynamics_model, data, &q, &v, &tau, &damping, known)?;
                    let (q2, v2) = (q + v * (0.5 * h), v + a1 * (0.5 * h));
                    let a2 = Self::acceleration(
                        dynamics_model,
                        data,
                        &q2,
                        &v2,
                        &tau,
                        &damping,
                        Known::Nothing,
                    )?;
                    q += v2 * h;
                    v += a2 * h;
                }
                Integrator::Rk4 => {
                    let a1 =
                        Self::acceleration(dynamics_model, data, &q, &v, &tau, &damping, known)?;
                    let (q2, v2) = (q + v * (0.5 * h), v + a1 * (0.5 * h));
                    let a2 = Self::acceleration(
                        dynamics_model,
                        data,
                        &q2,
                        &v2,
                        &tau,
                        &damping,
                        Known::Nothing,
                    )?;
                    let (q3, v3) = (q + v2 * (0.5 * h), v + a2 * (0.5 * h));
                    let a3 = Self::acceleration(
                        dynamics_model,
                        data,
                        &q3,
                        &v3,
                        &tau,
                        &damping,
                        Known::Nothing,
                    )?;
                    let (q4, v4) = (q + v3 * h, v + a3 * h);
                    let a4 = Self::acceleration(
                        dynamics_model,
                        data,
                        &q4,
                        &v4,
                        &tau,
                        &damping,
                        Known::Nothing,
                    )?;
                    q += (v + (v2 + v3) * 2.0 + v4) * (h / 6.0);
                    v += (a1 + (a2 + a3) * 2.0 + a4) * (h / 6.0);
                }
            }
        }
        // Stops and speed limits: q back onto its range, then q̇ into the box they allow by
        // the inelastic impulse of least kinetic-energy change ([`crate::limits`]); clamping
        // each joint's speed on its own could add energy through M's coupling.
        let mut at_lower = [false; NJ];
        let mut at_upper = [false; NJ];
        if self.config.joint_stops {
            for i in 0..NJ {
                if q[i] < self.model.q_min_rad[i] {
                    q[i] = self.model.q_min_rad[i];
                    at_lower[i] = true;
                } else if q[i] > self.model.q_max_rad[i] {
                    q[i] = self.model.q_max_rad[i];
                    at_upper[i] = true;
                }
            }
        }
        let v_max = self
            .config
            .velocity_limits
            .then_some(&self.model.v_max_rad_per_s);
        let (lo, hi) = joint_velocity_bounds(&at_lower, &at_upper, v_max);
        if (0..NJ).any(|i| v[i] < lo[i] || v[i] > hi[i]) {
            // M at the clamped q, where the impulse acts (only on the ticks a limit acts).
            update_body_inertias(dynamics_model, data, &q);
            crba_from_kinematics(dynamics_model, data);
            let before = v.dot(&(data.mass_matrix * v));
            v = project_velocity(&data.mass_matrix, &v, &lo, &hi).v;
            self.limits_removed_j = 0.5 * (before - v.dot(&(data.mass_matrix * v)));
        } else {
            self.limits_removed_j = 0.0;
        }
        self.q = q;
        self.v = v;
        self.tick += 1;
        self.time_s = self.tick as f64 * self.config.dt_s;
        kinematics_and_jacobian(&self.model, &mut self.data, &self.q);
        let tcp = self.tcp_pose();
        match self
            .gripper
            .update(self.config.dt_s, &tcp, &mut self.objects, &self.scene)
        {
            GripperEvent::Grasped(i) => {
                let o = &self.objects[i];
                let size = Vector3::from(o.spec.half_extents_m) * 2.0;
                let local = Inertia::solid_box(o.spec.mass_kg, Vector3::zeros(), size);
                self.loaded = self.model.with_payload(&local.transformed(&o.grasp_offset));
            }
            GripperEvent::Released(_) => self.loaded = self.model.clone(),
            GripperEvent::None => {}
        }
        Ok(())
    }

    /// Kinetic + potential energy of the arm (and held object) (J).
    pub fn total_energy_j(&self) -> f64 {
        let held = self.gripper.state.held_object.is_some();
        let model = if held { &self.loaded } else { &self.model };
        let mut data = Data::new();
        kinetic_energy(model, &mut data, &self.q, &self.v)
            + potential_energy(model, &mut data, &self.q)
    }

    /// Whether object `i` rests (not held, not falling).
    pub fn object_at_rest(&self, i: usize) -> bool {
        self.objects
            .get(i)
            .is_some_and(|o| o.phase == ObjectPhase::Resting)
    }
}
