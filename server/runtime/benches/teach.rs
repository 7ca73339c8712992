//! One 1 ms tick of the diagram in teach mode (a push every tick, recording at 100 Hz) and
//! the frame copy the real-time publisher makes: budget 1 ms for real time, goal ≤ 5 µs like a
//! normal tick. Also learning a motion from two recorded loops (off the real-time thread).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rtlplan_budget::Budget;
use rtlplan_runtime::learned::learn_from_recordings;
use rtlplan_runtime::teach::{MAX_RECORD_SAMPLES, RECORD_EVERY_TICKS, RecordedDemo};
use rtlplan_runtime::{EventKind, Frame, Scenario, Session};

fn teach(c: &mut Criterion) {
    let s = Scenario::shipped("whiteboard").expect("whiteboard");
    let mut session = Session::new(&s, 1).expect("session");
    for _ in 0..2000 {
        session.step();
    }
    session.set_teach_mode(true);
    session.start_recording().expect("record");
    while session.poll_notification().is_some() {}
    let mut frame = Frame::default();
    let mut k = 0u64;
    let restart = (MAX_RECORD_SAMPLES as u64 - 10) * RECORD_EVERY_TICKS;
    session.frame(&mut frame);
    let centre = [
        frame.tcp_pos_m[0] + 0.08,
        frame.tcp_pos_m[1],
        frame.tcp_pos_m[2],
    ];
    c.bench_function("session_step_teach_1ms_tick_goal_5us", |b| {
        b.iter(|| {
            k += 1;
            // A spring hand dragging the TCP round an 8 cm circle (4 s a loop), ≤ 20 N, so the
            // arm stays in its ordinary workspace however long the bench runs.
            let th = std::f64::consts::PI + std::f64::consts::TAU * k as f64 * 1e-3 / 4.0;
            let goal = [
                centre[0] + 0.08 * th.cos(),
                centre[1] + 0.08 * th.sin(),
                centre[2],
            ];
            let mut f = [0.0; 3];
            for (i, fi) in f.iter_mut().enumerate() {
                *fi = 400.0 * (goal[i] - frame.tcp_pos_m[i]) - 30.0 * frame.tcp_vel_mps[i];
            }
            let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            if n > 20.0 {
                f.iter_mut().for_each(|fi| *fi *= 20.0 / n);
            }
            session
                .apply(EventKind::Push {
                    force_n: f,
                    duration_s: 0.002,
                })
                .expect("push");
            session.step();
            session.take_frame(&mut frame);
            if k.is_multiple_of(restart) {
                // Keep the recorder filling, not saturated (outside the hot path's norm).
                black_box(session.stop_recording().expect("stop"));
                session.start_recording().expect("record");
            }
            black_box(&frame);
        })
    });

    // Two 4 s loops of an 8 cm circle at 100 Hz, as teach mode records them.
    let loop_demo = |phase: f64| {
        let n = 400;
        let t_s: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let pos_m: Vec<[f64; 3]> = t_s
            .iter()
            .map(|t| {
                let a = phase + std::f64::consts::TAU * t / 4.0;
                [0.5 + 0.08 * a.cos(), 0.2 + 0.08 * a.sin(), 0.06]
            })
            .collect();
        RecordedDemo {
            vel_mps: vec![[0.0; 3]; n],
            t_s,
            pos_m,
            quat_wxyz: Vec::new(),
            truncated: false,
        }
    };
    let demos = [loop_demo(0.0), loop_demo(0.01)];
    let mut g = c.benchmark_group("teach");
    g.sample_size(10);
    g.bench_function("learn_two_recorded_loops", |b| {
        b.iter(|| {
            black_box(
                learn_from_recordings("circle", &demos, None, &Budget::unlimited(), &mut |_, _| {})
                    .expect("learn"),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, teach);
criterion_main!(benches);
