//! The monitor block: the controllable propositions σ_c (paper Definition 1) and the reach
//! deadlines measured from x(t).
//!
//! Owns the truth value the task planner reads back (the executed behaviour's own monitor,
//! and only while the motion planner really runs it, not a hold for a missing target) and
//! the independent deadline bookkeeping of reach behaviours (paper §V: t* = ‖x(0) − x*‖ / v_u
//! from the switch), measured here from the TCP position, not taken from the motion planner's
//! flag: the open [`ReachEpisode`] is this block's data; closed ones are its output. A push on
//! the arm is a perturbation the deadline does not cover: while one acts, an open reach's
//! clock starts again (t* from where the arm is when the push ends). Must not decide a
//! verdict (the verifier reads the episodes) or touch the robot.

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
    /// executed behaviour; `pushing`: a push acts on the arm. No allocation.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        scenario: &Scenario,
        t_s: f64,
        executed: Option<u16>,
        mb: MotionBehaviour,
        out: &MotionOutput,
        x_m: [f64; 3],
        pushing: bool,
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
        let closed = self.track_reach(
            t_s,
            Vector3::from(x_m),
            executed,
            reach,
            out.stl_deadline_s,
            pushing,
        );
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
        stl_deadline_s: Option<f64>,
        pushing: bool,
    ) -> Option<ReachEpisode> {
        match (reach, self.open.as_mut()) {
            (Some((eps, v_u, target)), Some(ep)) if ep.behaviour == b.unwrap_or(u16::MAX) => {
                if ep.reached_s.is_none() && (x - target).norm() <= eps {
                    ep.reached_s = Some(t);
                }
                if pushing && ep.reached_s.is_none() {
                    // Whiteboard soak seeds 5, 268, 325: a push knocks the eraser out and the
                    // re-grasp starts while the push still acts, with t* ≈ 0.1 s to an eraser
                    // a few cm away; no arm meets that while being pushed off.
                    ep.start_s = t;
                    ep.deadline_s = ((x - target).norm() / v_u).max(1e-3);
                    return None;
                }
                if ep.reached_s.is_none() && t - ep.start_s > ep.deadline_s + DEADLINE_TOLERANCE_S {
                    // Missed: the motion planner restarts the task from here with a new t*.
                    let mut done = *ep;
                    done.missed = true;
                    let d = (x - target).norm();
                    self.open = Some(ReachEpisode {
                        behaviour: done.behaviour,
                        start_s: t,
                        deadline_s: stl_deadline_s.unwrap_or(d / v_u),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn track(m: &mut Monitor, t: f64, x: [f64; 3], pushing: bool) -> Option<ReachEpisode> {
        let reach = Some((0.01, 0.1, Vector3::new(0.3, 0.0, 0.0)));
        m.track_reach(t, Vector3::from(x), Some(2), reach, None, pushing)
    }

    /// A reach 10 cm away at v_u 0.1 m/s owes arrival within 1 s (+ tolerance). A push for
    /// the first 1.5 s: the clock starts again when it ends, so arriving 0.9-1 s later is in
    /// time; without the push the same arrival is a miss.
    #[test]
    fn a_push_restarts_an_open_reach_deadline_from_its_end() {
        for pushed in [true, false] {
            let mut m = Monitor::default();
            let mut closed = Vec::new();
            let mut t = 0.0f64;
            while t < 2.5 {
                let pushing = pushed && t < 1.5;
                // Held 10 cm away until 1.5 s, then straight in at 0.1 m/s.
                let d = if t < 1.5 {
                    0.1
                } else {
                    (0.1 - (t - 1.5) * 0.1).max(0.0)
                };
                closed.extend(track(&mut m, t, [0.3 - d, 0.0, 0.0], pushing));
                t += 0.001;
            }
            let missed = closed.iter().any(|e| e.missed);
            assert_eq!(
                missed, !pushed,
                "pushed {pushed}: {closed:?} open {:?}",
                m.open
            );
            if pushed {
                let ep = m.open.expect("the reach is still open");
                assert!((ep.start_s - 1.5).abs() < 2e-3, "{ep:?}");
                assert!(ep.reached_s.is_some(), "{ep:?}");
            }
        }
    }
}
