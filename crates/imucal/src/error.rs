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

/// A digit run longer than this in a message is a number the user typed out in full (a
/// 300-digit `--field`): [`tidy_message`] shows it in scientific notation.
const LONG_NUMBER_DIGITS: usize = 24;

/// A message line longer than this many characters (a TOML parser quoting a 1 MB line) is
/// shortened by [`tidy_message`] to its start and end.
const LONG_LINE_CHARS: usize = 1000;

/// A message as it should reach a terminal: every digit run longer than
/// 24 (with its decimal point and fraction) in scientific notation
/// (`1e300`, not 301 digits), and every line longer than 1000 characters cut to its first
/// 400 and last 100 characters around a note of how many were left out. Short messages come
/// back unchanged. The CLI passes every error, warning and note through it.
pub fn tidy_message(msg: &str) -> String {
    let numbers = compact_long_numbers(msg);
    let mut out = String::with_capacity(numbers.len().min(8 * LONG_LINE_CHARS));
    for (i, line) in numbers.split('\n').enumerate() {
        if i > 0 {
            out.push('\n');
        }
        let chars = line.chars().count();
        if chars <= LONG_LINE_CHARS {
            out.push_str(line);
            continue;
        }
        let head: String = line.chars().take(400).collect();
        let tail: String = line.chars().skip(chars - 100).collect();
        out.push_str(&format!(
            "{head} [... {} characters left out ...] {tail}",
            chars - 500
        ));
    }
    out
}

/// [`tidy_message`]'s first step: long digit runs in scientific notation.
fn compact_long_numbers(msg: &str) -> std::borrow::Cow<'_, str> {
    let b = msg.as_bytes();
    let mut out = String::new();
    let (mut done, mut i) = (0, 0);
    while i < b.len() {
        if !b[i].is_ascii_digit() {
            i += 1;
            continue;
        }
        let start = i;
        let mut digits = 0;
        let mut point = false;
        while i < b.len() && (b[i].is_ascii_digit() || (b[i] == b'.' && !point)) {
            point |= b[i] == b'.';
            digits += usize::from(b[i].is_ascii_digit());
            i += 1;
        }
        if digits <= LONG_NUMBER_DIGITS {
            continue;
        }
        // A trailing point ends the sentence, not the number.
        let end = if b[i - 1] == b'.' { i - 1 } else { i };
        if let Ok(v) = msg[start..end].parse::<f64>() {
            out.push_str(&msg[done..start]);
            out.push_str(&format!("{v:e}"));
            done = end;
        }
    }
    if done == 0 {
        return std::borrow::Cow::Borrowed(msg);
    }
    out.push_str(&msg[done..]);
    std::borrow::Cow::Owned(out)
}

/// Why a log could not be read (in `error`, below `io`, which returns it, so that [`Error`]
/// can wrap it without `error` using `io`; `io::ReadError` is this type).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ReadError {
    /// The input's name.
    pub source_name: String,
    /// 1-based line, when the problem is on one line.
    pub line: Option<usize>,
    /// What was expected and what was found.
    pub message: String,
}

impl ReadError {
    /// A read error in `source` (at `line`, if known).
    pub fn new(source: &str, line: Option<usize>, message: impl Into<String>) -> ReadError {
        ReadError {
            source_name: source.to_string(),
            line,
            message: message.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_become_scientific_and_short_ones_stay() {
        let big = format!("--field {} must be positive", 1e300);
        assert_eq!(tidy_message(&big), "--field 1e300 must be positive");
        let tiny = format!("scale {} is too small.", 1.5e-200);
        assert_eq!(tidy_message(&tiny), "scale 1.5e-200 is too small.");
        let plain = "line 12: 16384 counts, 0.00012207031 g, row 1234567890";
        assert_eq!(tidy_message(plain), plain);
    }

    #[test]
    fn long_lines_keep_their_start_and_end() {
        let line = format!("TOML parse error at line 1: {}END", "x".repeat(1_200_000));
        let msg = format!("{line}\nsecond line");
        let t = tidy_message(&msg);
        assert!(t.len() < 700, "{}", t.len());
        assert!(t.starts_with("TOML parse error at line 1: xxx"), "{t}");
        assert!(t.contains("characters left out"), "{t}");
        assert!(t.ends_with("xxEND\nsecond line"), "{t}");
    }
}
