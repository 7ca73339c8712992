//! The controller and plant block: ẋ_ref → impedance controller → simulated Panda.
//!
//! Owns the simulated robot ([`rtlplan_robot::Robot`]: the impedance controller and the
//! physics, one call per tick), its start-up (the scenario's start pose, holding its object if
//! it should), which scene object is the scenario's, and the measured outputs the other blocks
//! read (TCP position, "holding the object"). The controller's mode is chosen here: velocity
//! tracking of ẋ_ref, the robot crate's compliant teach mode, or a hold when ẋ_ref is not
//! finite; the orientation DS gets the tool orientation the motion block chose. Must not plan
//! or decide what the gripper does (that is [`super::gripper`]'s).

use nalgebra::{UnitQuaternion, Vector3};
use rtlplan_robot::{Command, GripperCommand, Robot, RobotConfig, Vector7};

use crate::error::Error;
use crate::scenario::Scenario;

/// What the plant reports after a tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantOutput {
    /// TCP position (the last finite one).
    pub tcp_m: [f64; 3],
    /// The gripper holds the scenario's object.
    pub holding_object: bool,
    /// A push is acting on the robot.
    pub pushing: bool,
    /// The step or the TCP was not finite on this tick.
    pub non_finite: bool,
}

/// Data of the controller + plant block.
#[derive(Debug)]
pub struct Plant {
    robot: Robot,
    /// Index of the scenario's held object among the robot scene's objects.
    object_index: Option<usize>,
    out: PlantOutput,
}

/// The controller's command: compliant in teach mode (the orientation held when
/// `holding_orientation`), else velocity tracking of ẋ_ref (a hold if it is not finite).
pub fn controller(
    xdot_ref_mps: Vector3<f64>,
    teaching: bool,
    holding_orientation: bool,
) -> Command {
    if teaching && holding_orientation {
        Command::teach_oriented()
    } else if teaching {
        Command::teach()
    } else if xdot_ref_mps.iter().all(|v| v.is_finite()) {
        Command::velocity(xdot_ref_mps)
    } else {
        Command::hold()
    }
}

impl Plant {
    /// The simulated Panda at the scenario's start, holding its object if it should.
    pub fn start(s: &Scenario) -> Result<Plant, Error> {
        let (robot, object_index) = start_robot(s)?;
        let holding_object = object_index.is_some() && robot.gripper().held_object == object_index;
        Ok(Plant {
            out: PlantOutput {
                tcp_m: robot.tcp_position().into(),
                holding_object,
                pushing: false,
                non_finite: false,
            },
            robot,
            object_index,
        })
    }

    /// One tick: the gripper command (if any) and the desired tool `orientation` (the
    /// controller's orientation DS), then the controller's `cmd` through the simulator. No
    /// allocation.
    pub fn step(
        &mut self,
        cmd: &Command,
        gripper: Option<GripperCommand>,
        orientation: &UnitQuaternion<f64>,
    ) -> PlantOutput {
        if let Some(g) = gripper {
            self.robot.set_gripper(g);
        }
        self.robot.set_desired_orientation(*orientation);
        let mut non_finite = false;
        if self.robot.step(cmd).is_err() {
            non_finite = true;
            let _ = self.robot.step(&Command::hold());
        }
        let p = self.robot.tcp_position();
        if p.iter().all(|v| v.is_finite()) {
            self.out.tcp_m = p.into();
        } else {
            non_finite = true;
        }
        self.out.holding_object =
            self.object_index.is_some() && self.robot.gripper().held_object == self.object_index;
        self.out.pushing = self.robot.sim().active_wrench().is_some();
        self.out.non_finite = non_finite;
        self.out
    }

    /// A push on the end effector for `duration_s`; false when the robot refuses it.
    pub fn push(&mut self, force_n: [f64; 3], duration_s: f64) -> bool {
        let f = Vector3::new(force_n[0], force_n[1], force_n[2]);
        self.robot
            .apply_wrench(f, Vector3::zeros(), duration_s)
            .is_ok()
    }

    /// The last tick's outputs (the start state before the first).
    pub fn output(&self) -> &PlantOutput {
        &self.out
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Index of the scenario's object among the scene's objects.
    pub fn object_index(&self) -> Option<usize> {
        self.object_index
    }

    /// How far the TCP sits above the centre of the object it holds (m; 0 when it holds
    /// none): a re-grasp after a drop takes the object wherever it lies between the fingers,
    /// so the held eraser's pad is not always where the TCP-centred grasp put it.
    pub fn tool_lift_m(&self) -> f64 {
        match self.object_index {
            Some(i) if self.robot.gripper().held_object == Some(i) => {
                self.robot.tcp_position().z - self.robot.objects()[i].position_m.z
            }
            _ => 0.0,
        }
    }

    /// Where the scenario's object is now.
    pub fn object_m(&self) -> Option<[f64; 3]> {
        self.object_index
            .and_then(|i| self.robot.objects().get(i))
            .map(|o| o.position_m.into())
    }
}

/// The simulated Panda at the scenario's start, holding its object if it should.
fn start_robot(s: &Scenario) -> Result<(Robot, Option<usize>), Error> {
    let err = |e: rtlplan_robot::robot::RobotError| Error::Block {
        block: "robot",
        message: format!("{}: {e}", s.file),
    };
    let build = |world: rtlplan_robot::Scene| -> Result<Robot, Error> {
        match (s.robot.q0_rad, s.robot.tcp_start_m) {
            (Some(q0), _) => {
                Robot::new(RobotConfig::default(), world, &Vector7::from(q0)).map_err(err)
            }
            (None, Some(x)) => {
                Robot::at_tcp_position(RobotConfig::default(), world, &Vector3::from(x))
                    .map_err(err)
            }
            // The validator requires one of them (`robot`).
            (None, None) => Err(Error::Block {
                block: "robot",
                message: format!("{}: no initial robot configuration", s.file),
            }),
        }
    };
    let mut world = s.scene.world.clone();
    let Some(name) = &s.robot.holding else {
        return Ok((build(world)?, None));
    };
    let idx = world
        .objects
        .iter()
        .position(|o| &o.name == name)
        // The validator checks `robot.holding` against the scene.
        .ok_or_else(|| Error::Block {
            block: "robot",
            message: format!("{}: held object `{name}` is not in the scene", s.file),
        })?;
    // Put the object between the fingers and close them before t = 0.
    let probe = build(world.clone())?;
    world.objects[idx].position_m = probe.tcp_position().into();
    let mut robot = build(world)?;
    robot.set_gripper(GripperCommand::Close);
    for _ in 0..3000 {
        if robot.gripper().held_object == Some(idx) {
            break;
        }
        robot.step(&Command::hold()).map_err(err)?;
    }
    if robot.gripper().held_object != Some(idx) {
        return Err(Error::Block {
            block: "robot",
            message: format!("{}: could not grasp `{name}` at the start pose", s.file),
        });
    }
    Ok((robot, Some(idx)))
}
