//! Closed-loop acceptance of controller + simulator (issue 4): hold with ẋ_ref = 0, track a
//! circular ẋ_ref field, recover from a 30 N push, never exceed torque / torque-rate limits,
//! teach mode, gripper pick/drop/pick. Every tick checks the limits.

use nalgebra::Vector3;
use rtlplan_robot::{Command, GripperCommand, ObjectPhase, Robot, RobotConfig, Scene, Vector7};

const DT: f64 = 1e-3;
const TAU_MAX: [f64; 7] = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];

/// Limits monitor: commanded torque within ±τ_max, change ≤ 1 N·m per tick, motor torque
/// (incl. gravity) within ±τ_max.
#[derive(Default)]
struct Limits {
    prev: Option<Vector7>,
    max_rate_nm: f64,
    max_ratio: f64,
}

impl Limits {
    fn check(&mut self, r: &Robot) {
        let s = r.state();
        let tau = Vector7::from_column_slice(&s.tau_cmd_nm);
        for (i, &max) in TAU_MAX.iter().enumerate() {
            assert!(
                s.tau_cmd_nm[i].abs() <= max + 1e-12,
                "t={} joint {i} commanded {}",
                s.time_s,
                s.tau_cmd_nm[i]
            );
            assert!(
                s.tau_motor_nm[i].abs() <= max + 1e-12,
                "t={} joint {i} motor {}",
                s.time_s,
                s.tau_motor_nm[i]
            );
            self.max_ratio = self.max_ratio.max(s.tau_motor_nm[i].abs() / max);
        }
        let prev = self.prev.unwrap_or(Vector7::zeros());
        let rate = (tau - prev).amax();
        assert!(
            rate <= 1.0 + 1e-9,
            "t={} torque step {rate} N·m > 1 N·m per tick",
            s.time_s
        );
        self.max_rate_nm = self.max_rate_nm.max(rate);
        self.prev = Some(tau);
    }
}

fn robot_at(p: [f64; 3]) -> Robot {
    Robot::at_tcp_position(
        RobotConfig::default(),
        Scene::whiteboard(),
        &Vector3::from(p),
    )
    .unwrap()
}

/// Limit-cycle field around a horizontal circle (centre c, radius r, speed s).
fn circle_field(x: &Vector3<f64>, c: &Vector3<f64>, r: f64, s: f64) -> Vector3<f64> {
    let d = Vector3::new(x.x - c.x, x.y - c.y, 0.0);
    let rho = d.norm().max(1e-9);
    let radial = d / rho;
    let tangent = Vector3::z().cross(&radial);
    tangent * s + radial * (5.0 * (r - rho)) + Vector3::z() * (5.0 * (c.z - x.z))
}

fn circle_error(x: &Vector3<f64>, c: &Vector3<f64>, r: f64) -> f64 {
    let rho = ((x.x - c.x).powi(2) + (x.y - c.y).powi(2)).sqrt();
    ((rho - r).powi(2) + (x.z - c.z).powi(2)).sqrt()
}

/// Drift of the TCP over 10 s of ẋ_ref = 0 at a wiping pose 2 cm above the board.
/// `approach_s`: first move at 0.1 m/s along +y for that long, switch to ẋ_ref = 0 and take the
/// reference 0.3 s later (the arm must come to rest by itself and then stay).
/// `orientation_offset_rad`: ask for a re-orientation about x at the start of the hold.
fn hold_drift(config: RobotConfig, approach_s: f64, orientation_offset_rad: f64) -> f64 {
    let mut r = Robot::at_tcp_position(config, Scene::whiteboard(), &Vector3::new(0.45, 0.1, 0.02))
        .unwrap();
    let mut lim = Limits::default();
    let approach_ticks = (approach_s / DT).round() as usize;
    for _ in 0..approach_ticks {
        r.step(&Command::velocity(Vector3::new(0.0, 0.1, 0.0)))
            .unwrap();
        lim.check(&r);
    }
    let speed_at_switch = r.tcp_velocity().norm();
    let tilt =
        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), orientation_offset_rad);
    let desired = tilt * r.controller().desired_orientation();
    r.set_desired_orientation(desired);
    let settle_ticks = if approach_ticks > 0 { 300 } else { 0 };
    for _ in 0..settle_ticks {
        r.step(&Command::hold()).unwrap();
        lim.check(&r);
    }
    let x0 = r.tcp_position();
    let mut worst = 0.0f64;
    for _ in 0..10_000 {
        r.step(&Command::hold()).unwrap();
        lim.check(&r);
        worst = worst.max((r.tcp_position() - x0).norm());
    }
    let final_angle = r.tcp_orientation().angle_to(&desired);
    eprintln!(
        "hold (approach {approach_s} s at 0.1 m/s, speed at switch {speed_at_switch:.3} m/s, orientation offset {orientation_offset_rad} rad): max TCP drift {worst:.3e} m over 10 s; final orientation error {final_angle:.2e} rad"
    );
    assert!(
        final_angle < 0.01,
        "orientation not reached: {final_angle} rad"
    );
    worst
}

#[test]
fn zero_reference_holds_the_tcp_within_1mm_for_10s() {
    // From rest: gravity compensation by the plant and the controller's output must cancel
    // exactly for the arm to stay.
    let worst = hold_drift(RobotConfig::default(), 0.0, 0.0);
    assert!(worst < 1e-3, "TCP drifted {worst} m");
    // After moving at 0.1 m/s: the damping stops the arm and it then stays.
    let worst = hold_drift(RobotConfig::default(), 0.5, 0.0);
    assert!(worst < 1e-3, "TCP drifted {worst} m after stopping");
}

#[test]
fn zero_reference_hold_drift_under_posture_and_orientation_terms_is_millimetres() {
    // With ẋ_ref = 0 the linear law is pure damping (no position stiffness, as on the real
    // arm), so torques of the other terms that leak into the task space integrate into drift:
    // the authors' YAML posture target q_ns (leak through the damped pseudo-inverse, λ = 0.2),
    // or a 0.05 rad re-orientation (wrist motion couples into TCP translation). The real arm's
    // joint friction hides this; the DS planner's position feedback corrects it. Bound: 5 mm.
    let mut config = RobotConfig::default();
    config.controller.nullspace_posture_rad = Some([
        0.00526, -0.17525, 0.08762, -1.83109, 0.02943, 1.68044, 0.91235,
    ]);
    let worst = hold_drift(config, 0.0, 0.0);
    assert!(worst < 5e-3, "TCP drifted {worst} m (museum posture)");
    let worst = hold_drift(RobotConfig::default(), 0.0, 0.05);
    assert!(worst < 5e-3, "TCP drifted {worst} m (re-orientation)");
}

#[test]
fn circle_tracking_push_recovery_and_limits() {
    let c = Vector3::new(0.45, 0.0, 0.15);
    let (radius, speed) = (0.1, 0.2);
    let mut r = robot_at([c.x + radius, c.y, c.z]);
    let mut lim = Limits::default();
    let mut worst_after_2s = 0.0f64;
    let mut worst_after_4s = 0.0f64;
    let mut lap_angle = 0.0;
    let mut last_angle = 0.0f64;
    let push_at = 8.0;
    let mut pre_push = Vector3::zeros();
    let mut max_push_disp = 0.0f64;
    let mut recovered_at: Option<f64> = None;
    let steps = 11_000;
    for k in 0..steps {
        let t = k as f64 * DT;
        if (t - push_at).abs() < 0.5 * DT {
            pre_push = r.tcp_position();
            r.apply_wrench(Vector3::new(0.0, 0.0, -30.0), Vector3::zeros(), 0.2)
                .unwrap();
        }
        let x = r.tcp_position();
        let cmd = Command::velocity(circle_field(&x, &c, radius, speed));
        r.step(&cmd).unwrap();
        lim.check(&r);
        let x = r.tcp_position();
        let e = circle_error(&x, &c, radius);
        let ang = (x.y - c.y).atan2(x.x - c.x);
        let mut da = ang - last_angle;
        if da > std::f64::consts::PI {
            da -= 2.0 * std::f64::consts::PI;
        }
        if da < -std::f64::consts::PI {
            da += 2.0 * std::f64::consts::PI;
        }
        lap_angle += da;
        last_angle = ang;
        let t1 = (k + 1) as f64 * DT;
        if t1 > 2.0 && t1 < push_at {
            worst_after_2s = worst_after_2s.max(e);
        }
        if t1 > 4.0 && t1 < push_at {
            worst_after_4s = worst_after_4s.max(e);
        }
        if t1 > push_at && t1 <= push_at + 0.2 + 1e-9 {
            max_push_disp = max_push_disp.max(pre_push.z - x.z);
        }
        if t1 > push_at + 0.2 && recovered_at.is_none() && e < 0.01 {
            recovered_at = Some(t1 - (push_at + 0.2));
        }
        if t1 > push_at + 1.2 {
            assert!(e < 0.01, "t={t1}: not back on the circle ({e} m)");
        }
    }
    let laps = lap_angle / (2.0 * std::f64::consts::PI);
    eprintln!(
        "circle: max error after 2 s {worst_after_2s:.3e} m, after 4 s {worst_after_4s:.3e} m; laps {laps:.2}; push displacement {max_push_disp:.3e} m; back within 1 cm {:?} s after release; max |Δτ| {:.3} N·m/tick; max |τ|/τ_max {:.3}",
        recovered_at, lim.max_rate_nm, lim.max_ratio
    );
    assert!(worst_after_2s < 0.01, "circle error {worst_after_2s} m");
    // 0.2 m/s on a 0.1 m circle: 1/π laps per second, ~1.9 laps in 6 s before the push.
    assert!(
        laps > 0.3 * (steps as f64 * DT) * speed / (2.0 * std::f64::consts::PI * radius),
        "laps {laps}"
    );
    assert!(
        max_push_disp > 0.01,
        "the push barely moved the TCP ({max_push_disp} m)"
    );
    assert!(recovered_at.is_some_and(|t| t < 1.0));
}

#[test]
fn teach_mode_follows_a_guiding_force_and_stops_when_released() {
    let mut r = robot_at([0.45, 0.0, 0.30]);
    let mut lim = Limits::default();
    let x0 = r.tcp_position();
    let push = Vector3::new(0.0, 5.0, 0.0);
    r.apply_wrench(push, Vector3::zeros(), 0.5).unwrap();
    for _ in 0..500 {
        r.step(&Command::teach()).unwrap();
        lim.check(&r);
    }
    let moved = r.tcp_position() - x0;
    let along = moved.dot(&push.normalize());
    let cos = along / moved.norm();
    let speed_at_release = r.tcp_velocity().norm();
    let (mut t_slow, mut t_stop) = (None, None);
    for k in 0..5000 {
        r.step(&Command::teach()).unwrap();
        lim.check(&r);
        let s = r.tcp_velocity().norm();
        if t_slow.is_none() && s < 1e-2 {
            t_slow = Some((k + 1) as f64 * DT);
        }
        if t_stop.is_none() && s < 1e-3 && r.v().amax() < 5e-3 {
            t_stop = Some((k + 1) as f64 * DT);
        }
    }
    let final_speed = r.tcp_velocity().norm();
    eprintln!(
        "teach: moved {:.3} m along the force (cos {cos:.3}) in 0.5 s, {speed_at_release:.3} m/s at release, below 1 cm/s after {t_slow:?} s, below 1 mm/s after {t_stop:?} s, {final_speed:.2e} m/s at 5 s",
        along
    );
    assert!(along > 0.02, "barely moved: {along} m");
    assert!(cos > 0.8, "moved off the force direction: cos {cos}");
    assert!(
        t_slow.is_some_and(|t| t < 2.0),
        "did not slow down: {t_slow:?}"
    );
    assert!(t_stop.is_some_and(|t| t < 5.0), "did not stop: {t_stop:?}");
    assert!(final_speed < 1e-3, "still moving at {final_speed} m/s");
}

/// Drive the TCP to `target` with a saturated linear DS for `duration_s`.
fn go_to(r: &mut Robot, lim: &mut Limits, target: [f64; 3], duration_s: f64) {
    let target = Vector3::from(target);
    for _ in 0..(duration_s / DT).round() as usize {
        let mut v = (target - r.tcp_position()) * 4.0;
        if v.norm() > 0.25 {
            v *= 0.25 / v.norm();
        }
        r.step(&Command::velocity(v)).unwrap();
        lim.check(r);
    }
}

fn wait(r: &mut Robot, lim: &mut Limits, duration_s: f64) {
    let target = r.tcp_position();
    go_to(r, lim, target.into(), duration_s);
}

#[test]
fn gripper_picks_the_eraser_drops_it_on_the_board_and_picks_it_again() {
    let eraser = Scene::whiteboard().objects[0].clone();
    let half_h = eraser.half_extents_m[2];
    let mut r = robot_at([0.78, -0.01, 0.12]);
    let mut lim = Limits::default();
    let bare_mass = r.sim().control_model().moving_mass_kg();
    // Closing far above the eraser grasps nothing.
    r.set_gripper(GripperCommand::Close);
    wait(&mut r, &mut lim, 0.9);
    assert_eq!(r.gripper().held_object, None);
    assert!(r.gripper().width_m < 1e-9);
    r.set_gripper(GripperCommand::Open);
    wait(&mut r, &mut lim, 0.9);
    assert!((r.gripper().width_m - 0.08).abs() < 1e-9);

    go_to(&mut r, &mut lim, [0.78, -0.01, 0.02], 2.0);
    r.set_gripper(GripperCommand::Close);
    wait(&mut r, &mut lim, 0.5);
    assert_eq!(r.gripper().held_object, Some(0));
    assert_eq!(r.objects()[0].phase, ObjectPhase::Held);
    assert!(
        (r.gripper().width_m - 2.0 * eraser.half_extents_m[1]).abs() < 1e-3,
        "width {}",
        r.gripper().width_m
    );
    let loaded_mass = r.sim().control_model().moving_mass_kg();
    assert!((loaded_mass - bare_mass - eraser.mass_kg).abs() < 1e-12);

    go_to(&mut r, &mut lim, [0.78, -0.01, 0.15], 1.5);
    go_to(&mut r, &mut lim, [0.50, 0.20, 0.15], 2.5);
    let o = &r.objects()[0];
    let offset = (o.position_m - r.tcp_position()).norm();
    assert!(offset < 1e-3, "held object is {offset} m away from the TCP");
    assert!((o.position_m.z - 0.15).abs() < 5e-3 && (o.position_m.x - 0.5).abs() < 5e-3);

    r.set_gripper(GripperCommand::Open);
    let mut landed_at = None;
    for k in 0..1000 {
        wait(&mut r, &mut lim, DT);
        if landed_at.is_none() && r.objects()[0].phase == ObjectPhase::Resting {
            landed_at = Some((k + 1) as f64 * DT);
        }
    }
    let o = &r.objects()[0];
    eprintln!(
        "gripper: eraser dropped from 0.15 m landed after {landed_at:?} s at {:?}",
        o.position_m
    );
    // Free fall of 0.13 m (bottom at 0.13 above the board) takes ~0.163 s.
    assert!(landed_at.is_some_and(|t| (t - (2.0 * 0.13 / 9.81f64).sqrt()).abs() < 0.01));
    assert!(
        (o.position_m.z - half_h).abs() < 1e-9,
        "rests at z = {}",
        o.position_m.z
    );
    assert!((o.position_m.x - 0.5).abs() < 5e-3 && (o.position_m.y - 0.2).abs() < 5e-3);
    assert_eq!(r.gripper().held_object, None);
    assert!((r.sim().control_model().moving_mass_kg() - bare_mass).abs() < 1e-12);

    let p = r.objects()[0].position_m;
    go_to(&mut r, &mut lim, [p.x, p.y, 0.15], 1.0);
    go_to(&mut r, &mut lim, [p.x, p.y, p.z], 2.0);
    r.set_gripper(GripperCommand::Close);
    wait(&mut r, &mut lim, 0.5);
    assert_eq!(r.gripper().held_object, Some(0));
    go_to(&mut r, &mut lim, [p.x, p.y, 0.2], 2.0);
    assert!(
        r.objects()[0].position_m.z > 0.19,
        "picked up again and lifted"
    );
}

/// Whiteboard soak seeds 865 and 949: the eraser dropped with its centre 3 mm past the
/// board's edge (x = 0.25), then picked up again. The grasp makes the eraser's pad the tool's
/// contact sphere; the eraser had landed flat on the table with that pad 18 mm inside the
/// board's side, so the switch put the tool 18.4 mm into the board with nothing pushing it
/// (the controller only went where the eraser was). Now it rests leaning on the edge with
/// its pad free, and the tool never goes more than 1 mm in through the drop, the re-grasp
/// and the lift.
#[test]
fn an_eraser_dropped_at_the_boards_edge_is_picked_up_again_without_the_tool_entering_the_board() {
    let mut r = robot_at([0.78, -0.01, 0.12]);
    let mut lim = Limits::default();
    go_to(&mut r, &mut lim, [0.78, -0.01, 0.02], 2.0);
    r.set_gripper(GripperCommand::Close);
    wait(&mut r, &mut lim, 0.5);
    assert_eq!(r.gripper().held_object, Some(0));
    go_to(&mut r, &mut lim, [0.78, -0.01, 0.12], 1.0);
    go_to(&mut r, &mut lim, [0.2468, -0.2894, 0.12], 3.5);
    go_to(&mut r, &mut lim, [0.2468, -0.2894, 0.03], 1.5);
    let mut deepest = 0.0f64;
    let mut track = |r: &Robot| deepest = deepest.max(r.sim().contact().tool_penetration_m);
    r.set_gripper(GripperCommand::Open);
    for _ in 0..500 {
        wait(&mut r, &mut lim, DT);
        track(&r);
    }
    let p = r.objects()[0].position_m;
    assert_eq!(r.objects()[0].phase, ObjectPhase::Resting);
    assert!(
        (p.x - 0.2468).abs() < 2e-3,
        "dropped at {p:?}, not past the edge"
    );
    eprintln!("re-grasp at the edge: eraser rests at {p:?}");
    for (target, duration_s) in [([p.x, p.y, 0.06], 1.0), ([p.x, p.y, p.z], 1.5)] {
        for _ in 0..(duration_s / DT) as usize {
            go_to(&mut r, &mut lim, target, DT);
            track(&r);
        }
    }
    r.set_gripper(GripperCommand::Close);
    for _ in 0..500 {
        wait(&mut r, &mut lim, DT);
        track(&r);
    }
    assert_eq!(r.gripper().held_object, Some(0));
    for _ in 0..1000 {
        go_to(&mut r, &mut lim, [p.x, p.y, 0.1], DT);
        track(&r);
    }
    assert!(r.objects()[0].position_m.z > 0.09, "picked up and lifted");
    eprintln!("re-grasp at the edge: deepest tool penetration {deepest:.5} m");
    assert!(deepest < 1e-3, "tool {deepest} m into a solid");
}
