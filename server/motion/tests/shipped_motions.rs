//! The shipped motions in specs/motions: they load, their demonstrations are exactly what
//! the seeded generator produces, and re-learning reproduces the models.

use std::path::PathBuf;

use rtlplan_motion::generate::{ALL_PATTERNS, generate};
use rtlplan_motion::{LearnOptions, learn, model_file, read_demos_csv, write_demos_csv};

fn motions_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../specs/motions")
}

#[test]
fn shipped_demos_and_models_are_reproducible() {
    for pattern in ALL_PATTERNS {
        let name = pattern.name();
        let csv = motions_dir().join(format!("{name}.csv"));
        let text =
            std::fs::read_to_string(&csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
        let regenerated = write_demos_csv(&generate(pattern, 3, 1).unwrap());
        assert!(
            text == regenerated,
            "{name}.csv differs from `--generate {name} --seed 1` (run specs/motions/regenerate.sh)"
        );
        let shipped = model_file::load(&motions_dir().join(format!("{name}.json"))).unwrap();
        assert_eq!(shipped.kind, pattern.kind());
        let demos = read_demos_csv(&csv).unwrap();
        let (relearned, report) = learn(
            name,
            &demos,
            &LearnOptions::new(pattern.kind()),
            &mut |_| {},
        )
        .unwrap();
        for (a, b) in shipped
            .curve
            .coefficients
            .iter()
            .zip(&relearned.curve.coefficients)
        {
            assert!(
                (0..3).all(|i| (a[i] - b[i]).abs() < 1e-9),
                "{name}: re-learned coefficients differ"
            );
        }
        assert!(
            report.path_rms_m.iter().all(|&r| r < 5e-3),
            "{name}: shape RMS {:?}",
            report.path_rms_m
        );
        assert!(
            report.rms_m[0] < 5e-3,
            "{name}: roll-out RMS against demo 0 {:?}",
            report.rms_m
        );
        assert!(report.train_seconds < 30.0);
    }
}
