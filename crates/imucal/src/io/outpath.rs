//! Output paths, checked before any work is done: no output names an input, and no two
//! outputs of one command name the same file (one would silently replace the other).
//!
//! The one spelling rule of every command: a path that is exactly `-` is standard input (as
//! an input) or standard output (as an output), never a file; any other spelling names a file,
//! so `./-` is the file named `-` ([`is_stdio`]).

use std::path::{Path, PathBuf};

pub use super::atomic::is_stdio;
use crate::error::{Error, Result};

/// Whether two paths name the same file: for existing files the same device and inode on
/// Unix (else the same canonical path); for paths that do not exist yet, the same name in the
/// same (canonical) directory, so `x.svg` and `./x.svg` collide before either is written.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return ma.dev() == mb.dev() && ma.ino() == mb.ino();
        }
    }
    match (normalised(a), normalised(b)) {
        (Some(x), Some(y)) => x == y,
        _ => false,
    }
}

/// The canonical path of an existing file, or the canonical directory joined with the file
/// name of one that does not exist yet; `None` when neither can be resolved.
fn normalised(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = p.canonicalize() {
        return Some(c);
    }
    let name = p.file_name()?;
    let dir = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    dir.canonicalize()
        .ok()
        .map(|d| d.join(name))
        .or_else(|| std::path::absolute(p).ok())
}

/// Fails ([`Error::Input`]) when two of `outputs` (each the option that names it and its
/// path) are the same file, when two of them are standard output (`-`), or when an output is
/// one of `inputs` (by any spelling: `x.csv`, `./x.csv`, a link to it). Standard input /
/// output (`-`) is never a file here: `-o -` does not touch an input file named `./-`.
pub fn check_outputs(outputs: &[(&str, &Path)], inputs: &[&Path]) -> Result<()> {
    let real = |p: &Path| !is_stdio(p);
    for (i, (flag, path)) in outputs.iter().enumerate() {
        if !real(path) {
            if let Some((other, _)) = outputs[i + 1..].iter().find(|(_, q)| is_stdio(q)) {
                return Err(Error::Input(format!(
                    "{flag} - and {other} - both go to standard output, where one would be mixed into the other; give one of them a file name"
                )));
            }
            continue;
        }
        super::atomic::check_target(path)?;
        if let Some(input) = inputs.iter().find(|q| real(q) && same_file(path, q)) {
            return Err(Error::Input(format!(
                "{flag} {} is the input {}; refusing to overwrite it, choose another name",
                path.display(),
                input.display()
            )));
        }
        if let Some((other, _)) = outputs[i + 1..]
            .iter()
            .find(|(_, q)| real(q) && same_file(path, q))
        {
            return Err(Error::Input(format!(
                "{flag} and {other} both name {}: one output would replace the other; give each its own file",
                path.display()
            )));
        }
    }
    Ok(())
}

/// Fails ([`Error::Input`], before any work) when the output directory `dir` (named by the
/// option `flag`) cannot be made: it is spelled `-` (standard output cannot hold a directory;
/// `./-` is the directory named `-`), or it, or the nearest part of its path that exists, is
/// not a directory. A directory that exists, or whose missing parts can be created, passes.
pub fn check_output_dir(flag: &str, dir: &Path) -> Result<()> {
    if is_stdio(dir) {
        return Err(Error::Input(format!(
            "{flag} - is standard output, which cannot hold a directory of files; give a directory name (./- for one named -)"
        )));
    }
    let mut at = Some(dir);
    while let Some(p) = at {
        let p = if p.as_os_str().is_empty() {
            Path::new(".")
        } else {
            p
        };
        match std::fs::metadata(p) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(_) if p == dir => {
                return Err(Error::Input(format!(
                    "{flag} {}: it is a file, and this output is a directory of files; give a \
                     directory name",
                    dir.display()
                )))
            }
            Ok(_) => {
                return Err(Error::Input(format!(
                    "{flag} {}: {} is a file, so the directory cannot be made there",
                    dir.display(),
                    p.display()
                )))
            }
            Err(_) => at = p.parent(),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collisions_by_any_spelling() {
        let dir = std::env::temp_dir().join(format!("imucal-outpath-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let a = dir.join("x.svg");
        let b = dir.join(".").join("x.svg");
        let e = check_outputs(&[("-o", &a), ("--plot", &b)], &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("-o and --plot both name"), "{e}");
        check_outputs(&[("-o", &a), ("--plot", &dir.join("y.svg"))], &[]).unwrap();
        std::fs::write(&a, b"in").unwrap();
        let e = check_outputs(&[("--plot", &b)], &[&a])
            .unwrap_err()
            .to_string();
        assert!(e.contains("is the input"), "{e}");
        let e = check_outputs(&[("-o", Path::new("-")), ("--truth", Path::new("-"))], &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("both go to standard output"), "{e}");
        // `-` is standard output, `./-` the file named `-`.
        let dash = dir.join("-");
        std::fs::write(&dash, b"in").unwrap();
        check_outputs(&[("-o", Path::new("-"))], &[&dash]).unwrap();
        let e = check_outputs(&[("-o", &dir.join(".").join("-"))], &[&dash])
            .unwrap_err()
            .to_string();
        assert!(e.contains("is the input"), "{e}");
        check_outputs(&[("-o", Path::new("-")), ("--truth", &dash)], &[]).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
