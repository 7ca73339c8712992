//! `POST /api/automata/hoa`: HOA v1 text in, the GUI's `AutomatonJson` out, with the planner's
//! analysis and realizability over a partition (issue 14: an uploaded automaton goes through
//! the one pipeline, `rtlplan_runtime::compile::check_automaton`, as a job under the server's
//! limits and budget, with its located diagnostics).
//!
//! Owns the request limits (body size, state count), the partition (query or the live
//! scenario's) and the mapping of a HOA reader error to a positioned 422. Parsing is
//! `rtlplan_automaton::hoa`'s, the planner stage the runtime's; this file re-implements none of
//! it.

use axum::body::Bytes;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::{HeaderMap, header};
use rtlplan_automaton::{AutomatonJson, HoaError, parse_hoa, to_json};
use rtlplan_logic::rtl::Signature;
use rtlplan_planner::{Analysis, Guarantees};
use rtlplan_runtime::compile::{
    CompileOptions, Where, check_automaton, check_exclusive_groups, parse_exclusive_groups,
};
use serde::{Deserialize, Serialize};

use crate::error::{ApiError, Detail, Span};
use crate::specs::{Diagnostic, compile_options, diagnostics_of};
use crate::state::AppState;

/// Byte range of the character at 1-based (`line`, `column`) of `src` (columns in characters).
pub fn span_at(src: &str, line: usize, column: usize) -> Span {
    let mut off = 0usize;
    for (i, l) in src.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            let start = off
                + l.char_indices()
                    .nth(column.saturating_sub(1))
                    .map_or(l.trim_end_matches('\n').len(), |(b, _)| b);
            let end = src[start..]
                .chars()
                .next()
                .filter(|c| *c != '\n')
                .map_or(start, |c| start + c.len_utf8());
            return Span { start, end };
        }
        off += l.len();
    }
    Span {
        start: src.len(),
        end: src.len(),
    }
}

fn hoa_error(src: &str, e: &HoaError) -> ApiError {
    ApiError::invalid("invalid_hoa", e.to_string()).with_details(vec![Detail {
        path: "body".into(),
        span: Some(span_at(src, e.line, e.column)),
        line: Some(e.line),
        column: Some(e.column),
        message: e.message.clone(),
    }])
}

/// The largest state number `src` could make the reader allocate: every standalone decimal
/// literal outside strings and comments (an over-approximation: AP counts, acceptance sets and
/// labels' AP indices are small). Lets a 20-byte `States: 999999` be refused before parsing.
fn largest_literal(src: &str) -> Option<(u64, usize, usize)> {
    let b = src.as_bytes();
    let (mut i, mut line, mut line_start) = (0usize, 1usize, 0usize);
    let mut best: Option<(u64, usize, usize)> = None;
    while i < b.len() {
        match b[i] {
            b'\n' => {
                line += 1;
                line_start = i + 1;
                i += 1;
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    if i < b.len() && b[i] == b'\n' {
                        line += 1;
                        line_start = i + 1;
                    }
                    i += 1;
                }
                i += 1;
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i < b.len() && !(b[i] == b'*' && b.get(i + 1) == Some(&b'/')) {
                    if b[i] == b'\n' {
                        line += 1;
                        line_start = i + 1;
                    }
                    i += 1;
                }
                i += 2;
            }
            c if c.is_ascii_digit() => {
                let start = i;
                let glued = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
                let mut v: u64 = 0;
                while i < b.len() && b[i].is_ascii_digit() {
                    v = v.saturating_mul(10).saturating_add(u64::from(b[i] - b'0'));
                    i += 1;
                }
                if !glued && best.is_none_or(|(m, _, _)| v > m) {
                    let col = src[line_start..start].chars().count() + 1;
                    best = Some((v, line, col));
                }
            }
            _ => i += 1,
        }
    }
    best
}

/// Parse `src` as HOA and convert it, within the server's state limit (the reader's checks
/// of [`from_hoa`], without the planner stage).
#[cfg(test)]
fn hoa_to_json(src: &str, max_states: usize) -> Result<AutomatonJson, ApiError> {
    Ok(to_json(&read_hoa(src, max_states)?))
}

/// Refuse a text that names a state number past `max_states` before reading it, then read it
/// (422 `too_many_states` / `invalid_hoa` at the line and column).
fn read_hoa(src: &str, max_states: usize) -> Result<rtlplan_automaton::Automaton, ApiError> {
    if let Some((v, line, column)) = largest_literal(src)
        && v >= max_states as u64
    {
        let m = format!("number {v} is not below this server's limit of {max_states} states");
        return Err(
            ApiError::invalid("too_many_states", m.clone()).with_details(vec![Detail {
                path: "body".into(),
                span: Some(span_at(src, line, column)),
                line: Some(line),
                column: Some(column),
                message: m,
            }]),
        );
    }
    let aut = parse_hoa(src).map_err(|e| hoa_error(src, &e))?;
    if aut.num_states() > max_states {
        let m = format!(
            "{} states; at most {max_states} are allowed",
            aut.num_states()
        );
        return Err(ApiError::invalid("too_many_states", m.clone())
            .with_details(vec![Detail::field("body", m)]));
    }
    Ok(aut)
}

/// `?uncontrollable=a,b&controllable=c,d&exclusive=a,b;c,d`: the partition to analyse the
/// automaton over, and groups of uncontrollables the environment sets at most one of at a
/// time (groups separated by `;`, members by `,`).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoaQuery {
    pub uncontrollable: Option<String>,
    pub controllable: Option<String>,
    pub exclusive: Option<String>,
}

/// The upload's report: the automaton as the GUI draws it and, over a partition, the
/// planner's findings, Assumption-1 analysis and realizability (as `POST /api/specs/check`
/// reports them); without a partition just the automaton.
#[derive(Serialize)]
pub struct HoaReport {
    #[serde(flatten)]
    pub automaton: AutomatonJson,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub diagnostics: Vec<Diagnostic>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub assumption1: Option<Analysis>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub realizability: Option<Guarantees>,
}

/// The partition of an upload: the query's, else the live scenario's when it declares every
/// proposition of the automaton (restricted to them), else none.
fn partition(
    q: &HoaQuery,
    aut: &rtlplan_automaton::Automaton,
    live: &rtlplan_runtime::Scenario,
) -> Option<Signature> {
    let list = |s: &Option<String>| -> Vec<String> {
        s.as_deref()
            .unwrap_or("")
            .split(',')
            .map(str::trim)
            .filter(|x| !x.is_empty())
            .map(String::from)
            .collect()
    };
    if q.uncontrollable.is_some() || q.controllable.is_some() {
        return Some(Signature {
            uncontrollable: list(&q.uncontrollable),
            controllable: list(&q.controllable),
        });
    }
    let has = |n: &String| aut.aps.contains(n);
    let u: Vec<String> = live
        .uncontrollable
        .iter()
        .map(|x| x.name.clone())
        .filter(has)
        .collect();
    let c: Vec<String> = live
        .controllable
        .iter()
        .map(|x| x.name.clone())
        .filter(has)
        .collect();
    (u.len() + c.len() == aut.aps.len()).then_some(Signature {
        uncontrollable: u,
        controllable: c,
    })
}

/// The exclusive groups of an upload: the query's (checked over the partition; 422
/// `invalid_exclusive` at `exclusive` without a partition or with a bad member), else with
/// the live scenario's partition its groups (restricted to the automaton's propositions by
/// the model), else none.
fn upload_groups(
    q: &HoaQuery,
    sig: Option<&Signature>,
    live: &rtlplan_runtime::Scenario,
) -> Result<Vec<Vec<String>>, ApiError> {
    let given = parse_exclusive_groups(q.exclusive.as_deref());
    let queried = q.uncontrollable.is_some() || q.controllable.is_some();
    match sig {
        _ if given.is_empty() => Ok(if sig.is_some() && !queried {
            live.exclusive_groups()
        } else {
            Vec::new()
        }),
        None => {
            let msg = "`exclusive` needs a partition (`uncontrollable` and `controllable`)";
            Err(ApiError::invalid("invalid_exclusive", msg)
                .with_details(vec![Detail::field("exclusive", msg)]))
        }
        Some(sig) => {
            check_exclusive_groups(&given, sig).map_err(|(i, msg)| {
                ApiError::invalid("invalid_exclusive", msg.clone())
                    .with_details(vec![Detail::field(format!("exclusive[{i}]"), msg)])
            })?;
            Ok(given)
        }
    }
}

/// HOA v1 text (state-based Büchi, explicit labels) → `AutomatonJson`, plus over a partition
/// (`?uncontrollable=&controllable=`, or the live scenario's when it declares every AP) the
/// planner's `diagnostics`, `assumption1` and `realizability`; 422 `invalid_hoa` with the line,
/// column and byte span of the first error. Runs as a job (the server's time and memory
/// budget, its job limits, `max_aps`).
#[utoipa::path(post, path = "/api/automata/hoa",
    request_body(content = String, content_type = "text/plain", description = "HOA v1 text"),
    params(
        ("uncontrollable" = Option<String>, Query, description = "comma-separated uncontrollable propositions (with `controllable`: the partition the planner analyses the automaton over)"),
        ("controllable" = Option<String>, Query, description = "comma-separated controllable propositions"),
        ("exclusive" = Option<String>, Query, description = "groups of uncontrollables the environment sets at most one of at a time: members comma-separated, groups separated by `;` (an assumption of the game and the analysis; needs the partition)")),
    responses(
        (status = 200, description = "the automaton as the GUI draws it, with the planner's report over a partition", body = Object),
        (status = 400, description = "body is not UTF-8, or a malformed query", body = crate::error::ErrorBody),
        (status = 401, description = "token required", body = crate::error::ErrorBody),
        (status = 413, description = "body too large", body = crate::error::ErrorBody),
        (status = 415, description = "not text/plain", body = crate::error::ErrorBody),
        (status = 422, description = "invalid HOA, too many states or propositions, or the budget ran out", body = crate::error::ErrorBody),
        (status = 429, description = "too many jobs", body = crate::error::ErrorBody)))]
pub async fn from_hoa(
    State(app): State<AppState>,
    client: crate::jobs::Client,
    q: Result<Query<HoaQuery>, QueryRejection>,
    headers: HeaderMap,
    body: Result<Bytes, axum::extract::rejection::BytesRejection>,
) -> Result<axum::Json<HoaReport>, ApiError> {
    let Query(q) = q.map_err(|e| ApiError::bad_request("invalid_query", e.body_text()))?;
    let ctype = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    let mime = ctype.split(';').next().unwrap_or("").trim();
    if !mime.eq_ignore_ascii_case("text/plain") {
        return Err(ApiError::new(
            axum::http::StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported_media_type",
            format!("expected `Content-Type: text/plain` (HOA text), got `{ctype}`"),
        ));
    }
    let body = body.map_err(|r| {
        let status = if r.status().is_server_error() {
            axum::http::StatusCode::BAD_REQUEST
        } else {
            r.status()
        };
        let code = if status == axum::http::StatusCode::PAYLOAD_TOO_LARGE {
            "body_too_large"
        } else {
            "invalid_body"
        };
        ApiError::new(status, code, r.body_text())
    })?;
    let text = String::from_utf8(body.to_vec()).map_err(|e| {
        ApiError::bad_request("invalid_body", format!("the body is not UTF-8: {e}"))
    })?;
    let limits = app.config.limits.clone();
    let live = app.live.current().scenario.clone();
    app.jobs
        .run(
            client,
            "automaton check",
            limits.job_timeout,
            limits.job_memory_bytes,
            move |budget| {
                let aut = read_hoa(&text, limits.max_hoa_states)?;
                let sig = partition(&q, &aut, &live);
                let groups = upload_groups(&q, sig.as_ref(), &live)?;
                let opts = CompileOptions {
                    exclusive_groups: groups,
                    ..compile_options(false, &limits, budget)
                };
                let check = check_automaton(Where::text("body", &text), sig.as_ref(), &opts)
                    .map_err(|e| crate::jobs::exhausted("the automaton check", &e))?;
                if let Some(d) = check.diagnostics.errors().find(|d| d.code == "limit") {
                    return Err(
                        ApiError::invalid("too_many_propositions", d.message.clone())
                            .with_details(vec![Detail::field("body", d.message.clone())]),
                    );
                }
                let planned = check.planner.as_ref().and_then(|p| p.as_ref().ok());
                Ok(HoaReport {
                    automaton: to_json(&aut),
                    diagnostics: diagnostics_of(&check.diagnostics, "body"),
                    assumption1: planned.map(|p| p.analysis.clone()),
                    realizability: planned.map(|p| p.guarantees.clone()),
                })
            },
        )
        .await
        .map(axum::Json)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: &str = "HOA: v1\nStates: 2\nStart: 0\nAP: 1 \"a\"\nacc-name: Buchi\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0 {0}\n[0] 1\nState: 1\n[t] 0\n--END--\n";

    #[test]
    fn spans_point_at_the_character() {
        let s = "ab\ncdé f\n";
        assert_eq!(span_at(s, 1, 1), Span { start: 0, end: 1 });
        assert_eq!(span_at(s, 2, 3), Span { start: 5, end: 7 });
        assert_eq!(span_at(s, 2, 5), Span { start: 8, end: 9 });
        // Past the end of a line: an empty span at its end; past the text: at the end.
        assert_eq!(span_at(s, 1, 9), Span { start: 2, end: 2 });
        assert_eq!(span_at(s, 7, 1), Span { start: 10, end: 10 });
    }

    #[test]
    fn converts_and_refuses_with_positions() {
        let j = hoa_to_json(TWO, 100).unwrap();
        let v = serde_json::to_value(&j).unwrap();
        assert_eq!(v["states"].as_array().unwrap().len(), 2);
        let bad = TWO.replace("[0] 1", "[0 & ] 1");
        let e = hoa_to_json(&bad, 100).unwrap_err();
        assert_eq!(e.body.code, "invalid_hoa");
        let d = &e.body.details[0];
        assert_eq!(d.line, Some(9));
        let sp = d.span.unwrap();
        assert_eq!(&bad[..sp.start].matches('\n').count(), &8);
        // A huge declared count is refused before parsing; comments and strings do not count.
        let big = TWO.replace("States: 2", "States: 999999");
        let e = hoa_to_json(&big, 100).unwrap_err();
        assert_eq!(e.body.code, "too_many_states");
        assert_eq!(e.body.details[0].line, Some(2));
        let commented = TWO.replace("AP: 1 \"a\"", "AP: 1 \"a12345\" /* 99999 */");
        assert!(hoa_to_json(&commented, 100).is_ok());
        assert_eq!(
            hoa_to_json(TWO, 2).unwrap_err().body.code,
            "too_many_states"
        );
    }
}
