//! Assembly and life cycle: the router, the live session, the batch store; start and stop.
//!
//! Owns [`start`] (used by `rtlplan serve` and by the tests, which bind port 0) and
//! [`Running`]. Routes are grouped by resource in `routes/`; this file only wires them and
//! the layers (body limit, request timeout, token, optional CORS). The WebSocket route has
//! no request timeout.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::AtomicU64;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::http::{HeaderValue, StatusCode};
use axum::routing::{any, get, post};
use tokio::sync::oneshot;
use tower_http::timeout::TimeoutLayer;
use utoipa::OpenApi;

use crate::batch::Runs;
use crate::bridge::Live;
use crate::config::ServerConfig;
use crate::routes::{assets, automata, health, robot, runs, scenarios, session, specs, teach};
use crate::state::{App, AppState};
use crate::store::Store;

/// A server listening on `addr`.
pub struct Running {
    pub addr: SocketAddr,
    pub app: AppState,
    shutdown: Option<oneshot::Sender<()>>,
    join: tokio::task::JoinHandle<std::io::Result<()>>,
}

impl Running {
    /// Stop accepting, stop the real-time thread.
    pub async fn stop(mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        let _ = tokio::time::timeout(std::time::Duration::from_secs(5), &mut self.join).await;
        self.app.live.stop();
    }
}

pub fn router(state: AppState) -> Router {
    let limits = &state.config.limits;
    let api = Router::new()
        .route("/api/health", get(health::health))
        .route("/api/metrics", get(health::metrics))
        .route("/api/robot/urdf", get(robot::urdf))
        .route("/api/scenarios", get(scenarios::list))
        .route("/api/scenarios/{name}", get(scenarios::get))
        .route("/api/specs/check", post(specs::check_spec))
        .route("/api/automata/hoa", post(automata::from_hoa))
        .route("/api/session", get(session::get))
        .route("/api/session/load", post(session::load))
        .route("/api/session/commands", post(session::command))
        .route("/api/runs", post(runs::submit).get(runs::list))
        .route("/api/runs/{id}", get(runs::get).delete(runs::delete))
        .route("/api/runs/{id}/trace", get(runs::trace))
        .route("/api/teach", get(teach::get))
        .route("/api/teach/mode", post(teach::mode))
        .route("/api/teach/demos/start", post(teach::start))
        .route("/api/teach/demos/stop", post(teach::stop))
        .route(
            "/api/teach/demos/{id}",
            get(teach::get_demo).delete(teach::delete_demo),
        )
        .route("/api/teach/learn", post(teach::learn))
        .route("/api/teach/jobs/{id}", get(teach::job))
        .route("/api/teach/bind", post(teach::bind))
        .route(
            "/api/openapi.json",
            get(|| async { axum::Json(crate::openapi::ApiDoc::openapi()) }),
        )
        .layer(DefaultBodyLimit::max(limits.max_body_bytes))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::REQUEST_TIMEOUT,
            limits.request_timeout,
        ));
    let mut r = api
        .route("/ws", any(crate::ws::upgrade))
        .route("/foxglove", any(crate::foxglove_ws::upgrade))
        .fallback(assets::fallback)
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            crate::auth::require_token,
        ));
    if !state.config.cors_origins.is_empty() {
        let origins: Vec<HeaderValue> = state
            .config
            .cors_origins
            .iter()
            .filter_map(|o| o.parse().ok())
            .collect();
        r = r.layer(
            tower_http::cors::CorsLayer::new()
                .allow_origin(origins)
                .allow_methods(tower_http::cors::Any)
                .allow_headers(tower_http::cors::Any),
        );
    }
    r.with_state(state)
}

#[derive(Debug, thiserror::Error)]
pub enum StartError {
    #[error("cannot load scenario `{0}`: {1}")]
    Scenario(String, String),
    #[error("data directory {0}: {1}")]
    Store(String, std::io::Error),
    #[error("cannot listen on {0}: {1}")]
    Bind(SocketAddr, std::io::Error),
    #[error("cannot start the real-time thread: {0}")]
    Runner(std::io::Error),
}

/// Load the scenario, recover the store, start the runner and listen.
pub async fn start(config: ServerConfig) -> Result<Running, StartError> {
    let name = config.scenario.clone();
    let session = tokio::task::spawn_blocking(move || {
        let s = crate::scenarios::shipped(&name).map_err(|e| e.body.message)?;
        rtlplan_runtime::Session::new(&s, 0).map_err(|e| e.to_string())
    })
    .await
    .unwrap_or_else(|_| Err("the scenario compiler panicked".into()))
    .map_err(|e| StartError::Scenario(config.scenario.clone(), e))?;
    let (store, recovered) = Store::open(&config.data_dir)
        .map_err(|e| StartError::Store(config.data_dir.display().to_string(), e))?;
    let listener = tokio::net::TcpListener::bind(config.bind)
        .await
        .map_err(|e| StartError::Bind(config.bind, e))?;
    let addr = listener
        .local_addr()
        .map_err(|e| StartError::Bind(config.bind, e))?;
    let live = Live::start(
        session,
        config.start_paused,
        config.rt_priority,
        config.limits.translate_timeout * 3,
    )
    .map_err(StartError::Runner)?;
    let runs = Arc::new(Runs::open(store, recovered, config.limits.clone()));
    let app = Arc::new(App {
        config,
        live,
        runs,
        ws_clients: AtomicU64::new(0),
        ws_frames_dropped: AtomicU64::new(0),
        ws_frames_sent: AtomicU64::new(0),
        descriptions: Default::default(),
        teach: Default::default(),
    });
    // Health answers 200 once the session runs: wait for its first frame (5 s at most).
    let t0 = std::time::Instant::now();
    while app.live.latest().published.is_none() && t0.elapsed() < std::time::Duration::from_secs(5)
    {
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    }
    let (tx, rx) = oneshot::channel::<()>();
    let service = router(app.clone());
    let join = tokio::spawn(async move {
        axum::serve(listener, service)
            .with_graceful_shutdown(async move {
                let _ = rx.await;
            })
            .await
    });
    Ok(Running {
        addr,
        app,
        shutdown: Some(tx),
        join,
    })
}
