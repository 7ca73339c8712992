//! Shared server state, behind one `Arc`, handed to every handler.
//!
//! Owns [`App`] (config, live session bridge, batch runs, counters) and [`ApiJson`], the JSON
//! extractor whose rejections come back in the [`ApiError`] shape. Holds no logic.

use std::collections::HashMap;
use std::sync::atomic::AtomicU64;
use std::sync::{Arc, Mutex};

use axum::extract::{FromRequest, Request};
use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::batch::Runs;
use crate::bridge::Live;
use crate::config::ServerConfig;
use crate::error::ApiError;

pub struct App {
    pub config: ServerConfig,
    pub live: Arc<Live>,
    pub runs: Arc<Runs>,
    pub sweeps: Arc<crate::sweeps::Sweeps>,
    pub ws_clients: AtomicU64,
    pub ws_frames_dropped: AtomicU64,
    pub ws_frames_sent: AtomicU64,
    /// Descriptions of shipped scenarios by name, compiled once on first request.
    pub descriptions: Mutex<HashMap<String, Arc<Value>>>,
    /// Teach mode: demos, learned motions, learn jobs.
    pub teach: Arc<crate::teach::Teach>,
    /// CPU-heavy requests running now, under their budgets.
    pub jobs: Arc<crate::jobs::Jobs>,
}

pub type AppState = Arc<App>;

/// `axum::Json` with rejections (malformed JSON, wrong content type, body too large) as
/// [`ApiError`]; returns the parsed value and the raw JSON (for storing requests verbatim).
pub struct ApiJson<T>(pub T);

impl<S: Send + Sync, T: DeserializeOwned> FromRequest<S> for ApiJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        match axum::Json::<T>::from_request(req, state).await {
            Ok(axum::Json(v)) => Ok(ApiJson(v)),
            Err(r) => Err(r.into()),
        }
    }
}
