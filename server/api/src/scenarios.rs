//! Shipped scenarios and user-supplied scenario files, as the server resolves them.
//!
//! Owns name validation (no path tricks: `[a-z0-9_]` only), the shipped scenarios (embedded
//! in the binary by the runtime, `rtlplan_runtime::shipped`), and the size limits on inline
//! scenario text. Parsing itself is the runtime's (`Scenario::shipped`, `parse_inline`, which
//! lets a client's scenario name only the embedded motions, never a server file).

use rtlplan_runtime::Scenario;

use crate::config::Limits;
use crate::error::{ApiError, Detail};
use crate::runtime_error::to_api_in;

pub fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

/// Names of the shipped scenarios (embedded in the binary), sorted.
pub fn shipped_names() -> Vec<String> {
    let mut names: Vec<String> = rtlplan_runtime::shipped::scenario_names()
        .into_iter()
        .filter(|n| valid_name(n))
        .map(String::from)
        .collect();
    names.sort();
    names
}

pub fn shipped(name: &str) -> Result<Scenario, ApiError> {
    if !valid_name(name) || rtlplan_runtime::shipped::scenario_source(name).is_none() {
        return Err(ApiError::not_found(
            "unknown_scenario",
            format!("no shipped scenario named `{name}`"),
        )
        .with_details(vec![Detail::field(
            "scenario",
            format!("known: {}", shipped_names().join(", ")),
        )]));
    }
    Scenario::shipped(name).map_err(|e| to_api_in(&e, "scenario"))
}

pub fn shipped_source(name: &str) -> Result<String, ApiError> {
    shipped(name)?;
    rtlplan_runtime::shipped::scenario_source(name)
        .map(String::from)
        .ok_or_else(|| {
            ApiError::not_found("unknown_scenario", format!("no shipped scenario `{name}`"))
        })
}

/// Parse inline scenario text from a client; its motion fields may name only the shipped
/// (embedded) motions, never a file on the server.
pub fn inline(src: &str, limits: &Limits) -> Result<Scenario, ApiError> {
    if src.len() > limits.max_body_bytes {
        return Err(ApiError::invalid("too_large", "scenario text too large"));
    }
    let s =
        Scenario::parse_inline(src, "scenario_toml").map_err(|e| to_api_in(&e, "scenario_toml"))?;
    check_formula_limits(
        &s.formula_text,
        s.uncontrollable.len() + s.controllable.len(),
        limits,
        "scenario_toml",
    )?;
    Ok(s)
}

pub fn check_formula_limits(
    formula: &str,
    n_aps: usize,
    limits: &Limits,
    path: &str,
) -> Result<(), ApiError> {
    if formula.len() > limits.max_formula_len {
        let m = format!(
            "the formula has {} bytes; at most {} are allowed",
            formula.len(),
            limits.max_formula_len
        );
        return Err(ApiError::invalid("formula_too_long", m.clone())
            .with_details(vec![Detail::field(path, m)]));
    }
    if n_aps > limits.max_aps {
        let m = format!(
            "{n_aps} propositions; at most {} are allowed",
            limits.max_aps
        );
        return Err(ApiError::invalid("too_many_propositions", m.clone())
            .with_details(vec![Detail::field(path, m)]));
    }
    Ok(())
}

/// Exactly one of a shipped name or inline text.
pub fn resolve_scenario(
    name: Option<&str>,
    toml: Option<&str>,
    limits: &Limits,
) -> Result<Scenario, ApiError> {
    match (name, toml) {
        (Some(n), None) => shipped(n),
        (None, Some(t)) => inline(t, limits),
        _ => Err(ApiError::invalid(
            "invalid_body",
            "give exactly one of `scenario` (a shipped name) or `scenario_toml`",
        )
        .with_details(vec![Detail::field(
            "scenario",
            "exactly one of scenario / scenario_toml",
        )])),
    }
}
