//! `rtlplan sweep <scenario> --runs N --duration S [--seed S0] [--events T | --random-events …]`:
//! one scenario over a range of seeds on every core, and the statistics of the runs.
//!
//! A progress bar (done/total, runs per second, ETA) goes to stderr; stdout gets one JSON line
//! per run with `--per-run`, then always the aggregate as the final JSON line. Exit code 0 when
//! every run is `satisfied`, 1 otherwise, 2 on bad input. The runs are
//! `rtlplan_runtime::sweep::run_parallel`, the same code the server's `POST /api/sweeps` runs;
//! with `--queue URL` they go to the workers of that queue (`rtlplan_queue`), same statistics.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use rtlplan_runtime::CompiledScenario;
use rtlplan_runtime::sweep::{
    Aggregate, DEFAULT_WORST_K, SweepEvents, SweepRun, SweepSpec, aggregate, run_parallel,
};
use rtlplan_runtime::timeline::RandomEvents;
use serde::Serialize;

use crate::run::{load_scenario, load_timeline};

#[derive(clap::Args)]
pub struct Args {
    /// A scenario file, or the name of a shipped one (whiteboard, mannequin, cooking).
    pub scenario: String,
    /// Number of runs (seeds `--seed` .. `--seed` + N).
    #[arg(long)]
    pub runs: u64,
    /// Simulated duration of each run (s); `duration_s` in REST bodies.
    #[arg(long, alias = "duration-s", default_value_t = 60.0)]
    pub duration: f64,
    /// First seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// One timeline for every run: a file or a shipped name (whiteboard_fig6, mannequin_fig7).
    #[arg(long, conflicts_with = "random_events")]
    pub events: Option<PathBuf>,
    /// A random timeline per seed from the scenario's generator.
    #[arg(long)]
    pub random_events: bool,
    /// Random events: mean events per simulated second (Poisson); default: the generator's mix.
    #[arg(long, requires = "random_events")]
    pub event_rate: Option<f64>,
    /// Random events: allowed kinds, comma-separated (set, clear, stain, drop, push, gesture,
    /// person_enters, person_leaves, towel_dries); default: all that apply.
    #[arg(long, requires = "random_events", value_delimiter = ',')]
    pub event_kinds: Vec<String>,
    /// Random events: push force range `LOW,HIGH` (N).
    #[arg(long, requires = "random_events", value_delimiter = ',')]
    pub push_force: Option<Vec<f64>>,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Worst runs listed per statistic.
    #[arg(long, default_value_t = DEFAULT_WORST_K)]
    pub worst: usize,
    /// Also print each run's line on stdout as it finishes.
    #[arg(long)]
    pub per_run: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Run on the workers of this queue (`redis://host:port`, see `rtlplan worker`) instead of
    /// this machine's cores.
    #[arg(long)]
    pub queue: Option<String>,
}

/// The sweep on a queue's workers: the scenario travels as text with its hash.
fn on_queue(
    url: &str,
    arg: &str,
    scenario: &rtlplan_runtime::Scenario,
    spec: &SweepSpec,
    cancel: &AtomicBool,
    on_done: &(dyn Fn(&SweepRun) + Sync),
) -> Result<Vec<SweepRun>, String> {
    let (text, file) = if std::path::Path::new(arg).is_file() {
        let t = std::fs::read_to_string(arg).map_err(|e| format!("{arg}: {e}"))?;
        (t, arg.to_string())
    } else {
        let t = rtlplan_runtime::shipped::scenario_source(arg)
            .ok_or_else(|| format!("no shipped scenario `{arg}`"))?;
        (t.to_string(), format!("specs/{arg}.toml"))
    };
    let queue = rtlplan_queue::Queue::connect(url).map_err(|e| e.to_string())?;
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let id = format!("cli-{}-{nanos}", std::process::id());
    let job = rtlplan_queue::SweepJob::new(&id, &text, &file, scenario, spec);
    queue
        .run_sweep(&job, cancel, std::time::Duration::from_secs(30), &mut |r| {
            on_done(r)
        })
        .map_err(|e| e.to_string())
}

/// The final JSON line.
#[derive(Serialize)]
struct Report<'a> {
    scenario: &'a str,
    seed0: u64,
    runs: u64,
    duration_s: f64,
    /// Threads on this machine; 0 when the runs went to a queue's workers.
    workers: usize,
    wall_s: f64,
    runs_per_s: f64,
    aggregate: &'a Aggregate,
}

/// `[#####.....] 12/100  3.1 runs/s  ETA 28 s` on one stderr line.
fn bar(done: u64, total: u64, elapsed_s: f64) -> String {
    const W: u64 = 30;
    let filled = (done * W).checked_div(total).unwrap_or(W);
    let rate = if elapsed_s > 0.0 {
        done as f64 / elapsed_s
    } else {
        0.0
    };
    let eta = if rate > 0.0 {
        format!("{:.0} s", (total - done) as f64 / rate)
    } else {
        "?".into()
    };
    format!(
        "\r[{}{}] {done}/{total}  {rate:.2} runs/s  ETA {eta}  ",
        "#".repeat(filled as usize),
        ".".repeat((W - filled) as usize)
    )
}

pub fn spec_from(args: &Args, scenario: &rtlplan_runtime::Scenario) -> Result<SweepSpec, String> {
    let events = if let Some(p) = &args.events {
        SweepEvents::Fixed(load_timeline(p, scenario).map_err(|e| e.to_string())?)
    } else if args.random_events {
        let mut p = RandomEvents {
            rate_per_s: args.event_rate,
            kinds: args.event_kinds.clone(),
            ..RandomEvents::default()
        };
        if let Some(f) = &args.push_force {
            let &[lo, hi] = f.as_slice() else {
                return Err(format!(
                    "--push-force: expected LOW,HIGH (two numbers), got {} value(s)",
                    f.len()
                ));
            };
            p.push_force_n = [lo, hi];
        }
        SweepEvents::Random(p)
    } else {
        SweepEvents::None
    };
    let spec = SweepSpec {
        seed0: args.seed,
        runs: args.runs,
        duration_s: args.duration,
        events,
    };
    spec.validate(24.0 * 3600.0)
        .map_err(|(field, m)| format!("{field}: {m}"))?;
    Ok(spec)
}

pub fn run(args: Args) -> ExitCode {
    let fail = |msg: String| {
        eprintln!("rtlplan sweep: {msg}");
        ExitCode::from(2)
    };
    let scenario = match load_scenario(&args.scenario) {
        Ok(s) => s,
        Err(e) => return fail(e.to_string()),
    };
    let spec = match spec_from(&args, &scenario) {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    let model = match CompiledScenario::new(&scenario) {
        Ok(m) => m,
        Err(e) => return fail(e.to_string()),
    };
    let workers = args
        .workers
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let start = Instant::now();
    let done = AtomicU64::new(0);
    let out = Mutex::new(std::io::stdout());
    let cancel = AtomicBool::new(false);
    let on_done = |r: &SweepRun| {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        if args.per_run {
            let line = serde_json::to_string(r).unwrap_or_default();
            let mut o = out.lock().unwrap_or_else(|p| p.into_inner());
            let _ = writeln!(o, "{line}");
        }
        if !args.quiet {
            eprint!("{}", bar(n, spec.runs, start.elapsed().as_secs_f64()));
        }
    };
    if !args.quiet {
        eprint!("{}", bar(0, spec.runs, 0.0));
    }
    let result = match &args.queue {
        None => run_parallel(&model, &spec, workers, &cancel, &on_done).map_err(|e| e.to_string()),
        Some(url) => on_queue(url, &args.scenario, &scenario, &spec, &cancel, &on_done),
    };
    let runs = match result {
        Ok(r) => r,
        Err(e) => {
            if !args.quiet {
                eprintln!();
            }
            return fail(e);
        }
    };
    if !args.quiet {
        eprintln!();
    }
    let wall_s = start.elapsed().as_secs_f64();
    let agg = aggregate(&runs, args.worst);
    let workers = if args.queue.is_some() { 0 } else { workers };
    let report = Report {
        scenario: &scenario.name,
        seed0: spec.seed0,
        runs: spec.runs,
        duration_s: spec.duration_s,
        workers,
        wall_s,
        runs_per_s: runs.len() as f64 / wall_s.max(1e-9),
        aggregate: &agg,
    };
    println!("{}", serde_json::to_string(&report).unwrap_or_default());
    if agg.verdicts.satisfied == agg.runs {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
