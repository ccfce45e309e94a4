//! `imucal lab --init DIR`: a commented `lab.toml` guessed from the logs in DIR.
//!
//! Each file's name is read first (`lab::names`: sensor, axis, sign, duration, angle,
//! part number, `tumble`), then its contents ([`crate::io::inspect`]: columns, norm, motion,
//! the sensor they look like):
//!
//! * six logs of one sensor whose names give each axis and sign (`part4_a_X_o+`,
//!   `ACC_reading_negX`, `X_Accel_Down`, `xup`, `-z`, `MAG_reading_maxY` ...), or one MATLAB
//!   file whose arrays are so named (`xpos`, `zAccelDwn`, `magZNeg`): `[six_position.accel]`
//!   / `[six_position.mag]`;
//! * still gyroscope logs (a duration, `bias`, `still` or `hour` in the name, else still by
//!   their contents): the shortest is `[gyro_bias]`, the longest `[gyro_drift]` and
//!   `[allan]`;
//! * gyroscope logs naming one axis: `[gyro_turns]`, a `+angle` and a `−angle` log of one
//!   axis as a `[plus, minus]` pair, the angle from the names (else 90, marked as a guess),
//!   `bias_from` the shortest still log of the same part (part number, else name prefix);
//! * moving accelerometer or magnetometer logs, `tumble` in the name first:
//!   `[tumble.accel]` / `[tumble.mag]`; a file holding both side by side gives each its
//!   columns, split by what each triple looks like;
//! * a MATLAB file with two arrays of one length and no six positions: `[ellipse]`.
//!
//! A duration in a name (`10sec`, `1hour`, `3min`) gives that log's rate, rows / duration; the
//! longest such log gives `[defaults]`' rate, and a step whose log's rate differs by more than
//! 5 % gets its own. Without any, `rate = 50` is written and marked as a guess. Every choice is
//! commented with its reason; every file not placed is listed with why.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::names::{self, NameInfo, Sensor};
use crate::io::inspect::{inspect_path, GroupGuess, Inspection};
use crate::io::ReadOptions;
use crate::{Error, Result};

/// A file `--init` did not put in any step, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Unplaced {
    /// The file's name in the directory.
    pub file: String,
    /// Why it is not used, in words.
    pub reason: String,
}

/// A guessed manifest: its text, and the files it leaves out.
#[derive(Debug, Clone)]
pub struct Guessed {
    /// The text of `lab.toml`.
    pub text: String,
    /// The files of the directory no step reads, each with its reason (also listed as
    /// comments at the end of [`Guessed::text`]).
    pub unplaced: Vec<Unplaced>,
}

/// Two rates agree when they differ by at most this fraction.
const RATE_TOLERANCE: f64 = 0.05;

/// One readable file of the directory.
struct Cand {
    name: String,
    n: NameInfo,
    /// Its contents, when it could be inspected.
    ins: Option<Inspection>,
    /// In a log of several record kinds, the kind read (its label) and the kinds, in words.
    record: Option<(String, String)>,
}

impl Cand {
    fn rows(&self) -> usize {
        self.ins.as_ref().map_or(0, |i| i.rows)
    }

    /// The rate its name gives: rows / the stated duration (Hz), with the words.
    fn named_rate(&self) -> Option<(f64, String)> {
        let (d, words) = self.n.duration.as_ref()?;
        if self.ins.as_ref().is_none_or(|i| i.time.is_some()) || self.rows() < 2 || *d <= 0.0 {
            return None;
        }
        let hz = self.rows() as f64 / d;
        crate::io::check_rate("rate", hz).ok()?;
        Some((
            hz,
            format!(
                "{} rows in {words} ({}'s name)",
                self.rows(),
                shown(&self.name)
            ),
        ))
    }

    /// The duration (s) to rank still logs by: the name's; else an hour for a name that says
    /// `hour`, `drift` or `long` without a number; else the rows at 50 Hz. (The rows break
    /// ties.)
    fn length(&self) -> f64 {
        let rows = self.rows() as f64;
        match &self.n.duration {
            Some(d) => d.0 + rows * 1e-9,
            None if self.n.long => 3600.0 + rows * 1e-9,
            None => rows / 50.0,
        }
    }

    /// The session this log belongs to: its part number, else its name's first word.
    fn session(&self) -> String {
        self.n.part.clone().unwrap_or_else(|| self.n.prefix.clone())
    }
}

/// The sensor a group of three columns looks like (inspect's best guess).
fn group_sensor(g: &GroupGuess) -> Option<Sensor> {
    match g.ranked.first().map(|r| r.sensor.as_str()) {
        Some("accelerometer") => Some(Sensor::Accel),
        Some("magnetometer") => Some(Sensor::Mag),
        Some("gyroscope") => Some(Sensor::Gyro),
        _ => None,
    }
}

/// A log of several record kinds (`Gyro:`, `Accel:` lines), inspected as the one kind a
/// step reads: the kind whose label names a sensor the file name names, else the first with
/// three columns or more, else the first. Returns that kind's inspection and `(label, the
/// kinds in words)`; the inspection as it was when the kind cannot be read.
fn one_kind(
    path: &Path,
    all: Inspection,
    n: &NameInfo,
) -> (Option<Inspection>, Option<(String, String)>) {
    let kinds = &all.records;
    let named = kinds.iter().find(|k| {
        names::read(k.label.trim_start_matches(['$', '!']))
            .sensors
            .iter()
            .any(|s| n.sensors.contains(s))
    });
    let Some(k) = named
        .or_else(|| kinds.iter().find(|k| k.columns.len() >= 3))
        .or(kinds.first())
    else {
        return (Some(all), None);
    };
    let words = format!(
        "{} kinds of record ({})",
        kinds.len(),
        kinds
            .iter()
            .map(|k| k.label.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let opts = ReadOptions {
        record: Some(k.label.clone()),
        ..ReadOptions::default()
    };
    match inspect_path(path, &opts) {
        Ok(one) => (Some(one), Some((k.label.clone(), words))),
        Err(_) => (Some(all), None),
    }
}

/// The 1-based file fields of a group's columns, as `columns = "2,3,4"`.
fn group_fields(ins: &Inspection, g: &GroupGuess) -> Option<String> {
    let fields: Option<Vec<String>> = g
        .columns
        .iter()
        .map(|c| {
            let k = ins.column_names.iter().position(|n| n == c)?;
            Some(
                ins.column_fields
                    .get(k)
                    .copied()
                    .unwrap_or(k + 1)
                    .to_string(),
            )
        })
        .collect();
    fields.map(|f| f.join(","))
}

/// What the file's contents look like, for comments.
fn seen(ins: &Inspection) -> String {
    match ins.groups.first() {
        Some(g) => {
            let guess = g
                .guesses
                .first()
                .map(|s| format!("; inspect: {s}"))
                .unwrap_or_default();
            format!(
                "{} rows, {}, |v| {:.0} ± {:.0}{guess}",
                ins.rows, g.motion, g.norm_mean, g.norm_std
            )
        }
        None => format!("{} rows, {} column(s)", ins.rows, ins.columns),
    }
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

/// A rate as written in the manifest: three decimals at most.
fn rate_text(hz: f64) -> String {
    let s = format!("{hz:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

const AXES: [&str; 3] = ["x", "y", "z"];
const POSITIONS: [&str; 6] = [
    "x_plus", "x_minus", "y_plus", "y_minus", "z_plus", "z_minus",
];

/// The slot (0..6, as [`POSITIONS`]) a name's axis and sign give.
fn slot(n: &NameInfo) -> Option<usize> {
    let (axis, sign) = (n.axis?, n.sign?);
    (n.angle.is_none() && !n.tumble).then_some(2 * axis + usize::from(sign < 0))
}

/// One six-position source: six files, or six arrays of one MATLAB file.
struct SixSource {
    file: Option<String>,
    positions: [String; 6],
    why: String,
    /// How many sensors the source's file name names (a file of one sensor is preferred).
    named: usize,
}

/// One turn file: its name, axis, signed angle (degrees, when named) and why.
struct Turn<'a> {
    c: &'a Cand,
    axis: usize,
    angle: Option<f64>,
}

/// A tumble candidate: a file, the columns of the sensor in it (when it holds more than
/// three), the scale when its values are already physical, and why.
struct TumbleCand<'a> {
    c: &'a Cand,
    columns: Option<String>,
    scale: Option<&'static str>,
    /// Whether the file holds calibrated values (this triple or another).
    calibrated: bool,
    why: String,
}

/// The manifest being written, and which file went where.
struct Out {
    t: String,
    used: BTreeMap<String, String>,
    unplaced: BTreeMap<String, String>,
    /// `[defaults]`' rate (Hz), when one was written.
    rate: Option<f64>,
}

impl Out {
    fn use_file(&mut self, file: &str, step: &str) {
        self.unplaced.remove(file);
        self.used
            .entry(file.to_string())
            .and_modify(|s| {
                if !s.split(", ").any(|x| x == step) {
                    *s += &format!(", {step}");
                }
            })
            .or_insert_with(|| step.to_string());
    }

    fn not_used(&mut self, file: &str, reason: String) {
        if !self.used.contains_key(file) {
            self.unplaced.entry(file.to_string()).or_insert(reason);
        }
    }

    /// A `record` line for a step reading `c`, when `c` holds several record kinds.
    fn own_record(&mut self, c: &Cand) {
        if let Some((label, kinds)) = &c.record {
            let _ = writeln!(
                self.t,
                "record = {}   # the file holds {}; this step reads {}",
                quote(label),
                shown(kinds),
                shown(label)
            );
        }
    }

    /// A `rate` line for a step reading `c`, when its name gives a rate that `[defaults]`
    /// does not.
    fn own_rate(&mut self, c: &Cand) {
        if let Some((hz, why)) = c.named_rate() {
            let agrees = self
                .rate
                .is_some_and(|d| (hz / d - 1.0).abs() <= RATE_TOLERANCE);
            if !agrees {
                let _ = writeln!(
                    self.t,
                    "rate = {}   # Hz: {why}; not [defaults]' rate",
                    rate_text(hz)
                );
            }
        }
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

/// The sensor of a file: the one its name names, else what its first group of three
/// columns looks like.
fn sensor_of(c: &Cand) -> (Option<Sensor>, &'static str) {
    if let Some(s) = c.n.sensor() {
        return (Some(s), "named like");
    }
    let looks = c
        .ins
        .as_ref()
        .and_then(|i| i.groups.first())
        .and_then(group_sensor);
    (looks, "looks like")
}

fn a_sensor(s: Sensor) -> &'static str {
    match s {
        Sensor::Accel => "an accelerometer",
        Sensor::Mag => "a magnetometer",
        Sensor::Gyro => "a gyroscope",
    }
}

/// The six positions among a MATLAB file's arrays, per sensor.
fn matlab_six(c: &Cand, ins: &Inspection) -> Vec<(Sensor, SixSource)> {
    let file_sensors: Vec<Sensor> =
        c.n.sensors
            .iter()
            .copied()
            .filter(|s| *s != Sensor::Gyro)
            .collect();
    let arrays: Vec<(String, NameInfo)> = ins
        .arrays
        .iter()
        .map(|a| (a.name.clone(), names::read(&a.name)))
        .collect();
    let named: Vec<Sensor> = arrays.iter().filter_map(|(_, n)| n.sensor()).collect();
    // Arrays that name no sensor belong to the file's sensor, or to the one of the file's
    // sensors no array names (`xpos` beside `magXPos` in `AccelMagXYZData.m`).
    let unnamed_sensor = match file_sensors.as_slice() {
        [s] => *s,
        many => many
            .iter()
            .copied()
            .find(|s| !named.contains(s))
            .unwrap_or(Sensor::Accel),
    };
    let mut out = Vec::new();
    for sensor in [Sensor::Accel, Sensor::Mag] {
        let mut slots: [Option<String>; 6] = Default::default();
        for (name, n) in &arrays {
            let s = n.sensor().unwrap_or(unnamed_sensor);
            if let (Some(k), true) = (slot(n), s == sensor) {
                slots[k].get_or_insert_with(|| name.clone());
            }
        }
        if let [Some(a), Some(b), Some(c2), Some(d), Some(e), Some(f)] = slots {
            out.push((
                sensor,
                SixSource {
                    file: Some(c.name.clone()),
                    why: format!(
                        "{}: MATLAB arrays named for each axis and sign{}",
                        shown(&c.name),
                        if c.n.sensor() == Some(sensor) {
                            format!(" in a file named like {}", a_sensor(sensor))
                        } else {
                            String::new()
                        }
                    ),
                    positions: [a, b, c2, d, e, f],
                    named: file_sensors.len(),
                },
            ));
        }
    }
    out
}

/// The x and y arrays of a 2-D ellipse file: the two arrays of one length naming axes x and
/// y (`Xmeas`, `Ymeas`), else the file's only two arrays when they have one length; never a
/// file whose arrays name all three axes (`Xrotation`, `Yrotation`, `Zrotation`).
fn ellipse_arrays(ins: &Inspection) -> Option<(String, String)> {
    let len = |a: &crate::io::ArrayInfo| a.rows * a.cols;
    let axis = |k: usize| {
        ins.arrays
            .iter()
            .find(|a| names::read(&a.name).axis == Some(k))
    };
    if axis(2).is_some() {
        return None;
    }
    match (axis(0), axis(1), ins.arrays.as_slice()) {
        (Some(x), Some(y), _) if len(x) == len(y) => Some((x.name.clone(), y.name.clone())),
        (_, _, [a, b]) if len(a) == len(b) => Some((a.name.clone(), b.name.clone())),
        _ => None,
    }
}

/// The text of a commented `lab.toml` for the logs in `dir`, and the files it leaves out.
///
/// Errors: `dir` is not a directory or does not exist ([`Error::Input`]: the user named the
/// wrong thing); it cannot be listed ([`Error::Io`]); no file in it looks like a lab log
/// ([`Error::Input`], naming each file with why it was not placed).
pub fn guess(dir: &Path) -> Result<Guessed> {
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
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .filter(|n| !n.starts_with('.') && n != super::manifest::MANIFEST_NAME)
        .collect();
    files.sort();
    let mut out = Out {
        t: String::new(),
        used: BTreeMap::new(),
        unplaced: BTreeMap::new(),
        rate: None,
    };
    let mut cands = Vec::new();
    for name in files {
        let stem = Path::new(&name)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or(&name)
            .to_string();
        let n = names::read(&stem);
        let (ins, err) = match inspect_path(&dir.join(&name), &ReadOptions::default()) {
            Ok(i) => (Some(i), None),
            Err(e) => {
                let e = e.to_string();
                (None, Some(e.lines().next().unwrap_or("").to_string()))
            }
        };
        let (ins, record) = match ins {
            Some(i) if i.records.len() >= 2 => one_kind(&dir.join(&name), i, &n),
            other => (other, None),
        };
        cands.push((
            Cand {
                n,
                ins,
                name,
                record,
            },
            err,
        ));
    }

    // Sort every file into what it may feed.
    let mut six: BTreeMap<Sensor, Vec<SixSource>> = BTreeMap::new();
    let mut six_files: BTreeMap<(Sensor, String), [Option<usize>; 6]> = BTreeMap::new();
    let mut still: Vec<usize> = Vec::new();
    let mut turns: Vec<Turn> = Vec::new();
    let mut tumbles: BTreeMap<Sensor, Vec<TumbleCand>> = BTreeMap::new();
    let mut ellipses: Vec<usize> = Vec::new();
    for (i, (c, err)) in cands.iter().enumerate() {
        let unread = |out: &mut Out, what: &str| {
            out.not_used(
                &c.name,
                match err {
                    Some(e) => format!("{what}; not readable as a log: {e}"),
                    None => what.to_string(),
                },
            )
        };
        if let Some(ins) = c.ins.as_ref().filter(|i| i.format == "matlab") {
            let found = matlab_six(c, ins);
            if !found.is_empty() {
                for (s, src) in found {
                    six.entry(s).or_default().push(src);
                }
            } else if ellipse_arrays(ins).is_some() {
                ellipses.push(i);
            } else {
                let list: Vec<&str> = ins.arrays.iter().map(|a| a.name.as_str()).collect();
                out.not_used(
                    &c.name,
                    format!(
                        "a MATLAB file whose arrays ({}) are neither six positions (names with an axis and a sign, as xpos, zAccelDwn) nor an x, y pair of one length",
                        list.join(", ")
                    ),
                );
            }
            continue;
        }
        let (sensor, how) = sensor_of(c);
        let columns = c.ins.as_ref().map_or(0, |i| i.columns);
        let motion = c
            .ins
            .as_ref()
            .and_then(|i| i.groups.first())
            .map(|g| g.motion.clone());
        let side_by_side = c
            .ins
            .as_ref()
            .filter(|i| i.groups.len() >= 2)
            .map(|i| {
                let s: Vec<Option<Sensor>> = i.groups.iter().map(group_sensor).collect();
                c.n.sensors.contains(&Sensor::Accel) && c.n.sensors.contains(&Sensor::Mag)
                    || (c.n.sensors.is_empty()
                        && s.contains(&Some(Sensor::Accel))
                        && s.contains(&Some(Sensor::Mag)))
            })
            .unwrap_or(false);
        if side_by_side {
            let ins = c.ins.as_ref().expect("side by side needs its groups");
            // One triple already in physical units: the file holds calibrated values.
            let calibrated = ins.groups.iter().any(|g| {
                g.guesses
                    .first()
                    .is_some_and(|t| t.contains("already calibrated"))
            });
            for g in &ins.groups {
                let named = |s: Sensor| {
                    g.columns
                        .iter()
                        .all(|col| names::read(col).sensor() == Some(s))
                };
                let s = if named(Sensor::Accel) {
                    Some(Sensor::Accel)
                } else if named(Sensor::Mag) {
                    Some(Sensor::Mag)
                } else {
                    group_sensor(g).filter(|s| *s != Sensor::Gyro)
                };
                let Some(s) = s else { continue };
                let already = g
                    .guesses
                    .first()
                    .is_some_and(|t| t.contains("already calibrated"));
                tumbles.entry(s).or_default().push(TumbleCand {
                    c,
                    columns: group_fields(ins, g),
                    scale: already.then_some("1.0"),
                    calibrated,
                    why: format!(
                        "columns {} of a file holding both sensors side by side ({} rows, |v| {:.0} ± {:.0}{})",
                        g.columns.join(", "),
                        ins.rows,
                        g.norm_mean,
                        g.norm_std,
                        g.guesses.first().map(|t| format!("; inspect: {t}")).unwrap_or_default()
                    ),
                });
            }
            if !tumbles.values().flatten().any(|t| t.c.name == c.name) {
                out.not_used(&c.name, "a file of several column triples, none of which looks like an accelerometer or a magnetometer".into());
            }
            continue;
        }
        let one_column = c.ins.is_some() && columns < 3;
        match sensor {
            Some(Sensor::Gyro) => {
                if one_column {
                    unread(&mut out, &format!("{} of a gyroscope: the lab's gyroscope steps read three columns (x, y, z)", if columns == 1 { "one column".to_string() } else { format!("{columns} columns") }));
                } else if let Some(axis) = c.n.axis.filter(|_| !c.n.still && !c.n.long) {
                    let angle = match (c.n.angle, c.n.sign) {
                        (Some(a), Some(s)) if a > 0.0 => Some(a * f64::from(s)),
                        (a, _) => a,
                    };
                    turns.push(Turn { c, axis, angle });
                } else if c.n.duration.is_some()
                    || c.n.still
                    || c.n.long
                    || motion.as_deref() == Some("still")
                    || (c.ins.is_none() && c.n.axis.is_none())
                {
                    still.push(i);
                } else {
                    unread(&mut out, &format!("{how} a gyroscope, moving, with no axis in its name: for [gyro_turns] name the axis and angle (gyro_x_90.csv) or add it by hand"));
                }
            }
            Some(s) => {
                if let Some(k) = slot(&c.n) {
                    let key = (s, c.n.part.clone().unwrap_or_default());
                    let slots = six_files.entry(key).or_default();
                    match slots[k] {
                        None => slots[k] = Some(i),
                        Some(j) => out.not_used(
                            &c.name,
                            format!(
                                "another {} log for [six_position.{}] (the first, {}, is used)",
                                POSITIONS[k],
                                s.word(),
                                shown(&cands[j].0.name)
                            ),
                        ),
                    }
                } else if one_column {
                    let axis =
                        c.n.axis
                            .map(|a| format!(" of axis {}", AXES[a]))
                            .unwrap_or_default();
                    unread(&mut out, &format!("one column{axis} of {}: the lab's steps read three columns (x, y, z); if these are the components of one log split into files, put them side by side in one file", a_sensor(s)));
                } else if c.n.tumble || motion.as_deref().is_some_and(|m| m != "still") {
                    let already = c
                        .ins
                        .as_ref()
                        .and_then(|i| i.groups.first())
                        .and_then(|g| g.guesses.first())
                        .is_some_and(|t| t.contains("already calibrated"));
                    tumbles.entry(s).or_default().push(TumbleCand {
                        c,
                        columns: None,
                        scale: already.then_some("1.0"),
                        calibrated: already,
                        why: format!(
                            "{how} {}{}{}",
                            a_sensor(s),
                            if c.n.tumble { ", named tumble" } else { "" },
                            c.ins
                                .as_ref()
                                .map(|i| format!(" ({})", seen(i)))
                                .unwrap_or_default()
                        ),
                    });
                } else {
                    unread(&mut out, &format!("{how} {} but still, and its name gives no axis and sign: a six-position log? name it with both (x_up.csv, x_down.csv)", a_sensor(s)));
                }
            }
            None => {
                let what = if c.n.tumble {
                    "named tumble, but neither its name nor its values say which sensor: add accel or mag to the name".to_string()
                } else if let Some(ins) = &c.ins {
                    format!("not recognised as a lab log ({})", seen(ins))
                } else {
                    out.not_used(
                        &c.name,
                        format!("not readable as a log: {}", err.as_deref().unwrap_or("")),
                    );
                    continue;
                };
                unread(&mut out, &what);
            }
        }
    }
    for ((sensor, part), slots) in &six_files {
        if let [Some(a), Some(b), Some(c), Some(d), Some(e), Some(f)] = *slots {
            let ids = [a, b, c, d, e, f];
            let named = ids
                .iter()
                .filter(|&&k| cands[k].0.n.sensor().is_some())
                .count();
            six.entry(*sensor).or_default().push(SixSource {
                file: None,
                positions: ids.map(|k| cands[k].0.name.clone()),
                why: format!(
                    "six logs whose names give each axis and sign{}{}",
                    if part.is_empty() {
                        String::new()
                    } else {
                        format!(" ({part})")
                    },
                    if named == 6 {
                        format!(" and name {}", a_sensor(*sensor))
                    } else {
                        format!("; {} by their values", a_sensor(*sensor))
                    }
                ),
                named: 1,
            });
        } else {
            let missing: Vec<&str> = (0..6)
                .filter(|k| slots[*k].is_none())
                .map(|k| POSITIONS[k])
                .collect();
            for k in slots.iter().flatten() {
                out.not_used(
                    &cands[*k].0.name,
                    format!(
                        "a six-position log of {} whose set is incomplete (no {}): add the missing logs, or name them in [six_position.{}] by hand",
                        a_sensor(*sensor),
                        missing.join(", "),
                        sensor.word()
                    ),
                );
            }
        }
    }
    let c = |i: usize| &cands[i].0;
    if six.is_empty()
        && still.is_empty()
        && turns.is_empty()
        && tumbles.is_empty()
        && ellipses.is_empty()
    {
        let list: Vec<String> = out
            .unplaced
            .iter()
            .map(|(f, r)| format!("{}: {r}", shown(f)))
            .collect();
        return Err(Error::Input(format!(
            "{}: no file looks like a lab log (three columns of one sensor, or a MATLAB file of x and y arrays); write lab.toml by hand (see docs/lab.md){}{}",
            dir.display(),
            if list.is_empty() { "" } else { "\n  " },
            list.join("\n  ")
        )));
    }

    let _ = writeln!(
        out.t,
        "# lab.toml for {}, written by `imucal lab --init` from the files' names and contents.\n\
         # Every choice below is a GUESS with its reason: check each, then run\n\
         #   imucal lab --data {} --out results\n\
         # (the keys are described in docs/lab.md).",
        shown(&dir.display().to_string()),
        shown(&dir.display().to_string())
    );

    // [defaults]
    let all: Vec<&Cand> = cands.iter().map(|(c, _)| c).collect();
    let mut profiles: Vec<&str> = all
        .iter()
        .filter_map(|c| c.ins.as_ref().and_then(profile_of))
        .collect();
    profiles.sort_unstable();
    let profile = profiles
        .iter()
        .max_by_key(|p| profiles.iter().filter(|q| q == p).count())
        .copied();
    out.t += "\n[defaults]\n";
    match profile {
        Some(p) => {
            let _ = writeln!(
                out.t,
                "profile = {}   # the norms match this sensor's raw counts (see `imucal profiles`)",
                quote(p)
            );
        }
        None => out.t += "# profile = \"mpu9250\"   # no norm matched a known sensor: set the profile or `scale`\n",
    }
    let timed: Vec<&Cand> = still
        .iter()
        .map(|&i| c(i))
        .chain(turns.iter().map(|t| t.c))
        .chain(tumbles.values().flatten().map(|t| t.c))
        .collect();
    let named_rate = timed
        .iter()
        .filter_map(|c| {
            c.named_rate()
                .map(|r| (c.n.duration.as_ref().map_or(0.0, |d| d.0), r))
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, r)| r);
    let needs_rate = timed
        .iter()
        .any(|c| c.ins.as_ref().is_none_or(|i| i.time.is_none()));
    if let Some((hz, why)) = named_rate {
        let _ = writeln!(out.t, "rate = {}   # Hz: {why}", rate_text(hz));
        out.rate = Some(hz);
    } else if needs_rate {
        out.t += "rate = 50   # Hz: GUESSED, the logs have no time column and no duration in their names; set your logger's rate\n";
        out.rate = Some(50.0);
    }

    // [ellipse]
    if let Some(&e) = ellipses.first() {
        let e = c(e);
        let arrays: Vec<&str> = e
            .ins
            .as_ref()
            .map(|i| i.arrays.iter().map(|a| a.name.as_str()).collect())
            .unwrap_or_default();
        let (x, y) = e.ins.as_ref().and_then(ellipse_arrays).unwrap_or_default();
        let _ = writeln!(
            out.t,
            "\n# {}: a MATLAB file with arrays {}\n[ellipse]\nfile = {}\nx = {}\ny = {}\nmethod = \"lab\"   # or \"general\" for a rotated ellipse",
            shown(&e.name),
            shown(&arrays.join(", ")),
            quote(&e.name),
            quote(&x),
            quote(&y)
        );
        out.use_file(&e.name, "ellipse");
        for &o in &ellipses[1..] {
            out.not_used(
                &c(o).name,
                format!(
                    "another x, y MATLAB file ({} is used for [ellipse])",
                    shown(&e.name)
                ),
            );
        }
    }

    // [six_position.*]
    for (sensor, mut list) in six {
        list.sort_by_key(|s| (s.named, s.file.is_some()));
        let step = format!("six_position.{}", sensor.word());
        let best = &list[0];
        let _ = write!(out.t, "\n# {}\n[{step}]\n", shown(&best.why));
        if let Some(f) = &best.file {
            let _ = writeln!(out.t, "file = {}", quote(f));
            out.use_file(f, &step);
        }
        let first = best.file.as_ref().unwrap_or(&best.positions[0]);
        if let Some((c, _)) = cands.iter().find(|(c, _)| &c.name == first) {
            out.own_record(c);
        }
        for (k, p) in best.positions.iter().enumerate() {
            let _ = writeln!(out.t, "{} = {}", POSITIONS[k], quote(p));
            if best.file.is_none() {
                out.use_file(p, &step);
            }
        }
        if sensor == Sensor::Mag {
            out.t += "# field = 48.0   # µT, the local field; without it the reference is the mean of the six half-ranges\n";
        }
        let chosen = best
            .file
            .clone()
            .unwrap_or_else(|| "the six logs above".into());
        for other in &list[1..] {
            let files: Vec<String> = match &other.file {
                Some(f) => vec![f.clone()],
                None => other.positions.to_vec(),
            };
            for f in files {
                out.not_used(
                    &f,
                    format!(
                        "another set of six positions for [{step}] ({} is used)",
                        shown(&chosen)
                    ),
                );
            }
        }
    }

    // Gyro still logs: the longest for drift and Allan, the bias from another one of the
    // long log's session, else one named bias, else the shortest.
    let long_i = still
        .iter()
        .copied()
        .max_by(|&a, &b| c(a).length().total_cmp(&c(b).length()));
    let long_session = long_i.map(|i| c(i).session());
    let is_long = |i: usize| {
        let x = c(i);
        x.n.long || x.n.duration.as_ref().is_some_and(|d| d.0 >= 300.0)
    };
    let mut bias_order = still.clone();
    bias_order.sort_by(|&a, &b| {
        let key = |i: usize| {
            (
                Some(i) == long_i && still.len() > 1 && long_i.is_some_and(is_long),
                long_session.as_deref() != Some(c(i).session().as_str()),
                !c(i).n.still,
            )
        };
        key(a)
            .cmp(&key(b))
            .then(c(a).length().total_cmp(&c(b).length()))
            .then(c(a).name.cmp(&c(b).name))
    });
    if let Some(&b) = bias_order.first() {
        let bc = c(b);
        let alone = still.len() == 1;
        let _ = write!(
            out.t,
            "\n# {}: named like a gyroscope's still log{}{}\n[gyro_bias]\nfile = {}\n",
            shown(&bc.name),
            bc.ins
                .as_ref()
                .map(|i| format!(" ({})", seen(i)))
                .unwrap_or_default(),
            if alone && is_long(b) {
                "; the only still log, so the drift below has this log's own mean removed"
            } else {
                ""
            },
            quote(&bc.name)
        );
        out.own_record(bc);
        out.own_rate(bc);
        out.use_file(&bc.name, "gyro_bias");
        // A drift log is long: a name that says so (5 min or more, `hour`), or ten times the
        // bias log.
        let drift =
            long_i.filter(|&l| is_long(l) || (l != b && c(l).length() >= 10.0 * bc.length()));
        if let Some(l) = drift {
            let lc = c(l);
            for step in ["gyro_drift", "allan"] {
                let _ = write!(
                    out.t,
                    "\n# {}: the longest still gyroscope log{}\n[{step}]\nfile = {}\n",
                    shown(&lc.name),
                    lc.n.duration
                        .as_ref()
                        .map(|d| format!(" ({})", d.1))
                        .unwrap_or_else(|| format!(" ({} rows)", lc.rows())),
                    quote(&lc.name)
                );
                out.own_record(lc);
                out.own_rate(lc);
                out.use_file(&lc.name, step);
            }
        }
    }

    // [gyro_turns]
    let turn_files = turns_section(&mut out, &turns, &still, &|i| c(i));
    for f in turn_files {
        out.use_file(&f, "gyro_turns");
    }
    for &s in &still {
        out.not_used(&c(s).name, "another still gyroscope log (not the shortest of its session for the bias, nor the longest)".into());
    }

    // [tumble.*]
    for (sensor, mut list) in tumbles {
        let step = format!("tumble.{}", sensor.word());
        // Raw counts first (calibrating calibrated values says nothing), then named tumble,
        // then a file of this sensor alone, then the longest.
        let key = |t: &TumbleCand| {
            (
                t.calibrated,
                !t.c.n.tumble,
                t.columns.is_some(),
                std::cmp::Reverse(t.c.rows()),
                t.c.name.clone(),
            )
        };
        list.sort_by_key(|t| key(t));
        let t = &list[0];
        let _ = write!(
            out.t,
            "\n# {}: {}\n[{step}]\nfile = {}\n",
            shown(&t.c.name),
            shown(&t.why),
            quote(&t.c.name)
        );
        if let Some(cols) = &t.columns {
            let _ = writeln!(
                out.t,
                "columns = {}   # this sensor's triple in the file",
                quote(cols)
            );
        }
        if let Some(s) = t.scale {
            let _ = writeln!(
                out.t,
                "scale = {s}   # the values are already calibrated units, not raw counts"
            );
        }
        out.own_record(t.c);
        out.own_rate(t.c);
        out.t += if sensor == Sensor::Accel {
            "field = 1.0   # g\n"
        } else {
            "field = \"auto\"   # the fitted mean; or the local field in µT\n"
        };
        out.use_file(&t.c.name, &step);
        let chosen = t.c.name.clone();
        for o in &list[1..] {
            out.not_used(
                &o.c.name,
                format!(
                    "another candidate for [{step}] ({} is used{})",
                    shown(&chosen),
                    if !list[0].calibrated && o.calibrated {
                        ": raw counts before calibrated values"
                    } else if list[0].c.n.tumble && !o.c.n.tumble {
                        ": named tumble"
                    } else {
                        ""
                    }
                ),
            );
        }
    }

    let unplaced: Vec<Unplaced> = out
        .unplaced
        .iter()
        .filter(|(f, _)| !out.used.contains_key(*f))
        .map(|(f, r)| Unplaced {
            file: f.clone(),
            reason: r.clone(),
        })
        .collect();
    if !unplaced.is_empty() {
        out.t += "\n# Files not placed in any step, and why:\n";
        for u in &unplaced {
            let _ = writeln!(out.t, "#   {}: {}", shown(&u.file), shown(&u.reason));
        }
    }
    Ok(Guessed {
        text: out.t,
        unplaced,
    })
}

/// Writes `[gyro_turns]` for `turns` (each axis one file or a `[plus, minus]` pair, one
/// angle for all), with `bias_from` the shortest still log of the turns' session; returns
/// the files it names.
fn turns_section<'a>(
    out: &mut Out,
    turns: &[Turn<'a>],
    still: &[usize],
    c: &dyn Fn(usize) -> &'a Cand,
) -> Vec<String> {
    let mut used = Vec::new();
    if turns.is_empty() {
        return used;
    }
    // The angle: the most common magnitude named, else a guess.
    let mut mags: Vec<f64> = turns.iter().filter_map(|t| t.angle.map(f64::abs)).collect();
    mags.sort_by(f64::total_cmp);
    let angle = mags
        .iter()
        .max_by_key(|a| mags.iter().filter(|b| b == a).count())
        .copied();
    let fits = |t: &Turn| match (t.angle, angle) {
        (Some(a), Some(m)) => a.abs() == m,
        _ => true,
    };
    let mut lines = Vec::new();
    let mut signed_one: Option<f64> = None;
    for (axis, name) in AXES.iter().enumerate() {
        let on: Vec<&Turn> = turns.iter().filter(|t| t.axis == axis && fits(t)).collect();
        if on.is_empty() {
            continue;
        }
        let minus = on
            .iter()
            .find(|t| t.angle.is_some_and(|a| a < 0.0) || t.c.n.sign == Some(-1));
        let plus = on
            .iter()
            .find(|t| !(t.angle.is_some_and(|a| a < 0.0) || t.c.n.sign == Some(-1)));
        let (text, files) = match (plus, minus) {
            (Some(p), Some(m)) => (
                format!(
                    "[{}, {}]   # a turn each way, the angles from the names",
                    quote(&p.c.name),
                    quote(&m.c.name)
                ),
                vec![p.c.name.clone(), m.c.name.clone()],
            ),
            (Some(t), None) | (None, Some(t)) => {
                if let Some(a) = t.angle {
                    signed_one.get_or_insert(a);
                }
                (
                    format!(
                        "{}   # named like a gyroscope turned about {}{}",
                        quote(&t.c.name),
                        name,
                        t.c.ins
                            .as_ref()
                            .map(|i| format!(" ({})", seen(i)))
                            .unwrap_or_default()
                    ),
                    vec![t.c.name.clone()],
                )
            }
            (None, None) => continue,
        };
        lines.push(format!("{} = {}", name, shown(&text)));
        used.extend(files);
    }
    out.t += "\n[gyro_turns]\n";
    match angle {
        Some(a) => {
            let a = signed_one.filter(|s| s.abs() == a).unwrap_or(a);
            let _ = writeln!(
                out.t,
                "angle = {a}   # degrees, from the file names; negative for a turn the other way"
            );
        }
        None => out.t +=
            "angle = 90   # degrees: GUESSED, no angle in the file names; set the angle turned\n",
    }
    for l in lines {
        out.t += &l;
        out.t.push('\n');
    }
    // The turns' own still log: of their session (part number, else name prefix).
    let session = turns[0].c.session();
    let own = still
        .iter()
        .map(|&i| c(i))
        .filter(|s| s.session() == session && !session.is_empty())
        .min_by(|a, b| a.length().total_cmp(&b.length()));
    if let Some(s) = own {
        let _ = writeln!(
            out.t,
            "bias_from = {}   # the shortest still log of the turns' session ({})",
            quote(&s.name),
            shown(&session)
        );
        used.push(s.name.clone());
    }
    if let Some(first) = turns.iter().find(|t| used.contains(&t.c.name)) {
        out.own_record(first.c);
        out.own_rate(first.c);
    }
    for t in turns.iter().filter(|t| !used.contains(&t.c.name)) {
        out.not_used(
            &t.c.name,
            format!(
                "another turn about {}{} ([gyro_turns] takes one log or a [plus, minus] pair per axis, at one angle)",
                AXES[t.axis],
                t.angle.map(|a| format!(" of {a} degrees")).unwrap_or_default()
            ),
        );
    }
    used
}

/// Writes `DIR/lab.toml` ([`guess`]) atomically and returns its path and the guess. An existing
/// manifest is replaced only with `force`, and only when it is a regular file of its own:
/// a symbolic link (which could lead out of DIR) or anything else is never written through.
///
/// Errors ([`Error::Input`]): `lab.toml` exists and `force` is not given, or it is a link or
/// not a regular file; else as [`guess`] and [`crate::io::write_atomic`].
pub fn write(dir: &Path, force: bool) -> Result<(PathBuf, Guessed)> {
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
    let guessed = guess(dir)?;
    crate::io::write_atomic(&path, guessed.text.as_bytes())?;
    Ok((path, guessed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_is_toml() {
        let q = quote("a \"b\" \\ c");
        let v: toml::Table = format!("k = {q}").parse().unwrap();
        assert_eq!(v["k"].as_str(), Some("a \"b\" \\ c"));
    }

    #[test]
    fn rates_are_written_with_three_decimals_at_most() {
        assert_eq!(rate_text(50.000_28), "50");
        assert_eq!(rate_text(50.1), "50.1");
        assert_eq!(rate_text(35.305_555), "35.306");
    }
}
