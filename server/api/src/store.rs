//! The on-disk store of batch runs: one JSON record per run plus its trace files.
//!
//! Owns the data directory layout (`<data-dir>/runs/<id>.json`, `<id>.trace.csv`,
//! `<id>.trace.json`, `<id>.run.mcap`) and crash safety: every file is written to a temporary name, fsynced
//! and renamed over the final name (atomic on POSIX), so a reader or a restart sees either
//! the old or the new file, never a torn one. A run's traces are written before the record
//! that says `done`, so a `done` record always has its traces. On open, leftover temporary
//! files are removed and runs recorded as `queued`/`running` (the server died under them)
//! are rewritten as `failed` with code `interrupted`.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::ToSchema;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    Queued,
    Running,
    Done,
    Failed,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunError {
    pub code: String,
    pub message: String,
}

/// A batch run as stored and as `GET /api/runs/{id}` returns it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunRecord {
    pub id: String,
    pub status: RunStatus,
    /// Fraction of the requested sim duration done, 0..=1.
    pub progress: f64,
    pub submitted_unix_s: f64,
    pub started_unix_s: Option<f64>,
    pub finished_unix_s: Option<f64>,
    /// The request body as submitted.
    #[schema(value_type = Object)]
    pub request: Value,
    /// Exactly the JSON `rtlplan run` prints, once `done`.
    #[schema(value_type = Object)]
    pub summary: Option<Value>,
    pub error: Option<RunError>,
    /// The compiled scenario's Description, for a run of an inline `scenario_toml` once done
    /// (a replay has no shipped scenario to fetch it from). Omitted in `GET /api/runs`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Object)]
    pub compiled: Option<Value>,
}

pub struct Store {
    dir: PathBuf,
}

/// Trace file formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TraceFormat {
    Csv,
    Json,
    /// The run as Foxglove channels (`rtlplan-foxglove`); absent for runs stored before it.
    Mcap,
}

impl Store {
    /// Open (creating) `<data_dir>/runs`, recover interrupted runs, return all records
    /// (oldest id first). Unreadable records are reported and skipped, never fatal.
    pub fn open(data_dir: &Path) -> io::Result<(Store, Vec<RunRecord>)> {
        let dir = data_dir.join("runs");
        fs::create_dir_all(&dir)?;
        let store = Store { dir };
        let mut records = Vec::new();
        for entry in fs::read_dir(&store.dir)? {
            let path = entry?.path();
            let name = path
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or_default()
                .to_string();
            if name.ends_with(".tmp") {
                let _ = fs::remove_file(&path);
                continue;
            }
            if !name.ends_with(".json") || name.ends_with(".trace.json") {
                continue;
            }
            let rec: RunRecord = match fs::read(&path)
                .map_err(|e| e.to_string())
                .and_then(|b| serde_json::from_slice(&b).map_err(|e| e.to_string()))
            {
                Ok(r) => r,
                Err(e) => {
                    eprintln!(
                        "rtlplan serve: skipping unreadable run record {}: {e}",
                        path.display()
                    );
                    continue;
                }
            };
            records.push(rec);
        }
        for r in records.iter_mut() {
            if matches!(r.status, RunStatus::Queued | RunStatus::Running) {
                r.status = RunStatus::Failed;
                r.error = Some(RunError {
                    code: "interrupted".into(),
                    message: "the server stopped while this run was queued or running".into(),
                });
                store.write_record(r)?;
            }
        }
        records.sort_by(|a, b| a.id.cmp(&b.id));
        Ok((store, records))
    }

    fn record_path(&self, id: &str) -> PathBuf {
        self.dir.join(format!("{id}.json"))
    }

    pub fn trace_path(&self, id: &str, format: TraceFormat) -> PathBuf {
        match format {
            TraceFormat::Csv => self.dir.join(format!("{id}.trace.csv")),
            TraceFormat::Json => self.dir.join(format!("{id}.trace.json")),
            TraceFormat::Mcap => self.dir.join(format!("{id}.run.mcap")),
        }
    }

    pub fn write_record(&self, r: &RunRecord) -> io::Result<()> {
        let bytes = serde_json::to_vec_pretty(r).map_err(io::Error::other)?;
        write_atomic(&self.record_path(&r.id), &bytes)
    }

    /// Write one trace file (atomically).
    pub fn write_trace(&self, id: &str, format: TraceFormat, bytes: &[u8]) -> io::Result<()> {
        write_atomic(&self.trace_path(id, format), bytes)
    }

    pub fn write_traces(&self, id: &str, csv: &[u8], json: &[u8]) -> io::Result<()> {
        write_atomic(&self.trace_path(id, TraceFormat::Csv), csv)?;
        write_atomic(&self.trace_path(id, TraceFormat::Json), json)
    }

    /// Remove a run's files (record last, so a crash in between leaves a visible run).
    pub fn delete(&self, id: &str) -> io::Result<()> {
        remove_files(&[
            self.trace_path(id, TraceFormat::Csv),
            self.trace_path(id, TraceFormat::Json),
            self.trace_path(id, TraceFormat::Mcap),
            self.record_path(id),
        ])
    }
}

/// Remove `paths` in order; a file already gone is not an error.
pub fn remove_files(paths: &[PathBuf]) -> io::Result<()> {
    for p in paths {
        match fs::remove_file(p) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(e),
            _ => {}
        }
    }
    Ok(())
}

/// Write `bytes` to `path` atomically: temp file in the same directory, fsync, rename, fsync dir.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    fs::rename(&tmp, path)?;
    if let Some(dir) = path.parent()
        && let Ok(d) = fs::File::open(dir)
    {
        let _ = d.sync_all();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(id: &str, status: RunStatus) -> RunRecord {
        RunRecord {
            id: id.into(),
            status,
            progress: 0.0,
            submitted_unix_s: 1.0,
            started_unix_s: None,
            finished_unix_s: None,
            request: serde_json::json!({"scenario": "whiteboard"}),
            summary: None,
            error: None,
            compiled: None,
        }
    }

    #[test]
    fn reopen_marks_unfinished_failed_and_drops_temp_files() {
        let dir = std::env::temp_dir().join(format!("rtlplan-store-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let (store, recs) = Store::open(&dir).unwrap();
        assert!(recs.is_empty());
        let mut done = rec("r000001", RunStatus::Done);
        done.summary = Some(serde_json::json!({"verdict": "satisfied"}));
        store.write_traces("r000001", b"t_s\n0\n", b"[]").unwrap();
        store
            .write_trace("r000001", TraceFormat::Mcap, b"\x89MCAP0\r\n")
            .unwrap();
        store.write_record(&done).unwrap();
        store
            .write_record(&rec("r000002", RunStatus::Running))
            .unwrap();
        store
            .write_record(&rec("r000003", RunStatus::Queued))
            .unwrap();
        // A torn write from a crash: only ever under the temporary name.
        fs::write(dir.join("runs/r000004.json.tmp"), b"{\"id\": \"r0000").unwrap();
        // A record corrupted by hand is skipped, not fatal.
        fs::write(dir.join("runs/r000005.json"), b"not json").unwrap();
        drop(store);

        let (store, recs) = Store::open(&dir).unwrap();
        let ids: Vec<&str> = recs.iter().map(|r| r.id.as_str()).collect();
        assert_eq!(ids, ["r000001", "r000002", "r000003"]);
        assert_eq!(recs[0], done, "finished run intact");
        for r in &recs[1..] {
            assert_eq!(r.status, RunStatus::Failed);
            assert_eq!(r.error.as_ref().unwrap().code, "interrupted");
        }
        assert!(!dir.join("runs/r000004.json.tmp").exists());
        assert_eq!(
            fs::read(store.trace_path("r000001", TraceFormat::Csv)).unwrap(),
            b"t_s\n0\n"
        );
        // The rewrite is durable too.
        let (_, again) = Store::open(&dir).unwrap();
        assert_eq!(again[1].status, RunStatus::Failed);
        store.delete("r000001").unwrap();
        assert!(!store.trace_path("r000001", TraceFormat::Json).exists());
        assert!(!store.trace_path("r000001", TraceFormat::Mcap).exists());
        store.delete("r000001").unwrap();
        let _ = fs::remove_dir_all(&dir);
    }
}
