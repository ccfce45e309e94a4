//! Unix: SIGINT, SIGTERM and SIGHUP remove the temporary files of unfinished atomic writes.
//!
//! The handler only writes the signal number to a pipe (`write` is async-signal-safe); a
//! thread blocked on the pipe's other end removes the files, restores the default action and
//! raises the signal again, so the process ends as the signal would have ended it.

use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Once;

/// The pipe's write end, for the handler.
static PIPE_WRITE: AtomicI32 = AtomicI32::new(-1);
static INSTALL: Once = Once::new();

const SIGNALS: [libc::c_int; 3] = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP];

extern "C" fn on_signal(sig: libc::c_int) {
    let byte = sig as u8;
    let fd = PIPE_WRITE.load(Ordering::SeqCst);
    // SAFETY: write(2) is async-signal-safe; `byte` outlives the call. A failed write (full
    // pipe) only means a signal is already pending there.
    unsafe { libc::write(fd, (&byte as *const u8).cast(), 1) };
}

/// Installs the handlers (once per process); see [`super::remove_temp_files_on_signals`].
pub fn install() -> std::io::Result<()> {
    let mut result = Ok(());
    INSTALL.call_once(|| result = install_now());
    result
}

fn install_now() -> std::io::Result<()> {
    let mut fds = [0 as libc::c_int; 2];
    // SAFETY: `fds` has room for the two descriptors pipe(2) writes.
    if unsafe { libc::pipe(fds.as_mut_ptr()) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    for fd in fds {
        // SAFETY: fd is a descriptor pipe(2) just returned; FD_CLOEXEC keeps it out of children.
        unsafe { libc::fcntl(fd, libc::F_SETFD, libc::FD_CLOEXEC) };
    }
    let [read_end, write_end] = fds;
    PIPE_WRITE.store(write_end, Ordering::SeqCst);
    std::thread::Builder::new()
        .name("imucal-temp-cleanup".into())
        .spawn(move || watch(read_end))?;
    ignore_file_size_signal()?;
    for sig in SIGNALS {
        // SAFETY: sigaction is plain old data; a zeroed one is a valid out-parameter.
        let mut old: libc::sigaction = unsafe { std::mem::zeroed() };
        // SAFETY: querying the current action only (null new action).
        if unsafe { libc::sigaction(sig, std::ptr::null(), &mut old) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        if old.sa_sigaction != libc::SIG_DFL {
            // Ignored (nohup) or handled by the program: not ours to change.
            continue;
        }
        // SAFETY: as above; every field we rely on is set below.
        let mut sa: libc::sigaction = unsafe { std::mem::zeroed() };
        sa.sa_sigaction = on_signal as *const () as libc::sighandler_t;
        sa.sa_flags = libc::SA_RESTART;
        // SAFETY: sa.sa_mask is a valid sigset_t inside sa.
        unsafe { libc::sigemptyset(&mut sa.sa_mask) };
        // SAFETY: sa is fully initialised and its handler async-signal-safe.
        if unsafe { libc::sigaction(sig, &sa, std::ptr::null_mut()) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// A write beyond the file-size limit (`ulimit -f`) raises SIGXFSZ, whose default action ends
/// the process at once, leaving the temporary file. Ignored, the write fails with EFBIG
/// instead, and the failed write removes its temporary file as any write error does (exit 1,
/// naming the output). Left alone when the program's caller already changed it.
fn ignore_file_size_signal() -> std::io::Result<()> {
    // SAFETY: sigaction is plain old data; a zeroed one is a valid out-parameter.
    let mut old: libc::sigaction = unsafe { std::mem::zeroed() };
    // SAFETY: querying the current action only (null new action).
    if unsafe { libc::sigaction(libc::SIGXFSZ, std::ptr::null(), &mut old) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    if old.sa_sigaction == libc::SIG_DFL {
        // SAFETY: SIG_IGN for a signal whose default action is to end the process.
        unsafe { libc::signal(libc::SIGXFSZ, libc::SIG_IGN) };
    }
    Ok(())
}

/// Waits for a signal number on the pipe, cleans up, and ends the process by that signal.
fn watch(read_end: libc::c_int) {
    let sig = loop {
        let mut byte = 0u8;
        // SAFETY: reads one byte into `byte` from the pipe this thread owns.
        let n = unsafe { libc::read(read_end, (&mut byte as *mut u8).cast(), 1) };
        if n == 1 {
            break libc::c_int::from(byte);
        }
        if n < 0 && std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted {
            continue;
        }
        return;
    };
    // The registry stays locked until the process ends, so no new temporary file appears.
    let mut list = super::registry::temps();
    super::registry::remove_registered(&mut list);
    // SAFETY: restoring the default action and raising the signal again ends the process the
    // way the signal would have; both calls are made with valid signal numbers.
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
        libc::kill(libc::getpid(), sig);
    }
    // Not reached when the default action is to terminate; exit as shells report signals.
    drop(list);
    std::process::exit(128 + sig);
}
