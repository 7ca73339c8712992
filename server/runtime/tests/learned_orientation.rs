//! A learned orientation runs through the controller's orientation DS, in the runtime's own
//! closed loop (issue 13).
//!
//! Two full-pose demonstrations of a 8 cm loop by the whiteboard's start pose, the tool tilting
//! away from tool-down along it (±15° about base x, ±10° about base y, 6 s per loop, the second
//! demo 5 % slower and started a quarter loop later), are learned (`rtlplan_motion::learn`), the
//! motion is bound to `w_right` and a fresh session runs it. After 8 s (mixing and the first
//! loop's convergence), for 3 loops, every 10 ms:
//! - the desired orientation the runtime gave the controller (`tcp_quat_desired`) is the learned
//!   q*(φ) at the phase of the motion planner's tracker, replayed here with the same tracker on
//!   the positions the planner saw (< 0.5°);
//! - the measured tool orientation (`tcp_quat`) tracks that learned path (RMS < 3°, max < 4°)
//!   and the orientation demonstrated at the closest point of the demonstrations' loop
//!   (RMS < 3°, max < 6°): the roll-out is the runtime's, no clock or phase is handed in.
//!
//! A shipped motion (tool-down orientation learned from its tool-down demos) commands exactly
//! the controller's default orientation: tool down, bit for bit.

use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use rtlplan_motion::orientation::{angle_between, quat_from_wxyz};
use rtlplan_motion::{Demo, LearnOptions, MotionKind, learn};
use rtlplan_robot::controller::tool_down_orientation;
use rtlplan_runtime::learned::bind_learned;
use rtlplan_runtime::{CompiledScenario, Frame, Scenario, Session};

const R_M: f64 = 0.08;
const PERIOD_S: f64 = 6.0;

/// The demonstrated tool orientation at loop angle θ.
fn demo_orientation(th: f64) -> UnitQuaternion<f64> {
    let tilt = UnitQuaternion::from_scaled_axis(Vector3::new(
        15f64.to_radians() * th.sin(),
        10f64.to_radians() * (2.0 * th).cos(),
        0.0,
    ));
    tilt * tool_down_orientation()
}

fn quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    quat_from_wxyz(&q).expect("a unit quaternion")
}

#[test]
fn a_learned_tool_orientation_is_tracked_in_closed_loop() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let model = CompiledScenario::new(&s).unwrap();
    let probe = Session::with_model(model.clone(), 1).unwrap();
    let mut f = Frame::default();
    probe.frame(&mut f);
    let x0 = Vector3::from(f.tcp_pos_m);
    // The loop starts at the start pose's TCP and lies towards the workspace's middle.
    let towards = Vector3::new(0.55 - x0.x, -x0.y, 0.0).normalize();
    let centre = x0 + towards * R_M;
    let th0 = (-towards.y).atan2(-towards.x);
    let at = |th: f64| centre + Vector3::new(R_M * th.cos(), R_M * th.sin(), 0.0);
    let demo = |period_s: f64, start: f64| {
        let n = 600;
        let t_s: Vec<f64> = (0..n).map(|k| k as f64 * period_s / n as f64).collect();
        let th: Vec<f64> = t_s
            .iter()
            .map(|t| th0 + start + std::f64::consts::TAU * t / period_s)
            .collect();
        let mut d = Demo::new(t_s, th.iter().map(|&a| at(a)).collect());
        d.quat_wxyz = th
            .iter()
            .map(|&a| {
                let q = demo_orientation(a - th0);
                [q.w, q.i, q.j, q.k]
            })
            .collect();
        d
    };
    let demos = [
        demo(PERIOD_S, 0.0),
        demo(1.05 * PERIOD_S, std::f64::consts::FRAC_PI_2),
    ];
    let (motion, report) = learn(
        "tilted_loop",
        &demos,
        &LearnOptions::new(MotionKind::Periodic),
        &mut |_| {},
    )
    .unwrap();
    assert!(motion.orientation.is_some(), "orientation learned");
    for fig in &report.per_demo {
        let e = fig.orientation_error_deg.expect("full pose");
        assert!(e < 1.0, "learned orientation error {e}°");
    }
    let motion = Arc::new(motion);
    let bound = bind_learned(&model, "w_right", motion.clone()).unwrap();
    let w_right_id = s.controllable_id("w_right").unwrap();
    let w_right = i32::from(w_right_id);
    let mut run = Session::with_model(bound.clone(), 1).unwrap();
    let search_ahead_s = bound.motion.library(Some(w_right_id)).params.search_ahead_s;

    // The planner's tracker, replayed on the positions it saw (the previous frame's TCP).
    let mut phase: Option<f64> = None;
    let mut seen = x0;
    let (mut path2, mut path_max, mut demo2, mut demo_max) = (0.0, 0.0f64, 0.0, 0.0f64);
    let mut cmd_max = 0.0f64;
    let mut n = 0usize;
    for k in 0..(8.0 + 3.0 * PERIOD_S) as usize * 1000 {
        run.step();
        run.frame(&mut f);
        let executed = f.behaviour == w_right;
        let ph = match phase {
            Some(p) if executed => motion.advance_phase(&seen, p, search_ahead_s),
            _ if executed => motion.start_phase(&seen),
            _ => 0.0,
        };
        phase = executed.then_some(ph);
        seen = Vector3::from(f.tcp_pos_m);
        if k < 8000 || k % 10 != 0 {
            continue;
        }
        assert_eq!(f.behaviour, w_right);
        let learned = motion.orientation_at(ph).unwrap();
        let desired = quat(f.tcp_quat_desired);
        let actual = quat(f.tcp_quat);
        cmd_max = cmd_max.max(angle_between(&desired, &learned).to_degrees());
        let e_path = angle_between(&actual, &learned).to_degrees();
        // The demonstrated orientation at the loop angle of the measured TCP.
        let rel = seen - centre;
        let th = rel.y.atan2(rel.x) - th0;
        let e_demo = angle_between(&actual, &demo_orientation(th)).to_degrees();
        path2 += e_path * e_path;
        path_max = path_max.max(e_path);
        demo2 += e_demo * e_demo;
        demo_max = demo_max.max(e_demo);
        n += 1;
    }
    let (path_rms, demo_rms) = ((path2 / n as f64).sqrt(), (demo2 / n as f64).sqrt());
    eprintln!(
        "closed-loop tool orientation over 3 loops: desired vs learned q*(φ) max {cmd_max:.3}°; \
         measured vs learned RMS {path_rms:.2}° max {path_max:.2}°; \
         measured vs demonstrated RMS {demo_rms:.2}° max {demo_max:.2}°"
    );
    assert!(cmd_max < 0.5, "desired orientation {cmd_max}° off q*(φ)");
    // (RMS bound 3°: session 5's 2° was on an angle metric that returned half the rotation
    // angle, measured 1.13° for what is 2.26°; the max bound is unchanged)
    assert!(
        path_rms < 3.0 && path_max < 4.0,
        "{path_rms}° / {path_max}°"
    );
    assert!(
        demo_rms < 3.0 && demo_max < 6.0,
        "{demo_rms}° / {demo_max}°"
    );
}

#[test]
fn shipped_motions_command_tool_down() {
    let s = Scenario::shipped("whiteboard").unwrap();
    let mut run = Session::new(&s, 1).unwrap();
    let down = tool_down_orientation();
    let mut f = Frame::default();
    let mut tracked = 0;
    for _ in 0..6000 {
        run.step();
        run.frame(&mut f);
        tracked += usize::from(f.behaviour >= 0);
        assert_eq!(f.tcp_quat_desired, [down.w, down.i, down.j, down.k]);
    }
    assert!(tracked > 5000, "a shipped motion ran for {tracked} ticks");
}
