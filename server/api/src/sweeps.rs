//! Sweeps over the REST API: validation of a sweep body, the sweep executor, its on-disk
//! records, progress and statistics.
//!
//! Owns [`Sweeps`]: `<data-dir>/sweeps/<id>.json` (the record: request, status, totals, the
//! worst runs' ids; rewritten atomically on every status change) and `<id>.runs.jsonl` (one
//! [`SweepRun`] line per finished run, appended as runs finish; a torn last line from a crash is
//! ignored on read). Statistics are `rtlplan_runtime::sweep::aggregate` over those lines, so
//! `GET /api/sweeps/{id}` and the stored runs can never disagree. The runs execute on
//! `limits.workers` threads (`rtlplan_runtime::sweep::run_parallel`, what `rtlplan sweep`
//! calls), one sweep at a time, never on the real-time thread. Traces are kept only for the
//! worst runs: once the sweep ends, each worst seed is run again with its trace (runs are
//! deterministic, so the summary is the one the sweep saw) and stored as an ordinary batch run
//! in [`Runs`], whose id the record links, so storage stays bounded by
//! `runs × one line + worst × one trace`. With a queue (`rtlplan serve --queue URL`) the runs
//! go to that queue's workers (`rtlplan_queue`) instead of local threads; the rest is the same.
//! Must not touch the live session.

use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rtlplan_runtime::sweep::{
    Aggregate, DEFAULT_WORST_K, SweepEvents, SweepRun, SweepSpec, aggregate, run_one, run_parallel,
};
use rtlplan_runtime::timeline::RandomEvents;
use rtlplan_runtime::{CompiledScenario, Scenario};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::ToSchema;

use crate::batch::{Events, Runs, check_duration, now_unix_s, timeline_of};
use crate::config::Limits;
use crate::error::{ApiError, Detail};
use crate::scenarios::resolve_scenario;
use crate::store::{RunError, remove_files, write_atomic};

/// Most worst runs per statistic whose traces a sweep keeps.
pub const MAX_KEEP_WORST: usize = 20;

/// `POST /api/sweeps`: the body of `rtlplan sweep <scenario> --runs N --duration S --seed S0
/// [--events NAME | --random-events …]`. Give `runs` (seeds `seed .. seed + runs`) or `seeds`
/// (`[first, last]`, inclusive); `events` (a shipped timeline by name, or a list) or
/// `random_events` (the scenario's random-timeline generator, one timeline per seed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepRequest {
    /// A shipped scenario by name, or...
    pub scenario: Option<String>,
    /// ...a whole scenario file inline.
    pub scenario_toml: Option<String>,
    /// Number of runs (`--runs`).
    pub runs: Option<u64>,
    /// First seed (`--seed`, default 0).
    pub seed: Option<u64>,
    /// Inclusive seed range `[first, last]`, instead of `runs` and `seed`.
    pub seeds: Option<[u64; 2]>,
    /// Simulated seconds per run (default 30, capped by the server's limit); `--duration`.
    pub duration_s: Option<f64>,
    /// One timeline for every run: a shipped name (`"whiteboard_fig6"`) or a list of events.
    pub events: Option<Events>,
    /// A random timeline per seed (`--random-events`, `--event-rate`, `--event-kinds`,
    /// `--push-force`): `{rate_per_s, kinds, push_force_n: [low, high]}`, all optional.
    #[schema(value_type = Object)]
    pub random_events: Option<RandomEvents>,
    /// Worst runs per statistic listed and kept with their traces (default 5, at most 20).
    pub keep_worst: Option<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SweepStatus {
    Queued,
    Running,
    /// Every run finished; the worst runs are being re-run with their traces.
    KeepingTraces,
    Done,
    Failed,
}

/// A sweep as stored (the statistics are computed from its run lines, not stored).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRecord {
    pub id: String,
    pub status: SweepStatus,
    pub scenario: String,
    pub seed0: u64,
    pub runs: u64,
    pub duration_s: f64,
    pub keep_worst: usize,
    pub workers: usize,
    pub submitted_unix_s: f64,
    pub started_unix_s: Option<f64>,
    pub finished_unix_s: Option<f64>,
    /// The request body as submitted.
    pub request: Value,
    /// Stored batch run (with its trace) of each worst seed, by seed.
    #[serde(default)]
    pub worst_runs: BTreeMap<u64, String>,
    pub error: Option<RunError>,
}

/// `done / total`, the rate since the sweep started, and the time left at that rate.
#[derive(Clone, Debug, PartialEq, Serialize, ToSchema)]
pub struct SweepProgress {
    pub done: u64,
    pub total: u64,
    pub runs_per_s: f64,
    /// None until a run has finished.
    pub eta_s: Option<f64>,
}

/// `GET /api/sweeps/{id}`.
#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct SweepView {
    pub id: String,
    pub status: SweepStatus,
    pub scenario: String,
    pub seed0: u64,
    pub runs: u64,
    pub duration_s: f64,
    pub workers: usize,
    pub progress: SweepProgress,
    /// Statistics of the runs finished so far (all of them once done):
    /// `rtlplan_runtime::sweep::Aggregate`, exactly what `rtlplan sweep` prints as `aggregate`.
    #[schema(value_type = Object)]
    pub aggregate: Aggregate,
    /// Stored run id (`GET /api/runs/{id}`, its trace and replay) of each worst seed.
    #[schema(value_type = Object)]
    pub worst_runs: BTreeMap<u64, String>,
    pub submitted_unix_s: f64,
    pub started_unix_s: Option<f64>,
    pub finished_unix_s: Option<f64>,
    pub error: Option<RunError>,
    #[schema(value_type = Object)]
    pub request: Value,
}

struct Prepared {
    scenario: Scenario,
    /// The scenario's text and file name (what a queue's workers get).
    source: String,
    file: String,
    inline: bool,
    spec: SweepSpec,
    keep_worst: usize,
}

fn field_err(code: &str, field: &str, m: String) -> ApiError {
    ApiError::invalid(code, m.clone()).with_details(vec![Detail::field(field, m)])
}

fn prepare(req: &SweepRequest, limits: &Limits) -> Result<Prepared, ApiError> {
    let (seed0, runs) = match (req.seeds, req.runs) {
        (Some(_), Some(_)) => {
            return Err(field_err(
                "invalid_body",
                "seeds",
                "give `runs` (with `seed`) or `seeds`, not both".into(),
            ));
        }
        (Some([a, b]), None) => {
            if req.seed.is_some() {
                return Err(field_err(
                    "invalid_body",
                    "seed",
                    "`seed` is the first of `runs` seeds; with `seeds` it is the range's first"
                        .into(),
                ));
            }
            if b < a {
                return Err(field_err(
                    "invalid_runs",
                    "seeds",
                    format!("seed range [{a}, {b}] is empty"),
                ));
            }
            (a, (b - a).saturating_add(1))
        }
        (None, Some(n)) => (req.seed.unwrap_or(0), n),
        (None, None) => {
            return Err(field_err(
                "invalid_runs",
                "runs",
                "a sweep needs `runs` or `seeds`".into(),
            ));
        }
    };
    // Cheap checks first: a 10^7-run sweep is refused before the scenario is even compiled.
    let duration_s = req.duration_s.unwrap_or(30.0);
    check_duration(duration_s, limits)?;
    let keep_worst = req.keep_worst.unwrap_or(DEFAULT_WORST_K);
    if keep_worst > MAX_KEEP_WORST {
        return Err(field_err(
            "invalid_body",
            "keep_worst",
            format!("keep_worst {keep_worst}: at most {MAX_KEEP_WORST}"),
        ));
    }
    if runs > limits.max_sweep_runs {
        return Err(field_err(
            "invalid_runs",
            if req.seeds.is_some() { "seeds" } else { "runs" },
            format!(
                "{runs} runs: this server takes sweeps of at most {} runs",
                limits.max_sweep_runs
            ),
        ));
    }
    let mut spec = SweepSpec {
        seed0,
        runs,
        duration_s,
        events: SweepEvents::None,
    };
    spec.validate(limits.max_run_duration_s).map_err(|(f, m)| {
        let field = if f == "seed" && req.seeds.is_some() {
            "seeds"
        } else {
            f
        };
        field_err(
            if f == "duration_s" {
                "invalid_duration"
            } else {
                "invalid_runs"
            },
            field,
            m,
        )
    })?;
    let scenario = resolve_scenario(
        req.scenario.as_deref(),
        req.scenario_toml.as_deref(),
        limits,
    )?;
    spec.events = match (&req.events, &req.random_events) {
        (Some(_), Some(_)) => {
            return Err(field_err(
                "invalid_body",
                "random_events",
                "give `events` or `random_events`, not both".into(),
            ));
        }
        (Some(e), None) => SweepEvents::Fixed(timeline_of(e, &scenario, limits)?),
        (None, Some(p)) => {
            p.validate()
                .map_err(|m| field_err("invalid_event", "random_events", m))?;
            SweepEvents::Random(p.clone())
        }
        (None, None) => SweepEvents::None,
    };
    let (source, file) = match (&req.scenario_toml, &req.scenario) {
        (Some(t), _) => (t.clone(), "scenario_toml".to_string()),
        (None, Some(name)) => (
            rtlplan_runtime::shipped::scenario_source(name)
                .unwrap_or_default()
                .to_string(),
            format!("specs/{name}.toml"),
        ),
        (None, None) => (String::new(), String::new()),
    };
    Ok(Prepared {
        source,
        file,
        inline: req.scenario_toml.is_some(),
        scenario,
        spec,
        keep_worst,
    })
}

struct Live {
    done: AtomicU64,
    cancel: AtomicBool,
    started: Mutex<Option<Instant>>,
}

pub struct Sweeps {
    dir: PathBuf,
    records: Mutex<BTreeMap<String, SweepRecord>>,
    /// Finished runs of each sweep (what the `.runs.jsonl` file holds).
    results: Mutex<BTreeMap<String, Vec<SweepRun>>>,
    live: Mutex<BTreeMap<String, Arc<Live>>>,
    next: AtomicU64,
    /// One sweep executes at a time (it already uses every worker).
    turn: Arc<tokio::sync::Semaphore>,
    runs: Arc<Runs>,
    limits: Limits,
    /// Run sweeps on this queue's workers (`rtlplan serve --queue`) instead of local threads.
    queue: Option<String>,
}

fn read_lines(path: &std::path::Path) -> Vec<SweepRun> {
    let Ok(text) = fs::read_to_string(path) else {
        return Vec::new();
    };
    // A crash mid-append leaves at most a torn last line: skip what does not parse.
    text.lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

impl Sweeps {
    /// Open (creating) `<data_dir>/sweeps`; sweeps recorded as unfinished (the server died
    /// under them) become `failed` with code `interrupted`, keeping the runs they finished.
    pub fn open(
        data_dir: &std::path::Path,
        runs: Arc<Runs>,
        limits: Limits,
        queue: Option<String>,
    ) -> std::io::Result<Sweeps> {
        let dir = data_dir.join("sweeps");
        fs::create_dir_all(&dir)?;
        let mut records = BTreeMap::new();
        let mut results = BTreeMap::new();
        for entry in fs::read_dir(&dir)? {
            let path = entry?.path();
            let name = path
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or_default()
                .to_string();
            if name.ends_with(".tmp") {
                let _ = fs::remove_file(&path);
                continue;
            }
            if !name.ends_with(".json") {
                continue;
            }
            let Some(mut rec) = fs::read(&path)
                .ok()
                .and_then(|b| serde_json::from_slice::<SweepRecord>(&b).ok())
            else {
                eprintln!(
                    "rtlplan serve: skipping unreadable sweep record {}",
                    path.display()
                );
                continue;
            };
            if !matches!(rec.status, SweepStatus::Done | SweepStatus::Failed) {
                rec.status = SweepStatus::Failed;
                rec.error = Some(RunError {
                    code: "interrupted".into(),
                    message: "the server stopped while this sweep was queued or running".into(),
                });
                write_atomic(&path, &serde_json::to_vec_pretty(&rec)?)?;
            }
            results.insert(
                rec.id.clone(),
                read_lines(&dir.join(format!("{}.runs.jsonl", rec.id))),
            );
            records.insert(rec.id.clone(), rec);
        }
        let next = records
            .keys()
            .filter_map(|id| id.strip_prefix('s')?.parse::<u64>().ok())
            .max()
            .unwrap_or(0)
            + 1;
        Ok(Sweeps {
            dir,
            records: Mutex::new(records),
            results: Mutex::new(results),
            live: Mutex::new(BTreeMap::new()),
            next: AtomicU64::new(next),
            turn: Arc::new(tokio::sync::Semaphore::new(1)),
            runs,
            limits,
            queue,
        })
    }

    fn record_path(&self, id: &str) -> PathBuf {
        self.dir.join(format!("{id}.json"))
    }

    fn lines_path(&self, id: &str) -> PathBuf {
        self.dir.join(format!("{id}.runs.jsonl"))
    }

    fn save(&self, r: &SweepRecord) {
        let res = serde_json::to_vec_pretty(r)
            .map_err(std::io::Error::other)
            .and_then(|b| write_atomic(&self.record_path(&r.id), &b));
        if let Err(e) = res {
            eprintln!("rtlplan serve: could not store sweep {}: {e}", r.id);
        }
    }

    fn update(&self, id: &str, f: impl FnOnce(&mut SweepRecord)) -> Option<SweepRecord> {
        let mut recs = self.records.lock().unwrap_or_else(|p| p.into_inner());
        let r = recs.get_mut(id)?;
        f(r);
        let r = r.clone();
        drop(recs);
        self.save(&r);
        Some(r)
    }

    /// Validate (nothing is stored for a body that fails, nor when the queue, if any, does not
    /// answer), record as queued, start when the previous sweep is done. Call from a blocking thread inside the runtime.
    pub fn submit(self: &Arc<Self>, req: SweepRequest, raw: Value) -> Result<String, ApiError> {
        let p = prepare(&req, &self.limits)?;
        // On a queue, it must answer now (within `rtlplan_queue::CONNECT_TIMEOUT`): a sweep its
        // workers could never get is refused, not stored.
        if let Some(url) = &self.queue {
            rtlplan_queue::Queue::connect(url)
                .map_err(|e| ApiError::unavailable("queue_unreachable", e.to_string()))?;
        }
        let id = format!("s{:06}", self.next.fetch_add(1, Ordering::Relaxed));
        let rec = SweepRecord {
            id: id.clone(),
            status: SweepStatus::Queued,
            scenario: p.scenario.name.clone(),
            seed0: p.spec.seed0,
            runs: p.spec.runs,
            duration_s: p.spec.duration_s,
            keep_worst: p.keep_worst,
            workers: self.limits.workers.max(1),
            submitted_unix_s: now_unix_s(),
            started_unix_s: None,
            finished_unix_s: None,
            request: raw,
            worst_runs: BTreeMap::new(),
            error: None,
        };
        let bytes =
            serde_json::to_vec_pretty(&rec).map_err(|e| ApiError::internal(e.to_string()))?;
        write_atomic(&self.record_path(&id), &bytes)
            .map_err(|e| ApiError::internal(format!("could not store the sweep: {e}")))?;
        self.records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(id.clone(), rec);
        self.results
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(id.clone(), Vec::new());
        let live = Arc::new(Live {
            done: AtomicU64::new(0),
            cancel: AtomicBool::new(false),
            started: Mutex::new(None),
        });
        self.live
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(id.clone(), live.clone());
        let me = self.clone();
        let sid = id.clone();
        tokio::spawn(async move {
            let Ok(_turn) = me.turn.clone().acquire_owned().await else {
                return;
            };
            if live.cancel.load(Ordering::Relaxed) {
                me.live
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .remove(&sid);
                return;
            }
            let m = me.clone();
            let l = live.clone();
            let s = sid.clone();
            let res = crate::background::run(move || m.execute(&s, p, &l)).await;
            let err = match res {
                Ok(Ok(())) => None,
                Ok(Err(e)) => Some(e),
                Err(e) => Some(RunError {
                    code: "internal".into(),
                    message: format!("the sweep {e}"),
                }),
            };
            me.live
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .remove(&sid);
            if live.cancel.load(Ordering::Relaxed) {
                return;
            }
            me.update(&sid, |r| {
                r.finished_unix_s = Some(now_unix_s());
                match err {
                    None => r.status = SweepStatus::Done,
                    Some(e) => {
                        r.status = SweepStatus::Failed;
                        r.error = Some(e);
                    }
                }
            });
        });
        Ok(id)
    }

    /// The sweep itself, on a blocking thread: every seed, then the worst runs' traces.
    fn execute(&self, id: &str, p: Prepared, live: &Live) -> Result<(), RunError> {
        let fail = |code: &str, m: String| RunError {
            code: code.into(),
            message: m,
        };
        let model = CompiledScenario::new(&p.scenario)
            .map_err(|e| fail("compile_failed", e.to_string()))?;
        *live.started.lock().unwrap_or_else(|p| p.into_inner()) = Some(Instant::now());
        self.update(id, |r| {
            r.status = SweepStatus::Running;
            r.started_unix_s = Some(now_unix_s());
        });
        let file = fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(self.lines_path(id))
            .map_err(|e| fail("storage", format!("could not open the run log: {e}")))?;
        let file = Mutex::new(file);
        let store_err: Mutex<Option<String>> = Mutex::new(None);
        let on_done = |r: &SweepRun| {
            let mut line = serde_json::to_string(r).unwrap_or_default();
            line.push('\n');
            if let Err(e) = file
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .write_all(line.as_bytes())
            {
                *store_err.lock().unwrap_or_else(|p| p.into_inner()) = Some(e.to_string());
                live.cancel.store(true, Ordering::Relaxed);
            }
            // A sweep deleted while running has no entry any more: nothing to keep.
            if let Some(v) = self
                .results
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .get_mut(id)
            {
                v.push(r.clone());
            }
            live.done.fetch_add(1, Ordering::Relaxed);
        };
        match &self.queue {
            None => {
                let workers = self.limits.workers.max(1);
                run_parallel(&model, &p.spec, workers, &live.cancel, &on_done)
                    .map_err(|e| fail("run_failed", e.to_string()))?;
            }
            Some(url) => {
                let q = rtlplan_queue::Queue::connect(url)
                    .map_err(|e| fail("queue_unreachable", e.to_string()))?;
                let job = rtlplan_queue::SweepJob::new(
                    &format!("{id}-{}", std::process::id()),
                    &p.source,
                    &p.file,
                    &p.scenario,
                    &p.spec,
                );
                q.run_sweep(
                    &job,
                    &live.cancel,
                    std::time::Duration::from_secs(60),
                    &mut |r| on_done(r),
                )
                .map_err(|e| fail("queue_failed", e.to_string()))?;
            }
        }
        if let Some(e) = store_err.lock().unwrap_or_else(|p| p.into_inner()).take() {
            return Err(fail(
                "storage",
                format!("could not append to the run log: {e}"),
            ));
        }
        let _ = file.lock().unwrap_or_else(|p| p.into_inner()).sync_all();
        if live.cancel.load(Ordering::Relaxed) {
            return Ok(());
        }
        self.update(id, |r| r.status = SweepStatus::KeepingTraces);
        let agg = aggregate(&self.results_of(id), p.keep_worst);
        for seed in agg.worst.seeds() {
            let Some((_, out)) = run_one(&model, &p.spec, seed, true, &live.cancel)
                .map_err(|e| fail("run_failed", e.to_string()))?
            else {
                return Ok(());
            };
            let request = serde_json::json!({
                "sweep": id,
                "scenario": p.scenario.name,
                "seed": seed,
                "duration_s": p.spec.duration_s,
                "events": p.spec.timeline(&p.scenario, seed).to_toml(&p.scenario),
            });
            let compiled = p.inline.then(|| {
                serde_json::to_value(rtlplan_runtime::session::describe(&model))
                    .unwrap_or(Value::Null)
            });
            let rows = out.trace.as_ref().map_or(&[][..], |t| &t.rows[..]);
            let mcap = rtlplan_foxglove::write_run(
                &rtlplan_runtime::session::describe(&model),
                rows,
                &out.notifications,
            )
            .map_err(|e| fail("internal", e.to_string()))?;
            let run_id = self
                .runs
                .insert_finished(request, &out, compiled, &mcap)
                .map_err(|e| {
                    fail(
                        "storage",
                        format!("could not store run of seed {seed}: {e}"),
                    )
                })?;
            self.update(id, |r| {
                r.worst_runs.insert(seed, run_id);
            });
        }
        Ok(())
    }

    fn results_of(&self, id: &str) -> Vec<SweepRun> {
        self.results
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get(id)
            .cloned()
            .unwrap_or_default()
    }

    /// Every finished run's line, sorted by seed.
    pub fn runs_of(&self, id: &str) -> Option<Vec<SweepRun>> {
        self.records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .contains_key(id)
            .then(|| {
                let mut v = self.results_of(id);
                v.sort_by_key(|r| r.seed);
                v
            })
    }

    pub fn get(&self, id: &str) -> Option<SweepView> {
        let rec = self
            .records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get(id)
            .cloned()?;
        let runs = self.results_of(id);
        let done = runs.len() as u64;
        let elapsed_s = match self
            .live
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get(id)
            .and_then(|l| *l.started.lock().unwrap_or_else(|p| p.into_inner()))
        {
            Some(t0) => t0.elapsed().as_secs_f64(),
            None => match (rec.started_unix_s, rec.finished_unix_s) {
                (Some(a), Some(b)) => b - a,
                _ => 0.0,
            },
        };
        let runs_per_s = if elapsed_s > 0.0 {
            done as f64 / elapsed_s
        } else {
            0.0
        };
        let left = rec.runs.saturating_sub(done);
        let eta_s = match rec.status {
            SweepStatus::Done | SweepStatus::Failed => Some(0.0),
            _ if left == 0 => Some(0.0),
            _ => (runs_per_s > 0.0).then(|| left as f64 / runs_per_s),
        };
        Some(SweepView {
            aggregate: aggregate(&runs, rec.keep_worst),
            progress: SweepProgress {
                done,
                total: rec.runs,
                runs_per_s,
                eta_s,
            },
            id: rec.id,
            status: rec.status,
            scenario: rec.scenario,
            seed0: rec.seed0,
            runs: rec.runs,
            duration_s: rec.duration_s,
            workers: rec.workers,
            worst_runs: rec.worst_runs,
            submitted_unix_s: rec.submitted_unix_s,
            started_unix_s: rec.started_unix_s,
            finished_unix_s: rec.finished_unix_s,
            error: rec.error,
            request: rec.request,
        })
    }

    /// Newest first, without statistics.
    pub fn list(&self) -> Vec<SweepRecord> {
        self.records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .values()
            .rev()
            .cloned()
            .collect()
    }

    /// Cancel (if queued or running) and delete a sweep and its run log; the worst runs it
    /// stored stay (they are ordinary runs, deleted through `/api/runs`). False if unknown.
    pub fn delete(&self, id: &str) -> Result<bool, ApiError> {
        let removed = self
            .records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remove(id);
        if removed.is_none() {
            return Ok(false);
        }
        if let Some(l) = self.live.lock().unwrap_or_else(|p| p.into_inner()).get(id) {
            l.cancel.store(true, Ordering::Relaxed);
        }
        self.results
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remove(id);
        remove_files(&[self.lines_path(id), self.record_path(id)])
            .map_err(|e| ApiError::internal(format!("could not delete sweep files: {e}")))?;
        Ok(true)
    }
}
