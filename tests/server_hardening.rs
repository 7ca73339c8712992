//! The server under hostile use (issue 15): exposed means authenticated (a generated token,
//! printed in the dashboard URL, for any non-loopback bind without `RTLPLAN_TOKEN`; loopback
//! stays token-free), commands match the scenario's model (`set` only on user propositions,
//! events only from the scenario's vocabulary). Servers start in-process on port 0.

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use rtlplan_api::{Limits, ServerConfig};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

mod server_support;
use server_support::{Resp, Ws, assert_error_shape, http, next_op};

fn data_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rtlplan-harden-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn config(tag: &str, bind: &str) -> ServerConfig {
    ServerConfig {
        bind: bind.parse().unwrap(),
        data_dir: data_dir(tag),
        limits: Limits {
            max_body_bytes: 64 * 1024,
            ..Limits::default()
        },
        start_paused: true,
        rt_priority: false,
        ..ServerConfig::default()
    }
}

/// The server's port on loopback (an exposed server listens there too).
fn local(addr: SocketAddr) -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], addr.port()))
}

async fn command(a: SocketAddr, cmd: &Value, token: Option<&str>) -> Resp {
    let auth = token.map_or(String::new(), |t| format!("Authorization: Bearer {t}\r\n"));
    let body = cmd.to_string();
    http(
        a,
        "POST",
        "/api/session/commands",
        Some(body.as_bytes()),
        &auth,
    )
    .await
}

#[track_caller]
fn assert_error(r: &Resp, status: u16, code: &str) {
    assert_error_shape(r.status, &r.json_or_null(), status, code);
}

async fn ws_command(ws: &mut Ws, id: u64, cmd: Value) -> Value {
    ws.send(Message::text(
        json!({"op": "command", "id": id, "command": cmd}).to_string(),
    ))
    .await
    .unwrap();
    // The reply is an ack or an error with our id.
    let t0 = Instant::now();
    loop {
        assert!(t0.elapsed() < Duration::from_secs(10), "no reply to {id}");
        let Ok(Some(Ok(Message::Text(t)))) =
            tokio::time::timeout(Duration::from_secs(10), ws.next()).await
        else {
            continue;
        };
        let v: Value = serde_json::from_str(&t).unwrap();
        if (v["op"] == "ack" || v["op"] == "error") && v["id"] == id {
            return v;
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn exposed_without_a_token_generates_one_for_rest_and_ws() {
    // 0.0.0.0 is what the Dockerfile binds. Port 0: a free port; we talk to it on loopback.
    let server = rtlplan_api::start(config("exposed", "0.0.0.0:0"))
        .await
        .unwrap();
    let token = server.generated_token.clone().expect("a generated token");
    assert_eq!(token.len(), 64, "{token}");
    assert!(token.bytes().all(|c| c.is_ascii_hexdigit()), "{token}");
    assert_eq!(server.app.config.token.as_deref(), Some(token.as_str()));
    assert_eq!(
        server.dashboard_url(),
        format!("http://127.0.0.1:{}/?token={token}", server.addr.port())
    );
    let a = local(server.addr);
    let pause = json!({"type": "pause"});
    assert_error(&command(a, &pause, None).await, 401, "unauthorized");
    assert_error(
        &command(a, &pause, Some("wrong")).await,
        401,
        "unauthorized",
    );
    let ok = command(a, &pause, Some(&token)).await;
    assert_eq!(ok.status, 200, "{}", ok.text());
    // Reads need it too; only the dashboard page (which reads the token from its URL) is open.
    assert_error(
        &http(a, "GET", "/api/session", None, "").await,
        401,
        "unauthorized",
    );
    let bearer = format!("Authorization: Bearer {token}\r\n");
    assert_eq!(
        http(a, "GET", "/api/session", None, &bearer).await.status,
        200
    );
    assert_eq!(http(a, "GET", "/", None, "").await.status, 200);

    // WebSocket: without the token the upgrade is refused; opened with ?token= it is accepted.
    match tokio_tungstenite::connect_async(format!("ws://{a}/ws")).await {
        Err(tokio_tungstenite::tungstenite::Error::Http(resp)) => assert_eq!(resp.status(), 401),
        other => panic!("expected a 401 refusal, got {:?}", other.map(|_| ())),
    }
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{a}/ws?token={token}"))
        .await
        .unwrap();
    next_op(&mut ws, "hello", Duration::from_secs(5)).await;
    let r = ws_command(&mut ws, 2, json!({"type": "resume"})).await;
    assert_eq!(r["op"], "ack", "{r}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_configured_token_is_used_and_loopback_stays_token_free() {
    let server = rtlplan_api::start(ServerConfig {
        token: Some("chosen".into()),
        ..config("configured", "0.0.0.0:0")
    })
    .await
    .unwrap();
    assert_eq!(
        server.generated_token, None,
        "RTLPLAN_TOKEN wins, nothing generated"
    );
    assert_eq!(
        server.dashboard_url(),
        format!("http://127.0.0.1:{}/", server.addr.port()),
        "a chosen token is not printed"
    );
    let a = local(server.addr);
    assert_error(
        &command(a, &json!({"type": "pause"}), None).await,
        401,
        "unauthorized",
    );
    assert_eq!(
        command(a, &json!({"type": "pause"}), Some("chosen"))
            .await
            .status,
        200
    );
    server.stop().await;

    let server = rtlplan_api::start(config("loopback", "127.0.0.1:0"))
        .await
        .unwrap();
    assert_eq!(server.generated_token, None);
    assert_eq!(server.app.config.token, None);
    let r = command(server.addr, &json!({"type": "pause"}), None).await;
    assert_eq!(r.status, 200, "loopback needs no token: {}", r.text());
    server.stop().await;
}

/// The binary as the Dockerfile runs it (`serve --bind 0.0.0.0:<port>`, no RTLPLAN_TOKEN)
/// prints the dashboard URL with a token, and that token is the one in force.
#[test]
fn the_docker_default_run_prints_a_url_with_the_token_it_requires() {
    let data = data_dir("docker");
    let mut child = Command::new(env!("CARGO_BIN_EXE_rtlplan"))
        .args([
            "serve",
            "--bind",
            "0.0.0.0:0",
            "--no-rt-priority",
            "--data-dir",
        ])
        .arg(&data)
        .env_remove("RTLPLAN_TOKEN")
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut url = None;
    let mut seen = Vec::new();
    for line in lines.by_ref().take(20) {
        let line = line.unwrap();
        if let Some(i) = line.find("http://127.0.0.1:")
            && line.contains("?token=")
        {
            url = Some(line[i..].trim().to_string());
            break;
        }
        seen.push(line);
    }
    let Some(url) = url else {
        let _ = child.kill();
        panic!("no dashboard URL with a token printed; stderr: {seen:?}");
    };
    let (host, token) = url["http://".len()..].split_once("/?token=").unwrap();
    let addr: SocketAddr = host.parse().unwrap();
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let (anon, authed) = rt.block_on(async {
        (
            command(addr, &json!({"type": "pause"}), None).await.status,
            command(addr, &json!({"type": "pause"}), Some(token))
                .await
                .status,
        )
    });
    let _ = child.kill();
    let _ = child.wait();
    let _ = std::fs::remove_dir_all(&data);
    assert_eq!((anon, authed), (401, 200), "{url}");
    assert_eq!(token.len(), 64, "{url}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn commands_match_the_scenario_model() {
    let server = rtlplan_api::start(config("commands", "127.0.0.1:0"))
        .await
        .unwrap();
    let a = server.addr;
    let before = http(a, "GET", "/api/session", None, "").await.json();
    // Sensed propositions cannot be set or cleared: the camera and the gripper own them.
    for (prop, value, model) in [
        ("stain", true, "stain_camera"),
        ("eraser", false, "gripper_object"),
    ] {
        let r = command(
            a,
            &json!({"type": "set", "prop": prop, "value": value}),
            None,
        )
        .await;
        assert_error(&r, 422, "sensed_proposition");
        let body = r.json();
        let msg = body["message"].as_str().unwrap();
        assert!(msg.contains(model) && msg.contains(prop), "{msg}");
        assert!(
            msg.contains("left, right"),
            "names what the user sets: {msg}"
        );
        assert_eq!(body["details"][0]["path"], "command.prop", "{body}");
    }
    // Events the whiteboard has no model for are refused, naming the scenario's events.
    for kind in ["gesture", "person_enters", "person_leaves", "towel_dries"] {
        let r = command(a, &json!({"type": kind}), None).await;
        assert_error(&r, 422, "not_in_scenario");
        let msg = r.json()["message"].as_str().unwrap().to_string();
        assert!(msg.contains("place_stain") && msg.contains(kind), "{msg}");
    }
    // Nothing changed: σ_u is as before.
    let after = http(a, "GET", "/api/session", None, "").await.json();
    assert_eq!(before["sigma_u"], after["sigma_u"], "{after}");
    // What the model allows still works: a user proposition, the whiteboard's own events.
    for cmd in [
        json!({"type": "set", "prop": "left", "value": true}),
        json!({"type": "drop_object"}),
        json!({"type": "clear_stain"}),
        json!({"type": "push", "force_n": [0.0, 0.0, 1.0], "duration_s": 0.01}),
    ] {
        let r = command(a, &cmd, None).await;
        assert_eq!(r.status, 200, "{cmd}: {}", r.text());
    }
    // The same checks on the WebSocket.
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{a}/ws"))
        .await
        .unwrap();
    next_op(&mut ws, "hello", Duration::from_secs(5)).await;
    let r = ws_command(
        &mut ws,
        3,
        json!({"type": "set", "prop": "stain", "value": true}),
    )
    .await;
    assert_eq!(r["code"], "sensed_proposition", "{r}");
    let r = ws_command(&mut ws, 4, json!({"type": "gesture"})).await;
    assert_eq!(r["code"], "not_in_scenario", "{r}");
    server.stop().await;
}

/// A small deterministic generator (xorshift64*): the fuzz cases are the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn pick<'a>(&mut self, xs: &[&'a str]) -> &'a str {
        xs[self.below(xs.len() as u64) as usize]
    }
}

/// One text frame, and whether it is well-formed JSON of a command with an id (`Some(id)`;
/// it may still fail to deserialise, and then its error has no id).
fn fuzz_frame(rng: &mut Rng, id: u64) -> (String, Option<u64>) {
    let values = [
        "null",
        "true",
        "0",
        "-1",
        "1e308",
        "-0.0",
        "\"\"",
        "\"left\"",
        "\"stain\"",
        "[]",
        "{}",
        "[1e999]",
        "\"\\u0000\"",
        "18446744073709551616",
        "[0,0,0]",
        "[1e6,0,0]",
        "\"max\"",
        "{\"a\":[{}]}",
        "\"σ\"",
    ];
    let types = [
        "set",
        "place_stain",
        "clear_stain",
        "drop_object",
        "drop_eraser",
        "push",
        "gesture",
        "person_enters",
        "person_leaves",
        "towel_dries",
        "pause",
        "resume",
        "step",
        "speed",
        "nope",
        "",
        "SET",
    ];
    let fields = [
        "prop",
        "value",
        "center_m",
        "size_m",
        "force_n",
        "duration_s",
        "ticks",
        "factor",
        "extra",
    ];
    match rng.below(6) {
        // A command with random fields of random values: answered with an ack or an error.
        0..=2 => {
            let mut cmd = format!("{{\"type\":\"{}\"", rng.pick(&types));
            for _ in 0..rng.below(4) {
                cmd.push_str(&format!(",\"{}\":{}", rng.pick(&fields), rng.pick(&values)));
            }
            cmd.push('}');
            (
                format!("{{\"op\":\"command\",\"id\":{id},\"command\":{cmd}}}"),
                Some(id),
            )
        }
        // Malformed JSON: truncated, random bytes, deep nesting, wrong op, wrong shapes.
        3 => {
            let valid =
                format!("{{\"op\":\"command\",\"id\":{id},\"command\":{{\"type\":\"pause\"}}}}");
            let cut = rng.below(valid.len() as u64 - 1) as usize;
            (valid[..cut].to_string(), None)
        }
        4 => {
            let n = 1 + rng.below(300) as usize;
            let s: String = (0..n)
                .map(|_| char::from(32 + rng.below(95) as u8))
                .collect();
            (s, None)
        }
        _ => match rng.below(4) {
            0 => ("[".repeat(5_000), None),
            1 => (format!("{{\"op\":\"{}\"}}", rng.pick(&types)), None),
            2 => (
                format!(
                    "{{\"op\":\"subscribe\",\"rate_hz\":{}}}",
                    rng.pick(&["\"x\"", "null", "[]"])
                ),
                None,
            ),
            _ => (rng.pick(&values).to_string(), None),
        },
    }
}

/// Metrics the real-time loop exports: (lateness max s, lateness p99 s, overruns, skipped
/// ticks, ticks).
async fn rt_metrics(a: SocketAddr) -> (f64, f64, f64, f64, f64) {
    let text = http(a, "GET", "/api/metrics", None, "").await.text();
    let val = |name: &str| -> f64 {
        text.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.rsplit(' ').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    };
    (
        val("rtlplan_tick_lateness_seconds{quantile=\"1\"}"),
        val("rtlplan_tick_lateness_seconds{quantile=\"0.99\"}"),
        val("rtlplan_tick_overruns_total"),
        val("rtlplan_skipped_ticks_total"),
        val("rtlplan_ticks_total"),
    )
}

/// Fuzz the WebSocket command channel: 1 500 seeded frames (malformed, random commands, deep
/// nesting, binary garbage) on one socket, then oversized frames on others. Every text frame
/// is answered (an `invalid_message` error or the command's ack/error), the socket is never
/// stalled (a final command is acked), an oversized frame closes only its own socket, and
/// the live loop keeps ticking (ticks advance; lateness is printed, not asserted).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn websocket_fuzzing_gets_errors_and_never_stalls() {
    let server = rtlplan_api::start(ServerConfig {
        start_paused: false,
        ..config("wsfuzz", "127.0.0.1:0")
    })
    .await
    .unwrap();
    let a = server.addr;
    let before = rt_metrics(a).await;
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{a}/ws"))
        .await
        .unwrap();
    next_op(&mut ws, "hello", Duration::from_secs(5)).await;
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut commands, mut malformed) = (0usize, 0usize);
    let t0 = Instant::now();
    for id in 0..1500u64 {
        if rng.below(10) == 0 {
            let n = rng.below(2000) as usize;
            let bytes: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
            ws.send(Message::binary(bytes)).await.unwrap();
            continue;
        }
        let (text, reply) = fuzz_frame(&mut rng, id);
        match reply {
            Some(_) => commands += 1,
            None => malformed += 1,
        }
        ws.send(Message::text(text)).await.unwrap();
    }
    ws.send(Message::text(
        json!({"op": "command", "id": 1_000_000, "command": {"type": "resume"}}).to_string(),
    ))
    .await
    .unwrap();
    let (mut got_ids, mut replies) = (Vec::new(), 0usize);
    let mut final_ack = false;
    let deadline = Instant::now() + Duration::from_secs(60);
    while !final_ack && Instant::now() < deadline {
        let Ok(Some(Ok(msg))) = tokio::time::timeout(Duration::from_secs(10), ws.next()).await
        else {
            break;
        };
        let Message::Text(t) = msg else { continue };
        let v: Value = serde_json::from_str(&t).unwrap();
        match (v["op"].as_str(), v["id"].as_u64()) {
            (Some("ack" | "error"), Some(1_000_000)) => final_ack = v["op"] == "ack",
            (Some("ack" | "error"), Some(id)) => {
                got_ids.push(id);
                replies += 1;
            }
            (Some("error"), None) if v["code"] == "invalid_message" => replies += 1,
            _ => {}
        }
    }
    let fuzz_s = t0.elapsed().as_secs_f64();
    assert!(
        final_ack,
        "the socket stalled: no ack for the final command"
    );
    assert_eq!(
        replies,
        commands + malformed,
        "every text frame answered exactly once"
    );
    assert!(
        got_ids.windows(2).all(|w| w[0] < w[1]),
        "answers in order: {got_ids:?}"
    );
    assert!(
        got_ids.len() > 100,
        "many commands parsed and ran: {}",
        got_ids.len()
    );

    // Oversized frames (the limit is 64 KiB): the socket is closed, the server lives on.
    for size in [65 * 1024, 1 << 20] {
        let (mut big, _) = tokio_tungstenite::connect_async(format!("ws://{a}/ws"))
            .await
            .unwrap();
        next_op(&mut big, "hello", Duration::from_secs(5)).await;
        let _ = big.send(Message::text("x".repeat(size))).await;
        let closed = tokio::time::timeout(Duration::from_secs(10), async {
            loop {
                match big.next().await {
                    None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return true,
                    Some(Ok(_)) => {}
                }
            }
        })
        .await
        .unwrap_or(false);
        assert!(closed, "an oversized frame ({size} B) closes its socket");
    }
    // The first socket still works, a new one gets its hello, health is fine.
    let r = ws_command(&mut ws, 1_000_001, json!({"type": "speed", "factor": 1.0})).await;
    assert_eq!(r["op"], "ack", "{r}");
    let (mut fresh, _) = tokio_tungstenite::connect_async(format!("ws://{a}/ws"))
        .await
        .unwrap();
    next_op(&mut fresh, "hello", Duration::from_secs(5)).await;
    next_op(&mut fresh, "frame", Duration::from_secs(5)).await;
    assert_eq!(http(a, "GET", "/api/health", None, "").await.status, 200);
    let after = rt_metrics(a).await;
    assert!(
        after.4 > before.4,
        "the live loop kept ticking: {before:?} -> {after:?}"
    );
    eprintln!(
        "ws fuzz: {} command frames + {} malformed in {fuzz_s:.2} s; rt loop over the run: lateness max {:.3} ms, p99 {:.3} ms, overruns {} -> {}, skipped ticks {} -> {}, ticks {} -> {}",
        commands,
        malformed,
        after.0 * 1e3,
        after.1 * 1e3,
        before.2,
        after.2,
        before.3,
        after.3,
        before.4,
        after.4
    );
    server.stop().await;
}

/// The live loop's statistics, sampled every 200 ms until `stop` is set: (worst one-second
/// window max lateness µs, worst window p99 µs, lowest real-time factor, samples).
fn sample_loop(
    app: rtlplan_api::state::AppState,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> tokio::task::JoinHandle<(f64, f64, f64, usize)> {
    tokio::spawn(async move {
        let (mut max_us, mut p99_us, mut rtf, mut n) = (0.0f64, 0.0f64, f64::INFINITY, 0usize);
        while !stop.load(std::sync::atomic::Ordering::Relaxed) {
            if let Some(p) = app.live.latest().published {
                max_us = max_us.max(p.stats.lateness_max_us);
                p99_us = p99_us.max(p.stats.lateness_p99_us);
                if p.stats.real_time_factor > 0.0 {
                    rtf = rtf.min(p.stats.real_time_factor);
                }
                n += 1;
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
        (max_us, p99_us, rtf, n)
    })
}

fn loop_counters(app: &rtlplan_api::state::AppState) -> (u64, u64, u64) {
    let s = app
        .live
        .latest()
        .published
        .map(|p| p.stats)
        .unwrap_or_default();
    (s.overruns, s.skipped_ticks, s.ticks)
}

/// POST a body far past the server's limit: the server answers 413 and closes before reading
/// it all, so the answer is read while the body is still being written (a write error after
/// the answer is expected). Status and JSON body.
async fn post_oversized(a: SocketAddr, path: &str, body: String) -> (u16, Value) {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let stream = tokio::net::TcpStream::connect(a).await.unwrap();
    let (mut rd, mut wr) = stream.into_split();
    let head = format!(
        "POST {path} HTTP/1.1\r\nHost: test\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        body.len()
    );
    let writer = tokio::spawn(async move {
        if wr.write_all(head.as_bytes()).await.is_err() {
            return;
        }
        for chunk in body.as_bytes().chunks(64 * 1024) {
            if wr.write_all(chunk).await.is_err() {
                return;
            }
        }
    });
    let mut raw = Vec::new();
    let _ = tokio::time::timeout(Duration::from_secs(60), rd.read_to_end(&mut raw)).await;
    writer.abort();
    let text = String::from_utf8_lossy(&raw).to_string();
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let body = text.split_once("\r\n\r\n").map_or("", |(_, b)| b);
    (status, serde_json::from_str(body).unwrap_or(Value::Null))
}

/// Issue 15's adversarial inputs against a running live session: each is answered with an
/// error (a limit or the job budget) and no job outlives its budget; the live loop's lateness
/// meanwhile is measured and printed (figures for the report, not asserted on: the machine
/// is shared). Budget 2 s here to keep CI short.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn adversarial_inputs_get_errors_within_the_budget_while_the_loop_runs() {
    let job_s = 2.0;
    let server = rtlplan_api::start(ServerConfig {
        start_paused: false,
        limits: Limits {
            job_timeout: Duration::from_secs_f64(job_s),
            ..Limits::default()
        },
        // The figure under SCHED_FIFO (the binary's default when permitted) is measured with
        // RTLPLAN_TEST_RT_PRIORITY=1; CI keeps the normal scheduler.
        rt_priority: std::env::var("RTLPLAN_TEST_RT_PRIORITY").is_ok_and(|v| v == "1"),
        ..config("adversarial", "127.0.0.1:0")
    })
    .await
    .unwrap();
    let a = server.addr;
    let app = server.app.clone();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    // Baseline: the loop alone for 2.5 s (its statistics cover completed one-second windows).
    let idle = sample_loop(app.clone(), stop.clone());
    tokio::time::sleep(Duration::from_millis(2500)).await;
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let idle = idle.await.unwrap();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let c0 = loop_counters(&app);
    let busy = sample_loop(app.clone(), stop.clone());

    let us: Vec<String> = (0..15).map(|i| format!("u{i}")).collect();
    let cs: Vec<String> = (0..15).map(|i| format!("c{i}")).collect();
    let xor30 = us
        .iter()
        .chain(&cs)
        .cloned()
        .collect::<Vec<_>>()
        .join(" xor ");
    let us16: Vec<String> = (0..16).map(|i| format!("u{i}")).collect();
    let cs16: Vec<String> = (0..16).map(|i| format!("c{i}")).collect();
    let many = (0..16)
        .map(|i| format!("G(u{i} -> F c{i})"))
        .collect::<Vec<_>>()
        .join(" & ");
    let deep_not = format!("{}a", "!".repeat(4000));
    let deep_paren = format!("{}a{}", "(".repeat(2000), ")".repeat(2000));
    let deep_x = format!("G({}c0)", "X".repeat(4000));
    let check = |formula: &str, u: &[String], c: &[String]| json!({"formula": formula, "uncontrollable": u, "controllable": c, "allow_ltl": true});
    // Every job stops with its answer. (16 response obligations over 32 propositions used to
    // keep a core busy for 21 s after a 2 s answer: the tableau's term products did not read
    // the clock; they do since the translator's budget fix.)
    let cases: Vec<(&str, &str, Value)> = vec![
        ("30-term xor", "/api/specs/check", check(&xor30, &us, &cs)),
        (
            "32 propositions, 16 response obligations",
            "/api/specs/check",
            check(&many, &us16, &cs16),
        ),
        (
            "33 propositions",
            "/api/specs/check",
            check(
                "G(u0 -> F c0)",
                &[us16.clone(), vec!["u99".into()]].concat(),
                &cs16,
            ),
        ),
        (
            "4000 nested !",
            "/api/specs/check",
            check(&deep_not, &["a".to_string()], &cs),
        ),
        (
            "2000 nested ( )",
            "/api/specs/check",
            check(&deep_paren, &["a".to_string()], &cs),
        ),
        (
            "4000 nested X",
            "/api/specs/check",
            check(&deep_x, &us, &cs),
        ),
        (
            "30-term xor as the live spec",
            "/api/session/load",
            json!({"formula": xor30}),
        ),
    ];
    let mut lines = Vec::new();
    for (name, path, body) in &cases {
        let t = Instant::now();
        let r = http(a, "POST", path, Some(body.to_string().as_bytes()), "").await;
        let took = t.elapsed().as_secs_f64();
        let v = r.json_or_null();
        // Answered, never a server error; a report that is not ok, or an error with a code.
        assert!(r.status < 500, "{name}: {} {}", r.status, r.text());
        if r.status == 200 {
            assert_eq!(
                v["ok"], false,
                "{name}: an adversarial spec is not accepted: {v}"
            );
        } else {
            assert_error_shape(r.status, &v, r.status, v["code"].as_str().unwrap_or("?"));
        }
        // The work stopped with the answer: no job left running (polled; the stop delay is
        // reported).
        let t_stop = Instant::now();
        while app.jobs.running() > 0 {
            assert!(
                t_stop.elapsed() < Duration::from_secs(10),
                "{name}: a job outlived its request"
            );
            if t_stop.elapsed() > Duration::from_secs(60) {
                break;
            }
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        let code = if r.status == 200 {
            v["diagnostics"]
                .as_array()
                .and_then(|d| d.iter().find(|d| d["severity"] == "error"))
                .map_or("-".to_string(), |d| {
                    d["code"].as_str().unwrap_or("?").to_string()
                })
        } else {
            v["code"].as_str().unwrap_or("?").to_string()
        };
        lines.push(format!(
            "  {name}: {} {code} in {took:.3} s (budget {job_s} s), job stopped {:.0} ms after the answer",
            r.status,
            t_stop.elapsed().as_secs_f64() * 1e3,
        ));
    }
    // Bodies past the limits: a 10 MB scenario file, a million-event timeline, 20 000 events.
    let toml = format!("name = \"x\"\n# {}\n", "y".repeat(10 << 20));
    let r = post_oversized(
        a,
        "/api/session/load",
        json!({"scenario_toml": toml}).to_string(),
    )
    .await;
    assert_error_shape(r.0, &r.1, 413, "body_too_large");
    lines.push(format!("  10 MB scenario TOML: {} body_too_large", r.0));
    let events = |n: usize| -> Vec<Value> {
        (0..n).map(|i| json!({"at_s": i as f64 * 1e-3, "kind": "push", "force_n": [1, 0, 0], "duration_s": 0.001})).collect()
    };
    let million =
        json!({"scenario": "whiteboard", "duration_s": 10.0, "events": events(1_000_000)})
            .to_string();
    let r = post_oversized(a, "/api/runs", million.clone()).await;
    assert_error_shape(r.0, &r.1, 413, "body_too_large");
    lines.push(format!(
        "  1 000 000-event timeline ({} MB): {} body_too_large",
        million.len() >> 20,
        r.0
    ));
    let many_events =
        json!({"scenario": "whiteboard", "duration_s": 10.0, "events": events(12_000)}).to_string();
    assert!(many_events.len() < 1 << 20);
    let r = http(a, "POST", "/api/runs", Some(many_events.as_bytes()), "").await;
    assert!((400..500).contains(&r.status), "{}", r.text());
    lines.push(format!(
        "  12 000-event timeline: {} {}",
        r.status,
        r.json_or_null()["code"]
    ));

    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let busy = busy.await.unwrap();
    let c1 = loop_counters(&app);
    assert!(c1.2 > c0.2, "the live loop kept ticking");
    eprintln!(
        "adversarial inputs:\n{}\nreal-time thread priority {:?}\nlive loop, idle 2.5 s: worst window max lateness {:.0} µs, p99 {:.0} µs, real-time factor >= {:.3}\nlive loop under the inputs: worst window max lateness {:.0} µs, p99 {:.0} µs, real-time factor >= {:.3} ({} samples); overruns +{}, skipped ticks +{}, ticks +{}",
        lines.join("\n"),
        app.live.counters.priority(),
        idle.0,
        idle.1,
        idle.2,
        busy.0,
        busy.1,
        busy.2,
        busy.3,
        c1.0 - c0.0,
        c1.1 - c0.1,
        c1.2 - c0.2
    );
    server.stop().await;
}
