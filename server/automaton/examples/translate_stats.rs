//! Prints, as JSON lines, the translation figures of the ANCHORS.md formulas,
//! the §4.1 reconstructions and the benchmark's 200 seeded random formulas
//! (4-6 APs, sizes 5-25): states, edges, determinism, time; then the totals.
//!
//! `cargo run --release -p rtlplan-automaton --example translate_stats`

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::translate::anchors;
use rtlplan_automaton::{TranslateOptions, translate_with_stats};

fn main() {
    let opts = TranslateOptions::default();
    for a in anchors::anchors().into_iter().chain(anchors::authors()) {
        let f = rtlplan_logic::parse(&a.formula).expect("anchor formula parses");
        let (_, s) = translate_with_stats(&f, &opts).expect("anchor translates");
        println!(
            "{}",
            serde_json::json!({"name": a.name, "reference_states": a.reference_states, "stats": s})
        );
    }
    let formulas = random_set();
    let t0 = Instant::now();
    let (mut states, mut det, mut times, mut max) = (0usize, 0usize, Vec::new(), 0usize);
    let mut sizes = Vec::new();
    for f in &formulas {
        let t = Instant::now();
        let (_, s) = translate_with_stats(f, &opts).expect("random formula translates");
        times.push(t.elapsed().as_secs_f64() * 1e3);
        states += s.states;
        max = max.max(s.states);
        sizes.push(s.states);
        det += usize::from(s.deterministic);
    }
    times.sort_by(f64::total_cmp);
    sizes.sort_unstable();
    let pct = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    println!(
        "{}",
        serde_json::json!({
            "random_formulas": formulas.len(), "total_states": states, "median_states": sizes[sizes.len() / 2],
            "max_states": max, "deterministic": det, "median_ms": pct(0.5), "p99_ms": pct(0.99),
            "max_ms": pct(1.0), "total_ms": t0.elapsed().as_secs_f64() * 1e3,
        })
    );
}

/// The benchmark's fixed set: seed 2024, 200 formulas over 4-6 APs of size 5-25.
fn random_set() -> Vec<rtlplan_logic::Formula> {
    let names = ["p0", "p1", "p2", "p3", "p4", "p5"];
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    (0..200)
        .map(|_| {
            let n = rng.random_range(4..=6);
            let size = rng.random_range(5..=25);
            rtlplan_logic::random::formula(&mut rng, &names[..n], size)
        })
        .collect()
}
