//! The crate's error type. Owns the wording of every failure (what and where);
//! never panics on bad input.

use thiserror::Error;

/// Everything that can go wrong when loading, learning or stepping motions.
#[derive(Debug, Error)]
pub enum MotionError {
    /// A demonstration CSV could not be read.
    #[error("{source_name}:{line}: {message}")]
    Csv {
        source_name: String,
        line: usize,
        message: String,
    },
    /// The demonstrations are unusable for learning (too few samples, time not increasing, ...).
    #[error("cannot learn from the demonstrations: {0}")]
    Learn(String),
    /// A model file is malformed or of an unsupported version.
    #[error("model file {path}: {message}")]
    ModelFile { path: String, message: String },
    /// A runtime input contained NaN or infinity.
    #[error("non-finite input: {0}")]
    NonFinite(&'static str),
    /// An input is out of its admissible range.
    #[error("invalid input: {0}")]
    Invalid(String),
    /// Learning ran out of its time or memory budget, or was cancelled.
    #[error("learning stopped: {0}")]
    Budget(#[from] rtlplan_budget::Exhausted),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
}
