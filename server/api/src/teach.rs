//! Teach mode's server-side state: recorded demonstrations, learned motions, learning jobs.
//!
//! Owns [`Teach`]: the demos taken from the live session (moved out of the runner by
//! `stop_recording`), the motions learned from them, and the learn jobs (202 + polling; each
//! waits for a permit of the batch worker pool, so learning never competes with more than
//! `workers` batch runs, and at most [`MAX_ACTIVE_JOBS`] wait at once). Must not touch the
//! session itself (that is the runner's, through `Live::request`) nor learn anything itself
//! (`rtlplan_runtime::learned` does). All bounded: demos, motions and kept jobs.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use rtlplan_budget::Budget;
use rtlplan_motion::{LearnedMotion, MotionKind};
use rtlplan_runtime::learned::{MAX_TEACH_DEMOS, learn_from_recordings};
use rtlplan_runtime::teach::RecordedDemo;
use serde::Serialize;
use tokio::sync::Semaphore;
use utoipa::ToSchema;

use crate::error::{ApiError, Detail};

/// Most demonstrations kept (each at most 2 min at 100 Hz: ≈ 0.7 MB).
pub const MAX_DEMOS: usize = 32;
/// Most learned motions kept.
pub const MAX_MOTIONS: usize = 16;
/// Learn jobs queued or running at once (429 past it).
pub const MAX_ACTIVE_JOBS: usize = 2;
/// Finished jobs kept for polling (oldest forgotten first).
pub const MAX_KEPT_JOBS: usize = 32;
/// Points of a demo's path in the `GET /api/teach` summary (the 3D view's line).
pub const PATH_POINTS: usize = 200;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    Queued,
    Running,
    Done,
    Failed,
}

/// A learn job as clients poll it.
#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct Job {
    pub id: String,
    pub status: JobStatus,
    /// 0..1
    pub progress: f64,
    /// The motion being learned.
    pub motion: String,
    /// The demos it learns from.
    pub demos: Vec<String>,
    /// Fit residual RMS over all aligned samples (m), once done.
    pub fit_error: Option<f64>,
    /// The learner's last progress line.
    pub last_line: Option<String>,
    pub error: Option<String>,
}

/// One recorded demonstration, summarised.
#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct DemoInfo {
    pub id: String,
    pub samples: usize,
    pub duration_s: f64,
    /// The recording hit its 2-minute bound.
    pub truncated: bool,
    /// The TCP path, decimated to at most 200 points (base frame, m).
    pub path_m: Vec<[f64; 3]>,
}

/// One learned motion.
#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct MotionInfo {
    pub name: String,
    pub demos: Vec<String>,
    /// Fit residual RMS (m).
    pub fit_error: f64,
    /// Roll-out RMS against each demonstration (m).
    pub rollout_rms_m: Vec<f64>,
    /// periodic | open
    pub kind: String,
    /// The controllable proposition it was last bound to.
    pub bound_to: Option<String>,
    /// The learned reference x*(φ) over one period / the stroke, at most 200 points (m).
    pub path_m: Vec<[f64; 3]>,
}

/// `GET /api/teach`.
#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct TeachView {
    pub teach_mode: bool,
    pub recording: bool,
    /// Samples of the recording in progress (100 Hz).
    pub recording_samples: usize,
    pub demos: Vec<DemoInfo>,
    pub motions: Vec<MotionInfo>,
    /// The newest learn job.
    pub job: Option<Job>,
}

struct MotionEntry {
    info: MotionInfo,
    motion: Arc<LearnedMotion>,
}

struct JobCtl {
    job: Mutex<Job>,
    progress_bits: AtomicU64,
}

impl JobCtl {
    fn snapshot(&self) -> Job {
        let mut j = self.job.lock().unwrap_or_else(|p| p.into_inner()).clone();
        if j.status == JobStatus::Running {
            j.progress = f64::from_bits(self.progress_bits.load(Ordering::Relaxed));
        }
        j
    }
}

/// Teach mode as the server last set it, for the session generation it was set on (a load or
/// reset starts a fresh session, not in teach mode).
#[derive(Clone, Copy, Default)]
struct ModeState {
    generation: u64,
    teach_mode: bool,
    recording: bool,
}

#[derive(Default)]
struct Inner {
    mode: ModeState,
    demos: BTreeMap<String, Arc<RecordedDemo>>,
    motions: BTreeMap<String, MotionEntry>,
    jobs: BTreeMap<String, Arc<JobCtl>>,
    newest_job: Option<String>,
}

#[derive(Default)]
pub struct Teach {
    inner: Mutex<Inner>,
    next_demo: AtomicU64,
    next_job: AtomicU64,
    active_jobs: AtomicUsize,
}

fn decimate(pos: &[[f64; 3]], n: usize) -> Vec<[f64; 3]> {
    if pos.len() <= n {
        return pos.to_vec();
    }
    (0..n).map(|i| pos[i * (pos.len() - 1) / (n - 1)]).collect()
}

/// A motion name the runtime accepts: a lower-case letter, then letters, digits, `_`.
pub fn valid_motion_name(name: &str) -> bool {
    name.len() <= 64
        && name.chars().next().is_some_and(|c| c.is_ascii_lowercase())
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

fn bad(code: &str, path: &str, m: String) -> ApiError {
    ApiError::bad_request(code, m.clone()).with_details(vec![Detail::field(path, m)])
}

impl Teach {
    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Teach mode and recording for the live session of `generation`.
    pub fn mode(&self, generation: u64) -> (bool, bool) {
        let m = self.lock().mode;
        if m.generation == generation {
            (m.teach_mode, m.recording)
        } else {
            (false, false)
        }
    }

    pub fn set_mode(&self, generation: u64, teach_mode: bool, recording: bool) {
        self.lock().mode = ModeState {
            generation,
            teach_mode,
            recording,
        };
    }

    /// 409 when no further demo can be kept (checked before a recording is taken out of the
    /// session, so a full store never loses one).
    pub fn check_room(&self) -> Result<(), ApiError> {
        if self.lock().demos.len() >= MAX_DEMOS {
            return Err(ApiError::conflict(
                "too_many_demos",
                format!("{MAX_DEMOS} demos are stored; delete some first"),
            ));
        }
        Ok(())
    }

    /// Keep a demo taken from the session; 409 when the store is full.
    pub fn add_demo(&self, demo: RecordedDemo) -> Result<DemoInfo, ApiError> {
        self.check_room()?;
        let mut g = self.lock();
        let id = format!("d{:04}", self.next_demo.fetch_add(1, Ordering::Relaxed) + 1);
        let info = summarise(&id, &demo);
        g.demos.insert(id, Arc::new(demo));
        Ok(info)
    }

    pub fn demo(&self, id: &str) -> Option<Arc<RecordedDemo>> {
        self.lock().demos.get(id).cloned()
    }

    pub fn delete_demo(&self, id: &str) -> bool {
        self.lock().demos.remove(id).is_some()
    }

    pub fn job(&self, id: &str) -> Option<Job> {
        self.lock().jobs.get(id).map(|j| j.snapshot())
    }

    pub fn motion(&self, name: &str) -> Option<Arc<LearnedMotion>> {
        self.lock().motions.get(name).map(|m| m.motion.clone())
    }

    pub fn mark_bound(&self, name: &str, proposition: &str) {
        if let Some(m) = self.lock().motions.get_mut(name) {
            m.info.bound_to = Some(proposition.to_string());
        }
    }

    pub fn view(&self, generation: u64, recording_samples: usize) -> TeachView {
        let g = self.lock();
        let (teach_mode, recording) = if g.mode.generation == generation {
            (g.mode.teach_mode, g.mode.recording)
        } else {
            (false, false)
        };
        TeachView {
            teach_mode,
            recording,
            recording_samples: if recording { recording_samples } else { 0 },
            demos: g.demos.iter().map(|(id, d)| summarise(id, d)).collect(),
            motions: g.motions.values().map(|m| m.info.clone()).collect(),
            job: g
                .newest_job
                .as_ref()
                .and_then(|id| g.jobs.get(id))
                .map(|j| j.snapshot()),
        }
    }

    /// Validate a learn request and queue it on the worker pool (`permits`); the job's id.
    /// The learning runs under a budget of `time` from when it starts (not while queued).
    pub fn learn(
        self: &Arc<Self>,
        name: &str,
        demo_ids: &[String],
        kind: Option<MotionKind>,
        permits: Arc<Semaphore>,
        time: Duration,
    ) -> Result<Job, ApiError> {
        if !valid_motion_name(name) {
            return Err(bad(
                "invalid_name",
                "name",
                format!(
                    "motion name `{name}` must be a lower-case letter followed by lower-case letters, digits or `_` (at most 64)"
                ),
            ));
        }
        if demo_ids.is_empty() || demo_ids.len() > MAX_TEACH_DEMOS {
            return Err(bad(
                "invalid_demos",
                "demos",
                format!(
                    "learning takes 1-{MAX_TEACH_DEMOS} demos, got {}",
                    demo_ids.len()
                ),
            ));
        }
        let mut recordings = Vec::with_capacity(demo_ids.len());
        {
            let g = self.lock();
            for (i, id) in demo_ids.iter().enumerate() {
                if demo_ids[..i].contains(id) {
                    return Err(bad(
                        "invalid_demos",
                        &format!("demos[{i}]"),
                        format!("demo `{id}` is listed twice"),
                    ));
                }
                let Some(d) = g.demos.get(id) else {
                    let known: Vec<&str> = g.demos.keys().map(String::as_str).collect();
                    return Err(bad(
                        "unknown_demo",
                        &format!("demos[{i}]"),
                        format!("no demo `{id}` (recorded: {})", known.join(", ")),
                    ));
                };
                if d.len() < 2 {
                    return Err(bad(
                        "invalid_demos",
                        &format!("demos[{i}]"),
                        format!("demo `{id}` has {} samples; record a longer one", d.len()),
                    ));
                }
                recordings.push(d.clone());
            }
            if !g.motions.contains_key(name) && g.motions.len() >= MAX_MOTIONS {
                return Err(ApiError::conflict(
                    "too_many_motions",
                    format!("{MAX_MOTIONS} motions are stored; reuse a name"),
                ));
            }
        }
        if self.active_jobs.fetch_add(1, Ordering::AcqRel) >= MAX_ACTIVE_JOBS {
            self.active_jobs.fetch_sub(1, Ordering::AcqRel);
            return Err(ApiError::too_many(
                "learn_queue_full",
                format!("{MAX_ACTIVE_JOBS} learn jobs are already queued or running; retry later"),
            ));
        }
        let id = format!("j{:04}", self.next_job.fetch_add(1, Ordering::Relaxed) + 1);
        let job = Job {
            id: id.clone(),
            status: JobStatus::Queued,
            progress: 0.0,
            motion: name.to_string(),
            demos: demo_ids.to_vec(),
            fit_error: None,
            last_line: None,
            error: None,
        };
        let ctl = Arc::new(JobCtl {
            job: Mutex::new(job.clone()),
            progress_bits: AtomicU64::new(0),
        });
        {
            let mut g = self.lock();
            g.jobs.insert(id.clone(), ctl.clone());
            g.newest_job = Some(id.clone());
            while g.jobs.len() > MAX_KEPT_JOBS {
                let oldest = g.jobs.keys().next().cloned();
                if let Some(k) = oldest {
                    g.jobs.remove(&k);
                }
            }
        }
        let me = self.clone();
        let name = name.to_string();
        tokio::spawn(async move { me.run_job(name, recordings, kind, ctl, permits, time).await });
        Ok(job)
    }

    async fn run_job(
        self: Arc<Self>,
        name: String,
        recordings: Vec<Arc<RecordedDemo>>,
        kind: Option<MotionKind>,
        ctl: Arc<JobCtl>,
        permits: Arc<Semaphore>,
        time: Duration,
    ) {
        let permit = permits.acquire_owned().await;
        ctl.job.lock().unwrap_or_else(|p| p.into_inner()).status = JobStatus::Running;
        let c = ctl.clone();
        let n = name.clone();
        let out = crate::background::run(move || {
            let budget = Budget::with_time(time);
            let owned: Vec<RecordedDemo> = recordings.iter().map(|d| (**d).clone()).collect();
            learn_from_recordings(&n, &owned, kind, &budget, &mut |f, line| {
                c.progress_bits.store(f.to_bits(), Ordering::Relaxed);
                c.job.lock().unwrap_or_else(|p| p.into_inner()).last_line = Some(line.into());
            })
        })
        .await;
        drop(permit);
        let mut j = ctl.job.lock().unwrap_or_else(|p| p.into_inner());
        match out {
            Ok(Ok(learned)) => {
                j.status = JobStatus::Done;
                j.progress = 1.0;
                j.fit_error = Some(learned.report.fit_rms_m);
                let info = MotionInfo {
                    name: name.clone(),
                    demos: j.demos.clone(),
                    fit_error: learned.report.fit_rms_m,
                    rollout_rms_m: learned.report.rms_m.clone(),
                    kind: format!("{:?}", learned.kind).to_lowercase(),
                    bound_to: None,
                    path_m: reference_path(&learned.motion, PATH_POINTS),
                };
                self.lock().motions.insert(
                    name,
                    MotionEntry {
                        info,
                        motion: learned.motion,
                    },
                );
            }
            Ok(Err(e)) => {
                j.status = JobStatus::Failed;
                j.progress = f64::from_bits(ctl.progress_bits.load(Ordering::Relaxed));
                j.error = Some(match e {
                    rtlplan_runtime::Error::Exhausted(x) => format!("learning stopped: {x}"),
                    e => e.to_string(),
                });
            }
            Err(e) => {
                j.status = JobStatus::Failed;
                j.error = Some(format!("the learner {e}"));
            }
        }
        drop(j);
        self.active_jobs.fetch_sub(1, Ordering::AcqRel);
    }
}

/// `n` points of the motion's reference: one period (the end point left out, it is the
/// start) or the whole stroke.
fn reference_path(m: &LearnedMotion, n: usize) -> Vec<[f64; 3]> {
    let n = n.max(2);
    let denom = match m.kind {
        MotionKind::Periodic => n as f64,
        MotionKind::Open => (n - 1) as f64,
    };
    (0..n)
        .map(|i| {
            let p = m.reference(i as f64 / denom).pos_m;
            [p.x, p.y, p.z]
        })
        .collect()
}

fn summarise(id: &str, d: &RecordedDemo) -> DemoInfo {
    DemoInfo {
        id: id.to_string(),
        samples: d.len(),
        duration_s: d.duration_s(),
        truncated: d.truncated,
        path_m: decimate(&d.pos_m, PATH_POINTS),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_ends_and_bound() {
        let pos: Vec<[f64; 3]> = (0..1001).map(|i| [i as f64, 0.0, 0.0]).collect();
        let d = decimate(&pos, PATH_POINTS);
        assert_eq!(d.len(), PATH_POINTS);
        assert_eq!(d[0], pos[0]);
        assert_eq!(d[PATH_POINTS - 1], pos[1000]);
        assert!(d.windows(2).all(|w| w[1][0] > w[0][0]));
        assert_eq!(decimate(&pos[..5], PATH_POINTS).len(), 5);
    }

    #[test]
    fn demo_store_is_bounded_and_ids_are_unique() {
        let t = Teach::default();
        let mut ids = std::collections::HashSet::new();
        for _ in 0..MAX_DEMOS {
            ids.insert(t.add_demo(RecordedDemo::default()).unwrap().id);
        }
        assert_eq!(ids.len(), MAX_DEMOS);
        assert_eq!(t.check_room().unwrap_err().body.code, "too_many_demos");
        assert_eq!(
            t.add_demo(RecordedDemo::default()).unwrap_err().status,
            axum::http::StatusCode::CONFLICT
        );
        let first = ids.iter().next().unwrap().clone();
        assert!(t.delete_demo(&first) && !t.delete_demo(&first));
        assert!(t.check_room().is_ok());
        let again = t.add_demo(RecordedDemo::default()).unwrap().id;
        assert!(!ids.contains(&again), "ids are never reused");
    }

    #[test]
    fn motion_names() {
        for ok in ["loop", "wipe_2", "a"] {
            assert!(valid_motion_name(ok), "{ok}");
        }
        for bad in ["", "2x", "Loop", "a-b", "../x", &"a".repeat(65)] {
            assert!(!valid_motion_name(bad), "{bad}");
        }
    }
}
