//! Bounded load test on loopback: 50 WebSocket clients (one never reads) and 20 queued batch
//! runs against one server. Reports the real-time loop's lateness and overruns with and
//! without load, and batch throughput; checks that reading clients keep getting frames, the
//! non-reading one blocks nobody, and the live session still reacts as its spec demands.
//! Bounded: fixed counts, every wait has a deadline. Wall-clock jitter is reported, never
//! asserted (a shared 2-core VM gives 10-80 ms tails).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use rtlplan_api::{Limits, ServerConfig};
use serde_json::{Value, json};

mod server_support;

async fn http(
    addr: std::net::SocketAddr,
    method: &str,
    path: &str,
    body: Option<Value>,
) -> (u16, Value) {
    server_support::json_request(addr, method, path, body.as_ref()).await
}

async fn loop_stats(addr: std::net::SocketAddr) -> Value {
    http(addr, "GET", "/api/session", None).await.1["loop"].clone()
}

fn show(label: &str, l: &Value) {
    eprintln!(
        "{label}: lateness p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs (last 1 s); overruns {} (skipped {}), ticks {}, RTF {:.3}, step mean {:.1} µs",
        l["lateness_p50_us"].as_f64().unwrap_or(0.0),
        l["lateness_p99_us"].as_f64().unwrap_or(0.0),
        l["lateness_max_us"].as_f64().unwrap_or(0.0),
        l["overruns"],
        l["skipped_ticks"],
        l["ticks"],
        l["real_time_factor"].as_f64().unwrap_or(0.0),
        l["step_mean_us"].as_f64().unwrap_or(0.0),
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fifty_clients_and_twenty_runs() {
    let dir = std::env::temp_dir().join(format!("rtlplan-server-load-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: dir.clone(),
        limits: Limits {
            workers: 2,
            max_queued: 32,
            ..Limits::default()
        },
        // RTLPLAN_LOAD_NO_RT=1 measures the same load without the raised RT priority.
        rt_priority: std::env::var_os("RTLPLAN_LOAD_NO_RT").is_none(),
        ..ServerConfig::default()
    };
    let server = rtlplan_api::start(cfg).await.unwrap();
    eprintln!(
        "real-time thread: {:?}",
        server.app.live.counters.priority()
    );
    let a = server.addr;

    // Baseline: 2.2 s unloaded (the statistics window is 1 s).
    tokio::time::sleep(Duration::from_millis(2200)).await;
    let base = loop_stats(a).await;
    show("unloaded", &base);

    // 49 reading clients at 30 Hz, one that never reads.
    let frames = Arc::new(AtomicU64::new(0));
    let mut readers = Vec::new();
    for _ in 0..49 {
        let (ws, _) = tokio_tungstenite::connect_async(format!("ws://{a}/ws?rate_hz=30"))
            .await
            .unwrap();
        let frames = frames.clone();
        readers.push(tokio::spawn(async move {
            let (_tx, mut rx) = ws.split();
            let deadline = Instant::now() + Duration::from_secs(30);
            let mut mine = 0u64;
            while Instant::now() < deadline {
                match tokio::time::timeout(Duration::from_secs(5), rx.next()).await {
                    Ok(Some(Ok(m))) if m.is_text() => {
                        if m.to_text().unwrap_or("").contains("\"op\":\"frame\"") {
                            mine += 1;
                            frames.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                    Ok(Some(Ok(_))) => {}
                    _ => break,
                }
            }
            mine
        }));
    }
    let (stalled, _) = tokio_tungstenite::connect_async(format!("ws://{a}/ws?rate_hz=60"))
        .await
        .unwrap();

    // 20 batch runs, 2 s of sim each, queued behind 2 workers.
    let t_runs = Instant::now();
    let mut ids = Vec::new();
    for seed in 0..20u64 {
        let (st, v) = http(
            a,
            "POST",
            "/api/runs",
            Some(
                json!({"scenario": "whiteboard", "duration_s": 2.0, "seed": seed,
            "events": [{"at_s": 0.5, "kind": "set", "prop": "left"}]}),
            ),
        )
        .await;
        assert_eq!(st, 202, "{v}");
        ids.push(v["id"].as_str().unwrap().to_string());
    }
    tokio::time::sleep(Duration::from_millis(1200)).await;
    let f0 = frames.load(Ordering::Relaxed);
    let t0 = Instant::now();
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let fps = (frames.load(Ordering::Relaxed) - f0) as f64 / t0.elapsed().as_secs_f64() / 49.0;
    let loaded = loop_stats(a).await;
    show("loaded (50 WS + 20 queued runs)", &loaded);
    eprintln!("frames per reading client under load: {fps:.1} Hz (asked 30)");
    assert!(fps > 5.0, "reading clients starve: {fps:.1} Hz");

    // The live session still reacts: `left` → w_left within 0.5 s of sim time.
    let (st, ack) = http(
        a,
        "POST",
        "/api/session/commands",
        Some(json!({"type": "set", "prop": "left", "value": true})),
    )
    .await;
    assert_eq!(st, 200, "{ack}");
    let t_cmd = ack["sim_time_s"].as_f64().unwrap();
    let deadline = Instant::now() + Duration::from_secs(15);
    loop {
        let (_, s) = http(a, "GET", "/api/session", None).await;
        if s["behaviour"] == "w_left" {
            let dt = s["sim_time_s"].as_f64().unwrap() - t_cmd;
            eprintln!(
                "under load: w_left {dt:.3} s of sim time after `left` (upper bound: poll period)"
            );
            break;
        }
        assert!(s["faulted"] == false, "{s}");
        assert!(
            Instant::now() < deadline,
            "no switch to w_left under load: {s}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }

    // Every run finishes and verifies.
    let deadline = Instant::now() + Duration::from_secs(240);
    let mut sim_s = 0.0;
    for id in &ids {
        loop {
            let (_, r) = http(a, "GET", &format!("/api/runs/{id}"), None).await;
            if r["status"] == "done" {
                assert_eq!(r["summary"]["verdict"], "satisfied", "{r}");
                sim_s += r["summary"]["sim_seconds"].as_f64().unwrap();
                break;
            }
            assert!(r["status"] != "failed", "{r}");
            assert!(Instant::now() < deadline, "runs not done in time: {r}");
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }
    let wall = t_runs.elapsed().as_secs_f64();
    eprintln!(
        "batch: 20 runs ({sim_s:.0} sim s) in {wall:.1} s wall with 2 workers: {:.2} runs/s, {:.1}x real time overall",
        20.0 / wall,
        sim_s / wall
    );

    // The stalled client is still connected (it only lost frames); nobody was blocked.
    let (_, m) = http(a, "GET", "/api/health", None).await;
    assert_eq!(m["status"], "ok");
    drop(stalled);
    for r in readers {
        r.abort();
    }
    server.stop().await;
    let _ = std::fs::remove_dir_all(dir);
}
