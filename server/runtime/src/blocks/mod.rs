//! The blocks of the paper's Fig. 2 that the runtime adds around the crates' algorithms.
//!
//! Owns one type per block, each a Model/Data pair: the model is the immutable compiled
//! scenario ([`crate::CompiledScenario`], shared by every run), the data is the block's own
//! state, and `step(model, inputs) -> outputs` is its tick:
//!
//! | block | data | inputs | outputs |
//! |---|---|---|---|
//! | environment ([`crate::env`]) | world models, σ_u sources | TCP, holding | σ_u, force, release |
//! | task planner ([`task`]) | Algorithm 1's state, the executed behaviour | σ_u, σ_c | behaviour, plan status |
//! | motion planner ([`motion`]) | the QP planner, the barrier scene, the stain box | behaviour, x, world | ẋ_ref, truth |
//! | monitor ([`monitor`]) | the open reach episode | behaviour, motion output, x | σ_c, closed reach episodes |
//! | gripper policy ([`gripper`]) | "behaviour started" | behaviour, truth, gripper | gripper command |
//! | controller + plant ([`plant`]) | the simulated Panda, its object | ẋ_ref, gripper command | q, x, holding |
//! | adversary ([`adversary`], optional) | position in the counter-strategy | each planner tick's letter | events setting σ_u |
//! | telemetry ([`telemetry`]) | frame, notifications, letter log, run statistics, trace | every block's outputs | frame, record |
//!
//! The session (`Session`) owns one of each and wires them in its `step`; this
//! module must not wire them itself, nor plan, solve QPs or integrate dynamics (those are the
//! planner, motion and robot crates'). Every `step` here allocates nothing.

pub mod adversary;
pub mod gripper;
pub mod monitor;
pub mod motion;
pub mod plant;
pub mod task;
pub mod telemetry;
