//! Physics of the arm's contacts with the scene (closed loop: controller + plant at 1 kHz on
//! the whiteboard, board top at z = 0): resting contact under a push, impact, sliding friction,
//! and a wipe pressing with a small force.

use nalgebra::Vector3;
use rtlplan_robot::{Command, ContactConfig, Robot, RobotConfig, Scene};

fn robot_at(x: f64, y: f64, z: f64) -> Robot {
    Robot::at_tcp_position(
        RobotConfig::default(),
        Scene::whiteboard(),
        &Vector3::new(x, y, z),
    )
    .unwrap()
}

fn finite(r: &Robot) -> bool {
    r.q().iter().chain(r.v().iter()).all(|v| v.is_finite())
}

/// Resting contact: a 30 N push down on the compliant (teach-mode) arm resting on the board
/// is balanced by the contact's normal force, with a bounded penetration.
#[test]
fn resting_contact_balances_the_push_with_bounded_penetration() {
    let r0 = ContactConfig::default().fingertip_radius_m;
    let mut r = robot_at(0.45, -0.2, r0 + 0.002);
    r.apply_wrench(Vector3::new(0.0, 0.0, -30.0), Vector3::zeros(), 3.0)
        .unwrap();
    let mut worst_pen = 0.0f64;
    for _ in 0..2500 {
        r.step(&Command::teach()).unwrap();
        worst_pen = worst_pen.max(r.sim().contact().penetration_m);
    }
    let c = *r.sim().contact();
    eprintln!("resting: {c:?}, worst penetration {worst_pen:.5} m");
    assert!(finite(&r));
    assert!(c.contacts >= 1, "{c:?}");
    assert!(
        (c.force_n[2] - 30.0).abs() < 1.5,
        "normal {c:?} vs 30 N push"
    );
    let tcp = r.tcp_position();
    assert!(
        tcp.z > r0 - 0.003,
        "tool {:.4} m into the board",
        r0 - tcp.z
    );
    assert!(worst_pen < 0.003, "{worst_pen}");
    assert!(
        r.tcp_velocity().norm() < 0.01,
        "not at rest: {}",
        r.tcp_velocity()
    );
}

/// A 60 N push into the board while the arm tracks a hold moves the tool at most a few mm in.
#[test]
fn a_60_n_push_moves_the_tool_only_millimetres_into_the_board() {
    let r0 = ContactConfig::default().fingertip_radius_m;
    let mut r = robot_at(0.5, 0.1, r0 + 0.001);
    let start = r.tcp_position();
    r.apply_wrench(Vector3::new(10.0, -10.0, -60.0), Vector3::zeros(), 0.5)
        .unwrap();
    let mut lowest = f64::INFINITY;
    for _ in 0..1000 {
        let x = r.tcp_position();
        r.step(&Command::velocity((start - x) * 2.0)).unwrap();
        lowest = lowest.min(r.tcp_position().z);
    }
    eprintln!("60 N push: lowest fingertip {:.4} m", lowest - r0);
    assert!(finite(&r));
    assert!(lowest - r0 > -0.004, "{:.4} m into the board", r0 - lowest);
}

/// Impact: the compliant arm driven down onto the board at ~0.5 m/s does not explode and
/// rebounds slower than it arrived (the arm is weightless under gravity compensation, so after
/// the rebound it drifts up at its rebound speed; the height it reaches is only reported).
#[test]
fn impact_is_bounded_and_rebounds_slower_than_it_arrived() {
    let r0 = ContactConfig::default().fingertip_radius_m;
    let mut r = robot_at(0.45, 0.2, r0 + 0.06);
    r.apply_wrench(Vector3::new(0.0, 0.0, -40.0), Vector3::zeros(), 0.12)
        .unwrap();
    let (mut v_in, mut v_out, mut pen, mut touched) = (0.0f64, 0.0f64, 0.0f64, false);
    let mut highest_after = f64::NEG_INFINITY;
    for _ in 0..1500 {
        r.step(&Command::teach()).unwrap();
        assert!(finite(&r));
        let vz = r.tcp_velocity().z;
        let c = r.sim().contact();
        if c.contacts > 0 {
            touched = true;
        }
        if !touched {
            v_in = v_in.max(-vz);
        } else {
            v_out = v_out.max(vz);
            pen = pen.max(c.penetration_m);
            highest_after = highest_after.max(r.tcp_position().z - r0);
        }
    }
    eprintln!(
        "impact: in {v_in:.3} m/s, rebound {v_out:.3} m/s, penetration {pen:.4} m, highest after {highest_after:.4} m"
    );
    assert!(
        touched && v_in > 0.2,
        "did not hit the board at speed ({v_in})"
    );
    assert!(v_out < 0.5 * v_in, "rebound {v_out} vs impact {v_in}");
    assert!(pen < 0.005, "{pen}");
}

/// Sliding: pushed down and sideways, the tool slides with a friction force of μ times the
/// normal force, against the slip.
#[test]
fn sliding_friction_is_mu_times_normal_against_the_slip() {
    let cfg = ContactConfig::default();
    let mut r = robot_at(0.40, -0.1, cfg.fingertip_radius_m + 0.001);
    r.apply_wrench(Vector3::new(25.0, 0.0, -20.0), Vector3::zeros(), 0.6)
        .unwrap();
    let mut checked = 0;
    for _ in 0..600 {
        r.step(&Command::teach()).unwrap();
        let c = *r.sim().contact();
        let v = r.tcp_velocity();
        let slip = (v.x * v.x + v.y * v.y).sqrt();
        if c.contacts == 1 && slip > 1.5 * cfg.slip_speed_m_per_s {
            checked += 1;
            let ratio = c.friction_force_n / c.normal_force_n;
            assert!((ratio - cfg.friction_mu).abs() < 0.02, "{ratio} at {c:?}");
            // Friction opposes the slip.
            assert!(c.force_n[0] * v.x + c.force_n[1] * v.y < 0.0, "{c:?} v {v}");
        }
    }
    eprintln!("sliding: {checked} ticks checked");
    assert!(checked > 50, "the tool hardly slid ({checked} ticks)");
}

/// Free motion 10 cm and more above the board touches nothing (no force at all).
#[test]
fn free_motion_above_the_board_has_no_contact() {
    let mut r = robot_at(0.45, -0.2, 0.15);
    for _ in 0..500 {
        let x = r.tcp_position();
        r.step(&Command::velocity(Vector3::new(0.45, 0.2, 0.1) - x))
            .unwrap();
        assert_eq!(r.sim().contact().contacts, 0);
        assert_eq!(r.sim().contact().force_n, [0.0; 3]);
    }
}
