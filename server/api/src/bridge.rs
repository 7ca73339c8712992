//! The async side of the real-time runner: commands in, telemetry fanned out.
//!
//! Owns [`Live`]: the control ring's producer (behind a mutex only tokio tasks take; the
//! runner thread never sees it), the pending acks, the atomic session swap and the in-place
//! model switch of a live spec edit ([`Live::load_model`]), and one bridge
//! task that drains the runner's rings every 5 ms, publishes the latest frame (serialised
//! once, at most 60 Hz) through a `watch`, and notifications/descriptions through a
//! `broadcast`. Slow receivers skip; nothing here ever blocks the runner.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, RwLock, Weak};
use std::time::{Duration, Instant};

use axum::extract::ws::Utf8Bytes;
use rtlplan_runtime::env::stain::Stain;
use rtlplan_runtime::session::{Switch, describe};
use rtlplan_runtime::{CompiledScenario, EventKind, Frame, Notification, Scenario, Session};
use serde_json::{Value, json};
use tokio::sync::{broadcast, oneshot, watch};

use crate::error::{ApiError, Detail};
use crate::rt::runner::{RunnerConfig, RunnerCounters};
use crate::rt::{
    Control, Published, Report, RunnerHandle, RunnerPorts, TeachReply, TeachRequest, spawn_runner,
};
use crate::wire::{Command, Names, Plan, Planned, frame_json, notification_json, plan_command};

/// The answer of the runner to one control.
#[derive(Clone, Copy, Debug)]
pub struct Ack {
    pub ok: bool,
    pub sim_time_s: f64,
}

/// The live session's static side: scenario, names and description, per generation.
pub struct Current {
    pub generation: u64,
    pub scenario: Arc<Scenario>,
    /// The compiled scenario the session runs (teach binds derive new ones from it).
    pub model: Arc<CompiledScenario>,
    pub seed: u64,
    pub names: Names,
    /// The runtime's `describe()` as JSON.
    pub description: Value,
    /// `{"op":"description", ...}`, serialised once.
    pub description_msg: Utf8Bytes,
    /// The scenario's stain model, to refuse a stain off the board or out of the robot's
    /// reach before it reaches the session (as a timeline would be refused).
    stain_check: Option<Stain>,
}

/// The newest frame, serialised once for every client.
pub struct Latest {
    pub seq: u64,
    pub published: Option<Published<Frame>>,
    pub json: Utf8Bytes,
}

pub struct Live {
    control: Mutex<rtrb::Producer<Control<Session>>>,
    pending: Mutex<HashMap<u64, oneshot::Sender<Ack>>>,
    /// Requests waiting for a reply; `None` = refused (the session is faulted).
    pending_replies: Mutex<HashMap<u64, oneshot::Sender<Option<TeachReply>>>>,
    next_id: AtomicU64,
    next_generation: AtomicU64,
    latest_tx: watch::Sender<Arc<Latest>>,
    events_tx: broadcast::Sender<Utf8Bytes>,
    /// (current, previous): frames of the previous generation may still be in flight.
    current: RwLock<(Arc<Current>, Arc<Current>)>,
    load_lock: tokio::sync::Mutex<()>,
    runner: Mutex<Option<RunnerHandle>>,
    pub counters: Arc<RunnerCounters>,
    compile_timeout: Duration,
}

fn current_of(model: &Arc<CompiledScenario>, seed: u64, generation: u64) -> Current {
    let scenario = Arc::new(model.scenario.clone());
    let stain_check = scenario.scene.board.clone().map(|b| {
        Stain::new(
            b,
            scenario.environment.camera.clone(),
            scenario.environment.stain.clone(),
        )
    });
    let described = describe(model);
    let cbf_names = described.cbf_names.clone();
    let description = serde_json::to_value(described).unwrap_or(Value::Null);
    let msg = json!({ "op": "description", "description": description }).to_string();
    Current {
        generation,
        names: Names::of(&scenario).with_cbf(cbf_names),
        scenario,
        model: model.clone(),
        stain_check,
        seed,
        description,
        description_msg: msg.into(),
    }
}

impl Live {
    /// Start the runner thread on `session` and the bridge task on the current tokio runtime.
    pub fn start(
        session: Session,
        start_paused: bool,
        rt_priority: bool,
        compile_timeout: Duration,
    ) -> std::io::Result<Arc<Live>> {
        let cur = Arc::new(current_of(session.model(), session.seed(), 0));
        let cfg = RunnerConfig {
            start_paused,
            realtime_priority: rt_priority,
            ..RunnerConfig::default()
        };
        let (handle, ports) = spawn_runner(Box::new(session), cfg)?;
        let (latest_tx, _) = watch::channel(Arc::new(Latest {
            seq: 0,
            published: None,
            json: Utf8Bytes::from_static(""),
        }));
        let (events_tx, _) = broadcast::channel(1024);
        let RunnerPorts {
            control,
            reports,
            frames,
        } = ports;
        let live = Arc::new(Live {
            control: Mutex::new(control),
            pending: Mutex::new(HashMap::new()),
            pending_replies: Mutex::new(HashMap::new()),
            next_id: AtomicU64::new(1),
            next_generation: AtomicU64::new(1),
            latest_tx,
            events_tx,
            current: RwLock::new((cur.clone(), cur)),
            load_lock: tokio::sync::Mutex::new(()),
            counters: handle.counters.clone(),
            runner: Mutex::new(Some(handle)),
            compile_timeout,
        });
        tokio::spawn(bridge_task(Arc::downgrade(&live), reports, frames));
        Ok(live)
    }

    pub fn current(&self) -> Arc<Current> {
        self.current
            .read()
            .map(|c| c.0.clone())
            .unwrap_or_else(|p| p.into_inner().0.clone())
    }

    fn current_for(&self, generation: u64) -> Arc<Current> {
        let g = self.current.read().unwrap_or_else(|p| p.into_inner());
        if g.1.generation == generation {
            g.1.clone()
        } else {
            g.0.clone()
        }
    }

    pub fn latest(&self) -> Arc<Latest> {
        self.latest_tx.borrow().clone()
    }

    pub fn subscribe_frames(&self) -> watch::Receiver<Arc<Latest>> {
        self.latest_tx.subscribe()
    }

    pub fn subscribe_events(&self) -> broadcast::Receiver<Utf8Bytes> {
        self.events_tx.subscribe()
    }

    /// Send one control and wait for the runner's ack (2 s).
    pub async fn control(
        &self,
        make: impl FnOnce(u64) -> Control<Session>,
    ) -> Result<Ack, ApiError> {
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        let (tx, rx) = oneshot::channel();
        self.pending
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(id, tx);
        let pushed = self
            .control
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(make(id));
        if pushed.is_err() {
            self.pending
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .remove(&id);
            return Err(ApiError::too_many(
                "busy",
                "the real-time session's command queue is full; retry",
            ));
        }
        match tokio::time::timeout(Duration::from_secs(2), rx).await {
            Ok(Ok(ack)) => Ok(ack),
            _ => {
                self.pending
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .remove(&id);
                Err(ApiError::unavailable(
                    "session_unresponsive",
                    "the real-time session did not answer within 2 s",
                ))
            }
        }
    }

    /// Validate and apply a client command.
    pub async fn command(&self, cmd: &Command) -> Result<Ack, ApiError> {
        let cur = self.current();
        match plan_command(cmd, &cur.scenario, 0)? {
            Planned::Reset => {
                // The same compiled model (a bound learned motion included), from t = 0.
                self.replace_model(cur.model.clone(), cur.seed).await?;
                Ok(Ack {
                    ok: true,
                    sim_time_s: 0.0,
                })
            }
            Planned::Control(c) => {
                if let Control::Event {
                    event: EventKind::PlaceStain { center_m, size_m },
                    ..
                } = &c
                    && cur.stain_check.is_some()
                {
                    let (center_m, size_m) = (*center_m, *size_m);
                    let c2 = cur.clone();
                    // The first check of a board computes its reachable grid (IK): off the
                    // async workers.
                    let verdict = tokio::task::spawn_blocking(move || {
                        c2.stain_check.as_ref().map(|s| s.check(center_m, size_m))
                    })
                    .await
                    .map_err(|_| ApiError::internal("the stain check panicked"))?;
                    if let Some(Err(m)) = verdict {
                        return Err(ApiError::invalid("invalid_command", m.clone())
                            .with_details(vec![Detail::field("command.center_m", m)]));
                    }
                }
                let ack = self
                    .control(move |id| match c {
                        Control::Event { event, .. } => Control::Event { id, event },
                        Control::Pause { .. } => Control::Pause { id },
                        Control::Resume { .. } => Control::Resume { id },
                        Control::Step { ticks, .. } => Control::Step { id, ticks },
                        Control::Speed { pace, .. } => Control::Speed { id, pace },
                        Control::Replace {
                            sim, generation, ..
                        } => Control::Replace {
                            id,
                            sim,
                            generation,
                        },
                        Control::Switch {
                            switch, generation, ..
                        } => Control::Switch {
                            id,
                            switch,
                            generation,
                        },
                        Control::Request { request, .. } => Control::Request { id, request },
                    })
                    .await?;
                if !ack.ok {
                    let m = match cmd.word.wire {
                        "step" => {
                            "step only applies while the session is paused (send pause first)"
                        }
                        _ => "the session is faulted; load a scenario or reset",
                    };
                    return Err(ApiError::conflict("not_applicable", m));
                }
                Ok(ack)
            }
        }
    }

    /// Send a teach request and wait for the runner's reply (2 s).
    pub async fn request(&self, request: TeachRequest) -> Result<TeachReply, ApiError> {
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        let (tx, rx) = oneshot::channel();
        self.pending_replies
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(id, tx);
        let pushed = self
            .control
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(Control::Request { id, request });
        let forget = || {
            self.pending_replies
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .remove(&id);
        };
        if pushed.is_err() {
            forget();
            return Err(ApiError::too_many(
                "busy",
                "the real-time session's command queue is full; retry",
            ));
        }
        match tokio::time::timeout(Duration::from_secs(2), rx).await {
            Ok(Ok(Some(reply))) => Ok(reply),
            Ok(Ok(None)) => Err(ApiError::conflict(
                "not_applicable",
                "the session is faulted; load a scenario or reset",
            )),
            _ => {
                forget();
                Err(ApiError::unavailable(
                    "session_unresponsive",
                    "the real-time session did not answer within 2 s",
                ))
            }
        }
    }

    /// Run `model` on the live session with `seed`. In the session's world (the same scene,
    /// robot and environment models: a live spec edit, or a scenario that keeps the scene) the
    /// session switches in place: the robot, its object, the stains and the clock carry on,
    /// the new automaton starts from its initial state on the current σ_u and the motion mixes
    /// in from the current velocity (`Session::switch_model`); another seed reseeds the
    /// environment's random stream from there on. Otherwise, or when the session is faulted,
    /// a fresh session replaces it ([`Live::replace_model`]).
    pub async fn load_model(
        &self,
        model: Arc<CompiledScenario>,
        seed: u64,
    ) -> Result<Arc<Current>, ApiError> {
        self.switch_in(model, seed, false).await
    }

    /// A teach bind: [`Live::load_model`] on the rebound model with the session's seed,
    /// leaving teach mode at the switch (the taught motion runs from the robot's pose).
    pub async fn bind_model(&self, model: Arc<CompiledScenario>) -> Result<Arc<Current>, ApiError> {
        let seed = self.current().seed;
        self.switch_in(model, seed, true).await
    }

    async fn switch_in(
        &self,
        model: Arc<CompiledScenario>,
        seed: u64,
        leave_teach: bool,
    ) -> Result<Arc<Current>, ApiError> {
        let _serial = self.load_lock.lock().await;
        let cur = self.current();
        let faulted = self.latest().published.is_some_and(|p| p.faulted);
        if !faulted && let Ok(switch) = Switch::new(&cur.model, model.clone()) {
            let switch = if seed == cur.seed {
                switch
            } else {
                switch.with_seed(seed)
            };
            let switch = if leave_teach {
                switch.leaving_teach_mode()
            } else {
                switch
            };
            let generation = self.next_generation.fetch_add(1, Ordering::Relaxed);
            let next = Arc::new(current_of(&model, seed, generation));
            self.set_current(next.clone());
            let switch = Box::new(switch);
            match self
                .control(move |id| Control::Switch {
                    id,
                    switch,
                    generation,
                })
                .await
            {
                Ok(ack) if ack.ok => {
                    let _ = self.events_tx.send(next.description_msg.clone());
                    return Ok(next);
                }
                // Faulted meanwhile: a fresh session below.
                Ok(_) => self.set_current(cur.clone()),
                Err(e) => {
                    self.set_current(cur.clone());
                    return Err(e);
                }
            }
        }
        self.swap_in(move || Session::with_model(model, seed)).await
    }

    /// Swap in a fresh session on an already compiled model (a reset).
    pub async fn replace_model(
        &self,
        model: Arc<CompiledScenario>,
        seed: u64,
    ) -> Result<Arc<Current>, ApiError> {
        let _serial = self.load_lock.lock().await;
        self.swap_in(move || Session::with_model(model, seed)).await
    }

    /// [`Self::replace_model`] with `timeline` scheduled from t = 0 (the counter-strategy).
    pub async fn replace_model_scheduled(
        &self,
        model: Arc<CompiledScenario>,
        seed: u64,
        timeline: rtlplan_runtime::Timeline,
    ) -> Result<Arc<Current>, ApiError> {
        let _serial = self.load_lock.lock().await;
        self.swap_in(move || {
            let mut s = Session::with_model(model, seed)?;
            s.schedule(timeline);
            Ok(s)
        })
        .await
    }

    fn set_current(&self, next: Arc<Current>) {
        let mut g = self.current.write().unwrap_or_else(|p| p.into_inner());
        let old = g.0.clone();
        *g = (next, old);
    }

    /// Run a compile step on its own lowered thread (`background.rs`) with the compile
    /// timeout; a panic or a timeout is a 422 and changes nothing.
    async fn off_runtime<T: Send + 'static>(
        &self,
        make: impl FnOnce() -> Result<T, rtlplan_runtime::Error> + Send + 'static,
    ) -> Result<T, ApiError> {
        let compile = crate::background::run(make);
        match tokio::time::timeout(self.compile_timeout, compile).await {
            Err(_) => Err(ApiError::invalid(
                "compile_timeout",
                format!(
                    "compiling the scenario took longer than {:?}",
                    self.compile_timeout
                ),
            )),
            Ok(Err(e)) => Err(ApiError::invalid(
                "compile_failed",
                format!("the scenario compiler {e}"),
            )),
            Ok(Ok(Err(e))) => Err(crate::runtime_error::to_api(&e)),
            Ok(Ok(Ok(v))) => Ok(v),
        }
    }

    /// Build a session off the runtime and swap it in (the caller holds `load_lock`).
    async fn swap_in(
        &self,
        make: impl FnOnce() -> Result<Session, rtlplan_runtime::Error> + Send + 'static,
    ) -> Result<Arc<Current>, ApiError> {
        let session = self.off_runtime(make).await?;
        let generation = self.next_generation.fetch_add(1, Ordering::Relaxed);
        let cur = Arc::new(current_of(session.model(), session.seed(), generation));
        self.set_current(cur.clone());
        let sim = Box::new(session);
        self.control(move |id| Control::Replace {
            id,
            sim,
            generation,
        })
        .await?;
        let _ = self.events_tx.send(cur.description_msg.clone());
        Ok(cur)
    }

    /// Stop the runner thread (joins it).
    pub fn stop(&self) {
        if let Some(mut h) = self.runner.lock().unwrap_or_else(|p| p.into_inner()).take() {
            h.stop();
        }
    }
}

async fn bridge_task(
    live: Weak<Live>,
    mut reports: rtrb::Consumer<Report<Session>>,
    mut frames: rtrb::Consumer<Published<Frame>>,
) {
    let mut tick = tokio::time::interval(Duration::from_millis(5));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let publish_every = Duration::from_millis(16);
    let mut last_pub = Instant::now() - publish_every;
    let mut newest: Option<Published<Frame>> = None;
    // Largest QP time over every frame drained since the last publication: the runner's
    // frames carry the maximum since the previous runner frame, and publishing keeps only
    // the newest, so a spike must not be lost in between.
    let mut qp_max_us = 0.0f64;
    let mut dirty = false;
    let mut seq = 0u64;
    let mut plan = Plan::default();
    let mut plan_generation = 0u64;
    loop {
        tick.tick().await;
        let Some(live) = live.upgrade() else { return };
        while let Ok(r) = reports.pop() {
            match r {
                Report::Ack { id, ok, sim_time_s } => {
                    let tx = live
                        .pending
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .remove(&id);
                    if let Some(tx) = tx {
                        let _ = tx.send(Ack { ok, sim_time_s });
                    } else if let Some(tx) = live
                        .pending_replies
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .remove(&id)
                    {
                        // A refused request (faulted session) is answered by a failed ack.
                        let _ = tx.send(None);
                    }
                }
                Report::Reply { id, reply } => {
                    let tx = live
                        .pending_replies
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .remove(&id);
                    if let Some(tx) = tx {
                        let _ = tx.send(Some(reply));
                    }
                }
                Report::Note { generation, note } => {
                    let cur = live.current_for(generation);
                    if let Notification::PlanChanged {
                        prefix,
                        cycle,
                        strategy_walk,
                        ..
                    } = &note
                    {
                        plan = Plan {
                            prefix: prefix.clone(),
                            cycle: cycle.clone(),
                            strategy_walk: *strategy_walk,
                        };
                        plan_generation = generation;
                    }
                    let msg = notification_json(&note, &cur.names).to_string();
                    let _ = live.events_tx.send(msg.into());
                }
                Report::Fault {
                    generation,
                    sim_time_s,
                } => {
                    let msg = json!({"op": "notification", "kind": "fault", "t_s": sim_time_s, "generation": generation,
                        "message": "the session's step panicked; load a scenario or reset"});
                    let _ = live.events_tx.send(msg.to_string().into());
                }
                Report::Retired(old) => drop(old),
                Report::Switched(old) => drop(old),
            }
        }
        while let Ok(p) = frames.pop() {
            if p.frame.qp_time_max_us > qp_max_us {
                qp_max_us = p.frame.qp_time_max_us;
            }
            newest = Some(p);
            dirty = true;
        }
        if dirty
            && last_pub.elapsed() >= publish_every
            && let Some(p) = &mut newest
        {
            {
                p.frame.qp_time_max_us = p.frame.qp_time_max_us.max(qp_max_us);
                qp_max_us = 0.0;
                if p.generation != plan_generation {
                    plan = Plan::default();
                    plan_generation = p.generation;
                }
                seq += 1;
                let cur = live.current_for(p.generation);
                let json = frame_json(p, seq, &cur.names, &plan).to_string();
                live.latest_tx.send_replace(Arc::new(Latest {
                    seq,
                    published: Some(*p),
                    json: json.into(),
                }));
                last_pub = Instant::now();
                dirty = false;
            }
        }
    }
}
