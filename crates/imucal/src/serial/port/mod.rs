//! Opening a serial port in raw mode and reading it with a timeout: one [`SerialPort`] type
//! over a backend per operating system, so the recorder never sees an OS.
//!
//! * Unix (Linux, macOS; [`unix`](self) backend): the device node (`/dev/ttyACM0`,
//!   `/dev/ttyUSB0`, `/dev/cu.usbmodem1101`) is opened non-blocking and without becoming the
//!   controlling terminal, then set to raw mode with `termios`: no echo, no line editing, no
//!   CR/LF translation, 8 data bits, no parity, one stop bit, receiver on, modem control
//!   lines ignored. Reads wait with `poll`.
//! * Windows (`windows` backend, the COM port API): the COM port (`COM3`; `COM10` and above
//!   are opened as `\\.\COM10`, which may also be given) with the same 8N1 settings, no flow
//!   control and DTR raised (boards with a native USB port, such as the Arduino Leonardo or
//!   Nano 33, only send once DTR is up). Reads wait with the port's read timeout.
//!
//! Either way a read ends with data, a timeout, or [`ReadEvent::Closed`] when the device is
//! gone (a USB adapter unplugged, a pty master closed).

use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::error::{Error, Result};

mod common;
#[cfg(unix)]
mod unix;
#[cfg(any(windows, test))]
mod win32;
#[cfg(windows)]
mod windows;

#[cfg(unix)]
use unix as backend;
#[cfg(unix)]
pub(crate) use unix::set_raw;
#[cfg(windows)]
use windows as backend;

use common::is_com_name;
pub use common::ReadEvent;

/// An open serial port in raw mode.
#[derive(Debug)]
pub struct SerialPort {
    inner: backend::Port,
    path: PathBuf,
}

impl SerialPort {
    /// Opens the port at `path` and sets raw mode at `baud` bits per second (`None` keeps
    /// the current speed, as for a pseudo-terminal where the speed means nothing).
    ///
    /// A path that cannot be a port on this OS (`COM3` on Linux, `/dev/ttyUSB0` on Windows)
    /// fails with a message naming this OS's port names.
    pub fn open(path: &Path, baud: Option<u32>) -> Result<SerialPort> {
        let inner = backend::Port::open(path, baud).map_err(|e| with_hint(path, e))?;
        Ok(SerialPort {
            inner,
            path: path.to_path_buf(),
        })
    }

    /// The path the port was opened by.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Waits up to `timeout` for bytes and reads what is there into `buf`.
    pub fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> Result<ReadEvent> {
        self.inner
            .read_timeout(buf, timeout)
            .map_err(|e| Error::io(&self.path, e))
    }

    /// Whether a port that went away may be back: its device node exists again (Unix). On
    /// Windows a COM name is not a file, so this is always true and the caller simply tries
    /// [`SerialPort::open`].
    pub fn may_exist(path: &Path) -> bool {
        backend::may_exist(path)
    }
}

/// The port names of this OS, for messages (the Windows backend gives its own).
const NAMES: &str = if cfg!(target_os = "macos") {
    "on macOS serial ports are /dev/cu.usbmodem... or /dev/cu.usbserial-... (see `imucal ports`)"
} else {
    "on Linux serial ports are /dev/ttyACM0, /dev/ttyUSB0, ... (see `imucal ports`)"
};

/// Adds this OS's port names to a "not found" error for a Windows port name off Windows.
fn with_hint(path: &Path, e: Error) -> Error {
    let foreign = !cfg!(windows)
        && path
            .to_str()
            .is_some_and(|n| is_com_name(n.strip_prefix(r"\\.\").unwrap_or(n)));
    match e {
        Error::Io { path, source } if foreign && source.kind() == std::io::ErrorKind::NotFound => {
            let source = std::io::Error::new(source.kind(), format!("{source}; {NAMES}"));
            Error::Io { path, source }
        }
        e => e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn com_names_are_recognised() {
        for n in ["COM3", "com12", "COM10"] {
            assert!(is_com_name(n), "{n}");
        }
        for n in [
            "COM",
            "COMX",
            "COM3a",
            "compass.csv",
            "/dev/ttyACM0",
            "Çom1",
        ] {
            assert!(!is_com_name(n), "{n}");
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_com_name_on_unix_says_what_ports_are_called_here() {
        for name in ["COM3", r"\\.\COM12"] {
            let e = SerialPort::open(Path::new(name), Some(115200))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(name) && e.contains("/dev/tty"), "{e}");
        }
    }
}
