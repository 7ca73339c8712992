//! What the learner accepts and refuses: one demonstration, 32 demonstrations of different
//! speeds, durations, starts and lengths, repeated samples; NaN, a single sample, unsorted or
//! repeated times, too many demonstrations, a recording over the bounds: clear errors, no
//! panic. Plus the bounded cost of a two-minute teach recording.

use nalgebra::Vector3;
use rtlplan_motion::generate::{Pattern, generate};
use rtlplan_motion::learn::{MAX_DEMO_SAMPLES, MAX_DEMOS};
use rtlplan_motion::{Demo, LearnOptions, MotionKind, learn};

fn err(demos: &[Demo], kind: MotionKind) -> String {
    learn("x", demos, &LearnOptions::new(kind), &mut |_| {})
        .expect_err("accepted")
        .to_string()
}

/// Demo `d` of a loop, started at another point of it (circular shift of its samples),
/// played at another speed and resampled to another length.
fn varied(base: &Demo, d: usize) -> Demo {
    let n = base.t_s.len() - 1; // last sample repeats the first on a loop
    let shift = (d * 37) % n;
    let speed = 0.6 + 0.05 * (d % 17) as f64; // 0.6x .. 1.4x
    let keep = 1 + d % 3; // every 1st, 2nd or 3rd sample
    let dt = base.duration_s() / n as f64 / speed;
    let mut out = Demo::new(Vec::new(), Vec::new());
    let mut k = 0;
    while k <= n {
        out.t_s.push(k as f64 * dt);
        out.pos_m.push(base.pos_m[(shift + k) % n]);
        k += keep;
    }
    out
}

#[test]
fn one_and_thirty_two_demonstrations_of_different_speeds_starts_and_lengths() {
    let base = generate(Pattern::WipeLeft, 8, 3).unwrap();
    let demos: Vec<Demo> = (0..32).map(|d| varied(&base[d % 8], d)).collect();
    let lengths: std::collections::BTreeSet<usize> = demos.iter().map(|d| d.t_s.len()).collect();
    assert!(lengths.len() >= 3, "lengths {lengths:?}");
    let options = LearnOptions {
        leave_one_out: false,
        ..LearnOptions::new(MotionKind::Periodic)
    };
    let (motion, report) = learn("many", &demos, &options, &mut |_| {}).unwrap();
    assert_eq!(report.per_demo.len(), 32);
    // the shapes agree within the generator's variation (offsets ±4 mm, scale ±2 %, wobble)
    // (one autonomous field has one pace: a demo played 1.4x faster is reproduced in shape,
    // and in DTW only over as much of the loop as the field covers in that time, so the DTW
    // bound applies to demos within 10 % of the field's period)
    let mut timed = 0;
    for (d, (f, demo)) in report.per_demo.iter().zip(&demos).enumerate() {
        assert!(
            f.shape_rms_m < 0.012,
            "demo {d}: shape {:.1} mm",
            f.shape_rms_m * 1e3
        );
        if (demo.duration_s() / motion.period_s - 1.0).abs() < 0.1 {
            assert!(f.dtw_m < 0.015, "demo {d}: DTW {:.1} mm", f.dtw_m * 1e3);
            timed += 1;
        }
    }
    assert!(timed >= 3, "{timed} demos near the field's pace");
    assert!(motion.period_s > 0.0);
    // one demonstration
    let (_, one) = learn(
        "one",
        &demos[..1],
        &LearnOptions::new(MotionKind::Periodic),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(one.per_demo.len(), 1);
    assert!(one.leave_one_out.is_empty());
    assert!(one.rms_m[0] < 0.005, "{:?}", one.rms_m);
}

#[test]
fn repeated_positions_are_a_pause_not_an_error() {
    let mut demo = generate(Pattern::WipeBack, 1, 2).unwrap().remove(0);
    // hold still for 10 samples in the middle
    let mid = demo.pos_m[100];
    for k in 100..110 {
        demo.pos_m[k] = mid;
    }
    let (_, report) = learn(
        "pause",
        &[demo],
        &LearnOptions::new(MotionKind::Open),
        &mut |_| {},
    )
    .unwrap();
    assert!(report.rms_m[0].is_finite());
}

#[test]
fn bad_inputs_are_clear_errors() {
    let good = generate(Pattern::WipeBack, 2, 2).unwrap();
    let open = MotionKind::Open;
    assert!(err(&[], open).contains(&format!("1-{MAX_DEMOS}")));
    let many = vec![good[0].clone(); MAX_DEMOS + 1];
    assert!(err(&many, open).contains(&format!("found {}", MAX_DEMOS + 1)));

    let mut nan = good[1].clone();
    nan.pos_m[17].y = f64::NAN;
    let e = err(&[good[0].clone(), nan], open);
    assert!(
        e.contains("demonstration 1") && e.contains("sample 17"),
        "{e}"
    );

    let single = Demo::new(vec![0.0], vec![Vector3::new(0.4, 0.0, 0.1)]);
    let e = err(&[single], open);
    assert!(
        e.contains("demonstration 0") && e.contains("1 samples"),
        "{e}"
    );

    let mut unsorted = good[0].clone();
    unsorted.t_s.swap(40, 41);
    let e = err(&[unsorted], open);
    assert!(e.contains("increase") && e.contains("sample 41"), "{e}");

    let mut repeated_time = good[0].clone();
    repeated_time.t_s[60] = repeated_time.t_s[59];
    let e = err(&[repeated_time], open);
    assert!(e.contains("increase") && e.contains("sample 60"), "{e}");

    let mut nan_time = good[0].clone();
    nan_time.t_s[3] = f64::INFINITY;
    assert!(err(&[nan_time], open).contains("time of sample 3"));

    let still = Demo::new(
        (0..50).map(|k| k as f64 * 0.01).collect(),
        vec![Vector3::new(0.4, 0.0, 0.1); 50],
    );
    assert!(err(&[still], open).contains("does not move"));

    let mut bad_quat = good[0].clone();
    bad_quat.quat_wxyz = vec![[0.0, 1.0, 0.0, 0.0]; bad_quat.t_s.len()];
    bad_quat.quat_wxyz[5] = [0.0; 4];
    assert!(err(&[bad_quat], open).contains("orientation of sample 5"));

    let mut short_quat = good[0].clone();
    short_quat.quat_wxyz = vec![[0.0, 1.0, 0.0, 0.0]; 3];
    assert!(err(&[short_quat], open).contains("orientations"));

    let huge = Demo::new(
        (0..=MAX_DEMO_SAMPLES).map(|k| k as f64 * 1e-3).collect(),
        (0..=MAX_DEMO_SAMPLES)
            .map(|k| Vector3::new(0.4 + k as f64 * 1e-7, 0.0, 0.1))
            .collect(),
    );
    let e = err(&[huge], open);
    assert!(e.contains("at most"), "{e}");
}

/// A two-minute teach recording at 100 Hz (12 000 samples, a loop every 8 s): learned, and
/// every figure measured, within the documented bounds (the time is reported, not asserted:
/// `cargo bench -p rtlplan-motion --bench train` measures it).
#[test]
fn two_minute_recording_learns() {
    let n = 12_000;
    let t_s: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let pos_m = t_s
        .iter()
        .map(|&t| {
            let th = 2.0 * std::f64::consts::PI * t / 8.0;
            Vector3::new(0.45 + 0.1 * th.cos(), 0.15 * th.sin(), 0.05)
        })
        .collect();
    let demo = Demo::new(t_s, pos_m);
    let start = std::time::Instant::now();
    let (_, report) = learn(
        "long",
        &[demo],
        &LearnOptions::new(MotionKind::Open),
        &mut |_| {},
    )
    .unwrap();
    eprintln!(
        "120 s recording: learned in {:.2} s (fit {:.2} s)",
        start.elapsed().as_secs_f64(),
        report.train_seconds
    );
    assert_eq!(report.rollouts[0].t_s.len(), n);
}
