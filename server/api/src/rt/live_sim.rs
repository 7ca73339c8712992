//! What the real-time runner steps, as a trait, so the runner is tested on its own.
//!
//! Owns [`LiveSim`] only. The server's implementation is `rtlplan_runtime::Session`
//! (see `session_sim.rs`); unit tests use a toy. Implementations must not allocate in
//! `step`, `apply`, `frame` or `switch`: they run on the real-time thread.

/// A simulation the runner advances one fixed tick at a time.
pub trait LiveSim: Send + 'static {
    /// Fixed-size telemetry snapshot (copied into a ring buffer, so no heap data).
    type Frame: Copy + Default + Send + 'static;
    /// A command for the simulated world (already validated by the caller).
    type Event: Copy + Send + 'static;
    /// A rare, variable-size notification, moved out to the host.
    type Note: Send + 'static;
    /// A rare request that needs an answer (teach mode, recordings), handled between ticks.
    type Request: Send + 'static;
    /// Its answer, moved out to the host (may own heap data, e.g. a recorded demonstration).
    type Reply: Send + 'static;
    /// A new model for the running simulation, prepared off the real-time thread; the
    /// simulation's state (the world) carries over.
    type Switch: Send + 'static;
    /// What a switch replaced, moved out to be dropped off the real-time thread.
    type Retired: Send + 'static;

    /// Advance one tick of `tick_s()` simulated seconds.
    fn step(&mut self);
    /// Apply an event at the current sim time.
    fn apply(&mut self, event: Self::Event);
    /// Write the current state into `out` for publication. `&mut`: a frame may summarise the
    /// ticks since the previous one (the runtime's QP-time maximum), and taking it starts a
    /// new window.
    fn frame(&mut self, out: &mut Self::Frame);
    /// Answer a request between two ticks.
    fn request(&mut self, request: Self::Request) -> Self::Reply;
    /// Run `switch`'s model from the next tick on, keeping the state; between two ticks.
    fn switch(&mut self, switch: Self::Switch) -> Self::Retired;
    /// Take the oldest pending notification.
    fn pop_note(&mut self) -> Option<Self::Note>;
    fn sim_time_s(&self) -> f64;
    /// Simulated seconds per `step` (1 ms for the runtime).
    fn tick_s(&self) -> f64;
}
