//! Working memory asked for before a large computation, so that a machine (or an
//! address-space limit, `ulimit -v`) without room for it gives a message and exit 1 instead of
//! an abort part way through.
//!
//! Reads already reserve the room for their values fallibly (`io`); this is for what comes
//! after them: a computation's arrays as large as its input.

use crate::error::{Error, Result};

/// Checks that `bytes` bytes of working memory can be had now: reserves them (without
/// touching them) and gives them back. `what` names the work in the message, e.g. "the fit of
/// 4000000 samples". An error of kind `OutOfMemory` (exit 1) when the reservation fails.
///
/// A check, not a guarantee: the work allocates its arrays afterwards. It is sized to the
/// largest array the work holds at once, so that where that one cannot be had the user learns
/// why before any result is half written.
pub fn ensure_room(what: &str, bytes: usize) -> Result<()> {
    let mut probe: Vec<u8> = Vec::new();
    probe
        .try_reserve_exact(bytes)
        .map_err(|_| out_of_memory(what, bytes))
}

/// The error (kind `OutOfMemory`, exit 1) for `bytes` bytes that `what` needed and could not
/// have.
pub fn out_of_memory(what: &str, bytes: usize) -> Error {
    let mib = (bytes as f64 / f64::from(1 << 20)).ceil();
    Error::io(
        what,
        std::io::Error::new(
            std::io::ErrorKind::OutOfMemory,
            format!("out of memory: no room for the {mib} MiB of working memory it needs"),
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Room that exists is found; room that no machine has is refused with the work's name
    /// and the size, as an I/O error (exit 1), never an abort.
    #[test]
    fn room_is_checked_without_aborting() {
        ensure_room("a small table", 1 << 20).unwrap();
        let e = ensure_room("the fit of 1e18 samples", usize::MAX / 2).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("the fit of 1e18 samples"), "{text}");
        assert!(text.contains("out of memory"), "{text}");
        assert_eq!(e.exit_code(), 1);
    }
}
