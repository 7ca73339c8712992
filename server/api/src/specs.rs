//! Specification checking for `POST /api/specs/check` and edited-spec loads.
//!
//! Owns the request and report shapes and the server's compile options (its AP and time
//! limits, a job's budget). The pipeline itself is `rtlplan_runtime::compile` (parse, RTL
//! check, translation, Assumption-1 analysis, realizability), the same one the CLI, the
//! live loads and the batch runs use.

use rtlplan_automaton::{AutomatonJson, to_json};
use rtlplan_budget::Budget;
use rtlplan_logic::rtl::Signature;
use rtlplan_planner::{Analysis, Guarantees};
use rtlplan_runtime::compile::{
    CompileOptions, Diagnostics, SpecCheck, Where, check_spec, formula_where, signature,
};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::config::Limits;
use crate::error::{ApiError, Detail, Span};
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
    /// With `formula`: groups of uncontrollables of which the environment sets at most one
    /// at a time (e.g. `[["w", "x", "y", "z"]]`), an assumption of the game and of the
    /// Assumption-1 analysis (`assumption1.legal_env_only`), as a scenario's exclusive groups
    /// are. Not with `scenario_toml` (its uncontrollables' `group` declares them).
    #[serde(default)]
    pub exclusive: Vec<Vec<String>>,
    /// With `formula`: environment assumptions over the uncontrollables (e.g.
    /// `["G F !hot"]`): the game is played on `(∧ assume) -> formula`, as a scenario's
    /// `assume` makes its check and its runs do (`realizability.depends_on_assumptions`
    /// says whether the verdict rests on them). Not with `scenario_toml` (its `assume`
    /// declares them).
    #[serde(default)]
    pub assume: Vec<String>,
}

#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct Diagnostic {
    /// error | warning | note
    pub severity: String,
    pub code: String,
    pub message: String,
    /// The field the finding is about (`formula`, `scenario_toml.formula`,
    /// `scenario_toml.safety[2]`, ...); span, line and column are in the text of the request
    /// field (`formula`, or `scenario_toml`).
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
    /// For a `scenario_toml` check of an unrealizable specification: its counter-strategy as
    /// a timeline of that scenario (what `rtlplan check --counter-timeline` writes); null
    /// otherwise (a formula check has no scenario whose events could play it).
    pub counter_timeline: Option<CounterTimelineReport>,
}

/// Simulated seconds a reported counter timeline covers (its cycle repeated).
pub const COUNTER_HORIZON_S: f64 = 10.0;

/// The environment's counter-strategy as a timeline (`rtlplan_runtime::counter`).
#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct CounterTimelineReport {
    /// The timeline file, as `rtlplan run --events` and `POST /api/runs` read it.
    pub toml: String,
    pub events: usize,
    pub horizon_s: f64,
    /// Planner period: the counter-strategy's tick k is at k × period_s.
    pub period_s: f64,
    /// The σ_u word alone defeats every robot (whatever behaviour runs each tick).
    pub open_loop: bool,
    /// The timeline drives every proposition the word changes (no group clash).
    pub playable: bool,
    /// The counter-strategy needs feedback: the timeline holds no events and turns the
    /// session's live adversary on (`adversary = true`), which answers the robot's moves.
    pub live: bool,
    pub notes: Vec<String>,
}

impl CounterTimelineReport {
    pub fn of(scenario: &rtlplan_runtime::Scenario, guarantees: &Guarantees) -> Option<Self> {
        let ct =
            rtlplan_runtime::counter::counter_timeline(scenario, guarantees, COUNTER_HORIZON_S)?;
        Some(CounterTimelineReport {
            toml: ct.to_toml(scenario),
            events: ct.timeline.events.len(),
            horizon_s: ct.horizon_s,
            period_s: ct.period_s,
            open_loop: ct.open_loop,
            playable: ct.playable,
            live: ct.live,
            notes: ct.notes,
        })
    }
}

/// Check a request; `Err` only for limits, malformed requests and an exhausted `budget` (4xx),
/// never for a bad spec. A scenario's assumptions are part of its check, as of its runs.
pub fn check(
    req: &CheckRequest,
    limits: &Limits,
    budget: &Budget,
) -> Result<CheckReport, ApiError> {
    let scenario = match (&req.formula, &req.scenario_toml) {
        (Some(_), None) => None,
        (None, Some(t)) => Some(inline(t, limits)?),
        _ => {
            return Err(ApiError::invalid(
                "invalid_body",
                "give exactly one of `formula` (with `uncontrollable`/`controllable`) or `scenario_toml`",
            ));
        }
    };
    // A formula is located in itself; a scenario's formula in the scenario text, so the
    // findings' line, column and span are the TOML's (as `rtlplan check <file>` prints them).
    let (at, sig, assume, path) = match (&scenario, &req.formula) {
        (Some(s), _) => (
            formula_where(s),
            signature(s),
            s.assume.as_slice(),
            "scenario_toml.formula",
        ),
        (None, Some(f)) => (
            Where::text("formula", f),
            Signature {
                uncontrollable: req.uncontrollable.clone(),
                controllable: req.controllable.clone(),
            },
            &[][..],
            "formula",
        ),
        (None, None) => unreachable!("one of them, checked above"),
    };
    check_formula_limits(
        at.formula,
        sig.uncontrollable.len() + sig.controllable.len(),
        limits,
        path,
    )?;
    let groups = exclusive_groups(&req.exclusive, scenario.is_some(), &sig)?;
    let stated = assumptions(&req.assume, scenario.is_some(), &sig, limits)?;
    let assume = if scenario.is_some() {
        assume
    } else {
        &stated[..]
    };
    let opts = CompileOptions {
        // A scenario's exclusive groups are assumptions of its game, as in its runs.
        exclusive_groups: scenario.as_ref().map_or(groups, |s| s.exclusive_groups()),
        ..compile_options(req.allow_ltl, limits, budget)
    };
    let check = check_spec(at, &sig, assume, &opts)
        .map_err(|e| crate::jobs::exhausted("the spec check", &e))?;
    let mut out = report(at.formula, path, &check);
    if let (Some(s), Some(g)) = (&scenario, &out.realizability) {
        out.counter_timeline = CounterTimelineReport::of(s, g);
    }
    // A scenario's motions and safety sets too, as its compile builds them (a load or run of
    // this text would refuse them), each finding at its field of the file.
    if let Some(s) = &scenario
        && let Err(d) = rtlplan_runtime::compiled::check_motion_side(s)
    {
        out.ok = false;
        let located = d.items.iter().zip(diagnostics_of(&d, "scenario_toml"));
        out.diagnostics.extend(located.map(|(item, mut finding)| {
            if let Some(field) = &item.field {
                finding.path = format!("scenario_toml.{field}");
            }
            finding
        }));
    }
    Ok(out)
}

/// A request's exclusive groups over `sig` (`rtlplan_runtime::compile::check_exclusive_groups`),
/// or a 422 `invalid_exclusive` at `exclusive[i]`; none allowed beside a scenario (`scenario`),
/// which declares its own.
pub fn exclusive_groups(
    groups: &[Vec<String>],
    scenario: bool,
    sig: &Signature,
) -> Result<Vec<Vec<String>>, ApiError> {
    if groups.is_empty() {
        return Ok(Vec::new());
    }
    if scenario {
        let msg = "a scenario declares its exclusive groups (its uncontrollables' `group`); drop `exclusive`";
        return Err(ApiError::invalid("invalid_exclusive", msg)
            .with_details(vec![Detail::field("exclusive", msg)]));
    }
    let groups: Vec<Vec<String>> = groups
        .iter()
        .map(|g| g.iter().map(|n| n.trim().to_string()).collect())
        .collect();
    rtlplan_runtime::compile::check_exclusive_groups(&groups, sig).map_err(|(i, msg)| {
        ApiError::invalid("invalid_exclusive", msg.clone())
            .with_details(vec![Detail::field(format!("exclusive[{i}]"), msg)])
    })?;
    Ok(groups)
}

/// A request's assumptions over `sig`'s uncontrollables, parsed, or a 422 `invalid_assume` at
/// `assume[i]` (a syntax error, a proposition that is not an uncontrollable: assumptions may
/// only constrain the environment, as in a scenario file; the formula length limit); none
/// allowed beside a scenario (`scenario`), which states its own.
pub fn assumptions(
    texts: &[String],
    scenario: bool,
    sig: &Signature,
    limits: &Limits,
) -> Result<Vec<rtlplan_logic::Formula>, ApiError> {
    if texts.is_empty() {
        return Ok(Vec::new());
    }
    if scenario {
        let msg = "a scenario states its assumptions (its `assume`); drop `assume`";
        return Err(ApiError::invalid("invalid_assume", msg)
            .with_details(vec![Detail::field("assume", msg)]));
    }
    let bad = |i: usize, msg: String| {
        ApiError::invalid("invalid_assume", msg.clone())
            .with_details(vec![Detail::field(format!("assume[{i}]"), msg)])
    };
    let mut out = Vec::with_capacity(texts.len());
    for (i, text) in texts.iter().enumerate() {
        if text.len() > limits.max_formula_len {
            return Err(bad(
                i,
                format!(
                    "the assumption has {} bytes, at most {}",
                    text.len(),
                    limits.max_formula_len
                ),
            ));
        }
        let f = rtlplan_logic::parse(text).map_err(|e| {
            bad(
                i,
                format!(
                    "assumption: expected {}, found {} at byte {}",
                    e.expected, e.found, e.span.start
                ),
            )
        })?;
        if let Some(ap) = f
            .aps()
            .into_iter()
            .find(|ap| !sig.uncontrollable.iter().any(|u| u == ap))
        {
            return Err(bad(
                i,
                format!(
                    "the assumption uses `{ap}`, which is not an uncontrollable proposition (assumptions may only constrain the environment)"
                ),
            ));
        }
        out.push(f);
    }
    Ok(out)
}

/// The server's compile options: its AP and translation-time limits and a job's `budget`
/// (every compile the server runs: spec checks, live loads, scenario details, batch runs).
pub fn compile_options(allow_ltl: bool, limits: &Limits, budget: &Budget) -> CompileOptions {
    CompileOptions {
        allow_ltl,
        max_aps: limits.max_aps,
        translate_time: limits.translate_timeout,
        budget: budget.clone(),
        exclusive_groups: Vec::new(),
    }
}

/// The report shape of a compile's findings, each at `path`.
pub fn diagnostics_of(d: &Diagnostics, path: &str) -> Vec<Diagnostic> {
    d.items
        .iter()
        .map(|d| Diagnostic {
            severity: d.severity.into(),
            code: d.code.clone(),
            message: d.message.clone(),
            path: path.into(),
            span: d.span.as_ref().map(|s| Span {
                start: s.start,
                end: s.end,
            }),
            line: d.line,
            column: d.column,
            rendered: d.rendered.clone(),
        })
        .collect()
}

/// The report shape of a [`SpecCheck`] of `src` (spans and line/column as the check located
/// them: in the formula text, or in the scenario file around it; `path` naming the field).
pub fn report(src: &str, path: &str, check: &SpecCheck) -> CheckReport {
    let rtl = check.rtl.as_ref();
    let translated = match &check.translation {
        Some(Ok((aut, stats))) => Some((aut, stats)),
        _ => None,
    };
    let planned = match &check.planner {
        Some(Ok(p)) => Some(p),
        _ => None,
    };
    CheckReport {
        ok: check.ok(),
        rtl: rtl.is_some_and(|r| r.valid),
        strict: rtl.is_some_and(|r| r.strict),
        formula: src.to_string(),
        diagnostics: diagnostics_of(&check.diagnostics, path),
        assumption1: planned.map(|p| p.analysis.clone()),
        realizability: planned.map(|p| p.guarantees.clone()),
        automaton: translated.map(|(aut, _)| to_json(aut)),
        stats: translated.map(|(_, st)| TranslationStats {
            states: st.states,
            edges: st.edges,
            translate_ms: st.time.as_secs_f64() * 1e3,
        }),
        counter_timeline: None,
    }
}
