//! What the port's front (`port/mod.rs`, [`SerialPort`](super::SerialPort)) and its backends
//! (`unix.rs`, `windows.rs`, `win32.rs`) share: what a read saw, and the COM name rule.

/// What one [`SerialPort::read_timeout`](super::SerialPort::read_timeout) saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReadEvent {
    /// This many bytes were read into the buffer.
    Data(usize),
    /// Nothing arrived within the timeout (or a signal interrupted the wait).
    Timeout,
    /// The device went away: a hang-up, `EIO` (a USB adapter unplugged, a pty master
    /// closed), end of file, or on Windows the driver's "device removed" / "access denied"
    /// after an unplug.
    Closed,
}

/// Whether `name` is a Windows COM port name: `COM` (any case) and a number.
pub(super) fn is_com_name(name: &str) -> bool {
    name.get(..3).is_some_and(|p| p.eq_ignore_ascii_case("com"))
        && name.len() > 3
        && name[3..].bytes().all(|b| b.is_ascii_digit())
}
