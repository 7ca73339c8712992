//! `GET /api/health` and `GET /api/metrics` (Prometheus text format).

use std::fmt::Write;
use std::sync::atomic::Ordering;

use axum::extract::State;
use axum::http::header;
use axum::response::IntoResponse;
use serde::Serialize;
use utoipa::ToSchema;

use crate::error::ApiError;
use crate::state::AppState;

#[derive(Serialize, ToSchema)]
pub struct Health {
    pub status: String,
    pub scenario: String,
    pub sim_time_s: f64,
    pub paused: bool,
}

/// 200 once the live session publishes frames; 503 before or while faulted.
#[utoipa::path(get, path = "/api/health", responses(
    (status = 200, body = Health), (status = 503, body = crate::error::ErrorBody)))]
pub async fn health(State(app): State<AppState>) -> Result<axum::Json<Health>, ApiError> {
    let latest = app.live.latest();
    let Some(p) = latest.published else {
        return Err(ApiError::unavailable(
            "starting",
            "the live session has not published a frame yet",
        ));
    };
    if p.faulted {
        return Err(ApiError::unavailable(
            "session_faulted",
            "the live session faulted; load a scenario or reset",
        ));
    }
    Ok(axum::Json(Health {
        status: "ok".into(),
        scenario: app.live.current().scenario.name.clone(),
        sim_time_s: p.frame.sim_time_s,
        paused: p.paused,
    }))
}

/// Loop statistics, WebSocket and batch counters.
#[utoipa::path(get, path = "/api/metrics", responses((status = 200, content_type = "text/plain", body = String)))]
pub async fn metrics(State(app): State<AppState>) -> impl IntoResponse {
    let latest = app.live.latest();
    let mut s = String::new();
    let mut gauge = |name: &str, help: &str, kind: &str, lines: &[(String, f64)]| {
        let _ = writeln!(s, "# HELP {name} {help}\n# TYPE {name} {kind}");
        for (labels, v) in lines {
            let _ = writeln!(s, "{name}{labels} {v}");
        }
    };
    if let Some(p) = latest.published {
        let st = p.stats;
        gauge(
            "rtlplan_tick_lateness_seconds",
            "Wake-up lateness of the 1 kHz loop over the last second.",
            "gauge",
            &[
                ("{quantile=\"0.5\"}".into(), st.lateness_p50_us * 1e-6),
                ("{quantile=\"0.99\"}".into(), st.lateness_p99_us * 1e-6),
                ("{quantile=\"1\"}".into(), st.lateness_max_us * 1e-6),
            ],
        );
        gauge(
            "rtlplan_tick_overruns_total",
            "Ticks that ended after the next deadline.",
            "counter",
            &[(String::new(), st.overruns as f64)],
        );
        gauge(
            "rtlplan_skipped_ticks_total",
            "Ticks skipped after overruns.",
            "counter",
            &[(String::new(), st.skipped_ticks as f64)],
        );
        gauge(
            "rtlplan_ticks_total",
            "Ticks stepped.",
            "counter",
            &[(String::new(), st.ticks as f64)],
        );
        gauge(
            "rtlplan_real_time_factor",
            "Sim seconds per wall second, last second.",
            "gauge",
            &[(String::new(), st.real_time_factor)],
        );
        gauge(
            "rtlplan_step_seconds_max",
            "Longest step in the last second.",
            "gauge",
            &[(String::new(), st.step_max_us * 1e-6)],
        );
        gauge(
            "rtlplan_sim_time_seconds",
            "Sim time of the live session.",
            "gauge",
            &[(String::new(), p.frame.sim_time_s)],
        );
    }
    gauge(
        "rtlplan_ws_clients",
        "Connected WebSocket clients.",
        "gauge",
        &[(String::new(), app.ws_clients.load(Ordering::Relaxed) as f64)],
    );
    gauge(
        "rtlplan_ws_frames_sent_total",
        "Frames sent to WebSocket clients.",
        "counter",
        &[(
            String::new(),
            app.ws_frames_sent.load(Ordering::Relaxed) as f64,
        )],
    );
    gauge(
        "rtlplan_ws_frames_dropped_total",
        "Frames not sent to slow WebSocket clients.",
        "counter",
        &[(
            String::new(),
            app.ws_frames_dropped.load(Ordering::Relaxed) as f64,
        )],
    );
    gauge(
        "rtlplan_rt_reports_dropped_total",
        "Runner notifications lost to a full ring.",
        "counter",
        &[(
            String::new(),
            app.live.counters.reports_dropped.load(Ordering::Relaxed) as f64,
        )],
    );
    let prio = app.live.counters.priority();
    let prio_value = match prio {
        crate::rt::Priority::Fifo(p) => f64::from(p),
        crate::rt::Priority::Nice(n) => f64::from(n),
        crate::rt::Priority::Normal => 0.0,
    };
    gauge(
        "rtlplan_rt_priority",
        "Scheduling of the real-time thread: SCHED_FIFO priority, nice value, or 0 (normal).",
        "gauge",
        &[(format!("{{policy=\"{}\"}}", prio.policy()), prio_value)],
    );
    let c = app.runs.counts();
    gauge(
        "rtlplan_runs",
        "Batch runs by status.",
        "gauge",
        &[
            ("{status=\"queued\"}".into(), c[0] as f64),
            ("{status=\"running\"}".into(), c[1] as f64),
            ("{status=\"done\"}".into(), c[2] as f64),
            ("{status=\"failed\"}".into(), c[3] as f64),
        ],
    );
    ([(header::CONTENT_TYPE, "text/plain; version=0.0.4")], s)
}
