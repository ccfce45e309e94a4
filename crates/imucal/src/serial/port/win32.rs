//! The Windows backend's choices that need no Windows to state or test: the port's line
//! settings, the read time-outs, and which error codes mean that the device is gone.

use std::time::Duration;

/// Win32 `MAXDWORD`.
const MAXDWORD: u32 = u32::MAX;

/// The `DCB` bit field: binary mode (the only mode Windows has), no parity check, no CTS/DSR
/// flow control, DTR and RTS raised and held (`DTR_CONTROL_ENABLE`, `RTS_CONTROL_ENABLE`),
/// no XON/XOFF, no error-character replacement, NUL bytes kept, and no abort on error (so a
/// framing error does not stall every later read).
pub(super) const DCB_FLAGS: u32 = 1 | (1 << 4) | (1 << 12);

/// `COMMTIMEOUTS` read fields (interval, total multiplier, total constant) for a read that
/// returns as soon as any byte is there, or after `timeout` with nothing. A zero timeout
/// returns at once with what is buffered.
pub(super) fn read_timeouts(timeout: Duration) -> (u32, u32, u32) {
    let ms = timeout.as_millis();
    if ms == 0 {
        (MAXDWORD, 0, 0)
    } else {
        // With interval and multiplier MAXDWORD, the constant must lie in 1..MAXDWORD.
        (MAXDWORD, MAXDWORD, ms.min(u128::from(MAXDWORD - 1)) as u32)
    }
}

/// Whether a read's error code means the device went away: the codes the USB serial drivers
/// (usbser, FTDI, CP210x, CH340) return on a handle whose device was unplugged.
pub(super) fn means_gone(code: i32) -> bool {
    const FILE_NOT_FOUND: i32 = 2;
    const ACCESS_DENIED: i32 = 5;
    const INVALID_HANDLE: i32 = 6;
    const BAD_COMMAND: i32 = 22;
    const GEN_FAILURE: i32 = 31;
    const BROKEN_PIPE: i32 = 109;
    const NO_SUCH_DEVICE: i32 = 433;
    const OPERATION_ABORTED: i32 = 995;
    const DEVICE_NOT_CONNECTED: i32 = 1167;
    const DEVICE_REMOVED: i32 = 1617;
    matches!(
        code,
        FILE_NOT_FOUND
            | ACCESS_DENIED
            | INVALID_HANDLE
            | BAD_COMMAND
            | GEN_FAILURE
            | BROKEN_PIPE
            | NO_SUCH_DEVICE
            | OPERATION_ABORTED
            | DEVICE_NOT_CONNECTED
            | DEVICE_REMOVED
    )
}

/// What to tell the user when opening a port failed with `code`, if there is more to say
/// than the system's message.
pub(super) fn open_hint(code: i32) -> Option<&'static str> {
    match code {
        2 | 3 => Some(
            "no such port; on Windows serial ports are named COM1, COM2, ... \
             (see `imucal ports` or the Device Manager)",
        ),
        5 => Some(
            "the port is open in another program (the Arduino IDE's serial monitor, PuTTY, \
             another imucal): close it there first",
        ),
        _ => None,
    }
}

/// The device name to open for a port name: `COM10` and above only open as `\\.\COM10`, so
/// every bare `COMn` gets that prefix; anything else (`\\.\COM3`, a named device) is kept.
pub(super) fn device_name(port: &str) -> String {
    if super::common::is_com_name(port) {
        format!(r"\\.\{port}")
    } else {
        port.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bit positions from the `DCB` declaration in WinBase.h: fBinary 0, fDtrControl 4-5,
    /// fRtsControl 12-13, fAbortOnError 14.
    #[test]
    fn dcb_flags_set_binary_dtr_rts_and_nothing_else() {
        assert_eq!(DCB_FLAGS & 1, 1);
        assert_eq!((DCB_FLAGS >> 4) & 3, 1, "DTR_CONTROL_ENABLE");
        assert_eq!((DCB_FLAGS >> 12) & 3, 1, "RTS_CONTROL_ENABLE");
        assert_eq!(DCB_FLAGS & (1 << 14), 0, "fAbortOnError must be off");
        assert_eq!(DCB_FLAGS.count_ones(), 3);
    }

    #[test]
    fn timeouts_return_on_the_first_byte_or_after_the_wait() {
        assert_eq!(read_timeouts(Duration::ZERO), (u32::MAX, 0, 0));
        assert_eq!(
            read_timeouts(Duration::from_millis(100)),
            (u32::MAX, u32::MAX, 100)
        );
        let (_, _, c) = read_timeouts(Duration::from_secs(u64::MAX));
        assert_eq!(c, u32::MAX - 1);
        // Below a millisecond rounds to an immediate return, never to "wait forever".
        assert_eq!(read_timeouts(Duration::from_micros(300)).2, 0);
    }

    #[test]
    fn unplug_codes_close_other_codes_fail() {
        for code in [5, 22, 31, 995, 1167, 1617] {
            assert!(means_gone(code), "{code}");
        }
        for code in [0, 87, 1460] {
            assert!(!means_gone(code), "{code}");
        }
    }

    #[test]
    fn open_hints_name_the_cause() {
        assert!(open_hint(2).unwrap().contains("COM1"));
        assert!(open_hint(5).unwrap().contains("another program"));
        assert_eq!(open_hint(87), None);
    }

    #[test]
    fn com_names_get_the_device_prefix() {
        assert_eq!(device_name("COM3"), r"\\.\COM3");
        assert_eq!(device_name("com12"), r"\\.\com12");
        assert_eq!(device_name(r"\\.\COM12"), r"\\.\COM12");
        assert_eq!(device_name("COM"), "COM");
        assert_eq!(device_name("COMX"), "COMX");
    }
}
