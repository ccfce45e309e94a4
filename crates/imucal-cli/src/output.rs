//! Printing results and errors, and the exit codes they map to.
//!
//! # The message vocabulary
//!
//! Results go to stdout (one JSON object with `--json`); everything else goes to stderr,
//! prefixed by one of three words, chosen by what the event means for the user:
//!
//! * `note:` information, nothing lost and nothing to doubt: where a value came from
//!   (`radius R = 1, from the file's ...`), a file written ([`Ctx::wrote`]: `wrote the plot
//!   to allan.svg`), how long a step took, a step that was not asked for, the comment lines
//!   a log held ([`Ctx::read_report`]). `--quiet` hides them.
//! * `warning:` data was dropped, or a result should be doubted: lines skipped as not data,
//!   saturated samples removed, a step that failed while the others ran, a fit that does not
//!   match the log. Always shown, and repeated in `--json` output where the command has a
//!   `warnings` field.
//! * `error:` the command could not do what was asked; it says why (file, line, what was
//!   expected) and what to do, and the exit code says which kind ([`report_error`]).
//!
//! The same event takes the same word in every command; docs/messages.md lists them for users.
//!
//! Every failed write to standard output is exit code 1: a closed stdout (`>&-`), a full
//! disk, and a reader that went away (`| head`; silently, as a program killed by SIGPIPE).

use std::io::Write;

use serde::Serialize;

/// The name `--json` gives a value (a unit-like enum's serde name, e.g. `return`,
/// `one-way`, `first`), so that text says what JSON says.
pub fn json_name<T: Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(_) => String::new(),
    }
}

/// Flags every command sees.
#[derive(Debug, Clone, Copy)]
pub struct Ctx {
    /// `--json`: print one JSON object on stdout instead of text.
    pub json: bool,
    /// `--quiet`: no progress or notes on stderr.
    pub quiet: bool,
    /// Standard output was closed when the program started (see [`stdout_was_closed`]).
    pub stdout_closed: bool,
}

/// The reader of standard output went away: exit 1 without a message.
#[derive(Debug)]
pub struct StdoutGone;

impl std::fmt::Display for StdoutGone {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("standard output was closed by its reader")
    }
}

impl std::error::Error for StdoutGone {}

impl Ctx {
    /// Standard output, or an error when it was closed before the program started (whatever
    /// is written there would be lost).
    pub fn stdout(&self) -> anyhow::Result<std::io::StdoutLock<'static>> {
        if self.stdout_closed {
            anyhow::bail!(imucal::Error::io(
                "standard output",
                std::io::Error::other(
                    "it is closed, so the result cannot be printed; redirect it to a file"
                )
            ));
        }
        Ok(std::io::stdout().lock())
    }

    /// Prints `value` as JSON with `--json`, else the text `human` renders: on stdout, or on
    /// stderr when an output spelled `-` already went to stdout (which then holds only it).
    pub fn emit<T: Serialize>(
        &self,
        value: &T,
        human: impl FnOnce() -> String,
    ) -> anyhow::Result<()> {
        let mut text = if self.json {
            serde_json::to_string_pretty(value)?
        } else {
            human()
        };
        if !text.ends_with('\n') {
            text.push('\n');
        }
        if imucal::io::stdout_holds_output() {
            eprint!("{text}");
            return Ok(());
        }
        let mut out = self.stdout()?;
        let r = out.write_all(text.as_bytes()).and_then(|()| out.flush());
        stdout_result(r)
    }

    /// A note on stderr, unless `--quiet`: information (see the module docs).
    pub fn note(&self, msg: &str) {
        if !self.quiet {
            eprintln!("note: {}", one_line(&imucal::error::tidy_message(msg)));
        }
    }

    /// A warning on stderr (always shown): data dropped or a result to doubt.
    pub fn warn(&self, msg: &str) {
        eprintln!("warning: {}", one_line(&imucal::error::tidy_message(msg)));
    }

    /// What the reader passed over in a log (`source`, as its [`imucal::io::ReadReport`]
    /// says): comment lines as a note (nothing lost), skipped lines and dropped zero rows as a
    /// warning. Every command that reads a log says it so.
    pub fn read_report(&self, source: &str, report: &imucal::io::ReadReport) {
        if let Some(n) = report.note(source) {
            self.note(&n);
        }
        if let Some(w) = report.warning(source) {
            self.warn(&w);
        }
    }

    /// The note for a file written besides the result: `wrote the <what> to <path>`.
    pub fn wrote(&self, what: &str, path: &std::path::Path) {
        self.note(&format!("wrote the {what} to {}", path.display()));
    }
}

/// A name the user gave (a file's path) for a line of text on stdout: shown as in a message
/// on stderr (below), so a newline or terminal escape in a file name cannot forge a line of
/// the result or drive the terminal. `--json` output needs none of this (JSON escapes).
pub fn shown(name: &str) -> std::borrow::Cow<'_, str> {
    one_line(name)
}

/// `msg` as one line of stderr: each control character but a tab (a newline or carriage return
/// in a file name, a terminal escape) shown as its escape (`\n`, `\u{1b}`), so no name can
/// end the message and forge a line of its own (`error: ...`) or drive the terminal.
fn one_line(msg: &str) -> std::borrow::Cow<'_, str> {
    if !msg.chars().any(|c| c.is_control() && c != '\t') {
        return msg.into();
    }
    msg.chars()
        .map(|c| match c {
            '\t' => c.to_string(),
            c if c.is_control() => c.escape_default().to_string(),
            c => c.to_string(),
        })
        .collect::<String>()
        .into()
}

/// The error for a failed write to standard output: [`StdoutGone`] for a broken pipe, else
/// an OS error naming standard output.
pub fn stdout_result(r: std::io::Result<()>) -> anyhow::Result<()> {
    match r {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(StdoutGone.into()),
        Err(e) => Err(imucal::Error::io("standard output", e).into()),
    }
}

/// Prints an error and its causes to stderr (each through [`imucal::error::tidy_message`]:
/// no 300-digit numbers, no megabyte lines) and returns the exit code for it. A cause whose
/// text is already part of what was printed is not repeated.
pub fn report_error(err: &anyhow::Error) -> i32 {
    if err.downcast_ref::<StdoutGone>().is_some() {
        return 1;
    }
    let mut shown = err.to_string();
    eprintln!("error: {}", one_line(&imucal::error::tidy_message(&shown)));
    for cause in err.chain().skip(1) {
        let text = cause.to_string();
        if shown.contains(&text) {
            continue;
        }
        eprintln!(
            "  caused by: {}",
            one_line(&imucal::error::tidy_message(&text))
        );
        shown.push('\n');
        shown.push_str(&text);
    }
    err.chain()
        .find_map(|e| e.downcast_ref::<imucal::Error>())
        .map_or(1, imucal::Error::exit_code)
}

/// Whether standard output was closed when the program started (`imucal ... >&-`).
///
/// On Unix the Rust runtime reopens a closed descriptor 0, 1 or 2 on `/dev/null` before `main`,
/// so writes would vanish without an error, and that `/dev/null` cannot be told from one a
/// caller opened on purpose (a shell's `>/dev/null`, Python's `subprocess.DEVNULL`). So a
/// program constructor, run by the loader before the runtime starts, looks at descriptor 1
/// itself (Linux and the BSDs: `.init_array`; macOS: `__mod_init_func`). Elsewhere: `false`.
pub fn stdout_was_closed() -> bool {
    #[cfg(unix)]
    {
        unix::stdout_closed_at_start()
    }
    #[cfg(not(unix))]
    {
        false
    }
}

#[cfg(unix)]
mod unix {
    use std::sync::atomic::{AtomicBool, Ordering};

    /// Whether descriptor 1 was not open when the loader started the program.
    static CLOSED_AT_START: AtomicBool = AtomicBool::new(false);

    extern "C" fn note_closed_stdout() {
        // SAFETY: F_GETFD on descriptor 1 only reads its flags; it fails (EBADF) when the
        // descriptor is not open.
        if unsafe { libc::fcntl(1, libc::F_GETFD) } == -1 {
            CLOSED_AT_START.store(true, Ordering::Relaxed);
        }
    }

    /// The loader calls the functions listed in this section before `main`, and so before the
    /// Rust runtime's start-up, which is called from `main`.
    #[cfg(not(target_vendor = "apple"))]
    #[used]
    #[link_section = ".init_array"]
    static AT_START: extern "C" fn() = note_closed_stdout;

    /// As above, macOS's section of program constructors.
    #[cfg(target_vendor = "apple")]
    #[used]
    #[link_section = "__DATA,__mod_init_func"]
    static AT_START: extern "C" fn() = note_closed_stdout;

    pub fn stdout_closed_at_start() -> bool {
        CLOSED_AT_START.load(Ordering::Relaxed)
    }
}
