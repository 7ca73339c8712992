//! The runtime's [`Session`] as the runner's [`LiveSim`].
//!
//! Owns only the mapping. Events reaching the runner were validated on the async side
//! (`EventKind::validate` and the proposition range), so `apply` cannot fail here.

use rtlplan_runtime::{EventKind, Frame, Notification, Session, TICK_S};

use super::live_sim::LiveSim;

impl LiveSim for Session {
    type Frame = Frame;
    type Event = EventKind;
    type Note = Notification;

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
