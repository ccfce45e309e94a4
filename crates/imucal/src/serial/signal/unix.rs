//! Unix: SIGINT and SIGTERM raise the stop flag.

use std::sync::atomic::Ordering;

use super::flag::{RECEIVED, STOP};

extern "C" fn on_signal(sig: libc::c_int) {
    RECEIVED.store(sig, Ordering::SeqCst);
    STOP.store(true, Ordering::SeqCst);
}

/// Restores the default action of `sig` and raises it (nothing for 0: no signal came).
pub(super) fn end_by(sig: libc::c_int) {
    if sig == 0 {
        return;
    }
    // SAFETY: SIG_DFL for a signal whose default action ends the process, then raise(3) of
    // it to the calling thread; nothing else is changed.
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
        libc::raise(sig);
    }
}

/// Installs handlers for SIGINT and SIGTERM that set the flag (and do nothing else, which is
/// all a signal handler may safely do). Without `SA_RESTART`, so a blocking `poll` returns
/// early when a signal arrives.
pub(super) fn install() -> std::io::Result<()> {
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: sigaction is plain old data; every field we rely on is set below.
        let mut sa: libc::sigaction = unsafe { std::mem::zeroed() };
        sa.sa_sigaction = on_signal as *const () as libc::sighandler_t;
        sa.sa_flags = 0;
        // SAFETY: sa.sa_mask is a valid sigset_t inside sa.
        unsafe { libc::sigemptyset(&mut sa.sa_mask) };
        // SAFETY: sa is a fully initialised sigaction; the handler is async-signal-safe.
        if unsafe { libc::sigaction(sig, &sa, std::ptr::null_mut()) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A real SIGTERM sent to this process raises the flag instead of ending the process.
    #[test]
    fn sigterm_raises_the_flag() {
        let stop = super::super::stop_on_signals().unwrap();
        // SAFETY: raise sends a signal to the calling thread; the handler is installed.
        assert_eq!(unsafe { libc::raise(libc::SIGTERM) }, 0);
        assert!(stop.load(Ordering::SeqCst));
    }
}
