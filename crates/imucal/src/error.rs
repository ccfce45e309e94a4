//! The library's error type.
//!
//! Every fallible public function returns [`Result`]. The variants sort failures by what the
//! user must do about them, which is also how the CLI picks its exit code
//! ([`Error::exit_code`]).
//!
//! # Example
//!
//! ```
//! use imucal::io::{read_bytes, ReadOptions};
//!
//! // A log with no numbers at all: a typed error with the file's name, and exit code 2.
//! let err = read_bytes("notes.txt", b"hello\nworld\n", &ReadOptions::default()).unwrap_err();
//! assert!(err.to_string().starts_with("notes.txt"), "{err}");
//! assert_eq!(err.exit_code(), 2);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::PathBuf;

use crate::io::ReadError;

/// Shorthand for `std::result::Result<T, imucal::Error>`.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why an imucal operation failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A log could not be read or parsed; the message names the file, line and reason.
    #[error(transparent)]
    Read(#[from] ReadError),

    /// An argument or a value in the input is invalid (a rate of 0, timestamps that go
    /// backwards, a column that does not exist...). The message says which and where.
    #[error("{0}")]
    Input(String),

    /// The data cannot determine what was asked of it (too few samples, planar or one-sided
    /// coverage, saturation, a log that is not still). The message says what is missing and
    /// what the user should record instead.
    #[error("{0}")]
    Degenerate(String),

    /// A calibration file is malformed or of an unknown schema version.
    #[error("{path}: {message}")]
    CalFile {
        /// The calibration file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },

    /// An input the user named cannot be opened (missing, permission denied): exit code 2,
    /// like any other input that cannot be used.
    #[error("{}: cannot read it: {source}", path.display())]
    Unreadable {
        /// The input file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },

    /// Reading or writing a file failed at the operating-system level.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or device.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl Error {
    /// The process exit code the CLI uses for this error:
    /// `2` bad usage, or an input that cannot be used (missing, unreadable, invalid; also
    /// clap's code for bad usage), `3` data that cannot support the requested analysis,
    /// `1` the operating system failed during the run (an output cannot be written, the disk
    /// is full, a device went away).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Read(_) | Error::Input(_) | Error::CalFile { .. } | Error::Unreadable { .. } => {
                2
            }
            Error::Degenerate(_) => 3,
            Error::Io { .. } => 1,
        }
    }

    /// An input that cannot be opened ([`Error::Unreadable`]).
    pub fn unreadable(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Unreadable {
            path: path.into(),
            source,
        }
    }

    /// Wraps an `std::io::Error` with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
