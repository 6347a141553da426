//! Best-effort real-time setup of the loop thread: SCHED_FIFO, `mlockall`,
//! CPU affinity. Each is requested separately and reported separately;
//! one that is not granted (no `CAP_SYS_NICE` / `CAP_IPC_LOCK`, a
//! container, another OS) is a warning in the run summary, never an error:
//! the loop still runs, only with worse jitter.
//!
//! Everything is undone when the run ends ([`RtGuard`]'s `Drop`): the
//! thread's previous policy and affinity come back and memory is unlocked
//! if the run locked it, so a caller (a test harness, the CLI after the
//! loop) is not left running at real-time priority.
//!
//! `MCL_FUTURE` has a cost to know about: in a process without
//! `CAP_IPC_LOCK` whose locked memory fits `RLIMIT_MEMLOCK` at the call,
//! later mappings beyond the limit (a large allocation, a new thread's
//! stack) fail while the lock is held. A rig grants the capability or
//! raises the limit; elsewhere leave `lock_memory` off.
//!
//! With `ring`, this is the only module of the crate with `unsafe`: `nix` wraps
//! `mlockall` and `sched_setaffinity` safely but not
//! `pthread_setschedparam`, which is called through `libc` below.
#![allow(unsafe_code)]

use core::fmt;

/// What real-time treatment to ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RtRequest {
    /// `SCHED_FIFO` at this priority (1..=99), or leave the policy alone.
    pub fifo_priority: Option<i32>,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)` and pre-fault the stack, so no
    /// page fault (a disk read, in the worst case) lands inside a tick.
    pub lock_memory: bool,
    /// Pin the loop thread to this CPU.
    pub cpu: Option<usize>,
}

impl RtRequest {
    /// Ask for nothing (simulated-time runs, tests).
    pub const NONE: RtRequest = RtRequest {
        fifo_priority: None,
        lock_memory: false,
        cpu: None,
    };

    /// The priority [`best_effort`](Self::best_effort) asks for: above
    /// the kernel's threaded interrupt handlers' default of 50, so a tick
    /// is not delayed by a CAN interrupt thread's own work burst, below the
    /// 99 of watchdog-type threads.
    pub const DEFAULT_PRIORITY: i32 = 80;

    /// SCHED_FIFO at [`DEFAULT_PRIORITY`](Self::DEFAULT_PRIORITY) and locked
    /// memory, on whatever CPU the scheduler picks.
    #[must_use]
    pub const fn best_effort() -> Self {
        RtRequest {
            fifo_priority: Some(Self::DEFAULT_PRIORITY),
            lock_memory: true,
            cpu: None,
        }
    }

    /// Whether anything is requested.
    #[must_use]
    pub const fn is_none(&self) -> bool {
        self.fifo_priority.is_none() && !self.lock_memory && self.cpu.is_none()
    }
}

impl Default for RtRequest {
    fn default() -> Self {
        Self::NONE
    }
}

/// The outcome of one real-time request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RtOutcome {
    /// Not asked for.
    NotRequested,
    /// In effect for the run.
    Granted,
    /// Refused by the OS with this `errno` (e.g. 1 `EPERM` without the
    /// capability, 12 `ENOMEM` over `RLIMIT_MEMLOCK`, 22 `EINVAL` for a CPU
    /// that does not exist).
    Denied {
        /// The OS error number.
        errno: i32,
    },
    /// Not available on this OS.
    Unsupported,
}

impl RtOutcome {
    /// Asked for and not in effect.
    #[must_use]
    pub const fn is_shortfall(&self) -> bool {
        matches!(self, RtOutcome::Denied { .. } | RtOutcome::Unsupported)
    }
}

impl fmt::Display for RtOutcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            RtOutcome::NotRequested => f.write_str("not requested"),
            RtOutcome::Granted => f.write_str("granted"),
            RtOutcome::Denied { errno } => {
                write!(f, "denied: {}", std::io::Error::from_raw_os_error(errno))
            }
            RtOutcome::Unsupported => f.write_str("not supported on this OS"),
        }
    }
}

/// What the run asked for and got.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RtReport {
    /// The request.
    pub request: RtRequest,
    /// SCHED_FIFO.
    pub fifo: RtOutcome,
    /// `mlockall`.
    pub lock_memory: RtOutcome,
    /// CPU affinity.
    pub affinity: RtOutcome,
}

impl RtReport {
    /// Nothing requested, nothing done.
    pub const NONE: RtReport = RtReport {
        request: RtRequest::NONE,
        fifo: RtOutcome::NotRequested,
        lock_memory: RtOutcome::NotRequested,
        affinity: RtOutcome::NotRequested,
    };

    /// Every request was granted.
    #[must_use]
    pub const fn all_granted(&self) -> bool {
        !self.fifo.is_shortfall()
            && !self.lock_memory.is_shortfall()
            && !self.affinity.is_shortfall()
    }

    /// One line per request that was not granted, for the run summary.
    #[must_use]
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if self.fifo.is_shortfall() {
            w.push(format!(
                "SCHED_FIFO priority {} {} (needs CAP_SYS_NICE or an rtprio limit; the loop runs \
                 at normal priority and its jitter follows the machine's load)",
                self.request.fifo_priority.unwrap_or_default(),
                self.fifo
            ));
        }
        if self.lock_memory.is_shortfall() {
            w.push(format!(
                "mlockall {} (needs CAP_IPC_LOCK or a large enough RLIMIT_MEMLOCK; page faults \
                 may land inside ticks)",
                self.lock_memory
            ));
        }
        if self.affinity.is_shortfall() {
            w.push(format!(
                "CPU affinity to CPU {} {}",
                self.request.cpu.unwrap_or_default(),
                self.affinity
            ));
        }
        w
    }
}

impl fmt::Display for RtReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.request.fifo_priority {
            Some(p) => write!(f, "SCHED_FIFO {p} {}", self.fifo)?,
            None => write!(f, "SCHED_FIFO {}", self.fifo)?,
        }
        write!(f, ", mlockall {}", self.lock_memory)?;
        match self.request.cpu {
            Some(c) => write!(f, ", affinity to CPU {c} {}", self.affinity),
            None => write!(f, ", affinity {}", self.affinity),
        }
    }
}

/// Restores the thread's scheduling and affinity, and unlocks memory, when
/// dropped (on the thread that applied them).
#[derive(Debug)]
pub(crate) struct RtGuard {
    #[cfg(target_os = "linux")]
    previous_sched: Option<(libc::c_int, libc::sched_param)>,
    #[cfg(target_os = "linux")]
    previous_affinity: Option<nix::sched::CpuSet>,
    #[cfg(target_os = "linux")]
    locked: bool,
}

/// Apply `req` to the calling thread.
#[cfg(target_os = "linux")]
pub(crate) fn apply(req: &RtRequest) -> (RtReport, RtGuard) {
    use nix::sched::{sched_getaffinity, sched_setaffinity, CpuSet};
    use nix::sys::mman::{mlockall, MlockAllFlags};
    use nix::unistd::Pid;

    let mut report = RtReport {
        request: *req,
        ..RtReport::NONE
    };
    let mut guard = RtGuard {
        previous_sched: None,
        previous_affinity: None,
        locked: false,
    };

    if req.lock_memory {
        report.lock_memory = match mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE)
        {
            Ok(()) => {
                guard.locked = true;
                prefault_stack();
                RtOutcome::Granted
            }
            Err(e) => RtOutcome::Denied { errno: e as i32 },
        };
    }

    if let Some(cpu) = req.cpu {
        // Pid 0: the calling thread (sched_setaffinity acts on a thread id).
        let previous = sched_getaffinity(Pid::from_raw(0));
        let mut set = CpuSet::new();
        report.affinity = match set
            .set(cpu)
            .and_then(|()| sched_setaffinity(Pid::from_raw(0), &set))
        {
            Ok(()) => {
                guard.previous_affinity = previous.ok();
                RtOutcome::Granted
            }
            Err(e) => RtOutcome::Denied { errno: e as i32 },
        };
    }

    if let Some(priority) = req.fifo_priority {
        report.fifo = set_fifo(priority, &mut guard);
    }

    (report, guard)
}

#[cfg(target_os = "linux")]
fn set_fifo(priority: i32, guard: &mut RtGuard) -> RtOutcome {
    // SAFETY: plain FFI calls on the calling thread's own handle
    // (`pthread_self` is always valid for the caller); `policy` and `param`
    // are live, properly aligned locals the callee writes into or reads
    // from, and nothing is retained after the call returns.
    unsafe {
        let thread = libc::pthread_self();
        let mut policy: libc::c_int = 0;
        let mut previous: libc::sched_param = core::mem::zeroed();
        let have_previous = libc::pthread_getschedparam(thread, &mut policy, &mut previous) == 0;
        let param = libc::sched_param {
            sched_priority: priority,
        };
        match libc::pthread_setschedparam(thread, libc::SCHED_FIFO, &param) {
            0 => {
                if have_previous {
                    guard.previous_sched = Some((policy, previous));
                }
                RtOutcome::Granted
            }
            errno => RtOutcome::Denied { errno },
        }
    }
}

/// Touch a stack region once after `mlockall`, so the loop's deepest calls
/// find their stack pages resident rather than faulting them in mid-tick.
#[cfg(target_os = "linux")]
#[inline(never)]
fn prefault_stack() {
    const PREFAULT: usize = 128 * 1024;
    let mut buf = [0u8; PREFAULT];
    for i in (0..PREFAULT).step_by(4096) {
        buf[i] = 1;
    }
    std::hint::black_box(&mut buf);
}

#[cfg(target_os = "linux")]
impl Drop for RtGuard {
    fn drop(&mut self) {
        use nix::sched::sched_setaffinity;
        use nix::unistd::Pid;
        if let Some((policy, param)) = self.previous_sched.take() {
            // SAFETY: as in `set_fifo`: the caller's own thread handle and a
            // live local `sched_param`.
            unsafe {
                libc::pthread_setschedparam(libc::pthread_self(), policy, &param);
            }
        }
        if let Some(set) = self.previous_affinity.take() {
            let _ = sched_setaffinity(Pid::from_raw(0), &set);
        }
        if self.locked {
            let _ = nix::sys::mman::munlockall();
        }
    }
}

/// Off Linux nothing is available: every request is reported unsupported.
#[cfg(not(target_os = "linux"))]
pub(crate) fn apply(req: &RtRequest) -> (RtReport, RtGuard) {
    let outcome = |asked: bool| {
        if asked {
            RtOutcome::Unsupported
        } else {
            RtOutcome::NotRequested
        }
    };
    (
        RtReport {
            request: *req,
            fifo: outcome(req.fifo_priority.is_some()),
            lock_memory: outcome(req.lock_memory),
            affinity: outcome(req.cpu.is_some()),
        },
        RtGuard {},
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warnings_name_each_shortfall() {
        let r = RtReport {
            request: RtRequest {
                cpu: Some(7),
                ..RtRequest::best_effort()
            },
            fifo: RtOutcome::Denied { errno: 1 },
            lock_memory: RtOutcome::Granted,
            affinity: RtOutcome::Denied { errno: 22 },
        };
        let w = r.warnings();
        assert_eq!(w.len(), 2);
        assert!(
            w[0].starts_with("SCHED_FIFO priority 80 denied"),
            "{}",
            w[0]
        );
        assert!(w[1].starts_with("CPU affinity to CPU 7 denied"), "{}", w[1]);
        assert!(!r.all_granted());
        assert!(RtReport::NONE.all_granted());
        assert!(RtReport::NONE.warnings().is_empty());
    }

    #[test]
    fn nothing_requested_changes_nothing() {
        let (r, _g) = apply(&RtRequest::NONE);
        assert_eq!(r, RtReport::NONE);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_cpu_that_does_not_exist_is_denied_not_fatal() {
        let req = RtRequest {
            cpu: Some(100_000),
            ..RtRequest::NONE
        };
        let (r, _g) = apply(&req);
        assert!(matches!(r.affinity, RtOutcome::Denied { .. }), "{r}");
    }
}
