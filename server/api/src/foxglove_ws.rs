//! The live session over the Foxglove WebSocket protocol: `GET /foxglove` (subprotocol
//! `foxglove.websocket.v1`), so Foxglove can open a running dashboard (Open connection →
//! Foxglove WebSocket → `ws://HOST:PORT/foxglove`, `?token=...` when `RTLPLAN_TOKEN` is set).
//!
//! Owns one Foxglove connection: serverInfo (capabilities `clientPublish` and `time`,
//! metadata `rate_hz` = the per-sample channels' rate), the advertisement of the very channels
//! a run's MCAP file has (`rtlplan_foxglove::Topic`, same schemas and payloads), subscriptions,
//! and client publishing of commands. Frames come from the bridge's `watch` (the newest one at
//! `rate_hz`, like `/ws`), notifications from its `broadcast`; the real-time thread never waits
//! on this socket. A client channel (encoding `json`, any topic, schema `rtlplan.Command`)
//! carries commands with exactly the body of `POST /api/session/commands`; they go through
//! [`crate::bridge::Live::command`] (the same validation as `/ws` and REST). With a token in
//! force the upgrade itself needs it (`crate::auth`), in the URL's `token` query parameter since
//! a Foxglove client cannot send headers. Malformed client messages get a status
//! message of level error and change nothing. Must not encode messages itself (that is
//! `rtlplan-foxglove`).

use std::collections::HashMap;
use std::sync::atomic::Ordering;
use std::time::Duration;

use axum::body::Bytes;
use axum::extract::rejection::QueryRejection;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::response::{IntoResponse, Response};
use futures_util::StreamExt;
use rtlplan_foxglove::{Encoder, SCENE_HZ, Topic, log_entry, robot_description};
use rtlplan_runtime::record::TraceRow;
use serde::Deserialize;
use serde_json::{Value, json};
use tokio::sync::{broadcast, mpsc};

use crate::error::ApiError;
use crate::state::AppState;
use crate::wire::Command;
use crate::ws::{SendError, WsQuery, admit, send};

/// The subprotocol this endpoint speaks.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// Default rate of the per-sample channels (Hz); `?rate_hz=` picks 1..=60.
pub const DEFAULT_RATE_HZ: f64 = 30.0;
const MAX_SUBSCRIPTIONS: usize = 64;
const MAX_CLIENT_CHANNELS: usize = 16;

/// Channel id on the wire = position in [`Topic::ALL`] + 1.
fn channel_id(t: Topic) -> u32 {
    t.index() as u32 + 1
}

fn topic_of(id: u32) -> Option<Topic> {
    Topic::ALL.get((id as usize).checked_sub(1)?).copied()
}

pub async fn upgrade(
    State(app): State<AppState>,
    q: Result<Query<WsQuery>, QueryRejection>,
    ws: WebSocketUpgrade,
) -> Response {
    let q = match admit(&app, q) {
        Ok(q) => q,
        Err(r) => return r,
    };
    let ws = ws.protocols([SUBPROTOCOL]);
    if ws.selected_protocol().is_none() {
        return ApiError::bad_request(
            "invalid_subprotocol",
            format!("this endpoint speaks the `{SUBPROTOCOL}` WebSocket subprotocol only"),
        )
        .into_response();
    }
    let rate_hz = match q.rate_hz {
        Some(r) if r.is_finite() => r.clamp(1.0, 60.0),
        _ => DEFAULT_RATE_HZ,
    };
    ws.max_message_size(64 * 1024)
        .on_upgrade(move |socket| client(app, socket, rate_hz))
}

/// What the reader hands the writer (the writer owns the socket's sink and the state).
enum Inbound {
    Subscribe(Vec<(u32, Topic)>),
    Unsubscribe(Vec<u32>),
    Status(u8, String),
}

#[derive(Deserialize)]
#[serde(tag = "op", rename_all = "camelCase")]
enum ClientOp {
    Subscribe {
        subscriptions: Vec<Subscription>,
    },
    Unsubscribe {
        #[serde(rename = "subscriptionIds")]
        subscription_ids: Vec<u32>,
    },
    Advertise {
        channels: Vec<ClientChannel>,
    },
    Unadvertise {
        #[serde(rename = "channelIds")]
        channel_ids: Vec<u32>,
    },
}

#[derive(Deserialize)]
struct Subscription {
    id: u32,
    #[serde(rename = "channelId")]
    channel_id: u32,
}

#[derive(Deserialize)]
struct ClientChannel {
    id: u32,
    topic: String,
    encoding: String,
}

fn status(level: u8, message: impl Into<String>) -> String {
    json!({"op": "status", "level": level, "message": message.into()}).to_string()
}

/// The serverInfo and advertise messages of a new connection.
fn hello(app: &AppState, rate_hz: f64) -> (String, String) {
    let cur = app.live.current();
    let info = json!({
        "op": "serverInfo",
        "name": concat!("rtlplan ", env!("CARGO_PKG_VERSION")),
        "capabilities": ["clientPublish", "time"],
        "supportedEncodings": ["json"],
        "metadata": {
            "rate_hz": rate_hz.to_string(),
            "scene_hz": SCENE_HZ.to_string(),
            "scenario": cur.scenario.name,
            "commands": "advertise a json channel and publish POST /api/session/commands bodies",
        },
        "sessionId": format!("{}", cur.generation),
    });
    let channels: Vec<Value> = Topic::ALL
        .iter()
        .map(|t| {
            json!({
                "id": channel_id(*t),
                "topic": t.name(),
                "encoding": "json",
                "schemaName": t.schema().name(),
                "schema": t.schema().schema_text(),
                "schemaEncoding": "jsonschema",
            })
        })
        .collect();
    (
        info.to_string(),
        json!({"op": "advertise", "channels": channels}).to_string(),
    )
}

/// Binary Message Data: opcode 1, subscription id, log time (ns), payload.
fn message_data(subscription: u32, log_time_ns: u64, payload: &[u8]) -> Bytes {
    let mut b = Vec::with_capacity(13 + payload.len());
    b.push(1u8);
    b.extend_from_slice(&subscription.to_le_bytes());
    b.extend_from_slice(&log_time_ns.to_le_bytes());
    b.extend_from_slice(payload);
    Bytes::from(b)
}

/// Binary Time: opcode 2, time (ns).
fn time_msg(t_ns: u64) -> Bytes {
    let mut b = Vec::with_capacity(9);
    b.push(2u8);
    b.extend_from_slice(&t_ns.to_le_bytes());
    Bytes::from(b)
}

async fn client(app: AppState, socket: WebSocket, rate_hz: f64) {
    app.ws_clients.fetch_add(1, Ordering::Relaxed);
    let (mut sink, mut stream) = socket.split();
    let (in_tx, mut in_rx) = mpsc::channel::<Inbound>(64);

    // Reader: protocol ops and client publishing; never writes to the socket itself.
    let reader_app = app.clone();
    let reader = tokio::spawn(async move {
        let mut channels: HashMap<u32, String> = HashMap::new();
        while let Some(Ok(msg)) = stream.next().await {
            let reply = match msg {
                Message::Text(t) => read_op(&t, &mut channels),
                Message::Binary(b) => Some(publish(&reader_app, &b, &channels).await),
                Message::Close(_) => break,
                _ => None,
            };
            if let Some(r) = reply
                && in_tx.send(r).await.is_err()
            {
                break;
            }
        }
    });

    let (info, advertise) = hello(&app, rate_hz);
    let mut alive = send(&mut sink, Message::Text(info.into())).await.is_ok()
        && send(&mut sink, Message::Text(advertise.into()))
            .await
            .is_ok();
    let mut frames = app.live.subscribe_frames();
    let mut events = app.live.subscribe_events();
    let mut encoder: Option<(u64, Encoder)> = None;
    // subscription id → topic
    let mut subs: HashMap<u32, Topic> = HashMap::new();
    let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / rate_hz));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut last_seq = 0u64;
    let mut last_scene_s = f64::NEG_INFINITY;
    while alive {
        tokio::select! {
            _ = tick.tick() => {
                let latest = frames.borrow_and_update().clone();
                let Some(p) = latest.published else { continue };
                if latest.seq == last_seq { continue; }
                last_seq = latest.seq;
                let row = TraceRow::from_frame(&p.frame);
                let t_ns = rtlplan_foxglove::time::nanos(row.t_s);
                if encoder.as_ref().is_none_or(|(g, _)| *g != p.generation) {
                    encoder = encoder_for(&app, p.generation).map(|e| (p.generation, e));
                    last_scene_s = f64::NEG_INFINITY;
                }
                let Some((_, enc)) = &encoder else { continue };
                if matches!(send(&mut sink, Message::Binary(time_msg(t_ns))).await, Err(SendError::Closed)) {
                    alive = false;
                }
                let scene_due = row.t_s - last_scene_s >= 1.0 / f64::from(SCENE_HZ) - 1e-9
                    || row.t_s < last_scene_s;
                if scene_due {
                    last_scene_s = row.t_s;
                }
                for (&sub, &topic) in &subs {
                    if topic == Topic::Scene && !scene_due {
                        continue;
                    }
                    let Some(v) = enc.message(topic, &row) else { continue };
                    let data = message_data(sub, t_ns, v.to_string().as_bytes());
                    match send(&mut sink, Message::Binary(data)).await {
                        Ok(()) => { app.ws_frames_sent.fetch_add(1, Ordering::Relaxed); }
                        Err(SendError::Timeout) => { app.ws_frames_dropped.fetch_add(1, Ordering::Relaxed); }
                        Err(SendError::Closed) => { alive = false; break; }
                    }
                }
            }
            ev = events.recv() => {
                let note = match ev {
                    Ok(m) => serde_json::from_str::<Value>(&m).ok().filter(|v| v["op"] == "notification"),
                    Err(broadcast::error::RecvError::Lagged(n)) => {
                        let _ = send(&mut sink, Message::Text(status(1, format!("{n} notifications were dropped because this client reads too slowly")).into())).await;
                        None
                    }
                    Err(broadcast::error::RecvError::Closed) => break,
                };
                if let Some(n) = note {
                    let entry = log_entry(&n);
                    let t_ns = rtlplan_foxglove::time::nanos(n["t_s"].as_f64().unwrap_or(0.0));
                    let bytes = entry.to_string();
                    for (&sub, _) in subs.iter().filter(|(_, t)| **t == Topic::Log) {
                        if matches!(send(&mut sink, Message::Binary(message_data(sub, t_ns, bytes.as_bytes()))).await, Err(SendError::Closed)) {
                            alive = false;
                        }
                    }
                }
            }
            inbound = in_rx.recv() => match inbound {
                None => alive = false,
                Some(Inbound::Status(level, m)) => {
                    if matches!(send(&mut sink, Message::Text(status(level, m).into())).await, Err(SendError::Closed)) { alive = false; }
                }
                Some(Inbound::Unsubscribe(ids)) => {
                    for id in ids { subs.remove(&id); }
                }
                Some(Inbound::Subscribe(list)) => {
                    for (id, topic) in list {
                        if subs.contains_key(&id) {
                            let m = status(2, format!("subscription id {id} is already in use"));
                            let _ = send(&mut sink, Message::Text(m.into())).await;
                            continue;
                        }
                        if subs.len() >= MAX_SUBSCRIPTIONS {
                            let m = status(2, format!("at most {MAX_SUBSCRIPTIONS} subscriptions"));
                            let _ = send(&mut sink, Message::Text(m.into())).await;
                            continue;
                        }
                        subs.insert(id, topic);
                        if topic == Topic::RobotDescription {
                            // Latched: the URDF once, at the current time.
                            let t_ns = frames.borrow().published.map_or(0, |p| rtlplan_foxglove::time::nanos(p.frame.sim_time_s));
                            let data = message_data(id, t_ns, robot_description().to_string().as_bytes());
                            if matches!(send(&mut sink, Message::Binary(data)).await, Err(SendError::Closed)) { alive = false; }
                        }
                        if topic == Topic::Scene {
                            last_scene_s = f64::NEG_INFINITY;
                        }
                    }
                }
            },
        }
    }
    reader.abort();
    app.ws_clients.fetch_sub(1, Ordering::Relaxed);
}

/// The encoder of the live session's generation `generation` (its description), if current.
fn encoder_for(app: &AppState, generation: u64) -> Option<Encoder> {
    let cur = app.live.current();
    if cur.generation != generation {
        return None;
    }
    Encoder::new(&rtlplan_runtime::session::describe(&cur.model)).ok()
}

/// One text op of the client; `None` when nothing needs to reach the writer.
fn read_op(text: &str, channels: &mut HashMap<u32, String>) -> Option<Inbound> {
    let op = match serde_json::from_str::<ClientOp>(text) {
        Ok(op) => op,
        Err(e) => {
            let what = serde_json::from_str::<Value>(text)
                .ok()
                .and_then(|v| v["op"].as_str().map(str::to_string));
            let m = match what {
                Some(op) => format!(
                    "`{op}`: {e} (this server handles subscribe, unsubscribe, advertise, unadvertise)"
                ),
                None => format!("not a protocol message: {e}"),
            };
            return Some(Inbound::Status(2, m));
        }
    };
    match op {
        ClientOp::Subscribe { subscriptions } => {
            let mut ok = Vec::with_capacity(subscriptions.len());
            let mut bad = Vec::new();
            for s in subscriptions {
                match topic_of(s.channel_id) {
                    Some(t) => ok.push((s.id, t)),
                    None => bad.push(s.channel_id),
                }
            }
            if !bad.is_empty() {
                return Some(Inbound::Status(
                    2,
                    format!(
                        "unknown channel ids {bad:?} (advertised: 1..={})",
                        Topic::ALL.len()
                    ),
                ));
            }
            Some(Inbound::Subscribe(ok))
        }
        ClientOp::Unsubscribe { subscription_ids } => Some(Inbound::Unsubscribe(subscription_ids)),
        ClientOp::Advertise { channels: list } => {
            for c in list {
                if c.encoding != "json" {
                    return Some(Inbound::Status(
                        2,
                        format!(
                            "client channel {} (`{}`): encoding `{}`, expected json",
                            c.id, c.topic, c.encoding
                        ),
                    ));
                }
                if channels.len() >= MAX_CLIENT_CHANNELS && !channels.contains_key(&c.id) {
                    return Some(Inbound::Status(
                        2,
                        format!("at most {MAX_CLIENT_CHANNELS} client channels"),
                    ));
                }
                channels.insert(c.id, c.topic);
            }
            None
        }
        ClientOp::Unadvertise { channel_ids } => {
            for id in channel_ids {
                channels.remove(&id);
            }
            None
        }
    }
}

/// One binary Client Message Data (opcode 1, channel id, a command as JSON): validated and
/// applied like a `/ws` command; the answer is a status message.
async fn publish(app: &AppState, b: &[u8], channels: &HashMap<u32, String>) -> Inbound {
    if b.len() < 5 || b[0] != 1 {
        return Inbound::Status(
            2,
            format!(
                "binary message of {} bytes: expected opcode 1 (client message data), a channel id and a payload",
                b.len()
            ),
        );
    }
    let id = u32::from_le_bytes([b[1], b[2], b[3], b[4]]);
    let Some(topic) = channels.get(&id) else {
        return Inbound::Status(2, format!("client channel {id} was not advertised"));
    };
    let cmd: Command = match serde_json::from_slice(&b[5..]) {
        Ok(c) => c,
        Err(e) => {
            return Inbound::Status(
                2,
                format!("`{topic}`: not a command (POST /api/session/commands body): {e}"),
            );
        }
    };
    match app.live.command(&cmd).await {
        Ok(ack) => Inbound::Status(
            0,
            format!("`{topic}`: command applied at {:.3} s", ack.sim_time_s),
        ),
        Err(e) => Inbound::Status(2, format!("`{topic}`: {}: {}", e.body.code, e.body.message)),
    }
}
