//! The per-tick path allocates nothing: this thread's allocations (allocation-counter) counted
//! around 2000 full steps (controller + plant, with an external wrench and the gripper moving)
//! and the bare algorithms.

use nalgebra::Vector3;
use rtlplan_robot::dynamics::{crba, forward_dynamics, rnea};
use rtlplan_robot::kinematics::kinematics_and_jacobian;
use rtlplan_robot::{Command, Data, GripperCommand, Model, Robot, RobotConfig, Scene, Vector7};

#[test]
fn per_tick_work_does_not_allocate() {
    let model = Model::panda().unwrap();
    let mut data = Data::new();
    let mut robot = Robot::at_tcp_position(
        RobotConfig::default(),
        Scene::whiteboard(),
        &Vector3::new(0.5, 0.0, 0.2),
    )
    .unwrap();
    robot
        .apply_wrench(Vector3::new(0.0, 10.0, 0.0), Vector3::zeros(), 0.5)
        .unwrap();
    robot.set_gripper(GripperCommand::Close);
    let q = *robot.q();
    let v = Vector7::repeat(0.1);
    let info = allocation_counter::measure(|| {
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let cmd = if k < 1500 {
                Command::velocity(Vector3::new(0.1 * t.cos(), 0.1 * t.sin(), 0.0))
            } else {
                Command::teach()
            };
            robot.step(&cmd).unwrap();
            std::hint::black_box(robot.state());
            kinematics_and_jacobian(&model, &mut data, &q);
            std::hint::black_box(rnea(&model, &mut data, &q, &v, &v));
            std::hint::black_box(crba(&model, &mut data, &q));
            std::hint::black_box(forward_dynamics(&model, &mut data, &q, &v, &v).unwrap());
        }
    });
    assert_eq!(
        info.count_total, 0,
        "{} allocations in 2000 ticks",
        info.count_total
    );
}
