//! The server's one error type: every failure a client can see, as `{code, message, details}`.
//!
//! Owns [`ApiError`] and its HTTP mapping. Handlers return `Result<_, ApiError>`; nothing here
//! knows about routes or the session. `code` is stable and machine-readable, `message` is for
//! humans, `details` points at the offending input (field path, byte span, line/column).

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

/// A byte range into a text field (formula, scenario file).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, ToSchema)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

/// Where in the request a problem is, and what it is.
#[derive(Clone, Debug, PartialEq, Serialize, ToSchema)]
pub struct Detail {
    /// JSON field path of the offending input, e.g. `formula` or `events[2].at_s`.
    pub path: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub span: Option<Span>,
    /// 1-based line and column inside the field's text (0 when unknown).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
    pub message: String,
}

impl Detail {
    pub fn field(path: impl Into<String>, message: impl Into<String>) -> Detail {
        Detail {
            path: path.into(),
            span: None,
            line: None,
            column: None,
            message: message.into(),
        }
    }
}

/// The JSON body of every error response.
#[derive(Clone, Debug, PartialEq, Serialize, ToSchema)]
pub struct ErrorBody {
    pub code: String,
    pub message: String,
    pub details: Vec<Detail>,
}

/// An error with its HTTP status; converts into the JSON response.
#[derive(Clone, Debug, PartialEq)]
pub struct ApiError {
    pub status: StatusCode,
    pub body: ErrorBody,
}

impl ApiError {
    pub fn new(status: StatusCode, code: &str, message: impl Into<String>) -> ApiError {
        ApiError {
            status,
            body: ErrorBody {
                code: code.to_string(),
                message: message.into(),
                details: Vec::new(),
            },
        }
    }

    pub fn with_details(mut self, details: Vec<Detail>) -> ApiError {
        self.body.details = details;
        self
    }

    pub fn bad_request(code: &str, message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::BAD_REQUEST, code, message)
    }

    pub fn invalid(code: &str, message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, code, message)
    }

    pub fn not_found(code: &str, message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::NOT_FOUND, code, message)
    }

    pub fn conflict(code: &str, message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::CONFLICT, code, message)
    }

    pub fn unauthorized() -> ApiError {
        ApiError::new(
            StatusCode::UNAUTHORIZED,
            "unauthorized",
            "this server requires its token (`Authorization: Bearer <token>` or `?token=<token>`): open the dashboard with the URL the server printed at start-up, or use RTLPLAN_TOKEN",
        )
    }

    pub fn too_many(code: &str, message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::TOO_MANY_REQUESTS, code, message)
    }

    pub fn unavailable(code: &str, message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::SERVICE_UNAVAILABLE, code, message)
    }

    /// A failure on our side (disk full, a worker died); never for client input.
    pub fn internal(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", message)
    }
}

impl std::fmt::Display for ApiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {}: {}",
            self.status.as_u16(),
            self.body.code,
            self.body.message
        )
    }
}

impl std::error::Error for ApiError {}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.status, axum::Json(self.body)).into_response()
    }
}

/// Axum's JSON/query/path extractor rejections, in our shape (400/413/415/422 as axum decides).
impl From<axum::extract::rejection::JsonRejection> for ApiError {
    fn from(r: axum::extract::rejection::JsonRejection) -> ApiError {
        let status = r.status();
        let status = if status.is_server_error() {
            StatusCode::BAD_REQUEST
        } else {
            status
        };
        let code = match status {
            StatusCode::PAYLOAD_TOO_LARGE => "body_too_large",
            StatusCode::UNSUPPORTED_MEDIA_TYPE => "unsupported_media_type",
            StatusCode::UNPROCESSABLE_ENTITY => "invalid_body",
            _ => "malformed_json",
        };
        ApiError::new(status, code, r.body_text())
    }
}

impl From<axum::extract::rejection::QueryRejection> for ApiError {
    fn from(r: axum::extract::rejection::QueryRejection) -> ApiError {
        ApiError::bad_request("invalid_query", r.body_text())
    }
}

impl From<axum::extract::rejection::PathRejection> for ApiError {
    fn from(r: axum::extract::rejection::PathRejection) -> ApiError {
        ApiError::bad_request("invalid_path", r.body_text())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_shape_has_code_message_details() {
        let e = ApiError::invalid("spec_parse_error", "bad").with_details(vec![Detail {
            path: "formula".into(),
            span: Some(Span { start: 2, end: 3 }),
            line: Some(1),
            column: Some(3),
            message: "expected a formula".into(),
        }]);
        assert_eq!(e.status, StatusCode::UNPROCESSABLE_ENTITY);
        let v = serde_json::to_value(&e.body).unwrap();
        assert_eq!(v["code"], "spec_parse_error");
        assert_eq!(v["details"][0]["span"]["start"], 2);
        assert_eq!(v["details"][0]["column"], 3);
        let plain = serde_json::to_value(Detail::field("seed", "must be an integer")).unwrap();
        assert!(
            plain.get("span").is_none(),
            "absent spans are omitted: {plain}"
        );
    }
}
