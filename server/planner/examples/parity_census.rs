//! Parity census (issue 12, the complete method for nondeterministic automata):
//! two populations over 3-5 uncontrollable and 2-5 controllable propositions,
//! `rtl` (random RTL specifications, `rtlplan_logic::random::rtl_spec`, 1-5
//! clauses, the draw of `realizability_census`) and `ltl` (random LTL
//! formulas, `rtlplan_logic::random::formula`, size 2-10, over the same
//! propositions), each given to the planner the way a HOA upload is: the translated Büchi automaton *without* the deterministic
//! constructions, written as HOA text and read back, so there is no formula
//! and no negation. Prints how many are `unknown` to the solver chain before
//! the parity game (Büchi game, robot resolving runs, bounded synthesis for
//! the environment) and how many of those the parity game decides, plus the
//! parity solve-time distribution.
//!
//! `cargo run --release -p rtlplan-planner --example parity_census [-- N]` (default 400 per population).

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::{TranslateOptions, parse_hoa, to_hoa, translate};
use rtlplan_logic::random::{formula, rtl_spec};
use rtlplan_planner::game::decide_by_parity;
use rtlplan_planner::{Method, PlannerModel, SolveOptions, Verdict, solve};

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(400);
    census("rtl", n);
    census("ltl", n);
}

fn census(population: &str, n: u64) {
    let unc = ["u0", "u1", "u2", "u3", "u4"];
    let ctrl = ["c0", "c1", "c2", "c3", "c4"];
    let opts = SolveOptions::default();
    let (mut total, mut nondet, mut skipped) = (0usize, 0usize, 0usize);
    let (mut unknown_before, mut now_realizable, mut now_unrealizable, mut still_unknown) =
        (0usize, 0usize, 0usize, 0usize);
    let mut dpa_max = 0usize;
    let mut times = Vec::new();
    for seed in 0..n {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let nu = rng.random_range(3..=5);
        let nc = rng.random_range(2..=5);
        let f = if population == "rtl" {
            let size = rng.random_range(1..=5);
            rtl_spec(&mut rng, &unc[..nu], &ctrl[..nc], size)
        } else {
            let aps: Vec<&str> = unc[..nu].iter().chain(&ctrl[..nc]).copied().collect();
            let size = rng.random_range(2..=10);
            formula(&mut rng, &aps, size)
        };
        let aps: Vec<String> = unc[..nu]
            .iter()
            .chain(&ctrl[..nc])
            .map(|s| s.to_string())
            .collect();
        let o = TranslateOptions {
            aps: Some(aps),
            determinize: false,
            ..TranslateOptions::default()
        };
        let Ok(nba) = translate(&f, &o) else {
            skipped += 1;
            continue;
        };
        let Ok(aut) = parse_hoa(&to_hoa(&nba, None)) else {
            skipped += 1;
            continue;
        };
        let Ok(m) = PlannerModel::new(aut, &unc[..nu], &ctrl[..nc]) else {
            skipped += 1;
            continue;
        };
        total += 1;
        let mut syn = solve(&m, None, &opts);
        nondet += !syn.deterministic_on_legal_letters as usize;
        if syn.verdict != Verdict::Unknown {
            continue;
        }
        unknown_before += 1;
        let t = Instant::now();
        decide_by_parity(&m, &mut syn, &opts);
        times.push(t.elapsed().as_secs_f64() * 1e3);
        if let Method::ParityGame { dpa_states } = syn.method {
            dpa_max = dpa_max.max(dpa_states);
        }
        match syn.verdict {
            Verdict::Realizable => now_realizable += 1,
            Verdict::Unrealizable => now_unrealizable += 1,
            Verdict::Unknown => still_unknown += 1,
        }
    }
    times.sort_by(f64::total_cmp);
    let q = |p: f64| {
        times
            .get(((times.len().max(1) - 1) as f64 * p) as usize)
            .copied()
            .unwrap_or(0.0)
    };
    println!(
        "{population}: {total} HOA inputs (NBAs of random specs, {nondet} nondeterministic on legal letters; not compiled {skipped}): unknown before the parity game {unknown_before}; the parity game decides {} ({now_realizable} realizable, {now_unrealizable} unrealizable), still unknown {still_unknown}; largest DPA {dpa_max} states",
        now_realizable + now_unrealizable
    );
    println!(
        "{population}: parity ms (decided by it): p50 {:.3}, p99 {:.3}, max {:.3}",
        q(0.5),
        q(0.99),
        q(1.0)
    );
}
