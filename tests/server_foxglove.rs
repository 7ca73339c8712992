//! The live session over the Foxglove WebSocket protocol (`/foxglove`, subprotocol
//! `foxglove.websocket.v1`), with a plain WebSocket client speaking the protocol: serverInfo,
//! advertise (the MCAP file's channels and schemas), subscribe, binary messages at the
//! advertised rate, client publishing of commands under the token, and malformed client
//! messages answered with error statuses while the 1 kHz loop keeps ticking.

use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use rtlplan_api::{Limits, ServerConfig};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;

mod server_support;
use server_support::http;

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

fn config(tag: &str) -> ServerConfig {
    let d = std::env::temp_dir().join(format!("rtlplan-foxglove-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: d,
        limits: Limits::default(),
        ..ServerConfig::default()
    }
}

async fn connect(url: String) -> Ws {
    let mut req = url.into_client_request().unwrap();
    req.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        "foxglove.websocket.v1".parse().unwrap(),
    );
    let (ws, resp) = tokio_tungstenite::connect_async(req).await.unwrap();
    assert_eq!(
        resp.headers()
            .get("sec-websocket-protocol")
            .map(|v| v.to_str().unwrap()),
        Some("foxglove.websocket.v1"),
        "the server selects the subprotocol"
    );
    ws
}

enum In {
    Text(Value),
    /// (subscription id, log time ns, payload)
    Data(u32, u64, Value),
    Time,
}

async fn next(ws: &mut Ws, within: Duration) -> Option<In> {
    loop {
        let msg = tokio::time::timeout(within, ws.next()).await.ok()??.ok()?;
        match msg {
            Message::Text(t) => return Some(In::Text(serde_json::from_str(&t).unwrap())),
            Message::Binary(b) => match b[0] {
                1 => {
                    let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
                    let t = u64::from_le_bytes(b[5..13].try_into().unwrap());
                    let v = serde_json::from_slice(&b[13..]).expect("payload is JSON");
                    return Some(In::Data(sub, t, v));
                }
                2 => {
                    assert_eq!(b.len(), 9, "time: opcode + u64");
                    return Some(In::Time);
                }
                op => panic!("unknown server binary opcode {op}"),
            },
            _ => continue,
        }
    }
}

async fn next_op(ws: &mut Ws, op: &str, within: Duration) -> Value {
    let t0 = Instant::now();
    while t0.elapsed() < within {
        match next(ws, within).await {
            Some(In::Text(v)) if v["op"] == op => return v,
            Some(_) => continue,
            None => break,
        }
    }
    panic!("no `{op}` message within {within:?}");
}

/// The next status message (skipping data), its level and text.
async fn next_status(ws: &mut Ws) -> (u64, String) {
    let v = next_op(ws, "status", Duration::from_secs(5)).await;
    (
        v["level"].as_u64().unwrap(),
        v["message"].as_str().unwrap().to_string(),
    )
}

fn client_data(channel: u32, payload: &Value) -> Message {
    let mut b = vec![1u8];
    b.extend_from_slice(&channel.to_le_bytes());
    b.extend_from_slice(payload.to_string().as_bytes());
    Message::binary(b)
}

async fn loop_stats(a: std::net::SocketAddr) -> Value {
    http(a, "GET", "/api/session", None, "").await.json()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn foxglove_protocol_channels_rate_commands_and_errors() {
    let server = rtlplan_api::start(config("live")).await.unwrap();
    let a = server.addr;

    // Without the subprotocol the upgrade is refused.
    let plain = tokio_tungstenite::connect_async(format!("ws://{a}/foxglove")).await;
    assert!(
        plain.is_err(),
        "an upgrade without foxglove.websocket.v1 is refused"
    );

    let mut ws = connect(format!("ws://{a}/foxglove?rate_hz=20")).await;
    let info = next_op(&mut ws, "serverInfo", Duration::from_secs(5)).await;
    let caps: Vec<&str> = info["capabilities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert!(
        caps.contains(&"clientPublish") && caps.contains(&"time"),
        "{info}"
    );
    assert_eq!(info["supportedEncodings"], json!(["json"]));
    assert_eq!(info["metadata"]["rate_hz"], "20");
    assert_eq!(info["metadata"]["scenario"], "whiteboard");

    let adv = next_op(&mut ws, "advertise", Duration::from_secs(5)).await;
    let channels = adv["channels"].as_array().unwrap();
    let id_of = |topic: &str| -> u32 {
        let c = channels
            .iter()
            .find(|c| c["topic"] == topic)
            .unwrap_or_else(|| panic!("{topic} advertised: {adv}"));
        c["id"].as_u64().unwrap() as u32
    };
    let want = [
        ("/tf", "foxglove.FrameTransforms"),
        ("/joint_states", "rtlplan.JointStates"),
        ("/tcp", "rtlplan.Cartesian"),
        ("/scene", "foxglove.SceneUpdate"),
        ("/planner", "rtlplan.Planner"),
        ("/barriers", "rtlplan.Barriers"),
        ("/log", "foxglove.Log"),
        ("/robot_description", "std_msgs/String"),
    ];
    assert_eq!(channels.len(), want.len());
    for (topic, schema) in want {
        let c = channels.iter().find(|c| c["topic"] == topic).unwrap();
        assert_eq!(c["schemaName"], schema);
        assert_eq!(c["encoding"], "json");
        assert_eq!(c["schemaEncoding"], "jsonschema");
        let s: Value = serde_json::from_str(c["schema"].as_str().unwrap()).unwrap();
        assert_eq!(s["title"], schema);
    }

    let subs = [
        (10, "/joint_states"),
        (11, "/tf"),
        (12, "/scene"),
        (13, "/log"),
        (14, "/robot_description"),
        (15, "/planner"),
    ];
    let list: Vec<Value> = subs
        .iter()
        .map(|(id, t)| json!({"id": id, "channelId": id_of(t)}))
        .collect();
    ws.send(Message::text(
        json!({"op": "subscribe", "subscriptions": list}).to_string(),
    ))
    .await
    .unwrap();

    // Messages at the advertised rate: count /joint_states over 2 s of wall time.
    let t0 = Instant::now();
    let (mut joints, mut scenes, mut descriptions, mut times) = (0, 0, 0, 0);
    let mut last_t = 0u64;
    while t0.elapsed() < Duration::from_secs(2) {
        match next(&mut ws, Duration::from_secs(2))
            .await
            .expect("data keeps coming")
        {
            In::Data(10, t, v) => {
                assert!(t > last_t, "log times increase");
                last_t = t;
                assert_eq!(v["position_rad"].as_array().unwrap().len(), 7, "{v}");
                let s = &v["timestamp"];
                assert_eq!(
                    s["sec"].as_u64().unwrap() * 1_000_000_000 + s["nsec"].as_u64().unwrap(),
                    t,
                    "payload timestamp = log time (simulated)"
                );
                joints += 1;
            }
            In::Data(11, _, v) => {
                let tf = v["transforms"].as_array().unwrap();
                assert!(
                    tf.iter().any(|x| x["child_frame_id"] == "panda_hand_tcp"),
                    "{v}"
                );
            }
            In::Data(12, _, v) => {
                assert_eq!(v["deletions"][0]["type"], 1);
                let ids: Vec<&str> = v["entities"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|e| e["id"].as_str().unwrap())
                    .collect();
                assert!(ids.contains(&"board"), "{ids:?}");
                scenes += 1;
            }
            In::Data(14, _, v) => {
                assert!(v["data"].as_str().unwrap().contains("panda_joint7"));
                descriptions += 1;
            }
            In::Time => times += 1,
            _ => {}
        }
    }
    let rate = f64::from(joints) / t0.elapsed().as_secs_f64();
    eprintln!(
        "/joint_states at {rate:.1} Hz (advertised 20), /scene {scenes} in 2 s, {times} time messages"
    );
    assert!(
        (12.0..=22.0).contains(&rate),
        "advertised 20 Hz, got {rate:.1} Hz ({joints} messages)"
    );
    assert!(
        scenes >= 2,
        "scene updates at 10 Hz at most, some arrived ({scenes})"
    );
    assert!(
        scenes <= 22,
        "scene updates are throttled to 10 Hz ({scenes} in 2 s)"
    );
    assert_eq!(
        descriptions, 1,
        "the robot description is sent once per subscription"
    );
    assert!(times >= 1, "time messages");

    // Client publishing: advertise a json channel, publish a command; it is applied like a
    // /ws command and shows on /planner.
    ws.send(Message::text(
        json!({"op": "advertise", "channels": [{"id": 3, "topic": "/commands", "encoding": "json", "schemaName": "rtlplan.Command"}]})
            .to_string(),
    ))
    .await
    .unwrap();
    ws.send(client_data(
        3,
        &json!({"type": "set", "prop": "left", "value": true}),
    ))
    .await
    .unwrap();
    // In any order: the status answering the command, `left` on /planner, and the
    // notifications (the event, the proposition change, the switch) on /log.
    let t0 = Instant::now();
    let (mut applied, mut on_planner) = (None, false);
    let mut logs = Vec::new();
    while applied.is_none() || !on_planner || logs.is_empty() {
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "status {applied:?}, left on /planner {on_planner}, {} /log messages",
            logs.len()
        );
        match next(&mut ws, Duration::from_secs(5)).await {
            Some(In::Text(v)) if v["op"] == "status" => applied = Some(v),
            Some(In::Data(15, _, v)) if v["uncontrollable"]["left"] == 1 => on_planner = true,
            Some(In::Data(13, _, v)) => logs.push(v),
            _ => {}
        }
    }
    let applied = applied.unwrap();
    assert_eq!(applied["level"], 0, "{applied}");
    assert!(
        applied["message"].as_str().unwrap().contains("applied"),
        "{applied}"
    );
    for v in &logs {
        assert!(v["message"].is_string() && v["level"].is_u64(), "{v}");
    }
    assert!(
        logs.iter()
            .any(|v| v["message"].as_str().unwrap().contains("left")),
        "notifications name the proposition: {logs:?}"
    );
    // The same validation as our own commands: an unknown proposition is refused, located.
    ws.send(client_data(
        3,
        &json!({"type": "set", "prop": "nope", "value": true}),
    ))
    .await
    .unwrap();
    let (level, m) = next_status(&mut ws).await;
    assert_eq!(level, 2, "{m}");
    assert!(
        m.contains("unknown_proposition") && m.contains("nope"),
        "{m}"
    );

    // Malformed client messages: each gets an error status; the loop keeps ticking.
    let before = loop_stats(a).await;
    let bad: Vec<Message> = vec![
        Message::text("not json"),
        Message::text(json!({"op": "subscribe", "subscriptions": [{"id": 40, "channelId": 999}]}).to_string()),
        Message::text(json!({"op": "subscribe"}).to_string()),
        Message::text(json!({"op": "getParameters", "parameterNames": []}).to_string()),
        Message::text(json!({"op": "advertise", "channels": [{"id": 4, "topic": "/c", "encoding": "protobuf", "schemaName": "X"}]}).to_string()),
        Message::binary(vec![7u8]),
        client_data(99, &json!({"type": "pause"})),
        client_data(3, &json!({"type": "explode"})),
        Message::binary(vec![1u8, 3, 0, 0, 0, 0xff, 0xfe]),
    ];
    let n_bad = bad.len();
    for m in bad {
        ws.send(m).await.unwrap();
    }
    for i in 0..n_bad {
        let (level, m) = next_status(&mut ws).await;
        assert_eq!(level, 2, "malformed message {i}: {m}");
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    let after = loop_stats(a).await;
    let ticks = |v: &Value| v["loop"]["ticks"].as_u64().unwrap();
    eprintln!(
        "loop across the malformed messages: ticks {} -> {}, overruns {} -> {}",
        ticks(&before),
        ticks(&after),
        before["loop"]["overruns"],
        after["loop"]["overruns"]
    );
    assert!(
        ticks(&after) > ticks(&before) + 100,
        "the 1 kHz loop kept ticking"
    );
    assert_eq!(after["faulted"], false);
    assert_eq!(
        after["paused"], false,
        "no malformed message paused the session"
    );
    // Still subscribed and served after the errors.
    let t0 = Instant::now();
    loop {
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "data stopped after errors"
        );
        if let Some(In::Data(10, _, _)) = next(&mut ws, Duration::from_secs(5)).await {
            break;
        }
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn foxglove_needs_the_token_to_connect() {
    let server = rtlplan_api::start(ServerConfig {
        token: Some("s3cret".into()),
        ..config("token")
    })
    .await
    .unwrap();
    let a = server.addr;
    let adv = json!({"op": "advertise", "channels": [{"id": 1, "topic": "/commands", "encoding": "json", "schemaName": "rtlplan.Command"}]}).to_string();

    // Without the token, or with a wrong one, the upgrade itself is refused (401): the frames
    // are the user's too, not only the commands.
    for url in [
        format!("ws://{a}/foxglove"),
        format!("ws://{a}/foxglove?token=wrong"),
    ] {
        let mut req = url.clone().into_client_request().unwrap();
        req.headers_mut().insert(
            "Sec-WebSocket-Protocol",
            "foxglove.websocket.v1".parse().unwrap(),
        );
        match tokio_tungstenite::connect_async(req).await {
            Err(tokio_tungstenite::tungstenite::Error::Http(resp)) => {
                assert_eq!(resp.status(), 401, "{url}")
            }
            other => panic!("{url}: expected a 401 refusal, got {:?}", other.map(|_| ())),
        }
    }
    assert_eq!(
        http(
            a,
            "GET",
            "/api/session",
            None,
            "Authorization: Bearer s3cret\r\n"
        )
        .await
        .json()["paused"],
        false,
        "nothing changed"
    );

    let mut ws = connect(format!("ws://{a}/foxglove?token=s3cret")).await;
    next_op(&mut ws, "advertise", Duration::from_secs(5)).await;
    ws.send(Message::text(adv)).await.unwrap();
    ws.send(client_data(1, &json!({"type": "pause"})))
        .await
        .unwrap();
    let (level, m) = next_status(&mut ws).await;
    assert_eq!(level, 0, "{m}");
    // The session state follows the published frames (every 16 ms).
    let t0 = Instant::now();
    while http(
        a,
        "GET",
        "/api/session",
        None,
        "Authorization: Bearer s3cret\r\n",
    )
    .await
    .json()["paused"]
        != true
    {
        assert!(
            t0.elapsed() < Duration::from_secs(3),
            "the command was applied"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    server.stop().await;
}
