//! Sweeps across machines on a Redis Streams queue: the producer ([`Queue::run_sweep`], what
//! `rtlplan sweep --queue` and `rtlplan serve --queue` call) and the worker ([`work`], what
//! `rtlplan worker --queue` runs).
//!
//! Owns the queue protocol. Keys (all under `rtlplan:`):
//! - `rtlplan:jobs`: one stream entry per run `{sweep, seed}`, read by the consumer group
//!   `rtlplan-workers` (`XREADGROUP … >`); an entry is acknowledged and deleted only after its
//!   result is recorded.
//! - `rtlplan:sweep:<id>`: the sweep's definition ([`SweepJob`]: scenario text and its hash,
//!   binary version, seeds, duration, events), written before its entries.
//! - `rtlplan:results:<id>`: hash seed → [`SweepRun`] JSON, written with `HSETNX`, so a run
//!   executed twice (its first worker died after recording, or was presumed dead) is recorded
//!   once: results are idempotent by run id `(sweep, seed)`.
//! - `rtlplan:refused:<id>`: hash consumer → reason, for workers whose binary version or
//!   scenario hash differs from the job's; they never run such a job.
//! - `rtlplan:cancel:<id>`: set when the producer cancels; workers drop that sweep's entries.
//!
//! Delivery is at least once: a worker that dies mid-run leaves its entry pending; another
//! worker takes it over with `XAUTOCLAIM` once it has been idle `claim_idle_ms`. A live worker
//! keeps its entry fresh by re-claiming it (`XCLAIM … JUSTID`) every `claim_idle_ms / 4` while
//! it runs, so only dead workers' entries are taken. Workers may join and leave at any time:
//! each is just a consumer of the group. Runs are deterministic for (scenario, timeline, seed),
//! so the aggregate of a queued sweep equals the in-process one for the same seeds.
//!
//! Must not touch the closed loop or the statistics: runs are `rtlplan_runtime::batch::run_with`
//! and statistics `rtlplan_runtime::sweep::aggregate`, as in process.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use redis::{Commands, Connection, RedisResult, Value};
use rtlplan_runtime::batch::{Control, Progress, RunOptions, RunOutcome, run_with};
use rtlplan_runtime::sweep::{SweepEvents, SweepRun, SweepSpec};
use rtlplan_runtime::timeline::RandomEvents;
use rtlplan_runtime::{CompiledScenario, Scenario, Timeline};
use serde::{Deserialize, Serialize};

/// The version a worker must share with the producer: the package version and the queue
/// protocol. A worker built from another version refuses the job.
pub const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "+queue1");

const JOBS: &str = "rtlplan:jobs";
const GROUP: &str = "rtlplan-workers";
/// Definitions and results expire a day after the sweep was published.
const TTL_S: u64 = 24 * 3600;
/// How long a connection attempt may take before the URL counts as not answering.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(3);

#[derive(Debug, thiserror::Error)]
pub enum QueueError {
    #[error("queue {url}: not answering ({message})")]
    Unreachable { url: String, message: String },
    #[error("queue {url}: {message}")]
    Redis { url: String, message: String },
    #[error("worker `{consumer}` refused sweep {sweep}: {reason}")]
    Refused {
        sweep: String,
        consumer: String,
        reason: String,
    },
    #[error("sweep {sweep}: {message}")]
    Job { sweep: String, message: String },
}

/// 64-bit FNV-1a of the scenario text: the hash a worker checks before running a job.
pub fn scenario_hash(src: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in src.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The events of a queued sweep, in a form any worker can rebuild.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum JobEvents {
    None,
    /// A fixed timeline as TOML (`Timeline::to_toml`).
    Timeline {
        toml: String,
    },
    Random {
        params: RandomEvents,
    },
}

/// A sweep as published on the queue.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepJob {
    pub sweep: String,
    pub version: String,
    /// The scenario file's text (shipped or not); workers parse it as inline text, so its
    /// motions must be shipped ones.
    pub scenario_toml: String,
    pub scenario_file: String,
    pub scenario_hash: String,
    pub seed0: u64,
    pub runs: u64,
    pub duration_s: f64,
    pub events: JobEvents,
}

impl SweepJob {
    /// The job for `spec` on the scenario whose text is `scenario_toml` (named `file`).
    pub fn new(
        sweep: &str,
        scenario_toml: &str,
        file: &str,
        scenario: &Scenario,
        spec: &SweepSpec,
    ) -> SweepJob {
        SweepJob {
            sweep: sweep.into(),
            version: VERSION.into(),
            scenario_toml: scenario_toml.into(),
            scenario_file: file.into(),
            scenario_hash: scenario_hash(scenario_toml),
            seed0: spec.seed0,
            runs: spec.runs,
            duration_s: spec.duration_s,
            events: match &spec.events {
                SweepEvents::None => JobEvents::None,
                SweepEvents::Fixed(t) => JobEvents::Timeline {
                    toml: t.to_toml(scenario),
                },
                SweepEvents::Random(p) => JobEvents::Random { params: p.clone() },
            },
        }
    }

    /// Check the job against this binary and rebuild the scenario and spec; `Err` is the
    /// reason the worker refuses it.
    pub fn open(&self) -> Result<(Scenario, SweepSpec), String> {
        if self.version != VERSION {
            return Err(format!(
                "binary version {VERSION}, the job needs {}",
                self.version
            ));
        }
        let h = scenario_hash(&self.scenario_toml);
        if h != self.scenario_hash {
            return Err(format!(
                "scenario hash {h}, the job says {}",
                self.scenario_hash
            ));
        }
        let scenario = Scenario::parse_inline(&self.scenario_toml, &self.scenario_file)
            .map_err(|e| e.to_string())?;
        let events = match &self.events {
            JobEvents::None => SweepEvents::None,
            JobEvents::Timeline { toml } => SweepEvents::Fixed(
                Timeline::parse(toml, "timeline", &scenario).map_err(|e| e.to_string())?,
            ),
            JobEvents::Random { params } => SweepEvents::Random(params.clone()),
        };
        Ok((
            scenario,
            SweepSpec {
                seed0: self.seed0,
                runs: self.runs,
                duration_s: self.duration_s,
                events,
            },
        ))
    }
}

fn key(kind: &str, sweep: &str) -> String {
    format!("rtlplan:{kind}:{sweep}")
}

/// A connection to the queue server.
pub struct Queue {
    url: String,
    client: redis::Client,
}

impl Queue {
    /// Connect and `PING` within [`CONNECT_TIMEOUT`]: a URL that does not answer is an error
    /// here, before anything is published.
    pub fn connect(url: &str) -> Result<Queue, QueueError> {
        let unreachable = |e: &dyn std::fmt::Display| QueueError::Unreachable {
            url: url.into(),
            message: e.to_string(),
        };
        let client = redis::Client::open(url).map_err(|e| unreachable(&e))?;
        let mut con = client
            .get_connection_with_timeout(CONNECT_TIMEOUT)
            .map_err(|e| unreachable(&e))?;
        con.set_read_timeout(Some(CONNECT_TIMEOUT))
            .map_err(|e| unreachable(&e))?;
        redis::cmd("PING")
            .query::<String>(&mut con)
            .map_err(|e| unreachable(&e))?;
        Ok(Queue {
            url: url.into(),
            client,
        })
    }

    fn con(&self) -> Result<Connection, QueueError> {
        let con = self
            .client
            .get_connection_with_timeout(CONNECT_TIMEOUT)
            .map_err(|e| self.err(e))?;
        con.set_read_timeout(Some(Duration::from_secs(30)))
            .map_err(|e| self.err(e))?;
        Ok(con)
    }

    fn err(&self, e: redis::RedisError) -> QueueError {
        QueueError::Redis {
            url: self.url.clone(),
            message: e.to_string(),
        }
    }

    /// Publish `job`, wait for every run's result (calling `on_done` for each as it is
    /// recorded), then remove the sweep's keys. Returns the runs sorted by seed; when `cancel`
    /// is set, tells the workers and returns the runs recorded so far. Fails when a worker
    /// refused the job and no result arrived for `stall`.
    pub fn run_sweep(
        &self,
        job: &SweepJob,
        cancel: &AtomicBool,
        stall: Duration,
        on_done: &mut dyn FnMut(&SweepRun),
    ) -> Result<Vec<SweepRun>, QueueError> {
        let mut con = self.con()?;
        let sid = &job.sweep;
        let def = serde_json::to_string(job).map_err(|e| QueueError::Job {
            sweep: sid.clone(),
            message: e.to_string(),
        })?;
        ensure_group(&mut con).map_err(|e| self.err(e))?;
        let _: () = con
            .set_ex(key("sweep", sid), def, TTL_S)
            .map_err(|e| self.err(e))?;
        // Entries in pipelined batches: one round trip per 1000 runs.
        let seeds: Vec<u64> = (job.seed0..job.seed0 + job.runs).collect();
        for chunk in seeds.chunks(1000) {
            let mut p = redis::pipe();
            for seed in chunk {
                p.cmd("XADD")
                    .arg(JOBS)
                    .arg("*")
                    .arg("sweep")
                    .arg(sid)
                    .arg("seed")
                    .arg(*seed)
                    .ignore();
            }
            p.query::<()>(&mut con).map_err(|e| self.err(e))?;
        }
        let results = key("results", sid);
        let mut seen: BTreeMap<u64, SweepRun> = BTreeMap::new();
        let mut last_progress = Instant::now();
        let finish = |con: &mut Connection| -> RedisResult<()> {
            let _: () = redis::cmd("DEL")
                .arg(key("sweep", sid))
                .arg(key("results", sid))
                .arg(key("refused", sid))
                .query(con)?;
            Ok(())
        };
        loop {
            if cancel.load(Ordering::Relaxed) {
                let _: () = con
                    .set_ex(key("cancel", sid), 1, TTL_S)
                    .map_err(|e| self.err(e))?;
                let _ = finish(&mut con);
                break;
            }
            let n: u64 = con.hlen(&results).map_err(|e| self.err(e))?;
            if n as usize > seen.len() {
                let all: HashMap<String, String> =
                    con.hgetall(&results).map_err(|e| self.err(e))?;
                for (k, v) in all {
                    let Ok(seed) = k.parse::<u64>() else { continue };
                    if seen.contains_key(&seed) {
                        continue;
                    }
                    let run: SweepRun = serde_json::from_str(&v).map_err(|e| QueueError::Job {
                        sweep: sid.clone(),
                        message: format!("result of seed {seed}: {e}"),
                    })?;
                    on_done(&run);
                    seen.insert(seed, run);
                }
                last_progress = Instant::now();
            }
            if seen.len() as u64 >= job.runs {
                finish(&mut con).map_err(|e| self.err(e))?;
                break;
            }
            if last_progress.elapsed() > stall {
                let refused: HashMap<String, String> =
                    con.hgetall(key("refused", sid)).map_err(|e| self.err(e))?;
                if let Some((consumer, reason)) = refused.into_iter().next() {
                    let _: () = con
                        .set_ex(key("cancel", sid), 1, TTL_S)
                        .map_err(|e| self.err(e))?;
                    let _ = finish(&mut con);
                    return Err(QueueError::Refused {
                        sweep: sid.clone(),
                        consumer,
                        reason,
                    });
                }
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        Ok(seen.into_values().collect())
    }
}

fn ensure_group(con: &mut Connection) -> RedisResult<()> {
    // From id 0: entries added before the group existed are delivered too.
    match redis::cmd("XGROUP")
        .arg("CREATE")
        .arg(JOBS)
        .arg(GROUP)
        .arg("0")
        .arg("MKSTREAM")
        .query::<()>(con)
    {
        Err(e) if e.code() == Some("BUSYGROUP") => Ok(()),
        r => r,
    }
}

/// How a worker behaves.
#[derive(Clone, Debug)]
pub struct WorkerOptions {
    /// The consumer name in the group (unique per worker process).
    pub consumer: String,
    /// An entry pending this long with no sign of life is taken over (ms).
    pub claim_idle_ms: u64,
    /// Stop after this many runs (tests); None: until `stop` is set.
    pub max_runs: Option<u64>,
}

/// What a worker reports as it goes (the CLI prints it on stderr).
#[derive(Clone, Debug, PartialEq)]
pub enum WorkerEvent {
    Started {
        sweep: String,
        seed: u64,
    },
    Recorded {
        sweep: String,
        seed: u64,
        first: bool,
    },
    Refused {
        sweep: String,
        reason: String,
    },
}

struct Entry {
    id: String,
    sweep: String,
    seed: u64,
}

fn field(map: &HashMap<String, Value>, k: &str) -> Option<String> {
    map.get(k)
        .and_then(|v| redis::from_redis_value::<String>(v.clone()).ok())
}

fn entry_of(id: &redis::streams::StreamId) -> Option<Entry> {
    Some(Entry {
        id: id.id.clone(),
        sweep: field(&id.map, "sweep")?,
        seed: field(&id.map, "seed")?.parse().ok()?,
    })
}

/// Take runs from the queue at `url` and execute them until `stop` is set (or
/// `opts.max_runs` runs are done): first entries another worker left idle for
/// `claim_idle_ms` (it died), then new ones.
pub fn work(
    url: &str,
    opts: &WorkerOptions,
    stop: &AtomicBool,
    report: &mut dyn FnMut(&WorkerEvent),
) -> Result<(), QueueError> {
    let q = Queue::connect(url)?;
    let mut con = q.con()?;
    ensure_group(&mut con).map_err(|e| q.err(e))?;
    let mut models: HashMap<String, Result<(Arc<CompiledScenario>, SweepSpec), String>> =
        HashMap::new();
    let mut done = 0u64;
    let me = opts.consumer.as_str();
    while !stop.load(Ordering::Relaxed) && opts.max_runs.is_none_or(|m| done < m) {
        let claimed: redis::streams::StreamAutoClaimReply = redis::cmd("XAUTOCLAIM")
            .arg(JOBS)
            .arg(GROUP)
            .arg(me)
            .arg(opts.claim_idle_ms)
            .arg("0-0")
            .arg("COUNT")
            .arg(1)
            .query(&mut con)
            .map_err(|e| q.err(e))?;
        let entry = match claimed.claimed.first().and_then(entry_of) {
            Some(e) => Some(e),
            None => {
                let reply: Option<redis::streams::StreamReadReply> = redis::cmd("XREADGROUP")
                    .arg("GROUP")
                    .arg(GROUP)
                    .arg(me)
                    .arg("COUNT")
                    .arg(1)
                    .arg("BLOCK")
                    .arg(500)
                    .arg("STREAMS")
                    .arg(JOBS)
                    .arg(">")
                    .query(&mut con)
                    .map_err(|e| q.err(e))?;
                reply
                    .and_then(|r| r.keys.into_iter().next())
                    .and_then(|k| k.ids.first().and_then(entry_of))
            }
        };
        let Some(e) = entry else { continue };
        let drop_entry = |con: &mut Connection| -> RedisResult<()> {
            let _: () = redis::pipe()
                .cmd("XACK")
                .arg(JOBS)
                .arg(GROUP)
                .arg(&e.id)
                .ignore()
                .cmd("XDEL")
                .arg(JOBS)
                .arg(&e.id)
                .ignore()
                .query(con)?;
            Ok(())
        };
        let results = key("results", &e.sweep);
        let cancelled: bool = con.exists(key("cancel", &e.sweep)).map_err(|x| q.err(x))?;
        let recorded: bool = con.hexists(&results, e.seed).map_err(|x| q.err(x))?;
        if cancelled || recorded {
            drop_entry(&mut con).map_err(|x| q.err(x))?;
            continue;
        }
        if !models.contains_key(&e.sweep) {
            let def: Option<String> = con.get(key("sweep", &e.sweep)).map_err(|x| q.err(x))?;
            let opened = match def {
                None => Err("no definition (the sweep expired or was removed)".to_string()),
                Some(d) => serde_json::from_str::<SweepJob>(&d)
                    .map_err(|x| format!("unreadable definition: {x}"))
                    .and_then(|job| job.open())
                    .and_then(|(s, spec)| {
                        CompiledScenario::new(&s)
                            .map(|m| (m, spec))
                            .map_err(|x| x.to_string())
                    }),
            };
            models.insert(e.sweep.clone(), opened);
        }
        let (model, spec) = match &models[&e.sweep] {
            Ok(m) => m.clone(),
            Err(reason) => {
                let gone = reason.starts_with("no definition");
                if gone {
                    // Nobody can run it: the producer is gone.
                    drop_entry(&mut con).map_err(|x| q.err(x))?;
                    models.remove(&e.sweep);
                } else {
                    // Left pending for a worker that can run it.
                    let _: () = con
                        .hset(key("refused", &e.sweep), me, reason)
                        .map_err(|x| q.err(x))?;
                    report(&WorkerEvent::Refused {
                        sweep: e.sweep.clone(),
                        reason: reason.clone(),
                    });
                    std::thread::sleep(Duration::from_millis(200));
                }
                continue;
            }
        };
        report(&WorkerEvent::Started {
            sweep: e.sweep.clone(),
            seed: e.seed,
        });
        let timeline = spec.timeline(&model.scenario, e.seed);
        let run_opts = RunOptions {
            duration_s: spec.duration_s,
            seed: e.seed,
            record_trace: false,
            keep_notifications: false,
        };
        // Keep the entry ours while it runs: re-claim it well before it looks idle.
        let mut beat = Instant::now();
        let beat_every = Duration::from_millis((opts.claim_idle_ms / 4).max(1));
        let mut beat_err = None;
        let hook = &mut |_: &Progress| {
            if stop.load(Ordering::Relaxed) {
                return Control::Cancel;
            }
            if beat.elapsed() >= beat_every {
                beat = Instant::now();
                let r: RedisResult<Value> = redis::cmd("XCLAIM")
                    .arg(JOBS)
                    .arg(GROUP)
                    .arg(me)
                    .arg(0)
                    .arg(&e.id)
                    .arg("JUSTID")
                    .query(&mut con);
                if let Err(x) = r {
                    beat_err = Some(x);
                    return Control::Cancel;
                }
            }
            Control::Continue
        };
        let outcome = run_with(&model, &timeline, &run_opts, hook);
        if let Some(x) = beat_err {
            return Err(q.err(x));
        }
        let out = match outcome {
            Ok(RunOutcome::Finished(out)) => out,
            // Stopping: the entry stays pending and another worker takes it over.
            Ok(RunOutcome::Cancelled { .. }) => return Ok(()),
            Err(x) => {
                return Err(QueueError::Job {
                    sweep: e.sweep.clone(),
                    message: format!("seed {}: {x}", e.seed),
                });
            }
        };
        let run = SweepRun::of(e.seed, &out);
        let line = serde_json::to_string(&run).map_err(|x| QueueError::Job {
            sweep: e.sweep.clone(),
            message: x.to_string(),
        })?;
        let first: bool = con.hset_nx(&results, e.seed, line).map_err(|x| q.err(x))?;
        let _: () = con.expire(&results, TTL_S as i64).map_err(|x| q.err(x))?;
        drop_entry(&mut con).map_err(|x| q.err(x))?;
        report(&WorkerEvent::Recorded {
            sweep: e.sweep.clone(),
            seed: e.seed,
            first,
        });
        done += 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jobs_round_trip_and_refuse_other_versions_and_hashes() {
        let name = "whiteboard";
        let src = rtlplan_runtime::shipped::scenario_source(name).unwrap();
        let s = Scenario::shipped(name).unwrap();
        let tl = Timeline::parse(
            rtlplan_runtime::shipped::timeline_source("whiteboard_fig6").unwrap(),
            "t",
            &s,
        )
        .unwrap();
        let spec = SweepSpec {
            seed0: 3,
            runs: 4,
            duration_s: 2.0,
            events: SweepEvents::Fixed(tl),
        };
        let job = SweepJob::new("x", src, "specs/whiteboard.toml", &s, &spec);
        let wire: SweepJob = serde_json::from_str(&serde_json::to_string(&job).unwrap()).unwrap();
        let (s2, spec2) = wire.open().unwrap();
        assert_eq!(spec2, spec);
        assert_eq!(s2.name, s.name);
        let mut other = job.clone();
        other.version = "0.0.0+queue0".into();
        assert!(other.open().unwrap_err().contains("binary version"));
        let mut other = job.clone();
        other.scenario_toml.push_str("\n# edited\n");
        assert!(other.open().unwrap_err().contains("scenario hash"));
        assert_ne!(scenario_hash("a"), scenario_hash("b"));
    }

    #[test]
    fn a_queue_that_does_not_answer_is_a_clear_error() {
        // Port 1 on loopback: nothing listens there.
        let e = Queue::connect("redis://127.0.0.1:1/").err().unwrap();
        assert!(matches!(e, QueueError::Unreachable { .. }), "{e}");
        assert!(e.to_string().contains("not answering"), "{e}");
        assert!(Queue::connect("not a url").is_err());
    }
}
