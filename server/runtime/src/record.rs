//! What a run records for verification and for the trace files.
//!
//! Owns the letter log (planner-rate (σ_u, σ_c) letters, stored as runs of equal letters so a
//! long stable stretch costs one entry), the run statistics, and the trace (rows at the
//! scenario's trace rate). Buffers are reserved up front; pushes happen only when a letter
//! changes or at the trace rate. [`RunRecord`] is what a run hands its verifier.

use serde::Serialize;

use crate::compiled::CompiledScenario;
use crate::event::EventKind;
use crate::frame::Frame;
use crate::penetration::PenetrationWatch;
use crate::safety::{MAX_SAFETY_SETS, SafetyModel, SafetyWatch};

/// What a run leaves for its verifier (`verify::summarize`): the compiled scenario it
/// ran, its seed and length, the letter log, the statistics and the reach episode still open.
/// Borrowed from the session (or from anything else that ran the loop).
#[derive(Clone, Copy)]
pub struct RunRecord<'a> {
    pub model: &'a CompiledScenario,
    pub seed: u64,
    pub sim_time_s: f64,
    pub letters: &'a LetterLog,
    pub stats: &'a RunStats,
    /// The reach episode running at the end, if any (closed ones are in `stats.reach_log`).
    pub open_reach: Option<ReachEpisode>,
}

/// Planner-rate letters as runs: `(letter, repetitions)`; bit i = i-th oracle AP. A run also
/// ends when the planner's automaton state changes, so [`LetterLog::states`] gives the state
/// of each run (the verifier's lasso closes where the run repeats a (state, letter) pair).
#[derive(Clone, Debug, Default)]
pub struct LetterLog {
    runs: Vec<(u64, u64)>,
    states: Vec<u32>,
    total: u64,
}

impl LetterLog {
    pub fn new() -> LetterLog {
        LetterLog {
            runs: Vec::with_capacity(4096),
            states: Vec::with_capacity(4096),
            total: 0,
        }
    }

    /// One planner tick: its oracle `letter` and the automaton `state` the planner is in.
    pub fn push(&mut self, letter: u64, state: u32) {
        self.total += 1;
        match (self.runs.last_mut(), self.states.last()) {
            (Some((l, n)), Some(&q)) if *l == letter && q == state => *n += 1,
            _ => {
                self.runs.push((letter, 1));
                self.states.push(state);
            }
        }
    }

    /// The automaton state of each run, parallel to [`LetterLog::runs`].
    pub fn states(&self) -> &[u32] {
        &self.states
    }

    pub fn runs(&self) -> &[(u64, u64)] {
        &self.runs
    }

    /// Number of letters sampled.
    pub fn len(&self) -> u64 {
        self.total
    }

    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// Every letter, expanded (for formulas that are not stutter-invariant).
    pub fn expanded(&self) -> Vec<u64> {
        let mut v = Vec::with_capacity(self.total as usize);
        for &(l, n) in &self.runs {
            v.extend(std::iter::repeat_n(l, n as usize));
        }
        v
    }
}

/// Counters and extremes the summary reports.
#[derive(Clone, Debug, Serialize)]
pub struct RunStats {
    pub switches: u32,
    pub replans: u32,
    pub deadlocks: u32,
    #[serde(skip)]
    pub in_deadlock: bool,
    pub planner_violations: u32,
    /// Planner ticks.
    pub planner_ticks: u32,
    /// Planner ticks outside the measurement-lag strategy's guarantee ("outside
    /// guarantees": the session's letters left it, the spec is not realizable with
    /// measured behaviours, or no strategy; issue 12, `rtlplan_planner::game::lag`).
    pub planner_ticks_outside_guarantees: u32,
    pub events: u32,
    pub reaches: u32,
    /// Reach deadlines missed, measured by the session from x(t).
    pub deadline_misses: u32,
    /// Deadline misses the motion planner itself reported.
    pub motion_deadline_misses: u32,
    /// Every closed reach episode (the running one is the monitor's).
    pub reach_log: Vec<ReachEpisode>,
    pub qp_failures: u64,
    pub non_finite: bool,
    /// The safety margins: per set over the run and outside perturbation windows, the push
    /// windows and recoveries.
    #[serde(flatten)]
    pub safety: SafetyWatch,
    /// The deepest penetrations of the robot into the scene's solids, inside and outside
    /// the push windows.
    #[serde(skip)]
    pub penetration: PenetrationWatch,
    /// Executed behaviour sequence (index, None = hold/idle), consecutive repeats merged.
    pub behaviours: Vec<Option<u16>>,
    /// When each behaviour started (s), parallel to `behaviours`.
    pub behaviour_start_s: Vec<f64>,
    /// Applied events (time, kind).
    pub applied: Vec<(f64, EventKind)>,
}

impl RunStats {
    pub fn new(safety: &SafetyModel) -> RunStats {
        RunStats {
            switches: 0,
            replans: 0,
            deadlocks: 0,
            in_deadlock: false,
            planner_violations: 0,
            planner_ticks: 0,
            planner_ticks_outside_guarantees: 0,
            events: 0,
            reaches: 0,
            deadline_misses: 0,
            motion_deadline_misses: 0,
            reach_log: Vec::with_capacity(64),
            qp_failures: 0,
            non_finite: false,
            safety: SafetyWatch::new(safety),
            penetration: PenetrationWatch::default(),
            behaviours: Vec::with_capacity(256),
            behaviour_start_s: Vec::with_capacity(256),
            applied: Vec::with_capacity(64),
        }
    }

    pub fn record_behaviour(&mut self, b: Option<u16>, t_s: f64) {
        if self.behaviours.last() != Some(&b) {
            self.behaviours.push(b);
            self.behaviour_start_s.push(t_s);
        }
    }

    pub fn record_event(&mut self, t_s: f64, e: EventKind) {
        self.applied.push((t_s, e));
    }
}

/// One execution of a reach behaviour: started at the switch, with deadline t* (relative).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReachEpisode {
    pub behaviour: u16,
    pub start_s: f64,
    pub deadline_s: f64,
    /// First time within ε of the target.
    pub reached_s: Option<f64>,
    pub missed: bool,
}

/// One trace row (a subset of the frame, at the trace rate), enough for a replay to draw the
/// robot, the stain, the object and the reach ball. Field meanings as in [`Frame`].
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TraceRow {
    pub t_s: f64,
    pub q_rad: [f64; 7],
    /// Joint velocities and motor torques, for the MCAP file only: skipped in trace.json so
    /// its rows keep the CSV's columns one for one.
    #[serde(skip)]
    pub dq_rad_s: [f64; 7],
    #[serde(skip)]
    pub tau_nm: [f64; 7],
    pub tcp_pos_m: [f64; 3],
    pub tcp_vel_mps: [f64; 3],
    pub xdot_ref_mps: [f64; 3],
    pub target_m: [f64; 3],
    pub sigma_u: u64,
    pub sigma_c: u64,
    pub behaviour: i32,
    pub automaton_state: u32,
    pub clf: f64,
    pub cbf_min: f64,
    pub stl_barrier: f64,
    pub qp_time_us: f64,
    pub status: u32,
    pub force_n: [f64; 3],
    pub cbf: [f64; MAX_SAFETY_SETS],
    pub cbf_count: u8,
    pub reach_active: bool,
    pub reach_center_m: [f64; 3],
    pub reach_radius_m: f64,
    pub reach_deadline_s: f64,
    pub reach_clock_s: f64,
    pub stain_present: bool,
    pub stain_detected: bool,
    pub stain_box_m: [f64; 4],
    pub stain_covered: f64,
    pub object_state: u8,
    pub object_pos_m: [f64; 3],
    pub gripper_width_m: f64,
    pub contact_force_n: [f64; 3],
    pub contact_tool_normal_n: f64,
    pub contact_penetration_m: f64,
}

impl TraceRow {
    pub fn from_frame(f: &Frame) -> TraceRow {
        TraceRow {
            t_s: f.sim_time_s,
            q_rad: f.q_rad,
            dq_rad_s: f.dq_rad_s,
            tau_nm: f.tau_nm,
            tcp_pos_m: f.tcp_pos_m,
            tcp_vel_mps: f.tcp_vel_mps,
            xdot_ref_mps: f.xdot_ref_mps,
            target_m: f.target_m,
            sigma_u: f.sigma_u,
            sigma_c: f.sigma_c,
            behaviour: f.behaviour,
            automaton_state: f.automaton_state,
            clf: f.clf,
            cbf_min: f.cbf_min,
            stl_barrier: f.stl_barrier,
            qp_time_us: f.qp_time_us,
            status: f.status,
            force_n: f.external_force_n,
            cbf: f.cbf,
            cbf_count: f.cbf_count,
            reach_active: f.reach_active,
            reach_center_m: f.reach_center_m,
            reach_radius_m: f.reach_radius_m,
            reach_deadline_s: f.reach_deadline_s,
            reach_clock_s: f.reach_clock_s,
            stain_present: f.stain_present,
            stain_detected: f.stain_detected,
            stain_box_m: f.stain_box_m,
            stain_covered: f.stain_covered,
            object_state: f.object_state,
            object_pos_m: f.object_pos_m,
            gripper_width_m: f.gripper_width_m,
            contact_force_n: f.contact_force_n,
            contact_tool_normal_n: f.contact_tool_normal_n,
            contact_penetration_m: f.contact_penetration_m,
        }
    }
}

#[derive(Clone, Debug, Default)]
pub struct Trace {
    pub rows: Vec<TraceRow>,
}

impl Trace {
    pub fn with_capacity(n: usize) -> Trace {
        Trace {
            rows: Vec::with_capacity(n),
        }
    }

    pub fn push(&mut self, r: TraceRow) {
        self.rows.push(r);
    }

    pub const CSV_HEADER: &'static str = "t_s,q1,q2,q3,q4,q5,q6,q7,x,y,z,vx,vy,vz,xdot_ref_x,xdot_ref_y,xdot_ref_z,target_x,target_y,target_z,sigma_u,sigma_c,behaviour,automaton_state,clf,cbf_min,stl_barrier,qp_time_us,status,fx,fy,fz,cbf_1,cbf_2,cbf_3,cbf_4,cbf_5,cbf_6,cbf_count,reach_active,reach_x,reach_y,reach_z,reach_radius_m,reach_deadline_s,reach_clock_s,stain_present,stain_detected,stain_min_x,stain_min_y,stain_max_x,stain_max_y,stain_covered,object_state,object_x,object_y,object_z,gripper_width_m,contact_fx,contact_fy,contact_fz,contact_tool_normal_n,contact_penetration_m";

    /// The trace as CSV (header + one line per row).
    pub fn to_csv(&self) -> String {
        use std::fmt::Write;
        let mut s = String::with_capacity(self.rows.len() * 256 + 512);
        s.push_str(Self::CSV_HEADER);
        s.push('\n');
        for r in &self.rows {
            let _ = write!(s, "{:.4}", r.t_s);
            for v in r.q_rad {
                let _ = write!(s, ",{v:.6}");
            }
            for v in r
                .tcp_pos_m
                .iter()
                .chain(&r.tcp_vel_mps)
                .chain(&r.xdot_ref_mps)
                .chain(&r.target_m)
            {
                let _ = write!(s, ",{v:.6}");
            }
            let _ = write!(
                s,
                ",{},{},{},{},{:.6e},{:.6e},{:.6e},{:.2},{},{:.3},{:.3},{:.3}",
                r.sigma_u,
                r.sigma_c,
                r.behaviour,
                r.automaton_state,
                r.clf,
                r.cbf_min,
                r.stl_barrier,
                r.qp_time_us,
                r.status,
                r.force_n[0],
                r.force_n[1],
                r.force_n[2]
            );
            // Per-set CBFs: empty cells past the scenario's sets.
            for (i, v) in r.cbf.iter().enumerate() {
                if i < usize::from(r.cbf_count) {
                    let _ = write!(s, ",{v:.6e}");
                } else {
                    s.push(',');
                }
            }
            let _ = write!(s, ",{},{}", r.cbf_count, u8::from(r.reach_active));
            for v in r.reach_center_m {
                let _ = write!(s, ",{v:.6}");
            }
            let _ = write!(
                s,
                ",{:.6},{:.4},{:.4},{},{}",
                r.reach_radius_m,
                r.reach_deadline_s,
                r.reach_clock_s,
                u8::from(r.stain_present),
                u8::from(r.stain_detected)
            );
            for v in r.stain_box_m {
                let _ = write!(s, ",{v:.6}");
            }
            let _ = write!(s, ",{:.4},{}", r.stain_covered, r.object_state);
            for v in r.object_pos_m {
                let _ = write!(s, ",{v:.6}");
            }
            let _ = write!(s, ",{:.6}", r.gripper_width_m);
            for v in r.contact_force_n {
                let _ = write!(s, ",{v:.4}");
            }
            let _ = write!(
                s,
                ",{:.4},{:.6}",
                r.contact_tool_normal_n, r.contact_penetration_m
            );
            s.push('\n');
        }
        s
    }
}
