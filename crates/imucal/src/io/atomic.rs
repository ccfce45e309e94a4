//! Output files that never destroy what was there: regular files are replaced atomically,
//! devices and FIFOs are written into, and temporary files never outlive a failure.
//!
//! [`AtomicFile::create`] looks at what the output path names first:
//!
//! * nothing yet, or a regular file (also through a symbolic link): the output is written to a
//!   hidden temporary file beside the target (`.NAME.PID.N.tmp`), flushed, synced and renamed
//!   onto it on [`AtomicFile::commit`], so readers see the old file or the complete new one.
//!   A replaced file keeps its permission bits (a mode-600 calibration stays 600), and a
//!   symbolic link stays a link: the file it points to is replaced;
//! * a device or FIFO (`/dev/null`, `/dev/stdout`, a named pipe): the output is written
//!   straight into it, never replaced by a regular file;
//! * exactly `-` ([`crate::io::is_stdio`]): the output is written to standard output, never
//!   to a file named `-` (`./-` is that file); [`stdout_holds_output`] then says so;
//! * a directory, a dangling symbolic link, or a path whose directory does not exist:
//!   refused with [`Error::Input`] naming the path the user gave.
//!
//! The temporary file is removed on every failure: a write or sync error (a full disk), a
//! failed rename, an early return that drops the [`AtomicFile`], and, once the program has
//! called [`remove_temp_files_on_signals`], SIGINT, SIGTERM and SIGHUP.

use std::fs::{File, Metadata, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crate::error::{Error, Result};

mod registry;
#[cfg(unix)]
mod unix;

use registry::{remove_registered, temps};

/// Makes temporary names unique within the process.
static COUNTER: AtomicU64 = AtomicU64::new(0);
/// An output (`-`) was written to standard output.
static STDOUT_USED: AtomicBool = AtomicBool::new(false);
/// Standard output was closed when the program started ([`note_stdout_closed`]).
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Tells the outputs that standard output was closed when the program started (`>&-`: the
/// runtime then holds `/dev/null` there): an output `-` then fails ([`Error::Io`], naming
/// standard output) instead of vanishing.
pub fn note_stdout_closed() {
    STDOUT_CLOSED.store(true, Ordering::SeqCst);
}

/// Whether an output spelled `-` was written to standard output by this process: a program
/// that prints its result on stdout too then prints it elsewhere (stdout holds only that
/// output).
pub fn stdout_holds_output() -> bool {
    STDOUT_USED.load(Ordering::SeqCst)
}

/// Standard output as a file of its own (a duplicate of its descriptor), after flushing what
/// the program printed there before.
fn stdout_file() -> std::io::Result<File> {
    if STDOUT_CLOSED.load(Ordering::SeqCst) {
        return Err(std::io::Error::other(
            "it is closed, so the output cannot be written; redirect it to a file",
        ));
    }
    std::io::stdout().flush()?;
    #[cfg(unix)]
    {
        use std::os::fd::AsFd;
        Ok(File::from(std::io::stdout().as_fd().try_clone_to_owned()?))
    }
    #[cfg(windows)]
    {
        use std::os::windows::io::AsHandle;
        Ok(File::from(
            std::io::stdout().as_handle().try_clone_to_owned()?,
        ))
    }
    #[cfg(not(any(unix, windows)))]
    {
        Err(std::io::Error::new(
            std::io::ErrorKind::Unsupported,
            "standard output cannot be opened as a file here; give a file name",
        ))
    }
}

/// Removes every temporary file of an atomic write still in progress in this process (what
/// the signal handler does before the process ends). Returns how many were removed.
pub fn remove_temp_files() -> usize {
    remove_registered(&mut temps())
}

/// Makes SIGINT (Ctrl-C), SIGTERM and SIGHUP remove the temporary files of unfinished atomic
/// writes before the process ends by the signal as it would have (its exit status still says
/// which signal). A signal whose handling the program already changed (ignored, or handled,
/// as `imucal record` does to stop cleanly) is left alone. Call once, early in `main`.
///
/// On Unix this installs an async-signal-safe handler that writes the signal number to a pipe,
/// and a thread that reads it, removes the files and re-raises the signal. Elsewhere it does
/// nothing: on Windows, Ctrl-C ends the process without cleanup and a hidden `.NAME.PID.N.tmp`
/// file may remain beside the output.
pub fn remove_temp_files_on_signals() -> std::io::Result<()> {
    #[cfg(unix)]
    {
        unix::install()
    }
    #[cfg(not(unix))]
    {
        Ok(())
    }
}

/// Writes `bytes` to `path` as [`AtomicFile`] does: readers see the old file or the complete
/// new one, never a partial write.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes).map_err(|e| Error::io(path, e))?;
    f.commit()
}

/// The longest target name a temporary name repeats, in bytes: with the dot, the process id
/// and the counter (`.NAME.PID.N.tmp`) it stays within the 255 bytes a file name may have on
/// every common file system, so an output whose own name is legal can always be written.
const TEMP_STEM_MAX: usize = 200;

/// The part of the target's name a temporary name starts with: the whole name, or its first
/// [`TEMP_STEM_MAX`] bytes (cut at a character boundary where the name is Unicode).
fn temp_stem(name: &std::ffi::OsStr) -> std::ffi::OsString {
    if name.len() <= TEMP_STEM_MAX {
        return name.to_os_string();
    }
    let lossy = name.to_string_lossy();
    let mut end = TEMP_STEM_MAX;
    while !lossy.is_char_boundary(end) {
        end -= 1;
    }
    std::ffi::OsString::from(&lossy[..end])
}

/// A registered temporary file, removed when dropped unless [`TempGuard::keep`] was called.
struct TempGuard {
    path: PathBuf,
}

impl TempGuard {
    /// Creates a new, unique temporary file beside `target` (in `dir`), registered for cleanup.
    fn create(dir: &Path, target: &Path) -> Result<(TempGuard, File)> {
        let name = temp_stem(target.file_name().unwrap_or_default());
        let mut list = temps();
        loop {
            let mut temp_name = std::ffi::OsString::from(".");
            temp_name.push(&name);
            temp_name.push(format!(
                ".{}.{}.tmp",
                std::process::id(),
                COUNTER.fetch_add(1, Ordering::Relaxed)
            ));
            let path = dir.join(temp_name);
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(file) => {
                    list.push(path.clone());
                    return Ok((TempGuard { path }, file));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(Error::io(target, e)),
            }
        }
    }

    /// The file became the target: forget it without removing it.
    fn keep(self) {
        let mut list = temps();
        list.retain(|p| *p != self.path);
        std::mem::forget(self);
    }
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        let mut list = temps();
        let _ = std::fs::remove_file(&self.path);
        list.retain(|p| *p != self.path);
    }
}

/// How an output is written.
enum Mode {
    /// A temporary file renamed onto the target.
    Replace { temp: TempGuard },
    /// Straight into an existing device or FIFO.
    Direct,
}

/// A file being written: a temporary file in the target's directory that becomes the target
/// on [`AtomicFile::commit`], or a device / FIFO written directly (see the module docs).
/// Dropped without commit, the temporary file is removed and the target is left untouched.
pub struct AtomicFile {
    /// The path the user gave, for messages.
    given: PathBuf,
    /// The file that is replaced (the given path with symbolic links resolved).
    target: PathBuf,
    mode: Mode,
    out: Option<BufWriter<File>>,
}

/// What an output path names now.
enum Existing {
    /// Nothing: a new file in `dir`.
    Missing { dir: PathBuf },
    /// A regular file (symbolic links followed): replace `real`, keeping `meta`'s permissions.
    Regular { real: PathBuf, meta: Metadata },
    /// A device, FIFO or socket: write into it.
    Special,
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Classifies an output path, refusing the ones no output can go to.
fn classify(path: &Path) -> Result<Existing> {
    let refuse = |why: String| {
        Err(Error::Input(format!(
            "cannot write {}: {why}",
            path.display()
        )))
    };
    if path.file_name().is_none() {
        return refuse("not a file name".into());
    }
    if ends_with_separator(path) {
        return refuse(
            "the name ends with a path separator, so it names a directory; give a file name".into(),
        );
    }
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => refuse("it is a directory; give a file name".into()),
        Ok(m) if m.is_file() => {
            let link = std::fs::symlink_metadata(path).is_ok_and(|l| l.file_type().is_symlink());
            let real = if link {
                path.canonicalize().map_err(|e| Error::io(path, e))?
            } else {
                path.to_path_buf()
            };
            Ok(Existing::Regular { real, meta: m })
        }
        Ok(_) => Ok(Existing::Special),
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
            ) =>
        {
            if std::fs::symlink_metadata(path).is_ok() {
                let to = std::fs::read_link(path).unwrap_or_default();
                return refuse(format!(
                    "it is a symbolic link to {}, which does not exist",
                    to.display()
                ));
            }
            let dir = parent_dir(path);
            match std::fs::metadata(&dir) {
                Ok(d) if d.is_dir() => Ok(Existing::Missing { dir }),
                Ok(_) => refuse(format!("{} is not a directory", dir.display())),
                Err(e) if e.kind() == std::io::ErrorKind::NotADirectory => refuse(format!(
                    "a part of {} is a file, not a directory",
                    dir.display()
                )),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => refuse(format!(
                    "the directory {} does not exist; create it first",
                    dir.display()
                )),
                Err(e) => Err(Error::io(&dir, e)),
            }
        }
        Err(e) => Err(Error::io(path, e)),
    }
}

/// Whether the path as given ends with a separator (`out/`, on Windows also `out\\`): the
/// user meant a directory, which `Path` would otherwise read as the file `out`.
fn ends_with_separator(path: &Path) -> bool {
    let bytes = path.as_os_str().as_encoded_bytes();
    bytes
        .last()
        .is_some_and(|&b| std::path::is_separator(char::from(b)))
}

/// Checks, before any work, that an [`AtomicFile`] could be created at `path`: the same
/// refusals ([`Error::Input`]: a directory, a name ending with a separator, a dangling link, a
/// missing or non-directory parent) as [`AtomicFile::create`], without creating anything.
/// Commands call it (through [`super::check_outputs`]) so that an output that cannot be right
/// is exit 2 at once, not a failure after the work.
pub fn check_target(path: &Path) -> Result<()> {
    classify(path).map(|_| ())
}

/// Whether `path` is spelled exactly `-`: standard input as an input, standard output as an
/// output. `./-` and every other spelling name a file.
pub fn is_stdio(path: &Path) -> bool {
    path.as_os_str() == "-"
}

impl AtomicFile {
    /// Starts writing `path` (see the module docs for what each kind of path gets).
    pub fn create(path: &Path) -> Result<AtomicFile> {
        if is_stdio(path) {
            let file = stdout_file().map_err(|e| Error::io("standard output", e))?;
            STDOUT_USED.store(true, Ordering::SeqCst);
            return Ok(AtomicFile {
                given: path.to_path_buf(),
                target: path.to_path_buf(),
                mode: Mode::Direct,
                out: Some(BufWriter::with_capacity(1 << 16, file)),
            });
        }
        let (target, mode, file) = match classify(path)? {
            Existing::Special => {
                let file = OpenOptions::new()
                    .write(true)
                    .open(path)
                    .map_err(|e| Error::io(path, e))?;
                (path.to_path_buf(), Mode::Direct, file)
            }
            Existing::Missing { dir } => {
                let (temp, file) = TempGuard::create(&dir, path)?;
                (path.to_path_buf(), Mode::Replace { temp }, file)
            }
            Existing::Regular { real, meta } => {
                let (temp, file) = TempGuard::create(&parent_dir(&real), path)?;
                // Before any byte is written, so the content is never more exposed than the
                // file it replaces.
                file.set_permissions(meta.permissions())
                    .map_err(|e| Error::io(path, e))?;
                (real, Mode::Replace { temp }, file)
            }
        };
        Ok(AtomicFile {
            given: path.to_path_buf(),
            target,
            mode,
            out: Some(BufWriter::with_capacity(1 << 16, file)),
        })
    }

    /// Flushes the output; for a regular file also syncs it and renames the temporary file
    /// onto the target. On any failure the temporary file is removed and the target is as it
    /// was.
    pub fn commit(mut self) -> Result<()> {
        let io = |e| Error::io(&self.given, e);
        let out = self.out.take().expect("AtomicFile used after commit");
        let file = out.into_inner().map_err(|e| io(e.into_error()))?;
        match std::mem::replace(&mut self.mode, Mode::Direct) {
            Mode::Direct => Ok(()),
            Mode::Replace { temp } => {
                file.sync_all().map_err(io)?;
                drop(file);
                std::fs::rename(&temp.path, &self.target).map_err(io)?;
                temp.keep();
                Ok(())
            }
        }
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.out
            .as_mut()
            .expect("AtomicFile used after commit")
            .write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.out
            .as_mut()
            .expect("AtomicFile used after commit")
            .flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        // The buffered bytes of an abandoned write are discarded, not written: close the file
        // first, then the guard in `mode` removes the temporary file.
        if let Some(out) = self.out.take() {
            let (file, _) = out.into_parts();
            drop(file);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("imucal-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn replaces_whole_or_not_at_all() {
        let dir = scratch("whole");
        let path = dir.join("out.txt");
        write_atomic(&path, b"first").unwrap();
        {
            let mut f = AtomicFile::create(&path).unwrap();
            f.write_all(b"second, abandoned").unwrap();
            // dropped without commit
        }
        assert_eq!(std::fs::read(&path).unwrap(), b"first");
        write_atomic(&path, b"third").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"third");
        assert_eq!(entries(&dir), ["out.txt"], "temporary files left behind");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_rename_removes_the_temporary_file() {
        let dir = scratch("rename");
        let path = dir.join("out.txt");
        let mut f = AtomicFile::create(&path).unwrap();
        f.write_all(b"data").unwrap();
        // The target turns into a non-empty directory before the commit: rename must fail.
        std::fs::create_dir(&path).unwrap();
        std::fs::write(path.join("keep"), b"x").unwrap();
        assert!(f.commit().is_err());
        assert_eq!(entries(&dir), ["out.txt"]);
        assert_eq!(entries(&path), ["keep"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn refuses_directories_and_missing_directories_by_name() {
        let dir = scratch("refuse");
        let e = AtomicFile::create(&dir).err().unwrap().to_string();
        assert!(e.contains("is a directory"), "{e}");
        let missing = dir.join("no/such/dir/out.csv");
        let e = AtomicFile::create(&missing).err().unwrap().to_string();
        assert!(
            e.contains(&format!(
                "{} does not exist",
                dir.join("no/such/dir").display()
            )),
            "{e}"
        );
        assert!(!e.contains(".tmp"), "{e}");
        assert!(entries(&dir).is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_registry_forgets_committed_and_dropped_files() {
        let dir = scratch("registry");
        let path = dir.join("a.txt");
        let f = AtomicFile::create(&path).unwrap();
        let temp = match &f.mode {
            Mode::Replace { temp } => temp.path.clone(),
            Mode::Direct => unreachable!(),
        };
        assert!(temps().contains(&temp));
        f.commit().unwrap();
        assert!(!temps().contains(&temp));
        let g = AtomicFile::create(&path).unwrap();
        drop(g);
        assert_eq!(entries(&dir), ["a.txt"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn keeps_permission_bits_and_symbolic_links() {
        use std::os::unix::fs::PermissionsExt;
        let dir = scratch("mode");
        let real = dir.join("cal.json");
        std::fs::write(&real, b"old").unwrap();
        std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o600)).unwrap();
        let link = dir.join("link.json");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        let mode = std::fs::metadata(&real).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o600);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_written_into_not_replaced() {
        write_atomic(Path::new("/dev/null"), b"discarded").unwrap();
        let m = std::fs::symlink_metadata("/dev/null").unwrap();
        assert!(!m.is_file(), "/dev/null became a regular file");
        let full = Path::new("/dev/full");
        if full.exists() {
            let e = write_atomic(full, &[0u8; 1 << 17]).unwrap_err();
            assert!(matches!(e, Error::Io { .. }), "{e}");
            assert!(!std::fs::metadata(full).unwrap().is_file());
        }
    }
}
