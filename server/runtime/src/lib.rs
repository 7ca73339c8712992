//! Scenarios and the closed loop of the paper's Fig. 2, clocked in batch or real time.
//!
//! Owns: the scenario file format ([`Scenario`]), the environment models that produce the
//! uncontrollable propositions (σ_u) in simulated seconds ([`env`]), the blocks of the
//! diagram around the crates' algorithms ([`blocks`]: task planner, motion planner, the
//! monitor that produces the controllable propositions σ_c, gripper policy, controller and
//! plant, telemetry), the safety sets' one interpretation ([`safety`]), the robot's
//! penetration into solids as the verdict sees it ([`penetration`]), the one place where the
//! blocks are wired ([`Session`]), the telemetry snapshot ([`Frame`]) and notifications,
//! the run record and trace ([`record`]), event timelines, and the independent verification
//! of a run record ([`verify`]) that yields the [`Summary`]; an unrealizable
//! specification's counter-strategy as a timeline to play ([`counter`]); the
//! shipped scenarios embedded in the binary ([`shipped`]); and the runtime side of teach
//! mode: the compliant session and its recorder ([`teach`]), learning and binding a taught
//! motion ([`learned`]).
//!
//! Must not touch: the blocks' own logic. Formulas, automata, the task planner, the motion
//! planner and the robot live in their crates; this crate only feeds them inputs and routes
//! their outputs. The batch runner and the real-time server drive the very same [`Session`],
//! only clocked differently (as fast as possible vs. one `step` per wall-clock millisecond).

pub mod batch;
pub mod behaviours;
pub mod blocks;
pub mod clearance;
pub mod compile;
pub mod compiled;
pub mod counter;
pub mod describe;
pub mod diagnostics;
pub mod env;
mod error;
pub mod event;
pub mod frame;
pub mod learned;
pub mod location;
pub mod notify;
pub mod penetration;
pub mod record;
pub mod safety;
pub mod scenario;
pub mod session;
pub mod shipped;
pub mod summary;
pub mod sweep;
pub mod teach;
pub mod timeline;
pub mod verify;
pub mod vocabulary;

pub use compile::{CompileOptions, compile};
pub use compiled::CompiledScenario;
pub use describe::Description;
pub use diagnostics::{Diagnostics, SpecDiagnostic};
pub use error::{Error, Located};
pub use event::{EventKind, PropId};
pub use frame::{Frame, status};
pub use notify::{Notification, NotificationQueue};
pub use scenario::Scenario;
pub use session::Session;
pub use summary::{Summary, Verdict};
pub use teach::{RecordedDemo, TeachState};
pub use timeline::{TimedEvent, Timeline};

/// The fixed simulation / motion-planner / controller step: 1 kHz.
pub const TICK_S: f64 = 1e-3;
