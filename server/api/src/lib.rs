//! The axum dashboard server: real-time session, WebSockets, REST batch runs.
