//! QP solve time: clarabel (workspace reused, data updated in place) and the closed form,
//! on typical tracking QPs (CLF row + plane + 6 box faces + a sphere, ≤ 2 active).
//! Prints p50/p99 from an own timing loop, then criterion medians.

use std::hint::black_box;
use std::time::Instant;

use criterion::Criterion;
use nalgebra::Vector4;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_motion::qp::{QpProblem, QpSolver, solve_closed_form};

fn instances(n: usize) -> Vec<QpProblem> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    (0..n)
        .map(|_| {
            let mut p = QpProblem::new(1000.0);
            let e = Vector4::new(
                rng.random_range(-0.05..0.05),
                rng.random_range(-0.05..0.05),
                rng.random_range(-0.02..0.02),
                -1.0,
            );
            p.push(
                e * 2.0,
                -6.0 * e.xyz().norm_squared() + rng.random_range(-0.01..0.01),
            );
            // plane and box faces, mostly slack, sometimes close
            p.push(
                Vector4::new(0.0, 0.0, -1.0, 0.0),
                rng.random_range(-0.05..0.5),
            );
            for axis in 0..3 {
                for s in [-1.0, 1.0] {
                    let mut a = Vector4::zeros();
                    a[axis] = s;
                    p.push(a, rng.random_range(0.0..2.0));
                }
            }
            let g = Vector4::new(
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                0.0,
            );
            p.push(-g, rng.random_range(-0.02..0.2));
            p
        })
        .collect()
}

fn percentiles(label: &str, mut ns: Vec<f64>) {
    ns.sort_by(f64::total_cmp);
    let q = |f: f64| ns[((ns.len() - 1) as f64 * f) as usize];
    println!(
        "{label}: p50 {:.3} µs, p99 {:.3} µs, max {:.3} µs ({} solves)",
        q(0.5) * 1e6,
        q(0.99) * 1e6,
        q(1.0) * 1e6,
        ns.len()
    );
}

/// CPU time of this thread in ns (/proc/thread-self/schedstat, first field): unlike wall
/// time it excludes the time other processes hold the core (the shared machine's load).
fn cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

fn cpu_mean_us(label: &str, n: usize, mut f: impl FnMut(usize)) {
    if let Some(start) = cpu_ns() {
        for i in 0..n {
            f(i);
        }
        if let Some(end) = cpu_ns() {
            println!(
                "{label}: mean CPU time {:.3} µs per solve ({n} solves)",
                (end - start) as f64 / n as f64 / 1e3
            );
        }
    }
}

fn main() {
    let probs = instances(20_000);
    let mut solver = QpSolver::new();
    let mut clar = Vec::new();
    let mut closed = Vec::new();
    let mut solved = 0;
    for p in &probs {
        let t = Instant::now();
        let z = black_box(solver.solve_clarabel(black_box(p)));
        clar.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let c = black_box(solve_closed_form(black_box(p)));
        closed.push(t.elapsed().as_secs_f64());
        if c.is_some() && z.is_ok() {
            solved += 1;
        }
    }
    println!(
        "closed form applied on {solved} of {} instances",
        probs.len()
    );
    percentiles("qp_clarabel", clar);
    percentiles("qp_closed_form", closed);
    cpu_mean_us("qp_clarabel", probs.len(), |i| {
        black_box(solver.solve_clarabel(black_box(&probs[i]))).ok();
    });
    // 50 passes: schedstat only advances at scheduler ticks, too coarse for one pass
    cpu_mean_us("qp_closed_form", 50 * probs.len(), |i| {
        black_box(solve_closed_form(black_box(&probs[i % probs.len()])));
    });

    let mut c = Criterion::default().configure_from_args();
    let mut i = 0;
    c.bench_function("qp_clarabel_p99_under_50us", |b| {
        b.iter(|| {
            i = (i + 1) % probs.len();
            black_box(solver.solve_clarabel(black_box(&probs[i])))
        })
    });
    c.bench_function("qp_closed_form_p99_under_1us", |b| {
        b.iter(|| {
            i = (i + 1) % probs.len();
            black_box(solve_closed_form(black_box(&probs[i])))
        })
    });
    c.final_summary();
}
