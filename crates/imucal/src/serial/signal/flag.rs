//! The one stop flag, which the front (`signal/mod.rs`, [`stop_on_signals`](super::stop_on_signals))
//! hands out and the backends (`unix.rs`, `windows.rs`) raise from their handlers.

use std::sync::atomic::{AtomicBool, AtomicI32};

/// Raised by a signal or console event; never lowered.
pub(super) static STOP: AtomicBool = AtomicBool::new(false);

/// The signal that raised [`STOP`] (Unix: its number; Windows: the console event plus one),
/// for [`end_by_received_signal`](super::end_by_received_signal).
pub(super) static RECEIVED: AtomicI32 = AtomicI32::new(0);
