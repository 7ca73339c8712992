//! Büchi automata over a set of atomic propositions.
//!
//! Owns: the one automaton type every algorithm shares ([`Automaton`]), edge
//! labels as cube covers over AP indices ([`Label`]), lasso-word acceptance,
//! and (in later modules) the LTL translation, reductions and the HOA / DOT /
//! JSON interchange formats. Depends on `rtlplan-logic` for formulas only.

mod buchi;
pub mod dot;
pub mod hoa;
pub mod json;
mod label;
pub mod reduce;
pub mod translate;

pub use buchi::{Automaton, Edge, State, StateId};
pub use dot::{DotOptions, to_dot, to_dot_with};
pub use hoa::{HoaError, parse_hoa, to_hoa};
pub use json::{AutomatonJson, to_json};
pub use label::{Cube, Label, MAX_APS, Valuation};
pub use translate::parity::{Dpa, DpaError, DpaLimits, ParityEdge, determinize_parity};
pub use translate::{
    TranslateError, TranslateOptions, TranslateStats, translate, translate_with_stats,
};
