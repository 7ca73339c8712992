//! `rtlplan run <scenario> [--events <timeline.toml>] [--duration <s>] [--seed <n>] [--out <dir>]`:
//! the closed loop headless, as fast as the CPU allows, verified.
//!
//! Prints the one-line JSON summary on stdout; with `--out`, writes `trace.csv`, `trace.json`
//! (summary, applied events, notifications and rows), `summary.json` and `run.mcap` (the run
//! as Foxglove channels, see `rtlplan-foxglove`) there. Exit code 0 when
//! the verdict is `satisfied`, 1 when `violated` or `deadlock`, 2 on bad input.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use rtlplan_runtime::batch::{RunOptions, run as run_batch};
use rtlplan_runtime::{CompiledScenario, Scenario, Timeline, Verdict};

#[derive(clap::Args)]
pub struct Args {
    /// A scenario file, or the name of a shipped one (whiteboard, mannequin, cooking).
    pub scenario: String,
    /// Timeline of timed events (TOML, see specs/README.md), or the name of a shipped one
    /// (whiteboard_fig6, mannequin_fig7).
    #[arg(long)]
    pub events: Option<PathBuf>,
    /// Simulated duration (s).
    #[arg(long, default_value_t = 60.0)]
    pub duration: f64,
    /// Seed of the environment's randomness (camera noise).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Directory for trace.csv, trace.json, summary.json and run.mcap.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub(crate) fn load_scenario(arg: &str) -> Result<Scenario, rtlplan_runtime::Error> {
    let p = Path::new(arg);
    if p.is_file() {
        Scenario::load(p)
    } else {
        Scenario::shipped(arg)
    }
}

/// A timeline file, else a shipped timeline by name (embedded in the binary).
pub(crate) fn load_timeline(
    p: &Path,
    scenario: &Scenario,
) -> Result<Timeline, rtlplan_runtime::Error> {
    if p.is_file() {
        return Timeline::load(p, scenario);
    }
    match p
        .to_str()
        .and_then(rtlplan_runtime::shipped::timeline_source)
    {
        Some(src) => Timeline::parse(src, &p.display().to_string(), scenario),
        None => {
            let shipped: Vec<&str> = rtlplan_runtime::shipped::TIMELINES
                .iter()
                .map(|(n, _)| *n)
                .collect();
            Err(rtlplan_runtime::Error::Io {
                path: p.display().to_string(),
                message: format!(
                    "no such timeline file, nor a shipped timeline (shipped: {})",
                    shipped.join(", ")
                ),
            })
        }
    }
}

pub fn run(args: Args) -> ExitCode {
    let fail = |msg: String| {
        eprintln!("rtlplan run: {msg}");
        ExitCode::from(2)
    };
    let scenario = match load_scenario(&args.scenario) {
        Ok(s) => s,
        Err(e) => return fail(e.to_string()),
    };
    let timeline = match &args.events {
        Some(p) => match load_timeline(p, &scenario) {
            Ok(t) => t,
            Err(e) => return fail(e.to_string()),
        },
        None => Timeline::default(),
    };
    let model = match CompiledScenario::new(&scenario) {
        Ok(m) => m,
        Err(e) => return fail(e.to_string()),
    };
    let opts = RunOptions {
        duration_s: args.duration,
        seed: args.seed,
        record_trace: args.out.is_some(),
        keep_notifications: args.out.is_some(),
    };
    let out = match run_batch(&model, &timeline, &opts) {
        Ok(o) => o,
        Err(e) => return fail(e.to_string()),
    };
    if let Some(dir) = &args.out {
        if let Err(e) = std::fs::create_dir_all(dir) {
            return fail(format!("{}: {e}", dir.display()));
        }
        let trace = out.trace.unwrap_or_default();
        let description = rtlplan_runtime::session::describe(&model);
        let mcap = match rtlplan_foxglove::write_run(&description, &trace.rows, &out.notifications)
        {
            Ok(b) => b,
            Err(e) => return fail(e.to_string()),
        };
        let json = serde_json::json!({
            "summary": out.summary,
            "timeline": timeline,
            "notifications": out.notifications,
            "columns": rtlplan_runtime::record::Trace::CSV_HEADER.split(',').collect::<Vec<_>>(),
            "rows": trace.rows,
        });
        let writes = [
            ("trace.csv", trace.to_csv().into_bytes()),
            ("trace.json", json.to_string().into_bytes()),
            (
                "summary.json",
                (out.summary.to_json_line() + "\n").into_bytes(),
            ),
            ("run.mcap", mcap),
        ];
        for (name, bytes) in writes {
            let p = dir.join(name);
            if let Err(e) = std::fs::write(&p, bytes) {
                return fail(format!("{}: {e}", p.display()));
            }
        }
    }
    println!("{}", out.summary.to_json_line());
    if out.summary.verdict == Verdict::Satisfied {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
