//! Verification of a run, independent of the automaton the planner used.
//!
//! Owns the checks that decide a run's [`Verdict`]:
//! 1. the planner-rate (σ_u, σ_c) letters, with the final stable segment (the last run of equal
//!    letters) taken as the lasso's cycle, satisfy the specification according to the direct
//!    LTL evaluator `rtlplan_logic::lasso::holds` (for formulas without `X`, repeated letters are
//!    merged first: such formulas are stutter-invariant, and merging keeps the evaluator fast);
//! 2. every reach met its deadline t* (+ [`crate::session::DEADLINE_TOLERANCE_S`]), measured
//!    by the session from the TCP position, not from the motion planner's flag;
//! 3. every safety set's margin, computed here from the TCP position and the scenario's
//!    geometry, stayed ≥ −[`SAFETY_TOLERANCE_M`];
//! 4. no NaN anywhere in the loop, no QP failure, no deadlock reported by the planner.
//!
//! Must not consult the automaton or the planner's notion of acceptance.

use rtlplan_logic::{Formula, Kind, lasso};

use crate::scenario::SafetySet;
use crate::session::Session;
use crate::summary::{Summary, Verdict};

/// The safety CBFs constrain the *reference* velocity; the physical TCP follows it through the
/// impedance controller with a lag, and a push moves it by force. A margin down to −5 mm
/// counts as safe; deeper is a violation.
pub const SAFETY_TOLERANCE_M: f64 = 0.005;

/// The final letter run must last at least this long for the lasso to describe a settled
/// behaviour; shorter is reported (the verdict still comes from the oracle).
pub const SETTLED_S: f64 = 3.0;

/// Margin of each safety set at TCP position `x` (metres; < 0 = inside the unsafe region),
/// folded into `mins`; returns the smallest.
pub fn safety_margins(
    sets: &[SafetySet],
    x: [f64; 3],
    hand: Option<[f64; 3]>,
    mins: &mut [f64],
) -> f64 {
    let mut least = f64::INFINITY;
    for (k, set) in sets.iter().enumerate() {
        let m = match set {
            SafetySet::Plane {
                point_m,
                normal,
                depth_m,
                ..
            } => (0..3).map(|i| normal[i] * (x[i] - point_m[i])).sum::<f64>() + depth_m,
            SafetySet::Box { min_m, max_m, .. } => (0..3)
                .map(|i| (x[i] - min_m[i]).min(max_m[i] - x[i]))
                .fold(f64::INFINITY, f64::min),
            SafetySet::Sphere {
                center_m,
                radius_m,
                follows_person,
                ..
            } => {
                let c = if *follows_person {
                    match hand {
                        Some(h) => h,
                        None => continue,
                    }
                } else {
                    *center_m
                };
                (0..3).map(|i| (x[i] - c[i]).powi(2)).sum::<f64>().sqrt() - radius_m
            }
        };
        let m = if m.is_nan() { f64::NEG_INFINITY } else { m };
        if let Some(slot) = mins.get_mut(k) {
            *slot = slot.min(m);
        }
        least = least.min(m);
    }
    least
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

/// Verify the run so far and summarise it; `wall_s` is the wall-clock time it took.
pub fn summarize(session: &Session, wall_s: f64) -> Summary {
    let model = session.model();
    let s = &model.scenario;
    let st = session.stats();
    let mut reasons = Vec::new();

    let stutter_free = !has_next(&s.formula);
    let runs = session.letters().runs();
    let (prefix, cycle) = lasso_of(runs, stutter_free);
    let ltl_holds = lasso::holds(&s.formula, &model.ap_names, &prefix, &cycle);
    if !ltl_holds {
        reasons.push(
            "the sampled (σ_u, σ_c) word violates the specification (LTL oracle)".to_string(),
        );
    }
    let hz = f64::from(s.rates.planner_hz);
    if let Some(&(_, n)) = runs.last()
        && (n as f64) / hz < SETTLED_S
    {
        reasons.push(format!(
            "note: the run ended {:.2} s after the last letter change (not settled)",
            n as f64 / hz
        ));
    }
    if st.deadline_misses > 0 {
        reasons.push(format!("{} reach deadline(s) missed", st.deadline_misses));
    }
    let min_margin = st.min_cbf.iter().copied().fold(f64::INFINITY, f64::min);
    for (k, m) in st.min_cbf.iter().enumerate() {
        if *m < -SAFETY_TOLERANCE_M {
            reasons.push(format!(
                "safety set `{}` violated: margin {:.4} m",
                s.safety[k].name(),
                m
            ));
        }
    }
    if st.non_finite {
        reasons.push("a non-finite value (NaN / inf) appeared in the loop".into());
    }
    if st.qp_failures > 0 {
        reasons.push(format!("{} motion-planner QP failure(s)", st.qp_failures));
    }
    if st.planner_violations > 0 {
        reasons.push(format!(
            "the planner observed {} letter(s) with no transition",
            st.planner_violations
        ));
    }
    let failed = !ltl_holds
        || st.deadline_misses > 0
        || min_margin < -SAFETY_TOLERANCE_M
        || st.non_finite
        || st.qp_failures > 0
        || st.planner_violations > 0;
    let verdict = if st.deadlocks > 0 {
        reasons.push(format!(
            "{} deadlock(s) reported by the planner",
            st.deadlocks
        ));
        Verdict::Deadlock
    } else if failed {
        Verdict::Violated
    } else {
        Verdict::Satisfied
    };
    let sim_seconds = session.sim_time_s();
    let name = |b: &Option<u16>| match b {
        Some(i) => s.controllable[usize::from(*i)].name.clone(),
        None => "hold".to_string(),
    };
    let reaches = st
        .reach_log
        .iter()
        .filter(|e| e.reached_s.is_some())
        .count() as u32
        + st.open_reach.is_some_and(|e| e.reached_s.is_some()) as u32;
    Summary {
        scenario: s.name.clone(),
        seed: session.seed(),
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
        switches: st.switches,
        reaches,
        qp_failures: st.qp_failures,
        non_finite: st.non_finite,
        deadlocks: st.deadlocks,
        ltl_holds,
        letters: session.letters().len(),
        lasso_prefix: prefix.len(),
        lasso_cycle: cycle.len(),
        behaviours: st.behaviours.iter().map(name).collect(),
        reasons,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margins_of_plane_box_and_sphere() {
        let sets = vec![
            SafetySet::Plane {
                name: "board".into(),
                point_m: [0.0, 0.0, 0.0],
                normal: [0.0, 0.0, 1.0],
                depth_m: 0.01,
            },
            SafetySet::Box {
                name: "ws".into(),
                min_m: [0.0, -1.0, -1.0],
                max_m: [1.0, 1.0, 1.0],
            },
            SafetySet::Sphere {
                name: "hand".into(),
                center_m: [0.0; 3],
                radius_m: 0.1,
                follows_person: true,
            },
        ];
        let mut mins = vec![f64::INFINITY; 3];
        let m = safety_margins(&sets, [0.5, 0.0, -0.005], None, &mut mins);
        assert!((mins[0] - 0.005).abs() < 1e-12);
        assert!((mins[1] - 0.5).abs() < 1e-12);
        assert!(mins[2].is_infinite(), "absent person: no sphere");
        assert!((m - 0.005).abs() < 1e-12);
        let m = safety_margins(&sets, [0.5, 0.0, 0.2], Some([0.5, 0.0, 0.25]), &mut mins);
        assert!((m + 0.05).abs() < 1e-12, "{m}");
        assert!((mins[2] + 0.05).abs() < 1e-12);
        let m = safety_margins(&sets, [f64::NAN, 0.0, 0.0], None, &mut mins);
        assert_eq!(m, f64::NEG_INFINITY, "NaN positions count as unsafe");
    }

    #[test]
    fn lasso_takes_the_last_run_as_cycle() {
        let runs = [(1, 3), (2, 1), (5, 10)];
        assert_eq!(lasso_of(&runs, true), (vec![1, 2], vec![5]));
        assert_eq!(lasso_of(&runs, false), (vec![1, 1, 1, 2], vec![5]));
        assert_eq!(lasso_of(&[], true), (vec![], vec![0]));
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
