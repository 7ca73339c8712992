//! The learned DS of each of the authors' five demonstration files: roll-out position RMS
//! from the demo start, with the demo's timing, under 5 mm against every demonstration.

use std::path::PathBuf;

use rtlplan_motion::{LearnOptions, MotionKind, learn, read_demos_csv};

/// The authors' demonstrations folder, or None when the reference data is absent (skip).
fn demos_dir() -> Option<PathBuf> {
    rtlplan_testdata::path("demos")
}

/// The authors' protocol (AUTHORS-IMPLEMENTATION §3.4): one model per file, learned from
/// and rolled out against demonstration 0 (the only one their NODEs were trained on).
/// None: the reference data is absent (the test skips).
fn check(file: &str, kind: MotionKind) -> Option<Vec<f64>> {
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
            "{file} demo {d}: roll-out RMS {:.2} mm ≥ 5 mm",
            rms * 1e3
        );
    }
    Some(report.rms_m)
}

#[test]
fn wiping_right_under_5mm() {
    check("wiping_right.csv", MotionKind::Periodic);
}
#[test]
fn wiping_left_under_5mm() {
    check("wiping_left.csv", MotionKind::Periodic);
}
#[test]
fn wiping_legs_under_5mm() {
    check("wiping_legs.csv", MotionKind::Periodic);
}
#[test]
fn wiping_hands_under_5mm() {
    check("wiping_hands.csv", MotionKind::Periodic);
}
#[test]
fn wiping_back_under_5mm() {
    check("wiping_back.csv", MotionKind::Open);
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
    assert!(report.rms_m[0] < 0.015);
    assert!(report.train_seconds < 30.0);
}
