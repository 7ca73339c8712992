//! Teach mode's data: the demonstration recorder and what it hands over.
//!
//! Owns [`Recorder`] (TCP position and velocity sampled at [`RECORD_HZ`] into buffers reserved
//! when a recording starts, so a recording tick never allocates; at most
//! [`MAX_RECORD_SAMPLES`], then it stops filling and says so), [`RecordedDemo`] (a finished
//! recording, convertible to `rtlplan-motion`'s [`Demo`]) and [`TeachState`] (what the host
//! shows), and [`TeachMode`] (the session's teach-mode data: on or off, the recorder, the
//! guiding push shown in frames, the tool orientation the teacher set). The compliant control
//! law is the robot crate's teach mode (orientation held when the teacher set one);
//! the session switches to it and feeds the recorder. Learning from recordings and binding
//! the learned motion to a behaviour are the `learned` module's (which reads this one, not the
//! other way round). Must not touch the planner or the motion planner.

use nalgebra::{UnitQuaternion, Vector3};
use rtlplan_motion::Demo;
use serde::Serialize;

/// Recording rate (samples per simulated second).
pub const RECORD_HZ: u32 = 100;

/// Longest recording: two minutes at [`RECORD_HZ`].
pub const MAX_RECORD_SAMPLES: usize = 120 * RECORD_HZ as usize;

/// Simulation ticks between two samples.
pub const RECORD_EVERY_TICKS: u64 = 1000 / RECORD_HZ as u64;

/// One finished recording: times (s, simulated), TCP positions (m) and velocities (m/s).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RecordedDemo {
    pub t_s: Vec<f64>,
    pub pos_m: Vec<[f64; 3]>,
    pub vel_mps: Vec<[f64; 3]>,
    /// TCP orientation quaternions (w, x, y, z), one per sample (empty in recordings made
    /// without one: the learner then learns position only).
    pub quat_wxyz: Vec<[f64; 4]>,
    /// The recording hit [`MAX_RECORD_SAMPLES`] and stopped filling before it was stopped.
    pub truncated: bool,
}

impl RecordedDemo {
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    pub fn duration_s(&self) -> f64 {
        match (self.t_s.first(), self.t_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// As the learner's demonstration (positions and, when recorded for every sample, the
    /// orientation; the learner differentiates its own fit, not the velocities).
    pub fn to_demo(&self) -> Demo {
        let mut demo = Demo::new(
            self.t_s.clone(),
            self.pos_m.iter().map(|p| Vector3::from(*p)).collect(),
        );
        if self.quat_wxyz.len() == self.t_s.len() {
            demo.quat_wxyz = self.quat_wxyz.clone();
        }
        demo
    }
}

/// What the host shows of teach mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TeachState {
    pub teach_mode: bool,
    pub recording: bool,
    /// Samples in the current (or stopped, not yet taken) recording.
    pub samples: usize,
    pub truncated: bool,
}

/// Most tilt of the teach tool orientation from tool down, about each base axis (degrees).
pub const MAX_TOOL_TILT_DEG: f64 = 45.0;

/// Teach mode's data in a session: compliant robot, planner paused, pushes guide the TCP.
#[derive(Debug, Default)]
pub struct TeachMode {
    pub on: bool,
    pub recorder: Recorder,
    /// The guiding push and until when it acts (s), for the frame.
    pub push_n: [f64; 3],
    pub push_until_s: f64,
    /// The tool orientation the teacher set ([`tool_tilt`]): the orientation DS holds it
    /// while the position stays compliant, so a recording carries it. `None`: the
    /// orientation is free (gravity compensation only), as hand guiding leaves it.
    pub tool: Option<UnitQuaternion<f64>>,
}

/// The tool orientation tilted from tool down by `tilt_deg[0]` about base x, then
/// `tilt_deg[1]` about base y (degrees); `Err` with what is wrong when a tilt is not finite or
/// beyond ±[`MAX_TOOL_TILT_DEG`].
pub fn tool_tilt(tilt_deg: [f64; 2]) -> Result<UnitQuaternion<f64>, String> {
    for (axis, v) in ["x", "y"].iter().zip(tilt_deg) {
        if !(v.is_finite() && v.abs() <= MAX_TOOL_TILT_DEG) {
            return Err(format!(
                "tilt about {axis} is {v}°: it must be finite and within ±{MAX_TOOL_TILT_DEG}°"
            ));
        }
    }
    let rx = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt_deg[0].to_radians());
    let ry = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), tilt_deg[1].to_radians());
    Ok(ry * rx * rtlplan_robot::controller::tool_down_orientation())
}

impl TeachMode {
    /// Sample the TCP (`tcp_m`, the robot's velocity and orientation) into a running
    /// recording, on its grid, at time `t_s`.
    pub fn sample(&mut self, tick: u64, t_s: f64, tcp_m: [f64; 3], robot: &rtlplan_robot::Robot) {
        if self.recorder.due(tick) {
            let v: [f64; 3] = robot.tcp_velocity().into();
            let o = robot.tcp_orientation();
            self.recorder
                .tick(tick, t_s, tcp_m, v, [o.w, o.i, o.j, o.k]);
        }
    }

    /// Leave teach mode: a running recording stops (its samples stay to be taken), the
    /// guiding push ends. The caller resumes the task planner.
    pub fn leave(&mut self) {
        self.on = false;
        self.recorder.stop();
        self.push_until_s = 0.0;
        self.tool = None;
    }

    pub fn state(&self) -> TeachState {
        TeachState {
            teach_mode: self.on,
            recording: self.recorder.recording(),
            samples: self.recorder.samples(),
            truncated: self.recorder.truncated(),
        }
    }
}

/// The recorder: idle, recording, or holding a stopped recording until it is taken.
#[derive(Debug, Default)]
pub struct Recorder {
    demo: RecordedDemo,
    recording: bool,
    /// Tick at which the recording started (samples every RECORD_EVERY_TICKS from there).
    start_tick: u64,
}

impl Recorder {
    /// Start a new recording at `tick`, discarding an untaken one. Reserves the whole buffer
    /// (the only allocation of a recording).
    pub fn start(&mut self, tick: u64) {
        self.demo = RecordedDemo {
            t_s: Vec::with_capacity(MAX_RECORD_SAMPLES),
            pos_m: Vec::with_capacity(MAX_RECORD_SAMPLES),
            vel_mps: Vec::with_capacity(MAX_RECORD_SAMPLES),
            quat_wxyz: Vec::with_capacity(MAX_RECORD_SAMPLES),
            truncated: false,
        };
        self.recording = true;
        self.start_tick = tick;
    }

    /// Whether `tick` is on the recording grid of a running recording.
    #[inline]
    pub fn due(&self, tick: u64) -> bool {
        self.recording && (tick - self.start_tick).is_multiple_of(RECORD_EVERY_TICKS)
    }

    /// Called every tick; samples on the recording grid. Never allocates.
    #[inline]
    pub fn tick(
        &mut self,
        tick: u64,
        t_s: f64,
        pos_m: [f64; 3],
        vel_mps: [f64; 3],
        quat_wxyz: [f64; 4],
    ) {
        if !self.due(tick) {
            return;
        }
        if self.demo.t_s.len() >= MAX_RECORD_SAMPLES {
            self.demo.truncated = true;
            return;
        }
        self.demo.t_s.push(t_s);
        self.demo.pos_m.push(pos_m);
        self.demo.vel_mps.push(vel_mps);
        self.demo.quat_wxyz.push(quat_wxyz);
    }

    /// Stop filling; the samples stay until [`Recorder::take`].
    pub fn stop(&mut self) {
        self.recording = false;
    }

    pub fn recording(&self) -> bool {
        self.recording
    }

    /// Stop and hand over the recording (empty if none).
    pub fn take(&mut self) -> RecordedDemo {
        self.recording = false;
        std::mem::take(&mut self.demo)
    }

    pub fn samples(&self) -> usize {
        self.demo.t_s.len()
    }

    pub fn truncated(&self) -> bool {
        self.demo.truncated
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_on_the_grid_and_stops_at_the_bound() {
        let mut r = Recorder::default();
        r.tick(0, 0.0, [0.0; 3], [0.0; 3], [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(r.samples(), 0, "not recording");
        r.start(5);
        for k in 5..(5 + 10 * RECORD_EVERY_TICKS) {
            r.tick(
                k,
                k as f64 * 1e-3,
                [k as f64, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
            );
        }
        assert_eq!(r.samples(), 10);
        let cap = r.demo.t_s.capacity();
        for k in 0..(MAX_RECORD_SAMPLES as u64 * RECORD_EVERY_TICKS + 50) {
            r.tick(5 + k, 0.0, [0.0; 3], [0.0; 3], [0.0, 1.0, 0.0, 0.0]);
        }
        assert_eq!(r.samples(), MAX_RECORD_SAMPLES);
        assert!(r.truncated());
        assert_eq!(r.demo.t_s.capacity(), cap, "the buffer grew");
        r.stop();
        r.tick(7, 0.0, [0.0; 3], [0.0; 3], [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(r.samples(), MAX_RECORD_SAMPLES);
        let d = r.take();
        assert_eq!(d.len(), MAX_RECORD_SAMPLES);
        assert_eq!(d.pos_m[1], [15.0, 0.0, 0.0]);
        assert!((d.t_s[1] - d.t_s[0] - 0.01).abs() < 1e-12);
        assert_eq!(r.samples(), 0);
        assert_eq!(d.to_demo().pos_m.len(), d.len());
    }
}
