//! Printing results and errors, and the exit codes they map to.
//!
//! # The message vocabulary
//!
//! Results go to stdout (one JSON object with `--json`); everything else goes to stderr,
//! prefixed by one of three words, chosen by what the event means for the user:
//!
//! * `note:` information, nothing lost and nothing to doubt: where a value came from
//!   (`radius R = 1, from the file's ...`), a file written ([`Ctx::wrote`]: `wrote the plot
//!   to allan.svg`), how long a step took, a step that was not asked for. `--quiet` hides them.
//! * `warning:` data was dropped, or a result should be doubted: lines skipped as not data,
//!   saturated samples removed, a step that failed while the others ran, a fit that does not
//!   match the log. Always shown, and repeated in `--json` output where the command has a
//!   `warnings` field.
//! * `error:` the command could not do what was asked; it says why (file, line, what was
//!   expected) and what to do, and the exit code says which kind ([`report_error`]).
//!
//! The same event takes the same word in every command; docs/messages.md lists them for users.

use std::io::Write;

use serde::Serialize;

/// Flags every command sees.
#[derive(Debug, Clone, Copy)]
pub struct Ctx {
    /// `--json`: print one JSON object on stdout instead of text.
    pub json: bool,
    /// `--quiet`: no progress or notes on stderr.
    pub quiet: bool,
}

impl Ctx {
    /// Prints `value` as JSON with `--json`, else the text `human` renders.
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
        let mut out = std::io::stdout().lock();
        match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
            // The reader went away (`imucal ... | head`): that is not a failure of ours.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
            other => Ok(other?),
        }
    }

    /// A note on stderr, unless `--quiet`: information (see the module docs).
    pub fn note(&self, msg: &str) {
        if !self.quiet {
            eprintln!("note: {msg}");
        }
    }

    /// A warning on stderr (always shown): data dropped or a result to doubt.
    pub fn warn(&self, msg: &str) {
        eprintln!("warning: {msg}");
    }

    /// The note for a file written besides the result: `wrote the <what> to <path>`.
    pub fn wrote(&self, what: &str, path: &std::path::Path) {
        self.note(&format!("wrote the {what} to {}", path.display()));
    }
}

/// Prints an error and its causes to stderr and returns the exit code for it.
pub fn report_error(err: &anyhow::Error) -> i32 {
    eprintln!("error: {err}");
    for cause in err.chain().skip(1) {
        eprintln!("  caused by: {cause}");
    }
    err.chain()
        .find_map(|e| e.downcast_ref::<imucal::Error>())
        .map_or(1, imucal::Error::exit_code)
}
