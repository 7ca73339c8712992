//! The paper's worked example (§IV-A, Fig. 3) and the planner's step semantics
//! on small hand-built automata: idle, stay, off-plan replan, deadlock, violation.

mod common;

use common::{cube, fig3};
use rtlplan_automaton::{Automaton, Label, TranslateOptions, translate};
use rtlplan_planner::{PlannedBehaviour, PlannerModel, PlannerState, Status, analyze};

const H: u64 = 0b001;
const S: u64 = 0b010;

fn fig3_model(aut: Automaton) -> PlannerModel {
    PlannerModel::new(aut, &["h"], &["s", "p"]).unwrap()
}

/// Paper: s0 = 0, h = 1 -> stir; h becomes 0 while stirring -> state 1, path
/// 1 -> 0 -> 0, press button.
fn paper_walk(m: &PlannerModel) {
    let (h, s, p) = (
        1u64 << m.automaton().ap_index("h").unwrap(),
        1u64 << m.automaton().ap_index("s").unwrap(),
        1u64 << m.automaton().ap_index("p").unwrap(),
    );
    let stir = PlannedBehaviour::Run(0);
    let press = PlannedBehaviour::Run(1);
    let mut st = PlannerState::new(m);
    let q0 = m.automaton().initial;
    let out = st.step(m, h, s);
    assert_eq!(out.behaviour, stir);
    assert_eq!(out.state, q0);
    assert_eq!(out.status, Status::Replanned);
    let plan = st.plan().unwrap();
    assert_eq!(plan.prefix, &[q0]);
    assert_eq!(plan.cycle, &[q0, q0]);
    // Stirring under h: follow the self-loop.
    let out = st.step(m, h, s);
    assert_eq!((out.behaviour, out.status), (stir, Status::Following));
    // h becomes 0 while stirring: the automaton moves to the "owes p" state.
    let out = st.step(m, 0, s);
    let q1 = out.state;
    assert_ne!(q1, q0);
    assert_eq!(out.status, Status::Replanned);
    assert_eq!(out.behaviour, press);
    let plan = st.plan().unwrap();
    assert_eq!(plan.prefix, &[q1, q0]);
    assert_eq!(plan.cycle, &[q0, q0]);
    assert_eq!(plan.prefix_behaviours().collect::<Vec<_>>(), vec![press]);
    // Pressing: 1 -> 0, then keep pressing on the cycle (G F p under !h).
    let out = st.step(m, 0, p);
    assert_eq!(
        (out.state, out.status, out.behaviour, out.progress),
        (q0, Status::Following, press, 1)
    );
    let out = st.step(m, 0, p);
    assert_eq!(
        (out.state, out.status, out.progress),
        (q0, Status::Following, 1)
    );
}

#[test]
fn fig3_by_hand() {
    let m = fig3_model(fig3());
    paper_walk(&m);
    // The paper's own example violates Assumption 1: after h = 0 (state 1 owes
    // a p), h = 1 held forever demands stir every step, so p can only come with
    // s at the same time, which one-hot behaviours forbid.
    let a = analyze(&m);
    assert!(!a.assumption1, "{a:?}");
    assert_eq!((a.pairs_plan, a.pairs_deadlock), (3, 1));
    let v = &a.violations[0];
    assert_eq!((v.state, v.env.clone()), (1, vec!["h".to_string()]));
    assert_eq!(v.witness.len(), 1);
    assert!(v.witness[0].env.is_empty());
    assert_eq!(v.witness[0].behaviour, "idle");
    // ... but this planner never goes there: under !h it presses p from state 0
    // (the accepting self-loop) instead of idling into state 1.
    assert!(v.planner_witness.is_none());
    assert_eq!(a.closed_loop_deadlocks, 0);
    assert!(a.closed_loop_exhaustive && a.closed_loop_configs >= 2);
    let mut st = PlannerState::new(&m);
    st.step(&m, 0, 0);
    let out = st.step(&m, H, S);
    assert_eq!(
        (out.state, out.status, out.behaviour),
        (1, Status::Deadlock, PlannedBehaviour::Hold)
    );
    assert!(!a.unsatisfiable && !a.unsatisfiable_one_hot);
    assert!(
        a.never_chosen.is_empty() && a.unused_propositions.is_empty(),
        "{a:?}"
    );
}

#[test]
fn fig3_via_translation() {
    let f = rtlplan_logic::parse("G(h -> s) & G(!h -> F p)").unwrap();
    let aut = translate(&f, &TranslateOptions::default()).unwrap();
    assert_eq!(aut.num_states(), 2);
    assert!(aut.is_deterministic());
    paper_walk(&fig3_model(aut));
}

#[test]
fn staying_put_keeps_the_plan_and_off_plan_moves_replan() {
    let m = fig3_model(fig3());
    let mut st = PlannerState::new(&m);
    st.step(&m, 0, S); // 0 -> 1 (h = 0, no p)
    assert_eq!(st.state(), 1);
    // Still stirring instead of pressing: the automaton stays in 1 (allowed).
    let out = st.step(&m, 0, S);
    assert_eq!(
        (out.state, out.status, out.progress),
        (1, Status::Following, 0)
    );
    assert_eq!(out.behaviour, PlannedBehaviour::Run(1));
    // Idle letter under h = 0 from state 1 also stays.
    let out = st.step(&m, 0, 0);
    assert_eq!(out.status, Status::Following);
}

/// G(h -> s): one accepting state with label `!h | s`.
fn g_h_s() -> PlannerModel {
    let mut a = Automaton::new(vec!["h".into(), "s".into()], 1);
    a.states[0].accepting = true;
    a.add_edge(0, 0, cube(&[(0, false)]).or(&cube(&[(1, true)])));
    PlannerModel::new(a, &["h"], &["s"]).unwrap()
}

#[test]
fn idle_when_the_label_allows_all_controllables_false() {
    let m = g_h_s();
    let mut st = PlannerState::new(&m);
    assert_eq!(st.choose(&m, 0), PlannedBehaviour::Idle);
    assert_eq!(st.choose(&m, H), PlannedBehaviour::Run(0));
    let out = st.step(&m, 0, 0);
    assert_eq!(out.behaviour, PlannedBehaviour::Idle);
    // Idle is preferred even while s runs (the edge allows both).
    let out = st.step(&m, 0, S);
    assert_eq!(out.behaviour, PlannedBehaviour::Idle);
    let out = st.step(&m, H, S);
    assert_eq!(
        (out.behaviour, out.status),
        (PlannedBehaviour::Run(0), Status::Replanned)
    );
}

#[test]
fn violation_keeps_the_state_and_replans() {
    let m = g_h_s();
    let mut st = PlannerState::new(&m);
    let out = st.step(&m, H, 0); // h without s: no transition
    assert_eq!(out.status, Status::Violation);
    assert_eq!(out.state, 0);
    assert_eq!(out.behaviour, PlannedBehaviour::Run(0));
    let out = st.step(&m, H, S);
    assert_eq!(out.status, Status::Following);
}

#[test]
fn deadlock_is_reported_with_hold_and_a_witness() {
    // G(h -> s) & G(h -> X !s) with accepting self-loop: under h held, no cycle.
    // States: 0 (free), 1 (s forbidden now). h & s: 0 -> 1; from 1, h needs s but s is forbidden.
    let mut a = Automaton::new(vec!["h".into(), "s".into()], 2);
    a.states[0].accepting = true;
    a.states[1].accepting = true;
    a.add_edge(0, 0, cube(&[(0, false)]));
    a.add_edge(0, 1, cube(&[(0, true), (1, true)]));
    a.add_edge(1, 0, cube(&[(0, false), (1, false)]));
    let m = PlannerModel::new(a, &["h"], &["s"]).unwrap();
    let mut st = PlannerState::new(&m);
    // From 0 under h: 0 -> 1 with s, then 1 has no edge under h: no cycle.
    let out = st.step(&m, H, S);
    assert_eq!(out.state, 1);
    assert_eq!(
        (out.status, out.behaviour),
        (Status::Deadlock, PlannedBehaviour::Hold)
    );
    assert!(st.plan().is_none());
    // The environment releases h: the run recovers.
    let out = st.step(&m, 0, 0);
    assert_eq!(
        (out.state, out.status, out.behaviour),
        (0, Status::Replanned, PlannedBehaviour::Idle)
    );
    let an = analyze(&m);
    assert!(!an.assumption1);
    assert_eq!((an.pairs_plan, an.pairs_deadlock), (2, 2));
    let v1 = an.violations.iter().find(|v| v.state == 1).unwrap();
    assert_eq!(v1.env, vec!["h".to_string()]);
    assert_eq!(v1.witness.len(), 1);
    assert_eq!(v1.witness[0].behaviour, "s");
    assert_eq!(v1.witness[0].env, vec!["h".to_string()]);
    let v0 = an.violations.iter().find(|v| v.state == 0).unwrap();
    assert!(v0.witness.is_empty());
    // In closed loop the planner holds at once under h (it never takes 0 -> 1).
    assert_eq!(v0.planner_witness, Some(vec![vec!["h".to_string()]]));
    assert!(v1.planner_witness.is_none());
    assert_eq!(an.closed_loop_deadlocks, 1);
}

#[test]
fn analysis_finds_unused_propositions_unsatisfiability_and_never_chosen() {
    // Label (a & b) | (!a & b) mentions a but does not depend on it; c never chosen.
    let mut aut = Automaton::new(vec!["u".into(), "a".into(), "b".into(), "c".into()], 1);
    aut.states[0].accepting = true;
    aut.add_edge(
        0,
        0,
        cube(&[(1, true), (2, true)]).or(&cube(&[(1, false), (2, true)])),
    );
    let m = PlannerModel::new(aut, &["u", "v"], &["a", "b", "c"]).unwrap();
    let an = analyze(&m);
    assert_eq!(an.unused_propositions, vec!["u", "v", "a", "c"]);
    assert_eq!(an.never_chosen, vec!["a", "c"]);
    assert!(an.assumption1 && !an.unsatisfiable);
    // b & c required together: satisfiable, but not with one behaviour at a time.
    let mut aut = Automaton::new(vec!["b".into(), "c".into()], 1);
    aut.states[0].accepting = true;
    aut.add_edge(0, 0, cube(&[(0, true), (1, true)]));
    let m = PlannerModel::new(aut, &[], &["b", "c"]).unwrap();
    let an = analyze(&m);
    assert!(!an.unsatisfiable && an.unsatisfiable_one_hot && !an.assumption1);
    // No accepting state at all.
    let mut aut = Automaton::new(vec!["b".into()], 1);
    aut.add_edge(0, 0, Label::tt());
    let an = analyze(&PlannerModel::new(aut, &[], &["b"]).unwrap());
    assert!(an.unsatisfiable && an.unsatisfiable_one_hot);
}

#[test]
fn bad_partitions_are_errors() {
    let e = PlannerModel::new(fig3(), &["h"], &["s"]).unwrap_err();
    assert!(e.to_string().contains("`p`"), "{e}");
    let e = PlannerModel::new(fig3(), &["h", "s"], &["s", "p"]).unwrap_err();
    assert!(e.to_string().contains("twice"), "{e}");
}

#[test]
fn analysis_under_a_budget_stops_with_the_reason() {
    use rtlplan_budget::{Budget, Exhausted};
    use std::time::Duration;
    let m = fig3_model(fig3());
    // Unlimited: the same analysis as `analyze`.
    let a = rtlplan_planner::analyze_within(&m, &Budget::unlimited()).unwrap();
    assert_eq!(a, analyze(&m));
    // Cancelled, out of time, out of memory: stopped, saying which.
    let b = Budget::unlimited();
    b.cancel();
    assert_eq!(
        rtlplan_planner::analyze_within(&m, &b),
        Err(Exhausted::Cancelled)
    );
    let b = Budget::with_time(Duration::ZERO);
    assert_eq!(
        rtlplan_planner::analyze_within(&m, &b),
        Err(Exhausted::Time { limit_ms: 0 })
    );
    let b = Budget::new(Duration::from_secs(3600), 1);
    assert!(matches!(
        rtlplan_planner::analyze_within(&m, &b),
        Err(Exhausted::Memory { limit_bytes: 1, .. })
    ));
}
