//! The token: when one is in force, every API request and WebSocket upgrade needs it.
//!
//! Owns the middleware, the constant-time comparison and [`generate_token`], the random token
//! a server bound to anything but loopback makes for itself when `RTLPLAN_TOKEN` is unset
//! (Jupyter's convention: printed once at start-up in the dashboard URL). Reads need it too: the
//! live frames, stored runs and traces are the user's. Only the dashboard's own files (the page
//! must load to pick the token up from its URL) and the liveness probe stay public. The token
//! comes as `Authorization: Bearer <token>` or, where a client cannot set headers (a browser
//! WebSocket, a download link, Foxglove), as the `token` query parameter.

use axum::extract::{Query, Request, State};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use serde::Deserialize;

use crate::error::ApiError;
use crate::state::AppState;

/// 32 random bytes from the OS (`/dev/urandom`) as 64 hex digits.
pub fn generate_token() -> std::io::Result<String> {
    use std::io::Read;
    let mut bytes = [0u8; 32];
    std::fs::File::open("/dev/urandom")?.read_exact(&mut bytes)?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// True when no token is configured, or `given` equals it (constant time).
pub fn token_matches(expected: Option<&str>, given: Option<&str>) -> bool {
    let Some(expected) = expected else {
        return true;
    };
    let Some(given) = given else { return false };
    let (a, b) = (expected.as_bytes(), given.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// Paths that need no token even when one is in force.
fn is_public(path: &str) -> bool {
    let guarded = path.starts_with("/api/") || path == "/ws" || path == "/foxglove";
    !guarded || path == "/api/health"
}

#[derive(Deserialize)]
struct TokenQuery {
    token: Option<String>,
}

pub async fn require_token(State(app): State<AppState>, req: Request, next: Next) -> Response {
    let Some(expected) = app.config.token.as_deref() else {
        return next.run(req).await;
    };
    if !is_public(req.uri().path()) {
        let header = req
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        let query = Query::<TokenQuery>::try_from_uri(req.uri())
            .ok()
            .and_then(|Query(q)| q.token);
        let given = header.or(query.as_deref());
        if !token_matches(Some(expected), given) {
            return ApiError::unauthorized().into_response();
        }
    }
    next.run(req).await
}

#[cfg(test)]
mod tests {
    use super::{generate_token, is_public, token_matches};

    #[test]
    fn only_the_page_and_the_probe_are_public() {
        for p in [
            "/",
            "/index.html",
            "/assets/main.js",
            "/api/health",
            "/apis",
        ] {
            assert!(is_public(p), "{p}");
        }
        for p in [
            "/api/session",
            "/api/runs/x/trace",
            "/api/openapi.json",
            "/ws",
            "/foxglove",
        ] {
            assert!(!is_public(p), "{p}");
        }
    }

    #[test]
    fn generated_tokens_are_long_hex_and_differ() {
        let (a, b) = (generate_token().unwrap(), generate_token().unwrap());
        assert_eq!(a.len(), 64);
        assert!(a.bytes().all(|c| c.is_ascii_hexdigit()), "{a}");
        assert_ne!(a, b);
    }

    #[test]
    fn token_comparison() {
        assert!(token_matches(None, None));
        assert!(token_matches(None, Some("x")));
        assert!(!token_matches(Some("s3cret"), None));
        assert!(!token_matches(Some("s3cret"), Some("s3cre")));
        assert!(!token_matches(Some("s3cret"), Some("s3creT")));
        assert!(token_matches(Some("s3cret"), Some("s3cret")));
    }
}
