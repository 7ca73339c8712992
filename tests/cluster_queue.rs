//! A sweep on a real Redis Streams queue (a `redis-server` this test starts on a free loopback
//! port): worker A takes a run and is SIGKILLed in the middle of it, worker B joins afterwards,
//! takes over A's run once it has been idle and does the rest; every run is recorded exactly
//! once and the aggregate equals an in-process sweep with the same seeds. A worker refuses a
//! job for another binary version or whose scenario text does not match its hash. The server
//! with `queue` set (`rtlplan serve --queue`) sends its sweeps to the queue's workers, with the
//! same aggregate, and refuses new sweeps once the queue stops answering. A queue URL that does
//! not answer is a clear error for `rtlplan sweep`, `rtlplan worker` and the server. Skipped
//! with a message when `redis-server` is not installed, failed then under `CI=true` (.ci/run
//! installs it).

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::Duration;

use serde_json::Value;

mod server_support;
use server_support::{assert_error_shape, json_request};

const BIN: &str = env!("CARGO_BIN_EXE_rtlplan");
const SWEEP: [&str; 10] = [
    "whiteboard",
    "--runs",
    "6",
    "--seed",
    "20",
    "--duration",
    "4",
    "--random-events",
    "--event-rate",
    "0.5",
];

struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn redis_server() -> Option<(Killed, String)> {
    if Command::new("redis-server")
        .arg("--version")
        .output()
        .is_err()
    {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "redis-server is not installed, and CI=true: .ci/run must install it"
        );
        eprintln!(
            "SKIPPED cluster_queue: redis-server is not installed (apt-get install redis-server)"
        );
        return None;
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let child = Command::new("redis-server")
        .args(["--port", &port.to_string(), "--bind", "127.0.0.1"])
        .args(["--save", "", "--appendonly", "no"])
        .stdout(Stdio::null())
        .spawn()
        .expect("redis-server starts");
    let server = Killed(child);
    let url = format!("redis://127.0.0.1:{port}/");
    for _ in 0..200 {
        if rtlplan_queue::Queue::connect(&url).is_ok() {
            return Some((server, url));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("redis-server on {url} never answered");
}

/// A worker process and a channel of its stderr lines.
fn worker(url: &str, name: &str) -> (Killed, mpsc::Receiver<String>) {
    let mut child = Command::new(BIN)
        .args([
            "worker",
            "--queue",
            url,
            "--name",
            name,
            "--claim-idle-ms",
            "1500",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .expect("rtlplan worker starts");
    let err = child.stderr.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (Killed(child), rx)
}

fn last_json_line(out: &std::process::Output) -> Value {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().last().unwrap_or_else(|| {
        panic!(
            "no output; stderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    serde_json::from_str(line).unwrap()
}

/// Seed of a `started` / `recorded` worker line.
fn seed_of(line: &str) -> u64 {
    line.split(" seed ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no seed in `{line}`"))
}

#[test]
fn a_killed_worker_loses_no_run_and_the_aggregate_equals_in_process() {
    let Some((_redis, url)) = redis_server() else {
        return;
    };
    let (mut a, a_lines) = worker(&url, "a");
    let sweep = Command::new(BIN)
        .arg("sweep")
        .args(SWEEP)
        .args(["--queue", &url, "--quiet"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("rtlplan sweep starts");
    // A takes its first run: kill it in the middle of it.
    let killed_seed = loop {
        let line = a_lines
            .recv_timeout(Duration::from_secs(120))
            .expect("worker a starts a run");
        if line.contains(" started ") {
            break seed_of(&line);
        }
        assert!(!line.contains("recorded"), "{line}");
    };
    a.0.kill().unwrap();
    a.0.wait().unwrap();
    let a_rest: Vec<String> = a_lines.try_iter().collect();
    assert!(
        a_rest.iter().all(|l| !l.contains("recorded")),
        "a recorded nothing: {a_rest:?}"
    );
    // B joins after A died and does every run, A's included (taken over once idle).
    let (_b, b_lines) = worker(&url, "b");
    let out = sweep.wait_with_output().unwrap();
    assert!(
        out.status.code().is_some_and(|c| c <= 1),
        "queued sweep failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let queued = last_json_line(&out);

    let mut recorded: BTreeMap<u64, usize> = BTreeMap::new();
    while let Ok(line) = b_lines.recv_timeout(Duration::from_millis(500)) {
        if line.contains(" recorded ") {
            assert!(!line.contains("already recorded"), "{line}");
            *recorded.entry(seed_of(&line)).or_default() += 1;
        }
    }
    let want: BTreeMap<u64, usize> = (20..26).map(|s| (s, 1)).collect();
    assert_eq!(recorded, want, "every run recorded exactly once, by b");
    assert!(recorded.contains_key(&killed_seed));
    assert_eq!(queued["aggregate"]["runs"], 6, "{queued}");

    let local = Command::new(BIN)
        .arg("sweep")
        .args(SWEEP)
        .args(["--workers", "2", "--quiet"])
        .output()
        .unwrap();
    let local = last_json_line(&local);
    assert_eq!(
        queued["aggregate"], local["aggregate"],
        "queued vs in-process aggregate"
    );

    // Another binary version: the worker refuses it and the producer says who and why.
    let s = rtlplan_runtime::Scenario::shipped("whiteboard").unwrap();
    let spec = rtlplan_runtime::sweep::SweepSpec {
        seed0: 0,
        runs: 1,
        duration_s: 1.0,
        events: rtlplan_runtime::sweep::SweepEvents::None,
    };
    let src = rtlplan_runtime::shipped::scenario_source("whiteboard").unwrap();
    let mut job = rtlplan_queue::SweepJob::new("old", src, "specs/whiteboard.toml", &s, &spec);
    job.version = "0.0.1+queue0".into();
    let q = rtlplan_queue::Queue::connect(&url).unwrap();
    let e = q
        .run_sweep(
            &job,
            &AtomicBool::new(false),
            Duration::from_secs(2),
            &mut |_| {},
        )
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("refused") && e.contains("binary version") && e.contains("`b`"),
        "{e}"
    );
    // A scenario text that does not match the hash the job carries (altered on the way, or
    // another file): refused too, before anything runs.
    let mut job = rtlplan_queue::SweepJob::new("altered", src, "specs/whiteboard.toml", &s, &spec);
    job.scenario_toml.push_str("\n# altered after hashing\n");
    let e = q
        .run_sweep(
            &job,
            &AtomicBool::new(false),
            Duration::from_secs(2),
            &mut |_| {},
        )
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("refused") && e.contains("scenario hash") && e.contains("`b`"),
        "{e}"
    );
    let b_rest: Vec<String> = b_lines.try_iter().collect();
    assert!(
        b_rest
            .iter()
            .all(|l| !l.contains("started altered") && !l.contains("started old")),
        "a refused job never runs: {b_rest:?}"
    );
}

#[test]
fn a_queue_that_does_not_answer_is_a_clear_error_everywhere() {
    let dead = "redis://127.0.0.1:1/";
    let out = Command::new(BIN)
        .args([
            "sweep",
            "whiteboard",
            "--runs",
            "2",
            "--duration",
            "1",
            "--quiet",
            "--queue",
            dead,
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not answering") && err.contains("127.0.0.1:1"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    let out = Command::new(BIN)
        .args(["worker", "--queue", dead])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not answering"));
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let dir = std::env::temp_dir().join(format!("rtlplan-queue-dead-{}", std::process::id()));
    let r = rt.block_on(rtlplan_api::start(rtlplan_api::ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: dir.clone(),
        start_paused: true,
        queue: Some(dead.into()),
        ..rtlplan_api::ServerConfig::default()
    }));
    let e = r.err().expect("the server refuses to start").to_string();
    assert!(e.contains("not answering"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

/// `rtlplan serve --queue`: the server's sweeps run on the queue's workers (a worker process
/// here), and `GET /api/sweeps/{id}` reports the aggregate an in-process `rtlplan sweep` prints
/// for the same seeds; the worst runs are still stored with their traces. When the queue stops
/// answering, `POST /api/sweeps` is refused (503, `queue_unreachable`) and nothing is stored.
#[test]
fn the_servers_sweeps_run_on_the_queues_workers() {
    let Some((redis, url)) = redis_server() else {
        return;
    };
    let (_w, w_lines) = worker(&url, "w");
    let dir = std::env::temp_dir().join(format!("rtlplan-queue-serve-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let body = serde_json::json!({
        "scenario": "whiteboard",
        "runs": 6,
        "seed": 20,
        "duration_s": 4.0,
        "random_events": {"rate_per_s": 0.5},
    });
    let (view, runs_dir_files) = rt.block_on(async {
        let server = rtlplan_api::start(rtlplan_api::ServerConfig {
            bind: "127.0.0.1:0".parse().unwrap(),
            data_dir: dir.clone(),
            start_paused: true,
            queue: Some(url.clone()),
            ..rtlplan_api::ServerConfig::default()
        })
        .await
        .expect("the server starts on a live queue");
        let a = server.addr;
        let (st, b) = json_request(a, "POST", "/api/sweeps", Some(&body)).await;
        assert_eq!(st, 202, "{b}");
        let id = b["id"].as_str().unwrap().to_string();
        let t0 = std::time::Instant::now();
        let view = loop {
            let (st, v) = json_request(a, "GET", &format!("/api/sweeps/{id}"), None).await;
            assert_eq!(st, 200, "{v}");
            if v["status"] == "done" || v["status"] == "failed" {
                break v;
            }
            assert!(t0.elapsed() < Duration::from_secs(300), "not done: {v}");
            tokio::time::sleep(Duration::from_millis(100)).await;
        };
        let files: Vec<String> = std::fs::read_dir(dir.join("runs"))
            .map(|rd| {
                rd.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        // The queue goes away: a new sweep is refused up front, nothing stored for it.
        let sweeps_before = std::fs::read_dir(dir.join("sweeps")).unwrap().count();
        drop(redis);
        let (st, b) = json_request(a, "POST", "/api/sweeps", Some(&body)).await;
        assert_error_shape(st, &b, 503, "queue_unreachable");
        assert!(
            b["message"].as_str().unwrap().contains("not answering"),
            "{b}"
        );
        assert_eq!(
            std::fs::read_dir(dir.join("sweeps")).unwrap().count(),
            sweeps_before,
            "nothing stored for the refused sweep"
        );
        server.stop().await;
        (view, files)
    });
    assert_eq!(view["status"], "done", "{view}");
    assert_eq!(view["progress"]["done"], 6, "{view}");

    let mut recorded: BTreeMap<u64, usize> = BTreeMap::new();
    while let Ok(line) = w_lines.recv_timeout(Duration::from_millis(500)) {
        if line.contains(" recorded ") {
            *recorded.entry(seed_of(&line)).or_default() += 1;
        }
    }
    let want: BTreeMap<u64, usize> = (20..26).map(|s| (s, 1)).collect();
    assert_eq!(
        recorded, want,
        "every run of the server's sweep ran on the worker, once"
    );

    let local = Command::new(BIN)
        .arg("sweep")
        .args(SWEEP)
        .args(["--workers", "2", "--quiet"])
        .output()
        .unwrap();
    assert_eq!(
        view["aggregate"],
        last_json_line(&local)["aggregate"],
        "server on the queue vs in-process aggregate"
    );
    // Worst runs: stored by the server with their traces, nothing else.
    let worst = view["worst_runs"].as_object().unwrap();
    assert!(!worst.is_empty(), "{view}");
    let traces = runs_dir_files
        .iter()
        .filter(|f| f.ends_with(".trace.csv"))
        .count();
    assert_eq!(traces, worst.len(), "{runs_dir_files:?}");
    let _ = std::fs::remove_dir_all(dir);
}
