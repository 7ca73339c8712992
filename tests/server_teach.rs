//! Teach mode over real loopback sockets (docs/protocol.md "Teach"): mode on/off, demos
//! recorded from the live session while pushes drag the compliant robot, learning as a polled
//! job on the worker pool, binding a controllable proposition to the learned motion, and every
//! error path (409 outside teach mode, 400 for 0 / 5 / unknown demos, 400 with the field path
//! for an unknown or uncontrollable proposition). The session is paused and stepped, so the
//! recorded demos are deterministic.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use rtlplan_api::ServerConfig;
use serde_json::{Value, json};

mod server_support;

struct Resp {
    status: u16,
    body: Value,
}

async fn http(addr: std::net::SocketAddr, method: &str, path: &str, body: Option<Value>) -> Resp {
    let (status, body) = server_support::json_request(addr, method, path, body.as_ref()).await;
    Resp { status, body }
}

async fn post(a: std::net::SocketAddr, path: &str, body: Value) -> Resp {
    http(a, "POST", path, Some(body)).await
}

async fn get(a: std::net::SocketAddr, path: &str) -> Resp {
    http(a, "GET", path, None).await
}

#[track_caller]
fn assert_error(r: &Resp, status: u16, code: &str) {
    server_support::assert_error_shape(r.status, &r.body, status, code);
}

#[track_caller]
fn assert_field(r: &Resp, status: u16, code: &str, path: &str) {
    assert_error(r, status, code);
    assert_eq!(r.body["details"][0]["path"], path, "{}", r.body);
}

async fn step(a: std::net::SocketAddr, ticks: u32) {
    let r = post(
        a,
        "/api/session/commands",
        json!({"type": "step", "ticks": ticks}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.body);
}

/// Drag the TCP round `loops` circles with a rotating push (the dashboard's drag sends the
/// same `push` commands), 20 pushes of 0.1 s per loop.
async fn drag(a: std::net::SocketAddr, loops: usize, force_n: f64) {
    for k in 0..loops * 20 {
        let th = k as f64 / 20.0 * std::f64::consts::TAU;
        let f = [-force_n * th.sin(), force_n * th.cos(), 0.0];
        let r = post(
            a,
            "/api/session/commands",
            json!({"type": "push", "force_n": f, "duration_s": 0.1}),
        )
        .await;
        assert_eq!(r.status, 200, "{}", r.body);
        step(a, 100).await;
    }
}

/// Poll learn job `id` until it is `done` or `failed` (at most 60 s); its last state.
async fn finished_job(a: std::net::SocketAddr, id: &str) -> Value {
    let t0 = Instant::now();
    loop {
        let j = get(a, &format!("/api/teach/jobs/{id}")).await.body;
        if j["status"] == "done" || j["status"] == "failed" {
            return j;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "learn job stuck: {j}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

fn extent_m(path: &[Value]) -> f64 {
    let p: Vec<[f64; 3]> = path
        .iter()
        .map(|q| {
            let q = q.as_array().unwrap();
            [0, 1, 2].map(|i| q[i].as_f64().unwrap())
        })
        .collect();
    let mut e: f64 = 0.0;
    for i in 0..3 {
        let lo = p.iter().map(|q| q[i]).fold(f64::INFINITY, f64::min);
        let hi = p.iter().map(|q| q[i]).fold(f64::NEG_INFINITY, f64::max);
        e = e.max(hi - lo);
    }
    e
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn teach_record_learn_bind() {
    let dir = std::env::temp_dir().join(format!("rtlplan-teach-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let server = rtlplan_api::start(ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: PathBuf::from(&dir),
        start_paused: true,
        ..ServerConfig::default()
    })
    .await
    .unwrap();
    let a = server.addr;

    let o = get(a, "/api/openapi.json").await.body;
    for p in [
        "/api/teach",
        "/api/teach/mode",
        "/api/teach/tool",
        "/api/teach/demos/start",
        "/api/teach/demos/stop",
        "/api/teach/demos/{id}",
        "/api/teach/learn",
        "/api/teach/jobs/{id}",
        "/api/teach/bind",
    ] {
        assert!(o["paths"][p].is_object(), "OpenAPI lacks {p}");
    }
    let t = get(a, "/api/teach").await.body;
    assert_eq!(
        (t["teach_mode"].as_bool(), t["recording"].as_bool()),
        (Some(false), Some(false))
    );
    assert!(t["demos"].as_array().unwrap().is_empty() && t["job"].is_null());

    // Outside teach mode: nothing to record, nothing to stop.
    assert_error(
        &post(a, "/api/teach/demos/start", json!({})).await,
        409,
        "not_in_teach_mode",
    );
    assert_error(
        &post(a, "/api/teach/demos/stop", json!({})).await,
        409,
        "not_recording",
    );
    assert_error(
        &post(a, "/api/teach/mode", json!({"on": "yes"})).await,
        422,
        "invalid_body",
    );

    assert_error(
        &post(a, "/api/teach/tool", json!({"tilt_deg": [10.0, 0.0]})).await,
        409,
        "not_in_teach_mode",
    );

    let r = post(a, "/api/teach/mode", json!({"on": true})).await;
    assert_eq!((r.status, &r.body["teach_mode"]), (200, &json!(true)));
    // The tool tilt: beyond ±45° refused (located), a malformed body refused, then set and
    // back to tool down (held: the demos below are recorded tool down).
    assert_field(
        &post(a, "/api/teach/tool", json!({"tilt_deg": [50.0, 0.0]})).await,
        422,
        "invalid_tilt",
        "tilt_deg",
    );
    assert_error(
        &post(a, "/api/teach/tool", json!({"tilt_deg": [1.0]})).await,
        422,
        "invalid_body",
    );
    let r = post(a, "/api/teach/tool", json!({"tilt_deg": [10.0, -5.0]})).await;
    assert_eq!((r.status, &r.body["tilt_deg"]), (200, &json!([10.0, -5.0])));
    let r = post(a, "/api/teach/tool", json!({"tilt_deg": [0.0, 0.0]})).await;
    assert_eq!(r.status, 200);
    step(a, 50).await;
    let s = get(a, "/api/session").await.body;
    assert!(s["behaviour"].is_null(), "the planner pauses: {s}");

    // Two demos, each two loops dragged by pushes (4 s at 100 Hz: 400 samples).
    let mut ids = Vec::new();
    for _ in 0..2 {
        let r = post(a, "/api/teach/demos/start", json!({})).await;
        assert_eq!((r.status, &r.body["recording"]), (200, &json!(true)));
        assert_error(
            &post(a, "/api/teach/demos/start", json!({})).await,
            409,
            "already_recording",
        );
        drag(a, 2, 3.0).await;
        tokio::time::sleep(Duration::from_millis(60)).await;
        let t = get(a, "/api/teach").await.body;
        assert_eq!(t["recording"], true, "{t}");
        let live = t["recording_samples"].as_u64().unwrap();
        assert!((390..=401).contains(&live), "live count {live}");
        let d = post(a, "/api/teach/demos/stop", json!({})).await;
        assert_eq!(d.status, 200, "{}", d.body);
        let n = d.body["samples"].as_u64().unwrap();
        assert!((399..=401).contains(&n), "4 s at 100 Hz: {n} samples");
        assert!(
            (d.body["duration_s"].as_f64().unwrap() - 3.99).abs() < 0.02,
            "{}",
            d.body
        );
        let path = d.body["path_m"].as_array().unwrap();
        assert_eq!(path.len(), 200, "decimated to 200 points");
        let e = extent_m(path);
        eprintln!("demo {}: {n} samples, extent {:.3} m", d.body["id"], e);
        assert!(e > 0.02, "the pushes moved the TCP ({e:.4} m)");
        ids.push(d.body["id"].as_str().unwrap().to_string());
    }
    let full = get(a, &format!("/api/teach/demos/{}", ids[0])).await;
    assert_eq!(full.status, 200);
    assert_eq!(full.body["id"], ids[0].as_str());
    let n = full.body["t_s"].as_array().unwrap().len();
    assert_eq!(full.body["pos_m"].as_array().unwrap().len(), n);
    assert_eq!(full.body["vel_mps"].as_array().unwrap().len(), n);
    let t = get(a, "/api/teach").await.body;
    assert_eq!(t["demos"].as_array().unwrap().len(), 2);
    assert_eq!(t["recording"], false);

    // Learning: 0 or 5 demos, unknown or repeated ids, bad names are 400 with the field.
    assert_field(
        &post(
            a,
            "/api/teach/learn",
            json!({"name": "taught", "demos": []}),
        )
        .await,
        400,
        "invalid_demos",
        "demos",
    );
    let five = vec![ids[0].clone(); 33]; // one more than MAX_TEACH_DEMOS
    assert_field(
        &post(
            a,
            "/api/teach/learn",
            json!({"name": "taught", "demos": five}),
        )
        .await,
        400,
        "invalid_demos",
        "demos",
    );
    assert_field(
        &post(
            a,
            "/api/teach/learn",
            json!({"name": "taught", "demos": [ids[0], "d9999"]}),
        )
        .await,
        400,
        "unknown_demo",
        "demos[1]",
    );
    assert_field(
        &post(
            a,
            "/api/teach/learn",
            json!({"name": "taught", "demos": [ids[0], ids[0]]}),
        )
        .await,
        400,
        "invalid_demos",
        "demos[1]",
    );
    assert_field(
        &post(
            a,
            "/api/teach/learn",
            json!({"name": "../x", "demos": [ids[0]]}),
        )
        .await,
        400,
        "invalid_name",
        "name",
    );
    let r = post(
        a,
        "/api/teach/learn",
        json!({"name": "taught", "demos": ids}),
    )
    .await;
    assert_eq!(r.status, 202, "{}", r.body);
    let job_id = r.body["id"].as_str().unwrap().to_string();
    let t0 = Instant::now();
    let job = finished_job(a, &job_id).await;
    assert_eq!(job["status"], "done", "{job}");
    assert_eq!(job["progress"], 1.0);
    let fit = job["fit_error"].as_f64().unwrap();
    eprintln!("learned `taught` in {:?}: fit RMS {fit:.4} m", t0.elapsed());
    assert!(fit.is_finite() && fit < 0.01, "fit error {fit} m");
    assert_error(&get(a, "/api/teach/jobs/j9999").await, 404, "unknown_job");
    let t = get(a, "/api/teach").await.body;
    assert_eq!(t["motions"][0]["name"], "taught", "{t}");
    assert_eq!(t["job"]["id"], job_id.as_str());
    // The learned reference lies on the demonstrated paths (every point within 2 cm of one).
    let demo_pts: Vec<[f64; 3]> = t["demos"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|d| d["path_m"].as_array().unwrap().clone())
        .map(|q| [0, 1, 2].map(|i| q[i].as_f64().unwrap()))
        .collect();
    let refp = t["motions"][0]["path_m"].as_array().unwrap();
    assert_eq!(refp.len(), 200);
    let worst = refp
        .iter()
        .map(|q| [0, 1, 2].map(|i| q[i].as_f64().unwrap()))
        .map(|p| {
            demo_pts
                .iter()
                .map(|d| {
                    ((p[0] - d[0]).powi(2) + (p[1] - d[1]).powi(2) + (p[2] - d[2]).powi(2)).sqrt()
                })
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    eprintln!(
        "learned reference: farthest point {worst:.4} m from the demos ({})",
        t["motions"][0]["kind"]
    );
    assert!(worst < 0.02, "reference strays {worst} m from the demos");
    // An explicit kind overrides the guess; an unknown one is refused.
    assert_error(
        &post(
            a,
            "/api/teach/learn",
            json!({"name": "s", "demos": [ids[0]], "kind": "zigzag"}),
        )
        .await,
        422,
        "invalid_body",
    );
    let r = post(
        a,
        "/api/teach/learn",
        json!({"name": "stroke", "demos": [ids[0]], "kind": "open"}),
    )
    .await;
    assert_eq!(r.status, 202, "{}", r.body);
    let id2 = r.body["id"].as_str().unwrap().to_string();
    let t0 = Instant::now();
    while get(a, &format!("/api/teach/jobs/{id2}")).await.body["status"] != "done" {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "second learn job stuck"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let t = get(a, "/api/teach").await.body;
    let stroke = t["motions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "stroke")
        .unwrap();
    assert_eq!(stroke["kind"], "open", "{stroke}");

    // Binding: unknown motion, uncontrollable or unknown proposition are 400 at the field.
    assert_field(
        &post(
            a,
            "/api/teach/bind",
            json!({"motion": "nope", "proposition": "w_right"}),
        )
        .await,
        400,
        "unknown_motion",
        "motion",
    );
    for p in ["right", "zzz"] {
        assert_field(
            &post(
                a,
                "/api/teach/bind",
                json!({"motion": "taught", "proposition": p}),
            )
            .await,
            400,
            "invalid_proposition",
            "proposition",
        );
    }
    let state = get(a, "/api/session").await.body;
    let before = state["generation"].as_u64().unwrap();
    let t_before = state["sim_time_s"].as_f64().unwrap();
    assert!(t_before > 0.1, "{state}");
    let r = post(
        a,
        "/api/teach/bind",
        json!({"motion": "taught", "proposition": "w_right"}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.body);
    assert!(r.body["generation"].as_u64().unwrap() > before);
    let behaviours = r.body["description"]["behaviours"].as_array().unwrap();
    let w_right = behaviours
        .iter()
        .find(|b| b["name"] == "w_right")
        .expect("w_right in the description");
    assert!(
        w_right.to_string().contains("learned:taught"),
        "the bound behaviour names the learned motion: {w_right}"
    );
    // The bind switched the live session in place (issue 14): the clock carries on (a fresh
    // session would be at t = 0); teach mode is over; it runs the taught motion.
    let state = get(a, "/api/session").await.body;
    assert_eq!(state["sim_time_s"].as_f64().unwrap(), t_before, "{state}");
    let t = get(a, "/api/teach").await.body;
    assert_eq!(t["teach_mode"], false, "{t}");
    let taught = t["motions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "taught")
        .unwrap();
    assert_eq!(taught["bound_to"], "w_right", "{t}");
    assert_error(
        &post(a, "/api/teach/demos/start", json!({})).await,
        409,
        "not_in_teach_mode",
    );
    let r = post(
        a,
        "/api/session/commands",
        json!({"type": "set", "prop": "right", "value": true}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.body);
    step(a, 1000).await;
    tokio::time::sleep(Duration::from_millis(60)).await;
    let s = get(a, "/api/session").await.body;
    assert_eq!(s["behaviour"], "w_right", "{s}");
    assert!(!s["faulted"].as_bool().unwrap());

    // Demos are deleted by id, once.
    let r = http(a, "DELETE", &format!("/api/teach/demos/{}", ids[0]), None).await;
    assert_eq!(r.status, 204);
    assert_error(
        &http(a, "DELETE", &format!("/api/teach/demos/{}", ids[0]), None).await,
        404,
        "unknown_demo",
    );
    assert_error(
        &get(a, &format!("/api/teach/demos/{}", ids[0])).await,
        404,
        "unknown_demo",
    );
    assert_eq!(
        get(a, "/api/teach").await.body["demos"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
    server.stop().await;
    let _ = std::fs::remove_dir_all(dir);
}

/// A learn job runs under the server's `learn_timeout`: with a zero budget the job fails
/// with the budget named in its error and stores no motion (the queue slot is released, so
/// the next job runs).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_learn_job_stops_at_its_budget() {
    let dir = std::env::temp_dir().join(format!("rtlplan-teach-budget-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut config = ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: PathBuf::from(&dir),
        start_paused: true,
        ..ServerConfig::default()
    };
    config.limits.learn_timeout = Duration::ZERO;
    let server = rtlplan_api::start(config).await.unwrap();
    let a = server.addr;
    let r = post(a, "/api/teach/mode", json!({"on": true})).await;
    assert_eq!(r.status, 200, "{}", r.body);
    step(a, 50).await;
    assert_eq!(
        post(a, "/api/teach/demos/start", json!({})).await.status,
        200
    );
    drag(a, 1, 3.0).await;
    let d = post(a, "/api/teach/demos/stop", json!({})).await;
    assert_eq!(d.status, 200, "{}", d.body);
    let id = d.body["id"].as_str().unwrap().to_string();
    for _ in 0..2 {
        let r = post(
            a,
            "/api/teach/learn",
            json!({"name": "loop", "demos": [id]}),
        )
        .await;
        assert_eq!(r.status, 202, "{}", r.body);
        let job = finished_job(a, r.body["id"].as_str().unwrap()).await;
        assert_eq!(job["status"], "failed", "{job}");
        let e = job["error"].as_str().unwrap_or_default();
        assert!(e.contains("learning stopped: time budget of 0 ms"), "{job}");
    }
    let t = get(a, "/api/teach").await.body;
    assert!(t["motions"].as_array().unwrap().is_empty(), "{t}");
    server.stop().await;
    let _ = std::fs::remove_dir_all(&dir);
}
