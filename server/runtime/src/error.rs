//! The runtime's one error type. Errors in user files carry the file, line, column and the
//! field path (`controllable[2].epsilon_m`) so the user can find what to fix
//! ([`Located`], see [`crate::location`]); a specification that does not compile carries
//! its structured [`Diagnostics`].

pub use crate::location::{Located, line_col};

use crate::diagnostics::Diagnostics;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scenario or timeline file is malformed or inconsistent.
    #[error("{0}")]
    File(Located),
    /// A file could not be read.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    /// The specification is not usable (RTL check, translation, Assumption 1).
    #[error("specification: {0}")]
    Spec(String),
    /// The specification does not compile: located diagnostics (RTL check, translation,
    /// planner), see the `compile` module.
    #[error("{0}")]
    Compile(Diagnostics),
    /// The compile ran out of its budget (time, memory, or cancelled): not the
    /// specification's fault, the caller's limit.
    #[error("compile stopped: {0}")]
    Exhausted(rtlplan_budget::Exhausted),
    /// A block (motion model, robot, planner) refused its configuration.
    #[error("{block}: {message}")]
    Block {
        block: &'static str,
        message: String,
    },
}

impl From<Located> for Error {
    fn from(l: Located) -> Error {
        Error::File(l)
    }
}
