//! Training time per shipped motion (goal: under 30 s each) from its demonstrations.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::Criterion;
use rtlplan_motion::generate::ALL_PATTERNS;
use rtlplan_motion::{LearnOptions, learn, read_demos_csv};

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../specs/motions");
    let mut c = Criterion::default().configure_from_args().sample_size(10);
    for p in ALL_PATTERNS {
        let demos = read_demos_csv(&dir.join(format!("{}.csv", p.name()))).unwrap();
        let options = LearnOptions::new(p.kind());
        c.bench_function(&format!("train_{}_under_30s", p.name()), |b| {
            b.iter(|| black_box(learn(p.name(), black_box(&demos), &options, &mut |_| {}).unwrap()))
        });
    }
    c.final_summary();
}
