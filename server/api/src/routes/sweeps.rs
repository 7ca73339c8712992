//! Sweeps: `POST /api/sweeps`, `GET /api/sweeps`, `GET/DELETE /api/sweeps/{id}`, and the
//! per-run lines `GET /api/sweeps/{id}/runs`.

use axum::extract::rejection::PathRejection;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};

use crate::batch::RunAccepted;
use crate::error::ApiError;
use crate::routes::submit_blocking;
use crate::state::{ApiJson, AppState};
use crate::sweeps::{SweepRequest, SweepView};

fn unknown(id: &str) -> ApiError {
    ApiError::not_found("unknown_sweep", format!("no sweep with id `{id}`"))
}

fn sweep_id(p: Result<Path<String>, PathRejection>) -> Result<String, ApiError> {
    let Path(id) = p?;
    Ok(id)
}

/// Start a sweep: one scenario over a seed range, the same body `rtlplan sweep` takes on its
/// command line (`duration_s` is `--duration`, `events` a shipped timeline name or a list).
#[utoipa::path(post, path = "/api/sweeps", request_body = SweepRequest, responses((status = 400, description = "malformed JSON", body = crate::error::ErrorBody), (status = 401, description = "token required", body = crate::error::ErrorBody), (status = 413, description = "body too large", body = crate::error::ErrorBody), (status = 415, description = "not application/json", body = crate::error::ErrorBody),
    (status = 202, body = RunAccepted), (status = 404, body = crate::error::ErrorBody),
    (status = 422, body = crate::error::ErrorBody),
    (status = 503, description = "`queue_unreachable`: the server's queue (`serve --queue`) does not answer; nothing stored", body = crate::error::ErrorBody)))]
pub async fn submit(
    State(app): State<AppState>,
    ApiJson(raw): ApiJson<serde_json::Value>,
) -> Result<Response, ApiError> {
    let req: SweepRequest = serde_json::from_value(raw.clone())
        .map_err(|e| ApiError::invalid("invalid_body", e.to_string()))?;
    let sweeps = app.sweeps.clone();
    let id = submit_blocking(move || sweeps.submit(req, raw)).await?;
    Ok((StatusCode::ACCEPTED, axum::Json(RunAccepted { id })).into_response())
}

#[utoipa::path(get, path = "/api/sweeps", responses((status = 200, description = "every sweep, newest first, without statistics", body = Object)))]
pub async fn list(State(app): State<AppState>) -> Response {
    axum::Json(app.sweeps.list()).into_response()
}

/// Status, progress (done/total, runs per second, ETA) and the statistics of the runs so far.
#[utoipa::path(get, path = "/api/sweeps/{id}", params(("id" = String, Path)), responses(
    (status = 200, body = SweepView), (status = 404, body = crate::error::ErrorBody)))]
pub async fn get(
    State(app): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<axum::Json<SweepView>, ApiError> {
    let id = sweep_id(id)?;
    let sweeps = app.sweeps.clone();
    let i = id.clone();
    tokio::task::spawn_blocking(move || sweeps.get(&i))
        .await
        .map_err(|_| ApiError::internal("sweep statistics panicked"))?
        .map(axum::Json)
        .ok_or_else(|| unknown(&id))
}

/// Every finished run of the sweep (seed, verdict, margins, reach times, ...), by seed.
#[utoipa::path(get, path = "/api/sweeps/{id}/runs", params(("id" = String, Path)), responses(
    (status = 200, description = "one object per finished run, sorted by seed", body = Object), (status = 404, body = crate::error::ErrorBody)))]
pub async fn runs(
    State(app): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let id = sweep_id(id)?;
    app.sweeps
        .runs_of(&id)
        .map(|r| axum::Json(r).into_response())
        .ok_or_else(|| unknown(&id))
}

/// Cancel (if queued or running) and delete a sweep; the worst runs it stored stay.
#[utoipa::path(delete, path = "/api/sweeps/{id}", params(("id" = String, Path)), responses((status = 401, description = "token required", body = crate::error::ErrorBody),
    (status = 204), (status = 404, body = crate::error::ErrorBody)))]
pub async fn delete(
    State(app): State<AppState>,
    id: Result<Path<String>, PathRejection>,
) -> Result<StatusCode, ApiError> {
    let id = sweep_id(id)?;
    if app.sweeps.delete(&id)? {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(unknown(&id))
    }
}
