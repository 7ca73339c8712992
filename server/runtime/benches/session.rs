//! Batch-mode speed of the whole diagram: a 60 s whiteboard run (Fig. 6 timeline up to 60 s)
//! on one core. The real-time factor is 60 s divided by the median time (goal ≥ 200×), and
//! one 1 ms tick of the whole diagram (budget: 1 ms for real time; goal ≤ 5 µs for 200×).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rtlplan_runtime::batch::{RunOptions, run};
use rtlplan_runtime::scenario::specs_dir;
use rtlplan_runtime::{CompiledScenario, Scenario, Session, Timeline};

fn whiteboard_60s(c: &mut Criterion) {
    let s = Scenario::shipped("whiteboard").expect("whiteboard");
    let m = CompiledScenario::new(&s).expect("compile");
    let t =
        Timeline::load(&specs_dir().join("timelines/whiteboard_fig6.toml"), &s).expect("timeline");
    let opts = RunOptions {
        duration_s: 60.0,
        seed: 1,
        record_trace: false,
        keep_notifications: false,
    };
    let out = run(&m, &t, &opts).expect("run");
    eprintln!("whiteboard 60 s: {}", out.summary.to_json_line());
    let sim = out.summary.sim_seconds;
    let mut g = c.benchmark_group("runtime");
    g.sample_size(10);
    g.bench_function("whiteboard_60s_batch_goal_200x_realtime", |b| {
        b.iter(|| black_box(run(&m, &t, &opts).expect("run").summary.verdict))
    });
    g.finish();

    // The machine is shared: wall-clock medians include time the thread waited for a core.
    // Also report the CPU time the run itself used (Linux: /proc/thread-self/schedstat, ns).
    let cpu_ns = || {
        std::fs::read_to_string("/proc/thread-self/schedstat")
            .ok()
            .and_then(|t| t.split_whitespace().next()?.parse::<u64>().ok())
    };
    let mut cpu_s = Vec::new();
    for _ in 0..5 {
        let (Some(a), w) = (cpu_ns(), std::time::Instant::now()) else {
            break;
        };
        black_box(run(&m, &t, &opts).expect("run").summary.verdict);
        let wall = w.elapsed().as_secs_f64();
        if let Some(b) = cpu_ns() {
            cpu_s.push(((b - a) as f64 * 1e-9, wall));
        }
    }
    cpu_s.sort_by(|a, b| a.0.total_cmp(&b.0));
    if let Some(&(cpu, wall)) = cpu_s.get(cpu_s.len() / 2) {
        eprintln!(
            "whiteboard {sim:.1} s simulated, median of {} runs: CPU {cpu:.3} s (real-time factor {:.0}x on CPU time), wall {wall:.3} s ({:.0}x)",
            cpu_s.len(),
            sim / cpu,
            sim / wall
        );
    }

    let mut session = Session::with_model(m.clone(), 1).expect("session");
    for _ in 0..2000 {
        session.step();
    }
    c.bench_function("session_step_1ms_tick_goal_5us", |b| {
        b.iter(|| {
            session.step();
            while session.poll_notification().is_some() {}
        })
    });
}

criterion_group!(benches, whiteboard_60s);
criterion_main!(benches);
