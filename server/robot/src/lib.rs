//! The simulated Franka Panda: URDF model, rigid-body dynamics, passive-DS impedance control,
//! and a deterministic 1 kHz simulator with gripper, objects and scene support geometry.
//!
//! Layout follows the Model/Data split (STYLE.md): [`Model`] is the immutable robot
//! description parsed from the embedded URDF, [`Data`] the reusable workspace, and the
//! algorithms ([`kinematics`], [`dynamics`]) are free functions `f(&model, &mut data, ...)`.
//! [`Controller`] is the passive-DS impedance controller as run on the real arm,
//! [`Sim`] the simulated robot (it adds gravity itself, as the FCI does), and [`Robot`] wires
//! controller and simulator for the runtime's 1 ms tick.
//!
//! This crate owns nothing of the planners: it takes a reference velocity and returns states.
//!
//! The runtime's 1 ms tick:
//!
//! ```
//! use nalgebra::Vector3;
//! use rtlplan_robot::{Command, GripperCommand, Robot, RobotConfig, Scene};
//!
//! // Start with the TCP 2 cm above the whiteboard, tool pointing down.
//! let mut robot = Robot::at_tcp_position(
//!     RobotConfig::default(),
//!     Scene::whiteboard(),
//!     &Vector3::new(0.45, -0.2, 0.02),
//! )?;
//! robot.apply_wrench(Vector3::new(0.0, 0.0, -30.0), Vector3::zeros(), 0.2)?; // a push
//! for _ in 0..100 {
//!     let x = robot.tcp_position();
//!     let xdot_ref = (Vector3::new(0.45, 0.2, 0.02) - x) * 2.0; // the motion planner's output
//!     robot.step(&Command::velocity(xdot_ref))?;
//! }
//! robot.set_gripper(GripperCommand::Close);
//! let state = robot.state(); // serde-serialisable snapshot for the web view
//! assert!((state.time_s - 0.1).abs() < 1e-12);
//! # Ok::<(), rtlplan_robot::RobotError>(())
//! ```

pub mod contact;
pub mod controller;
pub mod data;
pub mod dynamics;
pub mod error;
pub mod gripper;
pub mod ik;
pub mod kinematics;
pub mod limits;
pub mod model;
pub mod robot;
pub mod scene;
pub mod sim;
pub mod spatial;
pub mod torque_filter;

pub use contact::{ContactConfig, ContactReport};
pub use controller::{Command, CommandError, Controller, ControllerConfig, Mode};
pub use data::Data;
pub use error::ModelError;
pub use gripper::{GripperCommand, GripperState, ObjectPhase, ObjectState};
pub use ik::{IkConfig, IkError};
pub use model::{LoadOptions, Model, PANDA_URDF};
pub use robot::{Robot, RobotConfig, RobotError, RobotState};
pub use scene::{ObjectKind, ObjectSpec, Scene, Shape, Solid, SolidRole};
pub use sim::{Integrator, Sim, SimConfig, SimError};

/// Number of actuated arm joints.
pub const NJ: usize = 7;

/// Joint-space vector (rad, rad/s, N·m, ... per joint).
pub type Vector7 = nalgebra::SVector<f64, NJ>;
/// Joint-space matrix (mass matrix, projectors).
pub type Matrix7 = nalgebra::SMatrix<f64, NJ, NJ>;
/// Geometric Jacobian, rows vx vy vz ωx ωy ωz.
pub type Matrix6x7 = nalgebra::SMatrix<f64, 6, NJ>;
