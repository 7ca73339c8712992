//! The runtime's view of the robot: controller and simulator wired for one 1 ms tick
//! (read state → controller(ẋ_ref) → plant step), plus start-pose helpers. Owns the wiring
//! only; the law lives in [`crate::controller`], the plant in [`crate::sim`].

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::controller::{Command, CommandError, ConfigError, Controller, ControllerConfig};
use crate::data::Data;
use crate::error::ModelError;
use crate::gripper::{GripperCommand, GripperState, ObjectState};
use crate::ik::{IkConfig, IkError, solve_tcp_pose};
use crate::model::Model;
use crate::scene::Scene;
use crate::sim::{Sim, SimConfig, SimError};
use crate::{NJ, Vector7};

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotConfig {
    pub controller: ControllerConfig,
    pub sim: SimConfig,
    pub ik: IkConfig,
}

#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Command(#[from] CommandError),
    #[error(transparent)]
    Ik(#[from] IkError),
}

/// A snapshot of what the runtime and the web view observe (base frame, SI units).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotState {
    pub time_s: f64,
    pub q_rad: [f64; NJ],
    pub v_rad_per_s: [f64; NJ],
    /// Commanded torque without gravity (N·m).
    pub tau_cmd_nm: [f64; NJ],
    /// Applied motor torque incl. gravity compensation (N·m).
    pub tau_motor_nm: [f64; NJ],
    pub tcp_position_m: [f64; 3],
    pub tcp_velocity_m_per_s: [f64; 3],
    pub tcp_angular_velocity_rad_per_s: [f64; 3],
    /// TCP orientation quaternion [w, x, y, z].
    pub tcp_orientation_wxyz: [f64; 4],
    pub gripper: GripperState,
}

/// Controller + simulated Panda.
#[derive(Clone, Debug)]
pub struct Robot {
    sim: Sim,
    controller: Controller,
    data: Data,
    ik: IkConfig,
}

impl Robot {
    /// The embedded Panda + hand in `scene`, at rest at `q0` (rad).
    pub fn new(config: RobotConfig, scene: Scene, q0: &Vector7) -> Result<Robot, RobotError> {
        let model = Model::panda()?;
        Robot::with_model(model, config, scene, q0)
    }

    pub fn with_model(
        model: Model,
        config: RobotConfig,
        scene: Scene,
        q0: &Vector7,
    ) -> Result<Robot, RobotError> {
        let controller = Controller::new(config.controller, q0)?;
        let sim = Sim::new(model, scene, config.sim, q0)?;
        Ok(Robot {
            sim,
            controller,
            data: Data::new(),
            ik: config.ik,
        })
    }

    /// Start with the TCP at `tcp_position_m`, tool pointing down (the controller's desired
    /// orientation), IK seeded from the home posture.
    pub fn at_tcp_position(
        config: RobotConfig,
        scene: Scene,
        tcp_position_m: &Vector3<f64>,
    ) -> Result<Robot, RobotError> {
        let mut robot = Robot::new(config, scene, &Model::home_configuration())?;
        let q = robot.solve_ik(
            tcp_position_m,
            &robot.controller.desired_orientation(),
            &Model::home_configuration(),
        )?;
        robot.set_configuration(&q)?;
        Ok(robot)
    }

    /// One 1 ms tick: controller on the current state, then the plant step.
    pub fn step(&mut self, cmd: &Command) -> Result<(), RobotError> {
        let (q, v) = (*self.sim.q(), *self.sim.v());
        if self.sim.control_model_is_plant_model() {
            // The plant's first RK4 stage needs C(q, q̇) q̇ of the same model at the same
            // state: compute it once, for both.
            let data = self.sim.prepare_step();
            let coriolis = data.tau_nm;
            let tau = self
                .controller
                .step_with_coriolis(data, &q, &v, cmd, &coriolis)?;
            self.sim.step(&tau)?;
            return Ok(());
        }
        // Kinematics at q are current in the plant's workspace; reuse them.
        self.data.clone_from(self.sim.data());
        let tau = self.controller.step_from_kinematics(
            self.sim.control_model(),
            &mut self.data,
            &q,
            &v,
            cmd,
        )?;
        self.sim.step(&tau)?;
        Ok(())
    }

    /// Put the arm at rest at `q` (rad); the posture target and filters restart there.
    pub fn set_configuration(&mut self, q: &Vector7) -> Result<(), RobotError> {
        self.sim.set_state(q, &Vector7::zeros())?;
        self.controller.reset();
        if self.controller.config().nullspace_posture_rad.is_none() {
            self.controller.set_nullspace_posture(q);
        }
        Ok(())
    }

    /// IK for a TCP pose (does not move the robot).
    pub fn solve_ik(
        &self,
        position_m: &Vector3<f64>,
        orientation: &UnitQuaternion<f64>,
        seed: &Vector7,
    ) -> Result<Vector7, RobotError> {
        let mut data = Data::new();
        Ok(solve_tcp_pose(
            self.sim.model(),
            &mut data,
            position_m,
            orientation,
            seed,
            &self.ik,
        )?)
    }

    pub fn tcp_position(&self) -> Vector3<f64> {
        self.sim.tcp_position_m()
    }

    /// Linear TCP velocity (m/s).
    pub fn tcp_velocity(&self) -> Vector3<f64> {
        self.sim.tcp_twist().fixed_rows::<3>(0).into_owned()
    }

    pub fn tcp_angular_velocity(&self) -> Vector3<f64> {
        self.sim.tcp_twist().fixed_rows::<3>(3).into_owned()
    }

    pub fn tcp_orientation(&self) -> UnitQuaternion<f64> {
        self.sim.tcp_orientation()
    }

    pub fn q(&self) -> &Vector7 {
        self.sim.q()
    }

    pub fn v(&self) -> &Vector7 {
        self.sim.v()
    }

    pub fn time_s(&self) -> f64 {
        self.sim.time_s()
    }

    pub fn apply_wrench(
        &mut self,
        force_n: Vector3<f64>,
        torque_nm: Vector3<f64>,
        duration_s: f64,
    ) -> Result<(), RobotError> {
        Ok(self.sim.apply_wrench(force_n, torque_nm, duration_s)?)
    }

    pub fn set_gripper(&mut self, command: GripperCommand) {
        self.sim.set_gripper(command);
    }

    pub fn gripper(&self) -> &GripperState {
        self.sim.gripper()
    }

    pub fn objects(&self) -> &[ObjectState] {
        self.sim.objects()
    }

    pub fn set_desired_orientation(&mut self, orientation: UnitQuaternion<f64>) {
        self.controller.set_desired_orientation(orientation);
    }

    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    pub fn controller_mut(&mut self) -> &mut Controller {
        &mut self.controller
    }

    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    pub fn state(&self) -> RobotState {
        let twist = self.sim.tcp_twist();
        let o = self.sim.tcp_orientation();
        let arr7 = |v: &Vector7| -> [f64; NJ] { std::array::from_fn(|i| v[i]) };
        RobotState {
            time_s: self.sim.time_s(),
            q_rad: arr7(self.sim.q()),
            v_rad_per_s: arr7(self.sim.v()),
            tau_cmd_nm: arr7(self.controller.last_torque_nm()),
            tau_motor_nm: arr7(self.sim.applied_torque_nm()),
            tcp_position_m: self.sim.tcp_position_m().into(),
            tcp_velocity_m_per_s: [twist[0], twist[1], twist[2]],
            tcp_angular_velocity_rad_per_s: [twist[3], twist[4], twist[5]],
            tcp_orientation_wxyz: [o.w, o.i, o.j, o.k],
            gripper: *self.sim.gripper(),
        }
    }
}
