//! The Windows backend of [`SerialPort`](super::SerialPort): a COM port opened for exclusive
//! use, set to 8N1 with DTR and RTS raised ([`DCB_FLAGS`]), read with `ReadFile` under
//! `COMMTIMEOUTS` that return on the first byte or at the timeout ([`read_timeouts`]).

use std::fs::{File, OpenOptions};
use std::io::Read;
use std::os::windows::fs::OpenOptionsExt;
use std::os::windows::io::AsRawHandle;
use std::path::Path;
use std::time::Duration;

use windows_sys::Win32::Devices::Communication::{
    ClearCommError, GetCommState, SetCommState, SetCommTimeouts, COMMTIMEOUTS, DCB, NOPARITY,
    ONESTOPBIT,
};
use windows_sys::Win32::Foundation::HANDLE;

use super::common::ReadEvent;
use super::win32::{device_name, means_gone, open_hint, read_timeouts, DCB_FLAGS};
use crate::error::{Error, Result};

/// An open COM port.
#[derive(Debug)]
pub(super) struct Port {
    file: File,
    timeout: Option<Duration>,
}

/// A COM name is not a file to look for: always worth trying to open.
pub(super) fn may_exist(_path: &Path) -> bool {
    true
}

impl Port {
    /// Opens the COM port `path` (`COM3`, `\\.\COM12`) for exclusive use and sets 8N1 at
    /// `baud` bits per second (`None` keeps the driver's speed).
    pub(super) fn open(path: &Path, baud: Option<u32>) -> Result<Port> {
        let name = device_name(&path.to_string_lossy());
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .share_mode(0)
            .open(&name)
            .map_err(|e| Error::io(path, with_open_hint(e)))?;
        let port = Port {
            file,
            timeout: None,
        };
        port.configure(baud).map_err(|e| Error::io(path, e))?;
        Ok(port)
    }

    fn handle(&self) -> HANDLE {
        self.file.as_raw_handle() as HANDLE
    }

    fn configure(&self, baud: Option<u32>) -> std::io::Result<()> {
        // SAFETY: DCB is plain old data; GetCommState fills it before it is read.
        let mut dcb: DCB = unsafe { std::mem::zeroed() };
        dcb.DCBlength = std::mem::size_of::<DCB>() as u32;
        // SAFETY: the handle is an open COM port; dcb is a valid DCB with its length set.
        if unsafe { GetCommState(self.handle(), &mut dcb) } == 0 {
            return Err(not_a_port(std::io::Error::last_os_error()));
        }
        if let Some(b) = baud {
            dcb.BaudRate = b;
        }
        dcb._bitfield = DCB_FLAGS;
        dcb.ByteSize = 8;
        dcb.Parity = NOPARITY;
        dcb.StopBits = ONESTOPBIT;
        // SAFETY: as above; SetCommState only reads dcb.
        if unsafe { SetCommState(self.handle(), &dcb) } == 0 {
            let e = std::io::Error::last_os_error();
            return Err(match baud {
                Some(b) if e.raw_os_error() == Some(87) => {
                    std::io::Error::new(e.kind(), format!("the driver refuses --baud {b} ({e})"))
                }
                _ => e,
            });
        }
        let mut errors = 0u32;
        // SAFETY: the handle is open; a null COMSTAT pointer is allowed.
        unsafe { ClearCommError(self.handle(), &mut errors, std::ptr::null_mut()) };
        Ok(())
    }

    fn set_timeout(&mut self, timeout: Duration) -> std::io::Result<()> {
        if self.timeout == Some(timeout) {
            return Ok(());
        }
        let (interval, multiplier, constant) = read_timeouts(timeout);
        let t = COMMTIMEOUTS {
            ReadIntervalTimeout: interval,
            ReadTotalTimeoutMultiplier: multiplier,
            ReadTotalTimeoutConstant: constant,
            WriteTotalTimeoutMultiplier: 0,
            WriteTotalTimeoutConstant: 0,
        };
        // SAFETY: the handle is an open COM port; t is a valid COMMTIMEOUTS.
        if unsafe { SetCommTimeouts(self.handle(), &t) } == 0 {
            return Err(std::io::Error::last_os_error());
        }
        self.timeout = Some(timeout);
        Ok(())
    }

    /// Waits up to `timeout` for bytes and reads what is there into `buf`.
    pub(super) fn read_timeout(
        &mut self,
        buf: &mut [u8],
        timeout: Duration,
    ) -> std::io::Result<ReadEvent> {
        if let Err(e) = self.set_timeout(timeout) {
            return gone_or(e);
        }
        match self.file.read(buf) {
            Ok(0) => Ok(ReadEvent::Timeout),
            Ok(n) => Ok(ReadEvent::Data(n)),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => Ok(ReadEvent::Timeout),
            Err(e) => gone_or(e),
        }
    }
}

fn gone_or(e: std::io::Error) -> std::io::Result<ReadEvent> {
    if e.raw_os_error().is_some_and(means_gone) {
        Ok(ReadEvent::Closed)
    } else {
        Err(e)
    }
}

fn with_open_hint(e: std::io::Error) -> std::io::Error {
    match e.raw_os_error().and_then(open_hint) {
        Some(hint) => std::io::Error::new(e.kind(), format!("{e}: {hint}")),
        None => e,
    }
}

/// `GetCommState` fails on a handle that is not a serial port (a file, a console).
fn not_a_port(e: std::io::Error) -> std::io::Error {
    std::io::Error::new(
        e.kind(),
        format!("not a serial port ({e}; see `imucal ports`, or give --from to read a file)"),
    )
}
