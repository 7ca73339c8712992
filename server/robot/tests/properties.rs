//! Property tests of the rigid-body algorithms on random states within the joint limits:
//! M(q) symmetric positive definite; RNEA(q, q̇, q̈) = M q̈ + C q̇ + g; the Jacobian equals
//! central finite differences of FK; g(q) equals the gradient of the potential energy;
//! energy is conserved by the integrator with zero torque and no damping; the simulation is
//! deterministic.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rtlplan_robot::dynamics::{
    coriolis_torque, crba, gravity_torque, kinetic_energy, potential_energy, rnea,
};
use rtlplan_robot::kinematics::{forward_kinematics, kinematics_and_jacobian};
use rtlplan_robot::{ContactConfig, Data, Integrator, Model, Scene, Sim, SimConfig, Vector7};

fn model() -> Model {
    Model::panda().unwrap()
}

fn arb_q() -> impl Strategy<Value = Vector7> {
    let m = model();
    let ranges: Vec<_> = (0..7).map(|i| m.q_min_rad[i]..m.q_max_rad[i]).collect();
    ranges.prop_map(|v| Vector7::from_column_slice(&v))
}

fn arb_v(scale: f64) -> impl Strategy<Value = Vector7> {
    proptest::collection::vec(-scale..scale, 7).prop_map(|v| Vector7::from_column_slice(&v))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn mass_matrix_is_symmetric_positive_definite(q in arb_q()) {
        let m = model();
        let mut d = Data::new();
        let mm = *crba(&m, &mut d, &q);
        prop_assert!((mm - mm.transpose()).amax() < 1e-14);
        let eig = mm.symmetric_eigenvalues();
        prop_assert!(eig.min() > 1e-4, "min eigenvalue {}", eig.min());
    }

    #[test]
    fn rnea_equals_mass_matrix_times_acceleration_plus_bias(q in arb_q(), v in arb_v(2.0), a in arb_v(10.0)) {
        let m = model();
        let mut d = Data::new();
        let tau = *rnea(&m, &mut d, &q, &v, &a);
        let mm = *crba(&m, &mut d, &q);
        let g_crba = d.gravity_nm;
        let c = coriolis_torque(&m, &mut d, &q, &v);
        let g = gravity_torque(&m, &mut d, &q);
        // The CRBA pass's composite-body gravity equals RNEA's.
        prop_assert!((g_crba - g).amax() < 1e-10);
        let err = (tau - (mm * a + c + g)).amax();
        prop_assert!(err < 1e-10, "|RNEA − (M a + c + g)| = {err}");
    }

    #[test]
    fn coriolis_is_quadratic_in_velocity(q in arb_q(), v in arb_v(2.0), k in -3.0f64..3.0) {
        let m = model();
        let mut d = Data::new();
        let c1 = coriolis_torque(&m, &mut d, &q, &v);
        let ck = coriolis_torque(&m, &mut d, &q, &(v * k));
        prop_assert!((ck - c1 * (k * k)).amax() < 1e-10);
    }

    #[test]
    fn jacobian_equals_finite_differences_of_fk(q in arb_q()) {
        let m = model();
        let mut d = Data::new();
        kinematics_and_jacobian(&m, &mut d, &q);
        let j = d.jacobian;
        let h = 1e-6;
        for i in 0..7 {
            let mut qp = q;
            qp[i] += h;
            let mut qm = q;
            qm[i] -= h;
            forward_kinematics(&m, &mut d, &qp);
            let (pp, rp) = (d.tip_pos_m, d.tip_rot);
            forward_kinematics(&m, &mut d, &qm);
            let (pm, rm) = (d.tip_pos_m, d.tip_rot);
            let dv = (pp - pm) / (2.0 * h);
            // Rotation vector of R(q + h) R(q − h)ᵀ (via the quaternion: accurate at tiny angles).
            let rel = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rp * rm.transpose()));
            let dr = rel.scaled_axis() / (2.0 * h);
            let jv = Vector3::new(j[(0, i)], j[(1, i)], j[(2, i)]);
            let jw = Vector3::new(j[(3, i)], j[(4, i)], j[(5, i)]);
            prop_assert!((dv - jv).amax() < 1e-7, "joint {i}: linear {dv} vs {jv}");
            prop_assert!((dr - jw).amax() < 1e-7, "joint {i}: angular {dr} vs {jw}");
        }
    }

    #[test]
    fn gravity_is_the_gradient_of_potential_energy(q in arb_q()) {
        let m = model();
        let mut d = Data::new();
        let g = gravity_torque(&m, &mut d, &q);
        let h = 1e-6;
        for i in 0..7 {
            let mut qp = q;
            qp[i] += h;
            let mut qm = q;
            qm[i] -= h;
            let dv = (potential_energy(&m, &mut d, &qp) - potential_energy(&m, &mut d, &qm)) / (2.0 * h);
            prop_assert!((dv - g[i]).abs() < 1e-6, "joint {i}: dV/dq {dv} vs g {}", g[i]);
        }
    }

    #[test]
    fn kinetic_energy_equals_half_power_of_momentum(q in arb_q(), v in arb_v(2.0)) {
        // ½ q̇ᵀ M q̇ from CRBA equals ½ q̇ᵀ (RNEA(q, 0, q̇) − g) from RNEA: two algorithms.
        let m = model();
        let mut d = Data::new();
        let t = kinetic_energy(&m, &mut d, &q, &v);
        let mv = *rnea(&m, &mut d, &q, &Vector7::zeros(), &v) - gravity_torque(&m, &mut d, &q);
        prop_assert!((t - 0.5 * v.dot(&mv)).abs() < 1e-10);
    }
}

fn free_swing(integrator: Integrator, substeps: u32, seconds: f64) -> (f64, f64, f64) {
    let config = SimConfig {
        integrator,
        substeps,
        joint_stops: false,
        velocity_limits: false,
        gravity_compensation: false,
        // The falling arm swings through the table: these measure the integrator on the free
        // arm, and contact (a damped spring by design) would dissipate energy.
        contact: ContactConfig {
            enabled: false,
            ..ContactConfig::default()
        },
        ..SimConfig::default()
    };
    let q0 = Model::home_configuration();
    let v0 = Vector7::from_column_slice(&[0.3, -0.2, 0.4, 0.3, -0.5, 0.4, 0.8]);
    let mut sim = Sim::new(model(), Scene::whiteboard(), config, &q0).unwrap();
    sim.set_state(&q0, &v0).unwrap();
    let e0 = sim.total_energy_j();
    let mut d = Data::new();
    let (mut max_de, mut max_t) = (0.0f64, 0.0f64);
    for _ in 0..(seconds * 1000.0).round() as usize {
        sim.step(&Vector7::zeros()).unwrap();
        max_de = max_de.max((sim.total_energy_j() - e0).abs());
        max_t = max_t.max(kinetic_energy(sim.model(), &mut d, sim.q(), sim.v()));
    }
    (e0, max_de, max_t)
}

#[test]
fn rk4_conserves_energy_to_1e_4_over_10s_of_free_swinging() {
    // Zero torque, no gravity compensation, no damping, no stops: the arm falls and swings
    // freely. "Relative" = to the largest kinetic energy reached (the energy exchanged); the
    // absolute energy depends on where the base frame puts V = 0, so it is reported too.
    let (e0, de, t_max) = free_swing(Integrator::Rk4, 1, 10.0);
    eprintln!(
        "RK4 1 ms: E0 {e0:.3} J, max |ΔE| {de:.3e} J, max T {t_max:.3} J, relative to max T {:.3e}, to |E0| {:.3e}",
        de / t_max,
        de / e0.abs()
    );
    assert!(t_max > 1.0, "the arm hardly moved (max T = {t_max} J)");
    assert!(de / t_max < 1e-4);
}

#[test]
fn midpoint_energy_error_is_second_order() {
    // The cheaper option (2 evaluations per step): ~6.6e-4 of the exchanged energy at 1 ms
    // over 10 s of violent free swinging. The order is checked over the first 1 s (ratio
    // 0.25 measured at 1 ms vs 0.5 ms): the free swing is chaotic, so over 10 s a last-bit
    // change in the arithmetic (another Cholesky) moved the 0.5 ms error by 2x (9.8e-5 vs
    // 2.0e-4), while over 1 s both step sizes follow the same trajectory.
    let (_, de, t_max) = free_swing(Integrator::Midpoint, 1, 10.0);
    let (_, de_1s, t_1s) = free_swing(Integrator::Midpoint, 1, 1.0);
    let (_, de2_1s, _) = free_swing(Integrator::Midpoint, 2, 1.0);
    eprintln!(
        "midpoint: relative ΔE {:.3e} over 10 s (1 ms); over 1 s {:.3e} (1 ms), {:.3e} (0.5 ms)",
        de / t_max,
        de_1s / t_1s,
        de2_1s / t_1s
    );
    assert!(de / t_max < 2e-3);
    assert!(de2_1s < 0.3 * de_1s);
}

#[test]
fn joint_stops_and_velocity_limits_hold_in_a_free_fall() {
    // No gravity compensation: the arm collapses onto its stops; every tick q stays inside
    // the limits and |q̇| within the velocity limits.
    let config = SimConfig {
        gravity_compensation: false,
        ..SimConfig::default()
    };
    let m = model();
    let mut sim = Sim::new(
        m.clone(),
        Scene::whiteboard(),
        config,
        &Model::home_configuration(),
    )
    .unwrap();
    let mut touched = [false; 7];
    for _ in 0..3000 {
        sim.step(&Vector7::zeros()).unwrap();
        for (i, t) in touched.iter_mut().enumerate() {
            let (q, v) = (sim.q()[i], sim.v()[i]);
            assert!(
                q >= m.q_min_rad[i] && q <= m.q_max_rad[i],
                "joint {i} at {q}"
            );
            assert!(v.abs() <= m.v_max_rad_per_s[i], "joint {i} speed {v}");
            *t |= q == m.q_min_rad[i] || q == m.q_max_rad[i];
        }
    }
    assert!(
        touched.iter().any(|&t| t),
        "no joint reached a stop: test is vacuous"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn ik_recovers_reachable_poses(q in arb_q()) {
        // Target = FK of a random configuration (inside the limits by 0.1 rad so the IK's
        // limit margin does not exclude it); seeded from home.
        let m = model();
        let q = m.clamp_configuration(&q).zip_zip_map(&m.q_min_rad, &m.q_max_rad, |x, lo, hi| x.clamp(lo + 0.1, hi - 0.1));
        let mut d = Data::new();
        forward_kinematics(&m, &mut d, &q);
        let (p, r) = (d.tip_pos_m, UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(d.tip_rot)));
        let cfg = rtlplan_robot::IkConfig { max_iterations: 2000, ..Default::default() };
        match rtlplan_robot::ik::solve_tcp_pose(&m, &mut d, &p, &r, &q, &cfg) {
            Ok(sol) => {
                forward_kinematics(&m, &mut d, &sol);
                prop_assert!((d.tip_pos_m - p).norm() < 1e-5);
            }
            Err(e) => prop_assert!(false, "{e}"),
        }
    }
}

#[test]
fn ik_reports_unreachable_and_non_finite_targets() {
    let m = model();
    let mut d = Data::new();
    let down = rtlplan_robot::controller::tool_down_orientation();
    let e = rtlplan_robot::ik::solve_tcp_pose(
        &m,
        &mut d,
        &Vector3::new(2.0, 0.0, 0.5),
        &down,
        &Model::home_configuration(),
        &Default::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, rtlplan_robot::IkError::NotConverged { position_error_m, .. } if position_error_m > 0.5),
        "{e}"
    );
    let e = rtlplan_robot::ik::solve_tcp_pose(
        &m,
        &mut d,
        &Vector3::new(f64::NAN, 0.0, 0.5),
        &down,
        &Model::home_configuration(),
        &Default::default(),
    )
    .unwrap_err();
    assert!(matches!(e, rtlplan_robot::IkError::NonFinite { .. }));
}

#[test]
fn semi_implicit_euler_energy_error_is_bounded_but_first_order() {
    // Semi-implicit Euler with q-dependent M is not symplectic: its energy error is O(h) and
    // large for this fast free swing (~0.16 of the exchanged energy at 1 ms): why RK4 is the
    // default. Asserted: bounded, and roughly halved by halving the step.
    let (_, de, t_max) = free_swing(Integrator::SemiImplicitEuler, 1, 2.0);
    let (_, de2, _) = free_swing(Integrator::SemiImplicitEuler, 2, 2.0);
    eprintln!(
        "semi-implicit Euler 2 s: relative ΔE {:.3e} (1 ms), {:.3e} (0.5 ms)",
        de / t_max,
        de2 / t_max
    );
    assert!(de / t_max < 0.3);
    assert!(
        de2 < 0.7 * de,
        "halving the step must reduce the error about twofold"
    );
}

#[test]
fn simulation_is_deterministic() {
    let run = || {
        let mut r = rtlplan_robot::Robot::at_tcp_position(
            rtlplan_robot::RobotConfig::default(),
            Scene::whiteboard(),
            &Vector3::new(0.5, 0.0, 0.2),
        )
        .unwrap();
        r.apply_wrench(
            Vector3::new(5.0, -3.0, 10.0),
            Vector3::new(0.0, 0.1, 0.0),
            0.1,
        )
        .unwrap();
        for k in 0..1500 {
            let t = k as f64 * 1e-3;
            let cmd =
                rtlplan_robot::Command::velocity(Vector3::new(0.1 * t.cos(), 0.1 * t.sin(), 0.0));
            r.step(&cmd).unwrap();
        }
        r.state()
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
}
