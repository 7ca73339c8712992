//! Sweeps over REST and the command line: the statistics `GET /api/sweeps/{id}` reports equal
//! those recomputed from the sweep's stored runs and those `rtlplan sweep` prints for the same
//! seeds; the worst runs are stored with their traces (and nothing else is); bad bodies are
//! refused with located errors before anything is stored; DELETE cancels. The server runs
//! in-process on a loopback port; the CLI is the built binary.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use rtlplan_api::{Limits, ServerConfig};
use rtlplan_runtime::sweep::{SweepRun, aggregate};
use serde_json::{Value, json};

mod server_support;
use server_support::{assert_error_shape, json_request};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rtlplan-sweep-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

async fn start(dir: &Path) -> rtlplan_api::Running {
    rtlplan_api::start(ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: dir.to_path_buf(),
        start_paused: true,
        limits: Limits {
            workers: 2,
            ..Limits::default()
        },
        ..ServerConfig::default()
    })
    .await
    .unwrap()
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sweep_statistics_equal_the_stored_runs_and_the_cli() {
    let dir = temp_dir("stats");
    let server = start(&dir).await;
    let a = server.addr;
    let body = json!({
        "scenario": "whiteboard",
        "runs": 6,
        "seed": 10,
        "duration_s": 3.0,
        "random_events": {"rate_per_s": 1.0, "kinds": ["push", "stain", "set"], "push_force_n": [15.0, 45.0]},
        "keep_worst": 2,
    });
    let (st, b) = json_request(a, "POST", "/api/sweeps", Some(&body)).await;
    assert_eq!(st, 202, "{b}");
    let id = b["id"].as_str().unwrap().to_string();
    let t0 = Instant::now();
    let view = loop {
        let (st, v) = json_request(a, "GET", &format!("/api/sweeps/{id}"), None).await;
        assert_eq!(st, 200, "{v}");
        let p = &v["progress"];
        assert!(p["done"].as_u64().unwrap() <= 6, "{v}");
        assert_eq!(p["total"], 6);
        if v["status"] == "done" || v["status"] == "failed" {
            break v;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "sweep not done: {v}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert_eq!(view["status"], "done", "{view}");
    assert_eq!(view["progress"]["done"], 6);
    assert_eq!(view["progress"]["eta_s"], 0.0);
    let agg = &view["aggregate"];
    assert_eq!(agg["runs"], 6);
    let v = &agg["verdicts"];
    assert_eq!(
        v["satisfied"].as_u64().unwrap()
            + v["violated"].as_u64().unwrap()
            + v["deadlock"].as_u64().unwrap(),
        6,
        "{agg}"
    );

    // Recomputed from the stored per-run lines: the same statistics.
    let (st, lines) = json_request(a, "GET", &format!("/api/sweeps/{id}/runs"), None).await;
    assert_eq!(st, 200);
    let runs: Vec<SweepRun> = serde_json::from_value(lines).unwrap();
    let seeds: Vec<u64> = runs.iter().map(|r| r.seed).collect();
    assert_eq!(seeds, (10..16).collect::<Vec<_>>());
    assert!(runs.iter().any(|r| r.events > 0), "random events applied");
    assert_eq!(
        serde_json::to_value(aggregate(&runs, 2)).unwrap(),
        *agg,
        "GET statistics vs recomputed from the stored runs"
    );

    // Each worst run is an ordinary stored run with a trace, whose summary is the sweep's line.
    let worst = view["worst_runs"].as_object().unwrap();
    let want: Vec<u64> = {
        let a = aggregate(&runs, 2);
        a.worst.seeds()
    };
    let got: Vec<u64> = worst.keys().map(|k| k.parse().unwrap()).collect();
    assert_eq!(got, want, "{view}");
    for (seed, run_id) in worst {
        let seed: u64 = seed.parse().unwrap();
        let line = runs.iter().find(|r| r.seed == seed).unwrap();
        let (st, r) = json_request(
            a,
            "GET",
            &format!("/api/runs/{}", run_id.as_str().unwrap()),
            None,
        )
        .await;
        assert_eq!(st, 200, "{r}");
        assert_eq!(r["status"], "done");
        let s = &r["summary"];
        assert_eq!(s["seed"], seed);
        assert_eq!(s["verdict"], serde_json::to_value(line.verdict).unwrap());
        assert_eq!(s["switches"], line.switches);
        assert_eq!(s["deadline_misses"], line.deadline_misses);
        assert_eq!(s["qp_failures"], line.qp_failures);
        assert_eq!(s["sim_seconds"], line.sim_seconds);
        if let Some(m) = line.min_safety_margin_m {
            assert_eq!(s["min_safety_margin"], m);
        }
        let tr = server_support::http(
            a,
            "GET",
            &format!("/api/runs/{}/trace", run_id.as_str().unwrap()),
            None,
            "",
        )
        .await;
        assert_eq!(tr.status, 200);
        assert!(tr.text().lines().count() > 10, "a trace");
    }
    // Bounded storage: traces exist for the worst runs only.
    let traces = files_in(&dir.join("runs"))
        .into_iter()
        .filter(|f| f.ends_with(".trace.csv"))
        .count();
    assert_eq!(traces, worst.len());

    // The command line, same seeds and events: the same aggregate.
    let cli = Command::new(env!("CARGO_BIN_EXE_rtlplan"))
        .args([
            "sweep",
            "whiteboard",
            "--runs",
            "6",
            "--seed",
            "10",
            "--duration",
            "3",
            "--random-events",
            "--event-rate",
            "1",
            "--event-kinds",
            "push,stain,set",
            "--push-force",
            "15,45",
            "--worst",
            "2",
            "--workers",
            "2",
        ])
        .output()
        .expect("rtlplan sweep starts");
    let stdout = String::from_utf8_lossy(&cli.stdout);
    assert!(
        cli.status.code().is_some_and(|c| c <= 1),
        "rtlplan sweep failed: {}\n{stdout}",
        String::from_utf8_lossy(&cli.stderr)
    );
    let stderr = String::from_utf8_lossy(&cli.stderr);
    assert!(
        stderr.contains("6/6") && stderr.contains("runs/s"),
        "progress bar: {stderr}"
    );
    let last: Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(last["aggregate"], *agg, "CLI vs REST aggregate");
    assert_eq!(
        cli.status.code() == Some(0),
        agg["verdicts"]["satisfied"] == 6
    );

    // DELETE removes the sweep and its run log, not the stored worst runs.
    let (st, _) = json_request(a, "DELETE", &format!("/api/sweeps/{id}"), None).await;
    assert_eq!(st, 204);
    let (st, b) = json_request(a, "GET", &format!("/api/sweeps/{id}"), None).await;
    assert_error_shape(st, &b, 404, "unknown_sweep");
    assert!(files_in(&dir.join("sweeps")).is_empty());
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_sweeps_are_refused_before_anything_is_stored_and_delete_cancels() {
    let dir = temp_dir("bad");
    let server = start(&dir).await;
    let a = server.addr;
    let cases = [
        (
            json!({"scenario": "whiteboard", "runs": 10_000_000, "duration_s": 5.0}),
            422,
            "invalid_runs",
            "runs",
        ),
        (
            json!({"scenario": "whiteboard", "runs": 0}),
            422,
            "invalid_runs",
            "runs",
        ),
        (
            json!({"scenario": "whiteboard", "seeds": [5, 3]}),
            422,
            "invalid_runs",
            "seeds",
        ),
        (
            json!({"scenario": "whiteboard", "runs": 2, "duration_s": 0.0}),
            422,
            "invalid_duration",
            "duration_s",
        ),
        (
            json!({"scenario": "whiteboard", "runs": 2, "duration_s": -3.0}),
            422,
            "invalid_duration",
            "duration_s",
        ),
        (
            json!({"scenario": "no_such_scenario", "runs": 2}),
            404,
            "unknown_scenario",
            "scenario",
        ),
        (
            json!({"scenario": "whiteboard", "runs": 2, "events": "no_such_timeline"}),
            422,
            "invalid_event",
            "events",
        ),
        (
            json!({"scenario": "whiteboard", "runs": 2, "random_events": {"kinds": ["earthquake"]}}),
            422,
            "invalid_event",
            "random_events",
        ),
        (
            json!({"scenario": "whiteboard", "runs": 2, "events": "whiteboard_fig6", "random_events": {}}),
            422,
            "invalid_body",
            "random_events",
        ),
    ];
    for (body, status, code, field) in cases {
        let (st, b) = json_request(a, "POST", "/api/sweeps", Some(&body)).await;
        assert_error_shape(st, &b, status, code);
        assert!(
            b["details"]
                .as_array()
                .unwrap()
                .iter()
                .any(|d| d["path"] == field),
            "{body} -> {b}"
        );
    }
    let (st, b) = json_request(
        a,
        "POST",
        "/api/sweeps",
        Some(&json!({"scenario": "whiteboard", "runs": 2, "duraton_s": 1.0})),
    )
    .await;
    assert_error_shape(st, &b, 422, "invalid_body");
    let (_, list) = json_request(a, "GET", "/api/sweeps", None).await;
    assert_eq!(list, json!([]));
    assert!(files_in(&dir.join("sweeps")).is_empty(), "nothing stored");
    assert!(files_in(&dir.join("runs")).is_empty(), "nothing stored");

    // One vocabulary: a run body takes a shipped timeline by name, as `rtlplan run --events`.
    let (st, b) = json_request(
        a,
        "POST",
        "/api/runs",
        Some(&json!({"scenario": "whiteboard", "events": "whiteboard_fig6", "duration_s": 1.0})),
    )
    .await;
    assert_eq!(st, 202, "{b}");
    let (st, b) = json_request(
        a,
        "POST",
        "/api/runs",
        Some(&json!({"scenario": "whiteboard", "events": "nope", "duration_s": 1.0})),
    )
    .await;
    assert_error_shape(st, &b, 422, "invalid_event");

    // A long sweep, deleted while it runs: gone, and its workers stop.
    let (st, b) = json_request(
        a,
        "POST",
        "/api/sweeps",
        Some(&json!({"scenario": "whiteboard", "runs": 1000, "duration_s": 60.0})),
    )
    .await;
    assert_eq!(st, 202, "{b}");
    let id = b["id"].as_str().unwrap().to_string();
    tokio::time::sleep(Duration::from_millis(300)).await;
    let (st, _) = json_request(a, "DELETE", &format!("/api/sweeps/{id}"), None).await;
    assert_eq!(st, 204);
    let (st, b) = json_request(a, "GET", &format!("/api/sweeps/{id}"), None).await;
    assert_error_shape(st, &b, 404, "unknown_sweep");
    let (st, b) = json_request(a, "DELETE", &format!("/api/sweeps/{id}"), None).await;
    assert_error_shape(st, &b, 404, "unknown_sweep");
    // The next sweep starts (the cancelled one gave its turn back) and finishes.
    let (st, b) = json_request(a, "POST", "/api/sweeps", Some(&json!({"scenario": "whiteboard", "seeds": [1, 2], "duration_s": 1.0, "events": "whiteboard_fig6"}))).await;
    assert_eq!(st, 202, "{b}");
    let id = b["id"].as_str().unwrap().to_string();
    let t0 = Instant::now();
    loop {
        let (_, v) = json_request(a, "GET", &format!("/api/sweeps/{id}"), None).await;
        if v["status"] == "done" {
            assert_eq!(v["aggregate"]["runs"], 2, "{v}");
            break;
        }
        assert_ne!(v["status"], "failed", "{v}");
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "sweep not done: {v}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    server.stop().await;

    // A CLI sweep with bad input: exit 2, a message naming the field.
    for (args, needle) in [
        (vec!["whiteboard", "--runs", "10000000"], "runs"),
        (
            vec!["whiteboard", "--runs", "2", "--duration", "0"],
            "duration",
        ),
        (
            vec!["whiteboard", "--runs", "2", "--duration=-1"],
            "duration",
        ),
        (vec!["no_such_scenario", "--runs", "2"], "no_such_scenario"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_rtlplan"))
            .arg("sweep")
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}
