//! The runtime's one error type. Errors in user files carry the file, line, column and the
//! field path (`controllable[2].epsilon_m`) so the user can find what to fix
//! ([`Located`], see [`crate::location`]); a specification or scenario that does not
//! compile carries its structured, located [`Diagnostics`] (there is no unlocated
//! "specification" error).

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
    /// The specification does not compile: located diagnostics (RTL check, translation,
    /// planner, and the scenario's safety sets and motions), see the `compile` module.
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

impl From<Diagnostics> for Error {
    /// A compile that stopped at its budget is [`Error::Exhausted`] (the caller's limit);
    /// any other failed compile [`Error::Compile`].
    fn from(d: Diagnostics) -> Error {
        match d.exhausted {
            Some(x) => Error::Exhausted(x),
            None => Error::Compile(d),
        }
    }
}

impl Error {
    /// This error as a compile's finding with `code` (a file error at its field and
    /// position, anything else about `file` as a whole).
    pub fn into_diagnostics(self, code: &str, file: &str) -> Diagnostics {
        match self {
            Error::File(l) => Diagnostics::located(code, &l),
            Error::Compile(d) => d,
            Error::Exhausted(x) => Diagnostics::exhausted(x),
            other => Diagnostics::file_error(file, code, other.to_string()),
        }
    }
}
