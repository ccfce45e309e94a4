//! The temporary files of the atomic writes in progress, which `atomic.rs` registers and
//! forgets and its signal handler (`atomic/unix.rs`) removes.

use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

/// Temporary files alive in this process, for the signal handler's cleanup.
static TEMPS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The registry, locked (a panic while it was held does not lose it).
pub(super) fn temps() -> MutexGuard<'static, Vec<PathBuf>> {
    TEMPS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Removes and forgets every file in `list` (the locked registry); returns how many went.
pub(super) fn remove_registered(list: &mut Vec<PathBuf>) -> usize {
    list.drain(..)
        .filter(|p| std::fs::remove_file(p).is_ok())
        .count()
}
