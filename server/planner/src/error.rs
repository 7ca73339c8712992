//! Errors of compiling a planner model. Owns nothing else.

/// Why a planner model could not be compiled.
#[derive(Clone, PartialEq, Eq, Debug, thiserror::Error)]
pub enum PlannerError {
    /// An AP of the automaton is in neither the uncontrollable nor the controllable list.
    #[error("automaton proposition `{0}` is declared neither uncontrollable nor controllable")]
    Undeclared(String),
    /// A name appears twice across the two lists.
    #[error("proposition `{0}` is declared twice")]
    DeclaredTwice(String),
    /// A documented size limit was exceeded.
    #[error("specification too large for the planner: {0}")]
    TooLarge(String),
}
