//! Closed-loop property test: random RTL specifications (logic's
//! `random::rtl_spec`), translated natively, kept when the analysis says they
//! satisfy Assumption 1; random σ_u sequences that change finitely often; the
//! planner chooses σ_c every tick (the chosen behaviour's proposition holds,
//! the others are false). The infinite word — closed into a lasso when the
//! whole planner state repeats under the stable tail — must satisfy the
//! formula according to the independent lasso-word evaluator
//! (`rtlplan_logic::lasso::holds`). Specs that violate Assumption 1 are
//! checked the other way: following the reported witness, the planner holds.

use std::collections::HashMap;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::{Automaton, TranslateOptions, Valuation, translate};
use rtlplan_logic::lasso::holds;
use rtlplan_logic::random::rtl_spec;
use rtlplan_planner::{PlannedBehaviour, PlannerModel, PlannerState, Status, analyze};

const UNC: [&str; 3] = ["u0", "u1", "u2"];
const CTRL: [&str; 4] = ["c0", "c1", "c2", "c3"];
const SPECS: u64 = 1500;
const WORDS_PER_SPEC: usize = 6;

/// Run the planner on `env` (then `tail` forever); returns the lasso word.
fn closed_loop(
    m: &PlannerModel,
    env: &[Valuation],
    tail: Valuation,
) -> Result<(Vec<Valuation>, Vec<Valuation>), String> {
    let mut st = PlannerState::new(m);
    let mut word = Vec::new();
    let mut seen: HashMap<PlannerState, usize> = HashMap::new();
    for tick in 0..100_000 {
        let sigma_u = env.get(tick).copied().unwrap_or(tail);
        if tick >= env.len() {
            if let Some(&start) = seen.get(&st) {
                let cycle = word[start..].to_vec();
                word.truncate(start);
                return Ok((word, cycle));
            }
            seen.insert(st.clone(), tick);
        }
        let b = st.choose(m, sigma_u);
        if b == PlannedBehaviour::Hold {
            return Err(format!("hold at tick {tick} in state {}", st.state()));
        }
        let ctrl = m.behaviour_letter(b);
        let out = st.step(m, sigma_u, ctrl);
        if matches!(out.status, Status::Deadlock | Status::Violation) {
            return Err(format!("{:?} at tick {tick}", out.status));
        }
        word.push(sigma_u | ctrl);
    }
    Err("no repetition within 100000 ticks".into())
}

/// A nondeterministic automaton with the language of `aut`: every state gets
/// a copy; original edges may also lead to the destination's copy; copies keep
/// a random part of the edges (to either version) and are accepting only
/// sometimes. The original runs are all still there, so the language is the
/// same, but runs through copies may die or never accept: a planner that
/// commits to the wrong run fails.
fn nondeterministic_variant(aut: &Automaton, rng: &mut ChaCha8Rng) -> Automaton {
    let n = aut.num_states();
    let mut b = Automaton::new(aut.aps.clone(), 2 * n);
    b.initial = aut.initial;
    for q in 0..n {
        b.states[q].accepting = aut.states[q].accepting;
        b.states[q + n].accepting = aut.states[q].accepting && rng.random_bool(0.5);
        for e in &aut.states[q].edges {
            b.add_edge(q as u32, e.dst, e.label.clone());
            if rng.random_bool(0.5) {
                b.add_edge(q as u32, e.dst + n as u32, e.label.clone());
            }
            if rng.random_bool(0.7) {
                let d = if rng.random_bool(0.5) {
                    e.dst
                } else {
                    e.dst + n as u32
                };
                b.add_edge((q + n) as u32, d, e.label.clone());
            }
        }
    }
    // Random edge order, so that "first matching edge" would pick copies.
    for s in &mut b.states {
        for i in (1..s.edges.len()).rev() {
            s.edges.swap(i, rng.random_range(0..=i));
        }
    }
    b
}

#[test]
fn closed_loop_words_satisfy_the_spec() {
    let opts = TranslateOptions::default();
    let mut nondet_cases = 0;
    let (mut cases, mut specs_ok, mut specs_violating, mut untranslated, mut nondet) =
        (0, 0, 0, 0, 0);
    let mut witnesses_checked = 0;
    for seed in 0..SPECS {
        let mut rng = ChaCha8Rng::seed_from_u64(0xC105_ED00 + seed);
        let nu = rng.random_range(1..=UNC.len());
        let nc = rng.random_range(2..=CTRL.len());
        let size = rng.random_range(1..=4);
        let f = rtl_spec(&mut rng, &UNC[..nu], &CTRL[..nc], size);
        let aut = match translate(&f, &opts) {
            Ok(a) => a,
            Err(_) => {
                untranslated += 1;
                continue;
            }
        };
        let m = PlannerModel::new(aut, &UNC[..nu], &CTRL[..nc])
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let aps = m.automaton().aps.clone();
        let an = analyze(&m);
        if !an.assumption1 {
            specs_violating += 1;
            if m.automaton().is_deterministic() {
                let v = &an.violations[0];
                let mut st = PlannerState::new(&m);
                for w in &v.witness {
                    let env = m.env_from_bools(
                        &m.uncontrollables()
                            .iter()
                            .map(|u| w.env.contains(u))
                            .collect::<Vec<_>>(),
                    );
                    let b = match w.behaviour.as_str() {
                        "idle" => PlannedBehaviour::Idle,
                        c => PlannedBehaviour::Run(
                            m.controllables().iter().position(|x| x == c).unwrap(),
                        ),
                    };
                    st.step(&m, env, m.behaviour_letter(b));
                }
                assert_eq!(st.state(), v.state, "seed {seed}: witness of {f}");
                let env = m.env_from_bools(
                    &m.uncontrollables()
                        .iter()
                        .map(|u| v.env.contains(u))
                        .collect::<Vec<_>>(),
                );
                assert_eq!(
                    st.choose(&m, env),
                    PlannedBehaviour::Hold,
                    "seed {seed}: {f}"
                );
                witnesses_checked += 1;
            }
            continue;
        }
        specs_ok += 1;
        let umask = (1u64 << nu) - 1;
        for _ in 0..WORDS_PER_SPEC {
            let changes = rng.random_range(0..8);
            let mut env = Vec::new();
            for _ in 0..changes {
                let v = m.env_from_declared_bits(rng.random::<u64>() & umask);
                for _ in 0..rng.random_range(1..4) {
                    env.push(v);
                }
            }
            let tail = m.env_from_declared_bits(rng.random::<u64>() & umask);
            let (prefix, cycle) = closed_loop(&m, &env, tail)
                .unwrap_or_else(|e| panic!("seed {seed} {f}: env {env:?} tail {tail}: {e}"));
            let accepted = m.automaton().accepts_lasso(&prefix, &cycle);
            let sat = holds(&f, &aps, &prefix, &cycle);
            assert!(
                accepted,
                "seed {seed}: automaton rejects the planner's word for {f}: {prefix:?} ({cycle:?})^w"
            );
            assert!(
                sat,
                "seed {seed}: {f} violated by the planner's word {prefix:?} ({cycle:?})^w over {aps:?}"
            );
            cases += 1;
        }
        // The same spec through a nondeterministic automaton of the same language.
        let variant = nondeterministic_variant(m.automaton(), &mut rng);
        if variant.is_deterministic() {
            continue;
        }
        nondet += 1;
        let mv = PlannerModel::new(variant, &UNC[..nu], &CTRL[..nc]).unwrap();
        for _ in 0..WORDS_PER_SPEC {
            let changes = rng.random_range(0..8);
            let env: Vec<Valuation> = (0..changes)
                .map(|_| mv.env_from_declared_bits(rng.random::<u64>() & umask))
                .collect();
            let tail = mv.env_from_declared_bits(rng.random::<u64>() & umask);
            let (prefix, cycle) = closed_loop(&mv, &env, tail).unwrap_or_else(|e| {
                panic!("seed {seed} {f} (nondeterministic variant): env {env:?} tail {tail}: {e}")
            });
            assert!(
                mv.automaton().accepts_lasso(&prefix, &cycle),
                "seed {seed}: variant rejects the planner's word"
            );
            assert!(
                holds(&f, &aps, &prefix, &cycle),
                "seed {seed}: {f} violated (variant) by {prefix:?} ({cycle:?})^w"
            );
            nondet_cases += 1;
        }
    }
    eprintln!(
        "closed loop: {cases} (spec, σ_u sequence) cases on {specs_ok} specs satisfying Assumption 1, \
         {nondet_cases} more on {nondet} nondeterministic variants; \
         {specs_violating} specs violate it ({witnesses_checked} witnesses replayed to a hold); \
         {untranslated} not translated"
    );
    assert!(cases >= 2000, "only {cases} cases");
    assert!(
        witnesses_checked >= 50,
        "only {witnesses_checked} witnesses"
    );
    assert!(
        nondet_cases >= 2000,
        "only {nondet_cases} nondeterministic cases"
    );
}
