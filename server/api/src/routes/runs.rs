//! Batch runs: `POST /api/runs`, `GET /api/runs`, `GET/DELETE /api/runs/{id}`, traces.

use axum::extract::rejection::{PathRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use utoipa::{IntoParams, ToSchema};

use crate::batch::{RunAccepted, RunRequest};
use crate::error::ApiError;
use crate::routes::submit_blocking;
use crate::state::{ApiJson, AppState};
use crate::store::{RunRecord, RunStatus, TraceFormat};

#[utoipa::path(post, path = "/api/runs", request_body = RunRequest, responses((status = 400, description = "malformed JSON or query", body = crate::error::ErrorBody), (status = 401, description = "token required", body = crate::error::ErrorBody), (status = 413, description = "body too large", body = crate::error::ErrorBody), (status = 415, description = "not application/json", body = crate::error::ErrorBody),

    (status = 202, body = RunAccepted), (status = 404, body = crate::error::ErrorBody),
    (status = 422, body = crate::error::ErrorBody), (status = 429, body = crate::error::ErrorBody)))]
pub async fn submit(
    State(app): State<AppState>,
    ApiJson(raw): ApiJson<serde_json::Value>,
) -> Result<Response, ApiError> {
    let req: RunRequest = serde_json::from_value(raw.clone())
        .map_err(|e| ApiError::invalid("invalid_body", e.to_string()))?;
    let runs = app.runs.clone();
    let id = submit_blocking(move || runs.submit(req, raw)).await?;
    Ok((StatusCode::ACCEPTED, axum::Json(RunAccepted { id })).into_response())
}

#[utoipa::path(get, path = "/api/runs", responses((status = 200, body = Vec<RunRecord>)))]
pub async fn list(State(app): State<AppState>) -> axum::Json<Vec<RunRecord>> {
    axum::Json(app.runs.list())
}

fn run_id(p: Result<Path<String>, PathRejection>) -> Result<String, ApiError> {
    let Path(id) = p?;
    Ok(id)
}

fn unknown(id: &str) -> ApiError {
    ApiError::not_found("unknown_run", format!("no run with id `{id}`"))
}

#[utoipa::path(get, path = "/api/runs/{id}", params(("id" = String, Path)), responses(
    (status = 200, body = RunRecord), (status = 404, body = crate::error::ErrorBody)))]
pub async fn get(
    State(app): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<axum::Json<RunRecord>, ApiError> {
    let id = run_id(id)?;
    app.runs
        .get(&id)
        .map(axum::Json)
        .ok_or_else(|| unknown(&id))
}

#[derive(Deserialize, IntoParams, ToSchema)]
pub struct TraceQuery {
    /// csv (default), json, or mcap (the run as Foxglove channels: README, docs/protocol.md)
    pub format: Option<String>,
}

#[utoipa::path(get, path = "/api/runs/{id}/trace", params(("id" = String, Path), TraceQuery), responses(
    (status = 200, description = "the trace: CSV, JSON rows, or the MCAP file", content(
        (String = "text/csv"), (Object = "application/json"), (Vec<u8> = "application/octet-stream"))),
    (status = 400, body = crate::error::ErrorBody),
    (status = 404, body = crate::error::ErrorBody), (status = 409, body = crate::error::ErrorBody)))]
pub async fn trace(
    State(app): State<AppState>,
    id: Result<Path<String>, PathRejection>,
    q: Result<Query<TraceQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let id = run_id(id)?;
    let Query(q) = q?;
    let (format, ctype) = match q.format.as_deref() {
        None | Some("csv") => (TraceFormat::Csv, "text/csv"),
        Some("json") => (TraceFormat::Json, "application/json"),
        Some("mcap") => (TraceFormat::Mcap, "application/octet-stream"),
        Some(other) => {
            return Err(ApiError::bad_request(
                "invalid_query",
                format!("format `{other}`: expected csv, json or mcap"),
            ));
        }
    };
    let r = app.runs.get(&id).ok_or_else(|| unknown(&id))?;
    if r.status != RunStatus::Done {
        return Err(ApiError::conflict(
            "not_finished",
            format!("run `{id}` is {:?}; traces exist once it is done", r.status),
        ));
    }
    let path = app.runs.store().trace_path(&id, format);
    let bytes = tokio::task::spawn_blocking(move || std::fs::read(path))
        .await
        .map_err(|_| ApiError::internal("trace reader panicked"))?
        .map_err(|e| {
            if format == TraceFormat::Mcap && e.kind() == std::io::ErrorKind::NotFound {
                ApiError::not_found(
                    "no_mcap",
                    format!("run `{id}` was stored before MCAP recordings; run it again"),
                )
            } else {
                ApiError::internal(format!("trace of `{id}` unreadable: {e}"))
            }
        })?;
    if format == TraceFormat::Mcap {
        let disposition = format!("attachment; filename=\"{id}.mcap\"");
        return Ok((
            [
                (header::CONTENT_TYPE, ctype.to_string()),
                (header::CONTENT_DISPOSITION, disposition),
            ],
            bytes,
        )
            .into_response());
    }
    Ok(([(header::CONTENT_TYPE, ctype)], bytes).into_response())
}

#[utoipa::path(delete, path = "/api/runs/{id}", params(("id" = String, Path)), responses((status = 401, description = "token required", body = crate::error::ErrorBody),
    (status = 204), (status = 404, body = crate::error::ErrorBody)))]
pub async fn delete(
    State(app): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<StatusCode, ApiError> {
    let id = run_id(id)?;
    if app.runs.delete(&id)? {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(unknown(&id))
    }
}
