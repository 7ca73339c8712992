//! `rtlplan serve [--bind 127.0.0.1:8080] [--scenario whiteboard] [--data-dir <dir>]`, also what
//! the binary does with no subcommand.
//!
//! Owns the command line of the server only; everything else is `rtlplan_api`.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use rtlplan_api::{Limits, ServerConfig};

#[derive(clap::Args, Clone, Debug)]
pub struct Args {
    /// Address to listen on (loopback by default; 0.0.0.0:8080 in containers). Anything but
    /// loopback without RTLPLAN_TOKEN set generates a token, printed in the dashboard URL.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// Shipped scenario the live session starts with.
    #[arg(long, default_value = "whiteboard")]
    pub scenario: String,
    /// Directory where batch runs are stored.
    #[arg(long, default_value = "rtlplan-data")]
    pub data_dir: PathBuf,
    /// Allow CORS from these origins (comma-separated); none by default.
    #[arg(long, value_delimiter = ',')]
    pub cors_origin: Vec<String>,
    /// Request body cap in bytes.
    #[arg(long, default_value_t = 1 << 20)]
    pub max_body_bytes: usize,
    /// Longest formula accepted, in bytes.
    #[arg(long, default_value_t = 4096)]
    pub max_formula_len: usize,
    /// Most atomic propositions in a formula.
    #[arg(long, default_value_t = 32)]
    pub max_aps: usize,
    /// Translation time budget in seconds.
    #[arg(long, default_value_t = 10.0)]
    pub translate_timeout_s: f64,
    /// Longest batch run in simulated seconds.
    #[arg(long, default_value_t = 600.0)]
    pub max_run_duration_s: f64,
    /// REST request timeout in seconds.
    #[arg(long, default_value_t = 30.0)]
    pub request_timeout_s: f64,
    /// Batch runs executing at once, and threads per sweep (default: every core).
    #[arg(long, default_value_t = rtlplan_api::config::every_core())]
    pub workers: usize,
    /// Most runs in one sweep.
    #[arg(long, default_value_t = rtlplan_runtime::sweep::MAX_SWEEP_RUNS)]
    pub max_sweep_runs: u64,
    /// Batch runs allowed to wait (429 past it).
    #[arg(long, default_value_t = 32)]
    pub max_queued: usize,
    /// Time budget of one CPU-heavy request (spec check, compile), in seconds.
    #[arg(long, default_value_t = 10.0)]
    pub job_timeout_s: f64,
    /// CPU-heavy requests running at once (429 past it).
    #[arg(long, default_value_t = 4)]
    pub max_jobs: usize,
    /// CPU-heavy requests one client may run at once (429 past it).
    #[arg(long, default_value_t = 2)]
    pub max_jobs_per_client: usize,
    /// Do not ask for SCHED_FIFO / a raised nice value for the real-time thread.
    #[arg(long)]
    pub no_rt_priority: bool,
    /// Run sweeps on the workers of this queue (`redis://host:port`, see `rtlplan worker`).
    #[arg(long)]
    pub queue: Option<String>,
}

impl Default for Args {
    fn default() -> Self {
        Args {
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            scenario: "whiteboard".into(),
            data_dir: PathBuf::from("rtlplan-data"),
            cors_origin: Vec::new(),
            max_body_bytes: 1 << 20,
            max_formula_len: 4096,
            max_aps: 32,
            translate_timeout_s: 10.0,
            max_run_duration_s: 600.0,
            request_timeout_s: 30.0,
            workers: rtlplan_api::config::every_core(),
            max_queued: 32,
            job_timeout_s: 10.0,
            max_jobs: 4,
            max_jobs_per_client: 2,
            max_sweep_runs: rtlplan_runtime::sweep::MAX_SWEEP_RUNS,
            no_rt_priority: false,
            queue: None,
        }
    }
}

fn secs(s: f64, name: &str) -> Result<Duration, String> {
    Duration::try_from_secs_f64(s)
        .map_err(|_| format!("--{name} {s}: expected a non-negative number of seconds"))
}

pub fn run(args: Args) -> ExitCode {
    let limits = match (|| -> Result<Limits, String> {
        Ok(Limits {
            max_body_bytes: args.max_body_bytes,
            max_formula_len: args.max_formula_len,
            max_aps: args.max_aps,
            translate_timeout: secs(args.translate_timeout_s, "translate-timeout-s")?,
            max_run_duration_s: args.max_run_duration_s,
            request_timeout: secs(args.request_timeout_s, "request-timeout-s")?,
            workers: args.workers.max(1),
            max_queued: args.max_queued,
            job_timeout: secs(args.job_timeout_s, "job-timeout-s")?,
            max_jobs: args.max_jobs.max(1),
            max_jobs_per_client: args.max_jobs_per_client.max(1),
            max_sweep_runs: args.max_sweep_runs,
            ..Limits::default()
        })
    })() {
        Ok(l) => l,
        Err(e) => {
            eprintln!("rtlplan serve: {e}");
            return ExitCode::from(2);
        }
    };
    let token = std::env::var("RTLPLAN_TOKEN")
        .ok()
        .filter(|t| !t.is_empty());
    let config = ServerConfig {
        bind: args.bind,
        scenario: args.scenario,
        data_dir: args.data_dir,
        token,
        cors_origins: args.cors_origin,
        limits,
        start_paused: false,
        rt_priority: !args.no_rt_priority,
        queue: args.queue,
    };
    let rt = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("rtlplan serve: cannot start the async runtime: {e}");
            return ExitCode::from(1);
        }
    };
    rt.block_on(async move {
        let running = match rtlplan_api::start(config).await {
            Ok(r) => r,
            Err(e) => {
                eprintln!("rtlplan serve: {e}");
                return ExitCode::from(1);
            }
        };
        eprintln!(
            "rtlplan serve: listening on http://{} (scenario `{}`)",
            running.addr,
            running.app.live.current().scenario.name
        );
        if running.generated_token.is_some() {
            eprintln!(
                "rtlplan serve: {} is not loopback and RTLPLAN_TOKEN is unset: commands need the token generated for this run; open the dashboard at\n    {}",
                running.addr.ip(),
                running.dashboard_url()
            );
        }
        shutdown_signal().await;
        eprintln!("rtlplan serve: shutting down");
        running.stop().await;
        ExitCode::SUCCESS
    })
}

/// Ctrl-C, or SIGTERM (`docker stop`).
async fn shutdown_signal() {
    #[cfg(unix)]
    {
        if let Ok(mut term) =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
            return;
        }
    }
    let _ = tokio::signal::ctrl_c().await;
}
