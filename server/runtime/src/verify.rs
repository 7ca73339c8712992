//! Verification of a run, independent of the automaton the planner used.
//!
//! Owns the checks that decide a run's [`Verdict`]:
//! 1. the planner-rate (σ_u, σ_c) letters satisfy the specification according to the direct
//!    LTL evaluator `rtlplan_logic::lasso::holds`, on the lasso the run itself repeats: the
//!    cycle starts at the first time the run was in its final (automaton state, letter) pair
//!    and runs to the end ([`repetition_lasso`]; the planner's state only places the cut, the
//!    oracle alone judges), and also on the settled lasso (the final letter held forever,
//!    [`lasso_of`]), so neither a pending response nor a loop that cannot repeat passes.
//!    For formulas without `X`, repeated letters are merged first (such
//!    formulas are stutter-invariant, and merging keeps the evaluator fast);
//!    A failing verdict names the conjuncts that fail and on which lasso;
//! 2. reaction latency: every response of the shipped formula whose `p` is a tracked motion,
//!    `G(φ → F(p ∨ ¬φ))` (the shipped spelling), `G(φ → F p)` or `G(φ → p)` (the paper
//!    writes these `G(φ → p)`), must have `p`'s behaviour executing within the scenario's
//!    mixing time of φ becoming true and as long as φ holds ([`reaction_obligations`],
//!    [`execution_latency_s`]); a run that takes longer is violated, one that takes more than
//!    [`LATENCY_SLACK_S`] (a few planner ticks) gets a note. The time until `p` itself is
//!    measured true (tracked within tolerance) includes the transit to the motion and is
//!    reported ([`reaction_latency_s`]), not bounded. Responses with a reach or a coverage
//!    have their own bound, the reach deadline (check 3);
//! 3. every reach met its deadline t* (+ [`crate::blocks::monitor::DEADLINE_TOLERANCE_S`]),
//!    measured by the monitor block from the TCP position, not from the motion planner's flag;
//! 4. every safety set's margin, computed by [`crate::safety`] from the TCP position and the
//!    scenario's geometry, stayed ≥ −[`SAFETY_TOLERANCE_M`] outside perturbation windows (a
//!    push and the [`RECOVERY_S`] after it), and safety was back when each window closed
//!    ([`crate::safety::Perturbation`], which also measures each push's recovery time);
//!    A push window still open when the run ends cannot be judged, and the run is then
//!    violated (batch runs settle until the window closes);
//! 5. the tool never went deeper than [`PENETRATION_BOUND_M`] into a solid, inside push
//!    windows or outside them ([`crate::penetration`]; the contact model's depth, named by
//!    solid and time); the links' depths are reported (a note beyond the bound);
//! 6. no NaN anywhere in the loop, no QP failure, no deadlock reported by the planner.
//!
//! Reads a [`RunRecord`] (what a run left), never a running session. Must not consult the
//! automaton or the planner's notion of acceptance.

use rtlplan_logic::response::released_response;
use rtlplan_logic::{Formula, Kind, lasso};

use crate::penetration::{Deepest, PENETRATION_BOUND_M};
use crate::record::RunRecord;
use crate::safety::{RECOVERY_S, SAFETY_TOLERANCE_M};
use crate::scenario::{BehaviourKind, Scenario};
use crate::summary::{PenetrationSummary, Summary, Verdict};

/// The final letter run must last at least this long for the lasso to describe a settled
/// behaviour; shorter is reported (the verdict still comes from the oracle).
pub const SETTLED_S: f64 = 3.0;

/// A tracked motion's behaviour must be executing this soon after its trigger (a few planner
/// periods: the planner reacts on its next tick).
pub const LATENCY_SLACK_S: f64 = 0.05;

/// A response the paper states as `G(φ → p)` with `p` a tracked motion: `p` must follow φ
/// within the mixing time.
#[derive(Clone, Debug, PartialEq)]
pub struct Obligation {
    /// The conjunct as written (`G(φ -> F p)`).
    pub text: String,
    pub trigger: Formula,
    /// Oracle bit of `p`.
    pub response_bit: usize,
    /// `p`'s behaviour (index into the scenario's controllables).
    pub behaviour: u16,
}

/// Truth of a propositional formula on an oracle letter (`None` if `f` is temporal or names
/// an AP outside `aps`).
pub fn eval_letter(f: &Formula, aps: &[String], letter: u64) -> Option<bool> {
    rtlplan_logic::response::eval_propositional(f, aps, letter)
}

/// The conjuncts `G(φ → F(p ∨ ¬φ))` (the shipped spelling, owed while φ holds,
/// [`rtlplan_logic::response::released_response`]), `G(φ → F p)` or `G(φ → p)` of `scenario`'s
/// formula with φ propositional and `p` a controllable proposition of a tracked motion
/// ([`BehaviourKind::Track`]).
pub fn reaction_obligations(scenario: &Scenario, aps: &[String]) -> Vec<Obligation> {
    fn conjuncts<'a>(f: &'a Formula, out: &mut Vec<&'a Formula>) {
        match f.kind() {
            Kind::And(ops) => ops.iter().for_each(|g| conjuncts(g, out)),
            _ => out.push(f),
        }
    }
    let mut cs = Vec::new();
    conjuncts(&scenario.formula, &mut cs);
    let mut out = Vec::new();
    for c in cs {
        let Kind::Globally(body) = c.kind() else {
            continue;
        };
        let Kind::Implies(phi, rhs) = body.kind() else {
            continue;
        };
        let released = released_response(phi, rhs);
        let p = match (&released, rhs.kind()) {
            (Some(p), _) => p,
            (None, Kind::Finally(p)) => p,
            (None, _) => rhs,
        };
        let Some(name) = p.as_ap() else { continue };
        let Some(behaviour) = scenario
            .controllable
            .iter()
            .position(|b| b.name == name && matches!(b.kind, BehaviourKind::Track { .. }))
        else {
            continue;
        };
        let Some(bit) = aps.iter().position(|a| a == name) else {
            continue;
        };
        if eval_letter(phi, aps, 0).is_some() {
            out.push(Obligation {
                text: c.to_string(),
                trigger: phi.clone(),
                response_bit: bit,
                behaviour: behaviour as u16,
            });
        }
    }
    out
}

/// Worst reaction latency of `ob` over the letter runs (`period_s` per letter): the longest
/// stretch while the trigger holds and the response does not, counted from the trigger's rise
/// (or from the response's drop). A stretch still open at the end of the run counts with its
/// length so far.
pub fn reaction_latency_s(
    runs: &[(u64, u64)],
    period_s: f64,
    aps: &[String],
    ob: &Obligation,
) -> f64 {
    let (mut worst, mut open) = (0.0f64, 0.0f64);
    for &(letter, n) in runs {
        let trig = eval_letter(&ob.trigger, aps, letter).unwrap_or(false);
        let resp = letter >> ob.response_bit & 1 == 1;
        if trig && !resp {
            open += n as f64 * period_s;
            worst = worst.max(open);
        } else {
            open = 0.0;
        }
    }
    worst
}

/// Worst time the robot was not executing `ob`'s behaviour while its trigger held: the
/// longest stretch of letters with the trigger true and another behaviour (or none) running.
/// `behaviours` / `starts_s` are the executed behaviour sequence and switch times
/// ([`crate::record::RunStats`]); letter i is sampled at `i · period_s`.
pub fn execution_latency_s(
    runs: &[(u64, u64)],
    period_s: f64,
    aps: &[String],
    ob: &Obligation,
    behaviours: &[Option<u16>],
    starts_s: &[f64],
) -> f64 {
    let (mut worst, mut open) = (0.0f64, 0.0f64);
    let (mut k, mut current, mut j) = (0usize, None, 0u64);
    for &(letter, n) in runs {
        let trig = eval_letter(&ob.trigger, aps, letter).unwrap_or(false);
        for _ in 0..n {
            let t = j as f64 * period_s;
            while k < starts_s.len().min(behaviours.len()) && starts_s[k] <= t + 1e-9 {
                current = behaviours[k];
                k += 1;
            }
            if trig && current != Some(ob.behaviour) {
                open += period_s;
                worst = worst.max(open);
            } else {
                open = 0.0;
            }
            j += 1;
        }
    }
    worst
}

/// Does `f` contain a next-step operator (then it is not stutter-invariant)?
pub fn has_next(f: &Formula) -> bool {
    matches!(f.kind(), Kind::Next(_)) || f.children().into_iter().any(has_next)
}

/// The lasso of a run: (prefix, cycle) over oracle letters.
pub fn lasso_of(runs: &[(u64, u64)], stutter_free: bool) -> (Vec<u64>, Vec<u64>) {
    let Some((&(last, _), before)) = runs.split_last() else {
        return (Vec::new(), vec![0]);
    };
    let mut prefix = Vec::new();
    for &(l, n) in before {
        if stutter_free {
            prefix.push(l);
        } else {
            prefix.extend(std::iter::repeat_n(l, n as usize));
        }
    }
    (prefix, vec![last])
}

/// The lasso the run itself repeats: the cycle starts at the first run with the final run's
/// (automaton state, letter) and ends before the final run (which closes it); when that pair
/// occurs only at the end, the cycle is the final run's letter (as [`lasso_of`]). `states` is
/// parallel to `runs`.
pub fn repetition_lasso(
    runs: &[(u64, u64)],
    states: &[u32],
    stutter_free: bool,
) -> (Vec<u64>, Vec<u64>) {
    let Some(k) = runs.len().checked_sub(1) else {
        return (Vec::new(), vec![0]);
    };
    let key = |i: usize| (runs[i].0, states.get(i).copied());
    let start = (0..k).find(|&i| key(i) == key(k)).unwrap_or(k);
    let word = |rs: &[(u64, u64)]| {
        let mut w = Vec::new();
        for &(l, n) in rs {
            if stutter_free {
                if w.last() != Some(&l) {
                    w.push(l);
                }
            } else {
                w.extend(std::iter::repeat_n(l, n as usize));
            }
        }
        w
    };
    let prefix = word(&runs[..start]);
    let cycle = if start == k {
        vec![runs[k].0]
    } else {
        word(&runs[start..k])
    };
    (prefix, cycle)
}

/// A lasso word by reference: (prefix, cycle).
type Lasso<'a> = (&'a Vec<u64>, &'a Vec<u64>);

/// Which top-level conjuncts of `formula` fail on which of the named lassos, one reason each
/// (what a failing LTL verdict is about; the oracle alone decides it).
fn failing_conjuncts(
    formula: &Formula,
    aps: &[String],
    lassos: &[(&str, Lasso<'_>)],
) -> Vec<String> {
    let conjuncts: Vec<&Formula> = match formula.kind() {
        Kind::And(ops) => ops.iter().collect(),
        _ => vec![formula],
    };
    let mut out = Vec::new();
    for c in conjuncts {
        let fails: Vec<&str> = lassos
            .iter()
            .filter(|(_, (p, cy))| !lasso::holds(c, aps, p, cy))
            .map(|(name, _)| *name)
            .collect();
        if !fails.is_empty() {
            out.push(format!(
                "`{}` fails {}",
                rtlplan_logic::shorten(&c.to_string(), 160),
                fails.join(" and ")
            ));
        }
    }
    out
}

/// Verify the run so far and summarise it; `wall_s` is the wall-clock time it took.
pub fn summarize(record: &RunRecord<'_>, wall_s: f64) -> Summary {
    let model = record.model;
    let s = &model.scenario;
    let st = record.stats;
    let mut reasons = Vec::new();
    // The checks that fail, by name (`Summary::failed`).
    let mut failed: Vec<&str> = Vec::new();

    let stutter_free = !has_next(&s.formula);
    let runs = record.letters.runs();
    // Both continuations must satisfy the formula: the loop the run repeated, repeated
    // forever, and the final letter held forever (a response still pending at the end of the
    // run is not answered by an earlier turn of the loop).
    let (prefix, cycle) = repetition_lasso(runs, record.letters.states(), stutter_free);
    let (settled_prefix, settled_cycle) = lasso_of(runs, stutter_free);
    let ltl_holds = lasso::holds(&s.formula, &model.ap_names, &prefix, &cycle)
        && lasso::holds(&s.formula, &model.ap_names, &settled_prefix, &settled_cycle);
    if !ltl_holds {
        failed.push("ltl");
        reasons.push(
            "the sampled (σ_u, σ_c) word violates the specification (LTL oracle)".to_string(),
        );
        let lassos = [
            ("on the run's own loop", (&prefix, &cycle)),
            (
                "with the final letter held",
                (&settled_prefix, &settled_cycle),
            ),
        ];
        reasons.extend(failing_conjuncts(&s.formula, &model.ap_names, &lassos));
    }
    let hz = f64::from(s.rates.planner_hz);
    let mut reaction_latency_max_s = 0.0f64;
    // The paper's G(φ → p): p's behaviour must be executing within the mixing time of φ (it is
    // mixed in over that time). The whiteboard used to run 0.6-1.3 s late: the stain's wipe
    // went on after the stain was gone, until its own coverage monitor agreed (fixed in the
    // motion block: a stain behaviour with no stain left is done at once).
    let mut execution_latency_max_s = 0.0f64;
    let mut late = false;
    for ob in reaction_obligations(s, &model.ap_names) {
        let truth = reaction_latency_s(runs, 1.0 / hz, &model.ap_names, &ob);
        reaction_latency_max_s = reaction_latency_max_s.max(truth);
        let exec = execution_latency_s(
            runs,
            1.0 / hz,
            &model.ap_names,
            &ob,
            &st.behaviours,
            &st.behaviour_start_s,
        );
        execution_latency_max_s = execution_latency_max_s.max(exec);
        if exec > s.motion.mixing_s {
            if !late {
                failed.push("latency");
            }
            late = true;
            reasons.push(format!(
                "`{}`: the behaviour ran {exec:.3} s after its trigger, beyond the mixing time {:.2} s (the paper's G(φ → p))",
                ob.text, s.motion.mixing_s
            ));
        } else if exec > LATENCY_SLACK_S {
            reasons.push(format!(
                "note: `{}`: the behaviour ran {exec:.3} s after its trigger (the paper's G(φ → p) allows {LATENCY_SLACK_S} s, then the mixing time {:.2} s)",
                ob.text, s.motion.mixing_s
            ));
        }
    }
    if let Some(&(_, n)) = runs.last()
        && (n as f64) / hz < SETTLED_S
    {
        reasons.push(format!(
            "note: the run ended {:.2} s after the last letter change (not settled)",
            n as f64 / hz
        ));
    }
    if st.deadline_misses > 0 {
        failed.push("deadline");
        reasons.push(format!("{} reach deadline(s) missed", st.deadline_misses));
    }
    let min_margin = st
        .safety
        .min_m
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let min_unperturbed = st
        .safety
        .min_unperturbed_m
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    if min_unperturbed < -SAFETY_TOLERANCE_M {
        failed.push("safety");
    }
    for (k, m) in st.safety.min_unperturbed_m.iter().enumerate() {
        if *m < -SAFETY_TOLERANCE_M {
            reasons.push(format!(
                "safety set `{}` violated outside perturbation windows: margin {:.4} m",
                s.safety[k].name(),
                m
            ));
        }
    }
    let pert = st.safety.perturbation;
    if pert.unrecovered > 0 {
        failed.push("recovery");
        reasons.push(format!(
            "safety not restored within {RECOVERY_S} s after {} push(es)",
            pert.unrecovered
        ));
    }
    // A window still open at the end: whether safety comes back within RECOVERY_S of the
    // push is not known, so the run cannot be called satisfied.
    let pushes_unjudged = u32::from(pert.window_open());
    if pushes_unjudged > 0 {
        failed.push("unjudged_push");
        let push = match pert.open_push_end_s() {
            Some(end) => format!("the push that ended at {end:.3} s"),
            None => "a push still acting".to_string(),
        };
        reasons.push(format!(
            "{push} could not be judged: the run ended at {:.3} s, before its window ({RECOVERY_S} s after the push) closed",
            record.sim_time_s
        ));
    }
    let pen = &st.penetration;
    let solids = &s.scene.world.solids;
    let at = |d: &Deepest| -> String {
        if d.depth_m <= 0.0 {
            return String::new();
        }
        let solid = solids
            .get(usize::from(d.solid))
            .map_or("?", |x| x.name.as_str());
        let sphere = rtlplan_robot::contact::SPHERE_NAMES
            .get(usize::from(d.sphere))
            .copied()
            .unwrap_or("?");
        format!("{sphere} in `{solid}` at {:.3} s", d.t_s)
    };
    let penetration = PenetrationSummary {
        tool_outside_windows_m: pen.tool.outside.depth_m,
        tool_outside_windows_at: at(&pen.tool.outside),
        tool_in_push_windows_m: pen.tool.inside.depth_m,
        tool_in_push_windows_at: at(&pen.tool.inside),
        links_outside_windows_m: pen.links.outside.depth_m,
        links_outside_windows_at: at(&pen.links.outside),
        links_in_push_windows_m: pen.links.inside.depth_m,
        links_in_push_windows_at: at(&pen.links.inside),
    };
    let mut too_deep = false;
    let windows = |w: &crate::penetration::Windows| {
        [
            (w.inside, at(&w.inside), "inside a push window"),
            (w.outside, at(&w.outside), "outside push windows"),
        ]
    };
    for (d, place, window) in windows(&pen.tool) {
        if d.depth_m > PENETRATION_BOUND_M {
            too_deep = true;
            reasons.push(format!(
                "penetration {:.1} mm into a solid ({place}, {window}): deeper than the {:.0} mm bound",
                d.depth_m * 1e3,
                PENETRATION_BOUND_M * 1e3
            ));
        }
    }
    for (d, place, window) in windows(&pen.links) {
        if d.depth_m > PENETRATION_BOUND_M {
            reasons.push(format!(
                "note: a link {:.1} mm into a solid ({place}, {window}; links are reported, the {:.0} mm bound is the tool's)",
                d.depth_m * 1e3,
                PENETRATION_BOUND_M * 1e3
            ));
        }
    }
    if too_deep {
        failed.push("penetration");
    }
    if st.non_finite {
        failed.push("non_finite");
        reasons.push("a non-finite value (NaN / inf) appeared in the loop".into());
    }
    if st.qp_failures > 0 {
        failed.push("qp");
        reasons.push(format!("{} motion-planner QP failure(s)", st.qp_failures));
    }
    if st.planner_violations > 0 {
        failed.push("planner");
        reasons.push(format!(
            "the planner observed {} letter(s) with no transition",
            st.planner_violations
        ));
    }
    let verdict = if st.deadlocks > 0 {
        failed.push("deadlock");
        reasons.push(format!(
            "{} deadlock(s) reported by the planner",
            st.deadlocks
        ));
        Verdict::Deadlock
    } else if !failed.is_empty() {
        Verdict::Violated
    } else {
        Verdict::Satisfied
    };
    let sim_seconds = record.sim_time_s;
    let name = |b: &Option<u16>| match b {
        Some(i) => s.controllable[usize::from(*i)].name.clone(),
        None => "hold".to_string(),
    };
    let reaches = st
        .reach_log
        .iter()
        .filter(|e| e.reached_s.is_some())
        .count() as u32
        + record.open_reach.is_some_and(|e| e.reached_s.is_some()) as u32;
    Summary {
        scenario: s.name.clone(),
        seed: record.seed,
        verdict,
        sim_seconds,
        wall_seconds: wall_s,
        real_time_factor: if wall_s > 0.0 {
            sim_seconds / wall_s
        } else {
            f64::INFINITY
        },
        deadline_misses: st.deadline_misses,
        min_safety_margin: min_margin,
        min_safety_margin_unperturbed: min_unperturbed,
        pushes: pert.pushes,
        recovery_max_s: pert.recovery_max_s,
        unrecovered_pushes: pert.unrecovered,
        pushes_breaching: pert.breaching,
        recovery_hist: pert.recovery_hist,
        min_safety_margin_in_push_windows: pert.window_min_m,
        pushes_unjudged,
        penetration,
        reaction_latency_max_s,
        execution_latency_max_s,
        switches: st.switches,
        reaches,
        qp_failures: st.qp_failures,
        non_finite: st.non_finite,
        deadlocks: st.deadlocks,
        ltl_holds,
        letters: record.letters.len(),
        lasso_prefix: prefix.len(),
        lasso_cycle: cycle.len(),
        behaviours: st.behaviours.iter().map(name).collect(),
        reasons,
        failed: failed.into_iter().map(String::from).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lasso_takes_the_last_run_as_cycle() {
        let runs = [(1, 3), (2, 1), (5, 10)];
        assert_eq!(lasso_of(&runs, true), (vec![1, 2], vec![5]));
        assert_eq!(lasso_of(&runs, false), (vec![1, 1, 1, 2], vec![5]));
        assert_eq!(lasso_of(&[], true), (vec![], vec![0]));
    }

    /// The cycle is what the run repeats: from the first visit of the final (state, letter)
    /// to the end; a pair seen only at the end gives the old one-letter cycle.
    #[test]
    fn repetition_lasso_closes_where_state_and_letter_repeat() {
        let runs = [(1, 3), (2, 1), (5, 10), (2, 4), (5, 7)];
        let states = [0, 1, 2, 3, 2];
        assert_eq!(
            repetition_lasso(&runs, &states, true),
            (vec![1, 2], vec![5, 2])
        );
        assert_eq!(
            repetition_lasso(&runs, &states, false).1.len(),
            14,
            "expanded cycle: 10 + 4 letters"
        );
        // Same letter 5, other state: no repetition, the final letter alone.
        let states = [0, 1, 2, 3, 4];
        assert_eq!(
            repetition_lasso(&runs, &states, true),
            (vec![1, 2, 5, 2], vec![5])
        );
        assert_eq!(repetition_lasso(&[], &[], true), (vec![], vec![0]));
    }

    /// A loop the run repeats is judged as repeated: "`s` happens in one stretch only" holds
    /// on the settled lasso (the final idle letter forever) but not on the loop idle → s → idle
    /// that returned to the same automaton state (which a correct automaton would not do).
    #[test]
    fn repetition_lasso_catches_a_loop_that_cannot_repeat() {
        let f = rtlplan_logic::parse("G(s -> (s W G !s))").unwrap();
        let aps: Vec<String> = ["s"].iter().map(|s| s.to_string()).collect();
        let runs = [(0b0, 50), (0b1, 20), (0b0, 300)];
        let (p, c) = lasso_of(&runs, true);
        assert!(lasso::holds(&f, &aps, &p, &c), "the settled lasso passes");
        let (p, c) = repetition_lasso(&runs, &[0, 1, 0], true);
        assert!(!lasso::holds(&f, &aps, &p, &c), "the repeated loop fails");
        let (p, c) = repetition_lasso(&runs, &[0, 1, 2], true);
        assert!(
            lasso::holds(&f, &aps, &p, &c),
            "no repetition: the settled lasso"
        );
    }

    #[test]
    fn reaction_latency_counts_stretches_with_trigger_and_no_response() {
        let aps: Vec<String> = ["l", "w"].iter().map(|s| s.to_string()).collect();
        let ob = Obligation {
            text: "G(l -> F w)".into(),
            trigger: rtlplan_logic::parse("l").unwrap(),
            response_bit: 1,
            behaviour: 0,
        };
        let period = 0.002;
        // l rises, w after 300 ticks (0.6 s), w drops for 100 ticks (0.2 s), l falls.
        let runs = [
            (0b00, 10),
            (0b01, 300),
            (0b11, 50),
            (0b01, 100),
            (0b11, 5),
            (0b00, 9),
        ];
        assert!((reaction_latency_s(&runs, period, &aps, &ob) - 0.6).abs() < 1e-12);
        // No response ever: the open stretch at the end counts.
        let runs = [(0b00, 10), (0b01, 1000)];
        assert!((reaction_latency_s(&runs, period, &aps, &ob) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn execution_latency_counts_trigger_without_the_behaviour_running() {
        let aps: Vec<String> = ["l", "w"].iter().map(|s| s.to_string()).collect();
        let ob = Obligation {
            text: "G(l -> F w)".into(),
            trigger: rtlplan_logic::parse("l").unwrap(),
            response_bit: 1,
            behaviour: 3,
        };
        let period = 0.002;
        // l from letter 10 (t = 0.02 s) to 410; behaviour 3 runs from 0.12 s, another
        // behaviour from 0.5 s to 0.6 s.
        let runs = [(0b00, 10), (0b01, 400), (0b00, 10)];
        let behaviours = [None, Some(3), Some(1), Some(3)];
        let starts = [0.0, 0.12, 0.5, 0.6];
        let lat = execution_latency_s(&runs, period, &aps, &ob, &behaviours, &starts);
        assert!((lat - 0.1).abs() < 1e-9, "{lat}");
        let lat = execution_latency_s(&runs, period, &aps, &ob, &[Some(3)], &[0.0]);
        assert_eq!(lat, 0.0);
    }

    #[test]
    fn shipped_whiteboard_obligations_are_the_tracked_wipes() {
        let s = Scenario::shipped("whiteboard").unwrap();
        let aps = s.ap_names();
        let obs = reaction_obligations(&s, &aps);
        let names: Vec<&str> = obs.iter().map(|o| aps[o.response_bit].as_str()).collect();
        assert_eq!(names, ["w_left", "w_right"], "{obs:?}");
        let l = aps.iter().position(|a| a == "left").unwrap();
        let e = aps.iter().position(|a| a == "eraser").unwrap();
        assert_eq!(
            eval_letter(&obs[0].trigger, &aps, 1 << l | 1 << e),
            Some(true)
        );
        assert_eq!(eval_letter(&obs[0].trigger, &aps, 1 << l), Some(false));
    }

    /// The paper's G(φ → p) is in the verdict: the same satisfied word is violated when the
    /// tracked wipe starts later than the mixing time after its trigger, satisfied when it
    /// starts at once (before, a late start only added a note).
    #[test]
    fn a_wipe_that_starts_after_the_mixing_time_violates_the_run() {
        let s = Scenario::shipped("whiteboard").unwrap();
        let m = crate::CompiledScenario::new(&s).unwrap();
        let bit = |n: &str| 1u64 << m.ap_names.iter().position(|a| a == n).unwrap();
        let (right, eraser, w_right) = (bit("right"), bit("eraser"), bit("w_right"));
        let id = |n: &str| s.controllable_id(n).unwrap();
        let hz = f64::from(s.rates.planner_hz);
        let verdict = |start_s: f64| {
            let mut letters = crate::record::LetterLog::new();
            // right and eraser from t = 0; w_right true from 1.2 s on, for 3 s.
            for i in 0..(4.2 * hz) as u64 {
                let t = i as f64 / hz;
                let c = if t >= 1.2 { w_right } else { 0 };
                letters.push(right | eraser | c, 0);
            }
            let mut stats = crate::record::RunStats::new(&m.safety);
            stats.behaviours = vec![Some(id("e_p")), Some(id("w_right"))];
            stats.behaviour_start_s = vec![0.0, start_s];
            let record = RunRecord {
                model: &m,
                seed: 0,
                sim_time_s: 4.2,
                letters: &letters,
                stats: &stats,
                open_reach: None,
            };
            summarize(&record, 1.0)
        };
        let late = verdict(1.0);
        assert_eq!(late.verdict, Verdict::Violated, "{late:?}");
        assert!(
            (late.execution_latency_max_s - 1.0).abs() < 0.01,
            "{late:?}"
        );
        assert!(
            late.reasons
                .iter()
                .any(|r| r.contains("beyond the mixing time"))
        );
        let prompt = verdict(0.004);
        assert_eq!(prompt.verdict, Verdict::Satisfied, "{prompt:?}");
    }

    /// Issue 15's "safety ... restored within 1 s after a push ends", end to end through the
    /// run's safety record: a TCP pushed 2 cm under the board's safe plane that is back 0.5 s
    /// after the push ends is satisfied (recovery 0.5 s, one breaching push); back after 1.5 s
    /// it is violated (not recovered); a rebound under the plane 0.1-0.25 s after a push that
    /// left it safe is part of the perturbation (recovery 0.25 s), and the same dip 2 s after
    /// the push is a violation outside the windows.
    #[test]
    fn a_slow_recovery_after_a_push_violates_the_run() {
        let s = Scenario::shipped("whiteboard").unwrap();
        let m = crate::CompiledScenario::new(&s).unwrap();
        let bit = |n: &str| 1u64 << m.ap_names.iter().position(|a| a == n).unwrap();
        let (right, eraser, w_right) = (bit("right"), bit("eraser"), bit("w_right"));
        let hz = f64::from(s.rates.planner_hz);
        // The TCP is under the board's plane (margin -0.02 m) while `under(t)`.
        let verdict = |under: &dyn Fn(f64) -> bool| {
            let mut letters = crate::record::LetterLog::new();
            for i in 0..(6.0 * hz) as u64 {
                let c = if i as f64 / hz >= 0.3 { w_right } else { 0 };
                letters.push(right | eraser | c, 0);
            }
            let mut stats = crate::record::RunStats::new(&m.safety);
            stats.behaviours = vec![Some(s.controllable_id("w_right").unwrap())];
            stats.behaviour_start_s = vec![0.0];
            for k in 1..=6000u32 {
                let t = f64::from(k) / 1000.0;
                let z = if under(t) { -0.03 } else { 0.02 };
                let pushing = (1.0..1.2).contains(&t);
                stats
                    .safety
                    .step(&m.safety, t, [0.45, 0.0, z], None, pushing);
            }
            let record = RunRecord {
                model: &m,
                seed: 0,
                sim_time_s: 6.0,
                letters: &letters,
                stats: &stats,
                open_reach: None,
            };
            summarize(&record, 1.0)
        };
        let quick = verdict(&|t| (1.05..1.7).contains(&t));
        assert_eq!(quick.verdict, Verdict::Satisfied, "{quick:?}");
        assert_eq!((quick.pushes, quick.pushes_breaching), (1, 1));
        assert!((quick.recovery_max_s - 0.5).abs() < 0.01, "{quick:?}");
        assert_eq!(quick.recovery_hist, [0, 0, 0, 1, 0, 0]);
        let slow = verdict(&|t| (1.05..2.7).contains(&t));
        assert_eq!(slow.verdict, Verdict::Violated, "{slow:?}");
        assert_eq!(slow.unrecovered_pushes, 1);
        assert_eq!(slow.recovery_hist, [0, 0, 0, 0, 0, 1]);
        assert!(
            slow.reasons
                .iter()
                .any(|r| r.contains("not restored within 1 s"))
        );
        let rebound = verdict(&|t| (1.3..1.45).contains(&t));
        assert_eq!(rebound.verdict, Verdict::Satisfied, "{rebound:?}");
        assert!((rebound.recovery_max_s - 0.25).abs() < 0.01, "{rebound:?}");
        let later = verdict(&|t| (3.2..3.3).contains(&t));
        assert_eq!(later.verdict, Verdict::Violated, "{later:?}");
        assert_eq!((later.pushes_breaching, later.unrecovered_pushes), (0, 0));
    }

    /// A satisfied whiteboard record (wiping right, the eraser held) of `len_s` seconds whose
    /// safety and penetration records `watch` fills, tick by tick (1 kHz).
    fn wiping_record_with(
        len_s: f64,
        watch: &dyn Fn(&mut crate::record::RunStats, &crate::CompiledScenario, f64),
    ) -> Summary {
        let s = Scenario::shipped("whiteboard").unwrap();
        let m = crate::CompiledScenario::new(&s).unwrap();
        let bit = |n: &str| 1u64 << m.ap_names.iter().position(|a| a == n).unwrap();
        let (right, eraser, w_right) = (bit("right"), bit("eraser"), bit("w_right"));
        let hz = f64::from(s.rates.planner_hz);
        let mut letters = crate::record::LetterLog::new();
        for i in 0..(len_s * hz) as u64 {
            let c = if i as f64 / hz >= 0.3 { w_right } else { 0 };
            letters.push(right | eraser | c, 0);
        }
        let mut stats = crate::record::RunStats::new(&m.safety);
        stats.behaviours = vec![Some(s.controllable_id("w_right").unwrap())];
        stats.behaviour_start_s = vec![0.0];
        for k in 1..=(len_s * 1000.0) as u32 {
            watch(&mut stats, &m, f64::from(k) / 1000.0);
        }
        let record = RunRecord {
            model: &m,
            seed: 0,
            sim_time_s: len_s,
            letters: &letters,
            stats: &stats,
            open_reach: None,
        };
        summarize(&record, 1.0)
    }

    /// Issue 15's solid surfaces in the verdict: the contact model's depth of the tool, per
    /// tick, deeper than 5 mm (a push driving the eraser 7 mm into the board, or the tool 6 mm
    /// into the table with no push) violates the run with a reason naming the solid, the
    /// depth and the time; 3 mm during a push is reported and allowed; a link 6 mm into the
    /// table is reported with a note, not a violation. (Before, the verdict did not read
    /// penetration at all: every case was satisfied.)
    #[test]
    fn a_push_that_drives_the_tool_into_a_solid_violates_the_run() {
        let s = Scenario::shipped("whiteboard").unwrap();
        let solid = |n: &str| {
            s.scene
                .world
                .solids
                .iter()
                .position(|x| x.name == n)
                .unwrap() as u16
        };
        let (board, table) = (solid("board"), solid("table"));
        // depth(t) m of the tool (or of the elbow, `link`) into `which`, a push from 1.0 to
        // 1.2 s.
        let verdict = |depth: &dyn Fn(f64) -> f64, which: u16, link: bool| {
            wiping_record_with(6.0, &|st, m, t| {
                let pushing = (1.0..1.2).contains(&t);
                st.safety
                    .step(&m.safety, t, [0.45, 0.0, 0.02], None, pushing);
                let c = if link {
                    rtlplan_robot::ContactReport {
                        penetration_m: depth(t),
                        link_penetration_m: depth(t),
                        link_solid: which,
                        link_sphere: 1,
                        ..Default::default()
                    }
                } else {
                    rtlplan_robot::ContactReport {
                        penetration_m: depth(t),
                        tool_penetration_m: depth(t),
                        tool_solid: which,
                        ..Default::default()
                    }
                };
                let in_window = st.safety.in_window;
                st.penetration.step(t, in_window, &c);
            })
        };
        let pressed = |t: f64| {
            if (1.05..1.25).contains(&t) {
                0.007 * (1.0 - (t - 1.15).abs() * 5.0)
            } else {
                0.0002
            }
        };
        let deep = verdict(&pressed, board, false);
        let p = &deep.penetration;
        assert_eq!(deep.verdict, Verdict::Violated, "{deep:?}");
        assert_eq!(deep.failed, ["penetration"], "{deep:?}");
        assert!((p.tool_in_push_windows_m - 0.007).abs() < 1e-4, "{deep:?}");
        assert_eq!(p.tool_in_push_windows_at, "tool in `board` at 1.150 s");
        assert!(
            (p.tool_outside_windows_m - 0.0002).abs() < 1e-12,
            "{deep:?}"
        );
        assert_eq!(p.links_outside_windows_m, 0.0);
        let reason = deep
            .reasons
            .iter()
            .find(|r| r.starts_with("penetration"))
            .unwrap();
        assert_eq!(
            reason,
            "penetration 7.0 mm into a solid (tool in `board` at 1.150 s, inside a push window): deeper than the 5 mm bound"
        );
        let dip = |t: f64| {
            if (1.05..1.25).contains(&t) {
                0.003
            } else {
                0.0
            }
        };
        let shallow = verdict(&dip, board, false);
        assert_eq!(shallow.verdict, Verdict::Satisfied, "{shallow:?}");
        assert!((shallow.penetration.tool_in_push_windows_m - 0.003).abs() < 1e-12);
        assert_eq!(shallow.penetration.tool_outside_windows_at, "");
        let later = |t: f64| if (4.0..4.1).contains(&t) { 0.006 } else { 0.0 };
        let reach = verdict(&later, table, false);
        assert_eq!(reach.verdict, Verdict::Violated, "{reach:?}");
        assert_eq!(
            reach.penetration.tool_outside_windows_at,
            "tool in `table` at 4.000 s"
        );
        assert!(
            reach
                .reasons
                .iter()
                .any(|r| r.contains("outside push windows")),
            "{reach:?}"
        );
        let elbow = verdict(&later, table, true);
        assert_eq!(elbow.verdict, Verdict::Satisfied, "{elbow:?}");
        assert_eq!(
            elbow.penetration.links_outside_windows_at,
            "elbow in `table` at 4.000 s"
        );
        assert!(
            elbow
                .reasons
                .iter()
                .any(|r| r.starts_with("note: a link 6.0 mm")),
            "{elbow:?}"
        );
    }

    /// A push whose window is still open when the run ends is not judged satisfied: its
    /// recovery within 1 s is unknown (the batch runner settles until the window closes, so
    /// this only happens when its settle limit ends first). A window that closed is judged.
    #[test]
    fn a_push_window_open_at_the_end_cannot_be_judged() {
        let at_end = |push: std::ops::Range<f64>| {
            wiping_record_with(4.0, &|st, m, t| {
                st.safety
                    .step(&m.safety, t, [0.45, 0.0, 0.02], None, push.contains(&t));
            })
        };
        let open = at_end(3.5..3.7);
        assert_eq!(open.verdict, Verdict::Violated, "{open:?}");
        assert_eq!((open.pushes, open.pushes_unjudged), (1, 1));
        assert_eq!(open.failed, ["unjudged_push"]);
        assert!(
            open.reasons
                .iter()
                .any(|r| r.contains("ended at 3.700 s could not be judged")),
            "{open:?}"
        );
        let acting = at_end(3.5..5.0);
        assert_eq!(acting.pushes_unjudged, 1);
        assert!(
            acting
                .reasons
                .iter()
                .any(|r| r.starts_with("a push still acting"))
        );
        let closed = at_end(2.5..2.7);
        assert_eq!(closed.verdict, Verdict::Satisfied, "{closed:?}");
        assert_eq!((closed.pushes, closed.pushes_unjudged), (1, 0));
    }

    #[test]
    fn next_is_detected_in_subformulas() {
        let f = rtlplan_logic::parse("G(a -> F b)").unwrap();
        assert!(!has_next(&f));
        let f = rtlplan_logic::parse("G(a -> X b)").unwrap();
        assert!(has_next(&f));
    }

    /// The oracle as used here rejects a word that breaks a response and accepts one that
    /// keeps it (the verdict can fail).
    #[test]
    fn oracle_on_merged_letters() {
        let f = rtlplan_logic::parse("G(h -> F s) & G(!h -> F p)").unwrap();
        let aps: Vec<String> = ["h", "s", "p"].iter().map(|s| s.to_string()).collect();
        // h=bit0, s=bit1, p=bit2
        let ok = [
            (0b001, 5),
            (0b011, 100),
            (0b000, 3),
            (0b100, 50),
            (0b101, 2),
            (0b011, 400),
        ];
        let (p, c) = lasso_of(&ok, true);
        assert!(lasso::holds(&f, &aps, &p, &c));
        let bad = [(0b001, 5), (0b011, 100), (0b000, 300)];
        let (p, c) = lasso_of(&bad, true);
        assert!(!lasso::holds(&f, &aps, &p, &c));
    }
}
