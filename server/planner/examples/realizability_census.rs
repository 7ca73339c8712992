//! Realizability census (issue 12's measurement): random RTL specifications
//! (`rtlplan_logic::random::rtl_spec`, 3-5 uncontrollable and 2-5 controllable
//! propositions, 1-5 clauses), translated natively and solved; prints the
//! fractions realizable / unrealizable / unknown, the methods used, and the
//! solve-time distribution; then the same for the game in sessions (the
//! measurement-lag game, `rtlplan_planner::game::lag`).
//!
//! `cargo run --release -p rtlplan-planner --example realizability_census [-- N]` (default 400).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::{TranslateOptions, translate};
use rtlplan_logic::{Formula, random::rtl_spec};
use rtlplan_planner::{Method, PlannerModel, SolveOptions, Verdict, guarantee};

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(400);
    let unc = ["u0", "u1", "u2", "u3", "u4"];
    let ctrl = ["c0", "c1", "c2", "c3", "c4"];
    let (mut verdicts, mut bounded, mut skipped) = ([0usize; 3], 0usize, 0usize);
    // The same specs in sessions (the measurement-lag game), and its solve times.
    let (mut lag, mut lag_times) = ([0usize; 3], Vec::new());
    let mut times = Vec::new();
    for seed in 0..n {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let nu = rng.random_range(3..=5);
        let nc = rng.random_range(2..=5);
        let size = rng.random_range(1..=5);
        let f = rtl_spec(&mut rng, &unc[..nu], &ctrl[..nc], size);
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
            skipped += 1;
            continue;
        };
        let Ok(mut m) = PlannerModel::new(aut, &unc[..nu], &ctrl[..nc]) else {
            skipped += 1;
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
        verdicts[match g.verdict {
            Verdict::Realizable => 0,
            Verdict::Unrealizable => 1,
            Verdict::Unknown => 2,
        }] += 1;
        bounded += matches!(
            g.method,
            Method::BoundedEnv { .. } | Method::BoundedRobot { .. }
        ) as usize;
        times.push(g.solve_ms);
        lag[match g.lag.verdict {
            Verdict::Realizable => 0,
            Verdict::Unrealizable => 1,
            Verdict::Unknown => 2,
        }] += 1;
        if g.verdict == Verdict::Realizable {
            lag_times.push(g.lag.solve_ms);
        }
    }
    let total = verdicts.iter().sum::<usize>().max(1) as f64;
    times.sort_by(f64::total_cmp);
    let q = |p: f64| {
        times
            .get(((times.len().max(1) - 1) as f64 * p) as usize)
            .copied()
            .unwrap_or(0.0)
    };
    println!(
        "{} specs: realizable {} ({:.1} %), unrealizable {} ({:.1} %), unknown {} ({:.1} %); bounded synthesis decided {bounded}; not compiled {skipped}",
        verdicts.iter().sum::<usize>(),
        verdicts[0],
        100.0 * verdicts[0] as f64 / total,
        verdicts[1],
        100.0 * verdicts[1] as f64 / total,
        verdicts[2],
        100.0 * verdicts[2] as f64 / total
    );
    println!(
        "solve ms: p50 {:.3}, p99 {:.3}, max {:.3}",
        q(0.5),
        q(0.99),
        q(1.0)
    );
    lag_times.sort_by(f64::total_cmp);
    let lq = |p: f64| {
        lag_times
            .get(((lag_times.len().max(1) - 1) as f64 * p) as usize)
            .copied()
            .unwrap_or(0.0)
    };
    println!(
        "in sessions (measurement-lag game, solved for the {} realizable): realizable {} ({:.1} %), unrealizable {} ({:.1} %), unknown {} ({:.1} %); lag solve ms p50 {:.3}, p99 {:.3}, max {:.3}",
        verdicts[0],
        lag[0],
        100.0 * lag[0] as f64 / total,
        lag[1],
        100.0 * lag[1] as f64 / total,
        lag[2],
        100.0 * lag[2] as f64 / total,
        lq(0.5),
        lq(0.99),
        lq(1.0)
    );
}
