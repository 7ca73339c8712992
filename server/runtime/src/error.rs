//! The runtime's one error type. Errors in user files carry the file, line, column and the
//! field path (`controllable[2].epsilon_m`) so the user can find what to fix.

use std::fmt;

/// A problem at a place in a user-edited file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Located {
    pub file: String,
    /// 1-based line and column; 0 when the position is unknown (e.g. a missing field).
    pub line: usize,
    pub col: usize,
    /// Dotted path of the offending field, empty for syntax errors.
    pub field: String,
    pub message: String,
}

impl fmt::Display for Located {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if self.line > 0 {
            write!(f, ":{}:{}", self.line, self.col)?;
        }
        if !self.field.is_empty() {
            write!(f, ": field `{}`", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl Located {
    /// Locate byte offset `at` of `src`.
    pub fn at(
        file: &str,
        src: &str,
        at: Option<usize>,
        field: &str,
        message: impl Into<String>,
    ) -> Located {
        let (line, col) = match at {
            Some(off) => line_col(src, off),
            None => (0, 0),
        };
        Located {
            file: file.to_string(),
            line,
            col,
            field: field.to_string(),
            message: message.into(),
        }
    }
}

/// 1-based (line, column) of byte offset `off` in `src` (column in characters).
pub fn line_col(src: &str, off: usize) -> (usize, usize) {
    let off = off.min(src.len());
    let before = &src[..src.floor_char_boundary(off)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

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
