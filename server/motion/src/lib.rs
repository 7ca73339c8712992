//! The continuous motion planner: learned nominal DS, CLF-CBF QPs, STL reach, coverage, mixing.
//!
//! Owns everything between "which behaviour" (from the task planner) and "which Cartesian
//! reference velocity" (to the impedance controller). Knows nothing of automata, the robot's
//! dynamics or the runtime's clocks; it is stepped with the measured position and time.

pub mod barrier;
pub mod coverage;
pub mod curve;
pub mod demo;
mod error;
pub mod generate;
pub mod learn;
pub mod model_file;
pub mod motion;
pub mod planner;
pub mod qp;
pub mod stl;

pub use barrier::{Plane, Scene, Sphere, Workspace};
pub use coverage::CoverRegion;
pub use demo::{Demo, parse_demos_csv, read_demos_csv, write_demos_csv};
pub use error::MotionError;
pub use learn::{LearnOptions, LearnReport, learn};
pub use motion::{LearnedMotion, MotionKind};
pub use planner::{
    Behaviour, Events, MotionId, MotionLibrary, MotionPlanner, PlannerParams, StepOutput,
};
