//! Rigid-body algorithms on the Panda + hand at a generic configuration. Reference figures on
//! this machine (TIMING.md): Pinocchio forwardKinematics 0.38 µs, joint Jacobians + frame
//! Jacobian 1.2 µs, RNEA 1.5 µs, CRBA 1.0 µs, ABA 3.6 µs, CRBA + NLE + LLT 3.4 µs; `k` crate
//! FK + Jacobian 3.7 µs.

use criterion::{Criterion, criterion_group, criterion_main};
use rtlplan_robot::dynamics::{crba, forward_dynamics, gravity_torque, rnea};
use rtlplan_robot::kinematics::kinematics_and_jacobian;
use rtlplan_robot::{Data, Model, Vector7};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let model = Model::panda().unwrap();
    let mut data = Data::new();
    let q = Vector7::from_column_slice(&[0.1, -0.6, 0.2, -2.2, 0.15, 1.7, 0.9]);
    let v = Vector7::from_column_slice(&[0.3, -0.2, 0.25, 0.4, -0.5, 0.3, 0.6]);
    let a = Vector7::from_column_slice(&[1.0, -2.0, 0.5, 1.5, -1.0, 2.0, 3.0]);
    let tau = Vector7::from_column_slice(&[1.0, -20.0, 0.5, 15.0, -1.0, 2.0, 0.1]);

    c.bench_function(
        "fk_jacobian (Pinocchio FK 0.38 us + J 1.2 us, k crate 3.7 us)",
        |b| {
            b.iter(|| {
                kinematics_and_jacobian(&model, &mut data, black_box(&q));
                black_box(data.jacobian[(0, 0)])
            })
        },
    );
    c.bench_function("rnea (Pinocchio 1.5 us)", |b| {
        b.iter(|| {
            black_box(*rnea(
                &model,
                &mut data,
                black_box(&q),
                black_box(&v),
                black_box(&a),
            ))
        })
    });
    c.bench_function("gravity (Pinocchio 0.9 us)", |b| {
        b.iter(|| black_box(gravity_torque(&model, &mut data, black_box(&q))))
    });
    c.bench_function("crba (Pinocchio 1.0 us)", |b| {
        b.iter(|| black_box(crba(&model, &mut data, black_box(&q))[(3, 3)]))
    });
    c.bench_function(
        "forward_dynamics crba+rnea+cholesky (Pinocchio crba+nle+LLT 3.4 us, ABA 3.6 us)",
        |b| {
            b.iter(|| {
                black_box(
                    forward_dynamics(
                        &model,
                        &mut data,
                        black_box(&q),
                        black_box(&v),
                        black_box(&tau),
                    )
                    .unwrap(),
                )
            })
        },
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
