//! The one stop flag, which the front (`signal/mod.rs`, [`stop_on_signals`](super::stop_on_signals))
//! hands out and the backends (`unix.rs`, `windows.rs`) raise from their handlers.

use std::sync::atomic::AtomicBool;

/// Raised by a signal or console event; never lowered.
pub(super) static STOP: AtomicBool = AtomicBool::new(false);
