//! `POST /api/specs/check`: compile and validate a spec without touching the live session.

use crate::error::ApiError;
use crate::specs::{CheckReport, CheckRequest, check};
use crate::state::{ApiJson, AppState};
use axum::extract::State;

#[utoipa::path(post, path = "/api/specs/check", request_body = CheckRequest, responses((status = 400, description = "malformed JSON or query", body = crate::error::ErrorBody), (status = 401, description = "token required", body = crate::error::ErrorBody), (status = 413, description = "body too large", body = crate::error::ErrorBody), (status = 415, description = "not application/json", body = crate::error::ErrorBody),

    (status = 200, body = CheckReport),
    (status = 422, body = crate::error::ErrorBody)))]
pub async fn check_spec(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<CheckRequest>,
) -> Result<axum::Json<CheckReport>, ApiError> {
    let limits = app.config.limits.clone();
    let budget = limits.translate_timeout + std::time::Duration::from_secs(2);
    let job = tokio::task::spawn_blocking(move || check(&req, &limits));
    match tokio::time::timeout(budget, job).await {
        Ok(Ok(r)) => r.map(axum::Json),
        Ok(Err(_)) => Err(ApiError::invalid(
            "check_failed",
            "the checker panicked on this input",
        )),
        Err(_) => Err(ApiError::invalid(
            "translate_timeout",
            "checking took longer than the translation budget",
        )),
    }
}
