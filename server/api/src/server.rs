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
use crate::routes::{
    assets, automata, health, robot, runs, scenarios, session, specs, sweeps, teach,
};
use crate::state::{App, AppState};
use crate::store::Store;

/// A server listening on `addr`.
pub struct Running {
    pub addr: SocketAddr,
    pub app: AppState,
    /// The token this server made for itself (exposed with no `RTLPLAN_TOKEN`); `None` when
    /// one was configured or the server is loopback-only.
    pub generated_token: Option<String>,
    shutdown: Option<oneshot::Sender<()>>,
    join: tokio::task::JoinHandle<std::io::Result<()>>,
}

impl Running {
    /// The dashboard's URL, carrying the token when one was generated (the URL to print). An
    /// unspecified bind address (`0.0.0.0`, `::`) is shown as loopback, where a container's
    /// published port is reached.
    pub fn dashboard_url(&self) -> String {
        let ip = self.addr.ip();
        let host = match ip {
            _ if !ip.is_unspecified() => self.addr,
            std::net::IpAddr::V4(_) => SocketAddr::from(([127, 0, 0, 1], self.addr.port())),
            std::net::IpAddr::V6(_) => {
                SocketAddr::from((std::net::Ipv6Addr::LOCALHOST, self.addr.port()))
            }
        };
        match &self.generated_token {
            Some(t) => format!("http://{host}/?token={t}"),
            None => format!("http://{host}/"),
        }
    }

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
        .route(
            "/api/session/counter-strategy",
            post(session::counter_strategy),
        )
        .route("/api/runs", post(runs::submit).get(runs::list))
        .route("/api/runs/{id}", get(runs::get).delete(runs::delete))
        .route("/api/runs/{id}/trace", get(runs::trace))
        .route("/api/sweeps", post(sweeps::submit).get(sweeps::list))
        .route("/api/sweeps/{id}", get(sweeps::get).delete(sweeps::delete))
        .route("/api/sweeps/{id}/runs", get(sweeps::runs))
        .route("/api/teach", get(teach::get))
        .route("/api/teach/mode", post(teach::mode))
        .route("/api/teach/tool", post(teach::tool))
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
    #[error("cannot generate a token for the exposed bind address {0}: {1}")]
    Token(SocketAddr, std::io::Error),
    #[error("{0}")]
    Queue(String),
}

/// Load the scenario, recover the store, start the runner and listen. Exposed (not loopback)
/// with no token configured, the server generates one ([`Running::generated_token`]).
pub async fn start(mut config: ServerConfig) -> Result<Running, StartError> {
    let mut generated_token = None;
    if config.token.is_none() && config.exposed() {
        let t = crate::auth::generate_token().map_err(|e| StartError::Token(config.bind, e))?;
        config.token = Some(t.clone());
        generated_token = Some(t);
    }
    // A queue that does not answer is an error now, not at the first sweep.
    if let Some(url) = config.queue.clone() {
        tokio::task::spawn_blocking(move || rtlplan_queue::Queue::connect(&url).map(|_| ()))
            .await
            .unwrap_or(Ok(()))
            .map_err(|e| StartError::Queue(e.to_string()))?;
    }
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
    let config_limits = config.limits.clone();
    let sweeps = crate::sweeps::Sweeps::open(
        &config.data_dir,
        runs.clone(),
        config.limits.clone(),
        config.queue.clone(),
    )
    .map_err(|e| StartError::Store(config.data_dir.display().to_string(), e))?;
    let app = Arc::new(App {
        config,
        live,
        runs,
        sweeps: Arc::new(sweeps),
        ws_clients: AtomicU64::new(0),
        ws_frames_dropped: AtomicU64::new(0),
        ws_frames_sent: AtomicU64::new(0),
        descriptions: Default::default(),
        teach: Default::default(),
        jobs: Arc::new(crate::jobs::Jobs::new(
            config_limits.max_jobs,
            config_limits.max_jobs_per_client,
        )),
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
        // Connect info: the peer address, for the per-client job limit.
        axum::serve(
            listener,
            service.into_make_service_with_connect_info::<SocketAddr>(),
        )
        .with_graceful_shutdown(async move {
            let _ = rx.await;
        })
        .await
    });
    Ok(Running {
        addr,
        app,
        generated_token,
        shutdown: Some(tx),
        join,
    })
}
