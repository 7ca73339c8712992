//! Runtime errors (scenario files, timelines, compilation) as client-facing [`ApiError`]s.
//!
//! Owns the mapping only: a located file error becomes a 422 whose detail carries the
//! field path and line/column; a failed compile a 422 whose details are its located
//! diagnostics; a block refusal a 422 with the message; a compile that ran out of its
//! budget the budget's error (see `jobs`).

use rtlplan_runtime::Error;
use rtlplan_runtime::compile::Diagnostics;

use crate::error::{ApiError, Detail};

/// `field_prefix` names the request field that held the file text (`scenario_toml`, `events`).
pub fn to_api_in(e: &Error, field_prefix: &str) -> ApiError {
    match e {
        Error::File(l) => {
            let path = if l.field.is_empty() {
                field_prefix.to_string()
            } else {
                format!("{field_prefix}.{}", l.field)
            };
            ApiError::invalid("invalid_scenario", e.to_string()).with_details(vec![Detail {
                path,
                span: None,
                line: (l.line > 0).then_some(l.line),
                column: (l.col > 0).then_some(l.col),
                message: l.message.clone(),
            }])
        }
        Error::Io { path, message } => {
            ApiError::invalid("unreadable_file", format!("{path}: {message}"))
        }
        Error::Compile(d) => diagnostics_to_api(d, field_prefix),
        Error::Exhausted(x) => crate::jobs::exhausted("the compile", x),
        Error::Block { block, message } => {
            ApiError::invalid("invalid_scenario", format!("{block}: {message}"))
        }
    }
}

/// A failed compile's findings as a 422 `invalid_spec`, one detail per error at the field
/// it is about (`scenario_toml.formula`, `scenario_toml.safety[4]`) with the line and column
/// in that request field's text; a compile stopped at its budget is the budget's error.
pub fn diagnostics_to_api(d: &Diagnostics, field_prefix: &str) -> ApiError {
    if let Some(x) = &d.exhausted {
        return crate::jobs::exhausted("the compile", x);
    }
    ApiError::invalid("invalid_spec", d.to_string()).with_details(
        d.errors()
            .map(|d| Detail {
                path: match &d.field {
                    Some(f) => format!("{field_prefix}.{f}"),
                    None => field_prefix.to_string(),
                },
                span: d.span.as_ref().map(|s| crate::error::Span {
                    start: s.start,
                    end: s.end,
                }),
                line: d.line,
                column: d.column,
                message: format!("[{}] {}", d.code, d.message),
            })
            .collect(),
    )
}

pub fn to_api(e: &Error) -> ApiError {
    to_api_in(e, "scenario")
}
