//! The axum dashboard server: real-time session, WebSockets, REST batch runs.
//!
//! Owns everything between the network and `rtlplan_runtime`: the real-time runner thread
//! ([`rt`]), the async bridge that fans its telemetry out, the REST routes, the WebSocket,
//! the on-disk run store and the batch worker pool. Must not touch the closed loop itself:
//! sessions, batch runs and spec compilation are the runtime's and the logic crates'.

pub mod error;
pub mod rt;

pub use error::{ApiError, Detail, ErrorBody, Span};
