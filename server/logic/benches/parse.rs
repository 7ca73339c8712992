//! Parse and simplify the formulas of ANCHORS.md (F1-F6), one by one and all
//! together; the target is the whole parse + translate path under
//! Spot's 0.5-4 ms per formula, so these front-end figures should be small
//! fractions of a millisecond.

use criterion::{Criterion, criterion_group, criterion_main};
use rtlplan_logic::{parse, simplify};
use std::hint::black_box;

fn one_hot(names: &[&str]) -> String {
    let cubes: Vec<String> = (0..names.len())
        .map(|i| {
            let lits: Vec<String> = names
                .iter()
                .enumerate()
                .map(|(j, n)| {
                    if i == j {
                        n.to_string()
                    } else {
                        format!("!{n}")
                    }
                })
                .collect();
            format!("({})", lits.join(" & "))
        })
        .collect();
    format!("G({})", cubes.join(" | "))
}

fn anchors() -> Vec<(&'static str, String)> {
    let f2 = "G((eraser & left & !stain) -> wl) & G((eraser & right & !stain) -> wr) & ((eraser & stain) -> sp) & (!eraser -> ep) & G((eraser & stain) -> (sp U ws))";
    let f4 = "G((wet & leg & !back) -> wleg) & G((wet & hand & !back) -> whand) & G((wet & back) -> wback) & G(!wet -> dp) & G((human & wet) -> bp) & G((!human & wet) -> true)";
    vec![
        ("F1", "G(h -> s) & G(!h -> F p)".to_string()),
        ("F2", f2.to_string()),
        ("F3", format!("{f2} & {}", one_hot(&["wl", "wr", "ws", "sp", "ep"]))),
        ("F4", f4.to_string()),
        ("F5", format!("{f4} & {}", one_hot(&["wleg", "whand", "wback", "dp", "bp"]))),
        (
            "F6",
            "G((!a & !b & c) | (!a & b & !c) | (a & !b & !c)) & G(!x -> F c) & G((x & !y) -> X a) & G((x & y) -> F b)"
                .to_string(),
        ),
    ]
}

fn bench(c: &mut Criterion) {
    let all = anchors();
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
