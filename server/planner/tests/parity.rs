//! The parity method (issue 12: a complete method for nondeterministic
//! automata), `rtlplan_planner::game::parity`: its verdict against the
//! formula pipeline's on thousands of random specifications (the formula's
//! translated NBA, round-tripped through HOA text so no formula and no
//! negation is left, against the formula's own pipeline: exact Büchi game or
//! bounded synthesis on the negation), the authors' automata and the paper's
//! Fig. 3 as fixed cases, a nondeterministic HOA that was `unknown` before,
//! budgets, the counter-strategy against the planner, and the memory table
//! allocating nothing.

mod common;

use std::collections::HashMap;
use std::time::Duration;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::{Automaton, DpaLimits, TranslateOptions, parse_hoa, to_hoa, translate};
use rtlplan_budget::Budget;
use rtlplan_logic::random::{self, rtl_spec};
use rtlplan_logic::{Formula, parse};
use rtlplan_planner::game::adversary::EnvAdversary;
use rtlplan_planner::game::parity::ParityGame;
use rtlplan_planner::game::witness::counter_play;
use rtlplan_planner::game::{EnvStrategy, decide_by_parity};
use rtlplan_planner::{
    Method, PlannerModel, PlannerState, SolveOptions, Status, Verdict, guarantee, solve,
};

fn parity(m: &PlannerModel) -> ParityGame {
    ParityGame::solve(m, DpaLimits::default(), &Budget::unlimited(), &|| false)
        .expect("small automaton")
}

fn nba_of(f: &Formula, aps: &[String]) -> Automaton {
    let o = TranslateOptions {
        aps: Some(aps.to_vec()),
        determinize: false,
        ..TranslateOptions::default()
    };
    translate(f, &o).expect("translates")
}

/// A random specification: a quarter of the time an RTL spec (`rtl_spec`, whose
/// automata are mostly deterministic already), else a random LTL formula
/// over the same propositions (`random::formula`, size 2-8: `F G`, `G F`,
/// `U` mixes whose NBAs are often nondeterministic and sometimes have no
/// deterministic Büchi automaton).
fn spec(rng: &mut ChaCha8Rng, unc: &[&str], ctrl: &[&str]) -> Formula {
    if rng.random_bool(0.25) {
        let size = rng.random_range(1..=4);
        rtl_spec(rng, unc, ctrl, size)
    } else {
        let aps: Vec<&str> = unc.iter().chain(ctrl).copied().collect();
        let size = rng.random_range(2..=8);
        random::formula(rng, &aps, size)
    }
}

/// Deliverable 5(b): formula → NBA (no determinization) → HOA text → import
/// → parity verdict, against the formula pipeline's verdict (`guarantee`
/// with the negation), on random RTL specs with 1-3 uncontrollable and 1-3
/// controllable propositions. 0 disagreements.
#[test]
fn parity_verdict_on_the_imported_nba_equals_the_formula_pipeline() {
    let unc = ["u0", "u1", "u2"];
    let ctrl = ["c0", "c1", "c2"];
    let (mut compared, mut nondet, mut unknown, mut realizable) = (0, 0, 0, 0);
    let mut disagreements = Vec::new();
    for seed in 0..5000u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let nu = rng.random_range(1..=3);
        let nc = rng.random_range(1..=3);
        let f = spec(&mut rng, &unc[..nu], &ctrl[..nc]);
        let aps: Vec<String> = unc[..nu]
            .iter()
            .chain(&ctrl[..nc])
            .map(|s| s.to_string())
            .collect();
        let opts = TranslateOptions {
            aps: Some(aps.clone()),
            ..TranslateOptions::default()
        };
        let Ok(aut) = translate(&f, &opts) else {
            continue;
        };
        let Ok(mut m) = PlannerModel::new(aut, &unc[..nu], &ctrl[..nc]) else {
            continue;
        };
        let negation = || {
            let o = TranslateOptions {
                aps: Some(aps.clone()),
                determinize: false,
                ..TranslateOptions::default()
            };
            translate(&Formula::not(f.clone()), &o).ok()
        };
        let (g, _) = guarantee(&mut m, &negation, &SolveOptions::default());
        if g.verdict == Verdict::Unknown {
            unknown += 1;
            continue;
        }
        let hoa = to_hoa(&nba_of(&f, &aps), None);
        let imported = parse_hoa(&hoa).expect("our own HOA reads back");
        nondet += !imported.is_deterministic() as usize;
        let Ok(m2) = PlannerModel::new(imported, &unc[..nu], &ctrl[..nc]) else {
            continue;
        };
        let pg = parity(&m2);
        compared += 1;
        realizable += pg.realizable() as usize;
        if pg.realizable() != (g.verdict == Verdict::Realizable) {
            disagreements.push(format!(
                "{f}: pipeline {:?}, parity {}",
                g.verdict,
                pg.realizable()
            ));
        }
    }
    eprintln!(
        "parity differential: {compared} compared ({nondet} imported NBAs nondeterministic, {realizable} realizable), {unknown} unknown to the pipeline, {} disagreements",
        disagreements.len()
    );
    assert!(disagreements.is_empty(), "{disagreements:#?}");
    assert!(
        compared > 4000 && nondet > 300,
        "{compared} compared, {nondet} nondeterministic"
    );
    assert!(
        realizable > 300 && compared - realizable > 300,
        "{realizable} realizable of {compared}"
    );
}

/// The authors' automata: unrealizable as they are, realizable when the
/// environment selects one of w, x, y, z at a time (the verdicts of the
/// Büchi game / bounded synthesis, `cli_plan` and `synthesis` tests).
#[test]
fn authors_automata_get_the_known_verdicts() {
    for file in ["two_DS.hoa", "mannequin.hoa", "cooking.hoa"] {
        let Some(mut m) = common::authors_model(file) else {
            return;
        };
        assert!(!parity(&m).realizable(), "{file} without groups");
        let group: Vec<String> = ["w", "x", "y", "z"]
            .iter()
            .filter(|u| m.uncontrollables().iter().any(|x| x == *u))
            .map(|s| s.to_string())
            .collect();
        m.set_exclusive_groups(&[group]);
        let pg = parity(&m);
        assert!(pg.realizable(), "{file} with the group");
        let (g, _) = guarantee(&mut m, &|| None, &SolveOptions::default());
        assert_eq!(g.verdict, Verdict::Realizable, "{file}");
    }
}

/// Paper Fig. 3, `G(h -> s) & G(!h -> F p)` with `h` uncontrollable: realizable.
#[test]
fn fig3_is_realizable_by_the_parity_game() {
    let m = PlannerModel::new(common::fig3(), &["h"], &["s", "p"]).unwrap();
    assert!(parity(&m).realizable());
    let f = parse("G(h -> s) & G(!h -> F p)").unwrap();
    let aps: Vec<String> = ["h", "s", "p"].iter().map(|s| s.to_string()).collect();
    let m = PlannerModel::new(nba_of(&f, &aps), &["h"], &["s", "p"]).unwrap();
    assert!(parity(&m).realizable());
}

/// `(F G u & G F c) | G F !u`: a tautology once the robot sets `c`
/// infinitely often, but its automaton must guess whether `u` stays true
/// forever, a guess the robot cannot make and the environment cannot
/// exploit. The shipped `specs/examples/guess.hoa` is that NBA.
fn guess_model() -> PlannerModel {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../specs/examples/guess.hoa"
    ))
    .expect("specs/examples/guess.hoa");
    PlannerModel::new(parse_hoa(&text).unwrap(), &["u"], &["c"]).unwrap()
}

/// Deliverable 5(c), planner side: `unknown` before (the Büchi game with the
/// robot resolving runs, then bounded synthesis for the environment, with no
/// negation), realizable now by the parity game.
#[test]
fn a_nondeterministic_hoa_that_was_unknown_is_now_realizable() {
    let mut m = guess_model();
    assert!(!m.automaton().is_deterministic());
    let before = solve(&m, None, &SolveOptions::default());
    assert_eq!(before.verdict, Verdict::Unknown);
    assert!(before.unknown_reason.is_some());
    let (g, syn) = guarantee(&mut m, &|| None, &SolveOptions::default());
    assert_eq!(g.verdict, Verdict::Realizable);
    assert!(
        matches!(g.method, Method::ParityGame { .. }),
        "{:?}",
        g.method
    );
    assert_eq!(g.region_over, "parity_automaton");
    assert!(g.initial_winning && g.winning_pairs > 0);
    assert!(syn.parity.as_ref().unwrap().realizable());
    assert!(g.unknown_reason.is_none());
}

/// Deliverable 5(d): every budget of the parity method ends in `unknown`
/// with its reason, never in a verdict.
#[test]
fn parity_budgets_give_unknown_with_the_reason() {
    let cases: Vec<(SolveOptions, &str)> = vec![
        (
            SolveOptions {
                max_dpa_states: 1,
                ..SolveOptions::default()
            },
            "more than 1 states",
        ),
        (
            SolveOptions {
                time_budget: Duration::ZERO,
                ..SolveOptions::default()
            },
            "budget",
        ),
        (
            {
                let b = Budget::unlimited();
                b.cancel();
                SolveOptions {
                    budget: b,
                    ..SolveOptions::default()
                }
            },
            "cancel",
        ),
    ];
    for (opts, why) in cases {
        let mut m = guess_model();
        let (g, _) = guarantee(&mut m, &|| None, &opts);
        assert_eq!(g.verdict, Verdict::Unknown, "{why}");
        assert_eq!(g.method, Method::None);
        let reason = g.unknown_reason.expect("a reason");
        assert!(reason.to_lowercase().contains(why), "{why}: {reason}");
    }
}

/// Unrealizable nondeterministic automata (random specs' NBAs, with bounded
/// synthesis cut to nothing so the parity game decides): the environment's
/// parity strategy, played against the planner, gives a run the automaton
/// itself rejects (its lasso acceptance, not the DPA), and the live
/// adversary's table plays the same strategy.
#[test]
fn the_parity_counter_strategy_defeats_the_planner() {
    let unc = ["u0", "u1"];
    let ctrl = ["c0", "c1"];
    let tiny = SolveOptions {
        max_k: 0,
        max_nodes: 1,
        ..SolveOptions::default()
    };
    let mut played = 0;
    for seed in 0..2000u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let f = spec(&mut rng, &unc, &ctrl);
        let aps: Vec<String> = unc.iter().chain(&ctrl).map(|s| s.to_string()).collect();
        let Ok(m) = PlannerModel::new(nba_of(&f, &aps), &unc, &ctrl) else {
            continue;
        };
        let mut syn = solve(&m, None, &tiny);
        if syn.verdict != Verdict::Unknown {
            continue;
        }
        decide_by_parity(&m, &mut syn, &SolveOptions::default());
        if syn.verdict != Verdict::Unrealizable {
            continue;
        }
        assert!(matches!(syn.env_strategy, Some(EnvStrategy::Parity)), "{f}");
        let play = counter_play(&m, &syn).expect("a counter-strategy");
        assert!(play.violating, "{f}: {}", play.story);
        let pg = syn.parity.as_ref().unwrap();
        let adv = EnvAdversary::new(&syn).expect("an adversary");
        assert_eq!(
            adv.choice(adv.start()),
            pg.env_choice(pg.dpa.initial),
            "{f}"
        );
        played += 1;
    }
    eprintln!("parity counter-strategies played: {played}");
    assert!(played >= 20, "{played}");
}

/// The parity strategy's memory table: looking up the robot's slot and
/// following the DPA on any letter (the DPA is complete) allocates nothing.
#[test]
fn the_memory_table_allocates_nothing() {
    let m = guess_model();
    let pg = parity(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let letters: Vec<(usize, u64)> = (0..20_000)
        .map(|_| {
            (
                rng.random_range(0..m.num_envs()),
                rng.random::<u64>() & 0b11,
            )
        })
        .collect();
    let mut d = pg.dpa.initial;
    let mut wins = 0usize;
    let info = allocation_counter::measure(|| {
        for (i, &(e, raw)) in letters.iter().enumerate() {
            if let Some(s) = pg.robot_slot(d, e) {
                wins += 1;
                d = pg.next(d, e, s);
            }
            if i % 3 == 0 {
                // A letter the session read, whatever it is.
                d = pg.dpa.step(d, raw).0;
            }
        }
    });
    assert_eq!(info.count_total, 0, "allocations: {info:?}");
    assert!(wins > 10_000, "{wins}");
    // The planner's tick with the parity strategy attached, σ_c from it 9
    // times in 10 and random otherwise.
    let mut m = guess_model();
    let (g, _) = guarantee(&mut m, &|| None, &SolveOptions::default());
    assert_eq!(g.strategy, "parity");
    let mut st = PlannerState::new(&m);
    let mut guaranteed = 0usize;
    let info = allocation_counter::measure(|| {
        for (i, &(e, raw)) in letters.iter().enumerate() {
            let u = m.env_valuation(e);
            let b = st.choose(&m, u);
            let c = if i % 10 == 0 {
                raw
            } else {
                m.behaviour_letter(b)
            };
            guaranteed += st.step(&m, u, c).guaranteed as usize;
        }
    });
    assert_eq!(info.count_total, 0, "allocations: {info:?}");
    assert!(guaranteed > 10_000, "{guaranteed}");
}

/// Closed loop (deliverable 3): on specifications only the parity game
/// decides realizable (`guess.hoa` and random nondeterministic NBAs whose
/// Büchi game and bounded synthesis give no verdict), the planner follows
/// the parity strategy with the DPA state as memory; against random lasso
/// σ_u words the run never dies, every tick is guaranteed, and the lasso of
/// letters it produces is accepted by the automaton itself.
#[test]
fn the_planner_following_the_parity_strategy_satisfies_the_specification() {
    let unc = ["u0", "u1"];
    let ctrl = ["c0", "c1"];
    let mut models = vec![guess_model()];
    for seed in 0..3000u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let f = spec(&mut rng, &unc, &ctrl);
        let aps: Vec<String> = unc.iter().chain(&ctrl).map(|s| s.to_string()).collect();
        if let Ok(m) = PlannerModel::new(nba_of(&f, &aps), &unc, &ctrl) {
            models.push(m);
        }
    }
    let (mut followed, mut plays) = (0, 0);
    for mut m in models {
        let (g, _) = guarantee(&mut m, &|| None, &SolveOptions::default());
        if !(g.verdict == Verdict::Realizable && matches!(g.method, Method::ParityGame { .. })) {
            continue;
        }
        assert_eq!(g.strategy, "parity");
        assert!(m.parity_strategy().is_some() && m.strategy().is_none());
        followed += 1;
        let mut rng = ChaCha8Rng::seed_from_u64(followed);
        let legal: Vec<usize> = (0..m.num_envs()).filter(|&e| m.env_legal(e)).collect();
        for _ in 0..30 {
            let word: Vec<usize> = (0..rng.random_range(1..=6))
                .map(|_| legal[rng.random_range(0..legal.len())])
                .collect();
            let c0 = rng.random_range(0..word.len());
            let mut st = PlannerState::new(&m);
            let mut seen: HashMap<(PlannerState, usize), usize> = HashMap::new();
            let mut letters = Vec::new();
            let mut pos = 0;
            let t0 = loop {
                if let Some(&t0) = seen.get(&(st.clone(), pos)) {
                    break t0;
                }
                seen.insert((st.clone(), pos), letters.len());
                assert!(letters.len() < 100_000, "no cycle");
                let u = m.env_valuation(word[pos]);
                let b = st.choose(&m, u);
                let c = m.behaviour_letter(b);
                let out = st.step(&m, u, c);
                assert_ne!(out.status, Status::Violation, "the run died");
                assert!(out.guaranteed, "tick {} outside guarantees", letters.len());
                letters.push(u | c);
                pos = if pos + 1 < word.len() { pos + 1 } else { c0 };
            };
            assert!(
                m.automaton().accepts_lasso(&letters[..t0], &letters[t0..]),
                "the play's lasso is rejected"
            );
            plays += 1;
        }
    }
    eprintln!("parity strategy followed on {followed} specifications, {plays} closed-loop plays");
    assert!(followed >= 5, "{followed}");
}
