//! Small text files read whole: calibration files, truth files, `lab.toml`.
//!
//! Such a file is at most [`SMALL_FILE_MAX`] bytes (a calibration file is about 1 kB), so a
//! wrong path (`/dev/zero`, a FIFO, a multi-gigabyte log) fails at once with a message instead
//! of filling memory or blocking: the size and the file type are checked before it is opened,
//! and reading stops one byte past the limit whatever the file claims.

use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};

/// Largest small file read, in bytes (4 MiB).
pub const SMALL_FILE_MAX: u64 = 4 << 20;

/// What `meta` is when it is not a regular file (`a directory`, `a device, FIFO or socket`),
/// for messages refusing a path that must name a file: reading a FIFO would wait for a writer,
/// a device may never end.
pub fn not_a_file(meta: &std::fs::Metadata) -> Option<&'static str> {
    if meta.is_file() {
        None
    } else if meta.is_dir() {
        Some("a directory")
    } else {
        Some("a device, FIFO or socket")
    }
}

/// Reads the UTF-8 text of `path`, a regular file of at most [`SMALL_FILE_MAX`] bytes; `what`
/// names the kind of file in messages (`calibration file`).
///
/// Errors: [`Error::Unreadable`] when it cannot be opened, [`Error::Input`] when it is not a
/// regular file, too large, or not UTF-8; [`Error::Io`] when reading fails midway.
pub fn read_small_file(path: &Path, what: &str) -> Result<String> {
    let meta = std::fs::metadata(path).map_err(|e| Error::unreadable(path, e))?;
    let refuse = |why: String| Error::Input(format!("{}: {why}", path.display()));
    if let Some(kind) = not_a_file(&meta) {
        return Err(refuse(format!(
            "is {kind}, not a {what}; give the path of the {what}"
        )));
    }
    let too_big = |n: u64| {
        refuse(format!(
            "is {n} bytes, more than a {what} can be ({} MiB); is this the right file?",
            SMALL_FILE_MAX >> 20
        ))
    };
    if meta.len() > SMALL_FILE_MAX {
        return Err(too_big(meta.len()));
    }
    let file = std::fs::File::open(path).map_err(|e| Error::unreadable(path, e))?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(SMALL_FILE_MAX + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > SMALL_FILE_MAX {
        return Err(too_big(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        refuse(format!(
            "is not UTF-8 text (invalid byte at offset {}), so not a {what}",
            e.utf8_error().valid_up_to()
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_what_is_not_a_small_text_file() {
        let dir = std::env::temp_dir().join(format!("imucal-small-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = read_small_file(&dir, "calibration file").unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        let big = dir.join("big.json");
        std::fs::write(&big, vec![b' '; SMALL_FILE_MAX as usize + 1]).unwrap();
        let e = read_small_file(&big, "calibration file").unwrap_err();
        assert!(
            e.to_string().contains("more than a calibration file"),
            "{e}"
        );
        let bin = dir.join("bin.json");
        std::fs::write(&bin, b"{\xff}").unwrap();
        let e = read_small_file(&bin, "calibration file").unwrap_err();
        assert!(e.to_string().contains("not UTF-8"), "{e}");
        let ok = dir.join("ok.json");
        std::fs::write(&ok, b"{}").unwrap();
        assert_eq!(read_small_file(&ok, "calibration file").unwrap(), "{}");
        let e = read_small_file(&dir.join("missing.json"), "calibration file").unwrap_err();
        assert_eq!(e.exit_code(), 2);
        #[cfg(unix)]
        {
            let e = read_small_file(Path::new("/dev/zero"), "calibration file").unwrap_err();
            assert!(e.to_string().contains("device, FIFO"), "{e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
