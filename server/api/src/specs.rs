//! Specification checking for `POST /api/specs/check` and edited-spec loads.
//!
//! Owns the composition: parse with spans (`rtlplan_logic`), RTL check against the declared
//! partition, translation (`rtlplan_automaton`, with the server's AP and time limits), the
//! planner's Assumption-1 analysis (`rtlplan_planner`), and the report shape. Re-implements
//! none of them.

use std::time::Instant;

use rtlplan_automaton::{AutomatonJson, TranslateOptions, to_json, translate_with_stats};
use rtlplan_budget::Budget;
use rtlplan_logic::parse_spanned;
use rtlplan_logic::rtl::{self, CheckOptions, Severity, Signature};
use rtlplan_planner::{
    Analysis, Guarantees, PlannerModel, SolveOptions, analyze_within, guarantee,
};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::config::Limits;
use crate::error::{ApiError, Span};
use crate::scenarios::{check_formula_limits, inline};

/// `POST /api/specs/check`: a formula with its partition, or a whole scenario file.
#[derive(Clone, Debug, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CheckRequest {
    pub formula: Option<String>,
    #[serde(default)]
    pub uncontrollable: Vec<String>,
    #[serde(default)]
    pub controllable: Vec<String>,
    pub scenario_toml: Option<String>,
    /// Accept general LTL (with warnings) instead of requiring the RTL grammar.
    #[serde(default)]
    pub allow_ltl: bool,
}

#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct Diagnostic {
    /// error | warning | note
    pub severity: String,
    pub code: String,
    pub message: String,
    /// Request field the span points into (`formula`, or `scenario_toml`).
    pub path: String,
    pub span: Option<Span>,
    pub line: Option<usize>,
    pub column: Option<usize>,
    /// The message with the source line and carets.
    pub rendered: String,
}

#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct TranslationStats {
    pub states: usize,
    pub edges: usize,
    pub translate_ms: f64,
}

#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct CheckReport {
    /// Parses, is RTL (or allowed LTL), translates.
    pub ok: bool,
    pub rtl: bool,
    /// In the paper's grammar as written (no extension notes).
    pub strict: bool,
    pub formula: String,
    pub diagnostics: Vec<Diagnostic>,
    /// The planner's Assumption-1 analysis; null when the formula did not translate.
    #[schema(value_type = Object)]
    pub assumption1: Option<Analysis>,
    /// Realizability (issue 12): verdict, winning region, counter-strategy;
    /// null when the formula did not translate.
    #[schema(value_type = Object)]
    pub realizability: Option<Guarantees>,
    #[schema(value_type = Object)]
    pub automaton: Option<AutomatonJson>,
    pub stats: Option<TranslationStats>,
}

fn diag(
    severity: &str,
    code: &str,
    message: String,
    path: &str,
    src: &str,
    base: usize,
    span: Option<std::ops::Range<usize>>,
) -> Diagnostic {
    let rendered = match &span {
        Some(s) => format!(
            "{severity}[{code}]: {message}\n{}",
            rtlplan_logic::caret_lines(src, s)
        ),
        None => format!("{severity}[{code}]: {message}"),
    };
    let (line, column) = match &span {
        Some(s) => {
            let (l, c) = line_col(src, s.start);
            (Some(l), Some(c))
        }
        None => (None, None),
    };
    Diagnostic {
        severity: severity.into(),
        code: code.into(),
        message,
        path: path.into(),
        span: span.map(|s| Span {
            start: s.start + base,
            end: s.end + base,
        }),
        line,
        column,
        rendered,
    }
}

/// Check a request; `Err` only for limits, malformed requests and an exhausted `budget` (4xx),
/// never for a bad spec.
pub fn check(
    req: &CheckRequest,
    limits: &Limits,
    budget: &Budget,
) -> Result<CheckReport, ApiError> {
    let (formula, sig, path) = match (&req.formula, &req.scenario_toml) {
        (Some(f), None) => {
            let sig = Signature {
                uncontrollable: req.uncontrollable.clone(),
                controllable: req.controllable.clone(),
            };
            (f.clone(), sig, "formula")
        }
        (None, Some(t)) => {
            let s = inline(t, limits)?;
            let sig = Signature {
                uncontrollable: s.uncontrollable.iter().map(|u| u.name.clone()).collect(),
                controllable: s.controllable.iter().map(|b| b.name.clone()).collect(),
            };
            (s.formula_text.clone(), sig, "scenario_toml.formula")
        }
        _ => {
            return Err(ApiError::invalid(
                "invalid_body",
                "give exactly one of `formula` (with `uncontrollable`/`controllable`) or `scenario_toml`",
            ));
        }
    };
    check_formula_limits(
        &formula,
        sig.uncontrollable.len() + sig.controllable.len(),
        limits,
        path,
    )?;
    check_formula(&formula, &sig, req.allow_ltl, limits, path, budget)
}

/// The full report for one formula over a partition, or the budget's error when `budget` ran
/// out (checked between the passes and inside the analysis; the translation gets the time
/// left as its own budget).
pub fn check_formula(
    src: &str,
    sig: &Signature,
    allow_ltl: bool,
    limits: &Limits,
    path: &str,
    budget: &Budget,
) -> Result<CheckReport, ApiError> {
    let spent = |e: rtlplan_budget::Exhausted| crate::jobs::exhausted("the spec check", &e);
    let mut report = CheckReport {
        ok: false,
        rtl: false,
        strict: false,
        formula: src.to_string(),
        diagnostics: Vec::new(),
        assumption1: None,
        realizability: None,
        automaton: None,
        stats: None,
    };
    let (f, spans) = match parse_spanned(src) {
        Ok(x) => x,
        Err(e) => {
            report.diagnostics.push(diag(
                "error",
                "syntax",
                format!("expected {}, found {}", e.expected, e.found),
                path,
                src,
                0,
                Some(e.span.clone()),
            ));
            return Ok(report);
        }
    };
    let rtl_report = rtl::check_spanned(
        &f,
        &spans,
        sig,
        &CheckOptions {
            allow_general_ltl: allow_ltl,
        },
    );
    report.rtl = rtl_report.valid;
    report.strict = rtl_report.strict;
    for d in &rtl_report.diagnostics {
        let sev = match d.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Note => "note",
        };
        report.diagnostics.push(diag(
            sev,
            d.code.as_str(),
            d.message.clone(),
            path,
            src,
            0,
            d.span.clone(),
        ));
    }
    if !rtl_report.valid {
        return Ok(report);
    }
    let mut aps: Vec<String> = sig
        .uncontrollable
        .iter()
        .chain(&sig.controllable)
        .cloned()
        .collect();
    aps.dedup();
    budget.check().map_err(spent)?;
    let opts = TranslateOptions {
        aps: Some(aps),
        max_aps: limits.max_aps.min(rtlplan_automaton::MAX_APS),
        time_budget: budget.remaining().map_or(limits.translate_timeout, |r| {
            r.min(limits.translate_timeout)
        }),
        ..TranslateOptions::default()
    };
    let t0 = Instant::now();
    // The parsed formula, as the runtime translates it (the translator rewrites it first).
    let aut = match translate_with_stats(&f, &opts) {
        Ok((aut, _)) => aut,
        Err(e) => {
            report.diagnostics.push(diag(
                "error",
                "translation",
                e.to_string(),
                path,
                src,
                0,
                None,
            ));
            return Ok(report);
        }
    };
    let translate_ms = t0.elapsed().as_secs_f64() * 1e3;
    report.stats = Some(TranslationStats {
        states: aut.num_states(),
        edges: aut.num_edges(),
        translate_ms,
    });
    report.automaton = Some(to_json(&aut));
    let u: Vec<&str> = sig.uncontrollable.iter().map(String::as_str).collect();
    let c: Vec<&str> = sig.controllable.iter().map(String::as_str).collect();
    match PlannerModel::new(aut, &u, &c) {
        Ok(mut model) => {
            budget.check().map_err(spent)?;
            let a = analyze_within(&model, budget).map_err(spent)?;
            let solve = SolveOptions {
                budget: budget.clone(),
                ..SolveOptions::default()
            };
            let (g, _) = guarantee(&mut model, &|| None, &solve);
            budget.check().map_err(spent)?;
            if g.verdict != rtlplan_planner::Verdict::Realizable {
                let why = g
                    .counter_strategy
                    .as_ref()
                    .map_or(String::new(), |p| format!(": {}", p.story));
                report.diagnostics.push(diag(
                    "warning",
                    "realizability",
                    format!("the specification is {}{why}", g.verdict.as_str()),
                    path,
                    src,
                    0,
                    None,
                ));
            }
            report.realizability = Some(g);
            if !a.assumption1 {
                report.diagnostics.push(diag(
                    "warning",
                    "assumption1",
                    format!(
                        "Assumption 1 fails in {} (state, σ_u) pairs: the planner can deadlock",
                        a.violations.len()
                    ),
                    path,
                    src,
                    0,
                    None,
                ));
            }
            report.assumption1 = Some(a);
            report.ok = true;
        }
        Err(e) => {
            report
                .diagnostics
                .push(diag("error", "planner", e.to_string(), path, src, 0, None))
        }
    }
    Ok(report)
}

/// 1-based line and column (in characters) of byte offset `off` of `src`.
pub fn line_col(src: &str, off: usize) -> (usize, usize) {
    let mut off = off.min(src.len());
    while !src.is_char_boundary(off) {
        off -= 1;
    }
    let before = &src[..off];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}
