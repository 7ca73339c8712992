//! Language-preserving reductions of state-based Büchi automata.
//!
//! Owns: removal of useless states ([`remove_useless`]) and direct-simulation
//! reductions ([`direct_simulation`], [`quotient`], [`prune_little_brothers`]).
//! Each pass is a free function from automaton to automaton, tested on its own
//! against lasso acceptance. Must not: depend on formulas.

pub(crate) mod letters;
mod simulation;
mod useless;

pub use simulation::{
    Simulation, direct_simulation, direct_simulation_until, prune_little_brothers, quotient,
};
pub use useless::remove_useless;
