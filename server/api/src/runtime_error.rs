//! Runtime errors (scenario files, timelines, compilation) as client-facing [`ApiError`]s.
//!
//! Owns the mapping only: a located file error becomes a 422 whose detail carries the
//! field path and line/column; a specification or block refusal a 422 with the message; a
//! compile that ran out of its budget the budget's error (see `jobs`).

use rtlplan_runtime::Error;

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
        Error::Spec(m) => ApiError::invalid("invalid_spec", m.clone()),
        Error::Compile(d) => ApiError::invalid("invalid_spec", e.to_string()).with_details(
            d.errors()
                .map(|d| Detail {
                    path: format!("{field_prefix}.formula"),
                    span: d.span.as_ref().map(|s| crate::error::Span {
                        start: s.start,
                        end: s.end,
                    }),
                    line: d.line,
                    column: d.column,
                    message: format!("[{}] {}", d.code, d.message),
                })
                .collect(),
        ),
        Error::Exhausted(x) => crate::jobs::exhausted("the compile", x),
        Error::Block { block, message } => {
            ApiError::invalid("invalid_scenario", format!("{block}: {message}"))
        }
    }
}

pub fn to_api(e: &Error) -> ApiError {
    to_api_in(e, "scenario")
}
