//! What a specification argument names: a scenario file, a shipped scenario, or (otherwise)
//! a formula / automaton file the command reads itself.
//!
//! Owns the rule only, shared by `check`, `translate` and `plan` so the command line takes
//! what the server takes: a path ending in `.toml` is a scenario file; a shipped scenario's
//! name (`whiteboard`, `mannequin`, `cooking`) is that scenario, from the copy in the binary.
//! Must not: read formulas or automata (each command does), compile anything.

use rtlplan_runtime::Scenario;

/// `Some(scenario)` when `arg` names one, `None` when it is something else; `Err` when it
/// names a scenario that cannot be read or is invalid (located message).
pub fn scenario(arg: &str) -> Result<Option<Scenario>, String> {
    if arg.ends_with(".toml") {
        return Scenario::load(std::path::Path::new(arg))
            .map(Some)
            .map_err(|e| e.to_string());
    }
    if rtlplan_runtime::shipped::scenario_names().contains(&arg) {
        return Scenario::shipped(arg).map(Some).map_err(|e| e.to_string());
    }
    Ok(None)
}
