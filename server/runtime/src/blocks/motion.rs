//! The motion planner block: the executed behaviour and the measured x → ẋ_ref.
//!
//! Owns the motion crate's planner state ([`rtlplan_motion::MotionPlanner`], the Data of the
//! compiled [`crate::behaviours::MotionModel`]), the per-tick barrier scene
//! ([`crate::safety::BarrierScene`]) and the last stain box the camera reported (kept while a
//! stain behaviour is executing). Each tick it resolves the behaviour's targets from the world
//! ([`crate::behaviours::resolve`]) and runs one CLF-CBF QP step. It also owns the tool
//! orientation the controller's orientation DS is given: a tracked motion's learned q*(φ)
//! when it has one, else the controller's default (tool down), blended over the planner's
//! mixing ramp on a switch (slerp by β) so the desired orientation never jumps. Must not
//! decide truth values (that is [`super::monitor`]'s) or touch the robot.

use nalgebra::{UnitQuaternion, Vector3};
use rtlplan_motion::{
    Clearance, Events, MotionBehaviour, MotionPlanner, StepOutput as MotionOutput,
};
use rtlplan_robot::controller::tool_down_orientation;

use crate::behaviours::{World, resolve};
use crate::compiled::CompiledScenario;
use crate::safety::BarrierScene;
use crate::scenario::{BehaviourKind, ReachTarget};

/// What the motion planner reads from the world this tick.
#[derive(Clone, Copy, Debug)]
pub struct MotionInput {
    pub t_s: f64,
    /// The executed behaviour (None = hold / idle).
    pub executed: Option<u16>,
    /// Measured TCP position.
    pub x_m: [f64; 3],
    /// The stain box the camera reports now, if any.
    pub stain_detected_m: Option<[f64; 4]>,
    /// Where the scenario's object is now.
    pub object_m: Option<[f64; 3]>,
    /// How far the TCP sits above the held object's centre (m; 0 holding nothing).
    pub tool_lift_m: f64,
    /// The person's hand while present.
    pub hand_m: Option<[f64; 3]>,
}

/// What one motion tick produced.
#[derive(Clone, Copy, Debug)]
pub struct MotionTick {
    pub out: MotionOutput,
    /// The motion behaviour the executed controllable resolved to.
    pub behaviour: MotionBehaviour,
    /// The planner refused the inputs (the output is the default: zero velocity).
    pub failed: bool,
    /// The tool orientation for the controller's orientation DS this tick.
    pub orientation: UnitQuaternion<f64>,
}

/// Data of the motion planner block.
#[derive(Debug)]
pub struct MotionBlock {
    planner: MotionPlanner,
    barriers: BarrierScene,
    /// Last stain box the camera reported (kept while a stain behaviour is executing).
    stain_box_m: Option<[f64; 4]>,
    /// The orientation commanded when the running mix started (slerped to the new one by β).
    orientation_from: UnitQuaternion<f64>,
    last: MotionTick,
}

impl MotionBlock {
    pub fn new(model: &CompiledScenario) -> MotionBlock {
        MotionBlock {
            planner: MotionPlanner::new(),
            barriers: BarrierScene::new(&model.safety),
            stain_box_m: None,
            orientation_from: tool_down_orientation(),
            last: MotionTick {
                out: MotionOutput::default(),
                behaviour: MotionBehaviour::Hold,
                failed: false,
                orientation: tool_down_orientation(),
            },
        }
    }

    /// One tick. No allocation.
    pub fn step(&mut self, model: &CompiledScenario, input: &MotionInput) -> MotionTick {
        if let Some(bx) = input.stain_detected_m {
            self.stain_box_m = Some(bx);
        } else if self.stain_box_m.is_some()
            && input.executed.is_some()
            && !runs_stain_behaviour(model, input.executed)
        {
            // The stain is gone and another behaviour took over (not just an idle / hold tick
            // between the reach and the wipe, which still need the box): forget its box.
            self.stain_box_m = None;
        }
        // The behaviours resolve on the stain the camera reports now: once it is gone (wiped
        // off or cleared by hand) a stain behaviour has nothing left to do and is `Done`
        // (true) at once. Resolving on the kept box made a wipe go on after the stain was
        // gone until its own, stricter coverage monitor agreed: 0.6-1.3 s with `w_left` /
        // `w_right` owed meanwhile, and for good when that monitor could not count (soak
        // seed 135).
        let mb = resolve(
            &model.motion,
            &model.safety,
            input.executed,
            &World {
                stain_box_m: input.stain_detected_m,
                object_m: input.object_m,
                tool_lift_m: input.tool_lift_m,
                scenario: &model.scenario,
            },
        );
        let column = model
            .motion
            .column
            .as_ref()
            .map(|c| c.at(input.tool_lift_m));
        let mut scene = self.barriers.scene(&model.safety, input.hand_m);
        scene.clearance = column.as_ref().map(|c| c as &dyn Clearance);
        let lib = model.motion.library(input.executed);
        let x = Vector3::from(input.x_m);
        let (out, failed) = match self.planner.step(lib, mb, x, input.t_s, &scene) {
            Ok(out) => (*out, false),
            Err(_) => (MotionOutput::default(), true),
        };
        let orientation = if failed {
            self.last.orientation
        } else {
            self.orientation(&out)
        };
        self.last = MotionTick {
            out,
            behaviour: mb,
            failed,
            orientation,
        };
        self.last
    }

    /// The desired tool orientation after tick `out`: the motion's learned one (else tool
    /// down), reached along the planner's mixing ramp from the one commanded at the switch.
    /// No allocation.
    fn orientation(&mut self, out: &MotionOutput) -> UnitQuaternion<f64> {
        if out.events.contains(Events::SWITCHED) {
            self.orientation_from = self.last.orientation;
        }
        let target = out.orientation.unwrap_or_else(tool_down_orientation);
        if out.beta >= 1.0 {
            return target;
        }
        // try_slerp takes the shorter way (q ~ −q); it is undefined only half a turn apart,
        // where the target is commanded at once (the orientation DS clips the error).
        self.orientation_from
            .try_slerp(&target, out.beta.max(0.0), 1e-9)
            .unwrap_or(target)
    }

    /// The same world under another specification: the new model's barrier scene (swapped
    /// with `barriers`); the planner forgets its behaviour, so the next one mixes in from the
    /// last command.
    pub fn rebind(&mut self, barriers: &mut BarrierScene) {
        std::mem::swap(&mut self.barriers, barriers);
        self.planner.restart();
    }

    /// The tool orientation is commanded from outside this tick (teach mode's held tilt):
    /// the next mix starts from it, so leaving teach mode slerps from the teach orientation
    /// instead of jumping back to the last motion's. No allocation.
    pub fn commanded_orientation(&mut self, orientation: UnitQuaternion<f64>) {
        self.last.orientation = orientation;
        self.orientation_from = orientation;
    }

    /// The last tick's output (default before the first).
    pub fn last(&self) -> &MotionTick {
        &self.last
    }

    /// The last stain box the camera reported, kept while a stain behaviour is executing (the
    /// behaviours themselves resolve on the current report).
    pub fn stain_box_m(&self) -> Option<[f64; 4]> {
        self.stain_box_m
    }
}

/// The behaviour `b` needs the stain's box (a cover, or a reach to the stain).
pub fn runs_stain_behaviour(model: &CompiledScenario, b: Option<u16>) -> bool {
    b.is_some_and(|b| {
        matches!(
            model.scenario.controllable[usize::from(b)].kind,
            BehaviourKind::Cover { .. }
                | BehaviourKind::Reach {
                    target: ReachTarget::Stain,
                    ..
                }
        )
    })
}
