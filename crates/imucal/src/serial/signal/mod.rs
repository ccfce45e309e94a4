//! A stop flag raised by Ctrl-C, so that long loops end cleanly: they poll with a timeout,
//! notice the flag, flush and sync their output, and return.
//!
//! One flag over a backend per operating system: on Unix, handlers for SIGINT and SIGTERM;
//! on Windows, a console control handler for Ctrl-C, Ctrl-Break and the closing of the
//! console window (or log-off, shutdown), which gives the loop time to finish its file
//! before the system ends the process.

use std::sync::atomic::{AtomicBool, Ordering};

mod flag;
#[cfg(unix)]
mod unix;
#[cfg(windows)]
mod windows;

#[cfg(unix)]
use unix as backend;
#[cfg(windows)]
use windows as backend;

use flag::{RECEIVED, STOP};

/// Installs the handlers (once is enough; again is harmless) and returns the flag they
/// raise.
pub fn stop_on_signals() -> std::io::Result<&'static AtomicBool> {
    backend::install()?;
    Ok(&STOP)
}

/// Ends the process as the stop signal it received would have ended it, once the loop the
/// signal stopped has finished its file; returns when no signal was received. On Unix the
/// signal's default action is restored and the signal raised again, so the exit status says
/// which it was (a shell shows 130 for Ctrl-C, 143 for SIGTERM), as for every other command.
/// On Windows, after Ctrl-C or Ctrl-Break, the process exits with `STATUS_CONTROL_C_EXIT`
/// (0xC000013A), the code of a console program that Ctrl-C ended.
pub fn end_by_received_signal() {
    backend::end_by(RECEIVED.load(Ordering::SeqCst));
}
