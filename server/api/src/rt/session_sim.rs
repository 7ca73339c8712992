//! The runtime's [`Session`] as the runner's [`LiveSim`].
//!
//! Owns only the mapping, and the teach requests ([`TeachRequest`]) the server sends between
//! ticks. Events reaching the runner were validated on the async side (`EventKind::validate`
//! and the proposition range), so `apply` cannot fail here.

use rtlplan_runtime::session::Switch;
use rtlplan_runtime::teach::RecordedDemo;
use rtlplan_runtime::{Error, EventKind, Frame, Notification, Session, TICK_S};

/// Teach-mode operations on the live session (web/NEEDS.md §6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TeachRequest {
    Mode(bool),
    StartRecording,
    StopRecording,
    /// Hold the tool tilted from tool down (about base x, then y, degrees).
    ToolTilt([f64; 2]),
}

/// Their answers. A stopped recording is moved out whole (its buffer was reserved when the
/// recording started: nothing is allocated on the real-time thread).
#[derive(Debug)]
pub enum TeachReply {
    Mode { teach_mode: bool },
    Started,
    Tilted,
    Stopped(RecordedDemo),
    Refused(Error),
}

use super::live_sim::LiveSim;

impl LiveSim for Session {
    type Frame = Frame;
    type Event = EventKind;
    type Note = Notification;
    type Request = TeachRequest;
    type Reply = TeachReply;
    type Switch = Box<Switch>;
    /// The same box, holding what the switch replaced (nothing allocated or freed here).
    type Retired = Box<Switch>;

    fn switch(&mut self, mut s: Box<Switch>) -> Box<Switch> {
        self.switch_model(&mut s);
        s
    }

    fn request(&mut self, r: TeachRequest) -> TeachReply {
        match r {
            TeachRequest::Mode(on) => {
                self.set_teach_mode(on);
                TeachReply::Mode {
                    teach_mode: self.teach_state().teach_mode,
                }
            }
            TeachRequest::StartRecording => match self.start_recording() {
                Ok(()) => TeachReply::Started,
                Err(e) => TeachReply::Refused(e),
            },
            TeachRequest::StopRecording => match self.stop_recording() {
                Ok(d) => TeachReply::Stopped(d),
                Err(e) => TeachReply::Refused(e),
            },
            TeachRequest::ToolTilt(tilt_deg) => match self.set_teach_tool_tilt(tilt_deg) {
                Ok(()) => TeachReply::Tilted,
                Err(e) => TeachReply::Refused(e),
            },
        }
    }

    fn step(&mut self) {
        Session::step(self);
    }

    fn apply(&mut self, event: EventKind) {
        // Validated by the caller; a refusal would only repeat what the caller said already.
        let _ = Session::apply(self, event);
    }

    fn frame(&mut self, out: &mut Frame) {
        Session::take_frame(self, out);
    }

    fn pop_note(&mut self) -> Option<Notification> {
        self.poll_notification()
    }

    fn sim_time_s(&self) -> f64 {
        Session::sim_time_s(self)
    }

    fn tick_s(&self) -> f64 {
        TICK_S
    }
}
