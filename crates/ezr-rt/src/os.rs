//! The few operating-system calls the real-time loop needs (Linux, POSIX): the monotonic
//! clock, absolute sleeps, memory locking, real-time scheduling, process liveness and a
//! termination flag. Each call is a plain libc call whose arguments are checked here. The
//! crate's only other `unsafe` is reading a message's iceoryx2 type name
//! ([`crate::ipc::type_name`]).
#![allow(unsafe_code)]

use std::sync::atomic::{AtomicBool, Ordering};

/// `CLOCK_MONOTONIC` now, ns.
pub fn now_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    (ts.tv_sec as u64).saturating_mul(1_000_000_000) + ts.tv_nsec as u64
}

/// Sleep until `CLOCK_MONOTONIC` reaches `at_ns` (absolute; returns at once if it has
/// passed). Signals that interrupt the sleep resume it.
pub fn sleep_until(at_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (at_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (at_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec with tv_nsec < 1e9; the remainder pointer may be
        // null for an absolute sleep.
        let r = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if r != libc::EINTR || terminate_requested() {
            return;
        }
    }
}

/// Lock the process's current and future pages in RAM (`mlockall`). `Err` holds the
/// `errno` text (unprivileged users usually lack `CAP_IPC_LOCK` or the rlimit).
pub fn lock_memory() -> Result<(), String> {
    // SAFETY: mlockall takes flags only.
    let r = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

/// Run the calling thread under `SCHED_FIFO` at `priority` (1 to 99). `Err` holds the
/// `errno` text (needs `CAP_SYS_NICE` or an `rtprio` rlimit).
pub fn realtime_priority(priority: i32) -> Result<(), String> {
    let p = libc::sched_param {
        sched_priority: priority.clamp(1, 99),
    };
    // SAFETY: `p` is a valid sched_param; pid 0 is the calling thread.
    let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &p) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

/// Whether process `pid` exists (`kill(pid, 0)`; a permission error means it exists).
/// `pid` 0 (unknown) counts as alive. A killed child stays a zombie, and counts as alive,
/// until its parent reaps it.
pub fn process_alive(pid: u32) -> bool {
    if pid == 0 || pid > i32::MAX as u32 {
        return true;
    }
    // SAFETY: signal 0 only checks for existence and permission.
    let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// This process's id.
pub fn pid() -> u32 {
    std::process::id()
}

static TERMINATE: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    TERMINATE.store(true, Ordering::Relaxed);
}

/// Set [`terminate_requested`] on SIGINT and SIGTERM (instead of dying).
pub fn catch_termination() {
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// Whether SIGINT or SIGTERM arrived since [`catch_termination`].
pub fn terminate_requested() -> bool {
    TERMINATE.load(Ordering::Relaxed)
}
