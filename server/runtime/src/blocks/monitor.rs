//! The monitor block: the controllable propositions σ_c (paper Definition 1) and the reach
//! deadlines measured from x(t).
//!
//! Owns the truth value the task planner reads back (the executed behaviour's own monitor,
//! and only while the motion planner really runs it, not a hold for a missing target) and
//! the independent deadline bookkeeping of reach behaviours (paper §V: t* = ‖x(0) − x*‖ / v_u
//! from the switch), measured here from the TCP position, not taken from the motion planner's
//! flag: the open [`ReachEpisode`] is this block's data; closed ones are its output. Must not
//! decide a verdict (the verifier reads the episodes) or touch the robot.

use nalgebra::Vector3;
use rtlplan_motion::{MotionBehaviour, StepOutput as MotionOutput};

use crate::record::ReachEpisode;
use crate::scenario::{BehaviourKind, Scenario};

/// Slack on reach deadlines for the discrete clock and the impedance tracking lag (s).
pub const DEADLINE_TOLERANCE_S: f64 = 0.05;

/// What one monitor tick produced.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MonitorOutput {
    /// Bit i = controllable i is true.
    pub sigma_c: u64,
    /// A reach episode that ended on this tick (reached or not, or missed its deadline).
    pub closed: Option<ReachEpisode>,
}

/// Data of the monitor block.
#[derive(Clone, Copy, Debug, Default)]
pub struct Monitor {
    open: Option<ReachEpisode>,
}

impl Monitor {
    /// One tick at time `t_s` with TCP `x_m`, after the motion planner ran `mb` for the
    /// executed behaviour. No allocation.
    pub fn step(
        &mut self,
        scenario: &Scenario,
        t_s: f64,
        executed: Option<u16>,
        mb: MotionBehaviour,
        out: &MotionOutput,
        x_m: [f64; 3],
    ) -> MonitorOutput {
        let kind = executed.map(|b| &scenario.controllable[usize::from(b)].kind);
        let runs_it =
            !matches!(mb, MotionBehaviour::Hold) || matches!(kind, Some(BehaviourKind::Hold));
        let sigma_c = match executed {
            Some(b) if runs_it && out.truth => 1 << b,
            _ => 0,
        };
        let reach = match (kind, mb) {
            (
                Some(BehaviourKind::Reach {
                    epsilon_m, v_u_mps, ..
                }),
                MotionBehaviour::Reach { target_m, .. },
            ) => Some((*epsilon_m, *v_u_mps, target_m)),
            _ => None,
        };
        let closed = self.track_reach(t_s, Vector3::from(x_m), executed, reach, out);
        MonitorOutput { sigma_c, closed }
    }

    /// The reach episode running now, if any.
    pub fn open_reach(&self) -> Option<ReachEpisode> {
        self.open
    }

    fn track_reach(
        &mut self,
        t: f64,
        x: Vector3<f64>,
        b: Option<u16>,
        reach: Option<(f64, f64, Vector3<f64>)>,
        out: &MotionOutput,
    ) -> Option<ReachEpisode> {
        match (reach, self.open.as_mut()) {
            (Some((eps, v_u, target)), Some(ep)) if ep.behaviour == b.unwrap_or(u16::MAX) => {
                if ep.reached_s.is_none() && (x - target).norm() <= eps {
                    ep.reached_s = Some(t);
                }
                if ep.reached_s.is_none() && t - ep.start_s > ep.deadline_s + DEADLINE_TOLERANCE_S {
                    // Missed: the motion planner restarts the task from here with a new t*.
                    let mut done = *ep;
                    done.missed = true;
                    let d = (x - target).norm();
                    self.open = Some(ReachEpisode {
                        behaviour: done.behaviour,
                        start_s: t,
                        deadline_s: out.stl_deadline_s.unwrap_or(d / v_u),
                        reached_s: None,
                        missed: false,
                    });
                    return Some(done);
                }
                None
            }
            (reach, _) => {
                let closed = self.open.take();
                if let (Some((eps, v_u, target)), Some(bi)) = (reach, b) {
                    let d = (x - target).norm();
                    self.open = Some(ReachEpisode {
                        behaviour: bi,
                        start_s: t,
                        deadline_s: (d / v_u).max(1e-3),
                        reached_s: (d <= eps).then_some(t),
                        missed: false,
                    });
                }
                closed
            }
        }
    }
}
