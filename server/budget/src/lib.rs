//! A time and memory budget for CPU-heavy work, with cooperative cancellation.
//!
//! Owns: [`Budget`] (a deadline, a byte allowance and a cancel flag, shared by
//! clones) and [`Exhausted`] (why work must stop). Knows nothing of what the
//! work is: formulas, automata, demonstrations and runs live in the crates that
//! check a budget in their loops. It is its own crate, with no dependencies, so
//! that both leaves of the workspace (`logic` for formulas, `motion` for
//! learning) and everything above them can take one without depending on each
//! other.
//!
//! The contract, for a loop that may run long:
//!
//! ```
//! use rtlplan_budget::{Budget, Exhausted};
//! use std::time::Duration;
//!
//! fn work(budget: &Budget) -> Result<u64, Exhausted> {
//!     let mut n = 0u64;
//!     loop {
//!         budget.check()?; // every iteration that costs more than ~1 µs
//!         budget.charge(64)?; // bytes this iteration keeps alive
//!         n += 1;
//!     }
//! }
//! let budget = Budget::new(Duration::from_millis(5), 1 << 20);
//! assert!(work(&budget).is_err());
//! ```
//!
//! [`Budget::check`] is one relaxed atomic load plus one `Instant::now()`
//! (~25 ns on Linux), so a loop whose iterations take a microsecond or more can
//! call it every time; tighter loops call it every N iterations. A request
//! handler keeps a clone and calls [`Budget::cancel`] when the client goes away
//! or its own timer fires; the worker sees it at its next check. The memory part
//! is an allowance the work charges with what it keeps (automaton states,
//! samples, frames), not an allocator hook: it bounds the structures that grow
//! with the input, which is what an adversarial input inflates.

use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A deadline, a byte allowance and a cancel flag. Clones share the flag and
/// the bytes charged, so a handler can cancel the work it handed a clone to.
#[derive(Clone)]
pub struct Budget {
    inner: Arc<Inner>,
}

struct Inner {
    /// Start of the budget; `deadline = start + time`.
    start: Instant,
    /// `None`: no time limit.
    deadline: Option<Instant>,
    time: Duration,
    /// `usize::MAX`: no memory limit.
    max_bytes: usize,
    used_bytes: AtomicUsize,
    cancelled: AtomicBool,
}

/// Why a budget stopped the work. The message is fit for a user: it names the
/// limit that was hit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Exhausted {
    /// The deadline passed.
    Time {
        /// The time budget, in milliseconds.
        limit_ms: u64,
    },
    /// More bytes were charged than allowed.
    Memory {
        /// The allowance, in bytes.
        limit_bytes: usize,
        /// Bytes charged when the limit was crossed.
        used_bytes: usize,
    },
    /// [`Budget::cancel`] was called (client gone, server shutting down).
    Cancelled,
}

impl fmt::Display for Exhausted {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Exhausted::Time { limit_ms } => write!(f, "time budget of {limit_ms} ms exceeded"),
            Exhausted::Memory {
                limit_bytes,
                used_bytes,
            } => write!(
                f,
                "memory budget of {} exceeded ({} charged)",
                human_bytes(*limit_bytes),
                human_bytes(*used_bytes)
            ),
            Exhausted::Cancelled => f.write_str("cancelled"),
        }
    }
}

impl std::error::Error for Exhausted {}

fn human_bytes(bytes: usize) -> String {
    const MIB: usize = 1 << 20;
    const KIB: usize = 1 << 10;
    if bytes >= MIB {
        format!("{:.1} MiB", bytes as f64 / MIB as f64)
    } else if bytes >= KIB {
        format!("{:.1} KiB", bytes as f64 / KIB as f64)
    } else {
        format!("{bytes} B")
    }
}

impl Budget {
    /// No deadline, no memory limit; only [`Budget::cancel`] stops the work.
    /// For the CLI, tests and library callers that bring no limit.
    pub fn unlimited() -> Budget {
        Budget::build(None, usize::MAX)
    }

    /// A budget of `time` from now and `max_bytes` of charged memory.
    pub fn new(time: Duration, max_bytes: usize) -> Budget {
        Budget::build(Some(time), max_bytes)
    }

    /// A budget of `time` from now, no memory limit.
    pub fn with_time(time: Duration) -> Budget {
        Budget::build(Some(time), usize::MAX)
    }

    fn build(time: Option<Duration>, max_bytes: usize) -> Budget {
        let start = Instant::now();
        Budget {
            inner: Arc::new(Inner {
                start,
                deadline: time.and_then(|t| start.checked_add(t)),
                time: time.unwrap_or(Duration::MAX),
                max_bytes,
                used_bytes: AtomicUsize::new(0),
                cancelled: AtomicBool::new(false),
            }),
        }
    }

    /// `Ok` while the work may go on; the reason to stop otherwise. Cheap
    /// enough for every iteration of a loop doing a microsecond of work.
    #[inline]
    pub fn check(&self) -> Result<(), Exhausted> {
        let inner = &*self.inner;
        if inner.cancelled.load(Ordering::Relaxed) {
            return Err(Exhausted::Cancelled);
        }
        if let Some(deadline) = inner.deadline
            && Instant::now() >= deadline
        {
            return Err(Exhausted::Time {
                limit_ms: duration_ms(inner.time),
            });
        }
        let used = inner.used_bytes.load(Ordering::Relaxed);
        if used > inner.max_bytes {
            return Err(Exhausted::Memory {
                limit_bytes: inner.max_bytes,
                used_bytes: used,
            });
        }
        Ok(())
    }

    /// Charges `bytes` the work now keeps alive, then [`Budget::check`]s.
    #[inline]
    pub fn charge(&self, bytes: usize) -> Result<(), Exhausted> {
        let inner = &*self.inner;
        let before = inner.used_bytes.fetch_add(bytes, Ordering::Relaxed);
        if before.saturating_add(bytes) > inner.max_bytes {
            inner.used_bytes.store(usize::MAX, Ordering::Relaxed);
            return Err(Exhausted::Memory {
                limit_bytes: inner.max_bytes,
                used_bytes: before.saturating_add(bytes),
            });
        }
        self.check()
    }

    /// Gives back `bytes` charged earlier (a buffer the work dropped).
    pub fn release(&self, bytes: usize) {
        let used = &self.inner.used_bytes;
        let _ = used.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |u| {
            (u != usize::MAX).then(|| u.saturating_sub(bytes))
        });
    }

    /// Stops the work at its next check; every clone sees it.
    pub fn cancel(&self) {
        self.inner.cancelled.store(true, Ordering::Relaxed);
    }

    /// Whether [`Budget::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.inner.cancelled.load(Ordering::Relaxed)
    }

    /// Time left before the deadline (`None` when there is none).
    pub fn remaining(&self) -> Option<Duration> {
        self.inner
            .deadline
            .map(|d| d.saturating_duration_since(Instant::now()))
    }

    /// The time budget (`None` when unlimited).
    pub fn time_limit(&self) -> Option<Duration> {
        self.inner.deadline.map(|_| self.inner.time)
    }

    /// The deadline (`None` when there is none).
    pub fn deadline(&self) -> Option<Instant> {
        self.inner.deadline
    }

    /// Time since the budget was made.
    pub fn elapsed(&self) -> Duration {
        self.inner.start.elapsed()
    }

    /// Bytes charged so far (`usize::MAX` once the allowance was crossed).
    pub fn used_bytes(&self) -> usize {
        self.inner.used_bytes.load(Ordering::Relaxed)
    }

    /// The byte allowance (`usize::MAX` when unlimited).
    pub fn max_bytes(&self) -> usize {
        self.inner.max_bytes
    }
}

impl Default for Budget {
    fn default() -> Budget {
        Budget::unlimited()
    }
}

impl fmt::Debug for Budget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Budget")
            .field("time_limit", &self.time_limit())
            .field("remaining", &self.remaining())
            .field("max_bytes", &self.inner.max_bytes)
            .field("used_bytes", &self.used_bytes())
            .field("cancelled", &self.is_cancelled())
            .finish()
    }
}

fn duration_ms(d: Duration) -> u64 {
    u64::try_from(d.as_millis()).unwrap_or(u64::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unlimited_never_runs_out_until_cancelled() {
        let b = Budget::unlimited();
        for _ in 0..1000 {
            b.charge(1 << 30).unwrap();
        }
        assert_eq!(b.remaining(), None);
        let clone = b.clone();
        clone.cancel();
        assert_eq!(b.check(), Err(Exhausted::Cancelled));
        assert!(b.is_cancelled());
    }

    #[test]
    fn the_deadline_stops_a_loop_soon_after_it_passes() {
        let b = Budget::with_time(Duration::from_millis(20));
        let mut iterations = 0u64;
        let err = loop {
            if let Err(e) = b.check() {
                break e;
            }
            iterations += 1;
        };
        assert_eq!(err, Exhausted::Time { limit_ms: 20 });
        assert!(iterations > 0);
        assert!(b.elapsed() >= Duration::from_millis(20));
        assert_eq!(b.remaining(), Some(Duration::ZERO));
        assert_eq!(err.to_string(), "time budget of 20 ms exceeded");
    }

    #[test]
    fn charging_past_the_allowance_fails_and_stays_failed() {
        let b = Budget::new(Duration::from_secs(3600), 1000);
        b.charge(600).unwrap();
        b.release(100);
        assert_eq!(b.used_bytes(), 500);
        b.charge(500).unwrap();
        let err = b.charge(1).unwrap_err();
        assert_eq!(
            err,
            Exhausted::Memory {
                limit_bytes: 1000,
                used_bytes: 1001
            }
        );
        // Releasing does not revive a budget that ran out.
        b.release(1000);
        assert!(matches!(b.check(), Err(Exhausted::Memory { .. })));
        let big = Budget::new(Duration::from_secs(1), 3 << 20);
        let msg = big.charge(4 << 20).unwrap_err().to_string();
        assert_eq!(msg, "memory budget of 3.0 MiB exceeded (4.0 MiB charged)");
    }

    #[test]
    fn clones_share_the_bytes_and_the_flag_across_threads() {
        let b = Budget::new(Duration::from_secs(3600), 10_000);
        let handles: Vec<_> = (0..4)
            .map(|_| {
                let b = b.clone();
                std::thread::spawn(move || {
                    for _ in 0..1000 {
                        let _ = b.charge(1);
                    }
                })
            })
            .collect();
        for h in handles {
            h.join().unwrap();
        }
        assert_eq!(b.used_bytes(), 4000);
        let worker = b.clone();
        let t = std::thread::spawn(move || {
            while worker.check().is_ok() {
                std::hint::spin_loop();
            }
            worker.check().unwrap_err()
        });
        b.cancel();
        assert_eq!(t.join().unwrap(), Exhausted::Cancelled);
    }
}
