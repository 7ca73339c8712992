//! Positions in user-written text: [`Located`] (a problem at file:line:column, in a field)
//! and [`line_col`] (byte offset to 1-based line and column).
//!
//! Owns the arithmetic of locations only, so that every error type (scenario and timeline
//! files in `error`, specification diagnostics in `diagnostics`) reports
//! positions the same way. Must not know any file format.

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
