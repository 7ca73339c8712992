//! Büchi automata over a set of atomic propositions.
//!
//! Owns: the one automaton type every algorithm shares ([`Automaton`]), edge
//! labels as cube covers over AP indices ([`Label`]), lasso-word acceptance,
//! and (in later modules) the LTL translation, reductions and the HOA / DOT /
//! JSON interchange formats. Depends on `rtlplan-logic` for formulas only.

mod buchi;
mod label;

pub use buchi::{Automaton, Edge, State, StateId};
pub use label::{Cube, Label, MAX_APS, Valuation};
