//! `rtlplan worker --queue redis://host:port [--name N] [--claim-idle-ms MS]`: take sweep runs
//! from a Redis Streams queue and execute them, until interrupted.
//!
//! Owns the command line of a worker only; the protocol is `rtlplan_queue`. Prints one line
//! per run started / recorded / refused on stderr. Exit code 0 on a clean stop, 1 when the
//! queue fails, 2 when it does not answer at start.

use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

use rtlplan_queue::{QueueError, WorkerEvent, WorkerOptions, work};

#[derive(clap::Args)]
pub struct Args {
    /// The queue (`redis://host:port`).
    #[arg(long)]
    pub queue: String,
    /// Consumer name in the group (default: host name and process id).
    #[arg(long)]
    pub name: Option<String>,
    /// Take over a run another worker left without a sign of life this long (ms).
    #[arg(long, default_value_t = 10_000)]
    pub claim_idle_ms: u64,
    /// Stop after this many runs (default: never).
    #[arg(long)]
    pub max_runs: Option<u64>,
}

pub fn run(args: Args) -> ExitCode {
    let host = std::fs::read_to_string("/etc/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "host".into());
    let consumer = args
        .name
        .unwrap_or_else(|| format!("{host}-{}", std::process::id()));
    let opts = WorkerOptions {
        consumer: consumer.clone(),
        claim_idle_ms: args.claim_idle_ms.max(100),
        max_runs: args.max_runs,
    };
    eprintln!("rtlplan worker {consumer}: taking runs from {}", args.queue);
    let stop = AtomicBool::new(false);
    let r = work(&args.queue, &opts, &stop, &mut |e| match e {
        WorkerEvent::Started { sweep, seed } => {
            eprintln!("rtlplan worker {consumer}: started {sweep} seed {seed}")
        }
        WorkerEvent::Recorded { sweep, seed, first } => eprintln!(
            "rtlplan worker {consumer}: recorded {sweep} seed {seed}{}",
            if *first {
                ""
            } else {
                " (already recorded: kept the first)"
            }
        ),
        WorkerEvent::Refused { sweep, reason } => {
            eprintln!("rtlplan worker {consumer}: refused {sweep}: {reason}")
        }
    });
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e @ QueueError::Unreachable { .. }) => {
            eprintln!("rtlplan worker: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("rtlplan worker: {e}");
            ExitCode::from(1)
        }
    }
}
