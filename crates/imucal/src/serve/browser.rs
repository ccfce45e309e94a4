//! Opening a URL in the user's browser: `xdg-open` (Linux, the BSDs), `open` (macOS),
//! `cmd /C start` (Windows), each started and not waited for.

use std::io;
use std::process::{Command, Stdio};

#[cfg(target_os = "macos")]
mod os {
    /// The program and its arguments that open `url` on macOS.
    pub(super) fn command(url: &str) -> std::io::Result<(&'static str, Vec<String>)> {
        Ok(("open", vec![url.to_string()]))
    }
}

#[cfg(windows)]
mod os {
    /// The program and its arguments that open `url` on Windows: `start`'s first quoted
    /// argument is the window's title, so an empty one comes first. `cmd` would act on its
    /// special characters (`&`, `|`, ...), so a URL holding one is refused.
    pub(super) fn command(url: &str) -> std::io::Result<(&'static str, Vec<String>)> {
        if url.chars().any(|c| "&|<>^%\"\r\n".contains(c)) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("{url}: a character of it means something else to cmd"),
            ));
        }
        let args = ["/C", "start", "", url];
        Ok(("cmd", args.iter().map(|a| a.to_string()).collect()))
    }
}

#[cfg(all(unix, not(target_os = "macos")))]
mod os {
    /// The program and its arguments that open `url` on Linux and the BSDs.
    pub(super) fn command(url: &str) -> std::io::Result<(&'static str, Vec<String>)> {
        Ok(("xdg-open", vec![url.to_string()]))
    }
}

/// Opens `url` in the user's default browser: starts the system's opener (`xdg-open` on
/// Linux and the BSDs, `open` on macOS, `cmd /C start "" URL` on Windows) without waiting
/// for it, its output discarded. The error is the one starting it gave (no opener
/// installed; on Windows, a URL with a character that `cmd` acts on, such as `&`); the caller decides whether to say so. A thread reaps the opener when it
/// ends.
pub fn open_browser(url: &str) -> io::Result<()> {
    let (program, args) = os::command(url)?;
    let mut child = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()?;
    std::thread::spawn(move || child.wait());
    Ok(())
}
