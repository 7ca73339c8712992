//! The continuous motion planner: learned nominal DS, CLF-CBF QPs, STL reach, coverage, mixing.
//!
//! Owns everything between "which behaviour" (from the task planner) and "which Cartesian
//! reference velocity" (to the impedance controller). Knows nothing of automata, the robot's
//! dynamics or the runtime's clocks; it is stepped with the measured position and time.
//!
//! - Learning (`learn`, `curve`, `motion`): demonstrations → reference x*(τ) (penalised
//!   Fourier / Chebyshev fit of phase-aligned demos) → the phase-based DS
//!   `f̂(x) = ṡ x*'(φ) + K (x*(φ) − x)`. Files: `model_file` (JSON v1); demos: `demo` (CSV),
//!   `generate` (seeded, human-like demos of the shipped patterns).
//! - Runtime (Model/Data): [`MotionLibrary`] (motions + [`PlannerParams`]) and
//!   [`MotionPlanner`]; `planner.step(&lib, behaviour, x_m, t_s, &scene) -> &StepOutput`
//!   at 1 kHz, allocation-free on the closed-form path. Behaviours: [`MotionBehaviour::Track`]
//!   (CLF-CBF QP, paper eq. (safety_opt)), [`MotionBehaviour::Reach`] (time-varying CBF, eq.
//!   (CBF_opt), `stl`), [`MotionBehaviour::Cover`] (online raster, `coverage`), [`MotionBehaviour::Hold`].
//!   Safety CBFs (`barrier`): support plane, workspace box, moving spheres. QP (`qp`): exact
//!   closed form for ≤ 2 active rows, clarabel otherwise, never a NaN. Reaches, and a
//!   track's approach to its motion, go around the host's obstacles along a transit
//!   (`transit`, once per behaviour start).

pub mod barrier;
pub mod coverage;
pub mod curve;
pub mod demo;
mod error;
pub mod generate;
pub mod learn;
pub mod metrics;
pub mod model_file;
pub mod motion;
pub mod orientation;
pub mod planner;
pub mod qp;
pub mod stl;
pub mod transit;

pub use barrier::{Plane, Scene, Sphere, Workspace};
pub use coverage::{CoverMonitor, CoverRegion, CoverageParams};
pub use demo::{Demo, parse_demos_csv, read_demos_csv, write_demos_csv};
pub use error::MotionError;
pub use learn::{LearnOptions, LearnReport, learn, learn_within};
pub use motion::{LearnedMotion, MotionKind};
pub use planner::{
    Events, MotionBehaviour, MotionId, MotionLibrary, MotionPlanner, PlannerParams, StepOutput,
};
pub use transit::{Clearance, Transit, TransitParams};
