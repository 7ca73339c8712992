//! Pins the closed-loop state after 10 s (controller + RK4 plant at 1 kHz, with a push, a
//! planner damping override and a teach phase) to values recorded before the per-step
//! speed-ups, so an optimisation may only reassociate floating point (|Δ| ≤ 1e-9), never
//! change the physics or the control law. It pins the authors' controller as recorded then:
//! franka_ros's order of the torque path (rate saturation before the low-pass) and no
//! suspension of the dynamical systems while the path lags
//! ([`rtlplan_robot::ControllerConfig::saturate_after_lowpass`] and `suspend_lag_nm`, the
//! defaults since, are tested in tests/push_recovery.rs).

use nalgebra::Vector3;
use rtlplan_robot::{Command, ControllerConfig, Robot, RobotConfig, Scene};

/// q (rad) and q̇ (rad/s) after the 10 s run, recorded on commit 8574052.
const Q_PINNED: [f64; 7] = [
    0.14595268495213926,
    -0.18158082638373813,
    -0.02787284395585661,
    -2.7311795463165263,
    -0.0032558396413358585,
    2.808383662703181,
    0.9940027905568263,
];
const V_PINNED: [f64; 7] = [
    -7.1303948393464e-5,
    -0.00020808410332395774,
    -8.432345611038371e-5,
    -6.635609974562593e-6,
    7.677660741444807e-5,
    -8.309401288274103e-5,
    7.5256024545452785e-6,
];
/// q̇ at tick 4 000 (mid-circle, after the push), where the arm moves fast.
const V_MID_PINNED: [f64; 7] = [
    0.10987860690181057,
    -0.4289287234736621,
    0.024181573580597453,
    -0.6036850293426466,
    -0.0027930388826124235,
    0.18277149292484196,
    0.14121197612334532,
];
const TOL: f64 = 1e-9;

fn circle(x: &Vector3<f64>) -> Vector3<f64> {
    let c = Vector3::new(0.45, 0.0, 0.15);
    let d = Vector3::new(x.x - c.x, x.y - c.y, 0.0);
    let rho = d.norm().max(1e-9);
    let radial = d / rho;
    Vector3::z().cross(&radial) * 0.2
        + radial * (5.0 * (0.1 - rho))
        + Vector3::z() * (5.0 * (c.z - x.z))
}

#[test]
fn state_after_10s_of_closed_loop_matches_the_recorded_values() {
    let authors_law = RobotConfig {
        controller: ControllerConfig {
            saturate_after_lowpass: false,
            suspend_lag_nm: 0.0,
            ..ControllerConfig::default()
        },
        ..RobotConfig::default()
    };
    let mut r = Robot::at_tcp_position(
        authors_law,
        Scene::whiteboard(),
        &Vector3::new(0.55, 0.0, 0.15),
    )
    .unwrap();
    let mut mid_worst = 0.0f64;
    for tick in 0..10_000 {
        if tick == 3_000 {
            r.apply_wrench(
                Vector3::new(0.0, 25.0, -10.0),
                Vector3::new(0.0, 0.0, 1.0),
                0.2,
            )
            .unwrap();
        }
        let cmd = match tick {
            0..5_000 => Command::velocity(circle(&r.tcp_position())),
            5_000..8_000 => Command {
                damping_override_n_s_per_m: Some(80.0),
                ..Command::velocity(circle(&r.tcp_position()))
            },
            _ => Command::teach(),
        };
        if tick == 8_500 {
            r.apply_wrench(Vector3::new(8.0, 0.0, 0.0), Vector3::zeros(), 0.3)
                .unwrap();
        }
        r.step(&cmd).unwrap();
        if tick == 3_999 {
            let v = r.v();
            eprintln!("v(4 s) = {:?}", v.as_slice());
            for i in 0..7 {
                mid_worst = mid_worst.max((v[i] - V_MID_PINNED[i]).abs());
            }
        }
    }
    let (q, v) = (r.q(), r.v());
    eprintln!("q = {:?}\nv = {:?}", q.as_slice(), v.as_slice());
    let mut worst = mid_worst;
    for i in 0..7 {
        worst = worst
            .max((q[i] - Q_PINNED[i]).abs())
            .max((v[i] - V_PINNED[i]).abs());
    }
    eprintln!("max |Δ| vs pinned = {worst:.3e}");
    assert!(
        worst <= TOL,
        "state moved by {worst:.3e} > {TOL:e} from the pinned values"
    );
}
