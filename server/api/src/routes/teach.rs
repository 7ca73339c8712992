//! Teach mode (web/NEEDS.md §6, docs/protocol.md "Teach"): `GET /api/teach`, mode on/off,
//! the tool tilt, demo start/stop/get/delete, learn jobs, bind.
//!
//! Handlers only: the live session is changed through `Live::request` (between ticks on the
//! real-time thread) and `Live::bind_model`; demos, motions and jobs are `crate::teach`'s;
//! learning and binding are `rtlplan_runtime::learned`'s.

use axum::extract::rejection::PathRejection;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::error::{ApiError, Detail};
use crate::routes::session::Loaded;
use crate::rt::{TeachReply, TeachRequest};
use crate::state::{ApiJson, AppState};
use crate::teach::{DemoInfo, Job, TeachView};

fn recording_samples(app: &AppState) -> usize {
    let cur = app.live.current();
    app.live
        .latest()
        .published
        .filter(|p| p.generation == cur.generation)
        .map_or(0, |p| p.frame.teach_samples as usize)
}

/// Teach mode, the recording in progress, demos (with decimated paths), motions, newest job.
#[utoipa::path(get, path = "/api/teach", responses((status = 200, body = TeachView)))]
pub async fn get(State(app): State<AppState>) -> axum::Json<TeachView> {
    let g = app.live.current().generation;
    axum::Json(app.teach.view(g, recording_samples(&app)))
}

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ModeRequest {
    pub on: bool,
}

#[derive(Serialize, ToSchema)]
pub struct ModeReply {
    pub teach_mode: bool,
}

fn refused(r: TeachReply) -> ApiError {
    match r {
        TeachReply::Refused(e) => ApiError::conflict("not_applicable", e.to_string()),
        other => ApiError::internal(format!("unexpected teach reply {other:?}")),
    }
}

/// Enter or leave teach mode: the robot becomes compliant (pushes guide the TCP), the task
/// planner pauses. Leaving stops a recording (its samples can still be taken with `stop`).
#[utoipa::path(post, path = "/api/teach/mode", request_body = ModeRequest, responses(
    (status = 200, body = ModeReply),
    (status = 400, description = "malformed JSON", body = crate::error::ErrorBody),
    (status = 401, description = "token required", body = crate::error::ErrorBody),
    (status = 409, description = "the session is faulted", body = crate::error::ErrorBody),
    (status = 413, description = "body too large", body = crate::error::ErrorBody),
    (status = 415, description = "not application/json", body = crate::error::ErrorBody),
    (status = 422, body = crate::error::ErrorBody)))]
pub async fn mode(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<ModeRequest>,
) -> Result<axum::Json<ModeReply>, ApiError> {
    let generation = app.live.current().generation;
    match app.live.request(TeachRequest::Mode(req.on)).await? {
        TeachReply::Mode { teach_mode } => {
            let (_, recording) = app.teach.mode(generation);
            app.teach
                .set_mode(generation, teach_mode, recording && teach_mode);
            Ok(axum::Json(ModeReply { teach_mode }))
        }
        other => Err(refused(other)),
    }
}

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ToolRequest {
    /// Tilt of the tool from tool down: about base x, then about base y (degrees, each
    /// within ±45).
    pub tilt_deg: [f64; 2],
}

#[derive(Serialize, ToSchema)]
pub struct ToolReply {
    pub tilt_deg: [f64; 2],
}

/// Hold the tool tilted (teach mode): the orientation DS turns the tool to tool down tilted
/// by `tilt_deg` and holds it there while the position stays compliant, so demonstrations
/// recorded now carry that orientation and the motion learned from them commands it.
/// Leaving teach mode frees the orientation again. 409 when not in teach mode, 422 for a
/// tilt beyond ±45° or not finite.
#[utoipa::path(post, path = "/api/teach/tool", request_body = ToolRequest, responses(
    (status = 200, body = ToolReply),
    (status = 400, description = "malformed JSON", body = crate::error::ErrorBody),
    (status = 401, description = "token required", body = crate::error::ErrorBody),
    (status = 409, description = "not in teach mode, or the session is faulted", body = crate::error::ErrorBody),
    (status = 413, description = "body too large", body = crate::error::ErrorBody),
    (status = 415, description = "not application/json", body = crate::error::ErrorBody),
    (status = 422, body = crate::error::ErrorBody)))]
pub async fn tool(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<ToolRequest>,
) -> Result<axum::Json<ToolReply>, ApiError> {
    if let Err(message) = rtlplan_runtime::teach::tool_tilt(req.tilt_deg) {
        return Err(ApiError::invalid("invalid_tilt", message.clone())
            .with_details(vec![Detail::field("tilt_deg", message)]));
    }
    match app
        .live
        .request(TeachRequest::ToolTilt(req.tilt_deg))
        .await?
    {
        TeachReply::Tilted => Ok(axum::Json(ToolReply {
            tilt_deg: req.tilt_deg,
        })),
        TeachReply::Refused(e) => Err(ApiError::conflict("not_in_teach_mode", e.to_string())),
        other => Err(refused(other)),
    }
}

#[derive(Serialize, ToSchema)]
pub struct Recording {
    pub recording: bool,
}

/// Start recording the TCP at 100 Hz; 409 when not in teach mode or already recording.
#[utoipa::path(post, path = "/api/teach/demos/start", responses(
    (status = 200, body = Recording),
    (status = 401, description = "token required", body = crate::error::ErrorBody),
    (status = 409, description = "not in teach mode, or already recording", body = crate::error::ErrorBody)))]
pub async fn start(State(app): State<AppState>) -> Result<axum::Json<Recording>, ApiError> {
    let generation = app.live.current().generation;
    let (teach_mode, _) = app.teach.mode(generation);
    match app.live.request(TeachRequest::StartRecording).await? {
        TeachReply::Started => {
            app.teach.set_mode(generation, true, true);
            Ok(axum::Json(Recording { recording: true }))
        }
        TeachReply::Refused(e) => {
            let code = if teach_mode {
                "already_recording"
            } else {
                "not_in_teach_mode"
            };
            Err(ApiError::conflict(code, e.to_string()))
        }
        other => Err(refused(other)),
    }
}

/// Stop recording and keep the demo; 409 when nothing is being recorded.
#[utoipa::path(post, path = "/api/teach/demos/stop", responses(
    (status = 200, body = DemoInfo),
    (status = 401, description = "token required", body = crate::error::ErrorBody),
    (status = 409, description = "no recording, or the demo store is full", body = crate::error::ErrorBody)))]
pub async fn stop(State(app): State<AppState>) -> Result<axum::Json<DemoInfo>, ApiError> {
    let generation = app.live.current().generation;
    app.teach.check_room()?;
    match app.live.request(TeachRequest::StopRecording).await? {
        TeachReply::Stopped(demo) => {
            let (teach_mode, _) = app.teach.mode(generation);
            app.teach.set_mode(generation, teach_mode, false);
            Ok(axum::Json(app.teach.add_demo(demo)?))
        }
        TeachReply::Refused(e) => Err(ApiError::conflict("not_recording", e.to_string())),
        other => Err(refused(other)),
    }
}

fn path_id(p: Result<Path<String>, PathRejection>) -> Result<String, ApiError> {
    let Path(id) = p?;
    Ok(id)
}

fn unknown_demo(id: &str) -> ApiError {
    ApiError::not_found("unknown_demo", format!("no demo with id `{id}`"))
}

/// A recorded demo in full: `{id, t_s, pos_m, vel_mps, truncated}` (100 Hz samples).
#[utoipa::path(get, path = "/api/teach/demos/{id}", params(("id" = String, Path)), responses(
    (status = 200, body = Object), (status = 404, body = crate::error::ErrorBody)))]
pub async fn get_demo(
    State(app): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let id = path_id(id)?;
    let d = app.teach.demo(&id).ok_or_else(|| unknown_demo(&id))?;
    let mut v = serde_json::to_value(&*d).map_err(|e| ApiError::internal(e.to_string()))?;
    v["id"] = serde_json::json!(id);
    Ok(axum::Json(v).into_response())
}

#[utoipa::path(delete, path = "/api/teach/demos/{id}", params(("id" = String, Path)), responses(
    (status = 204), (status = 401, description = "token required", body = crate::error::ErrorBody),
    (status = 404, body = crate::error::ErrorBody)))]
pub async fn delete_demo(
    State(app): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<StatusCode, ApiError> {
    let id = path_id(id)?;
    if app.teach.delete_demo(&id) {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(unknown_demo(&id))
    }
}

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LearnRequest {
    /// The motion's name (a lower-case letter, then lower-case letters, digits, `_`).
    pub name: String,
    /// 1-4 demo ids.
    pub demos: Vec<String>,
    /// `periodic` or `open`; guessed when absent (periodic when every demo ends within 5 %
    /// of its path length from its start).
    #[schema(value_type = Option<String>)]
    pub kind: Option<rtlplan_motion::MotionKind>,
}

/// Learn a motion from 1-4 demos on the worker pool: 202 with the job to poll.
#[utoipa::path(post, path = "/api/teach/learn", request_body = LearnRequest, responses(
    (status = 202, body = Job),
    (status = 400, description = "bad name, 0 or more than 4 demos, unknown demo", body = crate::error::ErrorBody),
    (status = 401, description = "token required", body = crate::error::ErrorBody),
    (status = 409, description = "the motion store is full", body = crate::error::ErrorBody),
    (status = 413, description = "body too large", body = crate::error::ErrorBody),
    (status = 415, description = "not application/json", body = crate::error::ErrorBody),
    (status = 422, body = crate::error::ErrorBody),
    (status = 429, description = "too many learn jobs", body = crate::error::ErrorBody)))]
pub async fn learn(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<LearnRequest>,
) -> Result<Response, ApiError> {
    let job = app.teach.learn(
        &req.name,
        &req.demos,
        req.kind,
        app.runs.permits(),
        app.config.limits.learn_timeout,
    )?;
    Ok((StatusCode::ACCEPTED, axum::Json(job)).into_response())
}

#[utoipa::path(get, path = "/api/teach/jobs/{id}", params(("id" = String, Path)), responses(
    (status = 200, body = Job), (status = 404, body = crate::error::ErrorBody)))]
pub async fn job(
    State(app): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<axum::Json<Job>, ApiError> {
    let id = path_id(id)?;
    app.teach
        .job(&id)
        .map(axum::Json)
        .ok_or_else(|| ApiError::not_found("unknown_job", format!("no learn job `{id}`")))
}

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BindRequest {
    /// A learned motion's name.
    pub motion: String,
    /// A controllable proposition of the live scenario.
    pub proposition: String,
}

/// The proposition's behaviour tracks the learned motion from now on: the live session
/// switches to the rebound model in place (like a live spec edit: the robot, its object, the
/// stains and the clock carry on; the formula is not recompiled) and leaves teach mode.
#[utoipa::path(post, path = "/api/teach/bind", request_body = BindRequest, responses(
    (status = 200, body = Loaded),
    (status = 400, description = "unknown motion, unknown or uncontrollable proposition", body = crate::error::ErrorBody),
    (status = 401, description = "token required", body = crate::error::ErrorBody),
    (status = 413, description = "body too large", body = crate::error::ErrorBody),
    (status = 415, description = "not application/json", body = crate::error::ErrorBody),
    (status = 422, body = crate::error::ErrorBody)))]
pub async fn bind(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<BindRequest>,
) -> Result<axum::Json<Loaded>, ApiError> {
    let Some(motion) = app.teach.motion(&req.motion) else {
        let m = format!("no learned motion `{}`", req.motion);
        return Err(ApiError::bad_request("unknown_motion", m.clone())
            .with_details(vec![Detail::field("motion", m)]));
    };
    let cur = app.live.current();
    let model = cur.model.clone();
    let prop = req.proposition.clone();
    let rebound = tokio::task::spawn_blocking(move || {
        rtlplan_runtime::learned::bind_learned(&model, &prop, motion)
    })
    .await
    .map_err(|_| ApiError::internal("binding panicked"))?
    .map_err(|e| {
        let m = e.to_string();
        ApiError::bad_request("invalid_proposition", m.clone())
            .with_details(vec![Detail::field("proposition", m)])
    })?;
    let next = app.live.bind_model(rebound).await?;
    app.teach.mark_bound(&req.motion, &req.proposition);
    Ok(axum::Json(Loaded {
        generation: next.generation,
        description: next.description.clone(),
    }))
}
