//! `rtlplan`: the one binary. Each subcommand lives in its own module with its
//! clap arguments and a `run` returning the process exit code.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod check;
mod learn;
mod plan;
mod run;
mod serve;
mod spec_arg;
mod sweep;
mod translate;
mod worker;

#[derive(Parser)]
#[command(
    name = "rtlplan",
    version,
    about = "Reactive temporal-logic planning and control for a simulated Franka Panda"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Translate an LTL formula into a state-based Büchi automaton.
    Translate(translate::Args),
    /// Check a specification against the RTL grammar and report automaton statistics.
    Check(check::Args),
    /// Learn a nominal motion from demonstrations (or generate the shipped ones first).
    Learn(learn::Args),
    /// Plan from every (reachable state, environment valuation), or analyse the specification.
    Plan(plan::Args),
    /// Run a scenario headless (closed loop, batch clock), verify it, write the trace.
    Run(run::Args),
    /// Run a scenario over a range of seeds on every core and print the statistics.
    Sweep(sweep::Args),
    /// Take sweep runs from a queue (`--queue redis://host:port`) and execute them.
    Worker(worker::Args),
    /// Serve the dashboard: the live session in real time, WebSocket, REST batch runs (the default).
    Serve(serve::Args),
}

/// Rust ignores SIGPIPE, so `println!` panics once the reader of a pipe has gone
/// (`rtlplan plan --all | head`). The one-shot commands take the Unix default back and end
/// quietly, as `cat` does. The server, the worker and sweeps keep ignoring it: a closed socket
/// is an error to handle there, never a reason to die.
fn end_quietly_on_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: called first in main, before any thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if matches!(
        cli.command,
        Some(
            Command::Translate(_)
                | Command::Check(_)
                | Command::Learn(_)
                | Command::Plan(_)
                | Command::Run(_)
        )
    ) {
        end_quietly_on_closed_pipe();
    }
    match cli.command {
        Some(Command::Translate(args)) => translate::run(args),
        Some(Command::Check(args)) => check::run(args),
        Some(Command::Learn(args)) => learn::run(args),
        Some(Command::Plan(args)) => plan::run(args),
        Some(Command::Run(args)) => run::run(args),
        Some(Command::Serve(args)) => serve::run(args),
        Some(Command::Sweep(args)) => sweep::run(args),
        Some(Command::Worker(args)) => worker::run(args),
        None => serve::run(serve::Args::default()),
    }
}
