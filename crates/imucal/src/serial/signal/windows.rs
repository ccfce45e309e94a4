//! Windows: a console control handler raises the stop flag.
//!
//! Ctrl-C and Ctrl-Break only raise it; the loop then ends as on Unix. Closing the console
//! window, logging off or shutting down end the process as soon as the handler returns, so
//! for those the handler waits (the system allows about five seconds) to let the loop see the
//! flag, sync its file and return.

use std::sync::atomic::Ordering;
use std::time::Duration;

use windows_sys::core::BOOL;
use windows_sys::Win32::System::Console::{SetConsoleCtrlHandler, CTRL_BREAK_EVENT, CTRL_C_EVENT};

use super::flag::{RECEIVED, STOP};

/// How long a closing console waits for the loop: it polls every 100 ms and syncs in
/// milliseconds.
const GRACE: Duration = Duration::from_millis(1500);

unsafe extern "system" fn on_control(event: u32) -> BOOL {
    RECEIVED.store(event as i32 + 1, Ordering::SeqCst);
    STOP.store(true, Ordering::SeqCst);
    if event != CTRL_C_EVENT && event != CTRL_BREAK_EVENT {
        std::thread::sleep(GRACE);
    }
    1
}

/// `STATUS_CONTROL_C_EXIT`: the code of a console process that Ctrl-C or Ctrl-Break ended
/// (cmd shows it as -1073741510).
const CONTROL_C_EXIT: u32 = 0xC000_013A;

/// Windows has no signal to raise again: a stop by Ctrl-C or Ctrl-Break (`event` is the
/// console event plus one, 0 for none) exits with the code a process ended by Ctrl-C has.
/// The other events (closing the console, log-off, shutdown) end the process anyway.
pub(super) fn end_by(event: i32) {
    if event == CTRL_C_EVENT as i32 + 1 || event == CTRL_BREAK_EVENT as i32 + 1 {
        std::process::exit(CONTROL_C_EXIT as i32);
    }
}

/// Adds the handler (it runs on its own thread, so it may sleep).
pub(super) fn install() -> std::io::Result<()> {
    // SAFETY: on_control is a valid handler routine for the life of the process.
    if unsafe { SetConsoleCtrlHandler(Some(on_control), 1) } == 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}
