//! Realizability (issue 12): fixed cases with their verdicts, a differential
//! test against independent methods, certificate checks of both players'
//! strategies by product emptiness, and the closed loop of the guided planner.
//!
//! Oracles, independent of the Büchi-game solver under test:
//! - bounded synthesis (counting games) on *nondeterministic* automata of φ
//!   (environment side) and of ¬φ (robot side), translated without the
//!   deterministic constructions;
//! - the guided planner itself (strategy attached, choose-then-step) in product
//!   with an NBA of ¬φ: no reachable accepting cycle, i.e. every play the
//!   environment can produce satisfies φ;
//! - the environment's strategy against every robot move in product with an
//!   NBA of φ: no reachable accepting cycle, i.e. every play violates φ.

mod common;

use std::collections::HashMap;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::translate::tgba::scc_ids;
use rtlplan_automaton::{Automaton, StateId, TranslateOptions, Valuation, translate};
use rtlplan_logic::{Formula, lasso::holds, parse, random::rtl_spec};
use rtlplan_planner::game::adversary::EnvAdversary;
use rtlplan_planner::game::counting::{self, Outcome, SafetyPlayer};
use rtlplan_planner::game::{EnvStrategy, arena::Arena, negation_arena};
use rtlplan_planner::{
    PlannedBehaviour, PlannerModel, PlannerState, SolveOptions, Status, StrategyTable, Verdict,
    counter_play, solve, strategy_pairs,
};

fn tr(f: &Formula, aps: &[String], det: bool) -> Automaton {
    translate(
        f,
        &TranslateOptions {
            aps: Some(aps.to_vec()),
            determinize: det,
            ..TranslateOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{f}: {e}"))
}

fn model_of(f: &Formula, unc: &[&str], ctrl: &[&str]) -> PlannerModel {
    let aps: Vec<String> = unc.iter().chain(ctrl).map(|s| s.to_string()).collect();
    PlannerModel::new(tr(f, &aps, true), unc, ctrl).unwrap()
}

fn guided(
    mut m: PlannerModel,
    neg: Option<&Automaton>,
) -> (PlannerModel, rtlplan_planner::Synthesis) {
    let syn = solve(&m, neg, &SolveOptions::default());
    let table = StrategyTable::new(&m, &syn);
    m.set_strategy(Some(table));
    (m, syn)
}

/// Does `succ` (explicit graph, every node reachable from 0) have a cycle
/// through an `acc` node? (SCCs by the translator's Tarjan.)
fn accepting_cycle(succ: &[Vec<usize>], acc: &[bool]) -> bool {
    let g: Vec<Vec<(usize, u64)>> = succ
        .iter()
        .map(|s| s.iter().map(|&d| (d, 0)).collect())
        .collect();
    let comp = scc_ids(&g);
    (0..succ.len()).any(|v| acc[v] && succ[v].iter().any(|&w| comp[w] == comp[v]))
}

/// Letter of (σ_u index, behaviour) over `aut`'s APs, by name.
fn letter_on(m: &PlannerModel, aut: &Automaton, e: usize, b: PlannedBehaviour) -> Valuation {
    let own = m.env_valuation(e) | m.behaviour_letter(b);
    let mut v = 0;
    for (i, name) in m.automaton().aps.iter().enumerate() {
        if own >> i & 1 == 1 {
            v |= 1 << aut.ap_index(name).unwrap();
        }
    }
    v
}

/// Every play of the guided planner (choose, then step) against every σ_u
/// sequence the environment can produce (exclusive groups respected): does some play satisfy ¬φ (an accepting cycle of `neg`)? Also
/// fails if the planner ever holds, deadlocks or leaves its guarantees.
fn planner_certificate(m: &PlannerModel, neg: &Automaton) -> Result<(), String> {
    type Node = (PlannerState, StateId);
    let mut index: HashMap<Node, usize> = HashMap::new();
    let mut nodes: Vec<Node> = Vec::new();
    let mut succ: Vec<Vec<usize>> = Vec::new();
    let start = (PlannerState::new(m), neg.initial);
    index.insert(start.clone(), 0);
    nodes.push(start);
    let mut i = 0;
    while i < nodes.len() {
        if nodes.len() > 300_000 {
            return Err("product too large".into());
        }
        let (st, p) = nodes[i].clone();
        let mut out = Vec::new();
        for e in (0..m.num_envs()).filter(|&e| m.env_legal(e)) {
            let v = m.env_valuation(e);
            let b = st.choose(m, v);
            if b == PlannedBehaviour::Hold {
                return Err(format!(
                    "planner holds at state {} under σ_u {e}",
                    st.state()
                ));
            }
            let mut next = st.clone();
            let o = next.step(m, v, m.behaviour_letter(b));
            if matches!(o.status, Status::Violation | Status::Deadlock) || !o.guaranteed {
                return Err(format!(
                    "status {:?} guaranteed {} at {}",
                    o.status,
                    o.guaranteed,
                    st.state()
                ));
            }
            for d in neg.successors(p, letter_on(m, neg, e, b)) {
                let node = (next.clone(), d);
                let j = *index.entry(node.clone()).or_insert_with(|| {
                    nodes.push(node);
                    nodes.len() - 1
                });
                out.push(j);
            }
        }
        succ.push(out);
        i += 1;
    }
    let acc: Vec<bool> = nodes
        .iter()
        .map(|(_, p)| neg.states[*p as usize].accepting)
        .collect();
    if accepting_cycle(&succ, &acc) {
        return Err("a play of the guided planner satisfies the negation".into());
    }
    Ok(())
}

/// The environment's memoryless strategy (on the deterministic automaton's
/// state) against every robot move: does some play satisfy φ (an accepting
/// cycle of `pos`, an NBA of φ)?
fn env_certificate(m: &PlannerModel, choice: &[u32], pos: &Automaton) -> Result<(), String> {
    let aut = m.automaton();
    env_product(
        m,
        pos,
        aut.initial,
        |q| match choice[q as usize] {
            u32::MAX => Err(format!("no environment move at state {q}")),
            c => Ok(c as usize),
        },
        |q, e, b| {
            let own = m.env_valuation(e) | m.behaviour_letter(b);
            let qs: Vec<StateId> = aut.successors(q, own).collect();
            match qs[..] {
                [] => Ok(None),
                [d] => Ok(Some(d)),
                _ => Err("nondeterministic on a legal letter".into()),
            }
        },
    )
}

/// The live adversary's table (position from the observed letters, σ_u per position)
/// against every robot move, in product with `pos` (an NBA of φ): does some play satisfy φ?
fn adversary_certificate(
    m: &PlannerModel,
    adv: &EnvAdversary,
    pos: &Automaton,
) -> Result<(), String> {
    env_product(
        m,
        pos,
        adv.start(),
        |a| {
            adv.choice(a)
                .ok_or_else(|| format!("no σ_u at adversary position {a}"))
        },
        |a, e, b| {
            let s = match b {
                PlannedBehaviour::Run(i) => i as u16 + 1,
                _ => 0,
            };
            Ok(adv.next(a, e, s))
        },
    )
}

/// An environment strategy — `choice` at its position, the position tracked by `next` from
/// each (σ_u index, robot move); `None` once the specification's run died, after which it
/// plays σ_u 0 — against every robot move (idle or one behaviour), in product with `pos`
/// (an NBA of φ): Err when some play satisfies φ (an accepting cycle).
fn env_product<P: Copy + Eq + std::hash::Hash>(
    m: &PlannerModel,
    pos: &Automaton,
    start: P,
    choice: impl Fn(P) -> Result<usize, String>,
    next: impl Fn(P, usize, PlannedBehaviour) -> Result<Option<P>, String>,
) -> Result<(), String> {
    let mut behaviours = vec![PlannedBehaviour::Idle];
    behaviours.extend((0..m.controllables().len()).map(PlannedBehaviour::Run));
    let mut index: HashMap<(Option<P>, StateId), usize> = HashMap::new();
    let mut nodes = vec![(Some(start), pos.initial)];
    index.insert(nodes[0], 0);
    let mut succ: Vec<Vec<usize>> = Vec::new();
    let mut i = 0;
    while i < nodes.len() {
        let (a, p) = nodes[i];
        let e = match a {
            Some(a) => choice(a)?,
            None => 0,
        };
        let mut out = Vec::new();
        for &b in &behaviours {
            let a2 = match a {
                Some(a) => next(a, e, b)?,
                None => None,
            };
            for d in pos.successors(p, letter_on(m, pos, e, b)) {
                let j = *index.entry((a2, d)).or_insert_with(|| {
                    nodes.push((a2, d));
                    nodes.len() - 1
                });
                out.push(j);
            }
        }
        succ.push(out);
        i += 1;
    }
    let acc: Vec<bool> = nodes
        .iter()
        .map(|&(_, p)| pos.states[p as usize].accepting)
        .collect();
    if accepting_cycle(&succ, &acc) {
        return Err("a play against the environment's strategy satisfies φ".into());
    }
    Ok(())
}

/// Bounded synthesis on both sides, k up to `max_k`: Some(verdict) or None (undecided).
fn bounded_verdict(
    m: &PlannerModel,
    pos: &Automaton,
    neg: &Automaton,
    max_k: u8,
) -> Option<Verdict> {
    let pos_model = PlannerModel::new(
        pos.clone(),
        &names(m.uncontrollables()),
        &names(m.controllables()),
    );
    let pa = match &pos_model {
        Ok(pm) => Arena::of_model(pm),
        Err(_) => negation_arena(m, pos),
    };
    let na = negation_arena(m, neg);
    let never = || false;
    for k in 0..=max_k {
        if let Outcome::SafetyWins(_) = counting::solve(&pa, SafetyPlayer::Env, k, 200_000, &never)
        {
            return Some(Verdict::Unrealizable);
        }
        if let Outcome::SafetyWins(_) =
            counting::solve(&na, SafetyPlayer::Robot, k, 200_000, &never)
        {
            return Some(Verdict::Realizable);
        }
    }
    None
}

/// The guided planner (choose, then step) against a random eventually periodic
/// σ_u sequence; never holds; returns the closed lasso word over `aps` order
/// (the model's automaton APs, which the tests build as unc ++ ctrl).
fn random_closed_loop(m: &PlannerModel, rng: &mut ChaCha8Rng) -> (Vec<Valuation>, Vec<Valuation>) {
    let envs = m.num_envs();
    let prefix: Vec<usize> = (0..rng.random_range(0..12))
        .map(|_| rng.random_range(0..envs))
        .collect();
    let period: Vec<usize> = (0..rng.random_range(1..5))
        .map(|_| rng.random_range(0..envs))
        .collect();
    closed_loop(m, &prefix, &period, |t, b, _| {
        assert_ne!(
            b,
            PlannedBehaviour::Hold,
            "the guided planner held at tick {t}"
        );
    })
}

/// The guided planner (choose, then step) against the σ_u indices `prefix`
/// then `period` forever, until (planner state, period position) repeats;
/// `each(tick, chosen behaviour, step output)` sees every tick. Returns the
/// closed lasso word (automaton AP bits).
fn closed_loop(
    m: &PlannerModel,
    prefix: &[usize],
    period: &[usize],
    mut each: impl FnMut(usize, PlannedBehaviour, rtlplan_planner::StepOutput),
) -> (Vec<Valuation>, Vec<Valuation>) {
    let mut st = PlannerState::new(m);
    let mut word = Vec::new();
    let mut seen: HashMap<(PlannerState, usize), usize> = HashMap::new();
    for t in 0..100_000 {
        if t >= prefix.len() {
            let k = (t - prefix.len()) % period.len();
            if let Some(&t0) = seen.get(&(st.clone(), k)) {
                let cycle = word[t0..].to_vec();
                word.truncate(t0);
                return (word, cycle);
            }
            seen.insert((st.clone(), k), t);
        }
        let e = if t < prefix.len() {
            prefix[t]
        } else {
            period[(t - prefix.len()) % period.len()]
        };
        let v = m.env_valuation(e);
        let b = st.choose(m, v);
        let out = st.step(m, v, m.behaviour_letter(b));
        each(t, b, out);
        word.push(v | m.behaviour_letter(b));
    }
    panic!("no lasso within 100000 ticks");
}

fn names(v: &[String]) -> Vec<&str> {
    v.iter().map(|s| s.as_str()).collect()
}

fn spec_case(
    text: &str,
    unc: &[&str],
    ctrl: &[&str],
) -> (PlannerModel, rtlplan_planner::Synthesis, Automaton) {
    let f = parse(text).unwrap();
    let aps: Vec<String> = unc.iter().chain(ctrl).map(|s| s.to_string()).collect();
    let neg = tr(&Formula::not(f.clone()), &aps, false);
    let (m, syn) = guided(model_of(&f, unc, ctrl), Some(&neg));
    (m, syn, neg)
}

#[test]
fn fig3_is_realizable_and_the_guided_planner_never_fails() {
    // The hand-built Fig. 3 automaton and the translated formula agree.
    let mut m = PlannerModel::new(common::fig3(), &["h"], &["s", "p"]).unwrap();
    let syn = solve(&m, None, &SolveOptions::default());
    assert_eq!(syn.verdict, Verdict::Realizable);
    m.set_strategy(Some(StrategyTable::new(&m, &syn)));
    let (tm, tsyn, neg) = spec_case("G(h -> s) & G(!h -> F p)", &["h"], &["s", "p"]);
    assert_eq!(tsyn.verdict, Verdict::Realizable);
    planner_certificate(&tm, &neg).unwrap();
    let f = parse("G(h -> s) & G(!h -> F p)").unwrap();
    let neg_fig = tr(&Formula::not(f), &m.automaton().aps.clone(), false);
    planner_certificate(&m, &neg_fig).unwrap();
    // State 1 (`F p` owed) under h is lost (h forever blocks p: pressing and
    // stirring at once is not a move); the strategy never enters state 1, so
    // every other pair is winning, the initial state under either σ_u included.
    let (win, all) = syn.winning_pairs(|q| m.is_reachable(q));
    assert_eq!((win, all), (3, 4));
    let h = m.env_index(m.env_from_bools(&[true]));
    assert!(!syn.wins(1, h) && syn.wins(1, 1 - h) && syn.wins_state(0));
}

#[test]
fn paper_f2_and_f4_with_one_hot_are_unrealizable_with_a_violating_witness() {
    let f2 = rtlplan_logic::anchors::anchors()
        .into_iter()
        .find(|a| a.name == "F2")
        .unwrap();
    let f4 = rtlplan_logic::anchors::anchors()
        .into_iter()
        .find(|a| a.name == "F4")
        .unwrap();
    for (f, unc, ctrl) in [
        (
            f2.formula,
            vec!["eraser", "left", "right", "stain"],
            vec!["wl", "wr", "ws", "sp", "ep"],
        ),
        (
            f4.formula,
            vec!["wet", "leg", "hand", "back", "human"],
            vec!["wleg", "whand", "wback", "dp", "bp"],
        ),
    ] {
        let (m, syn, _) = spec_case(&f, &unc, &ctrl);
        assert_eq!(syn.verdict, Verdict::Unrealizable, "{f}");
        let play = counter_play(&m, &syn).expect("a counter-strategy");
        assert!(play.violating, "{f}: {}", play.story);
        // The independent lasso evaluator agrees that the played word violates φ.
        let phi = parse(&f).unwrap();
        let aps = m.automaton().aps.clone();
        let letters: Vec<Valuation> = play
            .ticks
            .iter()
            .map(|t| {
                let mut v = 0;
                for (i, a) in aps.iter().enumerate() {
                    if t.env.contains(a) || t.behaviour == *a {
                        v |= 1 << i;
                    }
                }
                v
            })
            .collect();
        let (prefix, cycle) = match play.cycle_start {
            Some(c) => (letters[..c].to_vec(), letters[c..].to_vec()),
            None => (letters.clone(), vec![0]),
        };
        assert!(!holds(&phi, &aps, &prefix, &cycle), "{f}: {}", play.story);
        if let Some(EnvStrategy::PerState(choice)) = &syn.env_strategy {
            let pos = tr(&phi, &aps, false);
            env_certificate(&m, choice, &pos).unwrap();
        }
        println!("{}: {}", &f[..20], play.story);
    }
}

#[test]
fn authors_automata_verdicts() {
    for (file, expect) in [
        ("two_DS.hoa", Verdict::Unrealizable),
        ("mannequin.hoa", Verdict::Unrealizable),
        ("cooking.hoa", Verdict::Unrealizable),
    ] {
        let Some(m) = common::authors_model(file) else {
            return;
        };
        let syn = solve(&m, None, &SolveOptions::default());
        let (win, all) = syn.winning_pairs(|q| m.is_reachable(q));
        println!(
            "{file}: {:?} by {:?}, det on legal letters {}, winning pairs {win}/{all}, {:?}",
            syn.verdict, syn.method, syn.deterministic_on_legal_letters, syn.elapsed
        );
        assert_eq!(syn.verdict, expect, "{file}");
        if let Some(play) = counter_play(&m, &syn) {
            assert!(play.violating, "{file}: {}", play.story);
            println!("  {}", play.story);
        }
        // One GUI selection at a time (the authors' implicit assumption: w & x & y has no
        // transition from the initial state): every uncontrollable in one exclusive group.
        let mut one = m.clone();
        one.set_exclusive_groups(&[m.uncontrollables().to_vec()]);
        let (g, syn) = rtlplan_planner::guarantee(&mut one, &|| None, &SolveOptions::default());
        println!(
            "{file} with one selection at a time: {:?} by {:?}, winning pairs {}/{}, strategy {}",
            g.verdict, g.method, g.winning_pairs, g.pairs, g.strategy
        );
        assert_eq!(
            g.verdict,
            Verdict::Realizable,
            "{file} with one selection at a time"
        );
        assert_eq!(
            g.winning_pairs, g.pairs,
            "{file}: wins from every reachable pair"
        );
        assert!(syn.env_strategy.is_none());
        // The guided planner against every σ_u sequence with one selection at a time: never
        // a hold, deadlock or violation, always guaranteed, and no cycle of the closed loop
        // avoids the accepting states (its committed run is accepting on every play).
        let (bad, nodes) = closed_loop_certificate(&one, true);
        assert_eq!(bad, Ok(()), "{file}");
        let mut plain = one.clone();
        plain.set_strategy(None);
        let (plain_bad, plain_nodes) = closed_loop_certificate(&plain, false);
        println!(
            "  guided planner: {nodes} closed-loop configurations, certified; Algorithm 1 alone: {plain_nodes} configurations, {:?}",
            plain_bad.err()
        );
    }
}

/// Every play of `m`'s planner (choose, then step) against every legal σ_u sequence, as a
/// graph of planner states: Err with the first problem (a hold, deadlock, violation, a step
/// outside guarantees, or a cycle whose committed states avoid acceptance), plus how many
/// configurations there are. Counts deadlocking steps for the Err message. `guaranteed`:
/// also require every step to be guaranteed (false: judge Algorithm 1 alone).
fn closed_loop_certificate(m: &PlannerModel, guaranteed: bool) -> (Result<(), String>, usize) {
    let mut index: HashMap<PlannerState, usize> = HashMap::new();
    let mut nodes = vec![PlannerState::new(m)];
    index.insert(nodes[0].clone(), 0);
    let mut succ: Vec<Vec<usize>> = Vec::new();
    let (mut deadlocks, mut problem) = (0usize, None);
    let mut i = 0;
    while i < nodes.len() && nodes.len() < 200_000 {
        let st = nodes[i].clone();
        let mut out = Vec::new();
        for e in (0..m.num_envs()).filter(|&e| m.env_legal(e)) {
            let v = m.env_valuation(e);
            let b = st.choose(m, v);
            let mut next = st.clone();
            let o = next.step(m, v, m.behaviour_letter(b));
            if o.status == Status::Deadlock || b == PlannedBehaviour::Hold {
                deadlocks += 1;
            }
            if problem.is_none()
                && (b == PlannedBehaviour::Hold
                    || matches!(o.status, Status::Deadlock | Status::Violation)
                    || (guaranteed && !o.guaranteed))
            {
                problem = Some(format!(
                    "{:?} guaranteed {} at state {}",
                    o.status,
                    o.guaranteed,
                    st.state()
                ));
            }
            let j = *index.entry(next.clone()).or_insert_with(|| {
                nodes.push(next);
                nodes.len() - 1
            });
            out.push(j);
        }
        succ.push(out);
        i += 1;
    }
    if let Some(p) = problem {
        return (
            Err(format!("{p}; {deadlocks} deadlocking steps")),
            nodes.len(),
        );
    }
    let acc = |v: usize| m.automaton().states[nodes[v].state() as usize].accepting;
    // Cycles among non-accepting configurations only.
    let sub: Vec<Vec<usize>> = (0..succ.len())
        .map(|v| {
            if acc(v) {
                Vec::new()
            } else {
                succ[v]
                    .iter()
                    .copied()
                    .filter(|&w| w < succ.len() && !acc(w))
                    .collect()
            }
        })
        .collect();
    if accepting_cycle(&sub, &vec![true; sub.len()]) {
        return (
            Err("a cycle avoids the accepting states".into()),
            nodes.len(),
        );
    }
    (Ok(()), nodes.len())
}

#[test]
fn differential_against_bounded_synthesis_and_certificates() {
    let unc = ["u0", "u1", "u2"];
    let ctrl = ["c0", "c1", "c2"];
    let aps: Vec<String> = unc.iter().chain(&ctrl).map(|s| s.to_string()).collect();
    let (mut agree, mut undecided, mut counts) = (0, 0, [0usize; 3]);
    for seed in 0..2000u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let nu = rng.random_range(1..=3);
        let nc = rng.random_range(2..=3);
        let size = rng.random_range(1..=4);
        let f = rtl_spec(&mut rng, &unc[..nu], &ctrl[..nc], size);
        let pos = tr(&f, &aps, false);
        let neg = tr(&Formula::not(f.clone()), &aps, false);
        let (m, syn) = guided(
            PlannerModel::new(tr(&f, &aps, true), &unc, &ctrl).unwrap(),
            Some(&neg),
        );
        counts[syn.verdict as usize] += 1;
        assert_ne!(syn.verdict, Verdict::Unknown, "seed {seed}: {f}");
        match bounded_verdict(&m, &pos, &neg, 4) {
            Some(v) => {
                assert_eq!(v, syn.verdict, "seed {seed}: {f}");
                agree += 1;
            }
            None => undecided += 1,
        }
        match syn.verdict {
            Verdict::Realizable => {
                planner_certificate(&m, &neg).unwrap_or_else(|e| panic!("seed {seed}: {f}: {e}"));
                // Random environments (eventually periodic): never a hold, and
                // the independent lasso evaluator accepts every closed word.
                for w in 0..3 {
                    let (prefix, cycle) = random_closed_loop(&m, &mut rng);
                    assert!(
                        holds(&f, &aps, &prefix, &cycle),
                        "seed {seed} word {w}: {f}"
                    );
                }
            }
            Verdict::Unrealizable => {
                if let Some(EnvStrategy::PerState(choice)) = &syn.env_strategy {
                    env_certificate(&m, choice, &pos)
                        .unwrap_or_else(|e| panic!("seed {seed}: {f}: {e}"));
                }
                let adv = EnvAdversary::new(&syn).expect("a counter-strategy table");
                adversary_certificate(&m, &adv, &pos)
                    .unwrap_or_else(|e| panic!("seed {seed}: {f}: adversary: {e}"));
                let play = counter_play(&m, &syn).unwrap();
                assert!(play.violating, "seed {seed}: {f}: {}", play.story);
            }
            Verdict::Unknown => {}
        }
    }
    println!(
        "verdicts [realizable, unrealizable, unknown] {counts:?}; bounded agrees on {agree}, undecided {undecided}"
    );
    assert!(agree > 1000, "the oracle decided too few: {agree}");
}

/// The σ_u word of `play` against `pos` (an automaton of φ translated without
/// the deterministic constructions, independent of the arena the claim was
/// computed on), every robot move and every run: is there an accepting cycle,
/// i.e. does some robot answer the word open loop and satisfy φ?
fn some_robot_survives(
    m: &PlannerModel,
    play: &rtlplan_planner::CounterPlay,
    pos: &Automaton,
) -> bool {
    let word: Vec<usize> = play
        .ticks
        .iter()
        .map(|t| {
            let bools: Vec<bool> = m
                .uncontrollables()
                .iter()
                .map(|u| t.env.contains(u))
                .collect();
            m.env_index(m.env_from_bools(&bools))
        })
        .collect();
    let c = play.word_cycle_start();
    let mut behaviours = vec![PlannedBehaviour::Idle];
    behaviours.extend((0..m.controllables().len()).map(PlannedBehaviour::Run));
    let mut index: HashMap<(StateId, usize), usize> = HashMap::new();
    let mut nodes = vec![(pos.initial, 0usize)];
    index.insert(nodes[0], 0);
    let mut succ: Vec<Vec<usize>> = Vec::new();
    let mut i = 0;
    while i < nodes.len() {
        let (q, p) = nodes[i];
        let np = if p + 1 < word.len() { p + 1 } else { c };
        let mut out = Vec::new();
        for &b in &behaviours {
            for d in pos.successors(q, letter_on(m, pos, word[p], b)) {
                let j = *index.entry((d, np)).or_insert_with(|| {
                    nodes.push((d, np));
                    nodes.len() - 1
                });
                out.push(j);
            }
        }
        succ.push(out);
        i += 1;
    }
    let acc: Vec<bool> = nodes
        .iter()
        .map(|&(q, _)| pos.states[q as usize].accepting)
        .collect();
    accepting_cycle(&succ, &acc)
}

/// `CounterPlay::open_loop` (the σ_u word alone defeats every robot: what a
/// timeline can promise) against an independent product on an NBA of φ, both
/// ways, over random unrealizable specs (most counter-plays are open loop,
/// some need feedback: the environment answers the robot's moves); plus the
/// fixed case `G(hot -> stir) & G F press` (keep `hot` true: open loop).
#[test]
fn open_loop_claims_agree_with_an_independent_product() {
    let unc = ["u0", "u1", "u2"];
    let ctrl = ["c0", "c1", "c2"];
    let aps: Vec<String> = unc.iter().chain(&ctrl).map(|s| s.to_string()).collect();
    let (mut open, mut closed) = (0, 0);
    for seed in 0..1500u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let nu = rng.random_range(1..=3);
        let nc = rng.random_range(2..=3);
        let size = rng.random_range(1..=4);
        let f = rtl_spec(&mut rng, &unc[..nu], &ctrl[..nc], size);
        let m = PlannerModel::new(tr(&f, &aps, true), &unc, &ctrl).unwrap();
        let syn = solve(&m, None, &SolveOptions::default());
        if syn.verdict != Verdict::Unrealizable {
            continue;
        }
        let play = counter_play(&m, &syn).unwrap();
        let pos = tr(&f, &aps, false);
        let survives = some_robot_survives(&m, &play, &pos);
        assert_eq!(
            play.open_loop, !survives,
            "seed {seed}: {f}: {}",
            play.story
        );
        if play.open_loop {
            open += 1;
        } else {
            if closed == 0 {
                println!("needs feedback, e.g. seed {seed}: {f}: {}", play.story);
            }
            closed += 1;
        }
    }
    let f = parse("G(hot -> stir) & G F press").unwrap();
    let m = model_of(&f, &["hot"], &["stir", "press"]);
    let syn = solve(&m, None, &SolveOptions::default());
    let play = counter_play(&m, &syn).unwrap();
    assert!(play.open_loop, "{}", play.story);
    assert!(
        play.ticks[play.word_cycle_start()..]
            .iter()
            .all(|t| t.env == ["hot"])
    );
    println!("unrealizable random specs: counter-play open loop {open}, needs feedback {closed}");
    assert!(open > 50, "{open}");
}

/// A random environment assumption over `unc`: a conjunction of one or two
/// fairness conditions `G F l` / `F G l`, `l` a literal or a conjunction of two.
fn random_assumption(rng: &mut ChaCha8Rng, unc: &[&str]) -> Formula {
    let lit = |rng: &mut ChaCha8Rng| {
        let a = Formula::ap(unc[rng.random_range(0..unc.len())]);
        if rng.random_bool(0.5) {
            Formula::not(a)
        } else {
            a
        }
    };
    let conj: Vec<Formula> = (0..rng.random_range(1..=2))
        .map(|_| {
            let l = if unc.len() > 1 && rng.random_bool(0.3) {
                Formula::and2(lit(rng), lit(rng))
            } else {
                lit(rng)
            };
            if rng.random_bool(0.8) {
                Formula::globally(Formula::finally(l))
            } else {
                Formula::finally(Formula::globally(l))
            }
        })
        .collect();
    Formula::and(conj)
}

/// Issue 12, strategies for bounded-synthesis verdicts: on random specs with
/// environment assumptions `A -> G` that only the robot's counting game on the
/// negation decides (no deterministic Büchi automaton), the planner carrying
/// the counting strategy (attached by `guarantee`, as the runtime does)
/// - in product with an NBA of ¬φ against every σ_u sequence, choose-then-step:
///   no accepting cycle, never a hold, deadlock or violation, always `guaranteed`;
/// - against random eventually periodic environments that satisfy `A` (by the
///   independent lasso evaluator): every closed word satisfies `G` and φ.
///
/// Also counts how often Algorithm 1 alone (no strategy) fails against the same environments.
/// A random assumption spec `A -> G` of the planner census's draw and its model with the
/// strategy `guarantee` attached (bounded synthesis on the negation given).
struct AssumptionSpec {
    a: Formula,
    g: Formula,
    f: Formula,
    m: PlannerModel,
    report: rtlplan_planner::Guarantees,
    /// The seed's generator after the draw.
    rng: ChaCha8Rng,
    /// Uncontrollables drawn (the first `nu` of the list).
    nu: usize,
}

/// Seed `seed`'s spec (1-2 uncontrollables, 2-3 controllables, 1-3 clauses, 1-2 fairness
/// assumptions) when bounded synthesis on the negation decides it, else `None`.
fn bounded_robot_spec(seed: u64, unc: &[&str], ctrl: &[&str]) -> Option<AssumptionSpec> {
    let aps: Vec<String> = unc.iter().chain(ctrl).map(|s| s.to_string()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nu = rng.random_range(1..=2);
    let nc = rng.random_range(2..=3);
    let size = rng.random_range(1..=3);
    let g = rtl_spec(&mut rng, &unc[..nu], &ctrl[..nc], size);
    let a = random_assumption(&mut rng, &unc[..nu]);
    let f = Formula::implies(a.clone(), g.clone());
    let mut m = PlannerModel::new(tr(&f, &aps, true), unc, ctrl).unwrap();
    let neg_f = Formula::not(f.clone());
    let negation = || Some(tr(&neg_f, &aps, false));
    let (report, syn) = rtlplan_planner::guarantee(&mut m, &negation, &SolveOptions::default());
    matches!(syn.method, rtlplan_planner::Method::BoundedRobot { .. }).then_some(AssumptionSpec {
        a,
        g,
        f,
        m,
        report,
        rng,
        nu,
    })
}

#[test]
fn counting_strategies_win_on_assumption_specs() {
    let unc = ["u0", "u1"];
    let ctrl = ["c0", "c1", "c2"];
    let aps: Vec<String> = unc.iter().chain(&ctrl).map(|s| s.to_string()).collect();
    let (mut bounded, mut algorithm1_fails, mut envs_checked) = (0, 0, 0);
    for seed in 0..1500u64 {
        let Some(AssumptionSpec {
            a,
            g,
            f,
            m,
            report: rep,
            mut rng,
            nu,
        }) = bounded_robot_spec(seed, &unc, &ctrl)
        else {
            continue;
        };
        let neg_f = Formula::not(f.clone());
        bounded += 1;
        assert_eq!(rep.strategy, "counting", "seed {seed}: {f}");
        assert!(m.counting_strategy().is_some() && m.strategy().is_none());
        let neg = tr(&neg_f, &aps, false);
        planner_certificate(&m, &neg).unwrap_or_else(|e| panic!("seed {seed}: {f}: {e}"));
        let mut plain = m.clone();
        plain.set_counting_strategy(None);
        let mut plain_fails = false;
        // Random environments satisfying the assumption.
        let a_aps: Vec<String> = unc.iter().map(|s| s.to_string()).collect();
        let mut tried = 0;
        for _ in 0..400 {
            if tried == 8 {
                break;
            }
            let (pw, cw) = rtlplan_logic::random::lasso_word(&mut rng, nu, 6, 4);
            if !holds(&a, &a_aps, &pw, &cw) {
                continue;
            }
            tried += 1;
            let idx = |w: &[u64]| -> Vec<usize> {
                w.iter()
                    .map(|&b| m.env_index(m.env_from_declared_bits(b)))
                    .collect()
            };
            let (prefix, cycle) = closed_loop(&m, &idx(&pw), &idx(&cw), |t, b, o| {
                assert!(
                    b != PlannedBehaviour::Hold
                        && o.guaranteed
                        && !matches!(o.status, Status::Deadlock | Status::Violation),
                    "seed {seed} tick {t}: {f}: {b:?} {o:?}"
                );
            });
            assert!(holds(&g, &aps, &prefix, &cycle), "seed {seed}: {f}");
            assert!(holds(&f, &aps, &prefix, &cycle), "seed {seed}: {f}");
            envs_checked += 1;
            // Algorithm 1 alone on the same environment.
            let mut bad = false;
            let (prefix, cycle) = closed_loop(&plain, &idx(&pw), &idx(&cw), |_, b, o| {
                bad |= b == PlannedBehaviour::Hold
                    || matches!(o.status, Status::Deadlock | Status::Violation);
            });
            plain_fails |= bad || !holds(&f, &aps, &prefix, &cycle);
        }
        algorithm1_fails += plain_fails as usize;
    }
    println!(
        "assumption specs decided by bounded synthesis on the negation: {bounded}; Algorithm 1 alone fails (hold, deadlock, violation or a violating word) on {algorithm1_fails} of them against the same environments; environments satisfying the assumptions checked: {envs_checked}"
    );
    assert!(
        bounded >= 20,
        "too few bounded-synthesis verdicts: {bounded}"
    );
}

/// Issue 12, exclusive groups as an assumption of the game: a scenario's
/// group (at most one member true, the session clears the others) restricts
/// the environment's σ_u. Differential: the verdict with the group equals the
/// verdict of `G !(pairwise conjunctions) -> φ` without it (an independent
/// encoding through the translator); realizable ones are certified against
/// every σ_u sequence the group allows, and every counter-play is violating
/// and never sets two members of the group.
#[test]
fn exclusive_groups_are_environment_assumptions() {
    let unc = ["u0", "u1", "u2"];
    let ctrl = ["c0", "c1", "c2"];
    let aps: Vec<String> = unc.iter().chain(&ctrl).map(|s| s.to_string()).collect();
    let (mut changed, mut same) = (0, 0);
    for seed in 0..1000u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let nu = rng.random_range(2..=3);
        let nc = rng.random_range(2..=3);
        let size = rng.random_range(1..=4);
        let f = rtl_spec(&mut rng, &unc[..nu], &ctrl[..nc], size);
        let members: Vec<&str> = unc[..rng.random_range(2..=nu)].to_vec();
        let group = vec![members.iter().map(|s| s.to_string()).collect::<Vec<_>>()];
        let mut pairs = Vec::new();
        for i in 0..members.len() {
            for j in i + 1..members.len() {
                pairs.push(Formula::and2(
                    Formula::ap(members[i]),
                    Formula::ap(members[j]),
                ));
            }
        }
        let assumed = Formula::implies(
            Formula::globally(Formula::not(Formula::or(pairs))),
            f.clone(),
        );
        let free = solve(
            &PlannerModel::new(tr(&f, &aps, true), &unc, &ctrl).unwrap(),
            None,
            &SolveOptions::default(),
        )
        .verdict;
        let mut m = PlannerModel::new(tr(&f, &aps, true), &unc, &ctrl).unwrap();
        m.set_exclusive_groups(&group);
        let neg = tr(&Formula::not(f.clone()), &aps, false);
        let (_, syn) =
            rtlplan_planner::guarantee(&mut m, &|| Some(neg.clone()), &SolveOptions::default());
        let oracle = {
            let am = PlannerModel::new(tr(&assumed, &aps, true), &unc, &ctrl).unwrap();
            let aneg = tr(&Formula::not(assumed.clone()), &aps, false);
            solve(&am, Some(&aneg), &SolveOptions::default()).verdict
        };
        assert_ne!(syn.verdict, Verdict::Unknown, "seed {seed}: {f}");
        assert_eq!(
            syn.verdict, oracle,
            "seed {seed}: {f} with group {members:?}"
        );
        if syn.verdict != free {
            changed += 1;
            assert_eq!(
                (free, syn.verdict),
                (Verdict::Unrealizable, Verdict::Realizable),
                "seed {seed}: an assumption can only help the robot"
            );
        } else {
            same += 1;
        }
        match syn.verdict {
            Verdict::Realizable => {
                planner_certificate(&m, &neg).unwrap_or_else(|e| panic!("seed {seed}: {f}: {e}"))
            }
            Verdict::Unrealizable => {
                let play = counter_play(&m, &syn).unwrap();
                assert!(play.violating, "seed {seed}: {f}: {}", play.story);
                for t in &play.ticks {
                    let set = members.iter().filter(|u| t.env.iter().any(|e| e == *u));
                    assert!(set.count() <= 1, "seed {seed}: {f}: {}", play.story);
                }
            }
            Verdict::Unknown => {}
        }
    }
    println!(
        "exclusive group changes the verdict on {changed} of {} random specs (unrealizable -> realizable)",
        changed + same
    );
    assert!(changed > 0, "no verdict depended on the group");
}

/// The next behaviour of the plan a run shows (its next edge), from its `PlanView`.
fn plan_next(st: &PlannerState) -> Option<PlannedBehaviour> {
    let p = st.plan()?;
    let prefix_edges = p.prefix.len() - 1;
    if p.progress < prefix_edges {
        p.prefix_behaviours().nth(p.progress)
    } else {
        p.cycle_behaviours().nth(p.progress - prefix_edges)
    }
}

/// Issue 12, the plan view under a counting strategy: the plan a run shows stays
/// Algorithm 1's (`strategy_walk` false) and `StepOutput::off_plan` is exactly "the
/// behaviour returned is not the shown plan's next edge". Without a strategy it never is;
/// on bounded-synthesis specs where Algorithm 1 alone fails, the strategy deviates at some
/// tick of the closed loop (else it would be Algorithm 1).
#[test]
fn counting_strategies_mark_where_they_leave_the_shown_plan() {
    let unc = ["u0", "u1"];
    let ctrl = ["c0", "c1", "c2"];
    let (mut bounded, mut deviating, mut ticks_off) = (0, 0, 0usize);
    for seed in 0..1500u64 {
        let Some(AssumptionSpec { f, m, mut rng, .. }) = bounded_robot_spec(seed, &unc, &ctrl)
        else {
            continue;
        };
        bounded += 1;
        let mut plain = m.clone();
        plain.set_counting_strategy(None);
        let mut any_off = false;
        for _ in 0..8 {
            let envs = m.num_envs();
            let word: Vec<usize> = (0..40).map(|_| rng.random_range(0..envs)).collect();
            for (model, counting) in [(&m, true), (&plain, false)] {
                let mut st = PlannerState::new(model);
                for (t, &e) in word.iter().enumerate() {
                    let v = model.env_valuation(e);
                    let b = st.choose(model, v);
                    let out = st.step(model, v, model.behaviour_letter(b));
                    let shown = plan_next(&st);
                    assert!(
                        st.plan().is_none_or(|p| !p.strategy_walk),
                        "seed {seed} tick {t}: a run under a counting strategy shows a strategy walk"
                    );
                    let expected = shown != Some(out.behaviour)
                        && !(shown.is_none() && out.behaviour == PlannedBehaviour::Hold);
                    assert_eq!(
                        out.off_plan, expected,
                        "seed {seed} tick {t}: {f}: off_plan {} but behaviour {:?}, plan's next {shown:?}",
                        out.off_plan, out.behaviour
                    );
                    if !counting {
                        assert!(
                            !out.off_plan,
                            "seed {seed} tick {t}: off plan without a strategy"
                        );
                    }
                    if out.off_plan {
                        ticks_off += 1;
                        any_off = true;
                    }
                }
            }
        }
        deviating += any_off as usize;
    }
    println!(
        "bounded-synthesis specs: {bounded}; specs whose strategy leaves the shown plan on some random tick: {deviating}; off-plan ticks: {ticks_off}"
    );
    assert!(
        bounded >= 20,
        "too few bounded-synthesis verdicts: {bounded}"
    );
    assert!(
        deviating > 0,
        "the counting strategy never left Algorithm 1's plan"
    );
}

/// Issue 15, budgets that stop work: the search for the pairs a counting strategy's
/// guaranteed runs meet (a spec check's `guaranteed_runs` region) stops when its budget
/// says so, reports itself cut, and what it found by then is a subset of the full answer.
#[test]
fn the_guaranteed_runs_search_stops_when_cancelled() {
    let unc = ["u0", "u1"];
    let ctrl = ["c0", "c1", "c2"];
    let mut checked = 0;
    for seed in 0..1500u64 {
        let Some(AssumptionSpec { f, m, .. }) = bounded_robot_spec(seed, &unc, &ctrl) else {
            continue;
        };
        let full = strategy_pairs(&m, &|| false);
        assert!(full.exhaustive, "seed {seed}: {f}: the uncut search is cut");
        let count = |w: &[bool]| w.iter().filter(|&&b| b).count();
        assert!(count(&full.wins) > 0, "seed {seed}: {f}: no pair met");
        for allowed in [0usize, 1, 3] {
            let calls = std::cell::Cell::new(0usize);
            let cancelled = || {
                calls.set(calls.get() + 1);
                calls.get() > allowed
            };
            let cut = strategy_pairs(&m, &cancelled);
            assert!(
                calls.get() <= allowed + 1,
                "seed {seed}: the search went on after its cancel"
            );
            if cut.exhaustive {
                // Finished before the cancel came: the full answer.
                assert_eq!(cut.wins, full.wins, "seed {seed}: {f}");
                continue;
            }
            assert!(
                cut.wins.iter().zip(&full.wins).all(|(&c, &a)| !c || a),
                "seed {seed}: {f}: a cut search met a pair the full one does not"
            );
            assert!(count(&cut.wins) < count(&full.wins) || allowed > 0);
        }
        checked += 1;
        if checked == 8 {
            break;
        }
    }
    assert_eq!(checked, 8, "too few bounded-synthesis specs");
}

/// A session's loop (Moore order, measured σ_c) against the environment's lasso word of
/// (σ_u index, measured) pairs: each tick the letter is σ_u with the last returned
/// behaviour's proposition if measured (else none), then the run steps. Until (run, period
/// position) repeats; `each` sees every output. Returns the closed lasso word.
fn session_loop(
    m: &PlannerModel,
    measured_mode: bool,
    prefix: &[(usize, bool)],
    period: &[(usize, bool)],
    mut each: impl FnMut(rtlplan_planner::StepOutput),
) -> (Vec<Valuation>, Vec<Valuation>) {
    let mut st = PlannerState::new(m);
    st.set_measured(measured_mode);
    let mut last = PlannedBehaviour::Idle;
    let mut word = Vec::new();
    let mut seen: HashMap<(PlannerState, PlannedBehaviour, usize), usize> = HashMap::new();
    for t in 0..100_000 {
        if t >= prefix.len() {
            let k = (t - prefix.len()) % period.len();
            let key = (st.clone(), last, k);
            if let Some(&t0) = seen.get(&key) {
                let cycle = word[t0..].to_vec();
                word.truncate(t0);
                return (word, cycle);
            }
            seen.insert(key, t);
        }
        let (e, measured) = if t < prefix.len() {
            prefix[t]
        } else {
            period[(t - prefix.len()) % period.len()]
        };
        let v = m.env_valuation(e);
        let c = if measured {
            m.behaviour_letter(last)
        } else {
            0
        };
        let out = st.step(m, v, c);
        each(out);
        word.push(v | c);
        last = out.behaviour;
    }
    panic!("no lasso within 100000 ticks");
}

/// A random fair lag schedule: σ_u lasso, and per tick whether the running command is
/// measured (long lags; the period measures at least once, so a held command is measured
/// infinitely often).
/// Ticks of a lag schedule: (σ_u index, the running command measured).
type LagTicks = Vec<(usize, bool)>;

fn lag_word(m: &PlannerModel, rng: &mut ChaCha8Rng) -> (LagTicks, LagTicks) {
    let legal: Vec<usize> = (0..m.num_envs()).filter(|&e| m.env_legal(e)).collect();
    let (np, nq) = (rng.random_range(0..16), rng.random_range(1..7));
    let mut tick = |p: f64| (legal[rng.random_range(0..legal.len())], rng.random_bool(p));
    let prefix: Vec<(usize, bool)> = (0..np).map(|_| tick(0.3)).collect();
    let mut period: Vec<(usize, bool)> = (0..nq).map(|_| tick(0.3)).collect();
    let k = rng.random_range(0..period.len());
    period[k].1 = true;
    (prefix, period)
}

/// Issue 12, the guarantee in live sessions: sessions are Moore-ordered and read measured
/// σ_c (a behaviour's proposition turns true ticks after it is commanded, or never while it
/// is switched away). On random realizable specs (deterministic ones: the exact lag game;
/// assumption specs decided by bounded synthesis: the lagged negation) the planner in
/// measured mode, against random fair lag schedules:
/// - stays within guarantees on every tick (the lag strategy never leaves its region),
///   never reads a letter without transition;
/// - and every closed word satisfies φ (the independent lasso evaluator).
///
/// Also measures the fraction of ticks "within guarantees" before (the Mealy strategies'
/// flag in the same loop, measured mode off) and after, and how often the words violate φ
/// without the lag strategy.
/// A random specification of responses a session can meet (and, one time in eight, an
/// immediate reaction it cannot): clauses `G(u -> F(c | !u))`, `G(u -> F c)`, `G F c`,
/// `G(u -> c)` over literals of 1-2 uncontrollables and 2-3 controllables; with
/// `assume`, a fairness assumption `G F u` / `G F !u` in front (no deterministic automaton).
fn response_spec(rng: &mut ChaCha8Rng, unc: &[&str], ctrl: &[&str], assume: bool) -> String {
    let lit = |rng: &mut ChaCha8Rng, u: &str| {
        if rng.random_bool(0.5) {
            u.to_string()
        } else {
            format!("!{u}")
        }
    };
    let clauses: Vec<String> = (0..rng.random_range(1..=3))
        .map(|_| {
            let i = rng.random_range(0..unc.len());
            let u = lit(rng, unc[i]);
            let c = ctrl[rng.random_range(0..ctrl.len())];
            match rng.random_range(0..8) {
                0..=2 => format!("G({u} -> F({c} | !{u}))"),
                3..=4 => format!("G({u} -> F {c})"),
                5..=6 => format!("G F {c}"),
                _ => format!("G({u} -> {c})"),
            }
        })
        .collect();
    let g = clauses.join(" & ");
    if assume {
        let i = rng.random_range(0..unc.len());
        let a = lit(rng, unc[i]);
        format!("(G F {a}) -> ({g})")
    } else {
        g
    }
}

#[test]
fn lag_strategies_keep_sessions_within_guarantees() {
    let unc = ["u0", "u1"];
    let ctrl = ["c0", "c1", "c2"];
    let aps: Vec<String> = unc.iter().chain(&ctrl).map(|s| s.to_string()).collect();
    let mut cases: Vec<(
        &str,
        Formula,
        PlannerModel,
        rtlplan_planner::Guarantees,
        ChaCha8Rng,
    )> = Vec::new();
    let (mut counting_cases, mut drawn) = (0, 0);
    for seed in 0..600u64 {
        if cases.len() >= 60 {
            break;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (nu, nc) = (rng.random_range(1..=2), rng.random_range(2..=3));
        let assume = seed % 2 == 1;
        let f = parse(&response_spec(&mut rng, &unc[..nu], &ctrl[..nc], assume)).unwrap();
        let mut m = PlannerModel::new(tr(&f, &aps, true), &unc, &ctrl).unwrap();
        let neg_f = Formula::not(f.clone());
        let negation = || Some(tr(&neg_f, &aps, false));
        let (g, syn) = rtlplan_planner::guarantee(&mut m, &negation, &SolveOptions::default());
        drawn += 1;
        if syn.verdict != Verdict::Realizable {
            continue;
        }
        let kind = if syn.deterministic_on_legal_letters {
            "deterministic"
        } else {
            counting_cases += 1;
            "counting"
        };
        cases.push((kind, f, m, g, rng));
    }
    let (mut realizable, mut lag_unrealizable, mut unknown) = (0, 0, 0);
    let (mut ticks, mut before_ok, mut after_ok, mut words, mut before_violating) = (0, 0, 0, 0, 0);
    let mut before_ticks = 0;
    for (kind, f, m, g, mut rng) in cases {
        match g.lag.verdict {
            Verdict::Realizable => realizable += 1,
            Verdict::Unrealizable => {
                assert_eq!(kind, "deterministic", "{f}: only the exact method refutes");
                lag_unrealizable += 1;
                continue;
            }
            Verdict::Unknown => {
                unknown += 1;
                continue;
            }
        }
        assert!(m.lag_strategy().is_some(), "{kind} {f}");
        for _ in 0..12 {
            let (prefix, period) = lag_word(&m, &mut rng);
            let (p, c) = session_loop(&m, true, &prefix, &period, |o| {
                assert!(
                    o.guaranteed,
                    "{kind} {f}: a measured run left its guarantee: {o:?}"
                );
                assert_ne!(o.status, Status::Violation, "{kind} {f}");
                after_ok += 1;
                ticks += 1;
            });
            assert!(
                holds(&f, &aps, &p, &c),
                "{kind} {f}: a fair session violates it"
            );
            words += 1;
            let (p, c) = session_loop(&m, false, &prefix, &period, |o| {
                before_ok += o.guaranteed as usize;
                before_ticks += 1;
            });
            before_violating += !holds(&f, &aps, &p, &c) as usize;
        }
    }
    println!(
        "{drawn} response specs drawn; lag game on {} realizable ones ({counting_cases} nondeterministic: bounded synthesis): realizable in sessions {realizable}, unrealizable {lag_unrealizable}, unknown {unknown}; \
         {words} fair lag schedules, {ticks} measured ticks: within guarantees {after_ok} ({:.1} %) with the lag strategy; \
         without it (measured mode off: the Mealy strategies' flag, same loop) {before_ok} of {before_ticks}; words violating φ without it: {before_violating}",
        realizable + lag_unrealizable + unknown,
        100.0 * after_ok as f64 / ticks.max(1) as f64
    );
    assert!(realizable >= 20, "too few lag strategies: {realizable}");
    assert!(lag_unrealizable > 0, "no immediate reaction refuted");
}

/// Issue 12, fixed cases of the lag game (the guarantee in sessions): a measured behaviour
/// can answer a request only ticks later, so immediate reactions `G(u -> c)` are
/// unrealizable in sessions although realizable in the Mealy game, while responses owed
/// while their trigger holds are realizable; with a liveness assumption (no deterministic
/// automaton) bounded synthesis on the lagged negation decides.
#[test]
fn lag_game_fixed_cases() {
    type Case<'a> = (&'a str, &'a [&'a str], &'a [&'a str], Verdict, &'a str);
    let cases: [Case; 7] = [
        (
            "G F c0",
            &["u0"],
            &["c0", "c1"],
            Verdict::Realizable,
            "parity",
        ),
        (
            "G(u0 -> c0)",
            &["u0"],
            &["c0", "c1"],
            Verdict::Unrealizable,
            "parity",
        ),
        (
            "G(u0 -> F c0)",
            &["u0"],
            &["c0", "c1"],
            Verdict::Realizable,
            "parity",
        ),
        (
            "G(u0 -> F(c0 | !u0)) & G(!u0 -> F(c1 | u0))",
            &["u0"],
            &["c0", "c1"],
            Verdict::Realizable,
            "parity",
        ),
        (
            "G F c0 & G F c1",
            &["u0"],
            &["c0", "c1"],
            Verdict::Realizable,
            "parity",
        ),
        (
            "G F u0 -> G F (u0 & c0)",
            &["u0"],
            &["c0", "c1"],
            Verdict::Unknown,
            "",
        ),
        (
            "(G F !u0) -> (G(u0 -> F(c0 | !u0)) & G F c1)",
            &["u0"],
            &["c0", "c1"],
            Verdict::Realizable,
            "",
        ),
    ];
    for (text, unc, ctrl, want, method) in cases {
        let f = parse(text).unwrap();
        let aps: Vec<String> = unc.iter().chain(ctrl).map(|s| s.to_string()).collect();
        let mut m = PlannerModel::new(tr(&f, &aps, true), unc, ctrl).unwrap();
        let neg = tr(&Formula::not(f.clone()), &aps, false);
        let (g, syn) =
            rtlplan_planner::guarantee(&mut m, &|| Some(neg.clone()), &SolveOptions::default());
        println!(
            "{text}: mealy {:?} {:?}; lag {:?}",
            syn.verdict, syn.method, g.lag
        );
        assert_eq!(syn.verdict, Verdict::Realizable, "{text}");
        assert_eq!(g.lag.verdict, want, "{text}: {:?}", g.lag);
        if !method.is_empty() {
            assert_eq!(
                format!("{:?}", g.lag.method).to_lowercase(),
                method,
                "{text}"
            );
        }
    }
}
