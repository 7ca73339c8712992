//! The per-tick path allocates nothing: a counting global allocator around 2000 full steps
//! (controller + plant, with an external wrench and the gripper moving) and the bare
//! algorithms. Only test in this binary, so no other thread allocates meanwhile.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Vector3;
use rtlplan_robot::dynamics::{crba, forward_dynamics, rnea};
use rtlplan_robot::kinematics::kinematics_and_jacobian;
use rtlplan_robot::{Command, Data, GripperCommand, Model, Robot, RobotConfig, Scene, Vector7};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    let before = ALLOCATIONS.load(Ordering::SeqCst);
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
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(
        after - before,
        0,
        "{} allocations in 2000 ticks",
        after - before
    );
}
