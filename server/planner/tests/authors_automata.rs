//! Exhaustive over every (reachable state, σ_u) pair of the authors' three
//! Spot automata: a plan or a reported deadlock, never a panic; every plan a
//! real shortest path of the one-hot σ_u-filtered graph ending in a shortest
//! accepting cycle (checked against an independent all-pairs BFS); the
//! documented tie-break; and the stepped planner reaching an accepting cycle
//! (or holding) from every pair, including on the nondeterministic mannequin.

mod common;

use std::collections::VecDeque;

use common::{Reference, authors_model, check_lasso, letter};
use rtlplan_automaton::{StateId, Valuation};
use rtlplan_planner::{PlannedBehaviour, PlannerModel, PlannerState, Status, analyze};

/// Shortest one-hot letter path from the initial state to every state.
fn paths(m: &PlannerModel) -> Vec<Option<Vec<(Valuation, PlannedBehaviour)>>> {
    let aut = m.automaton();
    let n = aut.num_states();
    let mut behaviours = vec![PlannedBehaviour::Idle];
    behaviours.extend((0..m.controllables().len()).map(PlannedBehaviour::Run));
    let mut out: Vec<Option<Vec<(Valuation, PlannedBehaviour)>>> = vec![None; n];
    out[aut.initial as usize] = Some(Vec::new());
    let mut queue = VecDeque::from([aut.initial]);
    while let Some(q) = queue.pop_front() {
        for e in &aut.states[q as usize].edges {
            if out[e.dst as usize].is_some() {
                continue;
            }
            'find: for env in 0..m.num_envs() {
                let v = m.env_valuation(env);
                for &b in &behaviours {
                    if e.label.eval(letter(m, v, b)) {
                        let mut p = out[q as usize].clone().unwrap();
                        p.push((v, b));
                        out[e.dst as usize] = Some(p);
                        queue.push_back(e.dst);
                        break 'find;
                    }
                }
            }
        }
    }
    out
}

/// The first move must be optimal and follow the tie-break: idle if an optimal
/// move allows it, else the running behaviour if it can, else the lowest index.
fn check_tie_break(
    m: &PlannerModel,
    r: &Reference,
    q: StateId,
    running: Option<usize>,
    first: (StateId, PlannedBehaviour),
) {
    let aut = m.automaton();
    let d = r.distance(q).unwrap();
    let optimal = |t: StateId| -> bool {
        if d > 0 {
            r.distance(t) == Some(d - 1)
        } else {
            let c = r.cycle[q as usize].unwrap();
            if t == q {
                c == 1
            } else {
                r.dist[t as usize][q as usize] == Some(c - 1)
            }
        }
    };
    let mut options = Vec::new();
    for e in &aut.states[q as usize].edges {
        if !optimal(e.dst) {
            continue;
        }
        let mut bs = vec![PlannedBehaviour::Idle];
        bs.extend((0..m.controllables().len()).map(PlannedBehaviour::Run));
        for b in bs {
            if e.label.eval(letter(m, r.sigma_u, b)) {
                options.push(b);
            }
        }
    }
    let want = if options.contains(&PlannedBehaviour::Idle) {
        PlannedBehaviour::Idle
    } else if let Some(run) = running.filter(|&i| options.contains(&PlannedBehaviour::Run(i))) {
        PlannedBehaviour::Run(run)
    } else {
        *options
            .iter()
            .min_by_key(|b| match b {
                PlannedBehaviour::Run(i) => *i,
                _ => usize::MAX,
            })
            .unwrap()
    };
    assert_eq!(
        first.1, want,
        "tie-break at {q} under {:b} running {running:?}: options {options:?}",
        r.sigma_u
    );
}

/// (plans, deadlocks) over every pair; None when the reference data is absent (skip).
fn exhaustive(file: &str) -> Option<(usize, usize)> {
    let m = authors_model(file)?;
    let an = analyze(&m);
    let aut = m.automaton();
    let n = aut.num_states();
    let to = paths(&m);
    let (mut plan, mut deadlock, mut multi_option) = (0, 0, 0);
    for e in 0..m.num_envs() {
        let v = m.env_valuation(e);
        let r = Reference::new(&m, v);
        for q in 0..n as StateId {
            assert_eq!(
                m.is_reachable(q),
                to[q as usize].is_some(),
                "{file}: reachability of {q}"
            );
            if !m.is_reachable(q) {
                continue;
            }
            let want = r.distance(q);
            let mut seen_first = std::collections::HashSet::new();
            for running in std::iter::once(None).chain((0..m.controllables().len()).map(Some)) {
                match m.plan(v, q, running) {
                    Some(p) => {
                        check_lasso(&m, &r, q, &p)
                            .unwrap_or_else(|err| panic!("{file} q={q} σ_u={v:b}: {err}: {p:?}"));
                        let first = (*p.prefix.get(1).unwrap_or(&p.cycle[1]), p.first_behaviour());
                        check_tie_break(&m, &r, q, running, first);
                        seen_first.insert(first.1);
                    }
                    None => assert!(
                        want.is_none(),
                        "{file} q={q} σ_u={v:b}: no plan but distance {want:?}"
                    ),
                }
            }
            multi_option += (seen_first.len() > 1) as usize;
            if want.is_some() {
                plan += 1
            } else {
                deadlock += 1
            }

            // The stepped planner: reach q along the path, then hold σ_u.
            let mut st = PlannerState::new(&m);
            for &(pv, pb) in to[q as usize].as_ref().unwrap() {
                st.step(&m, pv, m.behaviour_letter(pb));
            }
            assert!(st.states().any(|s| s == q));
            let any_plan = st.states().any(|s| r.distance(s).is_some());
            if aut.is_deterministic() {
                assert_eq!(st.states().collect::<Vec<_>>(), vec![q]);
            }
            if !any_plan {
                assert_eq!(st.choose(&m, v), PlannedBehaviour::Hold, "{file} q={q}");
                continue;
            }
            let mut accepting_late = 0;
            for tick in 0..3 * n {
                let b = st.choose(&m, v);
                assert_ne!(
                    b,
                    PlannedBehaviour::Hold,
                    "{file} q={q} σ_u={v:b} tick {tick}"
                );
                let out = st.step(&m, v, m.behaviour_letter(b));
                assert!(
                    matches!(out.status, Status::Following | Status::Replanned),
                    "{file} q={q} σ_u={v:b} tick {tick}: {out:?}"
                );
                if tick > 0 {
                    assert_eq!(
                        out.status,
                        Status::Following,
                        "{file} q={q} σ_u={v:b} tick {tick}"
                    );
                }
                if tick >= 2 * n && aut.states[out.state as usize].accepting {
                    accepting_late += 1;
                }
            }
            assert!(
                accepting_late > 0,
                "{file} q={q} σ_u={v:b}: no accepting visit"
            );
        }
    }
    assert_eq!(
        (an.pairs_plan, an.pairs_deadlock),
        (plan, deadlock),
        "{file}: analysis counts"
    );
    assert_eq!(an.violations.len(), deadlock);
    for viol in &an.violations {
        // The witness is a real letter path to the deadlocking state.
        let mut st = PlannerState::new(&m);
        for w in &viol.witness {
            let v = m.env_from_bools(
                &m.uncontrollables()
                    .iter()
                    .map(|u| w.env.contains(u))
                    .collect::<Vec<_>>(),
            );
            let b = match w.behaviour.as_str() {
                "idle" => PlannedBehaviour::Idle,
                name => {
                    PlannedBehaviour::Run(m.controllables().iter().position(|c| c == name).unwrap())
                }
            };
            let out = st.step(&m, v, m.behaviour_letter(b));
            assert_ne!(out.status, Status::Violation);
        }
        assert!(
            st.states().any(|s| s == viol.state),
            "{file}: witness misses {}",
            viol.state
        );
    }
    // Closed-loop witnesses: σ_u sequences under which the planner itself
    // reaches the deadlock (choosing its own behaviours).
    let mut closed = 0;
    for viol in an.violations.iter().filter(|v| v.planner_witness.is_some()) {
        let seq = viol.planner_witness.as_ref().unwrap();
        let env_of = |names: &Vec<String>| {
            m.env_from_bools(
                &m.uncontrollables()
                    .iter()
                    .map(|u| names.contains(u))
                    .collect::<Vec<_>>(),
            )
        };
        let mut st = PlannerState::new(&m);
        for names in &seq[..seq.len() - 1] {
            let v = env_of(names);
            let b = st.choose(&m, v);
            assert_ne!(b, PlannedBehaviour::Hold);
            st.step(&m, v, m.behaviour_letter(b));
        }
        assert_eq!(seq.last().unwrap(), &viol.env);
        assert_eq!(st.state(), viol.state);
        assert_eq!(st.choose(&m, env_of(&viol.env)), PlannedBehaviour::Hold);
        closed += 1;
    }
    assert_eq!(closed, an.closed_loop_deadlocks);
    assert!(an.closed_loop_exhaustive);
    eprintln!(
        "{file}: {} reachable states x {} σ_u: {plan} plan, {deadlock} deadlock; {multi_option} pairs where the running behaviour changes the first choice; \
         unsatisfiable {} / one-hot {}; unused {:?}; never chosen {:?}; closed loop: {} configurations, {} deadlocks reachable",
        an.reachable_states,
        an.env_valuations,
        an.unsatisfiable,
        an.unsatisfiable_one_hot,
        an.unused_propositions,
        an.never_chosen,
        an.closed_loop_configs,
        an.closed_loop_deadlocks
    );
    Some((plan, deadlock))
}

#[test]
fn two_ds_every_pair() {
    let Some((plan, deadlock)) = exhaustive("two_DS.hoa") else {
        return;
    };
    assert_eq!(plan + deadlock, 45 * 16);
}

#[test]
fn mannequin_every_pair() {
    let Some((plan, deadlock)) = exhaustive("mannequin.hoa") else {
        return;
    };
    assert_eq!(plan + deadlock, 64 * 16);
}

#[test]
fn cooking_every_pair() {
    let Some((plan, deadlock)) = exhaustive("cooking.hoa") else {
        return;
    };
    assert_eq!(plan + deadlock, 43 * 8);
}
