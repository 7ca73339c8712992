//! Server configuration: where to listen, what to load, and every limit a client meets.
//!
//! Owns [`ServerConfig`] and [`Limits`] with their defaults. Read once at start; nothing
//! here changes at run time.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Caps on what a client may ask for. All configurable from the command line.
#[derive(Clone, Debug)]
pub struct Limits {
    /// Request body cap (413 above it).
    pub max_body_bytes: usize,
    /// Longest formula text accepted by `/api/specs/check` and session loads.
    pub max_formula_len: usize,
    /// Most atomic propositions in a formula.
    pub max_aps: usize,
    /// Wall-clock budget of one translation (the translator's own time budget).
    pub translate_timeout: Duration,
    /// Longest batch run, in simulated seconds.
    pub max_run_duration_s: f64,
    /// Wall-clock budget of one batch run (it fails with `time_budget_exceeded` past it).
    pub run_timeout: Duration,
    /// Most events in one batch-run timeline.
    pub max_events: usize,
    /// Timeout of ordinary REST requests (not the WebSocket).
    pub request_timeout: Duration,
    /// Batch runs executing at once, and the threads of a sweep (default: every core; the live
    /// session's real-time thread is separate and keeps its priority).
    pub workers: usize,
    /// Batch runs waiting beyond the running ones (429 past it).
    pub max_queued: usize,
    /// Most runs in one sweep (at most `rtlplan_runtime::sweep::MAX_SWEEP_RUNS`).
    pub max_sweep_runs: u64,
    /// Most WebSocket clients at once (further upgrades get 503).
    pub max_ws_clients: usize,
    /// Most states of an automaton read by `POST /api/automata/hoa`.
    pub max_hoa_states: usize,
    /// Time budget of one CPU-heavy request (spec check with its translation and analysis,
    /// scenario compile): the work stops within 100 ms of it (see `jobs`).
    pub job_timeout: Duration,
    /// Memory a CPU-heavy request may charge to its budget (analysis configurations, ...).
    pub job_memory_bytes: usize,
    /// CPU-heavy requests running at once, over all clients (429 `server_busy` past it).
    pub max_jobs: usize,
    /// CPU-heavy requests one client (peer IP) may run at once (429 `too_many_jobs`).
    pub max_jobs_per_client: usize,
    /// Time budget of one teach-mode learn job (alignment, fit, every roll-out and
    /// leave-one-out model): the job fails with `learning stopped: time budget ...` soon after.
    pub learn_timeout: Duration,
}

/// The machine's cores (1 when unknown): the default number of batch workers.
pub fn every_core() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_body_bytes: 1 << 20,
            max_formula_len: 4096,
            max_aps: 32,
            translate_timeout: Duration::from_secs(10),
            max_run_duration_s: 600.0,
            run_timeout: Duration::from_secs(300),
            max_events: 10_000,
            request_timeout: Duration::from_secs(30),
            workers: every_core(),
            max_queued: 32,
            max_sweep_runs: rtlplan_runtime::sweep::MAX_SWEEP_RUNS,
            max_ws_clients: 256,
            max_hoa_states: 10_000,
            job_timeout: Duration::from_secs(10),
            job_memory_bytes: 512 << 20,
            max_jobs: 4,
            max_jobs_per_client: 2,
            learn_timeout: Duration::from_secs(60),
        }
    }
}

#[derive(Clone, Debug)]
pub struct ServerConfig {
    pub bind: SocketAddr,
    /// Shipped scenario the live session starts with.
    pub scenario: String,
    /// Where batch runs are stored.
    pub data_dir: PathBuf,
    /// `RTLPLAN_TOKEN`: required on mutating requests and WS commands when set. Left `None`
    /// with a non-loopback `bind`, [`crate::start`] generates one (see [`ServerConfig::exposed`]).
    pub token: Option<String>,
    /// Origins allowed by CORS; empty = no CORS headers at all.
    pub cors_origins: Vec<String>,
    pub limits: Limits,
    /// Start the live session paused (tests).
    pub start_paused: bool,
    /// Ask for SCHED_FIFO / a raised nice value for the real-time thread (falls back, logged).
    pub rt_priority: bool,
    /// Sweeps run on this queue's workers (`redis://host:port`); None: on local threads.
    pub queue: Option<String>,
}

impl ServerConfig {
    /// Bound to anything but loopback: reachable from other machines, so never token-free.
    pub fn exposed(&self) -> bool {
        !self.bind.ip().is_loopback()
    }
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            scenario: "whiteboard".into(),
            data_dir: PathBuf::from("rtlplan-data"),
            token: None,
            cors_origins: Vec::new(),
            limits: Limits::default(),
            start_paused: false,
            rt_priority: true,
            queue: None,
        }
    }
}
