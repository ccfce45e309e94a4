//! Serial ports: listing them, recording a device's line stream, and a simulated device on a
//! pseudo-terminal.
//!
//! * [`port`]: open a tty in raw mode at a baud rate, read with a timeout;
//! * [`ports`]: list the serial ports of this machine (no libudev);
//! * [`mod@line`]: split a byte stream into lines and check each one is a row of numbers;
//! * [`record`]: the recording loop behind `imucal record`;
//! * [`device`]: a simulated sensor board on a pseudo-terminal (`imucal sim device`);
//! * [`signal`]: stop flags set by Ctrl-C / SIGTERM.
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

pub mod device;
pub mod line;
pub mod port;
pub mod ports;
pub mod record;
pub mod signal;
