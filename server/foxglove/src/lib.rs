//! Runs and the live session as Foxglove sees them: channels with well-known schemas, MCAP
//! recordings, and the messages the live Foxglove WebSocket endpoint (`rtlplan-api`'s
//! `/foxglove`) sends.
//!
//! Owns: the channel set ([`Topic`]) and the rendering of a trace row / frame and a
//! notification into JSON messages ([`Encoder`]); the JSON Schemas ([`schema`]); the URDF
//! link transforms ([`transforms`]); the scene drawing ([`scene`]); the MCAP file
//! ([`write_run`]). Must not touch the session or the server: it renders what they record.
//!
//! Encoding: JSON messages with `jsonschema` schemas. Foxglove decodes JSON natively and
//! recognises `foxglove.FrameTransforms`, `foxglove.SceneUpdate` and `foxglove.Log` by schema
//! name, so the 3D, Log and Plot panels work without configuration; JSON needs no code
//! generation or extra dependency (protobuf would need prost and the Foxglove .proto files)
//! and any MCAP reader can decode it. Timestamps are simulated time, 0 = the run's start.
//!
//! Why `mcap` + our own schemas rather than the official `foxglove` SDK crate: the SDK's
//! WebSocket server binds its own TCP listener (its own tokio-tungstenite server), so it
//! cannot share our axum router, its body limits and our token check; its default features
//! pull rustls/aws-lc-rs, zstd and lz4 C builds and protobuf schemas — heavy for 2-core CI,
//! where `mcap` with only its `lz4` feature adds a handful of small crates (one C file). The
//! protocol itself (`foxglove.websocket.v1`) is a few JSON ops and one binary frame layout,
//! served by `rtlplan-api` on its own route so the same authentication applies.

mod channels;
mod error;
mod mcap_file;
pub mod scene;
pub mod schema;
pub mod time;
pub mod transforms;

pub use channels::{Encoder, SCENE_HZ, Topic, log_entry, robot_description};
pub use error::Error;
pub use mcap_file::{topic_rate_hz, write_run};
pub use schema::SchemaId;
