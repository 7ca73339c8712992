//! CPU time per call of the hot paths, from the process's user+system time in
//! /proc/self/stat (Linux). Complements the criterion benches (wall time) on a shared,
//! loaded machine where descheduling inflates wall-clock medians.
//! Run: `cargo run --release -p rtlplan-robot --example cpu_time`.

use nalgebra::Vector3;
use rtlplan_robot::dynamics::{crba, forward_dynamics, rnea};
use rtlplan_robot::kinematics::kinematics_and_jacobian;
use rtlplan_robot::{Command, Data, Integrator, Model, Robot, RobotConfig, Scene, Vector7};
use std::hint::black_box;

fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").expect("/proc/self/stat (Linux only)");
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = &stat[stat.rfind(')').expect("stat format") + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap();
    ticks / 100.0
}

fn per_call(name: &str, n: usize, mut f: impl FnMut()) {
    for _ in 0..n / 10 {
        f();
    }
    let t0 = cpu_seconds();
    for _ in 0..n {
        f();
    }
    let dt = cpu_seconds() - t0;
    println!(
        "{name:<40} {:8.3} us CPU per call ({n} calls, {dt:.2} s)",
        dt / n as f64 * 1e6
    );
}

fn main() {
    let model = Model::panda().unwrap();
    let mut data = Data::new();
    let q = Vector7::from_column_slice(&[0.1, -0.6, 0.2, -2.2, 0.15, 1.7, 0.9]);
    let v = Vector7::from_column_slice(&[0.3, -0.2, 0.25, 0.4, -0.5, 0.3, 0.6]);
    let n = 1_000_000;
    per_call("fk_jacobian", n, || {
        kinematics_and_jacobian(&model, &mut data, black_box(&q));
        black_box(data.jacobian[(0, 0)]);
    });
    per_call("rnea", n, || {
        black_box(*rnea(&model, &mut data, black_box(&q), &v, &v));
    });
    per_call("crba", n, || {
        black_box(crba(&model, &mut data, black_box(&q))[(1, 1)]);
    });
    per_call("forward_dynamics", n, || {
        black_box(forward_dynamics(&model, &mut data, black_box(&q), &v, &v).unwrap());
    });
    let mut ctl = rtlplan_robot::Controller::new(Default::default(), &q).unwrap();
    let cmd = Command::velocity(Vector3::new(0.1, 0.05, 0.0));
    per_call("controller (incl. FK + J)", n, || {
        black_box(
            ctl.step(&model, &mut data, black_box(&q), &v, &cmd)
                .unwrap(),
        );
    });
    for (name, integ) in [
        ("full_step rk4", Integrator::Rk4),
        ("full_step midpoint", Integrator::Midpoint),
        (
            "full_step semi-implicit euler",
            Integrator::SemiImplicitEuler,
        ),
    ] {
        let mut config = RobotConfig::default();
        config.sim.integrator = integ;
        let mut r =
            Robot::at_tcp_position(config, Scene::whiteboard(), &Vector3::new(0.55, 0.0, 0.15))
                .unwrap();
        let c = Vector3::new(0.45, 0.0, 0.15);
        per_call(name, 300_000, || {
            let x = r.tcp_position();
            let d = Vector3::new(x.x - c.x, x.y - c.y, 0.0);
            let rad = d / d.norm().max(1e-9);
            let cmd =
                Command::velocity(Vector3::z().cross(&rad) * 0.2 + rad * (5.0 * (0.1 - d.norm())));
            r.step(black_box(&cmd)).unwrap();
        });
    }
}
