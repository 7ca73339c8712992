//! One tick of the learned autonomous field as the runtime evaluates it (phase tracker +
//! field, `LearnedMotion::track`) and the learned orientation at that phase, on the shipped
//! wipe_left motion, moving along a roll-out so the phase search does its real work.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::Criterion;
use rtlplan_motion::model_file;
use rtlplan_motion::motion::{DEFAULT_SEARCH_AHEAD_S, ROLLOUT_TICK_S};

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../specs/motions");
    let m = model_file::load(&dir.join("wipe_left.json")).unwrap();
    let mut c = Criterion::default().configure_from_args();
    let mut x = m.reference(0.0).pos_m;
    let mut phase = m.start_phase(&x);
    c.bench_function("field_track_tick", |b| {
        b.iter(|| {
            let f = m.track(black_box(&x), &mut phase, DEFAULT_SEARCH_AHEAD_S);
            x += f.velocity_mps * ROLLOUT_TICK_S;
            black_box(f)
        })
    });
    c.bench_function("field_orientation_at", |b| {
        b.iter(|| black_box(m.orientation_at(black_box(phase))))
    });
    c.final_summary();
}
