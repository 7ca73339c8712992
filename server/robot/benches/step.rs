//! The 1 kHz tick: the controller alone, the plant step alone, and one full step (controller +
//! model + integration) as the runtime calls it. Goal for the full step: under 10 µs median
//! (MuJoCo's mj_step on a mesh-free Panda: 4.3 µs here, TIMING.md).

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use rtlplan_robot::{
    Command, Controller, ControllerConfig, Data, Integrator, Model, Robot, RobotConfig, Scene, Sim,
    SimConfig,
};
use std::hint::black_box;

fn circle_cmd(x: &Vector3<f64>) -> Command {
    let c = Vector3::new(0.45, 0.0, 0.15);
    let d = Vector3::new(x.x - c.x, x.y - c.y, 0.0);
    let rho = d.norm().max(1e-9);
    let radial = d / rho;
    let v = Vector3::z().cross(&radial) * 0.2
        + radial * (5.0 * (0.1 - rho))
        + Vector3::z() * (5.0 * (c.z - x.z));
    Command::velocity(v)
}

fn bench(c: &mut Criterion) {
    let start = Vector3::new(0.55, 0.0, 0.15);
    let robot =
        Robot::at_tcp_position(RobotConfig::default(), Scene::whiteboard(), &start).unwrap();
    let q0 = *robot.q();

    let model = Model::panda().unwrap();
    let mut data = Data::new();
    let mut ctl = Controller::new(ControllerConfig::default(), &q0).unwrap();
    let v = nalgebra::SVector::<f64, 7>::from_column_slice(&[0.1, -0.1, 0.05, 0.2, -0.1, 0.1, 0.2]);
    let cmd = Command::velocity(Vector3::new(0.1, 0.05, 0.0));
    c.bench_function("controller (passive DS + nullspace + filters)", |b| {
        b.iter(|| {
            black_box(
                ctl.step(&model, &mut data, black_box(&q0), black_box(&v), &cmd)
                    .unwrap(),
            )
        })
    });

    for (name, integrator) in [
        (
            "sim_step rk4 (MuJoCo RK4 20.3 us, Euler 4.9 us)",
            Integrator::Rk4,
        ),
        (
            "sim_step semi-implicit euler (MuJoCo Euler 4.9 us)",
            Integrator::SemiImplicitEuler,
        ),
    ] {
        let config = SimConfig {
            integrator,
            ..SimConfig::default()
        };
        let mut sim = Sim::new(model.clone(), Scene::whiteboard(), config, &q0).unwrap();
        let tau = nalgebra::SVector::<f64, 7>::zeros();
        c.bench_function(name, |b| {
            b.iter(|| {
                sim.step(black_box(&tau)).unwrap();
                black_box(sim.q()[0])
            })
        });
    }

    for (name, integrator) in [
        (
            "full_step rk4 (goal < 10 us, MuJoCo 4.3 us)",
            Integrator::Rk4,
        ),
        (
            "full_step semi-implicit euler (goal < 10 us, MuJoCo 4.3 us)",
            Integrator::SemiImplicitEuler,
        ),
    ] {
        let mut config = RobotConfig::default();
        config.sim.integrator = integrator;
        let mut r = Robot::at_tcp_position(config, Scene::whiteboard(), &start).unwrap();
        c.bench_function(name, |b| {
            b.iter(|| {
                let cmd = circle_cmd(&r.tcp_position());
                r.step(black_box(&cmd)).unwrap();
                black_box(r.q()[0])
            })
        });
    }
}

/// The contact model's cost, measured in the same run: the full RK4 step with contact off
/// (the plant before contact existed), on in free motion (the broad phase only: every sphere
/// against every solid) and on while pressed onto the board (narrow phase, friction, the
/// Jacobian-transpose map). Run: `taskset -c 1 cargo bench -p rtlplan-robot --bench step --
/// "full_step rk4 contact"`.
fn bench_contact(c: &mut Criterion) {
    let start = Vector3::new(0.55, 0.0, 0.15);
    for (name, enabled) in [
        ("full_step rk4 contact off", false),
        ("full_step rk4 contact on, free", true),
    ] {
        let mut config = RobotConfig::default();
        config.sim.contact.enabled = enabled;
        let mut r = Robot::at_tcp_position(config, Scene::whiteboard(), &start).unwrap();
        c.bench_function(name, |b| {
            b.iter(|| {
                let cmd = circle_cmd(&r.tcp_position());
                r.step(black_box(&cmd)).unwrap();
                black_box(r.q()[0])
            })
        });
    }
    let mut r = Robot::at_tcp_position(
        RobotConfig::default(),
        Scene::whiteboard(),
        &Vector3::new(0.45, -0.2, 0.011),
    )
    .unwrap();
    r.apply_wrench(Vector3::new(0.0, 0.0, -20.0), Vector3::zeros(), 1e6)
        .unwrap();
    for _ in 0..500 {
        r.step(&Command::teach()).unwrap();
    }
    assert!(r.sim().contact().contacts > 0, "not pressed onto the board");
    c.bench_function("full_step rk4 contact on, pressed onto the board", |b| {
        b.iter(|| {
            r.step(black_box(&Command::teach())).unwrap();
            black_box(r.q()[0])
        })
    });
}

criterion_group!(benches, bench, bench_contact);
criterion_main!(benches);
