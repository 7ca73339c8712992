//! The gripper policy block: the gripper as part of the reach behaviours.
//!
//! Owns when the gripper opens and closes: a reach with `gripper = "close"` opens on approach
//! (unless it already holds the object) and closes at the target, reopening to retry a grasp
//! that closed on nothing; `gripper = "open"` opens at the target; the environment's "the
//! grip slipped / drop it" opens it whatever runs. Its data is whether the executed behaviour
//! has started (reset on every switch). Must not move the arm or read the planner.

use rtlplan_robot::GripperCommand;
use rtlplan_robot::gripper::GripperState;

use crate::scenario::GripperAction;

/// What the gripper policy reads this tick.
#[derive(Clone, Copy, Debug)]
pub struct GripperInput {
    /// The executed behaviour's gripper action (None when it is not a reach).
    pub action: Option<GripperAction>,
    /// The executed behaviour's truth value (a reach: at its target).
    pub truth: bool,
    pub gripper: GripperState,
    /// The gripper holds the scenario's object.
    pub holding_object: bool,
    /// The environment releases the object now.
    pub release: bool,
}

/// Data of the gripper policy block.
#[derive(Clone, Copy, Debug, Default)]
pub struct GripperPolicy {
    started: bool,
}

impl GripperPolicy {
    /// A new behaviour is executed from this tick on.
    pub fn switched(&mut self) {
        self.started = false;
    }

    /// One tick: the command to send to the gripper, if any.
    pub fn step(&mut self, i: &GripperInput) -> Option<GripperCommand> {
        let g = i.gripper;
        let mut cmd = match i.action {
            Some(GripperAction::Close) => {
                if !self.started && !i.holding_object {
                    Some(GripperCommand::Open)
                } else if i.truth && g.held_object.is_none() {
                    if g.command == GripperCommand::Close && g.width_m < 1e-3 {
                        Some(GripperCommand::Open) // missed: open and retry
                    } else if g.command == GripperCommand::Open && g.width_m >= 0.079
                        || g.command == GripperCommand::Close
                    {
                        Some(GripperCommand::Close)
                    } else {
                        None
                    }
                } else {
                    None
                }
            }
            Some(GripperAction::Open) if i.truth => Some(GripperCommand::Open),
            Some(GripperAction::Open) | Some(GripperAction::None) | None => None,
        };
        self.started = true;
        if i.release {
            cmd = Some(GripperCommand::Open);
        }
        cmd
    }
}
