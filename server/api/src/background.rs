//! CPU-heavy work (checks, compiles, batch runs, sweeps, learning) off the async runtime, on a
//! thread of its own that yields to the real-time thread.
//!
//! Owns [`run`]. The real-time thread rises to SCHED_FIFO only where it is permitted; in a
//! container it runs at the default priority and, without this, shares a contended core
//! evenly with whatever jobs the clients start (with it, CFS weights 1024 against 110). No
//! effect was measurable in `RTLPLAN_TEST_RT_PRIORITY=0 cargo test --test server_hardening
//! adversarial -- --nocapture` (its jobs are short and sequential); jobs saturating every core
//! were not measured. Lowering a thread needs no privilege, but raising it back does,
//! so a job cannot borrow a thread of tokio's blocking pool (the next task on it would inherit
//! the low priority): each job gets a fresh thread, [`BACKGROUND_NICE_STEP`](crate::rt::priority::BACKGROUND_NICE_STEP) nice steps below
//! the process, for its whole life.
//! Must not know what the work is or how long it may take (the caller's budget says that).

use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::rt::priority::lower_to_background;

/// Why a job gave no result.
#[derive(Debug)]
pub enum Lost {
    /// The work panicked (the panic hook has printed where).
    Panicked,
    /// The OS refused a new thread.
    NoThread(std::io::Error),
}

impl std::fmt::Display for Lost {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Lost::Panicked => f.write_str("panicked on this input"),
            Lost::NoThread(e) => write!(f, "could not start (no thread: {e})"),
        }
    }
}

/// Run `work` on a new, lowered thread and await its result. Dropping the future
/// does not stop the work: the work's own budget does (see `jobs.rs`).
pub async fn run<T, W>(work: W) -> Result<T, Lost>
where
    T: Send + 'static,
    W: FnOnce() -> T + Send + 'static,
{
    let (tx, rx) = tokio::sync::oneshot::channel();
    std::thread::Builder::new()
        .name("rtlplan-job".into())
        .spawn(move || {
            lower_to_background();
            let _ = tx.send(catch_unwind(AssertUnwindSafe(work)));
        })
        .map_err(Lost::NoThread)?;
    match rx.await {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(_)) | Err(_) => Err(Lost::Panicked),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rt::priority::BACKGROUND_NICE_STEP;

    #[cfg(target_os = "linux")]
    fn own_nice() -> i32 {
        // SAFETY: plain syscalls on our own thread id.
        unsafe {
            let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
            libc::getpriority(libc::PRIO_PROCESS, tid)
        }
    }

    /// The work runs at the background nice value, off the calling thread, and the caller's
    /// thread keeps its own priority.
    #[cfg(target_os = "linux")]
    #[tokio::test(flavor = "current_thread")]
    async fn a_job_runs_lowered_on_its_own_thread() {
        let caller = own_nice();
        let here = std::thread::current().id();
        let (nice, there) = run(|| (own_nice(), std::thread::current().id()))
            .await
            .unwrap();
        assert_eq!(nice, (caller + BACKGROUND_NICE_STEP).min(19));
        assert_ne!(there, here);
        assert_eq!(own_nice(), caller);
    }

    #[tokio::test(flavor = "current_thread")]
    async fn a_panicking_job_is_reported_not_propagated() {
        let r: Result<(), Lost> = run(|| panic!("boom (expected by this test)")).await;
        assert!(matches!(r, Err(Lost::Panicked)), "{r:?}");
    }
}
