//! `--help` teaches: every command and subcommand, found by walking `imucal --help`, ends its
//! help (short `-h` and long `--help`) with examples of itself, and lists no option the
//! command refuses.

use crate::common::command;

fn help(path: &[String], flag: &str) -> String {
    let out = command().args(path).arg(flag).output().unwrap();
    assert!(
        out.status.success(),
        "imucal {} {flag} failed",
        path.join(" ")
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The subcommand names listed under `Commands:`, without `help`.
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| *l != "Commands:")
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        // A name is indented by two spaces; a wrapped description by more.
        .filter(|l| !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(String::from)
        .collect()
}

/// Every command path below the top level: `["fit"]`, `["gyro", "bias"]`...
fn commands() -> Vec<Vec<String>> {
    let mut todo = vec![Vec::new()];
    let mut all = Vec::new();
    while let Some(path) = todo.pop() {
        for sub in subcommands(&help(&path, "--help")) {
            let mut p = path.clone();
            p.push(sub);
            todo.push(p.clone());
            all.push(p);
        }
    }
    all
}

#[test]
fn every_commands_help_ends_with_examples_of_it() {
    let all = commands();
    assert!(all.len() >= 20, "found only {all:?}");
    let mut bad = Vec::new();
    for path in &all {
        for flag in ["-h", "--help"] {
            let text = help(path, flag);
            let last = text.trim_end().rsplit("\n\n").next().unwrap_or("");
            let mut lines = last.lines();
            let heading = lines.next().unwrap_or("");
            let lines: Vec<&str> = lines.collect();
            // Each line an example, or the continuation of one ending in `\`: none wrapped.
            let unwrapped = lines.iter().enumerate().all(|(i, l)| {
                l.starts_with("  imucal ") || (i > 0 && lines[i - 1].ends_with('\\'))
            });
            let examples: Vec<&str> = lines
                .iter()
                .copied()
                .filter(|l| l.starts_with("  imucal "))
                .collect();
            let own = format!("imucal {}", path.join(" "));
            let shows_itself = examples.iter().any(|e| {
                e.trim_start().starts_with(&own) || e.contains(&format!(" {}", path.join(" ")))
            });
            if !(heading.starts_with("Example")
                && heading.ends_with(':')
                && shows_itself
                && unwrapped)
            {
                bad.push(format!(
                    "imucal {} {flag}: ends with\n{last}",
                    path.join(" ")
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n\n"));
}

#[test]
fn apply_and_report_do_not_list_the_options_they_refuse() {
    for cmd in ["apply", "report"] {
        let text = help(&[cmd.to_string()], "--help");
        for opt in ["--scale", "--profile"] {
            assert!(!text.contains(&format!("  {opt} ")), "{cmd} lists {opt}");
        }
    }
}

#[test]
fn one_spelling_per_option() {
    let text = help(&["naive".into(), "six-position".into()], "--help");
    assert!(text.contains("--columns <LIST>"), "{text}");
    assert!(!text.contains("--column "), "{text}");
    let lab = help(&["lab".into()], "--help");
    assert!(lab.contains("-o, --output <DIR>"), "{lab}");
}
