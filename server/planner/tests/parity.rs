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
/// Seed `seed`'s random spec over the first 1-3 of `unc` and of `ctrl`: the formula, how
/// many of each it uses, and its atomic propositions (uncontrollables first).
fn draw(seed: u64, unc: &[&str], ctrl: &[&str]) -> (Formula, usize, usize, Vec<String>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nu = rng.random_range(1..=3);
    let nc = rng.random_range(1..=3);
    let f = spec(&mut rng, &unc[..nu], &ctrl[..nc]);
    let aps = unc[..nu]
        .iter()
        .chain(&ctrl[..nc])
        .map(|s| s.to_string())
        .collect();
    (f, nu, nc, aps)
}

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
        let (f, nu, nc, aps) = draw(seed, &unc, &ctrl);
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

// ---------------------------------------------------------------------------
// The progressive slots (game::parity_strategy): every play within them wins,
// the planner prefers Algorithm 1 among them, and the counter-strategy end to end.
// ---------------------------------------------------------------------------

use rtlplan_planner::PlannedBehaviour;
use rtlplan_planner::game::parity_strategy::{ParityProgress, ParityStrategy, ProgressOptions};

/// One-player graph edges: (from, to, priority).
type Edges = Vec<(usize, usize, u32)>;

fn slot_behaviour(s: usize) -> PlannedBehaviour {
    if s == 0 {
        PlannedBehaviour::Idle
    } else {
        PlannedBehaviour::Run(s - 1)
    }
}

/// Independent of the planner: does the one-player graph `edges` (from, to,
/// priority) have a cycle whose least priority is odd? For each odd `p`, an
/// edge of priority `p` inside a strongly connected component of the edges
/// of priority `≥ p` closes such a cycle (and every such cycle has one).
/// Kosaraju, iterative.
fn has_odd_cycle(n: usize, edges: &[(usize, usize, u32)]) -> bool {
    let mut odd: Vec<u32> = edges.iter().map(|e| e.2).filter(|p| p % 2 == 1).collect();
    odd.sort_unstable();
    odd.dedup();
    for &p in &odd {
        let sub: Vec<(usize, usize)> = edges
            .iter()
            .filter(|e| e.2 >= p)
            .map(|e| (e.0, e.1))
            .collect();
        let comp = scc(n, &sub);
        if edges.iter().any(|&(u, v, q)| q == p && comp[u] == comp[v]) {
            return true;
        }
    }
    false
}

fn scc(n: usize, edges: &[(usize, usize)]) -> Vec<usize> {
    let mut fwd = vec![Vec::new(); n];
    let mut bwd = vec![Vec::new(); n];
    for &(u, v) in edges {
        fwd[u].push(v);
        bwd[v].push(u);
    }
    // First pass: finishing order.
    let mut order = Vec::with_capacity(n);
    let mut seen = vec![false; n];
    for r in 0..n {
        if seen[r] {
            continue;
        }
        seen[r] = true;
        let mut stack = vec![(r, 0usize)];
        while let Some(&mut (v, ref mut i)) = stack.last_mut() {
            if *i < fwd[v].len() {
                let w = fwd[v][*i];
                *i += 1;
                if !seen[w] {
                    seen[w] = true;
                    stack.push((w, 0));
                }
            } else {
                order.push(v);
                stack.pop();
            }
        }
    }
    // Second pass on the reversed graph, in reverse finishing order.
    let mut comp = vec![usize::MAX; n];
    let mut c = 0;
    for &r in order.iter().rev() {
        if comp[r] != usize::MAX {
            continue;
        }
        comp[r] = c;
        let mut stack = vec![r];
        while let Some(v) = stack.pop() {
            for &w in &bwd[v] {
                if comp[w] == usize::MAX {
                    comp[w] = c;
                    stack.push(w);
                }
            }
        }
        c += 1;
    }
    comp
}

/// Independent of the planner and of `Automaton::accepts_lasso`: does the
/// NBA accept `prefix · cycle^ω`? Product of the automaton with the lasso's
/// positions; accepted iff a reachable node (accepting state, cycle position)
/// lies on a cycle of the product.
fn nba_accepts(aut: &Automaton, prefix: &[u64], cycle: &[u64]) -> bool {
    let (lp, len) = (prefix.len(), prefix.len() + cycle.len());
    let letter = |i: usize| if i < lp { prefix[i] } else { cycle[i - lp] };
    let next = |i: usize| if i + 1 < len { i + 1 } else { lp };
    let n = aut.states.len();
    let node = |q: usize, i: usize| q * len + i;
    let succ = |v: usize| -> Vec<usize> {
        let (q, i) = (v / len, v % len);
        aut.states[q]
            .edges
            .iter()
            .filter(|e| e.label.eval(letter(i)))
            .map(|e| node(e.dst as usize, next(i)))
            .collect()
    };
    let mut reach = vec![false; n * len];
    let mut stack = vec![node(aut.initial as usize, 0)];
    reach[stack[0]] = true;
    let mut edges = Vec::new();
    while let Some(v) = stack.pop() {
        for w in succ(v) {
            edges.push((v, w));
            if !reach[w] {
                reach[w] = true;
                stack.push(w);
            }
        }
    }
    let comp = scc(n * len, &edges);
    edges
        .iter()
        .any(|&(u, w)| comp[u] == comp[w] && aut.states[u / len].accepting && u % len >= lp)
}

/// The one-player graph of `allowed` over the game's winning DPA states, with
/// transitions computed from the DPA itself (not the game's tables):
/// (from, to, priority) for every legal σ_u and allowed slot.
fn allowed_graph(
    m: &PlannerModel,
    pg: &ParityGame,
    allowed: &dyn Fn(u32, usize, usize) -> bool,
) -> Vec<(usize, usize, u32)> {
    let slots = m.controllables().len() + 1;
    let mut edges = Vec::new();
    for d in 0..pg.dpa.num_states() {
        if !pg.win_state[d] {
            continue;
        }
        for e in (0..m.num_envs()).filter(|&e| m.env_legal(e)) {
            for s in (0..slots).filter(|&s| allowed(d as u32, e, s)) {
                let letter = m.env_valuation(e) | m.behaviour_letter(slot_behaviour(s));
                let (t, p) = pg.dpa.step(d as u32, letter);
                edges.push((d, t as usize, p));
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// The one-player graph of the credit strategy: nodes (DPA state, credit)
/// reachable from every winning state with a full credit, edges for every
/// legal σ_u and every slot `pick_with_credit` could return (progressive or
/// affordable), the DPA stepped on the letter and the credit paid
/// (`pay = false`: never paid, the control). `None` past 100 000 nodes.
fn credit_product(m: &PlannerModel, ps: &ParityStrategy, pay: bool) -> Option<(usize, Edges)> {
    let pg = ps.game();
    let slots = m.controllables().len() + 1;
    let mut full = vec![0; ps.credit_len()];
    ps.full_credit(&mut full);
    let mut index: HashMap<(u32, Vec<u32>), usize> = HashMap::new();
    let mut stack = Vec::new();
    for d in (0..pg.dpa.num_states() as u32).filter(|&d| pg.win_state[d as usize]) {
        index.insert((d, full.clone()), index.len());
        stack.push((d, full.clone()));
    }
    let mut edges = Vec::new();
    while let Some((d, c)) = stack.pop() {
        let from = index[&(d, c.clone())];
        for e in (0..m.num_envs()).filter(|&e| m.env_legal(e)) {
            for s in 0..slots {
                if ps.mask(d, e) >> s & 1 == 0 && !ps.affordable(d, e, s as u16, &c) {
                    continue;
                }
                let letter = m.env_valuation(e) | m.behaviour_letter(slot_behaviour(s));
                let (t, p) = pg.dpa.step(d, letter);
                assert!(
                    pg.win_state[t as usize],
                    "an allowed slot leaves the region"
                );
                let mut c2 = c.clone();
                if pay {
                    ps.spend(p, t, &mut c2);
                }
                let key = (t, c2);
                let to = match index.get(&key) {
                    Some(&i) => i,
                    None => {
                        if index.len() >= 100_000 {
                            return None;
                        }
                        let i = index.len();
                        index.insert(key.clone(), i);
                        stack.push(key);
                        i
                    }
                };
                edges.push((from, to, p));
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    Some((index.len(), edges))
}

/// Deliverable (a): on thousands of random specifications forced to the parity
/// method (their NBAs solved by `ParityGame::solve` directly), every strategy
/// the progressive masks allow wins: the one-player graph of all masked moves
/// from the robot's winning region stays in it and has no cycle with an odd
/// least priority. Also: the masks are non-empty exactly on Zielonka's
/// winning (DPA state, σ_u) pairs; the measure lifted from zero is finite
/// exactly on Zielonka's region (two solvers, one verdict); Zielonka's own
/// slots pass; and the check is not vacuous: "any slot that stays winning"
/// has an odd cycle on a good share of the specifications.
#[test]
fn every_play_within_the_progressive_slots_wins() {
    let unc = ["u0", "u1", "u2"];
    let ctrl = ["c0", "c1", "c2"];
    let (mut specs, mut with_region, mut stay_loses, mut wider) = (0, 0, 0, 0);
    let (mut allowed_total, mut zielonka_total) = (0usize, 0usize);
    let (mut credit_checked, mut credit_skipped, mut unpaid_loses) = (0, 0, 0);
    for seed in 0..3000u64 {
        let (f, nu, nc, aps) = draw(seed, &unc, &ctrl);
        let Ok(m) = PlannerModel::new(nba_of(&f, &aps), &unc[..nu], &ctrl[..nc]) else {
            continue;
        };
        let Ok(pg) = ParityGame::solve(
            &m,
            DpaLimits {
                max_states: 2000,
                ..DpaLimits::default()
            },
            &Budget::unlimited(),
            &|| false,
        ) else {
            continue;
        };
        specs += 1;
        let n = pg.dpa.num_states();
        let envs = m.num_envs();
        let slots = m.controllables().len() + 1;
        // Two solvers: the measure from zero against Zielonka.
        let alone = ParityStrategy::with_options(
            pg.clone(),
            &ProgressOptions {
                seed_with_region: false,
                ..ProgressOptions::default()
            },
            &|| false,
        );
        assert_eq!(
            alone.measure_finite(),
            Some(&pg.win_state[..]),
            "{f}: the measure's region differs from Zielonka's"
        );
        let ps = ParityStrategy::new(pg.clone(), &|| false);
        assert!(
            matches!(ps.progress(), ParityProgress::Measure { .. }),
            "{f}: {:?}",
            ps.progress()
        );
        for d in 0..n as u32 {
            for e in 0..envs {
                let mask = ps.mask(d, e);
                assert_eq!(mask, alone.mask(d, e), "{f}: seeding changed the masks");
                assert_eq!(
                    mask != 0,
                    pg.win_pair[d as usize * envs + e],
                    "{f}: mask at ({d}, {e}) against Zielonka's region"
                );
                assert!(mask >> slots == 0, "{f}: a mask names no slot");
                if pg.win_state[d as usize] && m.env_legal(e) {
                    allowed_total += mask.count_ones() as usize;
                    zielonka_total += 1;
                    wider += (mask.count_ones() > 1) as usize;
                }
            }
        }
        if !pg.win_state.iter().any(|&w| w) {
            continue;
        }
        with_region += 1;
        let masked = allowed_graph(&m, &pg, &|d, e, s| ps.mask(d, e) >> s & 1 == 1);
        for &(u, v, _) in &masked {
            assert!(
                pg.win_state[v],
                "{f}: a progressive slot leaves the region ({u} -> {v})"
            );
        }
        assert!(
            !has_odd_cycle(n, &masked),
            "{f}: the masks allow a play the environment wins"
        );
        let zielonka = allowed_graph(&m, &pg, &|d, e, s| pg.robot_slot(d, e) == Some(s as u16));
        assert!(!has_odd_cycle(n, &zielonka), "{f}: Zielonka's slots lose");
        let stay = allowed_graph(&m, &pg, &|d, e, s| {
            let letter = m.env_valuation(e) | m.behaviour_letter(slot_behaviour(s));
            pg.win_state[pg.dpa.step(d, letter).0 as usize]
        });
        stay_loses += has_odd_cycle(n, &stay) as usize;
        // The credit strategy: the product of DPA states with the run's
        // credit, every affordable or progressive slot (whatever Algorithm 1
        // prefers), from every winning state with a full credit.
        match credit_product(&m, &ps, true) {
            Some((nodes, edges)) => {
                credit_checked += 1;
                assert!(
                    !has_odd_cycle(nodes, &edges),
                    "{f}: the credit allows a play the environment wins"
                );
                // Not vacuous: a credit that is never paid allows losing plays.
                if let Some((nodes, edges)) = credit_product(&m, &ps, false) {
                    unpaid_loses += has_odd_cycle(nodes, &edges) as usize;
                }
            }
            None => credit_skipped += 1,
        }
    }
    eprintln!(
        "progressive slots: {specs} specs forced to the parity game, {with_region} with a winning region; \
         every masked play wins; {allowed_total} progressive slots over {zielonka_total} winning (state, legal σ_u) \
         positions ({wider} with more than Zielonka's one); 'stay winning' alone loses on {stay_loses}; \
         credit products: {credit_checked} checked, every play wins, {credit_skipped} over 100 000 nodes skipped, \
         an unpaid credit loses on {unpaid_loses}"
    );
    assert!(
        credit_checked > 900 && unpaid_loses > 20,
        "{credit_checked} checked, {unpaid_loses}"
    );
    assert!(
        specs > 2500 && with_region > 1000,
        "{specs} specs, {with_region} with a region"
    );
    assert!(
        stay_loses > 20,
        "the check must be able to fail: {stay_loses}"
    );
    assert!(wider > 1000, "{wider}");
}

/// A model of `f` (NBA, no determinization) with the parity strategy
/// attached directly: the parity method forced, whatever the ladder would
/// have decided first. `None` when the robot does not win.
fn forced_parity_model(f: &Formula, unc: &[&str], ctrl: &[&str]) -> Option<PlannerModel> {
    let aps: Vec<String> = unc.iter().chain(ctrl).map(|s| s.to_string()).collect();
    let mut m = PlannerModel::new(nba_of(f, &aps), unc, ctrl).ok()?;
    let pg = ParityGame::solve(
        &m,
        DpaLimits {
            max_states: 2000,
            ..DpaLimits::default()
        },
        &Budget::unlimited(),
        &|| false,
    )
    .ok()?;
    if !pg.realizable() {
        return None;
    }
    m.set_parity_strategy(Some(ParityStrategy::new(pg, &|| false)));
    Some(m)
}

/// Deliverable (b): realizable specifications with the parity strategy
/// attached (forced), random lasso σ_u words in the Mealy loop: the run never
/// dies and is guaranteed on every tick, every lasso it closes is accepted by
/// the NBA (`nba_accepts`, independent of the library's acceptance), and the
/// planner's behaviour is Algorithm 1's (a shadow planner without the parity
/// strategy, fed the same letters) on most ticks, against Zielonka's slot
/// alone on far fewer (both counted, printed).
#[test]
fn the_planner_prefers_algorithm1_within_the_progressive_slots() {
    let unc = ["u0", "u1"];
    let ctrl = ["c0", "c1"];
    let (mut models, mut plays, mut ticks) = (0usize, 0usize, 0usize);
    let (mut same_alg1, mut zielonka_alg1, mut alg1_deadlocks) = (0usize, 0usize, 0usize);
    let mut mask_alg1 = 0usize;
    for seed in 0..2000u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let f = spec(&mut rng, &unc, &ctrl);
        let Some(m) = forced_parity_model(&f, &unc, &ctrl) else {
            continue;
        };
        models += 1;
        let mut plain = m.clone();
        plain.set_parity_strategy(None);
        let ps = m.parity_strategy().unwrap();
        let dpa = &ps.game().dpa;
        let legal: Vec<usize> = (0..m.num_envs()).filter(|&e| m.env_legal(e)).collect();
        for _ in 0..10 {
            let word: Vec<usize> = (0..rng.random_range(1..=6))
                .map(|_| legal[rng.random_range(0..legal.len())])
                .collect();
            let c0 = rng.random_range(0..word.len());
            let mut st = PlannerState::new(&m);
            let mut shadow = PlannerState::new(&plain);
            let (mut d, mut running) = (dpa.initial, 0u16);
            let mut seen: HashMap<(PlannerState, usize), usize> = HashMap::new();
            let mut letters = Vec::new();
            let mut pos = 0;
            let t0 = loop {
                if let Some(&t0) = seen.get(&(st.clone(), pos)) {
                    break t0;
                }
                seen.insert((st.clone(), pos), letters.len());
                assert!(letters.len() < 100_000, "{f}: no cycle");
                let e = word[pos];
                let u = m.env_valuation(e);
                let b = st.choose(&m, u);
                let alg1 = shadow.choose(&plain, u);
                let z = ps
                    .game()
                    .robot_slot(d, e)
                    .map(|s| slot_behaviour(s as usize));
                let a1 = match alg1 {
                    PlannedBehaviour::Run(i) => i as u16 + 1,
                    _ => 0,
                };
                let masked = ps
                    .pick(d, e, a1, running)
                    .map(|s| slot_behaviour(s as usize));
                same_alg1 += (b == alg1) as usize;
                mask_alg1 += (masked == Some(alg1)) as usize;
                zielonka_alg1 += (z == Some(alg1)) as usize;
                let c = m.behaviour_letter(b);
                let out = st.step(&m, u, c);
                let sh = shadow.step(&plain, u, c);
                alg1_deadlocks += (sh.status == Status::Deadlock) as usize;
                assert_ne!(out.status, Status::Violation, "{f}: the run died");
                assert!(
                    out.guaranteed,
                    "{f}: tick {} outside guarantees",
                    letters.len()
                );
                d = dpa.step(d, u | c).0;
                running = m.exact_slot_of(c).expect("one behaviour at a time");
                letters.push(u | c);
                ticks += 1;
                pos = if pos + 1 < word.len() { pos + 1 } else { c0 };
            };
            assert!(
                nba_accepts(m.automaton(), &letters[..t0], &letters[t0..]),
                "{f}: the play's lasso is rejected"
            );
            plays += 1;
        }
    }
    let pct = |x: usize| 100.0 * x as f64 / ticks.max(1) as f64;
    eprintln!(
        "parity closed loop: {models} forced realizable specs, {plays} lassos accepted, {ticks} ticks; \
         behaviour (credit) = Algorithm 1's on {same_alg1} ({:.1} %), progressive slots alone would on {mask_alg1} ({:.1} %), \
         Zielonka's slot = Algorithm 1's on {zielonka_alg1} ({:.1} %); Algorithm 1 alone deadlocked on {alg1_deadlocks} ticks",
        pct(same_alg1),
        pct(mask_alg1),
        pct(zielonka_alg1)
    );
    assert!(
        models >= 200 && plays >= 2000,
        "{models} models, {plays} plays"
    );
    // Per tick: Algorithm 1's slot progressive ⟹ affordable (credit ≥ ρ).
    assert!(same_alg1 >= mask_alg1, "{same_alg1} < {mask_alg1}");
    assert!(pct(same_alg1) > 80.0, "{:.1} %", pct(same_alg1));
}

/// Deliverable 2, end to end: unrealizable nondeterministic specifications
/// decided by the parity method (bounded synthesis cut to nothing in the
/// ladder, `guarantee` with `max_k = 0`): (i) the live adversary's table,
/// reading only the letters, played against the planner the ladder attached
/// in the Mealy loop, and (ii) the report's σ_u timeline replayed open loop
/// against a fresh planner (what `--counter-timeline` exports), each give a
/// run the NBA rejects (`nba_accepts`, independent of the library).
#[test]
fn the_parity_counter_strategy_violates_the_spec_end_to_end() {
    let unc = ["u0", "u1"];
    let ctrl = ["c0", "c1"];
    let tiny = SolveOptions {
        max_k: 0,
        max_nodes: 1,
        ..SolveOptions::default()
    };
    let (mut live, mut replayed, mut died) = (0, 0, 0);
    for seed in 0..2000u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let f = spec(&mut rng, &unc, &ctrl);
        let aps: Vec<String> = unc.iter().chain(&ctrl).map(|s| s.to_string()).collect();
        let Ok(mut m) = PlannerModel::new(nba_of(&f, &aps), &unc, &ctrl) else {
            continue;
        };
        let (g, _) = guarantee(&mut m, &|| None, &tiny);
        if !(g.verdict == Verdict::Unrealizable && matches!(g.method, Method::ParityGame { .. })) {
            continue;
        }
        // (i) The live adversary against the planner.
        let adv = g.adversary.as_ref().expect("an adversary");
        let mut st = PlannerState::new(&m);
        let mut p = adv.start();
        let mut seen: HashMap<(PlannerState, u32), usize> = HashMap::new();
        let mut letters = Vec::new();
        let verdict = loop {
            if let Some(&t0) = seen.get(&(st.clone(), p)) {
                break nba_accepts(m.automaton(), &letters[..t0], &letters[t0..]);
            }
            seen.insert((st.clone(), p), letters.len());
            assert!(letters.len() < 100_000, "{f}: no cycle");
            let e = adv
                .choice(p)
                .unwrap_or_else(|| panic!("{f}: the adversary lost track"));
            let u = m.env_valuation(e);
            let b = st.choose(&m, u);
            let c = m.behaviour_letter(b);
            let out = st.step(&m, u, c);
            letters.push(u | c);
            if out.status == Status::Violation {
                died += 1;
                // No run on this prefix: no continuation is accepted.
                break nba_accepts(m.automaton(), &letters, &[u | c]);
            }
            let s = match b {
                PlannedBehaviour::Run(i) => i as u16 + 1,
                _ => 0,
            };
            p = adv
                .next(p, e, s)
                .unwrap_or_else(|| panic!("{f}: no successor"));
        };
        assert!(!verdict, "{f}: the live adversary's play is accepted");
        live += 1;
        // (ii) The timeline, open loop, against a fresh planner.
        let play = g.counter_strategy.as_ref().expect("a counter play");
        let word = play.env_valuations(&m);
        let c0 = play.word_cycle_start();
        let mut st = PlannerState::new(&m);
        let mut seen: HashMap<(PlannerState, usize), usize> = HashMap::new();
        let (mut letters, mut pos) = (Vec::new(), 0);
        let accepted = loop {
            if let Some(&t0) = seen.get(&(st.clone(), pos)) {
                break nba_accepts(m.automaton(), &letters[..t0], &letters[t0..]);
            }
            seen.insert((st.clone(), pos), letters.len());
            assert!(letters.len() < 100_000, "{f}: no cycle");
            let u = word[pos];
            let c = m.behaviour_letter(st.choose(&m, u));
            let out = st.step(&m, u, c);
            letters.push(u | c);
            if out.status == Status::Violation {
                break nba_accepts(m.automaton(), &letters, &[u | c]);
            }
            pos = if pos + 1 < word.len() { pos + 1 } else { c0 };
        };
        assert!(!accepted, "{f}: the replayed timeline's run is accepted");
        replayed += 1;
    }
    eprintln!(
        "parity counter-strategy end to end: {live} live-adversary plays rejected ({died} runs died), {replayed} timeline replays rejected"
    );
    assert!(
        live >= 20 && replayed == live,
        "{live} live, {replayed} replayed"
    );
}
