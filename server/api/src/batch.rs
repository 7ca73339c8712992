//! Batch runs: validation of a run request, the bounded worker pool, progress, cancellation.
//!
//! Owns [`Runs`]: the in-memory index of run records (mirrored to [`Store`] on every status
//! change), a semaphore of `workers` permits, and the queue bound (429 past it). A run is
//! `rtlplan_runtime::batch::run_with` (what `rtlplan run` calls) with a hook that publishes
//! progress and checks the cancel flag every 500 ticks, on a blocking thread, never on the
//! real-time thread.

use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};

use rtlplan_runtime::batch::{Control as BatchControl, Progress, RunOptions, RunOutcome, run_with};
use rtlplan_runtime::compile::compile;
use rtlplan_runtime::{Scenario, Timeline};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use tokio::sync::Semaphore;
use utoipa::ToSchema;

use crate::config::Limits;
use crate::error::{ApiError, Detail};
use crate::runtime_error::to_api_in;
use crate::scenarios::resolve_scenario;
use crate::specs::compile_options;
use crate::store::{RunError, RunRecord, RunStatus, Store, TraceFormat};

/// One timed event, the JSON form of a `rtlplan run --events` timeline entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EventSpec {
    pub at_s: f64,
    /// set | clear | stain | clear_stain | drop | push | gesture | person_enters | person_leaves | towel_dries
    pub kind: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prop: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub center_m: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub size_m: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_n: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
}

/// The events of a run, as `rtlplan run --events` takes them: a shipped timeline by name
/// (`"whiteboard_fig6"`, `"mannequin_fig7"`), or the timeline's events inline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum Events {
    /// A shipped timeline by name.
    Named(String),
    /// The events themselves.
    List(Vec<EventSpec>),
}

impl Default for Events {
    fn default() -> Self {
        Events::List(Vec::new())
    }
}

/// `POST /api/runs`: the body of `rtlplan run <scenario> --events <name> --duration <s>
/// --seed <n>`, with the duration named `duration_s` (simulated seconds) here and in
/// `POST /api/sweeps`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RunRequest {
    /// A shipped scenario by name, or...
    pub scenario: Option<String>,
    /// ...a whole scenario file inline.
    pub scenario_toml: Option<String>,
    /// A shipped timeline by name (`"whiteboard_fig6"`), or a list of events.
    #[serde(default)]
    pub events: Events,
    /// Timeline text instead of `events`, parsed by the server: a timeline file (TOML,
    /// `[[event]]` tables), composer lines (`<t_s> <kind> [args]`, one event per line, the
    /// kinds and arguments of the description's `vocabulary`) or a JSON array of events.
    /// Errors point at `timeline` with line and column.
    pub timeline: Option<String>,
    /// Simulated seconds (default 30, capped by the server's limit); `--duration` in the CLI.
    pub duration_s: Option<f64>,
    pub seed: Option<u64>,
}

#[derive(Serialize, ToSchema)]
pub struct RunAccepted {
    pub id: String,
}

struct Prepared {
    scenario: Scenario,
    /// From the request's `scenario_toml` (the run record then keeps its Description).
    inline: bool,
    timeline: Timeline,
    duration_s: f64,
    seed: u64,
}

#[derive(Serialize)]
struct TimelineDoc<'a> {
    event: &'a [EventSpec],
}

fn prepare(req: &RunRequest, limits: &Limits) -> Result<Prepared, ApiError> {
    let scenario = resolve_scenario(
        req.scenario.as_deref(),
        req.scenario_toml.as_deref(),
        limits,
    )?;
    let duration_s = req.duration_s.unwrap_or(30.0);
    check_duration(duration_s, limits)?;
    let timeline = match req.timeline.as_deref().map(str::trim) {
        Some(text) if !text.is_empty() => {
            if req.events != Events::default() {
                return Err(ApiError::invalid(
                    "invalid_body",
                    "give `events` or `timeline`, not both",
                )
                .with_details(vec![Detail::field("timeline", "with `events`")]));
            }
            timeline_text(text, &scenario, limits)?
        }
        _ => timeline_of(&req.events, &scenario, limits)?,
    };
    Ok(Prepared {
        scenario,
        inline: req.scenario_toml.is_some(),
        timeline,
        duration_s,
        seed: req.seed.unwrap_or(0),
    })
}

/// The duration check of run and sweep bodies (field `duration_s`).
pub(crate) fn check_duration(duration_s: f64, limits: &Limits) -> Result<(), ApiError> {
    if !duration_s.is_finite() || duration_s <= 0.0 || duration_s > limits.max_run_duration_s {
        let m = format!(
            "duration_s {duration_s} must be within (0, {}] s",
            limits.max_run_duration_s
        );
        return Err(ApiError::invalid("invalid_duration", m.clone())
            .with_details(vec![Detail::field("duration_s", m)]));
    }
    Ok(())
}

/// The timeline of a run or sweep body's `events` (a shipped name or a list), validated
/// against `scenario`; errors name `events` / `events[i].field`.
pub(crate) fn timeline_of(
    events: &Events,
    scenario: &Scenario,
    limits: &Limits,
) -> Result<Timeline, ApiError> {
    let list = match events {
        Events::Named(name) => {
            let src = rtlplan_runtime::shipped::timeline_source(name).ok_or_else(|| {
                let names: Vec<&str> = rtlplan_runtime::shipped::TIMELINES
                    .iter()
                    .map(|(n, _)| *n)
                    .collect();
                let m = format!(
                    "no shipped timeline `{name}` (shipped: {})",
                    names.join(", ")
                );
                ApiError::invalid("invalid_event", m.clone())
                    .with_details(vec![Detail::field("events", m)])
            })?;
            return Timeline::parse(src, name, scenario).map_err(|e| {
                let mut err = to_api_in(&e, "events");
                err.body.code = "invalid_event".into();
                err
            });
        }
        Events::List(list) => list,
    };
    if list.len() > limits.max_events {
        return Err(ApiError::invalid(
            "too_many_events",
            format!("{} events; at most {}", list.len(), limits.max_events),
        )
        .with_details(vec![Detail::field("events", "too many events")]));
    }
    for (i, e) in list.iter().enumerate() {
        if !e.at_s.is_finite() || e.at_s < 0.0 {
            let m = format!(
                "event time {} must be a finite, non-negative number of seconds",
                e.at_s
            );
            return Err(ApiError::invalid("invalid_event", m.clone())
                .with_details(vec![Detail::field(format!("events[{i}].at_s"), m)]));
        }
    }
    let src = toml::to_string(&TimelineDoc { event: list })
        .map_err(|e| ApiError::invalid("invalid_event", format!("events: {e}")))?;
    Timeline::parse(&src, "events", scenario).map_err(|e| {
        let mut err = to_api_in(&e, "events");
        err.body.code = "invalid_event".into();
        // The runtime names fields `event[i].x`; the request calls the list `events`.
        for d in err.body.details.iter_mut() {
            d.path = d.path.replace("events.event[", "events[");
            d.line = None;
            d.column = None;
        }
        err
    })
}

/// The timeline of a body's `timeline` text: a JSON array of events (or `{"events": [...]}`)
/// goes the `events` way, a TOML timeline or composer lines are the runtime's to read
/// (`Timeline::parse_text`); errors name `timeline` with line and column.
fn timeline_text(text: &str, scenario: &Scenario, limits: &Limits) -> Result<Timeline, ApiError> {
    // `[[event]]` opens a TOML timeline, not a JSON array.
    if text.starts_with('{') || (text.starts_with('[') && !text.starts_with("[[")) {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Json {
            List(Vec<EventSpec>),
            Wrapped { events: Vec<EventSpec> },
        }
        return match serde_json::from_str::<Json>(text) {
            Ok(Json::List(v) | Json::Wrapped { events: v }) => {
                timeline_of(&Events::List(v), scenario, limits)
            }
            Err(e) => {
                let m = format!("not a JSON array of events or {{\"events\": [...]}} ({e})");
                Err(ApiError::invalid("invalid_event", m.clone())
                    .with_details(vec![Detail::field("timeline", m)]))
            }
        };
    }
    let timeline = Timeline::parse_text(text, "timeline", scenario).map_err(|e| {
        let mut err = to_api_in(&e, "timeline");
        err.body.code = "invalid_event".into();
        err
    })?;
    if timeline.events.len() > limits.max_events {
        return Err(ApiError::invalid(
            "too_many_events",
            format!(
                "{} events; at most {}",
                timeline.events.len(),
                limits.max_events
            ),
        )
        .with_details(vec![Detail::field("timeline", "too many events")]));
    }
    Ok(timeline)
}

struct RunCtl {
    progress_bits: AtomicU64,
    cancel: AtomicBool,
}

pub struct Runs {
    store: Store,
    records: Mutex<BTreeMap<String, RunRecord>>,
    ctls: Mutex<HashMap<String, Arc<RunCtl>>>,
    next: AtomicU64,
    permits: Arc<Semaphore>,
    waiting: AtomicUsize,
    limits: Limits,
    /// Runs finished since start, and their summed sim / wall seconds (throughput metric).
    pub finished: AtomicU64,
}

pub(crate) fn now_unix_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

pub struct Output {
    summary: Value,
    compiled: Option<Value>,
    csv: String,
    json: String,
    mcap: Vec<u8>,
}

/// Run one request to completion (or cancellation) on the calling thread: the runtime's
/// `batch::run_with`, the very function `rtlplan run` calls (settle phase included), so a done
/// run's summary is `rtlplan run`'s for the same scenario, timeline and seed.
/// Run `p` to its end, or until deleted (`ctl.cancel`) or out of `budget` (wall-clock time,
/// checked at every progress report).
/// The scenario is compiled under the server's `limits` and the same `budget`.
fn execute(
    p: Prepared,
    ctl: &RunCtl,
    budget: &rtlplan_budget::Budget,
    limits: &Limits,
) -> Result<Output, RunError> {
    let fail = |code: &str, m: String| RunError {
        code: code.into(),
        message: m,
    };
    let model = compile(&p.scenario, &compile_options(false, limits, budget)).map_err(|d| {
        let code = match &d.exhausted {
            Some(rtlplan_budget::Exhausted::Time { .. }) => "time_budget_exceeded",
            Some(_) => "cancelled",
            None => "compile_failed",
        };
        fail(code, rtlplan_runtime::Error::from(d).to_string())
    })?;
    let opts = RunOptions {
        duration_s: p.duration_s,
        seed: p.seed,
        record_trace: true,
        // The MCAP file's /log channel.
        keep_notifications: true,
    };
    let outcome = run_with(&model, &p.timeline, &opts, &mut |pr: &Progress| {
        ctl.progress_bits
            .store(pr.fraction.to_bits(), Ordering::Relaxed);
        if ctl.cancel.load(Ordering::Relaxed) || budget.check().is_err() {
            BatchControl::Cancel
        } else {
            BatchControl::Continue
        }
    })
    .map_err(|e| fail("run_failed", e.to_string()))?;
    let out = match outcome {
        RunOutcome::Finished(out) => out,
        RunOutcome::Cancelled { sim_time_s } => {
            if let Err(e) = budget.check()
                && !ctl.cancel.load(Ordering::Relaxed)
            {
                return Err(fail(
                    "time_budget_exceeded",
                    format!("the run stopped at {sim_time_s:.3} s of simulated time: {e}"),
                ));
            }
            return Err(fail(
                "cancelled",
                format!("deleted while running (at {sim_time_s:.3} s)"),
            ));
        }
    };
    let summary =
        serde_json::to_value(&out.summary).map_err(|e| fail("internal", e.to_string()))?;
    let compiled = if p.inline {
        Some(
            serde_json::to_value(rtlplan_runtime::session::describe(&model))
                .map_err(|e| fail("internal", e.to_string()))?,
        )
    } else {
        None
    };
    let trace = out
        .trace
        .ok_or_else(|| fail("internal", "the run recorded no trace".into()))?;
    let json = serde_json::to_string(&trace.rows).map_err(|e| fail("internal", e.to_string()))?;
    let description = rtlplan_runtime::session::describe(&model);
    let mcap = rtlplan_foxglove::write_run(&description, &trace.rows, &out.notifications)
        .map_err(|e| fail("internal", e.to_string()))?;
    Ok(Output {
        summary,
        compiled,
        csv: trace.to_csv(),
        json,
        mcap,
    })
}

impl Runs {
    pub fn open(store: Store, recovered: Vec<RunRecord>, limits: Limits) -> Runs {
        let next = recovered
            .iter()
            .filter_map(|r| r.id.strip_prefix('r')?.parse::<u64>().ok())
            .max()
            .unwrap_or(0)
            + 1;
        Runs {
            store,
            records: Mutex::new(recovered.into_iter().map(|r| (r.id.clone(), r)).collect()),
            ctls: Mutex::new(HashMap::new()),
            next: AtomicU64::new(next),
            permits: Arc::new(Semaphore::new(limits.workers.max(1))),
            waiting: AtomicUsize::new(0),
            limits,
            finished: AtomicU64::new(0),
        }
    }

    fn save(&self, r: &RunRecord) {
        if let Err(e) = self.store.write_record(r) {
            eprintln!("rtlplan serve: could not store run {}: {e}", r.id);
        }
    }

    fn update(&self, id: &str, f: impl FnOnce(&mut RunRecord)) -> Option<RunRecord> {
        let mut recs = self.records.lock().unwrap_or_else(|p| p.into_inner());
        let r = recs.get_mut(id)?;
        f(r);
        Some(r.clone())
    }

    /// Validate, record as queued, and start when a worker is free.
    pub fn submit(self: &Arc<Self>, req: RunRequest, raw: Value) -> Result<String, ApiError> {
        let prepared = prepare(&req, &self.limits)?;
        if self.waiting.load(Ordering::Acquire) >= self.limits.max_queued {
            return Err(ApiError::too_many(
                "queue_full",
                format!(
                    "{} runs are already waiting; retry later",
                    self.limits.max_queued
                ),
            ));
        }
        self.waiting.fetch_add(1, Ordering::AcqRel);
        let id = format!("r{:06}", self.next.fetch_add(1, Ordering::Relaxed));
        let rec = RunRecord {
            id: id.clone(),
            status: RunStatus::Queued,
            progress: 0.0,
            submitted_unix_s: now_unix_s(),
            started_unix_s: None,
            finished_unix_s: None,
            request: raw,
            summary: None,
            error: None,
            compiled: None,
        };
        self.save(&rec);
        self.records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(id.clone(), rec);
        let ctl = Arc::new(RunCtl {
            progress_bits: AtomicU64::new(0),
            cancel: AtomicBool::new(false),
        });
        self.ctls
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(id.clone(), ctl.clone());
        let me = self.clone();
        let run_id = id.clone();
        tokio::spawn(async move { me.drive(run_id, prepared, ctl).await });
        Ok(id)
    }

    async fn drive(self: Arc<Self>, id: String, prepared: Prepared, ctl: Arc<RunCtl>) {
        let permit = self.permits.clone().acquire_owned().await;
        self.waiting.fetch_sub(1, Ordering::AcqRel);
        let Ok(_permit) = permit else { return };
        if ctl.cancel.load(Ordering::Relaxed) {
            return;
        }
        if let Some(r) = self.update(&id, |r| {
            r.status = RunStatus::Running;
            r.started_unix_s = Some(now_unix_s());
        }) {
            self.save(&r);
        }
        let c = ctl.clone();
        let budget = rtlplan_budget::Budget::with_time(self.limits.run_timeout);
        let limits = self.limits.clone();
        let out = crate::background::run(move || execute(prepared, &c, &budget, &limits)).await;
        let out = out.unwrap_or_else(|e| {
            Err(RunError {
                code: "internal".into(),
                message: format!("the run {e}"),
            })
        });
        self.ctls
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remove(&id);
        if ctl.cancel.load(Ordering::Relaxed) {
            return;
        }
        let result = match out {
            Ok(o) => match self
                .store
                .write_trace(&id, TraceFormat::Mcap, &o.mcap)
                .and_then(|()| {
                    self.store
                        .write_traces(&id, o.csv.as_bytes(), o.json.as_bytes())
                }) {
                Ok(()) => Ok((o.summary, o.compiled)),
                Err(e) => Err(RunError {
                    code: "storage".into(),
                    message: format!("could not store the trace: {e}"),
                }),
            },
            Err(e) => Err(e),
        };
        if let Some(r) = self.update(&id, |r| {
            r.finished_unix_s = Some(now_unix_s());
            match result {
                Ok((summary, compiled)) => {
                    r.status = RunStatus::Done;
                    r.progress = 1.0;
                    r.summary = Some(summary);
                    r.compiled = compiled;
                }
                Err(e) => {
                    r.status = RunStatus::Failed;
                    r.error = Some(e);
                }
            }
        }) {
            self.save(&r);
        }
        self.finished.fetch_add(1, Ordering::Relaxed);
    }

    pub fn get(&self, id: &str) -> Option<RunRecord> {
        let mut r = self
            .records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get(id)
            .cloned()?;
        if r.status == RunStatus::Running
            && let Some(c) = self.ctls.lock().unwrap_or_else(|p| p.into_inner()).get(id)
        {
            r.progress = f64::from_bits(c.progress_bits.load(Ordering::Relaxed));
        }
        Some(r)
    }

    /// Newest first, without the (large) `compiled` descriptions.
    pub fn list(&self) -> Vec<RunRecord> {
        let ids: Vec<String> = self
            .records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .keys()
            .rev()
            .cloned()
            .collect();
        ids.iter()
            .filter_map(|id| self.get(id))
            .map(|mut r| {
                r.compiled = None;
                r
            })
            .collect()
    }

    pub fn counts(&self) -> [usize; 4] {
        let mut c = [0; 4];
        for r in self
            .records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .values()
        {
            c[r.status as usize] += 1;
        }
        c
    }

    /// The worker pool's permits (teach-mode learn jobs share them).
    pub fn permits(&self) -> Arc<Semaphore> {
        self.permits.clone()
    }

    pub fn store(&self) -> &Store {
        &self.store
    }

    /// Store a run that finished elsewhere (a sweep's worst run, re-run with its trace) as a
    /// `done` run with its traces; returns its id.
    pub fn insert_finished(
        &self,
        request: Value,
        out: &rtlplan_runtime::batch::RunOutput,
        compiled: Option<Value>,
        mcap: &[u8],
    ) -> std::io::Result<String> {
        let summary = serde_json::to_value(&out.summary).map_err(std::io::Error::other)?;
        let empty = rtlplan_runtime::record::Trace::default();
        let trace = out.trace.as_ref().unwrap_or(&empty);
        let json = serde_json::to_string(&trace.rows).map_err(std::io::Error::other)?;
        let id = format!("r{:06}", self.next.fetch_add(1, Ordering::Relaxed));
        // Traces before the record that says `done` (the store's invariant).
        self.store
            .write_traces(&id, trace.to_csv().as_bytes(), json.as_bytes())?;
        self.store.write_trace(&id, TraceFormat::Mcap, mcap)?;
        let now = now_unix_s();
        let rec = RunRecord {
            id: id.clone(),
            status: RunStatus::Done,
            progress: 1.0,
            submitted_unix_s: now,
            started_unix_s: Some(now),
            finished_unix_s: Some(now),
            request,
            summary: Some(summary),
            error: None,
            compiled,
        };
        self.store.write_record(&rec)?;
        self.records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(id.clone(), rec);
        Ok(id)
    }

    /// Cancel (if queued or running) and delete a run; false if unknown.
    pub fn delete(&self, id: &str) -> Result<bool, ApiError> {
        let removed = self
            .records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remove(id);
        if removed.is_none() {
            return Ok(false);
        }
        if let Some(c) = self.ctls.lock().unwrap_or_else(|p| p.into_inner()).get(id) {
            c.cancel.store(true, Ordering::Relaxed);
        }
        self.store
            .delete(id)
            .map_err(|e| ApiError::internal(format!("could not delete run files: {e}")))?;
        Ok(true)
    }
}
