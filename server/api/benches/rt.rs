//! Hot paths of the server: per-tick statistics on the 1 kHz real-time thread, and the
//! once-per-publish frame serialisation of the bridge (60 Hz).

use criterion::{Criterion, criterion_group, criterion_main};
use rtlplan_api::rt::{LoopStats, Pace, Published, StatsAccumulator};
use rtlplan_api::wire::{Names, Plan, frame_json};
use rtlplan_runtime::Frame;

fn bench(c: &mut Criterion) {
    let mut acc = StatsAccumulator::default();
    let mut i = 0u64;
    c.bench_function("rt_stats_record_tick_1khz", |b| {
        b.iter(|| {
            i += 1;
            acc.record_tick((i % 997) as f64 * 0.7, 20.0, 1e-3);
            acc.advance_wall(1e-3);
        })
    });
    let p = Published {
        frame: Frame::default(),
        stats: LoopStats::default(),
        paused: false,
        pace: Pace::Times(1.0),
        generation: 0,
        faulted: false,
    };
    let names = Names {
        uncontrollable: ["left", "right", "stain", "eraser"]
            .map(String::from)
            .to_vec(),
        controllable: ["w_left", "w_right", "s_p", "w_stain", "e_p"]
            .map(String::from)
            .to_vec(),
        cbf: ["board", "table"].map(String::from).to_vec(),
    };
    let plan = Plan {
        prefix: vec![1, 2, 3],
        cycle: vec![3, 4],
        strategy_walk: false,
    };
    c.bench_function("bridge_frame_json_60hz", |b| {
        b.iter(|| frame_json(&p, 7, &names, &plan).to_string())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
