//! Malformed input never panics: arbitrary text through the CSV and model-file readers, and
//! arbitrary (finite or not) numbers through the QP and the planner.

use nalgebra::{Vector3, Vector4};
use proptest::prelude::*;
use rtlplan_motion::qp::{QpProblem, QpSolver};
use rtlplan_motion::{
    MotionBehaviour, MotionLibrary, MotionPlanner, PlannerParams, Scene, Sphere, model_file,
    parse_demos_csv,
};

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn csv_reader_never_panics(text in "(demo_index,t,x,y,z\n)?([0-9a-z.,\\-\n ]{0,200})") {
        let _ = parse_demos_csv(&text, "p.csv");
    }

    #[test]
    fn model_reader_never_panics(text in "\\{[ -~]{0,200}\\}") {
        let _ = model_file::from_json(&text, "m.json");
    }

    #[test]
    fn qp_result_is_always_finite(rows in proptest::collection::vec((any::<f64>(), -1e3f64..1e3, -1e3f64..1e3, -1e3f64..1e3), 0..12), w in any::<f64>()) {
        let mut p = QpProblem::new(w);
        for (b, a0, a1, a2) in rows {
            p.push(Vector4::new(a0, a1, a2, -1.0), b);
        }
        let s = QpSolver::new().solve(&p);
        prop_assert!(s.v.iter().all(|x| x.is_finite()) && s.eta.is_finite());
    }

    #[test]
    fn planner_output_is_finite_or_an_error(x in proptest::array::uniform3(-2.0f64..2.0), c in proptest::array::uniform3(-2.0f64..2.0), r in -0.5f64..0.5, target in proptest::array::uniform3(-2.0f64..2.0)) {
        let lib = MotionLibrary::new(vec![], PlannerParams::default()).unwrap();
        let spheres = [Sphere { centre_m: Vector3::from(c), radius_m: r, velocity_mps: Vector3::zeros() }];
        let scene = Scene { spheres: &spheres, ..Scene::default() };
        let mut planner = MotionPlanner::new();
        for k in 0..20 {
            match planner.step(&lib, MotionBehaviour::Reach { target_m: Vector3::from(target), drift: None }, Vector3::from(x), k as f64 * 1e-3, &scene) {
                Ok(out) => prop_assert!(out.xdot_ref_mps.iter().all(|v| v.is_finite()) && out.xdot_ref_mps.norm() <= 1.7 + 1e-9 || out.events.contains(rtlplan_motion::Events::LIMIT_YIELDED_TO_SAFETY)),
                Err(_) => prop_assert!(r <= 0.0),
            }
        }
    }
}
