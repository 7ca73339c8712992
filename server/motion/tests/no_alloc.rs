//! The per-tick path allocates nothing (closed-form fast path; clarabel's own solve()
//! allocates a little internally): this thread's allocations (allocation-counter) around 4 000 planner
//! steps over every behaviour type (including a switch, mixing and the safety filter), on a
//! motion with a learned tool orientation (so every track tick also evaluates q*(φ)); and the
//! field's own tick (`track`) and `orientation_at` called directly.

mod common;

use nalgebra::Vector3;
use rtlplan_motion::curve::{Basis, Curve};
use rtlplan_motion::motion::{DEFAULT_SEARCH_AHEAD_S, ROLLOUT_TICK_S};
use rtlplan_motion::orientation::OrientationPath;
use rtlplan_motion::{
    CoverRegion, LearnedMotion, MotionBehaviour, MotionLibrary, MotionPlanner, PlannerParams,
    Scene, Sphere,
};

/// The test ellipse with a tool orientation tilting along it (tool down ⊗ exp(r(τ))).
fn oriented_ellipse() -> LearnedMotion {
    let mut r = vec![[0.0; 3]; 5];
    r[1] = [0.2, 0.0, 0.0];
    r[4] = [0.0, 0.1, 0.05];
    common::ellipse_motion("m", Vector3::new(0.45, -0.28, 0.02), 0.12, 0.16, 6.0).with_orientation(
        Some(OrientationPath {
            mean_wxyz: [0.0, 1.0, 0.0, 0.0],
            curve: Curve {
                basis: Basis::Fourier,
                coefficients: r,
            },
        }),
    )
}

fn run(planner: &mut MotionPlanner, lib: &MotionLibrary) -> u64 {
    let sphere = [Sphere {
        centre_m: Vector3::new(0.45, -0.2, 0.05),
        radius_m: 0.05,
        velocity_mps: Vector3::new(0.0, 0.01, 0.0),
    }];
    let scene = Scene {
        plane: Some(common::board_plane()),
        workspace: Some(common::workspace()),
        spheres: &sphere,
        clearance: None,
    };
    let behaviours = [
        MotionBehaviour::Track(0),
        MotionBehaviour::Reach {
            target_m: Vector3::new(0.5, 0.2, 0.05),
            drift: Some(0),
        },
        MotionBehaviour::Cover(CoverRegion {
            x_min_m: 0.4,
            x_max_m: 0.5,
            y_min_m: 0.1,
            y_max_m: 0.25,
            z_m: 0.02,
        }),
        MotionBehaviour::Hold,
    ];
    let mut x = lib.motion(0).unwrap().reference(0.0).pos_m;
    // warm-up tick outside the count (first use of the solver)
    planner.step(lib, behaviours[0], x, 0.0, &scene).unwrap();
    allocation_counter::measure(|| {
        for k in 1..4000 {
            let b = behaviours[k / 1000];
            let out = planner.step(lib, b, x, k as f64 * 1e-3, &scene).unwrap();
            x += out.xdot_ref_mps * 1e-3;
        }
    })
    .count_total
}

#[test]
fn planner_steps_allocate_nothing() {
    let lib = MotionLibrary::new(vec![oriented_ellipse()], PlannerParams::default()).unwrap();
    let mut planner = MotionPlanner::new();
    let n = run(&mut planner, &lib);
    assert_eq!(n, 0, "{n} allocations in 4 000 closed-form-path steps");
    let mut planner = MotionPlanner::new();
    planner.set_closed_form(false);
    let n = run(&mut planner, &lib);
    // clarabel's solve() itself allocates a little bookkeeping per call (not our code; the
    // data updates are in place); bound it so a regression on our side shows.
    eprintln!("clarabel-only path: {n} allocations in 4 000 steps");
    assert!(n <= 3 * 4000, "{n} allocations in 4 000 clarabel steps");
}

#[test]
fn the_field_tick_and_the_learned_orientation_allocate_nothing() {
    let m = oriented_ellipse();
    let mut x = m.reference(0.1).pos_m + Vector3::new(0.01, -0.005, 0.002);
    let mut phase = m.start_phase(&x);
    let mut tilt = 0.0;
    let n = allocation_counter::measure(|| {
        for _ in 0..4000 {
            let f = m.track(&x, &mut phase, DEFAULT_SEARCH_AHEAD_S);
            x += f.velocity_mps * ROLLOUT_TICK_S;
            tilt += m.orientation_at(phase).expect("learned").angle();
        }
    })
    .count_total;
    assert!(tilt > 0.0);
    assert_eq!(
        n, 0,
        "{n} allocations in 4 000 track + orientation_at calls"
    );
}
