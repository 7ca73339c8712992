//! Formulas of linear temporal logic and the reactive fragment (RTL) of the paper.
//!
//! Owns: the formula type, Spot-syntax parsing and printing, simplification,
//! negation normal form, the RTL grammar check (paper eq. (6)) and a direct
//! evaluator of formulas on ultimately periodic (lasso) words, the independent
//! oracle that automata are tested against. Knows nothing of automata.
//!
//! - [`Formula`] / [`Kind`]: hash-consed formulas (clone = refcount bump, `==` = pointer).
//! - [`parse()`], [`parse_spanned`] (+ [`Spans`]), `str::parse::<Formula>`, and
//!   `Display` (Spot syntax, minimal parentheses; parses back to the same formula).
//! - [`nnf`], [`negate`], [`simplify`] (never larger than its input), [`rewrite`] (the same
//!   rules unbounded, for translation), [`implies`] (syntactic implication), [`shorten`]
//!   (long formula text cut for display).
//! - [`rtl::check`], [`rtl::check_spanned`], [`rtl::check_source`]: the RTL grammar.
//! - [`lasso::holds`]: LTL on `prefix · cycle^ω`, the oracle.
//! - [`response::released_response`]: the shape `G(φ → F(ψ ∨ ¬φ))` (ψ owed while φ holds).
//! - [`random`]: seeded formulas, lasso words and RTL specifications.

pub mod anchors;
mod formula;
pub mod lasso;
mod nnf;
pub mod parse;
mod print;
pub mod random;
pub mod response;
pub mod rtl;
mod simplify;

pub use formula::{Formula, Kind};
pub use nnf::{is_nnf, negate, nnf};
pub use parse::{ParseError, Spans, caret_lines, parse, parse_spanned};
pub use print::{is_bare_ap, shorten};
pub use rtl::{CheckOptions, Code, Diagnostic, RtlReport, Severity, Signature};
pub use simplify::{implies, rewrite, simplify};
