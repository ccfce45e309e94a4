//! The Unix backend of [`SerialPort`](super::SerialPort): a tty opened non-blocking, without
//! becoming the controlling terminal, set to raw mode with `termios`, read after `poll`.

use std::fs::{File, OpenOptions};
use std::io::Read;
use std::os::fd::{AsRawFd, RawFd};
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::time::Duration;

use super::common::ReadEvent;
use crate::error::{Error, Result};

/// An open tty in raw mode.
#[derive(Debug)]
pub(super) struct Port {
    file: File,
}

/// Whether the device node is there.
pub(super) fn may_exist(path: &Path) -> bool {
    path.exists()
}

/// The line speeds every Unix has (POSIX and the BSDs, macOS included).
const BAUDS: [(u32, libc::speed_t); 9] = [
    (1200, libc::B1200),
    (2400, libc::B2400),
    (4800, libc::B4800),
    (9600, libc::B9600),
    (19200, libc::B19200),
    (38400, libc::B38400),
    (57600, libc::B57600),
    (115200, libc::B115200),
    (230400, libc::B230400),
];

/// The faster ones Linux has as well (USB serial adapters run at these).
#[cfg(target_os = "linux")]
const MORE_BAUDS: &[(u32, libc::speed_t)] = &[
    (460800, libc::B460800),
    (500000, libc::B500000),
    (576000, libc::B576000),
    (921600, libc::B921600),
    (1000000, libc::B1000000),
    (1500000, libc::B1500000),
    (2000000, libc::B2000000),
    (3000000, libc::B3000000),
    (4000000, libc::B4000000),
];

#[cfg(not(target_os = "linux"))]
const MORE_BAUDS: &[(u32, libc::speed_t)] = &[];

fn speed(baud: u32) -> Result<libc::speed_t> {
    let mut bauds = BAUDS.iter().chain(MORE_BAUDS);
    bauds
        .find(|(b, _)| *b == baud)
        .map(|(_, s)| *s)
        .ok_or_else(|| {
            let all = BAUDS.iter().chain(MORE_BAUDS);
            let list: Vec<String> = all.map(|(b, _)| b.to_string()).collect();
            Error::Input(format!(
                "--baud {baud} is not supported; use one of {}",
                list.join(", ")
            ))
        })
}

/// Puts the tty `fd` in raw mode (see the module documentation); `baud` also sets the line
/// speed. `path` is only used in error messages.
pub fn set_raw(fd: RawFd, baud: Option<u32>, path: &Path) -> Result<()> {
    let speed = baud.map(speed).transpose()?;
    // SAFETY: termios is plain old data; tcgetattr fills it before it is read.
    let mut t: libc::termios = unsafe { std::mem::zeroed() };
    // SAFETY: fd is an open descriptor owned by the caller; t is a valid termios.
    if unsafe { libc::tcgetattr(fd, &mut t) } != 0 {
        return Err(Error::io(path, not_a_tty(std::io::Error::last_os_error())));
    }
    // SAFETY: t is a valid termios obtained above.
    unsafe { libc::cfmakeraw(&mut t) };
    t.c_cflag |= libc::CREAD | libc::CLOCAL;
    t.c_cc[libc::VMIN] = 0;
    t.c_cc[libc::VTIME] = 0;
    if let Some(s) = speed {
        // SAFETY: t is a valid termios; s is one of the platform's speed constants.
        unsafe {
            libc::cfsetispeed(&mut t, s);
            libc::cfsetospeed(&mut t, s);
        }
    }
    // SAFETY: fd is open and t is a valid termios.
    if unsafe { libc::tcsetattr(fd, libc::TCSANOW, &t) } != 0 {
        return Err(Error::io(path, std::io::Error::last_os_error()));
    }
    Ok(())
}

fn not_a_tty(e: std::io::Error) -> std::io::Error {
    if e.raw_os_error() == Some(libc::ENOTTY) {
        std::io::Error::new(
            e.kind(),
            "not a serial port (a terminal device was expected; see `imucal ports`, or give \
             --from to read a file of captured lines)",
        )
    } else {
        e
    }
}

impl Port {
    /// Opens `path` read-write, non-blocking, without making it the controlling terminal, and
    /// sets raw mode at `baud` bits per second (`None` keeps the current speed).
    pub(super) fn open(path: &Path, baud: Option<u32>) -> Result<Port> {
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(libc::O_NOCTTY | libc::O_NONBLOCK | libc::O_CLOEXEC)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        set_raw(file.as_raw_fd(), baud, path)?;
        Ok(Port { file })
    }

    /// Waits up to `timeout` for bytes and reads what is there into `buf`.
    pub(super) fn read_timeout(
        &mut self,
        buf: &mut [u8],
        timeout: Duration,
    ) -> std::io::Result<ReadEvent> {
        let mut pfd = libc::pollfd {
            fd: self.file.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        };
        let ms = timeout.as_millis().min(i32::MAX as u128) as libc::c_int;
        // SAFETY: pfd is one valid pollfd.
        let n = unsafe { libc::poll(&mut pfd, 1, ms) };
        if n < 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() == std::io::ErrorKind::Interrupted {
                return Ok(ReadEvent::Timeout);
            }
            return Err(e);
        }
        if n == 0 {
            return Ok(ReadEvent::Timeout);
        }
        // Read even on POLLHUP: bytes received before the hang-up are still delivered.
        match self.file.read(buf) {
            Ok(0) => Ok(ReadEvent::Closed),
            Ok(k) => Ok(ReadEvent::Data(k)),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                if pfd.revents & (libc::POLLHUP | libc::POLLERR | libc::POLLNVAL) != 0 {
                    Ok(ReadEvent::Closed)
                } else {
                    Ok(ReadEvent::Timeout)
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => Ok(ReadEvent::Timeout),
            Err(e) if e.raw_os_error() == Some(libc::EIO) => Ok(ReadEvent::Closed),
            Err(e) => Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_unknown_baud_naming_the_choices() {
        let e = speed(12345).unwrap_err().to_string();
        assert!(e.contains("12345") && e.contains("115200"), "{e}");
        assert!(speed(9600).is_ok());
    }

    #[test]
    fn a_regular_file_is_not_a_port() {
        let dir = std::env::temp_dir().join(format!("imucal-port-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("plain.txt");
        std::fs::write(&p, b"1,2,3\n").unwrap();
        let e = Port::open(&p, Some(115200)).unwrap_err().to_string();
        assert!(
            e.contains("plain.txt") && e.contains("not a serial port"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
