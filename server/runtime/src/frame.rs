//! The fixed-size telemetry snapshot of one tick.
//!
//! Owns the [`Frame`] layout and the status bit flags. A frame is `Copy`, has no heap data and
//! is written into a caller-owned buffer by the session's `frame`, so the real-time thread
//! can publish one per tick (or per display frame) without allocating.
//!
//! Decimating readers: `qp_time_max_us` is the largest QP time since the session's last
//! `take_frame`, so a reader at 30 Hz still sees a one-tick spike; a plain `frame` peeks
//! without resetting it.

use serde::Serialize;

pub use crate::safety::MAX_SAFETY_SETS;

/// Bits of [`Frame::status`].
pub mod status {
    /// The task planner found no accepting cycle under the current σ_u; the robot holds.
    pub const DEADLOCK: u32 = 1 << 0;
    /// The planner replanned on this planner tick.
    pub const REPLANNED: u32 = 1 << 1;
    /// A behaviour switch is being mixed (β < 1).
    pub const MIXING: u32 = 1 << 2;
    /// Some reach missed its deadline so far in this run.
    pub const DEADLINE_MISSED: u32 = 1 << 3;
    /// The motion planner fell back to a safe command on this tick (QP failure).
    pub const QP_FALLBACK: u32 = 1 << 4;
    /// A NaN or infinity was caught in the loop so far.
    pub const NON_FINITE: u32 = 1 << 5;
    /// Some safety CBF is below its tolerance on this tick.
    pub const UNSAFE: u32 = 1 << 6;
    /// An external push is being applied.
    pub const PUSHING: u32 = 1 << 7;
    /// The gripper is closed.
    pub const GRIPPER_CLOSED: u32 = 1 << 8;
    /// The person is in the workspace.
    pub const PERSON_PRESENT: u32 = 1 << 9;
    /// Teach mode: compliant robot, task and motion planner paused.
    pub const TEACH: u32 = 1 << 10;
    /// A demonstration is being recorded.
    pub const RECORDING: u32 = 1 << 11;
    /// The planner's counting strategy (bounded synthesis) runs a behaviour other than the
    /// shown plan's next edge: the plan is Algorithm 1's, the strategy deviates from it.
    pub const OFF_PLAN: u32 = 1 << 12;
}

/// State of the scenario's object (eraser / towel).
pub mod object {
    pub const NONE: u8 = 0;
    pub const HELD: u8 = 1;
    pub const FALLING: u8 = 2;
    pub const RESTING: u8 = 3;
}

/// One tick of the closed loop, as seen by telemetry.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Frame {
    pub tick: u64,
    pub sim_time_s: f64,
    pub q_rad: [f64; 7],
    pub dq_rad_s: [f64; 7],
    /// Motor torque the simulated arm applies, gravity compensation included (N·m).
    pub tau_nm: [f64; 7],
    /// Tool-centre point position and orientation (w, x, y, z) in the base frame.
    pub tcp_pos_m: [f64; 3],
    pub tcp_quat: [f64; 4],
    /// The tool orientation the controller's orientation DS tracks (w, x, y, z): a tracked
    /// motion's learned q*(φ), else tool down, blended over a switch's mixing ramp.
    pub tcp_quat_desired: [f64; 4],
    pub tcp_vel_mps: [f64; 3],
    /// Reference velocity sent to the impedance controller.
    pub xdot_ref_mps: [f64; 3],
    /// Current target point x* of the active behaviour.
    pub target_m: [f64; 3],
    /// Index of the executed behaviour in the scenario's controllable list, -1 = hold / idle.
    pub behaviour: i32,
    pub automaton_state: u32,
    /// Bit i = uncontrollable proposition i / controllable proposition i.
    pub sigma_u: u64,
    pub sigma_c: u64,
    /// CLF value of the active behaviour (m²), 0 when none.
    pub clf: f64,
    /// Smallest safety CBF value on this tick (m or m², as each set defines it).
    pub cbf_min: f64,
    /// CBF value of each safety set, in the scenario's order (`Description::cbf_names`), as
    /// the motion planner's QP sees it: planes and boxes in m (a box: its closest face),
    /// spheres in m² (‖x − c‖² − r²). Only the first `cbf_count` entries are set; the rest
    /// are 0.
    pub cbf: [f64; MAX_SAFETY_SETS],
    pub cbf_count: u8,
    /// STL barrier value of an active reach, 0 otherwise.
    pub stl_barrier: f64,
    /// The reach's shrinking ball (paper §V): centre x*, radius √(ε_B² + γ(t)) where
    /// B = ε_B² − ‖x − x*‖² + γ(t) ≥ 0 keeps x inside, deadline t* and the STL clock (both
    /// from the switch). Set only while `reach_active`; zeros otherwise.
    pub reach_active: bool,
    pub reach_center_m: [f64; 3],
    pub reach_radius_m: f64,
    pub reach_deadline_s: f64,
    pub reach_clock_s: f64,
    /// Mixing factor β ∈ [0, 1].
    pub mixing_beta: f64,
    /// QP solve time of this tick (wall clock, so not reproducible across runs).
    pub qp_time_us: f64,
    /// Largest `qp_time_us` since the last `take_frame` (never below `qp_time_us`).
    pub qp_time_max_us: f64,
    pub status: u32,
    pub gripper_width_m: f64,
    pub object_state: u8,
    pub object_pos_m: [f64; 3],
    /// The stain: physically present, detected by the camera, detected box (min x, min y,
    /// max x, max y), fraction covered by wiping.
    pub stain_present: bool,
    pub stain_detected: bool,
    pub stain_box_m: [f64; 4],
    pub stain_covered: f64,
    pub external_force_n: [f64; 3],
    /// Total force the scene's solids exert on the robot through contact (base frame, N).
    pub contact_force_n: [f64; 3],
    /// Normal force the tool (the held pad, or the fingertips) presses on a surface with (N):
    /// what a wipe presses with.
    pub contact_tool_normal_n: f64,
    /// Deepest penetration of the robot's collision spheres into a solid (m; 0 = no contact).
    pub contact_penetration_m: f64,
    /// Samples in the teach recorder (current or stopped, not yet taken).
    pub teach_samples: u32,
    /// Scenario-specific scalar of the environment (pan temperature in °C, towel wetness...).
    pub env_value: f64,
}
