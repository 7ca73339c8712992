//! Differential test against the Pinocchio 4.1.0 reference values of PANDA.md §6
//! (parameters §3.1, g = 9.81 m/s²): FK, flange Jacobian, g(q), M(q) at the home pose and
//! q = 0, arm only and with the Franka Hand. Tolerance 1e-3 (the table's print precision is
//! 1e-4, so 1e-3 leaves room only for rounding).
// The table values are printed numbers, not approximations of constants.
#![allow(clippy::approx_constant)]

use rtlplan_robot::dynamics::{crba, gravity_torque};
use rtlplan_robot::kinematics::kinematics_and_jacobian;
use rtlplan_robot::{Data, Model, Vector7};

const TOL: f64 = 1e-3;

fn assert_close(what: &str, got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    let mut worst = 0.0f64;
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let e = (g - w).abs();
        worst = worst.max(e);
        assert!(
            e <= TOL,
            "{what}[{i}]: got {g:.5}, want {w:.5} (|err| {e:.2e} > {TOL:e})"
        );
    }
    eprintln!("{what}: max |err| = {worst:.2e}");
    worst
}

fn home() -> Vector7 {
    Model::home_configuration()
}

#[test]
fn flange_pose_at_home_and_zero() {
    let model = Model::panda_arm_only().unwrap();
    let mut data = Data::new();
    kinematics_and_jacobian(&model, &mut data, &home());
    assert_close(
        "flange position (home)",
        data.tip_pos_m.as_slice(),
        &[0.3069, 0.0, 0.5903],
    );
    let r = data.tip_rot;
    let rows: Vec<f64> = (0..3)
        .flat_map(|i| (0..3).map(move |j| r[(i, j)]))
        .collect();
    assert_close(
        "flange rotation (home)",
        &rows,
        &[0.7071, -0.7071, 0.0, -0.7071, -0.7071, 0.0, 0.0, 0.0, -1.0],
    );
    kinematics_and_jacobian(&model, &mut data, &Vector7::zeros());
    assert_close(
        "flange position (q=0)",
        data.tip_pos_m.as_slice(),
        &[0.088, 0.0, 0.926],
    );
}

#[test]
fn tcp_is_01034_below_flange_and_points_down_at_home() {
    let model = Model::panda().unwrap();
    let mut data = Data::new();
    kinematics_and_jacobian(&model, &mut data, &home());
    assert_close(
        "TCP position (home)",
        data.tip_pos_m.as_slice(),
        &[0.3069, 0.0, 0.5903 - 0.1034],
    );
    let r = data.tip_rot;
    let rows: Vec<f64> = (0..3)
        .flat_map(|i| (0..3).map(move |j| r[(i, j)]))
        .collect();
    assert_close(
        "TCP rotation (home)",
        &rows,
        &[1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0],
    );
}

#[test]
fn flange_jacobian_at_home() {
    let model = Model::panda_arm_only().unwrap();
    let mut data = Data::new();
    kinematics_and_jacobian(&model, &mut data, &home());
    #[rustfmt::skip]
    let want = [
        0.0000, 0.2573, 0.0000, 0.0245, 0.0000, 0.1070, 0.0000,
        0.3069, 0.0000, 0.3989, 0.0000, 0.1070, 0.0000, 0.0000,
        0.0000, -0.3069, 0.0000, 0.4720, 0.0000, 0.0880, 0.0000,
        0.0000, 0.0000, -0.7071, 0.0000, 1.0000, 0.0000, 0.0000,
        0.0000, 1.0000, 0.0000, -1.0000, 0.0000, -1.0000, 0.0000,
        1.0000, 0.0000, 0.7071, 0.0000, 0.0000, 0.0000, -1.0000,
    ];
    let j = data.jacobian;
    let got: Vec<f64> = (0..6)
        .flat_map(|r| (0..7).map(move |c| j[(r, c)]))
        .collect();
    assert_close("J flange (home)", &got, &want);
}

#[test]
fn gravity_arm_only_home_and_zero() {
    let model = Model::panda_arm_only().unwrap();
    let mut data = Data::new();
    let g = gravity_torque(&model, &mut data, &home());
    assert_close(
        "g arm (home)",
        g.as_slice(),
        &[0.0, -1.7714, -0.6440, 18.5736, 0.6338, 1.6937, 0.0],
    );
    let g0 = gravity_torque(&model, &mut data, &Vector7::zeros());
    assert_close(
        "g arm (q=0)",
        g0.as_slice(),
        &[0.0, -3.4344, 0.0, -3.2572, 0.0, 1.6942, 0.0],
    );
}

#[test]
fn gravity_with_hand_home() {
    let model = Model::panda().unwrap();
    let mut data = Data::new();
    let g = gravity_torque(&model, &mut data, &home());
    assert_close(
        "g arm+hand (home)",
        g.as_slice(),
        &[0.0, -3.9878, -0.6440, 22.0210, 0.6338, 2.2782, 0.0],
    );
}

#[test]
fn mass_matrix_arm_only_home_and_zero_diag() {
    let model = Model::panda_arm_only().unwrap();
    let mut data = Data::new();
    let m = *crba(&model, &mut data, &home());
    #[rustfmt::skip]
    let want = [
         0.4612, -0.0226,  0.3990,  0.0016,  0.0228,  0.0017, -0.0073,
        -0.0226,  1.4450, -0.0194, -0.5990, -0.0128, -0.0453,  0.0004,
         0.3990, -0.0194,  0.8789, -0.0143,  0.0104,  0.0006, -0.0066,
         0.0016, -0.5990, -0.0143,  0.7887,  0.0235,  0.0932, -0.0013,
         0.0228, -0.0128,  0.0104,  0.0235,  0.0279,  0.0008, -0.0008,
         0.0017, -0.0453,  0.0006,  0.0932,  0.0008,  0.0326, -0.0016,
        -0.0073,  0.0004, -0.0066, -0.0013, -0.0008, -0.0016,  0.0049,
    ];
    let got: Vec<f64> = (0..7)
        .flat_map(|r| (0..7).map(move |c| m[(r, c)]))
        .collect();
    assert_close("M arm (home)", &got, &want);
    let m0 = *crba(&model, &mut data, &Vector7::zeros());
    let d0: Vec<f64> = (0..7).map(|i| m0[(i, i)]).collect();
    assert_close(
        "diag M arm (q=0)",
        &d0,
        &[0.1143, 2.6103, 0.0770, 0.5853, 0.0334, 0.0318, 0.0049],
    );
}
