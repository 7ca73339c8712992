//! Parse + translate benchmarks: each ANCHORS.md formula (Spot: 0.5-4 ms each
//! in-process), the §4.1 reconstructions, and a fixed seeded set of 200 random
//! formulas (4-6 APs, sizes 5-25; Spot: median 2.4 ms on a comparable set of
//! 500, 6366 states in total for 500). The setup prints, once, the random
//! set's median / p99 per-formula time, total states and determinism count.

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_automaton::translate::anchors;
use rtlplan_automaton::{TranslateOptions, translate, translate_with_stats};
use rtlplan_logic::{Formula, parse};

/// Seed 2024, 200 formulas over 4-6 APs of size 5-25 (same as the
/// `translate_stats` example).
fn random_set() -> Vec<Formula> {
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

fn report_random(set: &[Formula], opts: &TranslateOptions) {
    let mut times = Vec::new();
    let (mut states, mut det, mut max) = (0, 0, 0);
    for f in set {
        // Best of 3 per formula, as criterion's median would be.
        let mut best = f64::INFINITY;
        let mut st = None;
        for _ in 0..3 {
            let t = Instant::now();
            let (_, s) = translate_with_stats(f, opts).expect("translates");
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
            st = Some(s);
        }
        let s = st.expect("ran");
        times.push(best);
        states += s.states;
        max = max.max(s.states);
        det += usize::from(s.deterministic);
    }
    times.sort_by(f64::total_cmp);
    let q = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    println!(
        "random200: median {:.3} ms, p99 {:.3} ms, max {:.3} ms, total {:.1} ms; {} states in total (max {}), {}/200 deterministic (Spot on 500: median 2.4 ms, 6366 states, 158/500 deterministic)",
        q(0.5),
        q(0.99),
        q(1.0),
        times.iter().sum::<f64>(),
        states,
        max,
        det
    );
}

fn bench_formula(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    a: &anchors::Anchor,
    opts: &TranslateOptions,
) {
    let (_, s) = translate_with_stats(&parse(&a.formula).unwrap(), opts).unwrap();
    println!(
        "{}: {} states (reference {}), deterministic {}",
        a.name, s.states, a.reference_states, s.deterministic
    );
    g.bench_function(a.name, |b| {
        b.iter(|| {
            let f = parse(black_box(&a.formula)).unwrap();
            translate(&f, opts).unwrap()
        })
    });
}

fn benches(c: &mut Criterion) {
    let opts = TranslateOptions::default();
    let mut g = c.benchmark_group("parse_translate_anchor_spot_0.5-4ms");
    for a in anchors::anchors() {
        bench_formula(&mut g, &a, &opts);
    }
    g.finish();
    // The §4.1 reconstructions take tens of milliseconds: fewer samples.
    let mut g = c.benchmark_group("parse_translate_authors_spot_45_64_43_states");
    g.sample_size(10);
    for a in anchors::authors() {
        bench_formula(&mut g, &a, &opts);
    }
    g.finish();

    let set = random_set();
    report_random(&set, &opts);
    let texts: Vec<String> = set.iter().map(|f| f.to_string()).collect();
    let mut g = c.benchmark_group("parse_translate_random200_spot_median_2.4ms");
    g.sample_size(10);
    g.bench_function("all_200", |b| {
        b.iter(|| {
            for t in &texts {
                let f = parse(black_box(t)).unwrap();
                black_box(translate(&f, &opts).unwrap());
            }
        })
    });
    g.finish();
}

criterion_group!(translate_benches, benches);
criterion_main!(translate_benches);
