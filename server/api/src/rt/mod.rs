//! The real-time side: a dedicated OS thread that paces the session at 1 kHz, and the
//! lock-free queues that connect it to the async server.
//!
//! Owns the runner thread, its command/telemetry protocol and its statistics. Must not touch
//! tokio, HTTP or JSON: the async side lives in `bridge.rs` and above.

pub mod live_sim;
pub mod priority;
pub mod runner;
pub mod session_sim;
pub mod stats;

pub use live_sim::LiveSim;
pub use priority::Priority;
pub use runner::{Control, Pace, Published, Report, RunnerHandle, RunnerPorts, spawn_runner};
pub use session_sim::{TeachReply, TeachRequest};
pub use stats::{LatencyHistogram, LoopStats, StatsAccumulator};
