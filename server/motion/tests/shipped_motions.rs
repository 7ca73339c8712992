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
        // The autonomous field rolled out with the runtime's tracker keeps the demos' mean
        // pace, so against demo 0 its timed RMS is mostly timing (3-46 mm, specs/motions/
        // README.md); the 5 mm bound on it was met by a roll-out with a clock at demo 0's own
        // rate (before issue 13). The timing-free DTW of the same roll-out holds it instead.
        assert!(
            report.per_demo[0].dtw_m < 6e-3,
            "{name}: roll-out DTW against demo 0 {:?}",
            report.per_demo.iter().map(|f| f.dtw_m).collect::<Vec<_>>()
        );
        assert!(report.train_seconds < 30.0);
    }
}

/// Every shipped motion, loaded from its file, is tracked by the planner from its start: after
/// the mixing ramp the behaviour is true on ≥ 95 % of ticks, the robot stays within 1 cm of
/// the reference at its phase, and the open stroke reports completion once.
#[test]
fn shipped_motions_are_tracked_by_the_planner() {
    use nalgebra::Vector3;
    use rtlplan_motion::planner::Events;
    use rtlplan_motion::{
        MotionBehaviour, MotionKind, MotionLibrary, MotionPlanner, PlannerParams, Scene,
    };
    let motions: Vec<_> = ALL_PATTERNS
        .iter()
        .map(|p| model_file::load(&motions_dir().join(format!("{}.json", p.name()))).unwrap())
        .collect();
    let lib = MotionLibrary::new(motions, PlannerParams::default()).unwrap();
    for (id, m) in lib.motions().iter().enumerate() {
        let mut planner = MotionPlanner::new();
        let mut x: Vector3<f64> = m.reference(0.0).pos_m;
        let ticks = (1.2 * m.period_s / 1e-3) as usize;
        let (mut true_ticks, mut counted, mut completions) = (0, 0, 0);
        let mut worst: f64 = 0.0;
        for k in 0..ticks {
            let out = planner
                .step(
                    &lib,
                    MotionBehaviour::Track(id),
                    x,
                    k as f64 * 1e-3,
                    &Scene::default(),
                )
                .unwrap();
            if out.events.contains(Events::COMPLETED) {
                completions += 1;
            }
            if k as f64 * 1e-3 > 1.0 {
                counted += 1;
                true_ticks += out.truth as usize;
                worst = worst.max((m.reference(out.phase).pos_m - x).norm());
            }
            x += out.xdot_ref_mps * 1e-3;
        }
        assert!(
            true_ticks as f64 >= 0.95 * counted as f64,
            "{}: true on {true_ticks}/{counted} ticks",
            m.name
        );
        assert!(
            worst < 0.01,
            "{}: {:.1} mm from the reference",
            m.name,
            worst * 1e3
        );
        if m.kind == MotionKind::Open {
            assert_eq!(completions, 1, "{}: completion events", m.name);
        }
    }
}
