//! REST routes, one module per resource. Handlers parse, call the owning module, and map
//! results to JSON; none holds logic of its own.

pub mod assets;
pub mod automata;
pub mod health;
pub mod robot;
pub mod runs;
pub mod scenarios;
pub mod session;
pub mod specs;
pub mod sweeps;
pub mod teach;

use crate::error::ApiError;

/// Run a submit (run or sweep) off the async workers, inside the runtime (validation parses
/// scenario files; the submit spawns its driver task); a panic is the body's fault.
pub async fn submit_blocking(
    f: impl FnOnce() -> Result<String, ApiError> + Send + 'static,
) -> Result<String, ApiError> {
    tokio::task::spawn_blocking(move || {
        let rt = tokio::runtime::Handle::current();
        let _g = rt.enter();
        f()
    })
    .await
    .map_err(|_| {
        ApiError::invalid(
            "invalid_body",
            "the request validator panicked on this input",
        )
    })?
}
