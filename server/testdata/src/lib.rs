//! Where tests and benches find the authors' reference data, and what they do without it.
//!
//! Owns: the location of the data folder (`<repo>/../shared/data`, or the directory named by
//! `RTLPLAN_SHARED_DATA`) and the absent-data policy. The data may not be redistributed (its
//! repositories carry no licence), so a fresh clone does not have it:
//! - outside CI, a test that needs it skips: [`path`] writes one visible line
//!   `SKIPPED <test name>: ...` straight to stderr (not captured by the test harness, so
//!   `cargo test` shows it) and returns `None`; the test returns early;
//! - under `CI=true` (or `CI=1`) its absence is an error: [`path`] panics with the location it
//!   looked at, so CI cannot go green by skipping.
//!
//! The folder counts as absent when the data directory itself does not exist. A file missing
//! inside a present folder is never a skip: [`path`] panics, the data set is incomplete.
//!
//! `RTLPLAN_SHARED_DATA=<dir>` points at the data elsewhere (a git worktree whose parent has no
//! `shared/`), or hides it (`RTLPLAN_SHARED_DATA=/nonexistent`) to check the skip and the CI
//! failure.
//!
//! Must not: read or parse the data (each test owns its format), depend on anything, or be a
//! normal dependency of a product crate.

use std::io::Write;
use std::path::PathBuf;

/// The environment variable that overrides the data folder's location.
pub const ENV_DIR: &str = "RTLPLAN_SHARED_DATA";

/// The data folder this build looks at: `$RTLPLAN_SHARED_DATA` if set and non-empty, else
/// `<repo>/../shared/data`. It may not exist.
pub fn root() -> PathBuf {
    match std::env::var_os(ENV_DIR) {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        // This crate sits at <repo>/server/testdata.
        _ => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"),
    }
}

/// Whether the absent data is an error here: `CI` is `true` or `1`.
pub fn under_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v.eq_ignore_ascii_case("true") || v == "1")
}

/// `<data folder>/<rel>` (e.g. `"automata/mannequin.hoa"`, `"demos"`) if the data is present.
///
/// Data absent: outside CI, writes `SKIPPED <test>: ...` to stderr and returns `None` (the
/// caller returns early); under CI, panics. Data present but `rel` missing: panics.
pub fn path(rel: &str) -> Option<PathBuf> {
    let root = root();
    if !root.is_dir() {
        let why = format!(
            "the authors' reference data is absent (looked for {} for `{rel}`; set {ENV_DIR}=<dir> \
             to point at it)",
            root.display()
        );
        if under_ci() {
            panic!("{why}; CI=true needs it");
        }
        let test = std::thread::current()
            .name()
            .map_or_else(|| "test".to_string(), str::to_string);
        // Straight to the process's stderr, in one write: the harness captures only
        // print!/eprint!, so this line shows in `cargo test` output.
        let line = format!("SKIPPED {test}: {why}\n");
        let _ = std::io::stderr().lock().write_all(line.as_bytes());
        return None;
    }
    let p = root.join(rel);
    assert!(
        p.exists(),
        "{} is missing although the data folder {} is present: the data set is incomplete",
        p.display(),
        root.display()
    );
    Some(p)
}

/// The text of `<data folder>/<rel>`, with [`path`]'s absent-data policy; panics if the file
/// cannot be read.
pub fn read_to_string(rel: &str) -> Option<String> {
    let p = path(rel)?;
    Some(
        std::fs::read_to_string(&p)
            .unwrap_or_else(|e| panic!("reading reference data {}: {e}", p.display())),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_root_is_beside_the_repository() {
        // The relative path in `root` assumes this crate sits two levels below the repo root.
        let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
        let manifest = std::fs::read_to_string(repo.join("Cargo.toml")).unwrap();
        assert!(
            manifest.contains("\"server/testdata\""),
            "{}",
            repo.display()
        );
        if std::env::var_os(ENV_DIR).is_none() {
            assert_eq!(root(), repo.join("../shared/data"));
        }
    }
}
