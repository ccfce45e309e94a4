//! `imucal lab --init DIR`: a commented `lab.toml` guessed from the logs in DIR.
//!
//! Each file is inspected ([`crate::io::inspect`]) and sorted by what it holds, from its name
//! first (`gyro`, `bias` → gyroscope; `mag` → magnetometer; `acc` → accelerometer), else from
//! the norm of its three columns (1 g of gravity, an Earth-sized field) and whether it moved:
//!
//! * a still gyroscope log: the shortest is `[gyro_bias]`, the longest (if longer)
//!   `[gyro_drift]` and `[allan]`;
//! * a moving gyroscope log whose name names an axis (`gyroX90`, `turn_y`): a turn about it in
//!   `[gyro_turns]` (the angle from the digits after the axis, else 90, marked as a guess), with
//!   `bias_from` a still log sharing its name's prefix;
//! * a moving accelerometer or magnetometer log: `[tumble.accel]` / `[tumble.mag]` (a name with
//!   `tumble`, then the longest log, wins);
//! * a MATLAB file with two arrays of one length: `[ellipse]`.
//!
//! The sensor profile comes from inspect's guesses; `rate = 50` is written (and marked as a
//! guess) when the logs have no time column. Every choice is commented with its reason, and
//! the other candidates are listed, so the student checks rather than types.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::io::inspect::{inspect_path, Inspection};
use crate::io::ReadOptions;
use crate::{Error, Result};

/// What one file looks like it holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    GyroStill,
    GyroMoving,
    AccelMoving,
    MagMoving,
    Ellipse,
    Other,
}

struct Candidate {
    name: String,
    rows: usize,
    kind: Kind,
    why: String,
    profile: Option<&'static str>,
    has_time: bool,
    arrays: Vec<String>,
}

/// The axis a file name names (`gyroX90` → 0, `turn_y_plus` → 1), and the digits after it.
fn axis_in_name(stem: &str) -> Option<(usize, Option<f64>)> {
    let s = stem.to_ascii_lowercase();
    let b = s.as_bytes();
    for (i, &c) in b.iter().enumerate() {
        if !matches!(c, b'x' | b'y' | b'z') {
            continue;
        }
        let before_ok = i == 0 || !b[i - 1].is_ascii_alphabetic() || s[..i].ends_with("gyro");
        let after = b.get(i + 1).copied();
        let after_ok = after.is_none_or(|a| !a.is_ascii_alphabetic());
        if before_ok && after_ok {
            let rest = &s[i + 1..];
            let (sign, rest) = match rest.strip_prefix('-') {
                Some(r) => (-1.0, r),
                None => (1.0, rest.strip_prefix('+').unwrap_or(rest)),
            };
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            let angle = digits.parse::<f64>().ok().map(|a| sign * a);
            return Some((usize::from(c - b'x'), angle));
        }
    }
    None
}

fn classify(name: &str, ins: &Inspection) -> (Kind, String) {
    let lower = name.to_ascii_lowercase();
    if ins.format == "matlab" {
        let same_len = ins.arrays.len() >= 2
            && ins.arrays[0].rows * ins.arrays[0].cols == ins.arrays[1].rows * ins.arrays[1].cols;
        if same_len {
            return (
                Kind::Ellipse,
                format!(
                    "a MATLAB file with arrays {}",
                    ins.arrays
                        .iter()
                        .map(|a| a.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            );
        }
        return (Kind::Other, "a MATLAB file without two equal arrays".into());
    }
    let Some(g) = ins.groups.first() else {
        return (
            Kind::Other,
            format!("{} column(s), not three of one sensor", ins.columns),
        );
    };
    let still = g.motion == "still";
    let guess = g.guesses.first().cloned().unwrap_or_default();
    let seen = format!(
        "{} rows, {}, |v| {:.0} ± {:.0}{}",
        ins.rows,
        g.motion,
        g.norm_mean,
        g.norm_std,
        if guess.is_empty() {
            String::new()
        } else {
            format!("; inspect: {guess}")
        }
    );
    let by_name = if lower.contains("gyro") || lower.contains("bias") {
        Some("gyro")
    } else if lower.contains("mag") {
        Some("mag")
    } else if lower.contains("acc") {
        Some("accel")
    } else {
        None
    };
    let sensor = by_name.unwrap_or(if guess.starts_with("accelerometer") {
        "accel"
    } else if guess.starts_with("magnetometer") && !still {
        "mag"
    } else {
        // A still log that is not gravity, or a norm that is not steady: a gyroscope.
        "gyro"
    });
    let how = if by_name.is_some() {
        "named like"
    } else {
        "looks like"
    };
    let kind = match (sensor, still) {
        ("gyro", true) => Kind::GyroStill,
        ("gyro", false) => Kind::GyroMoving,
        ("accel", false) => Kind::AccelMoving,
        ("mag", false) => Kind::MagMoving,
        _ => Kind::Other,
    };
    let what = match sensor {
        "gyro" => "a gyroscope",
        "accel" => "an accelerometer",
        _ => "a magnetometer",
    };
    (kind, format!("{how} {what} ({seen})"))
}

fn profile_of(ins: &Inspection) -> Option<&'static str> {
    let text: String = ins
        .groups
        .iter()
        .flat_map(|g| g.guesses.iter())
        .cloned()
        .collect();
    if text.contains("--profile mpu9250") {
        Some("mpu9250")
    } else if text.contains("--profile bno055") {
        Some("bno055")
    } else {
        None
    }
}

/// `s` as it may stand in a TOML comment: each control character (a newline would end the
/// comment and start a line of TOML) written as its `\u` escape, so a crafted file name can
/// never add a table or a key to the manifest.
fn shown(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c.is_control() {
            let _ = write!(out, "\\u{:04X}", u32::from(c));
        } else {
            out.push(c);
        }
    }
    out
}

/// A TOML string literal.
fn quote(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The text of a commented `lab.toml` for the logs in `dir`.
///
/// Errors: `dir` is not a directory or does not exist ([`Error::Input`]: the user named the
/// wrong thing); it cannot be listed ([`Error::Io`]); no file in it looks like a lab log
/// ([`Error::Input`]).
pub fn guess(dir: &Path) -> Result<String> {
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(Error::Input(format!(
                "--init {}: not a directory; give the folder that holds the lab's logs (--init \
                 writes lab.toml inside it)",
                dir.display()
            )))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Error::Input(format!(
                "--init {}: no such directory; give the folder that holds the lab's logs",
                dir.display()
            )))
        }
        Err(_) => {}
    }
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .filter(|n| !n.starts_with('.') && n != super::manifest::MANIFEST_NAME)
        .collect();
    names.sort();
    let mut cands = Vec::new();
    let mut unread = Vec::new();
    for name in names {
        match inspect_path(&dir.join(&name), &ReadOptions::default()) {
            Ok(ins) => {
                let (kind, why) = classify(&name, &ins);
                cands.push(Candidate {
                    rows: ins.rows,
                    kind,
                    why,
                    profile: profile_of(&ins),
                    has_time: ins.time.is_some(),
                    arrays: ins.arrays.iter().map(|a| a.name.clone()).collect(),
                    name,
                });
            }
            Err(_) => unread.push(name),
        }
    }
    if cands.iter().all(|c| c.kind == Kind::Other) {
        return Err(Error::Input(format!(
            "{}: no file looks like a lab log (three columns of one sensor, or a MATLAB file of x and y arrays); write lab.toml by hand (see docs/lab.md)",
            dir.display()
        )));
    }
    let of = |k: Kind| {
        cands
            .iter()
            .filter(move |c| c.kind == k)
            .collect::<Vec<_>>()
    };
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# lab.toml for {}, written by `imucal lab --init` from what the files look like.\n\
         # Every choice below is a GUESS with its reason: check each, then run\n\
         #   imucal lab --data {} --out results\n\
         # (the keys are described in docs/lab.md).",
        shown(&dir.display().to_string()),
        shown(&dir.display().to_string())
    );

    // [defaults]
    let mut profiles: Vec<&str> = cands.iter().filter_map(|c| c.profile).collect();
    profiles.sort_unstable();
    let profile = profiles
        .iter()
        .max_by_key(|p| profiles.iter().filter(|q| q == p).count())
        .copied();
    let needs_rate = cands
        .iter()
        .any(|c| c.kind != Kind::Other && c.kind != Kind::Ellipse && !c.has_time);
    t += "\n[defaults]\n";
    match profile {
        Some(p) => {
            let _ = writeln!(
                t,
                "profile = {}   # the norms match this sensor's raw counts (see `imucal profiles`)",
                quote(p)
            );
        }
        None => t += "# profile = \"mpu9250\"   # no norm matched a known sensor: set the profile or `scale`\n",
    }
    if needs_rate {
        t += "rate = 50   # Hz: GUESSED, the logs have no time column; set your logger's rate\n";
    }

    // [ellipse]
    if let Some(e) = of(Kind::Ellipse).first() {
        let _ = writeln!(
            t,
            "\n# {}: {}\n[ellipse]\nfile = {}\nx = {}\ny = {}\nmethod = \"lab\"   # or \"general\" for a rotated ellipse",
            shown(&e.name),
            shown(&e.why),
            quote(&e.name),
            quote(&e.arrays[0]),
            quote(&e.arrays[1])
        );
    }

    // Gyro still logs: the shortest for the bias, the longest for drift and Allan.
    let mut still = of(Kind::GyroStill);
    let prefix = |n: &str| {
        n.split(['_', '-'])
            .next()
            .unwrap_or("")
            .to_ascii_lowercase()
    };
    let longest = still.iter().max_by_key(|c| c.rows).map(|c| prefix(&c.name));
    // The bias log: one from the same session as the long log (its name's prefix), else one
    // named "bias", else the shortest.
    let bias_first = |a: &&Candidate, b: &&Candidate| {
        let key = |c: &Candidate| {
            (
                longest.as_deref() != Some(prefix(&c.name).as_str()),
                !c.name.to_ascii_lowercase().contains("bias"),
                c.rows,
            )
        };
        (key(a), &a.name).cmp(&(key(b), &b.name))
    };
    still.sort_by(bias_first);
    let others = |chosen: &str, list: &[&Candidate]| -> String {
        let rest: Vec<&str> = list
            .iter()
            .map(|c| c.name.as_str())
            .filter(|n| *n != chosen)
            .collect();
        if rest.is_empty() {
            String::new()
        } else {
            format!("# other candidates: {}\n", shown(&rest.join(", ")))
        }
    };
    let longest = still.iter().max_by_key(|c| c.rows).copied();
    if let Some(b) = still.first() {
        let _ = write!(
            t,
            "\n# {}: {}\n{}[gyro_bias]\nfile = {}\n",
            shown(&b.name),
            shown(&b.why),
            others(&b.name, &still),
            quote(&b.name)
        );
    }
    if let (Some(l), Some(b)) = (longest, still.first()) {
        if l.rows > b.rows {
            let _ = write!(
                t,
                "\n# {}: the longest still gyroscope log ({} rows)\n[gyro_drift]\nfile = {}\n\n[allan]\nfile = {}\n",
                shown(&l.name),
                l.rows,
                quote(&l.name),
                quote(&l.name)
            );
        }
    }

    // Turns: moving gyro logs whose names name an axis.
    let moving = of(Kind::GyroMoving);
    let mut turns: [Option<(&Candidate, Option<f64>)>; 3] = [None, None, None];
    let mut unnamed = Vec::new();
    for c in &moving {
        let stem = Path::new(&c.name)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or(&c.name);
        match axis_in_name(stem) {
            Some((k, angle)) if turns[k].is_none() => turns[k] = Some((c, angle)),
            _ => unnamed.push(c.name.as_str()),
        }
    }
    if turns.iter().any(Option::is_some) {
        let angles: Vec<f64> = turns.iter().flatten().filter_map(|(_, a)| *a).collect();
        let angle = angles.first().copied();
        t += "\n[gyro_turns]\n";
        match angle {
            Some(a) => {
                let _ = writeln!(t, "angle = {a}   # degrees, from the file names; negative for a turn the other way");
            }
            None => t += "angle = 90   # degrees: GUESSED, no angle in the file names; set the angle turned\n",
        }
        for (k, turn) in turns.iter().enumerate() {
            if let Some((c, _)) = turn {
                let _ = writeln!(
                    t,
                    "{} = {}   # {}",
                    ["x", "y", "z"][k],
                    quote(&c.name),
                    shown(&c.why)
                );
            }
        }
        let turn_prefix = turns.iter().flatten().map(|(c, _)| prefix(&c.name)).next();
        let own = still
            .iter()
            .find(|s| Some(prefix(&s.name)) == turn_prefix && turn_prefix.as_deref() != Some(""));
        if let Some(s) = own {
            let _ = writeln!(
                t,
                "bias_from = {}   # a still log with the turns' name prefix",
                quote(&s.name)
            );
        }
    }
    if !unnamed.is_empty() {
        let _ = writeln!(
            t,
            "# moving gyroscope logs with no axis in their name (not used): {}",
            shown(&unnamed.join(", "))
        );
    }

    // Tumbles.
    for (kind, sensor, field) in [
        (Kind::AccelMoving, "accel", "field = 1.0   # g"),
        (
            Kind::MagMoving,
            "mag",
            "field = \"auto\"   # the fitted mean; or the local field in µT",
        ),
    ] {
        let mut list = of(kind);
        list.sort_by(|a, b| {
            let tumble = |c: &Candidate| !c.name.to_ascii_lowercase().contains("tumble");
            (tumble(a), std::cmp::Reverse(a.rows), &a.name).cmp(&(
                tumble(b),
                std::cmp::Reverse(b.rows),
                &b.name,
            ))
        });
        if let Some(c) = list.first() {
            let _ = write!(
                t,
                "\n# {}: {}\n{}[tumble.{sensor}]\nfile = {}\n{field}\n",
                shown(&c.name),
                shown(&c.why),
                others(&c.name, &list),
                quote(&c.name)
            );
        }
    }

    t += "\n# Six-position calibration: one log per position, e.g.\n\
          # [six_position.accel]\n\
          # x_plus = \"xup.csv\"\n# x_minus = \"xdown.csv\"\n# y_plus = \"yup.csv\"\n\
          # y_minus = \"ydown.csv\"\n# z_plus = \"zup.csv\"\n# z_minus = \"zdown.csv\"\n";
    let unused: Vec<&str> = cands
        .iter()
        .filter(|c| c.kind == Kind::Other)
        .map(|c| c.name.as_str())
        .chain(unread.iter().map(String::as_str))
        .collect();
    if !unused.is_empty() {
        let _ = writeln!(
            t,
            "\n# not used (not a lab log, or not recognised): {}",
            shown(&unused.join(", "))
        );
    }
    Ok(t)
}

/// Writes `DIR/lab.toml` ([`guess`]) atomically and returns its path and text. An existing
/// manifest is replaced only with `force`, and only when it is a regular file of its own:
/// a symbolic link (which could lead out of DIR) or anything else is never written through.
///
/// Errors ([`Error::Input`]): `lab.toml` exists and `force` is not given, or it is a link or
/// not a regular file; else as [`guess`] and [`crate::io::write_atomic`].
pub fn write(dir: &Path, force: bool) -> Result<(PathBuf, String)> {
    let path = dir.join(super::manifest::MANIFEST_NAME);
    let refuse = |why: String| Err(Error::Input(format!("{}: {why}", path.display())));
    match std::fs::symlink_metadata(&path) {
        Ok(m) if m.file_type().is_symlink() => {
            let to = std::fs::read_link(&path).unwrap_or_default();
            return refuse(format!(
                "is a symbolic link (to {}); refusing to write the manifest through it: remove the link, then run --init again",
                to.display()
            ));
        }
        Ok(m) if !m.is_file() => {
            return refuse("exists and is not a regular file; move it away first".into());
        }
        Ok(_) if !force => {
            return refuse("exists; pass --force to replace it with a fresh guess".into());
        }
        _ => {}
    }
    let text = guess(dir)?;
    crate::io::write_atomic(&path, text.as_bytes())?;
    Ok((path, text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_in_file_names() {
        assert_eq!(axis_in_name("part6_gyroX90"), Some((0, Some(90.0))));
        assert_eq!(axis_in_name("turn_y_plus"), Some((1, None)));
        assert_eq!(axis_in_name("Z-180"), Some((2, Some(-180.0))));
        assert_eq!(axis_in_name("Lab4_Part5_GyroData"), None);
        assert_eq!(axis_in_name("part8_tumble_mag_2min"), None);
    }

    #[test]
    fn quoting_is_toml() {
        let q = quote("a \"b\" \\ c");
        let v: toml::Table = format!("k = {q}").parse().unwrap();
        assert_eq!(v["k"].as_str(), Some("a \"b\" \\ c"));
    }
}
