//! The learned motion is one autonomous field, measured as the runtime runs it: the learner's
//! roll-out and the motion planner's Track behaviour give the same phase, target and velocity
//! tick by tick; the field converges to the loop (periodic) or the goal (open) from 1 000
//! random starts in the workspace; a push off the loop is recovered within one period.

mod common;

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rtlplan_motion::generate::{Pattern, generate};
use rtlplan_motion::motion::{DEFAULT_SEARCH_AHEAD_S, ROLLOUT_TICK_S};
use rtlplan_motion::{
    LearnOptions, LearnedMotion, MotionBehaviour, MotionKind, MotionLibrary, MotionPlanner,
    PlannerParams, Scene, learn,
};

fn stroke() -> LearnedMotion {
    let demos = generate(Pattern::WipeBack, 3, 7).unwrap();
    learn(
        "stroke",
        &demos,
        &LearnOptions::new(MotionKind::Open),
        &mut |_| {},
    )
    .unwrap()
    .0
}

fn ellipse() -> LearnedMotion {
    common::ellipse_motion("loop", Vector3::new(0.45, -0.28, 0.02), 0.12, 0.16, 4.0)
}

/// Feeding the roll-out's own states to the planner reproduces its phase and (after the
/// mixing ramp, with no safety row active) its velocity: the learner measures the field the
/// runtime commands, not a re-implementation of it.
#[test]
fn learner_rollout_is_the_runtime_field() {
    for motion in [ellipse(), stroke()] {
        let params = PlannerParams::default();
        assert_eq!(params.search_ahead_s, DEFAULT_SEARCH_AHEAD_S);
        let lib = MotionLibrary::new(vec![motion.clone()], params).unwrap();
        let m = lib.motion(0).unwrap();
        // start 2 cm off the reference, so contraction and phase search both matter
        let x0 = m.reference(0.1).pos_m + Vector3::new(0.02, -0.01, 0.005);
        let n = (1.5 * m.period_s / ROLLOUT_TICK_S) as usize;
        let times: Vec<f64> = (0..=n).map(|k| k as f64 * ROLLOUT_TICK_S).collect();
        let roll = m.rollout(x0, &times, DEFAULT_SEARCH_AHEAD_S);
        let mut planner = MotionPlanner::new();
        let mut worst_v: f64 = 0.0;
        let mut worst_phase: f64 = 0.0;
        for k in 0..n {
            let (x, phase) = roll[k];
            let out = planner
                .step(
                    &lib,
                    MotionBehaviour::Track(0),
                    x,
                    times[k],
                    &Scene::default(),
                )
                .unwrap();
            // the roll-out's phase at sample k is the tracker's after its last tick, i.e. the
            // planner's phase of the previous tick; compare the next tick's
            let (x_next, phase_next) = roll[k + 1];
            let dphase = (out.phase - phase_next).abs();
            let dphase = dphase.min(1.0 - dphase);
            if k > 0 {
                worst_phase = worst_phase.max(dphase);
            }
            let _ = phase;
            if times[k] > params.mix_duration_s + 0.01 {
                let v = (x_next - x) / ROLLOUT_TICK_S;
                worst_v = worst_v.max((out.xdot_ref_mps - v).norm());
            }
        }
        assert!(
            worst_phase < 1e-12,
            "{}: planner and roll-out phases differ by {worst_phase}",
            m.name
        );
        assert!(
            worst_v < 1e-9,
            "{}: planner and roll-out velocities differ by {worst_v} m/s",
            m.name
        );
    }
}

fn random_start(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let w = common::workspace();
    Vector3::new(
        rng.random_range(w.min_m.x..w.max_m.x),
        rng.random_range(w.min_m.y..w.max_m.y),
        rng.random_range(w.min_m.z..w.max_m.z),
    )
}

/// 1 000 random starts in the workspace: the loop's roll-out ends within 1 mm of the loop
/// and the stroke's within 1 mm of its goal.
#[test]
fn converges_from_a_thousand_random_starts() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for motion in [ellipse(), stroke()] {
        let goal = motion.reference(1.0).pos_m;
        let mut worst: f64 = 0.0;
        for _ in 0..500 {
            let x0 = random_start(&mut rng);
            // saturated pull (0.25 m/s) over the distance, then the exponential tail
            let d = (x0 - motion.reference(motion.project_global(&x0)).pos_m).norm();
            let horizon = d / 0.25 + 1.5 + motion.period_s;
            let roll = motion.rollout(x0, &[0.0, horizon], DEFAULT_SEARCH_AHEAD_S);
            let (x, _) = roll[1];
            let err = match motion.kind {
                MotionKind::Periodic => {
                    (motion.reference(motion.project_global(&x)).pos_m - x).norm()
                }
                MotionKind::Open => (goal - x).norm(),
            };
            assert!(
                err.is_finite() && err < 1e-3,
                "{}: from {x0:?} still {:.2} mm off after {horizon:.1} s",
                motion.name,
                err * 1e3
            );
            worst = worst.max(err);
        }
        eprintln!("{}: worst final error {:.3} mm", motion.name, worst * 1e3);
    }
}

/// On the loop, a 5 cm push at half a period is recovered (within 1 mm of the reference at
/// the tracked phase, and staying there) before one period has passed.
#[test]
fn recovers_from_a_push_within_one_period() {
    let m = ellipse();
    let mut x = m.reference(0.0).pos_m;
    let mut phase = m.start_phase(&x);
    let ticks = |s: f64| (s / ROLLOUT_TICK_S) as usize;
    for _ in 0..ticks(0.5 * m.period_s) {
        let f = m.track(&x, &mut phase, DEFAULT_SEARCH_AHEAD_S);
        x += f.velocity_mps * ROLLOUT_TICK_S;
    }
    x += Vector3::new(0.03, 0.04, 0.0);
    let mut recovered_at = None;
    for k in 0..ticks(2.0 * m.period_s) {
        let f = m.track(&x, &mut phase, DEFAULT_SEARCH_AHEAD_S);
        x += f.velocity_mps * ROLLOUT_TICK_S;
        let off = (m.reference(phase).pos_m - x).norm();
        match (off < 1e-3, recovered_at) {
            (true, None) => recovered_at = Some(k),
            (false, Some(_)) => recovered_at = None,
            _ => {}
        }
    }
    let k = recovered_at.expect("never settled on the loop");
    let t = k as f64 * ROLLOUT_TICK_S;
    eprintln!("recovered in {t:.2} s (period {:.1} s)", m.period_s);
    assert!(t < m.period_s, "recovered only after {t:.2} s");
}
