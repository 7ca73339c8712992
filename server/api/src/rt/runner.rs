//! The real-time runner: one OS thread stepping a [`LiveSim`] against absolute deadlines.
//!
//! Owns the thread, its pacing policy and the three wait-free SPSC rings (rtrb) that are its
//! only contact with the rest of the server: [`Control`] in, [`Report`] and [`Published`]
//! frames out. The thread never awaits, never takes a lock, and allocates nothing per tick
//! (rings are preallocated; frames are `Copy`; replaced sessions are sent back to be dropped
//! elsewhere). Pacing: deadline `next += tick / speed`, `spin_sleep` until it; a tick that
//! ends after the next deadline is an overrun, and when a whole period is lost the missed
//! ticks are skipped (never burst-caught-up).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rtrb::{Consumer, Producer, RingBuffer};
use spin_sleep::{SpinSleeper, SpinStrategy};

use super::live_sim::LiveSim;
use super::priority::{Priority, lower_current_thread, raise_current_thread};
use super::stats::{LoopStats, StatsAccumulator};

/// Wall-clock pacing of the simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pace {
    /// Simulated seconds per wall second (0.1 .. 100).
    Times(f64),
    /// No sleeping: as fast as the CPU allows.
    Max,
}

impl Pace {
    /// The `speed` command's range (the vocabulary's).
    pub const MIN_FACTOR: f64 = rtlplan_runtime::vocabulary::SPEED_FACTOR.min.unwrap();
    pub const MAX_FACTOR: f64 = rtlplan_runtime::vocabulary::SPEED_FACTOR.max.unwrap();
}

/// A request to the runner. `id` is echoed in the [`Report::Ack`].
pub enum Control<S: LiveSim> {
    Event {
        id: u64,
        event: S::Event,
    },
    Pause {
        id: u64,
    },
    Resume {
        id: u64,
    },
    /// Advance `ticks` ticks; only while paused.
    Step {
        id: u64,
        ticks: u32,
    },
    Speed {
        id: u64,
        pace: Pace,
    },
    /// A request answered by [`Report::Reply`] (or refused with a failed ack when faulted).
    Request {
        id: u64,
        request: S::Request,
    },
    /// Switch the running session to a new model, keeping its state (a live spec edit); the
    /// replaced parts come back as [`Report::Switched`]. Refused (a failed ack) while faulted.
    Switch {
        id: u64,
        switch: S::Switch,
        generation: u64,
    },
    /// Swap in a new, already compiled session; the old one comes back as [`Report::Retired`].
    Replace {
        id: u64,
        sim: Box<S>,
        generation: u64,
    },
}

/// What the runner tells the async side, in order.
pub enum Report<S: LiveSim> {
    /// The control `id` was handled (`ok = false`: refused, e.g. `Step` while running).
    Ack {
        id: u64,
        ok: bool,
        sim_time_s: f64,
    },
    Note {
        generation: u64,
        note: S::Note,
    },
    /// The answer to [`Control::Request`] `id`.
    Reply {
        id: u64,
        reply: S::Reply,
    },
    /// The session's `step` panicked; the runner holds it until a `Replace`.
    Fault {
        generation: u64,
        sim_time_s: f64,
    },
    /// A replaced session, to be dropped off the real-time thread.
    Retired(Box<S>),
    /// What a [`Control::Switch`] replaced, to be dropped off the real-time thread.
    Switched(S::Retired),
}

/// One telemetry sample, published at `frame_hz` of wall time and after every control.
#[derive(Clone, Copy, Debug)]
pub struct Published<F: Copy> {
    pub frame: F,
    pub stats: LoopStats,
    pub paused: bool,
    pub pace: Pace,
    pub generation: u64,
    pub faulted: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct RunnerConfig {
    /// How often a frame is offered to the async side (wall clock).
    pub frame_hz: f64,
    pub pace: Pace,
    pub start_paused: bool,
    pub control_capacity: usize,
    pub report_capacity: usize,
    pub frame_capacity: usize,
    /// Ask the OS for SCHED_FIFO (else a raised nice value) while paced; never while
    /// running flat out (`Pace::Max`), which would starve a core.
    pub realtime_priority: bool,
}

impl Default for RunnerConfig {
    fn default() -> Self {
        RunnerConfig {
            frame_hz: 120.0,
            pace: Pace::Times(1.0),
            start_paused: false,
            control_capacity: 256,
            report_capacity: 8192,
            frame_capacity: 64,
            realtime_priority: true,
        }
    }
}

/// The async side's ends of the rings.
pub struct RunnerPorts<S: LiveSim> {
    pub control: Producer<Control<S>>,
    pub reports: Consumer<Report<S>>,
    pub frames: Consumer<Published<S::Frame>>,
}

/// Join handle plus the counters the thread shares (atomics only).
pub struct RunnerHandle {
    thread: Option<JoinHandle<()>>,
    shutdown: Arc<AtomicBool>,
    pub counters: Arc<RunnerCounters>,
}

#[derive(Default, Debug)]
pub struct RunnerCounters {
    /// Reports (notifications, acks) lost because the async side did not drain in time.
    pub reports_dropped: AtomicU64,
    /// Frames not offered because the frame ring was full.
    pub frames_dropped: AtomicU64,
    /// The thread's scheduling priority now ([`Priority::to_bits`]).
    pub priority_bits: AtomicU64,
}

impl RunnerCounters {
    pub fn priority(&self) -> Priority {
        Priority::from_bits(self.priority_bits.load(Ordering::Relaxed))
    }
}

impl RunnerHandle {
    /// Stop the thread and wait for it.
    pub fn stop(&mut self) {
        self.shutdown.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for RunnerHandle {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Start the runner thread on `sim` (generation 0).
pub fn spawn_runner<S: LiveSim>(
    sim: Box<S>,
    config: RunnerConfig,
) -> std::io::Result<(RunnerHandle, RunnerPorts<S>)> {
    let (control_tx, control_rx) = RingBuffer::new(config.control_capacity);
    let (report_tx, report_rx) = RingBuffer::new(config.report_capacity);
    let (frame_tx, frame_rx) = RingBuffer::new(config.frame_capacity);
    let shutdown = Arc::new(AtomicBool::new(false));
    let counters = Arc::new(RunnerCounters::default());
    let mut thread = Runner {
        sim,
        generation: 0,
        control: control_rx,
        reports: report_tx,
        frames: frame_tx,
        counters: counters.clone(),
        acc: StatsAccumulator::default(),
        paused: config.start_paused,
        pace: config.pace,
        faulted: false,
        frame_period: Duration::from_secs_f64(1.0 / config.frame_hz.clamp(1.0, 1000.0)),
        want_priority: config.realtime_priority,
        priority: Priority::Normal,
        logged_priority: false,
    };
    let stop = shutdown.clone();
    let thread = std::thread::Builder::new()
        .name("rtlplan-rt".into())
        .spawn(move || thread.run(&stop))?;
    Ok((
        RunnerHandle {
            thread: Some(thread),
            shutdown,
            counters,
        },
        RunnerPorts {
            control: control_tx,
            reports: report_rx,
            frames: frame_rx,
        },
    ))
}

struct Runner<S: LiveSim> {
    sim: Box<S>,
    generation: u64,
    control: Consumer<Control<S>>,
    reports: Producer<Report<S>>,
    frames: Producer<Published<S::Frame>>,
    counters: Arc<RunnerCounters>,
    acc: StatsAccumulator,
    paused: bool,
    pace: Pace,
    faulted: bool,
    frame_period: Duration,
    want_priority: bool,
    priority: Priority,
    logged_priority: bool,
}

impl<S: LiveSim> Runner<S> {
    /// Raised while paced, normal while flat out (called at start and on every speed change).
    fn update_priority(&mut self) {
        let want = self.want_priority && self.pace != Pace::Max;
        if want && self.priority == Priority::Normal {
            self.priority = raise_current_thread(!self.logged_priority);
            self.logged_priority = true;
        } else if !want && self.priority != Priority::Normal {
            lower_current_thread(self.priority);
            self.priority = Priority::Normal;
        }
        self.counters
            .priority_bits
            .store(self.priority.to_bits(), Ordering::Relaxed);
    }

    fn run(&mut self, shutdown: &AtomicBool) {
        self.update_priority();
        let sleeper = SpinSleeper::default().with_spin_strategy(SpinStrategy::YieldThread);
        let mut frame = S::Frame::default();
        let mut last_wall = Instant::now();
        let mut next_frame = last_wall;
        let mut next = last_wall;
        while !shutdown.load(Ordering::Acquire) {
            let mut controlled = false;
            while let Ok(c) = self.control.pop() {
                self.handle(c, &mut frame);
                controlled = true;
            }
            if controlled {
                // Resume from now after any control: no catch-up of time spent paused.
                next = Instant::now();
            }
            let now = Instant::now();
            self.acc
                .advance_wall(now.duration_since(last_wall).as_secs_f64());
            last_wall = now;

            if self.paused || self.faulted {
                if now >= next_frame {
                    self.publish(&mut frame);
                    next_frame = now + self.frame_period;
                }
                sleeper.sleep(Duration::from_millis(1));
                next = Instant::now();
                continue;
            }

            let done = match self.pace {
                Pace::Max => {
                    let t0 = Instant::now();
                    self.step_once();
                    let t1 = Instant::now();
                    self.acc.record_step(us(t1 - t0), self.sim.tick_s());
                    next = t1;
                    t1
                }
                Pace::Times(f) => {
                    if now < next {
                        sleeper.sleep_until(next);
                    }
                    let woke = Instant::now();
                    let lateness = woke.saturating_duration_since(next);
                    self.step_once();
                    let done = Instant::now();
                    self.acc
                        .record_tick(us(lateness), us(done - woke), self.sim.tick_s());
                    let period = Duration::from_secs_f64(self.sim.tick_s() / f);
                    next += period;
                    if done > next {
                        let behind = done - next;
                        let skipped = (behind.as_nanos() / period.as_nanos().max(1)) as u64;
                        self.acc.record_overrun(skipped);
                        next += period * skipped as u32;
                    }
                    done
                }
            };
            if done >= next_frame {
                self.publish(&mut frame);
                next_frame += self.frame_period;
                if next_frame < done {
                    next_frame = done + self.frame_period;
                }
            }
        }
    }

    fn step_once(&mut self) {
        let sim = &mut self.sim;
        if catch_unwind(AssertUnwindSafe(|| sim.step())).is_err() {
            self.faulted = true;
            let r = Report::Fault {
                generation: self.generation,
                sim_time_s: self.sim.sim_time_s(),
            };
            self.report(r);
        }
        self.drain_notes();
    }

    fn drain_notes(&mut self) {
        while let Some(note) = self.sim.pop_note() {
            let r = Report::Note {
                generation: self.generation,
                note,
            };
            self.report(r);
        }
    }

    fn report(&mut self, r: Report<S>) {
        // Notifications may flood the ring (a fast-running session, a stalled
        // reader); keep headroom so acks and faults, which a client waits for,
        // are never the ones lost.
        let headroom = (self.reports.buffer().capacity() / 8).max(1);
        if matches!(r, Report::Note { .. }) && self.reports.slots() <= headroom {
            self.counters
                .reports_dropped
                .fetch_add(1, Ordering::Relaxed);
            return;
        }
        if self.reports.push(r).is_err() {
            self.counters
                .reports_dropped
                .fetch_add(1, Ordering::Relaxed);
        }
    }

    fn ack(&mut self, id: u64, ok: bool) {
        let sim_time_s = self.sim.sim_time_s();
        self.report(Report::Ack { id, ok, sim_time_s });
    }

    fn handle(&mut self, c: Control<S>, frame: &mut S::Frame) {
        match c {
            Control::Event { id, event } => {
                let ok = !self.faulted;
                if ok {
                    self.sim.apply(event);
                    self.drain_notes();
                }
                self.ack(id, ok);
            }
            Control::Request { id, request } => {
                if self.faulted {
                    self.ack(id, false);
                } else {
                    let reply = self.sim.request(request);
                    self.drain_notes();
                    self.report(Report::Reply { id, reply });
                }
            }
            Control::Pause { id } => {
                self.paused = true;
                self.ack(id, true);
            }
            Control::Resume { id } => {
                self.paused = false;
                self.ack(id, true);
            }
            Control::Step { id, ticks } => {
                let ok = self.paused && !self.faulted;
                if ok {
                    for _ in 0..ticks {
                        let t0 = Instant::now();
                        self.step_once();
                        self.acc.record_step(us(t0.elapsed()), self.sim.tick_s());
                        if self.faulted {
                            break;
                        }
                    }
                }
                self.ack(id, ok);
            }
            Control::Speed { id, pace } => {
                self.pace = match pace {
                    Pace::Times(f) if f.is_finite() => {
                        Pace::Times(f.clamp(Pace::MIN_FACTOR, Pace::MAX_FACTOR))
                    }
                    Pace::Times(_) => self.pace,
                    Pace::Max => Pace::Max,
                };
                self.update_priority();
                self.ack(id, true);
            }
            Control::Switch {
                id,
                switch,
                generation,
            } => {
                if self.faulted {
                    // The session is broken; the host loads a fresh one instead.
                    drop(switch);
                    self.ack(id, false);
                } else {
                    self.drain_notes();
                    let old = self.sim.switch(switch);
                    self.generation = generation;
                    self.drain_notes();
                    self.report(Report::Switched(old));
                    self.ack(id, true);
                }
            }
            Control::Replace {
                id,
                sim,
                generation,
            } => {
                let old = std::mem::replace(&mut self.sim, sim);
                self.generation = generation;
                self.faulted = false;
                self.drain_notes();
                self.report(Report::Retired(old));
                self.ack(id, true);
            }
        }
        self.publish(frame);
    }

    fn publish(&mut self, frame: &mut S::Frame) {
        self.sim.frame(frame);
        let p = Published {
            frame: *frame,
            stats: self.acc.stats,
            paused: self.paused,
            pace: self.pace,
            generation: self.generation,
            faulted: self.faulted,
        };
        if self.frames.push(p).is_err() {
            self.counters.frames_dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

fn us(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point moving at constant speed; `apply(v)` sets the speed; every 100th tick notes.
    #[derive(Default)]
    struct Toy {
        ticks: u64,
        x: f64,
        v: f64,
        notes: std::collections::VecDeque<u64>,
        panic_at: Option<u64>,
    }

    #[derive(Clone, Copy, Default, Debug, PartialEq)]
    struct ToyFrame {
        ticks: u64,
        x: f64,
    }

    impl LiveSim for Toy {
        type Frame = ToyFrame;
        type Event = f64;
        type Note = u64;
        type Request = f64;
        type Reply = f64;
        /// A switch sets the speed and returns the old one.
        type Switch = f64;
        type Retired = f64;
        fn request(&mut self, scale: f64) -> f64 {
            self.x *= scale;
            self.x
        }
        fn switch(&mut self, v: f64) -> f64 {
            std::mem::replace(&mut self.v, v)
        }
        fn step(&mut self) {
            self.ticks += 1;
            if Some(self.ticks) == self.panic_at {
                panic!("toy panics on purpose");
            }
            self.x += self.v * 1e-3;
            if self.ticks.is_multiple_of(100) {
                self.notes.push_back(self.ticks);
            }
        }
        fn apply(&mut self, v: f64) {
            self.v = v;
        }
        fn frame(&mut self, out: &mut ToyFrame) {
            *out = ToyFrame {
                ticks: self.ticks,
                x: self.x,
            };
        }
        fn pop_note(&mut self) -> Option<u64> {
            self.notes.pop_front()
        }
        fn sim_time_s(&self) -> f64 {
            self.ticks as f64 * 1e-3
        }
        fn tick_s(&self) -> f64 {
            1e-3
        }
    }

    /// Waits for the ack of control `want`; returns (ok, sim time, notes seen, faults seen).
    fn wait_ack(ports: &mut RunnerPorts<Toy>, want: u64) -> (bool, f64, Vec<u64>, usize) {
        let deadline = Instant::now() + Duration::from_secs(10);
        let mut notes = Vec::new();
        let mut faults = 0;
        while Instant::now() < deadline {
            while let Ok(r) = ports.reports.pop() {
                match r {
                    Report::Ack { id, ok, sim_time_s } if id == want => {
                        return (ok, sim_time_s, notes, faults);
                    }
                    Report::Note { note, .. } => notes.push(note),
                    Report::Fault { .. } => faults += 1,
                    _ => {}
                }
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        panic!("no ack for control {want}");
    }

    fn latest(ports: &mut RunnerPorts<Toy>) -> Option<Published<ToyFrame>> {
        let mut last = None;
        while let Ok(p) = ports.frames.pop() {
            last = Some(p);
        }
        last
    }

    #[test]
    fn paused_runner_steps_exactly_on_request() {
        let cfg = RunnerConfig {
            start_paused: true,
            ..RunnerConfig::default()
        };
        let (mut h, mut ports) = spawn_runner(Box::new(Toy::default()), cfg).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        let _ = ports.control.push(Control::Event { id: 1, event: 2.0 });
        assert!(wait_ack(&mut ports, 1).0);
        let _ = ports.control.push(Control::Step { id: 2, ticks: 250 });
        let (ok, t, notes, _) = wait_ack(&mut ports, 2);
        assert!(ok);
        assert!((t - 0.25).abs() < 1e-12, "t = {t}");
        assert_eq!(notes, vec![100, 200]);
        let p = latest(&mut ports).expect("a frame after the control");
        assert_eq!(p.frame.ticks, 250);
        assert!((p.frame.x - 0.5).abs() < 1e-12);
        assert!(p.paused);
        std::thread::sleep(Duration::from_millis(30));
        assert_eq!(
            latest(&mut ports).map(|p| p.frame.ticks),
            Some(250),
            "paused: no progress"
        );
        // Step is refused while running.
        let _ = ports.control.push(Control::Resume { id: 3 });
        wait_ack(&mut ports, 3);
        let _ = ports.control.push(Control::Step { id: 4, ticks: 1 });
        assert!(!wait_ack(&mut ports, 4).0);
        h.stop();
    }

    #[test]
    fn paced_runner_tracks_wall_clock_and_speed() {
        let (mut h, mut ports) =
            spawn_runner(Box::new(Toy::default()), RunnerConfig::default()).unwrap();
        let t0 = Instant::now();
        std::thread::sleep(Duration::from_millis(300));
        let p = latest(&mut ports).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        let sim = p.frame.ticks as f64 * 1e-3;
        // 1x: sim time never runs ahead of wall time; it may lag on a loaded machine.
        assert!(sim <= wall + 0.02, "sim {sim} wall {wall}");
        assert!(sim >= 0.05, "sim {sim} barely advanced in {wall} s");
        let _ = ports.control.push(Control::Speed {
            id: 1,
            pace: Pace::Max,
        });
        let (_, t_before, _, _) = wait_ack(&mut ports, 1);
        std::thread::sleep(Duration::from_millis(200));
        let p = latest(&mut ports).unwrap();
        let ran = p.frame.ticks as f64 * 1e-3 - t_before;
        assert!(
            ran > 0.4,
            "as fast as possible ran only {ran} sim s in 0.2 s wall"
        );
        assert_eq!(p.pace, Pace::Max);
        assert_eq!(
            h.counters.priority(),
            Priority::Normal,
            "flat out never runs with a raised priority"
        );
        // Out-of-range factors are clamped, NaN ignored.
        let _ = ports.control.push(Control::Speed {
            id: 2,
            pace: Pace::Times(1e9),
        });
        wait_ack(&mut ports, 2);
        assert_eq!(
            latest(&mut ports).unwrap().pace,
            Pace::Times(Pace::MAX_FACTOR)
        );
        let _ = ports.control.push(Control::Speed {
            id: 3,
            pace: Pace::Times(f64::NAN),
        });
        wait_ack(&mut ports, 3);
        assert_eq!(
            latest(&mut ports).unwrap().pace,
            Pace::Times(Pace::MAX_FACTOR)
        );
        h.stop();
    }

    /// Requests are answered between ticks by their id; a faulted session refuses them.
    #[test]
    fn requests_get_replies_and_faulted_sessions_refuse() {
        let toy = Toy {
            x: 1.5,
            panic_at: Some(3),
            ..Toy::default()
        };
        let cfg = RunnerConfig {
            start_paused: true,
            ..RunnerConfig::default()
        };
        let (mut h, mut ports) = spawn_runner(Box::new(toy), cfg).unwrap();
        let reply = |ports: &mut RunnerPorts<Toy>, id: u64| {
            let deadline = Instant::now() + Duration::from_secs(10);
            while Instant::now() < deadline {
                while let Ok(r) = ports.reports.pop() {
                    match r {
                        Report::Reply { id: i, reply } if i == id => return Ok(reply),
                        Report::Ack { id: i, ok, .. } if i == id => return Err(ok),
                        _ => {}
                    }
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            panic!("no answer to {id}");
        };
        let _ = ports.control.push(Control::Request {
            id: 1,
            request: 2.0,
        });
        assert_eq!(reply(&mut ports, 1), Ok(3.0));
        let _ = ports.control.push(Control::Request {
            id: 2,
            request: 0.5,
        });
        assert_eq!(reply(&mut ports, 2), Ok(1.5));
        let _ = ports.control.push(Control::Step { id: 3, ticks: 5 });
        wait_ack(&mut ports, 3);
        let _ = ports.control.push(Control::Request {
            id: 4,
            request: 2.0,
        });
        assert_eq!(reply(&mut ports, 4), Err(false), "faulted: refused");
        h.stop();
    }

    #[test]
    fn replace_swaps_and_returns_old_session_and_recovers_from_panic() {
        let toy = Toy {
            panic_at: Some(5),
            ..Toy::default()
        };
        let cfg = RunnerConfig {
            start_paused: true,
            ..RunnerConfig::default()
        };
        let (mut h, mut ports) = spawn_runner(Box::new(toy), cfg).unwrap();
        let _ = ports.control.push(Control::Step { id: 1, ticks: 10 });
        assert_eq!(wait_ack(&mut ports, 1).3, 1, "one fault reported");
        let p = latest(&mut ports).unwrap();
        assert!(p.faulted);
        assert_eq!(p.frame.ticks, 5, "stepping stops at the panic");
        let fresh = Toy {
            x: 7.0,
            ..Toy::default()
        };
        let _ = ports.control.push(Control::Replace {
            id: 2,
            sim: Box::new(fresh),
            generation: 9,
        });
        let deadline = Instant::now() + Duration::from_secs(5);
        let mut retired = None;
        while retired.is_none() && Instant::now() < deadline {
            while let Ok(r) = ports.reports.pop() {
                if let Report::Retired(old) = r {
                    retired = Some(old);
                }
            }
        }
        assert_eq!(retired.expect("old session returned").ticks, 5);
        std::thread::sleep(Duration::from_millis(10));
        let p = latest(&mut ports).unwrap();
        assert_eq!((p.generation, p.faulted, p.frame.x), (9, false, 7.0));
        h.stop();
    }

    /// A switch keeps the state (position, ticks), takes the new generation and returns
    /// what it replaced; a faulted session refuses it.
    #[test]
    fn switch_keeps_the_state_and_faulted_sessions_refuse() {
        let toy = Toy {
            x: 2.0,
            v: 1.0,
            panic_at: Some(20),
            ..Toy::default()
        };
        let cfg = RunnerConfig {
            start_paused: true,
            ..RunnerConfig::default()
        };
        let (mut h, mut ports) = spawn_runner(Box::new(toy), cfg).unwrap();
        let _ = ports.control.push(Control::Step { id: 1, ticks: 10 });
        wait_ack(&mut ports, 1);
        let _ = ports.control.push(Control::Switch {
            id: 2,
            switch: 5.0,
            generation: 4,
        });
        let deadline = Instant::now() + Duration::from_secs(5);
        let (mut switched, mut ack) = (None, None);
        while (switched.is_none() || ack.is_none()) && Instant::now() < deadline {
            while let Ok(r) = ports.reports.pop() {
                match r {
                    Report::Switched(old) => switched = Some(old),
                    Report::Ack { id: 2, ok, .. } => ack = Some(ok),
                    _ => {}
                }
            }
        }
        assert_eq!((switched, ack), (Some(1.0), Some(true)));
        std::thread::sleep(Duration::from_millis(10));
        let p = latest(&mut ports).unwrap();
        assert_eq!(p.generation, 4);
        assert_eq!(p.frame.ticks, 10, "the clock carries on");
        assert!(
            (p.frame.x - 2.01).abs() < 1e-12,
            "the state carries on: {}",
            p.frame.x
        );
        let _ = ports.control.push(Control::Step { id: 3, ticks: 10 });
        wait_ack(&mut ports, 3);
        let p = latest(&mut ports).unwrap();
        assert_eq!(p.frame.ticks, 20);
        assert!(
            (p.frame.x - 2.055).abs() < 1e-12,
            "the new speed: {}",
            p.frame.x
        );
        assert!(p.faulted);
        let _ = ports.control.push(Control::Switch {
            id: 4,
            switch: 9.0,
            generation: 5,
        });
        assert!(!wait_ack(&mut ports, 4).0, "faulted: refused");
        assert_eq!(latest(&mut ports).unwrap().generation, 4);
        h.stop();
    }
}
