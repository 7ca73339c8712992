//! Teach mode's last steps: learn a motion from recorded demonstrations, and bind it to a
//! controllable proposition of a compiled scenario.
//!
//! Owns [`learn_from_recordings`] (1-[`MAX_TEACH_DEMOS`] recordings → `rtlplan-motion`'s
//! learner, with a progress fraction derived from the learner's own progress lines) and
//! [`bind_learned`] (a new [`CompiledScenario`] whose proposition tracks the learned motion,
//! held in memory: no file is written or read, and the formula is not recompiled). Must not
//! implement learning (that is `rtlplan_motion::learn`) or touch a running session: the host
//! swaps the session for one on the new model, as on a scenario load.

use std::sync::Arc;

use rtlplan_budget::Budget;
use rtlplan_motion::{
    Demo, LearnOptions, LearnReport, LearnedMotion, MotionError, MotionKind, learn_within,
};

use crate::compiled::CompiledScenario;
use crate::error::Error;
use crate::scenario::{BehaviourKind, MotionRef};
use crate::teach::RecordedDemo;

/// Most demonstrations one teach-mode learning job takes (the teach store's size).
pub const MAX_TEACH_DEMOS: usize = 32;

/// Tracking tolerance of a proposition that was not a track behaviour before binding (m).
pub const DEFAULT_TOLERANCE_M: f64 = 0.03;

/// A learned motion and what the learner measured.
#[derive(Clone, Debug)]
pub struct Learned {
    pub motion: Arc<LearnedMotion>,
    pub kind: MotionKind,
    pub report: LearnReport,
}

/// Periodic when every demonstration ends within 5 % of its path length from where it
/// started (a loop), else an open stroke (the learner's `detect_kind`).
pub fn guess_kind(demos: &[Demo]) -> MotionKind {
    rtlplan_motion::learn::detect_kind(demos)
}

/// Learn motion `name` from teach-mode recordings. `kind` None guesses it ([`guess_kind`]).
/// `progress(fraction, line)` gets the learner's lines with a fraction in [0, 1] (the learner
/// reports a fixed sequence of steps per demonstration; the last call is 1.0). Stops with
/// [`Error::Exhausted`] when `budget` runs out.
pub fn learn_from_recordings(
    name: &str,
    recordings: &[RecordedDemo],
    kind: Option<MotionKind>,
    budget: &Budget,
    progress: &mut dyn FnMut(f64, &str),
) -> Result<Learned, Error> {
    let bad = |m: String| Error::Block {
        block: "teach",
        message: m,
    };
    if !crate::scenario::name_ok(name) {
        return Err(bad(format!(
            "motion name `{name}` must be lower-case letters, digits and `_`, starting with a letter"
        )));
    }
    if recordings.is_empty() || recordings.len() > MAX_TEACH_DEMOS {
        return Err(bad(format!(
            "learning takes 1-{MAX_TEACH_DEMOS} demonstrations, got {}",
            recordings.len()
        )));
    }
    for (i, r) in recordings.iter().enumerate() {
        if r.len() < 2 || r.duration_s() <= 0.0 {
            return Err(bad(format!(
                "demonstration {i} has {} samples over {:.2} s; record a longer one",
                r.len(),
                r.duration_s()
            )));
        }
    }
    let demos: Vec<Demo> = recordings.iter().map(RecordedDemo::to_demo).collect();
    let kind = kind.unwrap_or_else(|| guess_kind(&demos));
    // The learner's lines: a header, one per demo aligned to the first, the fit, one
    // roll-out per demo, and with 2 or more demos one leave-one-out roll-out per demo.
    let n = demos.len();
    let steps = (1 + (n - 1) + 1 + n + if n >= 2 { n } else { 0 }) as f64;
    let mut seen = 0.0;
    progress(0.0, &format!("{name}: learning a {kind:?} motion"));
    let options = LearnOptions::new(kind);
    let (motion, report) = learn_within(name, &demos, &options, budget, &mut |line| {
        seen += 1.0;
        progress((seen / steps).min(0.99), line);
    })
    .map_err(|e| match e {
        MotionError::Budget(e) => Error::Exhausted(e),
        e => bad(format!("learning `{name}`: {e}")),
    })?;
    progress(1.0, &format!("{name}: learned"));
    Ok(Learned {
        motion: Arc::new(motion),
        kind,
        report,
    })
}

/// A new compiled scenario in which controllable `proposition` tracks `motion` (its
/// tolerance kept if it was a track behaviour, else [`DEFAULT_TOLERANCE_M`]). The formula,
/// automaton and plan tables are reused; only the motion side is rebuilt.
pub fn bind_learned(
    model: &CompiledScenario,
    proposition: &str,
    motion: Arc<LearnedMotion>,
) -> Result<Arc<CompiledScenario>, Error> {
    let mut s = model.scenario.clone();
    let Some(b) = s.controllable.iter_mut().find(|b| b.name == proposition) else {
        let why = if s.uncontrollable.iter().any(|u| u.name == proposition) {
            "is uncontrollable (the environment's)"
        } else {
            "is not a proposition of this scenario"
        };
        let known: Vec<&str> = model
            .scenario
            .controllable
            .iter()
            .map(|b| b.name.as_str())
            .collect();
        return Err(Error::Block {
            block: "teach",
            message: format!("`{proposition}` {why}; bind one of {}", known.join(", ")),
        });
    };
    let tolerance_m = match b.kind {
        BehaviourKind::Track { tolerance_m, .. } => tolerance_m,
        _ => DEFAULT_TOLERANCE_M,
    };
    b.kind = BehaviourKind::Track {
        motion: MotionRef::Learned(motion),
        tolerance_m,
    };
    Ok(model.rebind(s)?)
}
