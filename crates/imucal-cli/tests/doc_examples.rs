//! The documentation is a test: every ```console block of README.md and docs/*.md is run and
//! its output compared with the real one.
//!
//! A block holds `$ COMMAND` lines, each followed by the output it prints (stderr, then
//! stdout). Commands run through `sh` in one scratch directory per page, in order, with the
//! `imucal` under test first on the PATH; `cargo run --release -p imucal-cli --` stands for
//! `imucal`. `../shared/data` means the shared reference data (`IMUCAL_SHARED_DATA`): pages
//! that use it run in their own test, ignored when the data is absent; `/tmp/` in a command
//! stands for the page's scratch directory. In expected output, `[..]` matches any text
//! within a line and a line `...` any number of lines (timings, platform digits, figures of a
//! benchmark). A line `$ COMMAND  # exit N` expects exit code N (else 0); a command may
//! continue on the next lines after a trailing `\`.
//!
//! Inputs a block needs (a shared log under a short name, a file made by the simulator, a
//! simulated device on a pseudo-terminal) are prepared by hidden lines outside the blocks,
//! run in page order with the blocks' commands:
//!
//! * `<!-- doc: COMMAND -->` runs COMMAND (it must succeed; its output is not shown); a
//!   `cd DIR` changes the directory of the commands after it;
//! * `<!-- doc-file: PATH -->` just before a fenced block writes the block's text to PATH (a
//!   manifest or a log shown on the page is the one the commands read);
//! * `<!-- doc-background: COMMAND -->` starts COMMAND and leaves it running until the page
//!   ends (Unix only: a page with one is skipped elsewhere, as `sim device` needs a pty).
//!
//! Any other fenced block that shows `$ ` commands fails the test (it would not be run), except
//! the benchmark diaries of docs/performance.md, whose figures are measured by hand, and blocks
//! whose first command runs `cargo` or `rustup` (a build for another target, or a test that
//! checks its own printed line against the page, as the firmware example's does).
//!
//! Refresh: `IMUCAL_DOC_EXAMPLES=overwrite cargo test -p imucal-cli --test integration
//! doc_examples` rewrites every output that differs with the real one (then put `[..]` back
//! where a value depends on the machine), so a change of output is one command and a diff.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{Dir, BIN};

/// The shared data as the docs spell it.
const SHARED: &str = "../shared/data";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The pages: README.md and docs/*.md, sorted.
fn pages() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    v.sort();
    v.insert(0, repo().join("README.md"));
    v
}

/// One `$ command` and the output lines the page shows for it.
struct Step {
    /// 1-based line of the command in the page.
    line: usize,
    command: String,
    exit: i32,
    expected: Vec<String>,
    /// Range of the expected lines in the page (0-based, end exclusive).
    span: (usize, usize),
}

/// What a page runs, in page order.
enum Event {
    /// A `$ command` of a console block, its output compared.
    Step(Step),
    /// A hidden `<!-- doc: COMMAND -->` (line, command).
    Setup(usize, String),
    /// A hidden `<!-- doc-background: COMMAND -->` (line, command).
    Background(usize, String),
    /// A hidden `<!-- doc-file: PATH -->` and the text of the block after it (path, text).
    File(String, String),
}

impl Event {
    fn command(&self) -> &str {
        match self {
            Event::Step(s) => &s.command,
            Event::Setup(_, c) | Event::Background(_, c) | Event::File(c, _) => c,
        }
    }
}

/// The pages whose other blocks may show commands that are not run: the benchmark diaries.
const NOT_RUN: &[&str] = &["performance.md"];

/// The events of a page; a fenced block other than ```console that shows `$ ` commands is an
/// error (returned as its 1-based line).
fn events(text: &str) -> (Vec<Event>, Vec<usize>) {
    let lines: Vec<&str> = text.lines().collect();
    let mut events = Vec::new();
    let mut unrun = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let hidden = |tag: &str| {
            lines[i]
                .trim()
                .strip_prefix(tag)
                .and_then(|r| r.strip_suffix("-->"))
                .map(|c| c.trim().to_string())
        };
        if let Some(c) = hidden("<!-- doc:") {
            events.push(Event::Setup(i + 1, c));
            i += 1;
            continue;
        }
        if let Some(path) = hidden("<!-- doc-file:") {
            i += 1;
            assert!(
                i < lines.len() && lines[i].starts_with("```"),
                "line {i}: `<!-- doc-file: {path} -->` is not followed by a fenced block"
            );
            let start = i + 1;
            i = start;
            while i < lines.len() && !lines[i].starts_with("```") {
                i += 1;
            }
            let body: String = lines[start..i].iter().map(|l| format!("{l}\n")).collect();
            events.push(Event::File(path, body));
            i += 1;
            continue;
        }
        if let Some(c) = hidden("<!-- doc-background:") {
            events.push(Event::Background(i + 1, c));
            i += 1;
            continue;
        }
        if !lines[i].starts_with("```") {
            i += 1;
            continue;
        }
        if lines[i].trim_end() != "```console" {
            let start = i;
            i += 1;
            while i < lines.len() && !lines[i].starts_with("```") {
                let build = |l: &str| {
                    ["$ cargo ", "$ rustup ", "$ CARGO_"]
                        .iter()
                        .any(|p| l.starts_with(p))
                };
                if lines[i].starts_with("$ ")
                    && !build(lines[start + 1])
                    && !unrun.contains(&(start + 1))
                {
                    unrun.push(start + 1);
                }
                i += 1;
            }
            i += 1;
            continue;
        }
        i += 1;
        while i < lines.len() && !lines[i].starts_with("```") {
            let Some(cmd) = lines[i].strip_prefix("$ ") else {
                panic!("line {}: a console block line before any `$ `", i + 1);
            };
            // A command continued on the next lines with a trailing `\`.
            let mut cmd = cmd.to_string();
            while cmd.ends_with('\\') && i + 1 < lines.len() {
                cmd.pop();
                i += 1;
                cmd.push_str(lines[i].trim_start());
            }
            let (command, exit) = match cmd.rsplit_once("  # exit ") {
                Some((c, n)) => (c.trim().to_string(), n.trim().parse().unwrap()),
                None => (cmd.trim().to_string(), 0),
            };
            let line = i + 1;
            i += 1;
            let start = i;
            while i < lines.len() && !lines[i].starts_with("```") && !lines[i].starts_with("$ ") {
                i += 1;
            }
            events.push(Event::Step(Step {
                line,
                command,
                exit,
                expected: lines[start..i].iter().map(|l| l.to_string()).collect(),
                span: (start, i),
            }));
        }
        i += 1;
    }
    (events, unrun)
}

/// Whether `actual` matches the pattern line `want` (`[..]` matches any text).
fn line_matches(want: &str, actual: &str) -> bool {
    let parts: Vec<&str> = want.split("[..]").collect();
    if parts.len() == 1 {
        return want == actual;
    }
    let mut rest = actual;
    for (k, part) in parts.iter().enumerate() {
        if k == 0 {
            let Some(r) = rest.strip_prefix(part) else {
                return false;
            };
            rest = r;
        } else if k == parts.len() - 1 {
            return rest.ends_with(part);
        } else {
            let Some(at) = rest.find(part) else {
                return false;
            };
            rest = &rest[at + part.len()..];
        }
    }
    true
}

/// Whether the output lines match the expected ones (`...` lines match any number of lines).
fn matches(want: &[String], actual: &[String]) -> bool {
    match want.split_first() {
        None => actual.is_empty(),
        Some((w, rest)) if w.trim() == "..." => {
            (0..=actual.len()).any(|skip| matches(rest, &actual[skip..]))
        }
        Some((w, rest)) => {
            actual.first().is_some_and(|a| line_matches(w, a)) && matches(rest, &actual[1..])
        }
    }
}

/// A background command, killed when dropped.
struct Background(std::process::Child);

impl Drop for Background {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Runs a page's events; returns the mismatches, and the page rewritten with real outputs.
fn run_page(page: &Path, shared: &Path) -> (Vec<String>, String) {
    let text = std::fs::read_to_string(page).unwrap();
    let (events, _) = events(&text);
    let scratch = Dir::new("doc-examples");
    let dir = scratch.0.clone();
    let bin = PathBuf::from(BIN);
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let shared_s = shared.display().to_string();
    let tmp_s = format!("{}/", dir.display());
    let mut failures = Vec::new();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cwd = dir.clone();
    let mut background = Vec::new();
    // Replace from the end so that earlier spans stay valid.
    let mut replacements = Vec::new();
    for event in &events {
        let command = event
            .command()
            .replace("cargo run --release -p imucal-cli --", "imucal")
            .replace(SHARED, &shared_s)
            .replace("/tmp/", &tmp_s);
        if let Some(to) = command.strip_prefix("cd ") {
            cwd = cwd.join(to.trim());
            continue;
        }
        let mut sh = Command::new("sh");
        sh.arg("-c")
            .arg(&command)
            .current_dir(&cwd)
            .env("PATH", &path)
            .env_remove("IMUCAL_DOC_EXAMPLES");
        let step = match event {
            Event::Step(step) => step,
            Event::File(path, body) => {
                std::fs::write(cwd.join(path), body).unwrap();
                continue;
            }
            Event::Background(line, _) => {
                // `exec`: the shell becomes the command, so the kill on drop reaches it (a
                // shell that forks would leave it running after the page).
                let mut sh = Command::new("sh");
                sh.arg("-c")
                    .arg(format!("exec {command}"))
                    .current_dir(&cwd)
                    .env("PATH", &path)
                    .env_remove("IMUCAL_DOC_EXAMPLES");
                sh.stdin(std::process::Stdio::null())
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::null());
                let child = sh.spawn().unwrap_or_else(|e| {
                    panic!("{}:{line}: cannot start {command}: {e}", page.display())
                });
                background.push(Background(child));
                continue;
            }
            Event::Setup(line, _) => {
                let out = sh.output().unwrap();
                assert!(
                    out.status.success(),
                    "{}:{line}: the hidden set-up `{command}` failed: {}{}",
                    page.display(),
                    String::from_utf8_lossy(&out.stderr),
                    String::from_utf8_lossy(&out.stdout)
                );
                continue;
            }
        };
        let out = sh.output().unwrap();
        let text = String::from_utf8_lossy(&out.stderr).to_string()
            + &String::from_utf8_lossy(&out.stdout);
        let text = text.replace(&shared_s, SHARED).replace(&tmp_s, "/tmp/");
        let mut actual: Vec<String> = text.lines().map(|l| l.trim_end().to_string()).collect();
        while actual.last().is_some_and(|l| l.is_empty()) {
            actual.pop();
        }
        let mut want: Vec<String> = step
            .expected
            .iter()
            .map(|l| l.trim_end().to_string())
            .collect();
        while want.last().is_some_and(|l| l.is_empty()) {
            want.pop();
        }
        let code = out.status.code().unwrap_or(-1);
        if code != step.exit || !matches(&want, &actual) {
            failures.push(format!(
                "{}:{}: $ {}\nexit {code} (expected {})\n--- expected\n{}\n--- actual\n{}",
                page.display(),
                step.line,
                step.command,
                step.exit,
                want.join("\n"),
                actual.join("\n")
            ));
            replacements.push((step.span, actual));
        }
    }
    drop(background);
    for ((start, end), actual) in replacements.into_iter().rev() {
        lines.splice(start..end, actual);
    }
    (failures, lines.join("\n") + "\n")
}

/// Runs the pages that do (or do not) use the shared data.
fn run_pages(with_shared: bool) {
    let shared = imucal_testdata::shared_dir();
    let overwrite = std::env::var("IMUCAL_DOC_EXAMPLES").is_ok_and(|v| v == "overwrite");
    let mut failures = Vec::new();
    let mut ran = 0;
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let (events, unrun) = events(&text);
        let name = page.file_name().unwrap().to_str().unwrap();
        if !NOT_RUN.contains(&name) && !with_shared {
            for line in unrun {
                failures.push(format!(
                    "{}:{line}: a block shows `$ ` commands but is not ```console, so it is not run",
                    page.display()
                ));
            }
        }
        let uses_shared = events.iter().any(|e| e.command().contains(SHARED));
        if uses_shared != with_shared {
            continue;
        }
        let needs_pty = events.iter().any(|e| matches!(e, Event::Background(..)));
        if needs_pty && !cfg!(unix) {
            eprintln!(
                "note: skipping {}: its simulated device needs a pty",
                page.display()
            );
            continue;
        }
        if uses_shared && !shared.is_dir() {
            assert!(
                !imucal_testdata::required(),
                "{} is missing",
                shared.display()
            );
            eprintln!("note: skipping {}: no shared data", page.display());
            continue;
        }
        ran += 1;
        let (f, rewritten) = run_page(&page, &shared);
        if overwrite && !f.is_empty() {
            std::fs::write(&page, rewritten).unwrap();
        }
        failures.extend(f);
    }
    assert!(ran > 0, "no page ran");
    assert!(
        failures.is_empty() || overwrite,
        "{} doc example(s) differ from the real output (refresh: IMUCAL_DOC_EXAMPLES=overwrite):\n\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}

#[test]
fn doc_examples_on_generated_data() {
    run_pages(false);
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn doc_examples_on_the_shared_data() {
    run_pages(true);
}

#[test]
fn the_matcher_honours_placeholders() {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    assert!(matches(
        &s(&["read 3 rows in [..] s"]),
        &s(&["read 3 rows in 0.25 s"])
    ));
    assert!(!matches(
        &s(&["read 3 rows in [..] s"]),
        &s(&["read 4 rows in 0.25 s"])
    ));
    assert!(matches(&s(&["a", "...", "z"]), &s(&["a", "b", "c", "z"])));
    assert!(matches(&s(&["a", "...", "z"]), &s(&["a", "z"])));
    assert!(matches(&s(&["a", "  ...", "z"]), &s(&["a", "b", "z"])));
    assert!(!matches(&s(&["a", "z"]), &s(&["a", "b", "z"])));
}

#[test]
fn hidden_set_up_lines_and_unrun_blocks_are_found() {
    let page = "<!-- doc: imucal sim tumble -o t.csv -->\n\n```console\n$ imucal fit t.csv\nok\n```\n\n<!-- doc-background: imucal sim device --link /tmp/imu -->\n```text\n$ imucal record\n```\n";
    let (ev, unrun) = events(page);
    assert_eq!(unrun, vec![9]);
    assert!(matches!(&ev[0], Event::Setup(1, c) if c == "imucal sim tumble -o t.csv"));
    assert!(
        matches!(&ev[1], Event::Step(s) if s.command == "imucal fit t.csv" && s.expected == ["ok"])
    );
    assert!(matches!(&ev[2], Event::Background(8, c) if c == "imucal sim device --link /tmp/imu"));
    let (ev, _) =
        events("<!-- doc-file: d/lab.toml -->\n```toml\n[allan]\nfile = \"a.csv\"\n```\n");
    assert!(
        matches!(&ev[..], [Event::File(p, t)] if p == "d/lab.toml" && t == "[allan]\nfile = \"a.csv\"\n")
    );
}

/// Every page with a ```rust block is compiled and run as a doc-test: `crates/imucal/src/lib.rs`
/// includes it (`#[doc = include_str!(...)]` on an item under `cfg(doctest)`).
#[test]
fn every_page_with_rust_blocks_is_a_doc_test() {
    let lib = std::fs::read_to_string(repo().join("crates/imucal/src/lib.rs")).unwrap();
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        if !text.lines().any(|l| l.trim_end() == "```rust") {
            continue;
        }
        let rel = page.strip_prefix(repo()).unwrap().display().to_string();
        let include = format!("#[doc = include_str!(\"../../../{rel}\")]");
        assert!(
            lib.contains(&include),
            "{rel} has Rust blocks that no doc-test runs: add `{include}` to crates/imucal/src/lib.rs"
        );
    }
}
