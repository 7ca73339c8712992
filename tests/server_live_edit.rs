//! Live spec edits keep the world (issue 14): over REST and the WebSocket, an edited formula
//! and a scenario with the same scene switch the running session in place (the robot's pose,
//! the stain, the object and the clock unchanged; the new automaton from its initial state;
//! a new generation and description), a spec that fails to compile changes nothing, and a
//! scenario with another scene starts a fresh session.

use std::path::PathBuf;
use std::time::Duration;

use rtlplan_api::ServerConfig;
use serde_json::{Value, json};

mod server_support;
use server_support::{Ws, json_request, next_op};

/// The whiteboard's formula with the sides swapped (`left` asks for `w_right`).
const SWAPPED: &str = "G(!(w_left & w_right) & !(w_left & s_p) & !(w_left & w_stain) & !(w_left & e_p) \
  & !(w_right & s_p) & !(w_right & w_stain) & !(w_right & e_p) \
  & !(s_p & w_stain) & !(s_p & e_p) & !(w_stain & e_p)) \
  & G(eraser & left & !stain -> F w_right) & G(eraser & right & !stain -> F w_left) \
  & G(eraser & stain -> F w_stain) & (!w_stain W s_p) \
  & G(w_stain -> (w_stain W (!w_stain & (!w_stain W s_p)))) & G(!eraser -> F e_p)";

async fn post(a: std::net::SocketAddr, path: &str, body: Value) -> (u16, Value) {
    json_request(a, "POST", path, Some(&body)).await
}

async fn get(a: std::net::SocketAddr, path: &str) -> Value {
    json_request(a, "GET", path, None).await.1
}

/// `GET /api/session` once its frames are of `generation` (the bridge publishes every 16 ms).
async fn session_of(a: std::net::SocketAddr, generation: &Value) -> Value {
    let mut s = get(a, "/api/session").await;
    for _ in 0..200 {
        if &s["generation"] == generation {
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
        s = get(a, "/api/session").await;
    }
    s
}

async fn step(a: std::net::SocketAddr, ticks: u32) {
    let (status, body) = post(
        a,
        "/api/session/commands",
        json!({"type": "step", "ticks": ticks}),
    )
    .await;
    assert_eq!(status, 200, "{body}");
}

/// The first frame at `tick` that `also` accepts.
async fn frame_at(ws: &mut Ws, tick: u64, also: impl Fn(&Value) -> bool) -> Value {
    for _ in 0..400 {
        let f = next_op(ws, "frame", Duration::from_secs(10)).await;
        if f["tick"] == tick && also(&f) {
            return f;
        }
    }
    panic!("no such frame at tick {tick}");
}

fn any(_: &Value) -> bool {
    true
}

/// A frame of a session that has just switched: nothing executes yet.
fn switched(f: &Value) -> bool {
    f["behaviour"] == -1
}

/// What must not change across an edit: the robot, the object, the stain, σ_u, the clock.
fn world(f: &Value) -> Value {
    json!({
        "tick": f["tick"], "q_rad": f["q_rad"], "tcp_pos_m": f["tcp_pos_m"],
        "object_pos_m": f["object_pos_m"], "object_state": f["object_state"],
        "stain_present": f["stain_present"], "stain_detected": f["stain_detected"],
        "stain_box_m": f["stain_box_m"], "stain_covered": f["stain_covered"],
        "sigma_u": f["sigma_u"],
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn live_edits_keep_the_world_and_bad_specs_change_nothing() {
    let dir = std::env::temp_dir().join(format!("rtlplan-live-edit-test-{}", std::process::id()));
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
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{a}/ws"))
        .await
        .unwrap();

    // Wipe for a while, then a stain the camera sees.
    step(a, 3000).await;
    let (status, body) = post(
        a,
        "/api/session/commands",
        json!({"type": "place_stain", "center_m": [0.45, -0.25], "size_m": [0.06, 0.06]}),
    )
    .await;
    assert_eq!(status, 200, "{body}");
    step(a, 1500).await;
    let before = frame_at(&mut ws, 4500, any).await;
    assert_eq!(before["stain_detected"], true, "{before}");
    assert!(before["behaviour"].as_i64().unwrap() >= 0);
    let s0 = get(a, "/api/session").await;
    let g0 = s0["generation"].as_u64().unwrap();

    // A spec that does not compile changes nothing.
    let (status, bad) = post(
        a,
        "/api/session/load",
        json!({"formula": "G(left -> w_left"}),
    )
    .await;
    assert_eq!(
        (status, &bad["code"]),
        (422, &json!("invalid_spec")),
        "{bad}"
    );
    let (status, bad) = post(
        a,
        "/api/session/load",
        json!({"formula": "G(w_left -> left)"}),
    )
    .await;
    assert_eq!(status, 422, "not RTL: {bad}");
    let s = get(a, "/api/session").await;
    assert_eq!(s["generation"], g0, "{s}");
    assert_eq!(s["description"]["formula"], s0["description"]["formula"]);
    step(a, 1).await;
    let at = frame_at(&mut ws, 4501, any).await;
    assert!(
        at["behaviour"].as_i64().unwrap() >= 0,
        "the old spec still runs: {at}"
    );

    // An edit: the world carries on, the new automaton starts at its initial state.
    let (status, loaded) = post(a, "/api/session/load", json!({"formula": SWAPPED})).await;
    assert_eq!(status, 200, "{loaded}");
    let g1 = loaded["generation"].as_u64().unwrap();
    assert!(g1 > g0);
    assert_eq!(loaded["description"]["formula"], SWAPPED);
    let initial = loaded["description"]["automaton"]["initial"]
        .as_u64()
        .unwrap();
    let after = frame_at(&mut ws, 4501, switched).await;
    assert_eq!(world(&after), world(&at), "the edit moved the world");
    assert_eq!(
        after["automaton_state"], initial,
        "the new automaton at s_0"
    );
    let s = session_of(a, &json!(g1)).await;
    assert_eq!(s["generation"], g1, "{s}");
    assert_eq!(s["description"]["formula"], SWAPPED);
    step(a, 1).await;
    let next = frame_at(&mut ws, 4502, any).await;
    assert!(
        next["behaviour"].as_i64().unwrap() >= 0,
        "the new planner picks at once: {next}"
    );
    let jump: f64 = (0..3)
        .map(|i| {
            (next["xdot_ref_mps"][i].as_f64().unwrap() - at["xdot_ref_mps"][i].as_f64().unwrap())
                .powi(2)
        })
        .sum::<f64>()
        .sqrt();
    assert!(jump < 0.05, "ẋ_ref jumped by {jump} m/s");

    // The same scene by name: also in place; another scene: a fresh session at t = 0.
    let (status, loaded) = post(a, "/api/session/load", json!({"scenario": "whiteboard"})).await;
    assert_eq!(status, 200, "{loaded}");
    let kept = frame_at(&mut ws, 4502, switched).await;
    assert_eq!(kept["stain_present"], true, "{kept}");
    assert_eq!(kept["q_rad"], next["q_rad"]);
    // Another seed (issue 14) switches in place too: the environment's random stream is the
    // new seed's from here on, the world stays.
    let (status, loaded) = post(
        a,
        "/api/session/load",
        json!({"scenario": "whiteboard", "seed": 99}),
    )
    .await;
    assert_eq!(status, 200, "{loaded}");
    let reseeded = frame_at(&mut ws, 4502, switched).await;
    assert_eq!(world(&reseeded), world(&kept), "a new seed moved the world");
    let (status, loaded) = post(a, "/api/session/load", json!({"scenario": "cooking"})).await;
    assert_eq!(status, 200, "{loaded}");
    let s = session_of(a, &loaded["generation"]).await;
    assert_eq!(s["scenario"], "cooking", "{s}");
    assert_eq!(s["sim_time_s"], 0.0, "another scene starts afresh: {s}");
    drop(server);
}
