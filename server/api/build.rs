//! Builds the browser dashboard (`web/`) into `web/dist` so that the server can embed it.
//!
//! Owns only the front-end build step: `npm ci` when `web/node_modules` is missing, then
//! `npm run build` when `web/dist` is missing or older than any web source. It must not touch
//! the Rust side of the crate (the embedding itself lives in the server sources).
//!
//! Never fails the Rust build because of the front end: with no npm, with
//! `RTLPLAN_SKIP_WEB_BUILD=1`, or when npm fails, it prints a cargo warning and the server
//! runs without (or with stale) assets. Concurrent builds (several target dirs, one working
//! tree) serialise on a lock file and swap the output directory in by rename.

use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

/// Web inputs whose change must rebuild `web/dist` (relative to `web/`).
const WEB_INPUTS: &[&str] = &[
    "src",
    "public",
    "index.html",
    "package.json",
    "package-lock.json",
    "vite.config.js",
];

fn main() {
    println!("cargo:rerun-if-env-changed=RTLPLAN_SKIP_WEB_BUILD");
    let manifest_dir =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let web = manifest_dir.join("../../web");
    for input in WEB_INPUTS {
        let p = web.join(input);
        if p.exists() {
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
    // Not watching web/dist itself: this script writes it, and cargo would then rerun forever.

    if std::env::var("RTLPLAN_SKIP_WEB_BUILD").is_ok_and(|v| v == "1") {
        return;
    }
    if !web.join("package.json").exists() {
        warn("web/package.json not found; the dashboard is not built");
        return;
    }
    if let Err(msg) = build_web(&web) {
        warn(&format!(
            "dashboard not built: {msg} (set RTLPLAN_SKIP_WEB_BUILD=1 to silence)"
        ));
    }
}

fn warn(msg: &str) {
    println!("cargo:warning={msg}");
}

fn build_web(web: &Path) -> Result<(), String> {
    // One build at a time in this working tree.
    let lock = File::create(web.join(".build.lock"))
        .map_err(|e| format!("cannot create web/.build.lock: {e}"))?;
    lock.lock()
        .map_err(|e| format!("cannot lock web/.build.lock: {e}"))?;

    let dist = web.join("dist");
    let newest_input = WEB_INPUTS
        .iter()
        .filter_map(|i| newest_mtime(&web.join(i)))
        .max();
    let built = fs::metadata(dist.join("index.html"))
        .and_then(|m| m.modified())
        .ok();
    let stale = match (built, newest_input) {
        (Some(b), Some(i)) => i > b,
        (None, _) => true,
        (Some(_), None) => false,
    };
    let have_modules = web.join("node_modules/.package-lock.json").exists();
    if !stale {
        return Ok(());
    }

    let npm = if cfg!(windows) { "npm.cmd" } else { "npm" };
    if Command::new(npm).arg("--version").output().is_err() {
        return Err("npm is not installed".into());
    }
    if !have_modules {
        run(
            Command::new(npm)
                .args(["ci", "--no-audit", "--no-fund"])
                .current_dir(web),
            "npm ci",
        )?;
    }
    let tmp = format!("dist.tmp-{}", std::process::id());
    run(
        Command::new(npm)
            .args(["run", "build", "--", "--outDir", &tmp, "--emptyOutDir"])
            .current_dir(web),
        "npm run build",
    )?;
    let old = web.join(format!("dist.old-{}", std::process::id()));
    if dist.exists() {
        fs::rename(&dist, &old).map_err(|e| format!("cannot move old web/dist aside: {e}"))?;
    }
    fs::rename(web.join(&tmp), &dist)
        .map_err(|e| format!("cannot move the new build to web/dist: {e}"))?;
    let _ = fs::remove_dir_all(old);
    Ok(())
}

fn run(cmd: &mut Command, what: &str) -> Result<(), String> {
    let out = cmd.output().map_err(|e| format!("{what}: {e}"))?;
    if out.status.success() {
        return Ok(());
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    let tail: Vec<&str> = stderr.lines().rev().take(6).collect();
    Err(format!(
        "{what} failed ({}): {}",
        out.status,
        tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
    ))
}

/// Newest modification time of a file or of any file below a directory.
fn newest_mtime(path: &Path) -> Option<SystemTime> {
    let meta = fs::metadata(path).ok()?;
    if meta.is_file() {
        return meta.modified().ok();
    }
    let mut newest = meta.modified().ok();
    for entry in fs::read_dir(path).ok()?.flatten() {
        if let Some(t) = newest_mtime(&entry.path()) {
            newest = Some(newest.map_or(t, |n| n.max(t)));
        }
    }
    newest
}
