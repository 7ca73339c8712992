//! `GET /api/scenarios`, `GET /api/scenarios/{name}`.

use axum::extract::Path;
use axum::extract::rejection::PathRejection;
use serde::Serialize;
use serde_json::Value;
use utoipa::ToSchema;

use crate::error::ApiError;
use crate::scenarios::{shipped, shipped_names, shipped_source};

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
    name: Result<Path<String>, PathRejection>,
) -> Result<axum::Json<ScenarioDetail>, ApiError> {
    let Path(name) = name?;
    let s = shipped(&name)?;
    let source = shipped_source(&name)?;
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
    }))
}
