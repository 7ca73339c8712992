//! Parse and simplify the formulas of ANCHORS.md (F1-F6), one by one and all
//! together; the target is the whole parse + translate path under
//! Spot's 0.5-4 ms per formula, so these front-end figures should be small
//! fractions of a millisecond.

use criterion::{Criterion, criterion_group, criterion_main};
use rtlplan_logic::{anchors, parse, simplify};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let all: Vec<(&str, String)> = anchors::anchors()
        .into_iter()
        .map(|a| (a.name, a.formula))
        .collect();
    // Spot's whole translation takes 0.5-4 ms per formula (ANCHORS.md): the
    // front end must be a small part of that.
    let mut g = c.benchmark_group("anchors_vs_spot_0.5-4ms");
    for (name, src) in &all {
        g.bench_function(format!("parse_{name}"), |b| {
            b.iter(|| parse(black_box(src)).unwrap())
        });
        let f = parse(src).unwrap();
        g.bench_function(format!("simplify_{name}"), |b| {
            b.iter(|| simplify(black_box(&f)))
        });
    }
    g.bench_function("parse+simplify_all_6", |b| {
        b.iter(|| {
            for (_, src) in &all {
                black_box(simplify(&parse(black_box(src)).unwrap()));
            }
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);
