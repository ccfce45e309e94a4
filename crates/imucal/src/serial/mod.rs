//! Serial ports: listing them, recording a device's line stream, and a simulated device on a
//! pseudo-terminal.
//!
//! * [`port`]: open a serial port in raw mode at a baud rate, read with a timeout (termios
//!   on Unix, the COM port API on Windows);
//! * [`ports`]: list the serial ports of this machine with their USB ids (sysfs on Linux, no
//!   libudev; IOKit on macOS; SetupAPI on Windows);
//! * [`mod@line`]: split a byte stream into lines and check each one is a row of numbers;
//! * [`record`]: the recording loop behind `imucal record`;
//! * `device` (Unix only): a simulated sensor board on a pseudo-terminal (`imucal sim
//!   device`); Windows has no pseudo-terminals, and a pair of virtual COM ports (com0com)
//!   plays that part there;
//! * [`signal`]: a stop flag raised by Ctrl-C (and SIGTERM, or the console closing).
//!
//! # Example
//!
//! ```
//! use imucal::serial::line::{classify, LineKind, LineSplitter, Piece};
//!
//! // Bytes as they arrive from a board, a CRLF split across two reads.
//! let mut splitter = LineSplitter::new();
//! let mut rows = Vec::new();
//! for chunk in [&b"booting...\r\n12, -3, 16"[..], b"390\r", b"\n"] {
//!     splitter.feed(chunk, |piece| {
//!         if let Piece::Line(line) = piece {
//!             if let LineKind::Values(v) = classify(line) {
//!                 rows.push(v.join(" "));
//!             }
//!         }
//!     });
//! }
//! assert_eq!(rows, ["12 -3 16390"]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#[cfg(unix)]
pub mod device;
pub mod line;
pub mod port;
pub mod ports;
pub mod record;
pub mod signal;

/// What `imucal sim device` says on Windows, with the alternatives.
#[cfg(windows)]
pub const NO_DEVICE_ON_WINDOWS: &str = "`imucal sim device` is not available on Windows: it \
    needs a pseudo-terminal, which Windows does not have. Instead, install a pair of virtual \
    COM ports (com0com), send on one end and run `imucal record --port COM11` on the other; \
    or record from a file or a pipe with `imucal record --from capture.txt -o log.csv` (a \
    PuTTY log, or the output of `imucal sim tumble`)";
