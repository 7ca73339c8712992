//! The server over real loopback sockets: every REST endpoint and error path, the WebSocket
//! (hello, frame rate, commands changing behaviour), batch runs, and restart safety.
//! Servers start in-process on port 0, each with its own data directory.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use rtlplan_api::{Limits, ServerConfig};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

mod server_support;
use server_support::{Resp, assert_error_shape, http, http_typed, next_op};

fn data_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rtlplan-server-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn config(tag: &str) -> ServerConfig {
    ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: data_dir(tag),
        limits: Limits {
            max_body_bytes: 64 * 1024,
            ..Limits::default()
        },
        ..ServerConfig::default()
    }
}

async fn get(addr: std::net::SocketAddr, path: &str) -> Resp {
    http(addr, "GET", path, None, "").await
}

async fn post(addr: std::net::SocketAddr, path: &str, v: &Value) -> Resp {
    http(addr, "POST", path, Some(v.to_string().as_bytes()), "").await
}

#[track_caller]
fn assert_error(r: &Resp, status: u16, code: &str) {
    let body = serde_json::from_slice(&r.body).unwrap_or_else(|_| Value::String(r.text()));
    assert_error_shape(r.status, &body, status, code);
}

async fn wait_run(addr: std::net::SocketAddr, id: &str, secs: u64) -> Value {
    let t0 = Instant::now();
    loop {
        let r = get(addr, &format!("/api/runs/{id}")).await.json();
        if r["status"] == "done" || r["status"] == "failed" {
            return r;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(secs),
            "run {id} not finished in {secs} s: {r}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rest_endpoints_and_error_paths() {
    let server = rtlplan_api::start(ServerConfig {
        start_paused: true,
        ..config("rest")
    })
    .await
    .unwrap();
    let a = server.addr;

    let h = get(a, "/api/health").await;
    assert_eq!(h.status, 200, "{}", h.text());
    assert_eq!(h.json()["scenario"], "whiteboard");

    let m = get(a, "/api/metrics").await;
    assert_eq!(m.status, 200);
    assert!(m.headers.contains("text/plain"));
    for k in [
        "rtlplan_tick_lateness_seconds{quantile=\"0.99\"}",
        "rtlplan_tick_overruns_total",
        "rtlplan_real_time_factor",
        "rtlplan_runs{status=\"done\"}",
        "rtlplan_rt_priority{policy=",
    ] {
        assert!(m.text().contains(k), "metrics lack {k}:\n{}", m.text());
    }

    let o = get(a, "/api/openapi.json").await.json();
    for p in [
        "/api/health",
        "/api/specs/check",
        "/api/session/commands",
        "/api/runs",
        "/api/runs/{id}/trace",
    ] {
        assert!(o["paths"][p].is_object(), "OpenAPI lacks {p}");
    }

    let u = get(a, "/api/robot/urdf").await;
    assert_eq!(u.status, 200);
    assert!(u.text().contains("<robot") && u.text().contains("panda_joint1"));

    let list = get(a, "/api/scenarios").await.json();
    let names: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    for n in ["whiteboard", "mannequin", "cooking"] {
        assert!(names.contains(&n), "{names:?}");
    }
    let wb = get(a, "/api/scenarios/whiteboard").await.json();
    assert!(wb["source"].as_str().unwrap().contains("formula"));
    assert_error(
        &get(a, "/api/scenarios/nope").await,
        404,
        "unknown_scenario",
    );
    assert_error(
        &get(a, "/api/scenarios/..%2F..%2Fetc%2Fpasswd").await,
        404,
        "unknown_scenario",
    );

    // Spec check: a good spec, a syntax error with its span, a non-RTL spec, limits.
    let ok = post(
        a,
        "/api/specs/check",
        &json!({"formula": "G(left -> w_left) & G(right -> w_right)",
        "uncontrollable": ["left", "right"], "controllable": ["w_left", "w_right"]}),
    )
    .await;
    assert_eq!(ok.status, 200, "{}", ok.text());
    let ok = ok.json();
    assert_eq!(
        (ok["ok"].as_bool(), ok["rtl"].as_bool()),
        (Some(true), Some(true)),
        "{ok}"
    );
    assert!(!ok["automaton"]["states"].as_array().unwrap().is_empty());
    assert!(ok["assumption1"]["assumption1"].is_boolean());
    let bad = post(
        a,
        "/api/specs/check",
        &json!({"formula": "G(left -> ", "uncontrollable": ["left"], "controllable": []}),
    )
    .await
    .json();
    assert_eq!(bad["ok"], false);
    assert_eq!(bad["diagnostics"][0]["code"], "syntax");
    assert_eq!(bad["diagnostics"][0]["span"]["start"], 10, "{bad}");
    let not_rtl = post(a, "/api/specs/check", &json!({"formula": "G(w_left -> left)", "uncontrollable": ["left"], "controllable": ["w_left"]})).await.json();
    assert_eq!(
        (not_rtl["ok"].as_bool(), not_rtl["rtl"].as_bool()),
        (Some(false), Some(false)),
        "{not_rtl}"
    );
    assert!(not_rtl["diagnostics"][0]["span"].is_object(), "{not_rtl}");
    let long = "a & ".repeat(2000) + "a";
    assert_error(
        &post(
            a,
            "/api/specs/check",
            &json!({"formula": long, "uncontrollable": ["a"]}),
        )
        .await,
        422,
        "formula_too_long",
    );
    let many: Vec<String> = (0..40).map(|i| format!("p{i}")).collect();
    assert_error(
        &post(
            a,
            "/api/specs/check",
            &json!({"formula": "G p0", "uncontrollable": many}),
        )
        .await,
        422,
        "too_many_propositions",
    );
    assert_error(
        &post(a, "/api/specs/check", &json!({})).await,
        422,
        "invalid_body",
    );

    // Malformed bodies, unknown fields, oversized bodies, unknown endpoints.
    assert_error(
        &http(a, "POST", "/api/specs/check", Some(b"{not json"), "").await,
        400,
        "malformed_json",
    );
    assert_error(
        &post(a, "/api/session/commands", &json!({"type": "fly"})).await,
        422,
        "invalid_body",
    );
    let huge = vec![b' '; 100 * 1024];
    assert_error(
        &http(a, "POST", "/api/runs", Some(&huge), "").await,
        413,
        "body_too_large",
    );
    assert_error(&get(a, "/api/nothing").await, 404, "no_such_endpoint");

    // Session: state, commands, their errors.
    let s = get(a, "/api/session").await.json();
    assert_eq!(s["paused"], true);
    assert_eq!(s["description"]["scenario"], "whiteboard");
    assert_error(
        &post(
            a,
            "/api/session/commands",
            &json!({"type": "set", "prop": "nope", "value": true}),
        )
        .await,
        422,
        "unknown_proposition",
    );
    assert_error(
        &post(
            a,
            "/api/session/commands",
            &json!({"type": "speed", "factor": 1000.0}),
        )
        .await,
        422,
        "invalid_command",
    );
    assert_error(
        &post(
            a,
            "/api/session/commands",
            &json!({"type": "push", "force_n": [1e6, 0, 0], "duration_s": 0.1}),
        )
        .await,
        422,
        "invalid_command",
    );
    assert_error(
        &post(
            a,
            "/api/session/commands",
            &json!({"type": "step", "ticks": 0}),
        )
        .await,
        422,
        "invalid_command",
    );
    // A stain the robot cannot reach (the board's far corner) is refused with the reason,
    // before it reaches the session; a reachable one is placed.
    let far = post(
        a,
        "/api/session/commands",
        &json!({"type": "place_stain", "center_m": [0.68, -0.46], "size_m": [0.1, 0.1]}),
    )
    .await;
    assert_error(&far, 422, "invalid_command");
    assert_eq!(
        far.json()["details"][0]["path"],
        "command.center_m",
        "{}",
        far.text()
    );
    let near = post(
        a,
        "/api/session/commands",
        &json!({"type": "place_stain", "center_m": [0.45, -0.25], "size_m": [0.1, 0.12]}),
    )
    .await;
    assert_eq!(near.status, 200, "{}", near.text());
    let r = post(a, "/api/session/commands", &json!({"type": "clear_stain"})).await;
    assert_eq!(r.status, 200, "{}", r.text());
    // `left` makes the planner switch to left wiping within 0.5 s of sim time.
    let r = post(
        a,
        "/api/session/commands",
        &json!({"type": "set", "prop": "left", "value": true}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    let r = post(
        a,
        "/api/session/commands",
        &json!({"type": "step", "ticks": 500}),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    tokio::time::sleep(Duration::from_millis(100)).await;
    let s = get(a, "/api/session").await.json();
    assert_eq!(s["behaviour"], "w_left", "{s}");
    assert!(
        (s["sim_time_s"].as_f64().unwrap() - 0.5).abs() < 0.01,
        "{s}"
    );
    let r = post(a, "/api/session/commands", &json!({"type": "resume"})).await;
    assert_eq!(r.status, 200);
    assert_error(
        &post(a, "/api/session/commands", &json!({"type": "step"})).await,
        409,
        "not_applicable",
    );

    // Loading: a bad edited spec changes nothing; a good scenario swaps.
    let before = get(a, "/api/session").await.json()["generation"].clone();
    let bad = post(
        a,
        "/api/session/load",
        &json!({"formula": "G(left -> w_left"}),
    )
    .await;
    assert_error(&bad, 422, "invalid_spec");
    assert!(
        bad.json()["details"][0]["span"].is_object(),
        "{}",
        bad.text()
    );
    assert_eq!(get(a, "/api/session").await.json()["generation"], before);
    assert_error(
        &post(a, "/api/session/load", &json!({"scenario": "nope"})).await,
        404,
        "unknown_scenario",
    );
    assert_error(
        &post(
            a,
            "/api/session/load",
            &json!({"scenario_toml": "name = 3"}),
        )
        .await,
        422,
        "invalid_scenario",
    );
    let loaded = post(a, "/api/session/load", &json!({"scenario": "cooking"})).await;
    assert_eq!(loaded.status, 200, "{}", loaded.text());
    tokio::time::sleep(Duration::from_millis(150)).await;
    let s = get(a, "/api/session").await.json();
    assert_eq!(s["scenario"], "cooking", "{s}");
    assert!(s["generation"].as_u64().unwrap() > before.as_u64().unwrap());

    // Batch-run validation errors.
    assert_error(
        &post(a, "/api/runs", &json!({"scenario": "nope"})).await,
        404,
        "unknown_scenario",
    );
    assert_error(
        &post(
            a,
            "/api/runs",
            &json!({"scenario": "whiteboard", "duration_s": 1e9}),
        )
        .await,
        422,
        "invalid_duration",
    );
    let e = post(a, "/api/runs", &json!({"scenario": "whiteboard", "events": [{"at_s": 1.0, "kind": "set", "prop": "nope"}]})).await;
    assert_error(&e, 422, "invalid_event");
    assert!(
        e.json()["details"][0]["path"]
            .as_str()
            .unwrap()
            .starts_with("events[0]"),
        "{}",
        e.text()
    );
    assert_error(
        &post(
            a,
            "/api/runs",
            &json!({"scenario": "whiteboard", "bogus": 1}),
        )
        .await,
        422,
        "invalid_body",
    );
    assert_error(&get(a, "/api/runs/r999999").await, 404, "unknown_run");
    assert_error(
        &get(a, "/api/runs/r999999/trace?format=xml").await,
        400,
        "invalid_query",
    );
    assert_error(
        &http(a, "DELETE", "/api/runs/r999999", None, "").await,
        404,
        "unknown_run",
    );
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hoa_upload_and_scenario_detail() {
    let server = rtlplan_api::start(ServerConfig {
        start_paused: true,
        limits: Limits {
            max_hoa_states: 100,
            ..Limits::default()
        },
        ..config("hoa")
    })
    .await
    .unwrap();
    let a = server.addr;
    let hoa = |body: &[u8], ctype: &str| {
        let body = body.to_vec();
        let ctype = ctype.to_string();
        async move { http_typed(a, "POST", "/api/automata/hoa", Some(&body), &ctype, "").await }
    };

    assert!(o_has_path(
        &get(a, "/api/openapi.json").await.json(),
        "/api/automata/hoa"
    ));
    // The authors' 64-state mannequin automaton (skipped without the reference data): what
    // the API returns is exactly the automaton crate's own reading of the file
    // (differential), with the known counts.
    if let Some(text) = rtlplan_testdata::read_to_string("automata/mannequin.hoa") {
        let r = hoa(text.as_bytes(), "text/plain; charset=utf-8").await;
        assert_eq!(r.status, 200, "{}", r.text());
        let got = r.json();
        let want = serde_json::to_value(rtlplan_automaton::to_json(
            &rtlplan_automaton::parse_hoa(&text).unwrap(),
        ))
        .unwrap();
        assert_eq!(got, want);
        let states = got["states"].as_array().unwrap();
        assert_eq!(states.len(), 64);
        assert_eq!(
            states.iter().filter(|s| s["accepting"] == true).count(),
            15,
            "accepting states"
        );

        // A bad label: 422 with line, column and a byte span onto the offending character.
        let bad = text.replacen("[", "[& ", 1);
        let r = hoa(bad.as_bytes(), "text/plain").await;
        assert_error(&r, 422, "invalid_hoa");
        let d = &r.json()["details"][0];
        assert_eq!(d["path"], "body");
        let (line, col) = (d["line"].as_u64().unwrap(), d["column"].as_u64().unwrap());
        let start = d["span"]["start"].as_u64().unwrap() as usize;
        let nth_line = bad.lines().nth(line as usize - 1).unwrap();
        assert_eq!(
            &bad[start..start + 1],
            &nth_line[col as usize - 1..col as usize],
            "span and line/column agree: {d}"
        );
        assert_eq!(&bad[start..start + 1], "&", "{d}");
        // Too many states for this server (limit 100), refused before parsing; wrong type.
        let big = text.replacen("States: 64", "States: 5000000", 1);
        assert_error(
            &hoa(big.as_bytes(), "text/plain").await,
            422,
            "too_many_states",
        );
        assert_error(
            &hoa(text.as_bytes(), "application/json").await,
            415,
            "unsupported_media_type",
        );
    }
    // Not UTF-8; empty.
    assert_error(
        &hoa(&[0xff, 0xfe, 0x00], "text/plain").await,
        400,
        "invalid_body",
    );
    assert_error(&hoa(b"", "text/plain").await, 422, "invalid_hoa");
    // Issue 14: over a partition (here the query's) an upload goes through the planner stage
    // of the one pipeline: the analysis and realizability the runtime's check gives.
    const ONE: &str = "HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"a\"\nacc-name: Buchi\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0 {0}\n[0] 0\n--END--\n";
    let over = |q: &str| {
        let path = format!("/api/automata/hoa?{q}");
        async move { http_typed(a, "POST", &path, Some(ONE.as_bytes()), "text/plain", "").await }
    };
    let r = over("uncontrollable=&controllable=a").await;
    assert_eq!(r.status, 200, "{}", r.text());
    let j = r.json();
    let sig = rtlplan_logic::rtl::Signature {
        uncontrollable: vec![],
        controllable: vec!["a".into()],
    };
    let want = rtlplan_runtime::compile::check_automaton(
        rtlplan_runtime::compile::Where::text("body", ONE),
        Some(&sig),
        &rtlplan_runtime::compile::CompileOptions::default(),
    )
    .unwrap();
    let want = want.planner.unwrap().unwrap();
    assert_eq!(
        j["realizability"]["verdict"],
        json!(want.guarantees.verdict),
        "{j}"
    );
    assert_eq!(
        j["assumption1"],
        serde_json::to_value(&want.analysis).unwrap(),
        "{j}"
    );
    assert_eq!(j["states"].as_array().unwrap().len(), 1, "{j}");
    // Without a partition (`a` is none of the live whiteboard's propositions): the automaton
    // alone; an undeclared proposition is the planner's finding, the automaton still drawn.
    let j = hoa(ONE.as_bytes(), "text/plain").await.json();
    assert!(
        j.get("realizability").is_none() && j["states"].is_array(),
        "{j}"
    );
    let r = over("uncontrollable=b&controllable=").await;
    assert_eq!(r.status, 200, "{}", r.text());
    let j = r.json();
    assert_eq!(j["diagnostics"][0]["code"], "planner", "{j}");
    assert!(
        j["states"].is_array() && j.get("realizability").is_none(),
        "{j}"
    );
    assert_error(&over("colour=red").await, 400, "invalid_query");

    // Scenario detail carries the compiled description, the same one `hello` sends for
    // the live session (here: whiteboard is live).
    let wb = get(a, "/api/scenarios/whiteboard").await.json();
    let live = get(a, "/api/session").await.json()["description"].clone();
    assert_eq!(wb["compiled"], live, "detail = live description");
    let mq = get(a, "/api/scenarios/mannequin").await.json();
    assert_eq!(mq["compiled"]["scenario"], "mannequin");
    assert!(
        !mq["compiled"]["automaton"]["states"]
            .as_array()
            .unwrap()
            .is_empty()
    );
    assert!(mq["compiled"]["scene"].is_object(), "{}", mq["compiled"]);

    // An inline scenario may name only the embedded motions, never a file on the server:
    // 422 with the field path, for spec checks, runs and loads alike.
    let src = wb["source"].as_str().unwrap();
    let sneaky = src.replacen("motions/wipe_left.json", "/etc/passwd", 1);
    for (path, body) in [
        ("/api/specs/check", json!({"scenario_toml": sneaky})),
        (
            "/api/runs",
            json!({"scenario_toml": sneaky, "duration_s": 1.0}),
        ),
        ("/api/session/load", json!({"scenario_toml": sneaky})),
    ] {
        let r = post(a, path, &body).await;
        assert_error(&r, 422, "invalid_scenario");
        let d = &r.json()["details"][0];
        let p = d["path"].as_str().unwrap();
        assert!(
            p.starts_with("scenario_toml.controllable[") && p.ends_with("].motion"),
            "{path}: {d}"
        );
    }
    // Issue 14: a scenario_toml check locates its findings in the TOML (file line, column
    // and byte span of the offending text), not in the formula on its own.
    let bad = src.replacen(
        "!(w_left & w_right)",
        "!(w_left & w_right) & G(w_left -> left)",
        1,
    );
    assert_ne!(bad, src);
    let r = post(a, "/api/specs/check", &json!({"scenario_toml": bad})).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let d = r.json()["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["severity"] == "error")
        .cloned()
        .expect("an error");
    assert_eq!(d["code"], "not-a-reaction", "{d}");
    assert_eq!(d["path"], "scenario_toml.formula", "{d}");
    let (start, end) = (
        d["span"]["start"].as_u64().unwrap() as usize,
        d["span"]["end"].as_u64().unwrap() as usize,
    );
    assert_eq!(&bad[start..end], "G(w_left -> left)", "{d}");
    let (line, col) = (
        d["line"].as_u64().unwrap() as usize,
        d["column"].as_u64().unwrap() as usize,
    );
    let text_line = bad.lines().nth(line - 1).unwrap();
    assert!(
        text_line.starts_with("G(!(w_left & w_right) & G(w_left -> left)"),
        "{d}"
    );
    assert!(text_line[col - 1..].starts_with("G(w_left -> left)"), "{d}");
    // A safety set the motion planner cannot take is a located finding too: a second
    // plane, at its `[[safety]]` in the file; the live session is unchanged.
    let before = get(a, "/api/session").await.json()["generation"].clone();
    let two_planes = format!(
        "{src}\n[[safety]]\nname = \"shelf\"\nkind = \"plane\"\npoint_m = [0.0, 0.0, 0.5]\nnormal = [0.0, 0.0, -1.0]\ndepth_m = 0.01\n"
    );
    let r = post(
        a,
        "/api/session/load",
        &json!({"scenario_toml": two_planes}),
    )
    .await;
    assert_error(&r, 422, "invalid_spec");
    let d = &r.json()["details"][0];
    assert_eq!(d["path"], "scenario_toml.safety[2]", "{d}");
    assert!(
        d["message"]
            .as_str()
            .unwrap()
            .starts_with("[safety] at most one plane"),
        "{d}"
    );
    let line = d["line"].as_u64().unwrap() as usize;
    assert!(line > src.lines().count(), "at the added set: {d}");
    assert_eq!(get(a, "/api/session").await.json()["generation"], before);
    // The spec check of that text says so too (the formula alone is fine), at the same place.
    let r = post(a, "/api/specs/check", &json!({"scenario_toml": two_planes})).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let report = r.json();
    assert_eq!(report["ok"], false, "{report}");
    let d = report["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "safety")
        .cloned()
        .expect("a safety finding");
    assert_eq!(
        (d["severity"].as_str(), d["path"].as_str()),
        (Some("error"), Some("scenario_toml.safety[2]")),
        "{d}"
    );
    assert!(
        d["message"].as_str().unwrap().contains("at most one plane"),
        "{d}"
    );
    assert_eq!(d["line"].as_u64().unwrap() as usize, line, "{d}");
    // The same text with the shipped motion runs.
    let ok = post(a, "/api/specs/check", &json!({"scenario_toml": src})).await;
    assert_eq!(ok.status, 200, "{}", ok.text());
    assert_eq!(ok.json()["ok"], true);
    // A run of inline text keeps its compiled Description (replays have no shipped one to
    // fetch); shipped-scenario runs and the run list do not carry it.
    let r = post(
        a,
        "/api/runs",
        &json!({"scenario_toml": src, "duration_s": 1.0}),
    )
    .await;
    assert_eq!(r.status, 202, "{}", r.text());
    let id = r.json()["id"].as_str().unwrap().to_string();
    let done = wait_run(a, &id, 60).await;
    assert_eq!(done["status"], "done", "{done}");
    assert_eq!(done["compiled"]["scenario"], "whiteboard");
    assert_eq!(done["compiled"]["cbf_names"], wb["compiled"]["cbf_names"]);
    let listed = get(a, "/api/runs").await.json();
    assert!(
        listed[0].get("compiled").is_none(),
        "the list omits descriptions"
    );
    server.stop().await;
}

fn o_has_path(openapi: &Value, p: &str) -> bool {
    openapi["paths"][p].is_object()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn token_guards_every_api_request_and_socket() {
    let server = rtlplan_api::start(ServerConfig {
        token: Some("s3cret".into()),
        ..config("token")
    })
    .await
    .unwrap();
    let a = server.addr;
    let bearer = "Authorization: Bearer s3cret\r\n";
    // Reads need the token too, as a header or (for links and sockets) a query parameter.
    assert_error(&get(a, "/api/session").await, 401, "unauthorized");
    assert_error(&get(a, "/api/runs").await, 401, "unauthorized");
    assert_error(
        &get(a, "/api/session?token=wrong").await,
        401,
        "unauthorized",
    );
    assert_eq!(
        http(a, "GET", "/api/session", None, bearer).await.status,
        200
    );
    assert_eq!(get(a, "/api/session?token=s3cret").await.status, 200);
    // Public: the dashboard page (it must load to read the token from its URL) and the probe.
    assert_eq!(get(a, "/").await.status, 200);
    assert_ne!(get(a, "/api/health").await.status, 401);
    let cmd = json!({"type": "pause"}).to_string();
    assert_error(
        &http(a, "POST", "/api/session/commands", Some(cmd.as_bytes()), "").await,
        401,
        "unauthorized",
    );
    assert_error(
        &http(
            a,
            "POST",
            "/api/session/commands",
            Some(cmd.as_bytes()),
            "Authorization: Bearer wrong\r\n",
        )
        .await,
        401,
        "unauthorized",
    );
    let ok = http(
        a,
        "POST",
        "/api/session/commands",
        Some(cmd.as_bytes()),
        bearer,
    )
    .await;
    assert_eq!(ok.status, 200, "{}", ok.text());
    // The WebSocket upgrade needs it: refused without, and then commands need nothing more.
    match tokio_tungstenite::connect_async(format!("ws://{a}/ws")).await {
        Err(tokio_tungstenite::tungstenite::Error::Http(resp)) => assert_eq!(resp.status(), 401),
        other => panic!("expected a 401 refusal, got {:?}", other.map(|_| ())),
    }
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{a}/ws?token=s3cret"))
        .await
        .unwrap();
    let _hello = ws.next().await;
    ws.send(Message::text(
        json!({"op": "command", "id": 6, "command": {"type": "resume"}}).to_string(),
    ))
    .await
    .unwrap();
    let reply = next_op(&mut ws, "ack", Duration::from_secs(5)).await;
    assert_eq!(reply["id"], 6);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn websocket_hello_rate_and_commands() {
    let server = rtlplan_api::start(config("ws")).await.unwrap();
    let a = server.addr;
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{a}/ws?rate_hz=20"))
        .await
        .unwrap();
    let hello = next_op(&mut ws, "hello", Duration::from_secs(5)).await;
    assert_eq!(hello["protocol"], 1);
    assert_eq!(hello["description"]["scenario"], "whiteboard");
    assert!(hello["description"]["automaton"]["states"].is_array());

    // Frames at the chosen rate: count over 2 s of wall time.
    let t0 = Instant::now();
    let mut n = 0;
    let mut last_seq = 0;
    while t0.elapsed() < Duration::from_secs(2) {
        let f = next_op(&mut ws, "frame", Duration::from_secs(2)).await;
        let seq = f["seq"].as_u64().unwrap();
        assert!(seq > last_seq, "seq increases");
        last_seq = seq;
        n += 1;
    }
    let rate = n as f64 / t0.elapsed().as_secs_f64();
    assert!(
        (12.0..=22.0).contains(&rate),
        "asked 20 Hz, got {rate:.1} Hz ({n} frames)"
    );

    // Per-set CBF values under the description's names; QP time max since the last frame.
    let names = hello["description"]["cbf_names"]
        .as_array()
        .unwrap()
        .clone();
    assert!(!names.is_empty(), "whiteboard has safety sets");
    assert!(hello["description"]["events"].as_array().unwrap().len() >= 3);
    for _ in 0..10 {
        let f = next_op(&mut ws, "frame", Duration::from_secs(2)).await;
        let cbf = f["cbf"].as_array().unwrap();
        assert_eq!(cbf.len(), names.len(), "{f}");
        let sets = f["cbf_sets"].as_object().unwrap();
        for (k, v) in names.iter().zip(cbf) {
            assert_eq!(&sets[k.as_str().unwrap()], v, "{f}");
        }
        let min = cbf
            .iter()
            .map(|v| v.as_f64().unwrap())
            .fold(f64::INFINITY, f64::min);
        assert!(
            (min - f["cbf_min"].as_f64().unwrap()).abs() < 1e-9,
            "cbf_min is the least set: {f}"
        );
        assert!(
            f["qp_time_max_us"].as_f64().unwrap() >= f["qp_time_us"].as_f64().unwrap(),
            "{f}"
        );
        assert!(f["reach_active"].is_boolean(), "{f}");
    }

    ws.send(Message::text(
        json!({"op": "subscribe", "rate_hz": 60}).to_string(),
    ))
    .await
    .unwrap();
    // Set `left`, then `right`: each switch to the matching wiping within 0.5 s of sim time.
    for (prop, want) in [("left", "w_left"), ("right", "w_right")] {
        ws.send(Message::text(json!({"op": "command", "id": 1, "command": {"type": "set", "prop": prop, "value": true}}).to_string()))
            .await
            .unwrap();
        let ack = next_op(&mut ws, "ack", Duration::from_secs(5)).await;
        let t_cmd = ack["sim_time_s"].as_f64().unwrap();
        let t0 = Instant::now();
        loop {
            let f = next_op(&mut ws, "frame", Duration::from_secs(5)).await;
            if f["behaviour_name"] == want {
                let dt = f["sim_time_s"].as_f64().unwrap() - t_cmd;
                assert!(dt <= 0.5, "{want} after {dt:.3} s of sim time");
                break;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "no switch to {want}: {f}"
            );
        }
        // The spec's response `F w_left` is discharged once the motion is tracked (σ_c has
        // it); only then is a new side a new obligation the planner may switch to at once.
        loop {
            let f = next_op(&mut ws, "frame", Duration::from_secs(5)).await;
            if f["sigma_c_names"]
                .as_array()
                .unwrap()
                .iter()
                .any(|n| n == want)
            {
                break;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "{want} never tracked: {f}"
            );
        }
    }
    // A bad command gets an error on the same socket, and the socket lives on.
    ws.send(Message::text(
        r#"{"op":"command","id":9,"command":{"type":"set","prop":"zzz","value":true}}"#,
    ))
    .await
    .unwrap();
    let e = next_op(&mut ws, "error", Duration::from_secs(5)).await;
    assert_eq!(
        (e["id"].as_u64(), e["code"].as_str()),
        (Some(9), Some("unknown_proposition"))
    );
    ws.send(Message::text("not json")).await.unwrap();
    assert_eq!(
        next_op(&mut ws, "error", Duration::from_secs(5)).await["code"],
        "invalid_message"
    );
    next_op(&mut ws, "frame", Duration::from_secs(5)).await;

    // A new scenario: every client gets the new description.
    let r = post(a, "/api/session/load", &json!({"scenario": "mannequin"})).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let d = next_op(&mut ws, "description", Duration::from_secs(10)).await;
    assert_eq!(d["description"]["scenario"], "mannequin");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn batch_runs_and_restart_safety() {
    let cfg = ServerConfig {
        start_paused: true,
        ..config("runs")
    };
    let dir = cfg.data_dir.clone();
    let server = rtlplan_api::start(cfg.clone()).await.unwrap();
    let a = server.addr;
    let mut ids = Vec::new();
    for (seed, prop) in [(1u64, "left"), (2, "right")] {
        let r = post(
            a,
            "/api/runs",
            &json!({"scenario": "whiteboard", "duration_s": 3.0, "seed": seed,
            "events": [{"at_s": 1.0, "kind": "set", "prop": prop}]}),
        )
        .await;
        assert_eq!(r.status, 202, "{}", r.text());
        ids.push(r.json()["id"].as_str().unwrap().to_string());
    }
    let listed = get(a, "/api/runs").await.json();
    assert_eq!(listed.as_array().unwrap().len(), 2);
    for id in &ids {
        let r = wait_run(a, id, 120).await;
        assert_eq!(r["status"], "done", "{r}");
        let s = &r["summary"];
        assert_eq!(s["verdict"], "satisfied", "{s}");
        // The run settles past its duration (at most 30 s) before it is verified.
        let sim = s["sim_seconds"].as_f64().unwrap();
        assert!((3.0..=33.0).contains(&sim), "{s}");
        assert!(s["real_time_factor"].as_f64().unwrap() > 0.0);
        let csv = get(a, &format!("/api/runs/{id}/trace?format=csv")).await;
        assert_eq!(csv.status, 200);
        assert!(csv.headers.contains("text/csv"));
        let lines: Vec<&str> = std::str::from_utf8(&csv.body).unwrap().lines().collect();
        assert!(lines[0].starts_with("t_s,q1"), "{}", lines[0]);
        assert!(lines.len() > 100, "{} trace rows", lines.len());
        let js = get(a, &format!("/api/runs/{id}/trace?format=json"))
            .await
            .json();
        assert_eq!(
            js.as_array().unwrap().len(),
            lines.len() - 1,
            "CSV and JSON traces have the same rows"
        );
        // The MCAP recording (read back and checked in depth by scripts/mcap-check.sh).
        let mcap = get(a, &format!("/api/runs/{id}/trace?format=mcap")).await;
        assert_eq!(mcap.status, 200);
        assert!(
            mcap.headers.contains("application/octet-stream"),
            "{}",
            mcap.headers
        );
        assert!(
            mcap.headers.contains(&format!("filename=\"{id}.mcap\"")),
            "{}",
            mcap.headers
        );
        assert!(
            mcap.body.starts_with(b"\x89MCAP0\r\n"),
            "MCAP magic at the start"
        );
        assert!(
            mcap.body.ends_with(b"\x89MCAP0\r\n"),
            "MCAP magic at the end"
        );
        let body = String::from_utf8_lossy(&mcap.body);
        for topic in [
            "/tf",
            "/joint_states",
            "/scene",
            "/log",
            "foxglove.SceneUpdate",
        ] {
            assert!(body.contains(topic), "{topic} in the MCAP file");
        }
    }

    // Restart mid-run: a long run is running when the server stops.
    let long = post(
        a,
        "/api/runs",
        &json!({"scenario": "whiteboard", "duration_s": 600.0}),
    )
    .await
    .json()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let t0 = Instant::now();
    while get(a, &format!("/api/runs/{long}")).await.json()["status"] != "running" {
        assert!(t0.elapsed() < Duration::from_secs(20));
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let done_before = get(a, &format!("/api/runs/{}", ids[0])).await.json();
    server.stop().await;

    let server = rtlplan_api::start(cfg).await.unwrap();
    let a = server.addr;
    let after = get(a, &format!("/api/runs/{}", ids[0])).await.json();
    assert_eq!(
        after, done_before,
        "a finished run survives a restart unchanged"
    );
    let trace = get(a, &format!("/api/runs/{}/trace", ids[0])).await;
    assert_eq!(trace.status, 200);
    let l = get(a, &format!("/api/runs/{long}")).await.json();
    assert_eq!(
        (l["status"].as_str(), l["error"]["code"].as_str()),
        (Some("failed"), Some("interrupted")),
        "{l}"
    );
    assert_error(
        &get(a, &format!("/api/runs/{long}/trace")).await,
        409,
        "not_finished",
    );
    // New ids continue after the recovered ones; delete works.
    let n = post(
        a,
        "/api/runs",
        &json!({"scenario": "cooking", "duration_s": 1.0}),
    )
    .await
    .json();
    assert!(n["id"].as_str().unwrap() > long.as_str(), "{n}");
    assert_eq!(
        http(a, "DELETE", &format!("/api/runs/{}", ids[1]), None, "")
            .await
            .status,
        204
    );
    assert_error(
        &get(a, &format!("/api/runs/{}", ids[1])).await,
        404,
        "unknown_run",
    );
    server.stop().await;
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn queue_bound_answers_429() {
    let mut cfg = config("queue");
    cfg.start_paused = true;
    cfg.limits.workers = 1;
    cfg.limits.max_queued = 2;
    let server = rtlplan_api::start(cfg).await.unwrap();
    let a = server.addr;
    let body = json!({"scenario": "whiteboard", "duration_s": 600.0});
    let mut statuses = Vec::new();
    for _ in 0..5 {
        statuses.push(post(a, "/api/runs", &body).await.status);
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert_eq!(&statuses[..3], &[202, 202, 202], "{statuses:?}");
    assert!(statuses[3..].iter().all(|&s| s == 429), "{statuses:?}");
    // Deleting cancels: the queue drains.
    for r in get(a, "/api/runs").await.json().as_array().unwrap() {
        let id = r["id"].as_str().unwrap();
        assert_eq!(
            http(a, "DELETE", &format!("/api/runs/{id}"), None, "")
                .await
                .status,
            204
        );
    }
    server.stop().await;
}

/// `w` owed infinitely often, forbidden on the tick after `h` changes: unrealizable, and the
/// environment wins by switching `h` every planner tick (issue 12).
const SWITCHING: &str = include_str!("../specs/examples/switching.toml");

/// Issue 12: the spec check of an unrealizable scenario carries its counter-strategy as a
/// timeline, and `POST /api/session/counter-strategy` restarts the live session playing it
/// (the σ_u the session reads switches as the counter-strategy does); a realizable live
/// scenario has none (409), a bad horizon is refused (422).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn counter_strategy_in_the_spec_check_and_the_live_session() {
    let server = rtlplan_api::start(ServerConfig {
        start_paused: true,
        ..config("counter")
    })
    .await
    .unwrap();
    let a = server.addr;
    let r = post(
        a,
        "/api/specs/check",
        &json!({ "scenario_toml": SWITCHING }),
    )
    .await;
    assert_eq!(r.status, 200, "{}", r.text());
    let r = r.json();
    assert_eq!(r["realizability"]["verdict"], "unrealizable", "{r}");
    let ct = &r["counter_timeline"];
    assert_eq!(ct["open_loop"], true, "{ct}");
    assert_eq!(ct["playable"], true, "{ct}");
    assert!(
        ct["toml"].as_str().unwrap().contains("kind = \"clear\""),
        "{ct}"
    );
    // A formula check has no scenario to play it in.
    let f = post(
        a,
        "/api/specs/check",
        &json!({"formula": "G F w & G(((h & X !h) | (!h & X h)) -> X !w)", "uncontrollable": ["h"], "controllable": ["w"]}),
    )
    .await
    .json();
    assert_eq!(f["realizability"]["verdict"], "unrealizable", "{f}");
    assert!(f["counter_timeline"].is_null(), "{f}");

    // The shipped whiteboard (live at start) is realizable.
    assert_error(
        &post(a, "/api/session/counter-strategy", &json!({})).await,
        409,
        "no_counter_strategy",
    );
    let l = post(
        a,
        "/api/session/load",
        &json!({ "scenario_toml": SWITCHING }),
    )
    .await;
    assert_eq!(l.status, 200, "{}", l.text());
    assert_error(
        &post(
            a,
            "/api/session/counter-strategy",
            &json!({"horizon_s": -1.0}),
        )
        .await,
        422,
        "invalid_horizon",
    );
    let p = post(
        a,
        "/api/session/counter-strategy",
        &json!({"horizon_s": 5.0}),
    )
    .await;
    assert_eq!(p.status, 200, "{}", p.text());
    let p = p.json();
    assert!(
        p["generation"].as_u64() > l.json()["generation"].as_u64(),
        "{p}"
    );
    assert!(p["events"].as_u64().unwrap() > 100, "{p}");
    assert_eq!(p["open_loop"], true, "{p}");
    // Paused at t = 0 of the restarted session: step one planner period (2 ms) at a time and
    // watch `h` switch.
    let mut seen = Vec::new();
    for k in 1..=6 {
        let s = post(
            a,
            "/api/session/commands",
            &json!({"type": "step", "ticks": 2}),
        )
        .await;
        assert_eq!(s.status, 200, "{}", s.text());
        // The published frame follows the ack: wait for this step's.
        let t0 = Instant::now();
        let v = loop {
            let v = get(a, "/api/session").await.json();
            let at = v["sim_time_s"].as_f64().unwrap_or(-1.0);
            if v["generation"] == p["generation"] && (at - 0.002 * k as f64).abs() < 1e-9 {
                break v;
            }
            assert!(t0.elapsed() < Duration::from_secs(10), "step {k}: {v}");
            tokio::time::sleep(Duration::from_millis(5)).await;
        };
        seen.push(v["sigma_u"].as_array().unwrap().iter().any(|x| x == "h"));
    }
    assert!(
        seen.windows(2).all(|w| w[0] != w[1]),
        "h per planner tick: {seen:?}"
    );
    server.stop().await;
}

/// Issue 12: exclusive groups for a bare formula (`exclusive` in `POST /api/specs/check`) and
/// for an uploaded automaton (`?exclusive=` on `POST /api/automata/hoa`): the game and the
/// analysis range over the σ_u they allow, bad groups are 422 `invalid_exclusive` at their
/// field. `G(a -> s) & G(b -> t)` needs two behaviours at once when `a` and `b` come
/// together: unrealizable, realizable when at most one of them is set.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn exclusive_groups_in_the_spec_check_and_the_hoa_upload() {
    let server = rtlplan_api::start(ServerConfig {
        start_paused: true,
        ..config("exclusive")
    })
    .await
    .unwrap();
    let a = server.addr;
    let f = "G(a -> s) & G(b -> t)";
    let req = |groups: Value| json!({"formula": f, "uncontrollable": ["a", "b"], "controllable": ["s", "t"], "exclusive": groups});
    let free = post(a, "/api/specs/check", &req(json!([]))).await;
    assert_eq!(free.status, 200, "{}", free.text());
    let free = free.json();
    assert_eq!(free["realizability"]["verdict"], "unrealizable", "{free}");
    assert_eq!(free["assumption1"]["legal_env_only"], false);
    let one = post(a, "/api/specs/check", &req(json!([["a", "b"]])))
        .await
        .json();
    assert_eq!(one["realizability"]["verdict"], "realizable", "{one}");
    assert_eq!(one["realizability"]["depends_on_groups"], true);
    assert_eq!(one["assumption1"]["legal_env_only"], true);
    assert_eq!(one["assumption1"]["env_valuations"], 3);
    for (bad, path) in [
        (json!([["a", "s"]]), "exclusive[0]"),
        (json!([["a", "b"], ["b"]]), "exclusive[1]"),
        (json!([["a", "nope"]]), "exclusive[0]"),
    ] {
        let r = post(a, "/api/specs/check", &req(bad.clone())).await;
        assert_error(&r, 422, "invalid_exclusive");
        assert_eq!(r.json()["details"][0]["path"], path, "{bad}");
    }
    let toml = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/specs/whiteboard.toml"
    ))
    .unwrap();
    let r = post(
        a,
        "/api/specs/check",
        &json!({"scenario_toml": toml, "exclusive": [["left", "right"]]}),
    )
    .await;
    assert_error(&r, 422, "invalid_exclusive");

    // The same specification as an automaton upload.
    let aps: Vec<String> = ["a", "b", "s", "t"].map(String::from).to_vec();
    let aut = rtlplan_automaton::translate(
        &rtlplan_logic::parse(f).unwrap(),
        &rtlplan_automaton::TranslateOptions {
            aps: Some(aps),
            ..Default::default()
        },
    )
    .unwrap();
    let text = rtlplan_automaton::to_hoa(&aut, None);
    let upload = |q: &str| {
        let path = format!("/api/automata/hoa?{q}");
        let body = text.clone().into_bytes();
        async move { http_typed(a, "POST", &path, Some(&body), "text/plain", "").await }
    };
    let r = upload("uncontrollable=a,b&controllable=s,t").await;
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["realizability"]["verdict"], "unrealizable");
    let r = upload("uncontrollable=a,b&controllable=s,t&exclusive=a,b").await;
    assert_eq!(r.status, 200, "{}", r.text());
    let j = r.json();
    assert_eq!(j["realizability"]["verdict"], "realizable", "{j}");
    assert_eq!(j["assumption1"]["legal_env_only"], true);
    assert_error(
        &upload("uncontrollable=a,b&controllable=s,t&exclusive=a,t").await,
        422,
        "invalid_exclusive",
    );
    assert_error(&upload("exclusive=a,b").await, 422, "invalid_exclusive");
    // The authors' two_DS automaton with one selection at a time (skipped without the data):
    // realizable, and no deadlock the environment can drive Algorithm 1 into.
    if let Some(hoa) = rtlplan_testdata::read_to_string("automata/two_DS.hoa") {
        let path =
            "/api/automata/hoa?uncontrollable=w,x,y,z&controllable=a,b,c,d,e&exclusive=w,x,y,z";
        let r = http_typed(a, "POST", path, Some(hoa.as_bytes()), "text/plain", "").await;
        assert_eq!(r.status, 200, "{}", r.text());
        let j = r.json();
        assert_eq!(j["realizability"]["verdict"], "realizable");
        assert_eq!(j["assumption1"]["closed_loop_deadlocks"], 0);
        assert_eq!(j["assumption1"]["assumption1"], true);
    }
}

/// Issue 12: environment assumptions for a bare formula (`assume` in `POST /api/specs/check`),
/// so an unapplied edit of a scenario with assumptions is checked as the session would: the
/// shipped `assume_hot` formula is unrealizable alone and realizable under `G F !hot` (the
/// verdict resting on it), exactly as the scenario file checks; bad assumptions are 422
/// `invalid_assume` at `assume[i]`, and `assume` beside `scenario_toml` is refused.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn assumptions_in_the_spec_check() {
    let server = rtlplan_api::start(ServerConfig {
        start_paused: true,
        ..config("assume")
    })
    .await
    .unwrap();
    let a = server.addr;
    let toml = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/specs/examples/assume_hot.toml"
    ))
    .unwrap();
    let f = "G(hot -> stir) & G F press";
    let req = |assume: Value| json!({"formula": f, "uncontrollable": ["hot"], "controllable": ["stir", "press"], "assume": assume});
    let alone = post(a, "/api/specs/check", &req(json!([]))).await;
    assert_eq!(alone.status, 200, "{}", alone.text());
    let alone = alone.json();
    assert_eq!(alone["realizability"]["verdict"], "unrealizable", "{alone}");
    let assumed = post(a, "/api/specs/check", &req(json!(["G F !hot"])))
        .await
        .json();
    let file = post(a, "/api/specs/check", &json!({"scenario_toml": toml}))
        .await
        .json();
    assert_eq!(
        assumed["realizability"]["verdict"], "realizable",
        "{assumed}"
    );
    assert_eq!(assumed["realizability"]["depends_on_assumptions"], true);
    for key in [
        "verdict",
        "method",
        "strategy",
        "counting_nodes",
        "depends_on_assumptions",
    ] {
        assert_eq!(
            assumed["realizability"][key], file["realizability"][key],
            "{key}: the formula with `assume` checks as the scenario file"
        );
    }
    for (bad, path) in [
        (json!(["G F !stir"]), "assume[0]"),
        (json!(["G F !hot", "G F ("]), "assume[1]"),
        (json!(["G F nope"]), "assume[0]"),
    ] {
        let r = post(a, "/api/specs/check", &req(bad.clone())).await;
        assert_error(&r, 422, "invalid_assume");
        assert_eq!(r.json()["details"][0]["path"], path, "{bad}");
    }
    let r = post(
        a,
        "/api/specs/check",
        &json!({"scenario_toml": toml, "assume": ["G F !hot"]}),
    )
    .await;
    assert_error(&r, 422, "invalid_assume");
    server.stop().await;
}
