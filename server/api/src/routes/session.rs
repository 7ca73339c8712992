//! The live session: `GET /api/session`, `POST /api/session/load`, `POST /api/session/commands`,
//! `POST /api/session/counter-strategy` (restart it playing the environment's counter-strategy,
//! issue 12).

use axum::extract::State;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::ToSchema;

use crate::error::{ApiError, Detail};
use crate::scenarios::{check_formula_limits, resolve_scenario};
use crate::specs::{Diagnostic, compile_options, report};
use crate::state::{ApiJson, AppState};
use crate::wire::{Command, SessionState, session_state};
use rtlplan_runtime::compile::{CompileOptions, Where, check_spec, compile, from_check, signature};

#[derive(Serialize, ToSchema)]
pub struct SessionView {
    #[serde(flatten)]
    pub state: SessionState,
    #[schema(value_type = Object)]
    pub description: Value,
}

#[utoipa::path(get, path = "/api/session", responses((status = 200, body = SessionView), (status = 503, body = crate::error::ErrorBody)))]
pub async fn get(State(app): State<AppState>) -> Result<axum::Json<SessionView>, ApiError> {
    let latest = app.live.latest();
    let Some(p) = latest.published else {
        return Err(ApiError::unavailable(
            "starting",
            "the live session has not published a frame yet",
        ));
    };
    let cur = app.live.current();
    let cur = if cur.generation == p.generation {
        cur
    } else {
        app.live.current()
    };
    Ok(axum::Json(SessionView {
        state: session_state(&p, &cur.scenario.name, &cur.names),
        description: cur.description.clone(),
    }))
}

/// One of: a shipped scenario, a scenario file, or a new formula for the live scenario.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LoadRequest {
    pub scenario: Option<String>,
    pub scenario_toml: Option<String>,
    pub formula: Option<String>,
    pub seed: Option<u64>,
}

#[derive(Serialize, ToSchema)]
pub struct Loaded {
    pub generation: u64,
    #[schema(value_type = Object)]
    pub description: Value,
}

fn spec_error(diags: Vec<Diagnostic>) -> ApiError {
    let details = diags
        .iter()
        .filter(|d| d.severity == "error")
        .map(|d| Detail {
            path: d.path.clone(),
            span: d.span,
            line: d.line,
            column: d.column,
            message: format!("[{}] {}", d.code, d.message),
        })
        .collect();
    ApiError::invalid(
        "invalid_spec",
        "the specification does not compile; the live session is unchanged",
    )
    .with_details(details)
}

#[utoipa::path(post, path = "/api/session/load", request_body = LoadRequest, responses((status = 400, description = "malformed JSON or query", body = crate::error::ErrorBody), (status = 401, description = "token required", body = crate::error::ErrorBody), (status = 413, description = "body too large", body = crate::error::ErrorBody), (status = 415, description = "not application/json", body = crate::error::ErrorBody),

    (status = 200, body = Loaded), (status = 404, body = crate::error::ErrorBody), (status = 422, body = crate::error::ErrorBody)))]
pub async fn load(
    State(app): State<AppState>,
    client: crate::jobs::Client,
    ApiJson(req): ApiJson<LoadRequest>,
) -> Result<axum::Json<Loaded>, ApiError> {
    let limits = app.config.limits.clone();
    let cur = app.live.current();
    let seed = req.seed.unwrap_or(cur.seed);
    let (time, bytes) = (limits.job_timeout, limits.job_memory_bytes);
    // One compile (`rtlplan_runtime::compile`, under the server's limits and a job's
    // budget): the check that is reported is the one whose automaton runs.
    let model = match (&req.scenario, &req.scenario_toml, &req.formula) {
        (None, None, Some(f)) => {
            let mut s = (*cur.scenario).clone();
            let sig = signature(&s);
            check_formula_limits(
                f,
                sig.uncontrollable.len() + sig.controllable.len(),
                &limits,
                "formula",
            )?;
            let src = f.clone();
            app.jobs
                .run(client, "spec check", time, bytes, move |budget| {
                    let opts = CompileOptions {
                        exclusive_groups: s.exclusive_groups(),
                        ..compile_options(false, &limits, budget)
                    };
                    // The live scenario's assumptions and groups stay: they are part of its game.
                    let check = check_spec(Where::text("formula", &src), &sig, &s.assume, &opts)
                        .map_err(|e| crate::jobs::exhausted("the spec check", &e))?;
                    if !check.ok() {
                        return Err(spec_error(report(&src, "formula", &check).diagnostics));
                    }
                    if let Ok(parsed) = &check.parsed {
                        s.formula = parsed.clone();
                    }
                    s.formula_text = src;
                    s.formula_at = (0, 1, 1);
                    from_check(&s, check)
                        .map_err(|d| crate::runtime_error::diagnostics_to_api(&d, "formula"))
                })
                .await?
        }
        (n, t, None) => {
            let (n, t) = (n.clone(), t.clone());
            app.jobs
                .run(client, "scenario compile", time, bytes, move |budget| {
                    let s = resolve_scenario(n.as_deref(), t.as_deref(), &limits)?;
                    let field = if t.is_some() {
                        "scenario_toml"
                    } else {
                        "scenario"
                    };
                    compile(&s, &compile_options(false, &limits, budget))
                        .map_err(|d| crate::runtime_error::diagnostics_to_api(&d, field))
                })
                .await?
        }
        _ => {
            return Err(ApiError::invalid(
                "invalid_body",
                "give exactly one of `scenario`, `scenario_toml` or `formula`",
            ));
        }
    };
    // In the live session's world (a spec edit, a scenario with the same scene) the session
    // switches in place and keeps the robot, its object and the stains; else a fresh one.
    let cur = app.live.load_model(model, seed).await?;
    Ok(axum::Json(Loaded {
        generation: cur.generation,
        description: cur.description.clone(),
    }))
}

#[derive(Serialize, ToSchema)]
pub struct Applied {
    pub applied: bool,
    pub sim_time_s: f64,
}

#[utoipa::path(post, path = "/api/session/commands", request_body = Command, responses((status = 400, description = "malformed JSON or query", body = crate::error::ErrorBody), (status = 401, description = "token required", body = crate::error::ErrorBody), (status = 413, description = "body too large", body = crate::error::ErrorBody), (status = 415, description = "not application/json", body = crate::error::ErrorBody),

    (status = 200, body = Applied), (status = 409, body = crate::error::ErrorBody), (status = 422, body = crate::error::ErrorBody)))]
pub async fn command(
    State(app): State<AppState>,
    ApiJson(cmd): ApiJson<Command>,
) -> Result<axum::Json<Applied>, ApiError> {
    let ack = app.live.command(&cmd).await?;
    Ok(axum::Json(Applied {
        applied: ack.ok,
        sim_time_s: ack.sim_time_s,
    }))
}

/// `POST /api/session/counter-strategy`: how long the counter-strategy plays.
#[derive(Clone, Debug, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CounterRequest {
    /// Simulated seconds of the timeline (its cycle repeated), default 60, at most 600.
    pub horizon_s: Option<f64>,
}

#[derive(Serialize, ToSchema)]
pub struct CounterPlayed {
    /// The restarted session's generation.
    pub generation: u64,
    /// Events scheduled, over `horizon_s` simulated seconds from t = 0.
    pub events: usize,
    pub horizon_s: f64,
    /// The σ_u word alone defeats every robot, so the run violates the specification.
    pub open_loop: bool,
    /// The timeline drives every proposition the counter-strategy changes.
    pub playable: bool,
    /// The counter-strategy needs feedback: the session's live adversary plays it (no
    /// events; it answers the robot's moves each planner tick).
    pub live: bool,
    pub notes: Vec<String>,
    /// How the environment wins.
    pub story: String,
}

/// Restart the live scenario (same compiled model and seed, t = 0) with the environment's
/// counter-strategy scheduled as a timeline (`rtlplan_runtime::counter`), so the user watches
/// the violation. 409 when the specification has no counter-strategy (realizable or unknown).
#[utoipa::path(post, path = "/api/session/counter-strategy", request_body = CounterRequest, responses((status = 400, description = "malformed JSON or query", body = crate::error::ErrorBody), (status = 401, description = "token required", body = crate::error::ErrorBody), (status = 413, description = "body too large", body = crate::error::ErrorBody), (status = 415, description = "not application/json", body = crate::error::ErrorBody),

    (status = 200, body = CounterPlayed), (status = 409, body = crate::error::ErrorBody), (status = 422, body = crate::error::ErrorBody)))]
pub async fn counter_strategy(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<CounterRequest>,
) -> Result<axum::Json<CounterPlayed>, ApiError> {
    let horizon_s = req.horizon_s.unwrap_or(60.0);
    if !(horizon_s.is_finite() && horizon_s > 0.0 && horizon_s <= 600.0) {
        return Err(ApiError::invalid(
            "invalid_horizon",
            format!("horizon_s must be within (0, 600] s, got {horizon_s}"),
        ));
    }
    let cur = app.live.current();
    let g = &cur.model.guarantees;
    let Some(ct) = rtlplan_runtime::counter::counter_timeline(&cur.scenario, g, horizon_s) else {
        return Err(ApiError::conflict(
            "no_counter_strategy",
            format!(
                "`{}` is {}: the environment has no winning strategy to play",
                cur.scenario.name,
                g.verdict.as_str()
            ),
        ));
    };
    let events = ct.timeline.events.len();
    let now = app
        .live
        .replace_model_scheduled(cur.model.clone(), cur.seed, ct.timeline)
        .await?;
    Ok(axum::Json(CounterPlayed {
        generation: now.generation,
        events,
        horizon_s: ct.horizon_s,
        open_loop: ct.open_loop,
        playable: ct.playable,
        live: ct.live,
        notes: ct.notes,
        story: ct.story,
    }))
}
