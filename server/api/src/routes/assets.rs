//! The browser app (web/dist) embedded in the binary, with SPA fallback to `index.html`,
//! and a placeholder page when the binary was built without the front end.

use axum::http::{StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};
use rust_embed::Embed;

use crate::error::ApiError;

#[derive(Embed)]
#[folder = "../../web/dist/"]
#[allow_missing = true]
struct Assets;

const PLACEHOLDER: &str = "<!doctype html><html><head><meta charset=\"utf-8\"><title>rtlplan</title></head><body>\
<h1>rtlplan server</h1><p>The dashboard's front end is not built into this binary \
(<code>web/dist</code> was missing at build time). Build it with <code>npm ci && npm run build</code> in \
<code>web/</code> and rebuild, or use the API: <a href=\"/api/openapi.json\">/api/openapi.json</a>, \
<a href=\"/api/health\">/api/health</a>.</p></body></html>";

fn content_type(path: &str) -> &'static str {
    match path.rsplit('.').next().unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "json" | "map" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "ico" => "image/x-icon",
        "wasm" => "application/wasm",
        "woff2" => "font/woff2",
        "txt" => "text/plain; charset=utf-8",
        "urdf" | "xml" => "application/xml",
        _ => "application/octet-stream",
    }
}

fn serve(path: &str) -> Option<Response> {
    let file = Assets::get(path)?;
    let cache = if path.starts_with("assets/") {
        "public, max-age=31536000, immutable"
    } else {
        "no-cache"
    };
    Some(
        (
            [
                (header::CONTENT_TYPE, content_type(path)),
                (header::CACHE_CONTROL, cache),
            ],
            file.data.into_owned(),
        )
            .into_response(),
    )
}

/// Fallback for every path no route matched.
pub async fn fallback(uri: Uri) -> Response {
    let path = uri.path().trim_start_matches('/');
    if path.starts_with("api/") || path == "api" || path == "ws" {
        return ApiError::not_found(
            "no_such_endpoint",
            format!("no endpoint `{}`; see /api/openapi.json", uri.path()),
        )
        .into_response();
    }
    if let Some(r) = serve(if path.is_empty() { "index.html" } else { path }) {
        return r;
    }
    // A path with an extension is a missing asset; anything else is a client-side route.
    if path.rsplit('/').next().is_some_and(|l| l.contains('.')) {
        return (StatusCode::NOT_FOUND, "not found").into_response();
    }
    serve("index.html").unwrap_or_else(|| {
        (
            [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
            PLACEHOLDER,
        )
            .into_response()
    })
}
