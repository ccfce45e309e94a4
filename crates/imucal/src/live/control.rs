//! Stop and save requests from outside a live session's loop: keys (q / Ctrl-C, s), a
//! signal, or the browser page's buttons. Whoever takes a request calls
//! [`Control::request`]; the loop reads them at every update.

use std::sync::atomic::{AtomicBool, Ordering};

/// A request to a running session.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Request {
    /// End the session now (then the final fit, as at any end).
    Stop,
    /// Fit on every sample so far and write the calibration now; the session goes on.
    Save,
}

/// The requests waiting for the loop; shareable between threads.
#[derive(Debug, Default)]
pub struct Control {
    stop: AtomicBool,
    save: AtomicBool,
}

impl Control {
    /// No request yet.
    pub fn new() -> Control {
        Control::default()
    }

    /// Files a request.
    pub fn request(&self, r: Request) {
        match r {
            Request::Stop => self.stop.store(true, Ordering::SeqCst),
            Request::Save => self.save.store(true, Ordering::SeqCst),
        }
    }

    /// Whether a stop was requested.
    pub fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    /// Takes a waiting save request.
    pub fn take_save(&self) -> bool {
        self.save.swap(false, Ordering::SeqCst)
    }
}
