//! The WebSocket `/ws`: hello, frames at the client's rate, notifications, commands.
//!
//! Owns one connection's life: the socket is split so reads (commands, pongs) never wait on
//! writes; frames come from the bridge's `watch` (the newest only: a slow client skips, its
//! `seq` jumps), notifications and descriptions from its `broadcast` (a lagging client is
//! told how many it missed and stays connected). Every send has a 250 ms timeout; the server
//! pings every 15 s and closes a client silent for 45 s.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use axum::extract::rejection::QueryRejection;
use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::response::{IntoResponse, Response};
use futures_util::{SinkExt, StreamExt};
use serde::Deserialize;
use serde_json::json;
use tokio::sync::{broadcast, mpsc};

use crate::error::ApiError;
use crate::state::AppState;
use crate::wire::{Command, PROTOCOL_VERSION, session_state};

const SEND_TIMEOUT: Duration = Duration::from_millis(250);
const PING_EVERY: Duration = Duration::from_secs(15);
const SILENT_LIMIT: Duration = Duration::from_secs(45);

/// The query of both WebSocket routes (`/ws`, `/foxglove`); `token` is read by `crate::auth`.
#[derive(Deserialize)]
pub struct WsQuery {
    pub(crate) rate_hz: Option<f64>,
}

/// The checks before either WebSocket upgrade: a well-formed query, room under the client limit.
pub(crate) fn admit(
    app: &AppState,
    q: Result<Query<WsQuery>, QueryRejection>,
) -> Result<WsQuery, Response> {
    let Ok(Query(q)) = q else {
        return Err(
            ApiError::bad_request("invalid_query", "rate_hz must be a number").into_response(),
        );
    };
    if app.ws_clients.load(Ordering::Relaxed) as usize >= app.config.limits.max_ws_clients {
        return Err(
            ApiError::unavailable("too_many_clients", "too many WebSocket clients").into_response(),
        );
    }
    Ok(q)
}

#[derive(Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
enum ClientMsg {
    Subscribe { rate_hz: f64 },
    Command { id: Option<u64>, command: Command },
}

enum Out {
    Text(Utf8Bytes),
    Rate(f64),
}

fn clamp_rate(r: f64) -> f64 {
    if r.is_finite() {
        r.clamp(10.0, 60.0)
    } else {
        30.0
    }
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
    let rate = clamp_rate(q.rate_hz.unwrap_or(30.0));
    ws.max_message_size(64 * 1024)
        .on_upgrade(move |socket| client(app, socket, rate))
}

async fn client(app: AppState, socket: WebSocket, rate_hz: f64) {
    app.ws_clients.fetch_add(1, Ordering::Relaxed);
    let (mut sink, mut stream) = socket.split();
    let (out_tx, mut out_rx) = mpsc::channel::<Out>(64);
    let last_heard = Arc::new(AtomicU64::new(0));
    let t0 = Instant::now();

    // Reader: commands and subscription changes; never writes to the socket itself.
    let reader_app = app.clone();
    let heard = last_heard.clone();
    let reader = tokio::spawn(async move {
        while let Some(Ok(msg)) = stream.next().await {
            heard.store(t0.elapsed().as_millis() as u64, Ordering::Relaxed);
            let text = match msg {
                Message::Text(t) => t,
                Message::Close(_) => break,
                _ => continue,
            };
            let reply = match serde_json::from_str::<ClientMsg>(&text) {
                Err(e) => Some(error_msg(
                    None,
                    &ApiError::bad_request("invalid_message", e.to_string()),
                )),
                Ok(ClientMsg::Subscribe { rate_hz }) => {
                    let _ = out_tx.send(Out::Rate(clamp_rate(rate_hz))).await;
                    None
                }
                // The socket was authenticated at the upgrade (`crate::auth`); a `token` field
                // in the message, which older clients send, is ignored.
                Ok(ClientMsg::Command { id, command }) => {
                    match reader_app.live.command(&command).await {
                        Ok(ack) => Some(
                            json!({"op": "ack", "id": id, "sim_time_s": ack.sim_time_s})
                                .to_string(),
                        ),
                        Err(e) => Some(error_msg(id, &e)),
                    }
                }
            };
            if let Some(r) = reply
                && out_tx.send(Out::Text(r.into())).await.is_err()
            {
                break;
            }
        }
    });

    let mut frames = app.live.subscribe_frames();
    let mut events = app.live.subscribe_events();
    let hello = {
        let cur = app.live.current();
        let latest = app.live.latest();
        let session = latest
            .published
            .map(|p| session_state(&p, &cur.scenario.name, &cur.names));
        json!({"op": "hello", "protocol": PROTOCOL_VERSION, "server": concat!("rtlplan ", env!("CARGO_PKG_VERSION")),
               "rate_hz": rate_hz, "session": session, "description": cur.description})
        .to_string()
    };
    let mut alive = send(&mut sink, Message::Text(hello.into())).await.is_ok();
    let mut frame_tick = tokio::time::interval(Duration::from_secs_f64(1.0 / rate_hz));
    frame_tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut ping = tokio::time::interval(PING_EVERY);
    ping.tick().await;
    let mut last_seq = 0u64;
    while alive {
        tokio::select! {
            _ = frame_tick.tick() => {
                let latest = frames.borrow_and_update().clone();
                if latest.seq != last_seq && !latest.json.is_empty() {
                    if last_seq != 0 && latest.seq > last_seq + 1 {
                        // Frames published between two of our ticks are skipped by design;
                        // count only frames lost to a send timeout (below).
                    }
                    last_seq = latest.seq;
                    match send(&mut sink, Message::Text(latest.json.clone())).await {
                        Ok(()) => { app.ws_frames_sent.fetch_add(1, Ordering::Relaxed); }
                        Err(SendError::Timeout) => { app.ws_frames_dropped.fetch_add(1, Ordering::Relaxed); }
                        Err(SendError::Closed) => alive = false,
                    }
                }
            }
            ev = events.recv() => {
                let msg = match ev {
                    Ok(m) => m,
                    Err(broadcast::error::RecvError::Lagged(n)) => json!({"op": "error", "code": "lagged",
                        "message": format!("{n} notifications were dropped because this client reads too slowly"), "details": []}).to_string().into(),
                    Err(broadcast::error::RecvError::Closed) => break,
                };
                if matches!(send(&mut sink, Message::Text(msg)).await, Err(SendError::Closed)) { alive = false; }
            }
            out = out_rx.recv() => match out {
                Some(Out::Text(t)) => { if matches!(send(&mut sink, Message::Text(t)).await, Err(SendError::Closed)) { alive = false; } }
                Some(Out::Rate(r)) => {
                    frame_tick = tokio::time::interval(Duration::from_secs_f64(1.0 / r));
                    frame_tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
                }
                None => alive = false,
            },
            _ = ping.tick() => {
                let silent = t0.elapsed().saturating_sub(Duration::from_millis(last_heard.load(Ordering::Relaxed)));
                if silent > SILENT_LIMIT {
                    let close = CloseFrame { code: 1001, reason: "no answer to pings".into() };
                    let _ = send(&mut sink, Message::Close(Some(close))).await;
                    alive = false;
                } else if matches!(send(&mut sink, Message::Ping(Default::default())).await, Err(SendError::Closed)) {
                    alive = false;
                }
            }
        }
    }
    reader.abort();
    app.ws_clients.fetch_sub(1, Ordering::Relaxed);
}

fn error_msg(id: Option<u64>, e: &ApiError) -> String {
    json!({"op": "error", "id": id, "code": e.body.code, "message": e.body.message, "details": e.body.details}).to_string()
}

/// Why a send failed: its 250 ms timeout passed, or the socket is gone.
pub(crate) enum SendError {
    Timeout,
    Closed,
}

/// Send with the 250 ms timeout (also used by `/foxglove`).
pub(crate) async fn send<S>(sink: &mut S, msg: Message) -> Result<(), SendError>
where
    S: futures_util::Sink<Message> + Unpin,
{
    match tokio::time::timeout(SEND_TIMEOUT, sink.send(msg)).await {
        Ok(Ok(())) => Ok(()),
        Ok(Err(_)) => Err(SendError::Closed),
        Err(_) => Err(SendError::Timeout),
    }
}
