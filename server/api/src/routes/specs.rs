//! `POST /api/specs/check`: compile and validate a spec without touching the live session.

use crate::error::ApiError;
use crate::jobs::Client;
use crate::specs::{CheckReport, CheckRequest, check};
use crate::state::{ApiJson, AppState};
use axum::extract::State;

#[utoipa::path(post, path = "/api/specs/check", request_body = CheckRequest, responses((status = 400, description = "malformed JSON or query", body = crate::error::ErrorBody), (status = 401, description = "token required", body = crate::error::ErrorBody), (status = 413, description = "body too large", body = crate::error::ErrorBody), (status = 415, description = "not application/json", body = crate::error::ErrorBody),

    (status = 200, body = CheckReport),
    (status = 422, body = crate::error::ErrorBody)))]
pub async fn check_spec(
    State(app): State<AppState>,
    client: Client,
    ApiJson(req): ApiJson<CheckRequest>,
) -> Result<axum::Json<CheckReport>, ApiError> {
    let limits = app.config.limits.clone();
    let (time, bytes) = (limits.job_timeout, limits.job_memory_bytes);
    app.jobs
        .run(client, "spec check", time, bytes, move |budget| {
            check(&req, &limits, budget)
        })
        .await
        .map(axum::Json)
}
