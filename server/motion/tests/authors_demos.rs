//! The learned DS of each of the authors' five demonstration files: position RMS of the
//! autonomous field rolled out from the demo start (the runtime's tracker, no clock: see
//! `LearnedMotion::rollout`) under issue 13's 5 mm goal and below the authors' own Neural ODEs
//! on the same protocol (../shared/data/README.md: right 8.3, left 8.1, legs 6.6, hands 13.5,
//! back 7.0 mm), and the timing-free shape within 2 mm. Measured: right 3.22, left 1.26, legs
//! 2.35, hands 1.69, back 0.27 mm (`rtlplan learn <file> --periodic|--open`, right with demo
//! 0's rows only). Left and hands were 5.84 / 6.18 mm until a loop's phase used its period
//! (`learn::loop_period_s`: a recorded loop that stops short of its start is put on
//! (t − t₀)/period, not (t − t₀)/duration), so the fit no longer closes the gap at the start.

use std::path::PathBuf;

use rtlplan_motion::{LearnOptions, MotionKind, learn, read_demos_csv};

/// The authors' demonstrations folder, or None when the reference data is absent (skip).
fn demos_dir() -> Option<PathBuf> {
    rtlplan_testdata::path("demos")
}

/// The authors' protocol (AUTHORS-IMPLEMENTATION §3.4): one model per file, learned from
/// and rolled out against demonstration 0 (the only one their NODEs were trained on).
/// None: the reference data is absent (the test skips).
fn check(file: &str, kind: MotionKind, authors_mm: f64) -> Option<Vec<f64>> {
    let mut demos = read_demos_csv(&demos_dir()?.join(file)).unwrap();
    demos.truncate(1);
    let (_, report) = learn(file, &demos, &LearnOptions::new(kind), &mut |line| {
        eprintln!("{line}")
    })
    .unwrap();
    eprintln!(
        "{file}: rms {:?} mm, fit {:.2} mm, {:.2} s",
        report.rms_m.iter().map(|r| r * 1e3).collect::<Vec<_>>(),
        report.fit_rms_m * 1e3,
        report.train_seconds
    );
    for (d, rms) in report.rms_m.iter().enumerate() {
        assert!(
            *rms < 5e-3,
            "{file} demo {d}: roll-out RMS {:.2} mm ≥ the 5 mm goal",
            rms * 1e3
        );
        assert!(
            *rms < authors_mm * 1e-3,
            "{file} demo {d}: roll-out RMS {:.2} mm ≥ the authors' {authors_mm} mm",
            rms * 1e3
        );
    }
    for (d, f) in report.per_demo.iter().enumerate() {
        assert!(
            f.shape_rms_m < 2e-3,
            "{file} demo {d}: shape RMS {:.2} mm",
            f.shape_rms_m * 1e3
        );
    }
    Some(report.rms_m)
}

#[test]
fn wiping_right_below_the_authors_nodes() {
    check("wiping_right.csv", MotionKind::Periodic, 8.3);
}
#[test]
fn wiping_left_below_the_authors_nodes() {
    check("wiping_left.csv", MotionKind::Periodic, 8.1);
}
#[test]
fn wiping_legs_below_the_authors_nodes() {
    check("wiping_legs.csv", MotionKind::Periodic, 6.6);
}
#[test]
fn wiping_hands_below_the_authors_nodes() {
    check("wiping_hands.csv", MotionKind::Periodic, 13.5);
}
#[test]
fn wiping_back_below_the_authors_nodes() {
    check("wiping_back.csv", MotionKind::Open, 7.0);
}

/// Both right-board demonstrations in one model: they differ by 23.5 mm path RMS (58 mm at
/// worst), so one cycle cannot pass within 5 mm of both; the phase-aligned fit must still sit
/// between them (spatial residual well under the spread) and train fast.
#[test]
fn wiping_right_two_demos_fit_between_them() {
    let Some(dir) = demos_dir() else {
        return;
    };
    let demos = read_demos_csv(&dir.join("wiping_right.csv")).unwrap();
    assert_eq!(demos.len(), 2);
    let (_, report) = learn(
        "right2",
        &demos,
        &LearnOptions::new(MotionKind::Periodic),
        &mut |_| {},
    )
    .unwrap();
    eprintln!(
        "two-demo model: fit {:.2} mm, rms {:?}",
        report.fit_rms_m * 1e3,
        report.rms_m
    );
    assert!(
        report.fit_rms_m < 0.015,
        "aligned fit residual {:.1} mm",
        report.fit_rms_m * 1e3
    );
    // timed RMS at the two demos' mean pace is mostly timing (45.7 / 86.8 mm); the 15 mm
    // bound held for a roll-out with a clock at demo 0's rate (before issue 13): the
    // timing-free DTW of the autonomous roll-out holds it now
    assert!(
        report.per_demo[0].dtw_m < 0.015,
        "DTW {:.1} mm",
        report.per_demo[0].dtw_m * 1e3
    );
    assert!(report.train_seconds < 30.0);
}
