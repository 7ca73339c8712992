//! `GET /api/scenarios`, `GET /api/scenarios/{name}` (with the compiled scenario's description).

use std::sync::Arc;

use axum::extract::rejection::PathRejection;
use axum::extract::{Path, State};
use rtlplan_runtime::Scenario;
use rtlplan_runtime::compile::compile;
use serde::Serialize;
use serde_json::Value;
use utoipa::ToSchema;

use crate::error::ApiError;
use crate::scenarios::{shipped, shipped_names, shipped_source};
use crate::state::AppState;

#[derive(Serialize, ToSchema)]
pub struct ScenarioInfo {
    pub name: String,
    pub description: String,
    pub formula: String,
}

#[derive(Serialize, ToSchema)]
pub struct ScenarioDetail {
    pub name: String,
    pub description: String,
    pub formula: String,
    /// The scenario file text.
    pub source: String,
    /// Its propositions: `{name, kind, source|behaviour}`.
    #[schema(value_type = Object)]
    pub propositions: Value,
    /// The runtime's `Description` of the compiled scenario (automaton, scene, behaviours,
    /// safety sets, rates): what `hello` carries for the live session.
    /// (`description` above is the scenario file's one-line text.)
    #[schema(value_type = Object)]
    pub compiled: Value,
}

#[utoipa::path(get, path = "/api/scenarios", responses((status = 200, body = Vec<ScenarioInfo>)))]
pub async fn list() -> axum::Json<Vec<ScenarioInfo>> {
    let out = tokio::task::spawn_blocking(|| {
        shipped_names()
            .into_iter()
            .filter_map(|n| shipped(&n).ok())
            .map(|s| ScenarioInfo {
                name: s.name.clone(),
                description: s.description.clone(),
                formula: s.formula_text.clone(),
            })
            .collect::<Vec<_>>()
    })
    .await
    .unwrap_or_default();
    axum::Json(out)
}

#[utoipa::path(get, path = "/api/scenarios/{name}", params(("name" = String, Path)),
    responses((status = 200, body = ScenarioDetail), (status = 404, body = crate::error::ErrorBody)))]
pub async fn get(
    State(app): State<AppState>,
    name: Result<Path<String>, PathRejection>,
) -> Result<axum::Json<ScenarioDetail>, ApiError> {
    let Path(name) = name?;
    let (s, source, description) = tokio::task::spawn_blocking(move || {
        let s = shipped(&name)?;
        let source = shipped_source(&name)?;
        let description = describe_shipped(&app, &s)?;
        Ok::<_, ApiError>((s, source, description))
    })
    .await
    .map_err(|_| ApiError::internal("the scenario compiler panicked"))??;
    let mut props: Vec<Value> = s
        .uncontrollable
        .iter()
        .map(|u| serde_json::json!({"name": u.name, "kind": "uncontrollable", "source": u.source, "group": u.group}))
        .collect();
    props.extend(
        s.controllable
            .iter()
            .map(|b| serde_json::json!({"name": b.name, "kind": "controllable"})),
    );
    Ok(axum::Json(ScenarioDetail {
        name: s.name.clone(),
        description: s.description.clone(),
        formula: s.formula_text.clone(),
        source,
        propositions: Value::Array(props),
        compiled: (*description).clone(),
    }))
}

/// The description of a shipped scenario, compiled on first use and kept (they never change
/// while the server runs).
fn describe_shipped(app: &AppState, s: &Scenario) -> Result<Arc<Value>, ApiError> {
    let cached = app
        .descriptions
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .get(&s.name)
        .cloned();
    if let Some(d) = cached {
        return Ok(d);
    }
    // Compiled as every server compile is: the server's limits, a job's budget.
    let limits = &app.config.limits;
    let budget = rtlplan_budget::Budget::new(limits.job_timeout, limits.job_memory_bytes);
    let model = compile(s, &crate::specs::compile_options(false, limits, &budget))
        .map_err(|d| crate::runtime_error::diagnostics_to_api(&d, "scenario"))?;
    let d = Arc::new(
        serde_json::to_value(rtlplan_runtime::session::describe(&model))
            .map_err(|e| ApiError::internal(format!("description of `{}`: {e}", s.name)))?,
    );
    app.descriptions
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .insert(s.name.clone(), d.clone());
    Ok(d)
}
