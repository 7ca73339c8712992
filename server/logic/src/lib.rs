//! Formulas of linear temporal logic and the reactive fragment (RTL) of the paper.
//!
//! Owns: the formula type, Spot-syntax parsing and printing, simplification,
//! negation normal form, the RTL grammar check (paper eq. (6)) and a direct
//! evaluator of formulas on ultimately periodic (lasso) words, the independent
//! oracle that automata are tested against. Knows nothing of automata.

mod formula;
pub mod lasso;
pub mod random;

pub use formula::{Formula, Kind};
