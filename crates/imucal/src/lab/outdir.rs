//! The lab's output directory (`imucal lab -o DIR`): what a run may replace there, and
//! writing a run into it.
//!
//! The lab deletes or replaces only regular files it can prove it wrote: the marker
//! [`MARKER`] lists each file of a run with its size and FNV-1a 64 hash, and a file counts as
//! the lab's only while it is a regular file (not a link, not a directory) whose size and
//! hash are the ones listed. Everything else is the user's: a file the marker does not list
//! (or that changed since), a directory, a link, a file that appeared while the lab ran. A
//! run never deletes any of them, and refuses to replace one by a file of its own.
//!
//! `-o .` and `-o LINK` (a symbolic link to a directory) write into the directory they name;
//! the link stays a link. The run's files are written new into a hidden staging directory
//! inside DIR, then each is renamed onto its name in DIR (each file appears whole), and the
//! earlier run's files that the new run does not write are removed. The marker is rewritten
//! before the renames (listing the earlier and the new files) and after them (the new ones),
//! so at every moment each of the lab's files is one the marker lists.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::lab::output::{write_new_files, LabFile};
use crate::{Error, Result};

/// The file that marks a directory as an imucal-lab output.
pub const MARKER: &str = ".imucal-lab";
/// The marker's first line; each line after it is `SIZE HASH NAME` (decimal size, 16 hex
/// digits of FNV-1a 64).
const MARKER_HEAD: &str = "written by imucal lab; size, fnv1a-64 and name of each file:";
/// The files every run writes (refused early when they are the user's).
const ALWAYS: [&str; 2] = ["report.html", "summary.json"];

/// The FNV-1a 64 offset basis: the hash of no bytes.
const FNV_START: u64 = 0xcbf2_9ce4_8422_2325;

/// The FNV-1a 64 hash of `bytes`: what the marker records of each file.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    fnv1a64_on(FNV_START, bytes)
}

/// The FNV-1a 64 hash `h` of some bytes, carried on over `bytes`.
fn fnv1a64_on(h: u64, bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// The FNV-1a 64 hash of the file `path`, read in blocks (any size, little memory).
fn hash_file(path: &Path) -> std::io::Result<u64> {
    use std::io::Read;
    let mut file = std::fs::File::open(path)?;
    let mut buf = vec![0u8; 1 << 16];
    let mut h = FNV_START;
    loop {
        match file.read(&mut buf)? {
            0 => return Ok(h),
            n => h = fnv1a64_on(h, &buf[..n]),
        }
    }
}

/// A file of a run as the marker lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Entry {
    size: u64,
    hash: u64,
}

/// The output directory of a run, checked before any work ([`plan`]).
#[derive(Debug)]
pub struct OutDir {
    /// `-o` as the user gave it, for messages.
    given: PathBuf,
    /// The directory written into (links and `.` resolved; may not exist yet).
    dir: PathBuf,
}

/// A name a run could have written: one plain file name of the lab's kinds.
fn lab_name(name: &str) -> bool {
    let plain = Path::new(name).components().count() == 1
        && !name.contains(['/', '\\'])
        && !name.starts_with('.');
    plain
        && (ALWAYS.contains(&name)
            || [".png", ".svg", ".cal.json"]
                .iter()
                .any(|ext| name.ends_with(ext)))
}

/// The entries the marker in `dir` lists (none when it is missing, not a regular file, or
/// not in this format).
fn marker_entries(dir: &Path) -> BTreeMap<String, Vec<Entry>> {
    let path = dir.join(MARKER);
    let mut out: BTreeMap<String, Vec<Entry>> = BTreeMap::new();
    if !std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
        return out;
    }
    let Ok(text) = crate::io::read_small_file(&path, "lab marker") else {
        return out;
    };
    let mut lines = text.lines();
    if lines.next() != Some(MARKER_HEAD) {
        return out;
    }
    for line in lines {
        let mut parts = line.splitn(3, ' ');
        let (Some(size), Some(hash), Some(name)) = (parts.next(), parts.next(), parts.next())
        else {
            continue;
        };
        if let (Ok(size), Ok(hash)) = (size.parse(), u64::from_str_radix(hash, 16)) {
            if lab_name(name) {
                out.entry(name.to_string())
                    .or_default()
                    .push(Entry { size, hash });
            }
        }
    }
    out
}

/// The names in `dir` that are files of an earlier run, proven now: listed (`listed`, the
/// marker's entries), a regular file, of a listed size and hash.
fn proven(dir: &Path, listed: &BTreeMap<String, Vec<Entry>>) -> Vec<String> {
    listed
        .iter()
        .filter(|(name, entries)| is_listed_file(&dir.join(name), entries))
        .map(|(name, _)| name.clone())
        .collect()
}

/// Whether `path` is a regular file (not a link) with the size and hash of one of `listed`.
fn is_listed_file(path: &Path, listed: &[Entry]) -> bool {
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return false;
    };
    if !meta.is_file() || !listed.iter().any(|e| e.size == meta.len()) {
        return false;
    }
    hash_file(path).is_ok_and(|hash| {
        listed.contains(&Entry {
            size: meta.len(),
            hash,
        })
    })
}

/// The names in `dir` (every kind of entry), lossily as text.
fn entries(dir: &Path) -> Result<Vec<String>> {
    Ok(std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect())
}

/// Checks `-o out` before the lab runs and resolves the directory to write into.
///
/// Errors ([`Error::Input`]): `out` is `-`, exists and is not a directory, is a dangling
/// link; holds files that are not from an earlier run (naming them) without `force`; or
/// holds a `report.html` or `summary.json` of the user's (never replaced, even with `force`).
pub fn plan(out: &Path, force: bool) -> Result<OutDir> {
    crate::io::check_output_dir("-o", out)?;
    let refuse = |why: String| Err(Error::Input(format!("-o {}: {why}", out.display())));
    let dir = match std::fs::metadata(out) {
        Ok(m) if m.is_dir() => out.canonicalize().map_err(|e| Error::io(out, e))?,
        Ok(_) => return refuse("exists and is not a directory".into()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if std::fs::symlink_metadata(out).is_ok() {
                return refuse(
                    "is a symbolic link to nothing; remove it or give a directory".into(),
                );
            }
            return Ok(OutDir {
                given: out.to_path_buf(),
                dir: out.to_path_buf(),
            });
        }
        Err(e) => return Err(Error::io(out, e)),
    };
    let plan = OutDir {
        given: out.to_path_buf(),
        dir,
    };
    let earlier = proven(&plan.dir, &marker_entries(&plan.dir));
    let foreign: Vec<String> = entries(&plan.dir)?
        .into_iter()
        .filter(|e| e != MARKER && !earlier.contains(e))
        .collect();
    if foreign.is_empty() {
        return Ok(plan);
    }
    if !force {
        let shown: Vec<&str> = foreign.iter().take(5).map(String::as_str).collect();
        return refuse(format!(
            "holds files that are not from an imucal lab run ({}{}); choose an empty or new directory, or pass --force to write beside them",
            shown.join(", "),
            if foreign.len() > 5 { ", ..." } else { "" }
        ));
    }
    if let Some(mine) = foreign.iter().find(|f| ALWAYS.contains(&f.as_str())) {
        return Err(plan.not_ours(mine));
    }
    Ok(plan)
}

impl OutDir {
    /// The error for a file of the user's in the way of a file of the run.
    fn not_ours(&self, name: &str) -> Error {
        Error::Input(format!(
            "-o {}: {name} is not a file of an earlier imucal lab run (the marker does not list it as it is); refusing to replace it: move it away or choose another directory",
            self.given.display()
        ))
    }

    /// Writes the run's `files` into the directory (see the module docs), checking again
    /// what is there now: a file of the user's where the run would write one (also one that
    /// appeared while the lab ran) is refused before anything is written.
    ///
    /// Errors: [`Error::Input`] for such a file; [`Error::Io`] for a failed write or rename
    /// (the staging directory is then removed, and every file is the earlier run's or the
    /// new run's).
    pub fn write(&self, files: &[LabFile]) -> Result<()> {
        let dir = &self.dir;
        std::fs::create_dir_all(dir).map_err(|e| Error::io(&self.given, e))?;
        let listed = marker_entries(dir);
        let earlier = proven(dir, &listed);
        for name in files.iter().map(|f| f.name.as_str()).chain([MARKER]) {
            let there = std::fs::symlink_metadata(dir.join(name));
            let ours = earlier.iter().any(|e| e == name)
                || (name == MARKER && there.as_ref().is_ok_and(|m| m.is_file()));
            if there.is_ok() && !ours {
                return Err(self.not_ours(name));
            }
        }
        let new: Vec<(String, Entry)> = files
            .iter()
            .map(|f| {
                let entry = Entry {
                    size: f.bytes.len() as u64,
                    hash: fnv1a64(&f.bytes),
                };
                (f.name.clone(), entry)
            })
            .collect();
        let mut both: Vec<(String, Entry)> = earlier
            .iter()
            .flat_map(|n| listed[n].iter().map(move |e| (n.clone(), e.clone())))
            .collect();
        both.extend(new.iter().cloned());
        self.write_marker(&both)?;
        let staging = dir.join(format!("{MARKER}.new-{}", std::process::id()));
        std::fs::create_dir(&staging).map_err(|e| Error::io(&staging, e))?;
        let moved = write_new_files(files, &staging).and_then(|()| {
            files.iter().try_for_each(|f| {
                std::fs::rename(staging.join(&f.name), dir.join(&f.name))
                    .map_err(|e| Error::io(self.given.join(&f.name), e))
            })
        });
        for f in files {
            let _ = std::fs::remove_file(staging.join(&f.name));
        }
        let _ = std::fs::remove_dir(&staging);
        moved?;
        let gone = earlier.iter().filter(|e| !new.iter().any(|(n, _)| n == *e));
        for name in gone {
            let path = dir.join(name);
            if is_listed_file(&path, &listed[name]) {
                std::fs::remove_file(&path).map_err(|e| Error::io(self.given.join(name), e))?;
            }
        }
        self.write_marker(&new)
    }

    /// Writes the marker listing `entries`, atomically.
    fn write_marker(&self, entries: &[(String, Entry)]) -> Result<()> {
        let mut text = format!("{MARKER_HEAD}\n");
        for (name, e) in entries {
            text += &format!("{} {:016x} {name}\n", e.size, e.hash);
        }
        crate::io::write_atomic(&self.dir.join(MARKER), text.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_reference_values() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    fn file(name: &str, bytes: &[u8]) -> LabFile {
        LabFile {
            name: name.into(),
            bytes: bytes.to_vec(),
            took: std::time::Duration::ZERO,
        }
    }

    /// A rerun replaces and removes the earlier run's files; a file of the run that the user
    /// changed since is no longer the lab's: kept, and the next run refuses to replace it.
    #[test]
    fn only_unchanged_files_of_an_earlier_run_are_replaced_or_removed() {
        let dir = std::env::temp_dir().join(format!("imucal-outdir-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let first = [file("a.png", b"one"), file("report.html", b"r1")];
        plan(&dir, false).unwrap().write(&first).unwrap();
        let second = [file("report.html", b"r2"), file("summary.json", b"{}")];
        plan(&dir, false).unwrap().write(&second).unwrap();
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, [MARKER, "report.html", "summary.json"]);
        assert_eq!(std::fs::read(dir.join("report.html")).unwrap(), b"r2");
        std::fs::write(dir.join("report.html"), b"edited").unwrap();
        let e = plan(&dir, true).unwrap_err().to_string();
        assert!(e.contains("report.html is not a file of an earlier"), "{e}");
        let e = plan(&dir, false).unwrap_err().to_string();
        assert!(
            e.contains("not from an imucal lab run (report.html)"),
            "{e}"
        );
        assert_eq!(std::fs::read(dir.join("report.html")).unwrap(), b"edited");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn only_plain_names_of_the_labs_kinds_can_be_its_files() {
        for ok in [
            "report.html",
            "summary.json",
            "a.png",
            "b.svg",
            "accel.cal.json",
        ] {
            assert!(lab_name(ok), "{ok}");
        }
        for bad in [
            "precious",
            "../x.png",
            "sub/a.png",
            ".hidden.png",
            "notes.txt",
            "",
        ] {
            assert!(!lab_name(bad), "{bad}");
        }
    }
}
