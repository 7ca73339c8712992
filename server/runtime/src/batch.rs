//! The batch clock: run a session as fast as the CPU allows.
//!
//! Owns [`run`] and [`run_with`]: schedule a timeline, step the very same [`Session`] the
//! real-time server steps, for a simulated duration (extended until the recorded (σ_u, σ_c)
//! letter has been stable for [`SETTLED_S`] with the executed behaviour's proposition true in
//! it and no push window is open, at most [`MAX_SETTLE_S`], so the final segment the verifier
//! loops on is a settled one and every push's recovery is judged), then verify. Deterministic for (scenario, timeline, seed):
//! nothing here reads the wall clock except to report the real-time factor, and the progress
//! hook only observes (it can stop a run, never change one), so `rtlplan run` and the server's
//! REST runs produce the same summary and trace. Must not touch the blocks or the verifier.

use std::sync::Arc;
use std::time::Instant;

use crate::compiled::CompiledScenario;
use crate::error::Error;
use crate::notify::Notification;
use crate::record::{ReachEpisode, RunStats, Trace};
use crate::session::Session;
use crate::summary::Summary;
use crate::timeline::Timeline;
use crate::verify::{SETTLED_S, summarize};

/// Longest extension of a run past its duration while waiting for a settled letter (s).
pub const MAX_SETTLE_S: f64 = 30.0;

/// Ticks between two calls of a [`run_with`] progress hook (0.5 simulated seconds): the
/// longest a cancellation waits.
pub const PROGRESS_PERIOD_TICKS: u64 = 500;

/// What a batch run produced.
pub struct RunOutput {
    pub summary: Summary,
    pub trace: Option<Trace>,
    /// Every notification, in order (the batch host drains the queue each tick).
    pub notifications: Vec<Notification>,
    /// Counters, behaviour sequence with start times, reach episodes, applied events.
    pub stats: RunStats,
    /// The reach episode still running at the end, if any (closed ones are in
    /// `stats.reach_log`).
    pub open_reach: Option<ReachEpisode>,
}

/// Options of a batch run.
#[derive(Clone, Copy, Debug)]
pub struct RunOptions {
    pub duration_s: f64,
    pub seed: u64,
    pub record_trace: bool,
    /// Keep notifications (plans, events) for the output.
    pub keep_notifications: bool,
}

/// Where a running batch run is, as its progress hook sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Simulated time reached (s).
    pub sim_time_s: f64,
    /// `sim_time_s / duration_s`, at most 1; while settling it stays below 1 (0.99) because
    /// the end of the settle phase is not known in advance.
    pub fraction: f64,
    /// Past the requested duration, waiting for a settled letter.
    pub settling: bool,
}

/// The hook's answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    Continue,
    /// Stop before the next tick; the run ends with [`RunOutcome::Cancelled`].
    Cancel,
}

/// How a [`run_with`] run ended.
pub enum RunOutcome {
    Finished(Box<RunOutput>),
    /// The hook asked to stop at this simulated time; nothing was verified.
    Cancelled {
        sim_time_s: f64,
    },
}

/// Run `model` under `timeline` for `duration_s` of simulated time.
pub fn run(
    model: &Arc<CompiledScenario>,
    timeline: &Timeline,
    opts: &RunOptions,
) -> Result<RunOutput, Error> {
    match run_with(model, timeline, opts, &mut |_| Control::Continue)? {
        RunOutcome::Finished(out) => Ok(*out),
        // The no-op hook never cancels.
        RunOutcome::Cancelled { sim_time_s } => Err(Error::Block {
            block: "run",
            message: format!("cancelled at {sim_time_s} s"),
        }),
    }
}

/// [`run`] with a progress hook, called before the first tick and then every
/// [`PROGRESS_PERIOD_TICKS`] ticks (also through the settle phase); returning
/// [`Control::Cancel`] stops the run before the next tick. The hook cannot alter the run, so
/// the output equals [`run`]'s for the same (scenario, timeline, seed).
pub fn run_with(
    model: &Arc<CompiledScenario>,
    timeline: &Timeline,
    opts: &RunOptions,
    progress: &mut dyn FnMut(&Progress) -> Control,
) -> Result<RunOutcome, Error> {
    if !(opts.duration_s.is_finite() && opts.duration_s > 0.0 && opts.duration_s <= 24.0 * 3600.0) {
        return Err(Error::Block {
            block: "run",
            message: format!("duration {} s must be within (0, 86400] s", opts.duration_s),
        });
    }
    let mut session = Session::with_model(Arc::clone(model), opts.seed)?;
    session.schedule(timeline.clone());
    if opts.record_trace {
        session.enable_trace(opts.duration_s);
    }
    let ticks = (opts.duration_s * 1000.0).round() as u64;
    let mut notifications = Vec::new();
    let start = Instant::now();
    let mut report = |session: &Session, settling: bool| -> Control {
        let t = session.sim_time_s();
        let fraction = if settling {
            0.99
        } else {
            (t / opts.duration_s).min(1.0)
        };
        progress(&Progress {
            sim_time_s: t,
            fraction,
            settling,
        })
    };
    let cancelled = |session: &Session| {
        Ok(RunOutcome::Cancelled {
            sim_time_s: session.sim_time_s(),
        })
    };
    for i in 0..ticks {
        if i.is_multiple_of(PROGRESS_PERIOD_TICKS) && report(&session, false) == Control::Cancel {
            return cancelled(&session);
        }
        session.step();
        while let Some(n) = session.poll_notification() {
            if opts.keep_notifications {
                notifications.push(n);
            }
        }
    }
    // Settle: the verifier takes the final letter run as the lasso's cycle, so end in a settled
    // state — keep stepping (no new events) until the letter has been stable SETTLED_S and the
    // executed behaviour's proposition is true in it, at most MAX_SETTLE_S more. A letter can
    // stay the same for seconds while the robot is mid-action (a 6 s reach to the squeeze
    // pose): ending there would hold the unanswered trigger forever in the settled lasso
    // (mannequin dense seed 1 000 002). Both conditions read the recorded letters: the monitor
    // knows a reach is done one planner tick before the log does, and ending on that tick left
    // the old letter as the lasso's cycle (the same seed, with the check on the monitor).
    // A push window still open (a push in the run's last second) is waited out too, so its
    // recovery within 1 s is judged; the verdict says so when the settle limit ends first.
    let hz = f64::from(model.scenario.rates.planner_hz);
    let need = (SETTLED_S * hz).ceil() as u64;
    let extra_max = (MAX_SETTLE_S * 1000.0) as u64;
    let mut extra = 0;
    while extra < extra_max
        && (session.behaviour_pending()
            || session.stats().safety.perturbation.window_open()
            || session
                .letters()
                .runs()
                .last()
                .is_none_or(|&(_, n)| n < need))
    {
        if (ticks + extra).is_multiple_of(PROGRESS_PERIOD_TICKS)
            && report(&session, true) == Control::Cancel
        {
            return cancelled(&session);
        }
        session.step();
        while let Some(n) = session.poll_notification() {
            if opts.keep_notifications {
                notifications.push(n);
            }
        }
        extra += 1;
    }
    let wall_s = start.elapsed().as_secs_f64();
    let record = session.record();
    let summary = summarize(&record, wall_s);
    Ok(RunOutcome::Finished(Box::new(RunOutput {
        summary,
        trace: session.trace().cloned(),
        notifications,
        stats: session.stats().clone(),
        open_reach: record.open_reach,
    })))
}
