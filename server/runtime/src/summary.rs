//! The one-line JSON result of a run (`rtlplan run`, REST batch runs).
//!
//! Owns [`Summary`] and [`Verdict`]. The verdict comes from the `verify` module, never from the
//! automaton the planner used.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The trace satisfies the specification (LTL oracle on the run's own repetition), tracked
    /// responses executed within the mixing time of their trigger, every reach met its deadline, every safety CBF
    /// stayed ≥ −tolerance outside perturbation windows and came back within 1 s after each
    /// push, the tool never went deeper than a few millimetres into a solid, no NaN, no QP
    /// failure.
    Satisfied,
    /// Some check failed; `reasons` says which.
    Violated,
    /// The planner reported a deadlock (no accepting cycle under some σ_u) during the run.
    Deadlock,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub scenario: String,
    pub seed: u64,
    pub verdict: Verdict,
    pub sim_seconds: f64,
    pub wall_seconds: f64,
    pub real_time_factor: f64,
    pub deadline_misses: u32,
    /// Smallest safety CBF value over the run (metres for planes and boxes, metres of
    /// clearance for spheres); +inf when the scenario has no safety set.
    pub min_safety_margin: f64,
    /// The same outside perturbation windows (a push and the `safety::RECOVERY_S` after it):
    /// the one the verdict requires ≥ −tolerance.
    pub min_safety_margin_unperturbed: f64,
    /// Pushes applied, the longest time from a push's end until safety was back for good (s),
    /// and the pushes after which it was not back when their window closed.
    pub pushes: u32,
    pub recovery_max_s: f64,
    pub unrecovered_pushes: u32,
    /// Pushes whose window saw a safety margin below the tolerance (during the push or after
    /// it), and those pushes by recovery time (bins `safety::RECOVERY_BIN_EDGES_S`, the last
    /// one "not back within 1 s").
    pub pushes_breaching: u32,
    pub recovery_hist: [u32; crate::safety::RECOVERY_BINS],
    /// Smallest safety margin inside the perturbation windows (m; +inf without pushes).
    pub min_safety_margin_in_push_windows: f64,
    /// Pushes whose window was still open when the run ended (their recovery could not be
    /// judged; the run is then violated). Batch runs settle until the window closes, so this
    /// is 0 unless the settle limit ran out first.
    pub pushes_unjudged: u32,
    /// The deepest penetrations of the tool and of the links into the scene's solids.
    pub penetration: PenetrationSummary,
    /// Longest time a tracked motion's proposition lagged its trigger (the paper's
    /// `G(φ → p)`, s): the switch, the mixing and the transit to the motion (reported, not
    /// bounded).
    pub reaction_latency_max_s: f64,
    /// Longest time the trigger of such a response held while its behaviour was not the one
    /// executed (s); beyond the scenario's mixing time the run is violated, above
    /// `verify::LATENCY_SLACK_S` a note is added to `reasons`.
    pub execution_latency_max_s: f64,
    /// Number of changes of the executed behaviour.
    pub switches: u32,
    pub reaches: u32,
    pub qp_failures: u64,
    pub non_finite: bool,
    pub deadlocks: u32,
    /// The LTL oracle's answer on the sampled (σ_u, σ_c) lasso.
    pub ltl_holds: bool,
    /// Planner-rate letters sampled, and the lasso's prefix / cycle lengths after merging
    /// repeated letters (stutter-free formulas only).
    pub letters: u64,
    pub lasso_prefix: usize,
    pub lasso_cycle: usize,
    /// Executed behaviours in order (`hold` / `idle` included), consecutive repeats merged.
    pub behaviours: Vec<String>,
    /// Why the verdict is not `satisfied`.
    pub reasons: Vec<String>,
    /// The checks that failed, by name (empty when satisfied): `ltl`, `latency`, `deadline`,
    /// `safety`, `recovery`, `unjudged_push`, `penetration`, `non_finite`, `qp`, `planner`,
    /// `deadlock` (what the soak tallies failing runs by).
    pub failed: Vec<String>,
}

/// The deepest penetration of the tool and of the links into any solid, outside and inside
/// push windows (m; 0 without contact), and where each was (e.g. "tool in `board` at
/// 53.012 s", "flange in `back_upper` at 49.077 s"; empty without contact). The tool deeper
/// than `penetration::PENETRATION_BOUND_M` in either violates the run; the links are reported.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PenetrationSummary {
    pub tool_outside_windows_m: f64,
    pub tool_outside_windows_at: String,
    pub tool_in_push_windows_m: f64,
    pub tool_in_push_windows_at: String,
    pub links_outside_windows_m: f64,
    pub links_outside_windows_at: String,
    pub links_in_push_windows_m: f64,
    pub links_in_push_windows_at: String,
}

impl Summary {
    pub fn to_json_line(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }
}
