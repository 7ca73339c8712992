//! Scheduling priority of the real-time thread: SCHED_FIFO when permitted, else a raised nice
//! value, else unchanged — with one log line saying which.
//!
//! Owns the calls into the OS scheduler (libc, Linux/Unix only) for the calling thread.
//! Pins nothing (no CPU affinity: the machine is shared). [`raise_current_thread`] is for the
//! runner's thread only; [`lower_to_background`] is for the threads of CPU-heavy jobs, which
//! must yield to it where no privilege lets the runner rise (a container's default).

/// What the runner thread got.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Priority {
    /// SCHED_FIFO at this static priority (1..99).
    Fifo(i32),
    /// SCHED_OTHER with this nice value (negative = raised).
    Nice(i32),
    /// Nothing was permitted (or asked): the default scheduler.
    Normal,
}

impl Priority {
    /// The metric label: `fifo`, `nice` or `normal`.
    pub fn policy(self) -> &'static str {
        match self {
            Priority::Fifo(_) => "fifo",
            Priority::Nice(_) => "nice",
            Priority::Normal => "normal",
        }
    }

    /// Encoded into one atomic for the metrics: policy in the high byte, value below.
    pub fn to_bits(self) -> u64 {
        match self {
            Priority::Fifo(p) => (1 << 32) | u64::from(p as u32),
            Priority::Nice(n) => (2 << 32) | u64::from(n as u32),
            Priority::Normal => 0,
        }
    }

    pub fn from_bits(b: u64) -> Priority {
        let v = b as u32 as i32;
        match b >> 32 {
            1 => Priority::Fifo(v),
            2 => Priority::Nice(v),
            _ => Priority::Normal,
        }
    }
}

/// SCHED_FIFO priority asked for: above ordinary RT helpers (kernel IRQ threads sit at 50),
/// below watchdogs (99).
pub const FIFO_PRIORITY: i32 = 80;
/// Nice value asked for when SCHED_FIFO is refused.
pub const RAISED_NICE: i32 = -10;

/// Raise the calling thread as far as the OS permits; logs the outcome when `log`.
pub fn raise_current_thread(log: bool) -> Priority {
    let got = imp::raise();
    if !log {
        return got;
    }
    match got {
        Priority::Fifo(p) => eprintln!("rtlplan serve: real-time thread runs SCHED_FIFO {p}"),
        Priority::Nice(n) => {
            eprintln!("rtlplan serve: SCHED_FIFO not permitted; real-time thread runs at nice {n}")
        }
        Priority::Normal => eprintln!(
            "rtlplan serve: neither SCHED_FIFO nor a raised nice value is permitted \
             (containers usually forbid both); real-time thread runs at normal priority"
        ),
    }
    got
}

/// Back to the default scheduler (SCHED_OTHER, nice 0), e.g. before running flat out: a
/// SCHED_FIFO thread that never sleeps would starve its core.
pub fn lower_current_thread(from: Priority) {
    imp::lower(from);
}

/// How many nice steps CPU-heavy job threads sit below the process: a job competing with the
/// real-time thread (at the process's nice when nothing better is permitted) for a core gets
/// about a tenth of it (CFS weights 110 against 1024), yet still runs beside other work.
pub const BACKGROUND_NICE_STEP: i32 = 10;

/// Lower the calling thread [`BACKGROUND_NICE_STEP`] below its current nice value (at most
/// 19). Always permitted, as lowering needs no privilege, so it also works in a container
/// where the runner cannot rise; irreversible without privilege, so only for threads made
/// for one job. Returns the nice value the thread runs at.
pub fn lower_to_background() -> i32 {
    imp::background()
}

#[cfg(target_os = "linux")]
mod imp {
    use super::{FIFO_PRIORITY, Priority, RAISED_NICE};

    fn tid() -> libc::id_t {
        // SAFETY: gettid has no preconditions and cannot fail.
        unsafe { libc::syscall(libc::SYS_gettid) as libc::id_t }
    }

    pub fn raise() -> Priority {
        let param = libc::sched_param {
            sched_priority: FIFO_PRIORITY,
        };
        // SAFETY: pthread_self() is the calling thread; `param` lives across the call.
        let rc =
            unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
        if rc == 0 {
            return Priority::Fifo(FIFO_PRIORITY);
        }
        // On Linux, setpriority on a thread id changes that thread only.
        // SAFETY: plain syscall on our own thread id.
        let rc = unsafe { libc::setpriority(libc::PRIO_PROCESS, tid(), RAISED_NICE) };
        if rc == 0 {
            Priority::Nice(RAISED_NICE)
        } else {
            Priority::Normal
        }
    }

    pub fn lower(from: Priority) {
        match from {
            Priority::Fifo(_) => {
                let param = libc::sched_param { sched_priority: 0 };
                // SAFETY: as in `raise`.
                unsafe {
                    libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_OTHER, &param)
                };
            }
            Priority::Nice(_) => {
                // SAFETY: as in `raise`.
                unsafe { libc::setpriority(libc::PRIO_PROCESS, tid(), 0) };
            }
            Priority::Normal => {}
        }
    }

    pub fn background() -> i32 {
        // SAFETY: plain syscalls on our own thread id (getpriority cannot fail for it).
        unsafe {
            let now = libc::getpriority(libc::PRIO_PROCESS, tid());
            let want = (now + super::BACKGROUND_NICE_STEP).min(19);
            libc::setpriority(libc::PRIO_PROCESS, tid(), want);
            libc::getpriority(libc::PRIO_PROCESS, tid())
        }
    }
}

#[cfg(not(target_os = "linux"))]
mod imp {
    use super::Priority;

    pub fn raise() -> Priority {
        Priority::Normal
    }

    pub fn lower(_from: Priority) {}

    pub fn background() -> i32 {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_round_trip() {
        for p in [
            Priority::Fifo(80),
            Priority::Nice(-10),
            Priority::Nice(5),
            Priority::Normal,
        ] {
            assert_eq!(Priority::from_bits(p.to_bits()), p);
        }
    }

    /// Whatever the OS permits, raising and lowering a scratch thread never fails or panics,
    /// and the thread ends with the default policy again.
    #[cfg(target_os = "linux")]
    #[test]
    fn raise_then_lower_a_scratch_thread() {
        std::thread::spawn(|| {
            let got = raise_current_thread(false);
            // SAFETY: querying our own policy.
            let policy = unsafe {
                let mut param = libc::sched_param { sched_priority: 0 };
                let mut pol = 0;
                libc::pthread_getschedparam(libc::pthread_self(), &mut pol, &mut param);
                pol
            };
            assert_eq!(policy == libc::SCHED_FIFO, matches!(got, Priority::Fifo(_)));
            lower_current_thread(got);
            let policy = unsafe {
                let mut param = libc::sched_param { sched_priority: 0 };
                let mut pol = 0;
                libc::pthread_getschedparam(libc::pthread_self(), &mut pol, &mut param);
                pol
            };
            assert_eq!(policy, libc::SCHED_OTHER);
        })
        .join()
        .unwrap();
    }
}
