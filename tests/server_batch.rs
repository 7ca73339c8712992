//! A REST batch run equals `rtlplan run` on the same scenario, timeline and seed: the summary
//! field by field (except the wall-clock ones) and the trace row by row (except the
//! wall-clock QP timings). The server runs in-process on a loopback port; the CLI is the
//! built binary.

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use rtlplan_api::{Limits, ServerConfig};
use serde_json::{Value, json};

mod server_support;

/// Wall-clock fields: they differ between any two runs.
const WALL_FIELDS: [&str; 2] = ["wall_seconds", "real_time_factor"];

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rtlplan-batch-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

async fn http(addr: std::net::SocketAddr, method: &str, path: &str, body: &str) -> (u16, Vec<u8>) {
    let r = server_support::http(addr, method, path, Some(body.as_bytes()), "").await;
    (r.status, r.body)
}

/// Submit a run and poll it until it is done or failed (60 s at most); the run record.
async fn run_to_end(a: std::net::SocketAddr, body: &Value) -> Value {
    let (st, b) = http(a, "POST", "/api/runs", &body.to_string()).await;
    assert_eq!(st, 202, "{body}: {}", String::from_utf8_lossy(&b));
    let id = serde_json::from_slice::<Value>(&b).unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let t0 = Instant::now();
    loop {
        let (_, b) = http(a, "GET", &format!("/api/runs/{id}"), "").await;
        let r: Value = serde_json::from_slice(&b).unwrap();
        if r["status"] == "done" || r["status"] == "failed" {
            return r;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "run not done: {r}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// The timeline as `rtlplan run --events` reads it (TOML `[[event]]` tables).
fn to_toml(events: &[Value]) -> String {
    let mut s = String::new();
    for e in events {
        s.push_str("[[event]]\n");
        for (k, v) in e.as_object().unwrap() {
            s.push_str(&format!("{k} = {v}\n"));
        }
        s.push('\n');
    }
    s
}

/// CSV rows as maps from column to cell, without the wall-clock `qp_time*` columns.
fn csv_without_timing(csv: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].starts_with("qp_time"))
        .collect();
    let cols = keep.iter().map(|&i| header[i].to_string()).collect();
    let rows = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| cells[i].to_string()).collect()
        })
        .collect();
    (cols, rows)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rest_run_equals_cli_run() {
    // Fig. 6 of the paper: wipe right, switch left, a stain, a push, back right.
    let events = vec![
        json!({"at_s": 8.0, "kind": "set", "prop": "left"}),
        json!({"at_s": 20.0, "kind": "stain", "center_m": [0.45, -0.25], "size_m": [0.10, 0.12]}),
        json!({"at_s": 45.0, "kind": "push", "force_n": [0.0, 40.0, 0.0], "duration_s": 0.2}),
        json!({"at_s": 62.0, "kind": "set", "prop": "right"}),
    ];
    let (duration_s, seed) = (75.0, 3u64);
    let dir = temp_dir("cli");
    let timeline = dir.join("timeline.toml");
    std::fs::write(&timeline, to_toml(&events)).unwrap();

    let cli = Command::new(env!("CARGO_BIN_EXE_rtlplan"))
        .args(["run", "whiteboard", "--events"])
        .arg(&timeline)
        .args([
            "--duration",
            &duration_s.to_string(),
            "--seed",
            &seed.to_string(),
            "--out",
        ])
        .arg(dir.join("out"))
        .output()
        .expect("rtlplan run starts");
    let stdout = String::from_utf8_lossy(&cli.stdout);
    assert!(
        cli.status.code().is_some_and(|c| c <= 1),
        "rtlplan run failed: {}\n{stdout}",
        String::from_utf8_lossy(&cli.stderr)
    );
    let cli_summary: Value = serde_json::from_str(stdout.trim()).expect("a JSON summary line");

    let server = rtlplan_api::start(ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: temp_dir("api"),
        start_paused: true,
        limits: Limits::default(),
        ..ServerConfig::default()
    })
    .await
    .unwrap();
    let a = server.addr;
    let body =
        json!({"scenario": "whiteboard", "events": events, "duration_s": duration_s, "seed": seed});
    let run = run_to_end(a, &body).await;
    let id = run["id"].as_str().unwrap().to_string();
    assert_eq!(run["status"], "done", "{run}");
    let api_summary = &run["summary"];

    // Field by field: the same keys, equal values except the wall-clock ones.
    let (c, s) = (
        cli_summary.as_object().unwrap(),
        api_summary.as_object().unwrap(),
    );
    let mut ck: Vec<&String> = c.keys().collect();
    let mut sk: Vec<&String> = s.keys().collect();
    ck.sort();
    sk.sort();
    assert_eq!(ck, sk, "summary fields");
    for k in ck {
        if WALL_FIELDS.contains(&k.as_str()) {
            continue;
        }
        assert_eq!(c[k], s[k], "summary field `{k}`: CLI vs REST");
    }
    // The run is not trivial: it switched behaviours and handled the stain.
    assert!(c["switches"].as_u64().unwrap() >= 3, "{cli_summary}");
    assert!(
        c["sim_seconds"].as_f64().unwrap() >= duration_s,
        "{cli_summary}"
    );

    // Traces: row by row, apart from the QP's wall-clock timings.
    let (st, api_csv) = http(a, "GET", &format!("/api/runs/{id}/trace?format=csv"), "").await;
    assert_eq!(st, 200);
    let cli_csv = std::fs::read_to_string(dir.join("out/trace.csv")).unwrap();
    let (ch, crows) = csv_without_timing(&cli_csv);
    let (ah, arows) = csv_without_timing(&String::from_utf8_lossy(&api_csv));
    assert_eq!(ch, ah, "trace columns");
    assert_eq!(crows.len(), arows.len(), "trace rows");
    assert!(crows.len() > 1000, "{} rows", crows.len());
    for (i, (x, y)) in crows.iter().zip(&arows).enumerate() {
        assert_eq!(x, y, "trace row {i}");
    }
    server.stop().await;
}

/// `POST /api/runs` takes the timeline as text (what the GUI's composer sends: the server
/// parses it, the page parses nothing): composer lines, a TOML timeline file and the JSON
/// events give the same run; a bad line is a located 422 and nothing runs.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn timeline_text_is_parsed_by_the_server() {
    let server = rtlplan_api::start(ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: temp_dir("text"),
        start_paused: true,
        limits: Limits::default(),
        ..ServerConfig::default()
    })
    .await
    .unwrap();
    let a = server.addr;
    let events = vec![
        json!({"at_s": 0.5, "kind": "set", "prop": "left"}),
        json!({"at_s": 1.0, "kind": "stain", "center_m": [0.45, -0.25], "size_m": [0.06, 0.06]}),
        json!({"at_s": 1.5, "kind": "push", "force_n": [0.0, 30.0, 0.0], "duration_s": 0.3}),
    ];
    let lines = "0.5 set left  # the user's switch\n1 stain 0.45 -0.25\n1.5 push 0 30 0";
    let run = |body: Value| async move {
        let r = run_to_end(a, &body).await;
        assert_eq!(r["status"], "done", "{r}");
        let mut s = r["summary"].clone();
        for k in WALL_FIELDS {
            s.as_object_mut().unwrap().remove(k);
        }
        s
    };
    let base = json!({"scenario": "whiteboard", "duration_s": 3.0, "seed": 2});
    let with = |k: &str, v: Value| {
        let mut b = base.clone();
        b[k] = v;
        b
    };
    let by_events = run(with("events", json!(events))).await;
    assert_eq!(run(with("timeline", json!(lines))).await, by_events);
    assert_eq!(
        run(with("timeline", json!(to_toml(&events)))).await,
        by_events
    );
    assert_eq!(
        run(with("timeline", json!(json!(events).to_string()))).await,
        by_events
    );
    // A bad line: located at its line and column, nothing queued.
    let (st, b) = http(
        a,
        "POST",
        "/api/runs",
        &with("timeline", json!("1 set left\n2 stain 1")).to_string(),
    )
    .await;
    let v: Value = serde_json::from_slice(&b).unwrap();
    server_support::assert_error_shape(st, &v, 422, "invalid_event");
    let d = &v["details"][0];
    assert_eq!(
        (d["line"].as_u64(), d["column"].as_u64()),
        (Some(2), Some(9)),
        "{v}"
    );
    assert!(d["path"].as_str().unwrap().starts_with("timeline"), "{v}");
    assert!(
        v["message"].as_str().unwrap().contains("stain needs x y"),
        "{v}"
    );
    // Both forms at once: refused.
    let mut both = with("timeline", json!(lines));
    both["events"] = json!(events);
    let (st, b) = http(a, "POST", "/api/runs", &both.to_string()).await;
    server_support::assert_error_shape(
        st,
        &serde_json::from_slice(&b).unwrap(),
        422,
        "invalid_body",
    );
}

/// A batch run that outlives the server's `run_timeout` is stopped by its budget, not left
/// running: it fails with `time_budget_exceeded`, says where in simulated time it stopped, keeps
/// that record across reads, and the next run still executes. The overshoot past the budget
/// (issue 15: within 100 ms) is printed, not asserted (wall-clock).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_past_its_time_budget_stops_and_fails_with_the_reason() {
    // Long enough for the short run at the end (2.55 s simulated with its settle phase) on a
    // job thread that yields to the other tests' live loops (`background.rs`).
    let budget = Duration::from_millis(1500);
    let server = rtlplan_api::start(ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: temp_dir("budget"),
        start_paused: true,
        limits: Limits {
            run_timeout: budget,
            workers: 1,
            ..Limits::default()
        },
        ..ServerConfig::default()
    })
    .await
    .unwrap();
    let a = server.addr;
    // 600 s of simulated time: far more than 1.5 s of wall clock at any real-time factor.
    let long = json!({"scenario": "whiteboard", "duration_s": 600.0, "seed": 1});
    let run = run_to_end(a, &long).await;
    assert_eq!(run["status"], "failed", "{run}");
    assert_eq!(run["error"]["code"], "time_budget_exceeded", "{run}");
    let message = run["error"]["message"].as_str().unwrap();
    assert!(
        message.contains("stopped at") && message.contains("simulated time"),
        "{message}"
    );
    let stopped_at_s: f64 = message
        .split("stopped at ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no simulated time in {message}"));
    assert!(
        stopped_at_s > 0.0 && stopped_at_s < 600.0,
        "stopped at {stopped_at_s} s of 600"
    );
    let (started, finished) = (
        run["started_unix_s"].as_f64().unwrap(),
        run["finished_unix_s"].as_f64().unwrap(),
    );
    eprintln!(
        "run_timeout {} ms: the run stopped at {stopped_at_s:.3} s simulated, {:.0} ms of wall \
         clock after it started ({:+.0} ms past the budget; includes compile and the store write)",
        budget.as_millis(),
        (finished - started) * 1e3,
        (finished - started) * 1e3 - budget.as_secs_f64() * 1e3
    );
    // The failed record stays as it is.
    let id = run["id"].as_str().unwrap();
    let (st, b) = http(a, "GET", &format!("/api/runs/{id}"), "").await;
    assert_eq!(st, 200);
    let again: Value = serde_json::from_slice(&b).unwrap();
    assert_eq!(again["status"], "failed");
    assert_eq!(again["error"], run["error"]);
    // The worker is free again: a short run completes.
    let short = json!({"scenario": "whiteboard", "duration_s": 0.05, "seed": 1});
    let done = run_to_end(a, &short).await;
    assert_eq!(done["status"], "done", "{done}");
    server.stop().await;
}
