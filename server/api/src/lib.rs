//! The axum dashboard server: real-time session, WebSockets, REST batch runs.
//!
//! Owns everything between the network and `rtlplan_runtime`: the real-time runner thread
//! ([`rt`]), the async bridge that fans its telemetry out, the REST routes, the WebSocket
//! `/ws`, the Foxglove WebSocket endpoint `/foxglove` ([`foxglove_ws`]), the on-disk run store, the batch worker pool and sweeps. Must not touch the closed loop itself:
//! sessions, batch runs and spec compilation are the runtime's and the logic crates'.
//! Protocol: docs/protocol.md; OpenAPI at `/api/openapi.json`.

mod auth;
pub mod background;
pub mod batch;
pub mod bridge;
pub mod command;
pub mod config;
pub mod error;
mod foxglove_ws;
pub mod jobs;
mod openapi;
mod routes;
pub mod rt;
mod runtime_error;
pub mod scenarios;
pub mod server;
pub mod specs;
pub mod state;
pub mod store;
pub mod sweeps;
pub mod teach;
pub mod wire;
mod ws;

pub use config::{Limits, ServerConfig};
pub use error::{ApiError, Detail, ErrorBody, Span};
pub use openapi::ApiDoc;
pub use server::{Running, StartError, router, start};
