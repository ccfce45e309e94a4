//! The lab manifest, `DIR/lab.toml`: which real logs feed which step of the lab.
//!
//! Every step is optional; a step that is absent is skipped and said so. Each table is parsed
//! on its own (each sensor of `[six_position]` and `[tumble]` too), so a typo in one table (an
//! unknown key, a wrong type or value) fails that table's steps with a message naming the
//! table, the key and what was expected, and the other steps still run. A bad `[defaults]`
//! fails every step, since each inherits it.
//!
//! ```toml
//! # Options every input inherits unless it sets its own.
//! [defaults]
//! profile = "mpu9250"   # or scale = 0.0076336
//! rate = 50             # Hz, for logs without a time column
//!
//! [ellipse]             # 2-D ellipse fit
//! file = "EllipseXYData.m"
//! x = "Xmeas"           # MATLAB array or column name/index
//! y = "Ymeas"
//! radius = 1.0          # optional: else the file's R, else 1
//! method = "lab"        # lab (axis-aligned, default), general (rotated) or course
//! iterations = 20       # course method only
//!
//! [six_position.accel]  # naive six-position calibration (also [six_position.mag])
//! file = "AccelerometerXYZData.m"   # optional: then the positions name arrays in it
//! x_plus = "xpos"
//! x_minus = "xneg"
//! y_plus = "ypos"
//! y_minus = "yneg"
//! z_plus = "zAccelUp"
//! z_minus = "zAccelDwn"
//! profile = "bno055"
//!
//! [gyro_bias]           # bias from a still period
//! file = "GYRO_DATA.csv"
//!
//! [gyro_drift]          # the hour-long still log; its bias comes from [gyro_bias]
//! file = "GYRO_1HR.csv"
//!
//! [gyro_turns]          # scale factor from turns; each axis a file or [plus, minus] files
//! angle = 90            # degrees turned (negative: a log that turns only the other way)
//! x = "part6_gyroX90.csv"
//! y = ["turn_y_plus.csv", "turn_y_minus.csv"]
//! bias_from = "part6_rawgyro.csv"   # optional: a still log for these turns' bias, else
//!                                   # [gyro_bias]'s
//!
//! [tumble.accel]        # ellipsoid calibration of tumble logs (also [tumble.mag])
//! file = "part8_tumble_accel_3min.csv"
//! columns = "1,2,3"
//! field = 1.0           # g; for mag the local field in µT, or "auto"
//!
//! [allan]               # Allan deviation of a long still gyro log
//! file = "GYRO_1HR.csv"
//! ```
//!
//! Input options, accepted in `[defaults]` and in every step: `columns` (`"2,3,4"` or
//! `"gx,gy,gz"`), `array`, `scale`, `profile`, `rate` (Hz), `time_column`, `time_scale`
//! (seconds per unit), `keep_zeros`. Paths are relative to the manifest's directory; a path
//! that leads outside it (absolute, or through `..`) is read too, and listed in the report.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Deserialize;

use crate::core::SensorKind;
use crate::error::{Error, Result};
use crate::io::{ColumnSel, ReadOptions};

/// The name of the manifest file inside a data directory.
pub const MANIFEST_NAME: &str = "lab.toml";

/// The steps a manifest may describe, in the order the lab runs them.
pub const STEPS: &[&str] = &[
    "ellipse",
    "six_position",
    "gyro_bias",
    "gyro_drift",
    "gyro_turns",
    "tumble",
    "allan",
    "multipos",
];

/// The input-option keys every step accepts (the fields of [`InputOptions`]).
const INPUT_KEYS: &[&str] = &[
    "columns",
    "array",
    "scale",
    "profile",
    "rate",
    "time_column",
    "time_scale",
    "keep_zeros",
];

/// The keys a step's table may hold besides [`INPUT_KEYS`]. The tables of sensors
/// (`six_position`, `tumble`) hold `accel` and `mag`, whose own keys are listed here under
/// `six_position.accel`, `tumble.mag`...
fn step_keys(step: &str) -> &'static [&'static str] {
    match step {
        "ellipse" => &["file", "x", "y", "radius", "method", "iterations"],
        "six_position.accel" | "six_position.mag" => &[
            "file", "x_plus", "x_minus", "y_plus", "y_minus", "z_plus", "z_minus", "field",
        ],
        "gyro_bias" | "gyro_drift" | "allan" => &["file"],
        "gyro_turns" => &["angle", "x", "y", "z", "bias_from"],
        "tumble.accel" | "tumble.mag" => &["file", "field"],
        "multipos" => &[
            "acc",
            "gyro",
            "acc_columns",
            "gyro_columns",
            "init_still",
            "gravity",
        ],
        _ => &[],
    }
}

/// Unknown keys in a step's table, as "did you mean" messages. (serde cannot do this for us:
/// `deny_unknown_fields` does not work together with the flattened [`InputOptions`].) In a
/// table of sensors (`six_position`, `tumble`) only the sensor names are checked here; each
/// sensor's own table is checked as the step `six_position.accel` etc.
fn unknown_keys(path: &Path, step: &str, value: &toml::Value) -> Vec<StepProblem> {
    let Some(table) = value.as_table() else {
        return Vec::new();
    };
    let own: Vec<&str> = match step {
        "six_position" | "tumble" => vec!["accel", "mag"],
        "defaults" => INPUT_KEYS.to_vec(),
        _ => step_keys(step).iter().chain(INPUT_KEYS).copied().collect(),
    };
    table
        .keys()
        .filter(|key| !own.contains(&key.as_str()))
        .map(|key| {
            let hint = closest(key, &own)
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            StepProblem {
                step: step.to_string(),
                message: format!(
                    "{}: [{step}]: unknown key `{key}`{hint}; keys are {}",
                    path.display(),
                    own.join(", ")
                ),
            }
        })
        .collect()
}

/// How to read one input: every field optional, inherited from `[defaults]`.
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InputOptions {
    /// Columns by 1-based index or name, comma-separated.
    pub columns: Option<String>,
    /// MATLAB array name(s), comma-separated.
    pub array: Option<String>,
    /// Raw-to-physical multiplier.
    pub scale: Option<f64>,
    /// Sensor profile name.
    pub profile: Option<String>,
    /// Sample rate, Hz.
    pub rate: Option<f64>,
    /// Time-stamp column.
    pub time_column: Option<String>,
    /// Seconds per unit of the time column.
    pub time_scale: Option<f64>,
    /// Keep leading all-zero rows.
    pub keep_zeros: Option<bool>,
}

impl InputOptions {
    /// These options with every unset field taken from `defaults`. The unit (`scale` or
    /// `profile`) is inherited as a pair: an input that sets either keeps only its own.
    pub fn or(&self, defaults: &InputOptions) -> InputOptions {
        let (scale, profile) = if self.scale.is_some() || self.profile.is_some() {
            (self.scale, self.profile.clone())
        } else {
            (defaults.scale, defaults.profile.clone())
        };
        InputOptions {
            columns: self.columns.clone().or_else(|| defaults.columns.clone()),
            array: self.array.clone().or_else(|| defaults.array.clone()),
            scale,
            profile,
            rate: self.rate.or(defaults.rate),
            time_column: self
                .time_column
                .clone()
                .or_else(|| defaults.time_column.clone()),
            time_scale: self.time_scale.or(defaults.time_scale),
            keep_zeros: self.keep_zeros.or(defaults.keep_zeros),
        }
    }

    /// Reader options for a sensor of `kind` (which picks the profile's unit).
    pub fn read_options(&self, kind: Option<SensorKind>) -> Result<ReadOptions> {
        let sel = |s: &str| ColumnSel::parse_list(s).map_err(Error::Input);
        if let Some(r) = self.rate {
            crate::io::check_rate("rate", r)?;
        }
        if let Some(t) = self.time_scale {
            crate::io::check_time_scale("time_scale", t)?;
        }
        Ok(ReadOptions {
            columns: self.columns.as_deref().map(sel).transpose()?,
            arrays: self
                .array
                .as_ref()
                .map(|a| a.split(',').map(|s| s.trim().to_string()).collect()),
            scale: crate::profile::resolve_scale(self.scale, self.profile.as_deref(), kind)?,
            time_column: self
                .time_column
                .as_deref()
                .map(|s| ColumnSel::parse(s).map_err(Error::Input))
                .transpose()?,
            time_scale: self.time_scale.unwrap_or(1.0),
            rate_hz: self.rate,
            keep_zeros: self.keep_zeros.unwrap_or(false),
            strict: false,
            record: None,
            sensor: None,
        })
    }
}

/// A step that reads one file.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FileStep {
    /// The log, relative to the manifest.
    pub file: PathBuf,
    /// How to read it.
    #[serde(flatten)]
    pub input: InputOptions,
}

/// `[ellipse]`: the 2-D ellipse fit.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EllipseStep {
    /// The log or `.m` file.
    pub file: PathBuf,
    /// The x data: MATLAB array or column.
    pub x: String,
    /// The y data: MATLAB array or column.
    pub y: String,
    /// The true radius (else the file's `R`, else 1).
    pub radius: Option<f64>,
    /// The fit method (default `lab`, as `imucal ellipse`).
    pub method: Option<EllipseMethodName>,
    /// Iterations of the `course` method (default 20, as `imucal ellipse`).
    pub iterations: Option<usize>,
    /// How to read it.
    #[serde(flatten)]
    pub input: InputOptions,
}

/// The `method` of `[ellipse]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EllipseMethodName {
    /// Axis-aligned linear least squares (the lab's method; the default).
    Lab,
    /// Rotated ellipse, direct least squares on the general conic.
    General,
    /// The course's iterative method.
    Course,
}

impl EllipseStep {
    /// The fit method this step asks for.
    pub fn method(&self) -> crate::fit::ellipse::EllipseMethod {
        use crate::fit::ellipse::EllipseMethod;
        match self.method.unwrap_or(EllipseMethodName::Lab) {
            EllipseMethodName::Lab => EllipseMethod::Lab,
            EllipseMethodName::General => EllipseMethod::General,
            EllipseMethodName::Course => EllipseMethod::Course {
                iterations: self.iterations.unwrap_or(20),
            },
        }
    }
}

/// `[six_position.accel]` / `[six_position.mag]`: one naive six-position calibration.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SixPositionStep {
    /// A `.m` file holding all six positions as arrays; then each position names an array.
    pub file: Option<PathBuf>,
    /// Sensor axis +X along gravity / the field.
    pub x_plus: String,
    /// Sensor axis +X against it.
    pub x_minus: String,
    /// +Y along.
    pub y_plus: String,
    /// +Y against.
    pub y_minus: String,
    /// +Z along.
    pub z_plus: String,
    /// +Z against.
    pub z_minus: String,
    /// The magnitude a calibrated vector should have (1 g; the local field in µT).
    pub field: Option<f64>,
    /// How to read the files.
    #[serde(flatten)]
    pub input: InputOptions,
}

/// `[six_position]`: either sensor or both.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SixPositionSteps {
    /// The accelerometer.
    pub accel: Option<SixPositionStep>,
    /// The magnetometer.
    pub mag: Option<SixPositionStep>,
}

/// One axis of `[gyro_turns]`: a single turn log, or a `[plus, minus]` pair.
#[derive(Debug, Clone, PartialEq)]
pub enum TurnFiles {
    /// One log holding the turn (to +angle and back, or one way).
    One(PathBuf),
    /// A log of the +angle turn and one of the −angle turn.
    Pair([PathBuf; 2]),
}

impl<'de> Deserialize<'de> for TurnFiles {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = TurnFiles;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a file name, or a [plus, minus] pair of file names")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<TurnFiles, E> {
                Ok(TurnFiles::One(PathBuf::from(v)))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<TurnFiles, A::Error> {
                let mut files: Vec<String> = Vec::new();
                while let Some(f) = seq.next_element::<String>()? {
                    files.push(f);
                }
                match <[String; 2]>::try_from(files) {
                    Ok([p, m]) => Ok(TurnFiles::Pair([p.into(), m.into()])),
                    Err(files) => Err(serde::de::Error::invalid_length(files.len(), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `[gyro_turns]`: scale factors from turns about each axis.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TurnsStep {
    /// The angle turned, degrees.
    pub angle: f64,
    /// The turn about X.
    pub x: Option<TurnFiles>,
    /// The turn about Y.
    pub y: Option<TurnFiles>,
    /// The turn about Z.
    pub z: Option<TurnFiles>,
    /// A still log for these turns' bias (else `[gyro_bias]`'s).
    pub bias_from: Option<PathBuf>,
    /// How to read the files.
    #[serde(flatten)]
    pub input: InputOptions,
}

/// One sensor of `[tumble]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TumbleStep {
    /// The tumble log.
    pub file: PathBuf,
    /// Calibrated magnitude: a number, or `"auto"` for the fitted mean.
    pub field: Option<Field>,
    /// How to read it.
    #[serde(flatten)]
    pub input: InputOptions,
}

/// `[multipos]`: a multi-position session (still poses, turns between them) calibrating the
/// accelerometer and gyroscope together; optional.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MultiposStep {
    /// The accelerometer log, or one log with both sensors.
    pub acc: PathBuf,
    /// The gyroscope log, when it is a file of its own.
    pub gyro: Option<PathBuf>,
    /// Accelerometer columns (default: `columns`).
    pub acc_columns: Option<String>,
    /// Gyroscope columns (default: `columns`).
    pub gyro_columns: Option<String>,
    /// The initial still period, s (default 30).
    pub init_still: Option<f64>,
    /// Local gravity in m/s²: output in m/s² and rad/s (default: g and rad/s).
    pub gravity: Option<f64>,
    /// How to read the logs (raw counts: `scale` and `profile` are not used).
    #[serde(flatten)]
    pub input: InputOptions,
}

/// A calibrated magnitude: a positive number in output units, or `"auto"`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Field {
    /// A fixed magnitude.
    Value(f64),
    /// The word `auto`: keep the fitted mean magnitude.
    Auto,
}

impl<'de> Deserialize<'de> for Field {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Field;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a positive number up to 1e12 (1 for g, the local field in µT) or \"auto\"",
                )
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> std::result::Result<Field, E> {
                match crate::calfile::check_field("field", v) {
                    Ok(v) => Ok(Field::Value(v)),
                    Err(_) => Err(E::invalid_value(serde::de::Unexpected::Float(v), &self)),
                }
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<Field, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<Field, E> {
                self.visit_f64(v as f64)
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<Field, E> {
                if v == "auto" {
                    Ok(Field::Auto)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `[tumble]`: either sensor or both.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TumbleSteps {
    /// The accelerometer tumble.
    pub accel: Option<TumbleStep>,
    /// The magnetometer tumble.
    pub mag: Option<TumbleStep>,
}

/// A step the manifest names but that cannot be used, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepProblem {
    /// The step (`gyro_drift`, `tumble.mag`...), or the unknown key.
    pub step: String,
    /// What is wrong, in words.
    pub message: String,
}

/// A parsed manifest: the steps it describes, and the ones it got wrong.
#[derive(Debug, Clone, Default)]
pub struct Manifest {
    /// The directory the paths are relative to.
    pub dir: PathBuf,
    /// `[defaults]`.
    pub defaults: InputOptions,
    /// `[ellipse]`.
    pub ellipse: Option<EllipseStep>,
    /// `[six_position]`.
    pub six_position: SixPositionSteps,
    /// `[gyro_bias]`.
    pub gyro_bias: Option<FileStep>,
    /// `[gyro_drift]`.
    pub gyro_drift: Option<FileStep>,
    /// `[gyro_turns]`.
    pub gyro_turns: Option<TurnsStep>,
    /// `[tumble]`.
    pub tumble: TumbleSteps,
    /// `[allan]`.
    pub allan: Option<FileStep>,
    /// `[multipos]`.
    pub multipos: Option<MultiposStep>,
    /// Tables that were named but could not be parsed (unknown keys, wrong values), and
    /// unknown tables: each fails its steps.
    pub problems: Vec<StepProblem>,
    /// What is wrong with `[defaults]`, if anything: then every step fails.
    pub defaults_problem: Option<String>,
}

impl Manifest {
    /// Reads `dir/lab.toml`. A missing or unparsable file is an error; a bad step is not (it
    /// is listed in [`Manifest::problems`] and left out).
    pub fn load(dir: &Path) -> Result<Manifest> {
        let path = dir.join(MANIFEST_NAME);
        if !dir.is_dir() {
            return Err(Error::Input(format!(
                "--data {}: not a directory holding the lab's logs and {MANIFEST_NAME}",
                dir.display()
            )));
        }
        if !path.exists() {
            return Err(Error::Input(format!(
                "{}: no manifest; run `imucal lab --init {}` to write one guessed from the logs in the directory, then check it",
                path.display(),
                dir.display()
            )));
        }
        let text = crate::io::read_small_file(&path, "lab manifest")?;
        Manifest::parse(dir, &path, &text)
    }

    /// Parses a manifest's text; `path` is used in messages.
    pub fn parse(dir: &Path, path: &Path, text: &str) -> Result<Manifest> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let hint = if text.contains('\\') {
                "\n(a Windows path in double quotes needs every backslash doubled; write it in \
                 single quotes, 'logs\\tumble.csv', or with forward slashes, \"logs/tumble.csv\")"
            } else {
                ""
            };
            Error::Input(format!("{}: not valid TOML: {e}{hint}", path.display()))
        })?;
        let mut m = Manifest {
            dir: dir.to_path_buf(),
            ..Manifest::default()
        };
        for key in table.keys() {
            if key != "defaults" && !STEPS.contains(&key.as_str()) {
                let hint = closest(key, STEPS)
                    .map(|s| format!(" (did you mean [{s}]?)"))
                    .unwrap_or_default();
                m.problems.push(StepProblem {
                    step: key.clone(),
                    message: format!(
                        "{}: unknown step [{key}]{hint}; steps are {}",
                        path.display(),
                        STEPS.join(", ")
                    ),
                });
            }
        }
        let take = |name: &str| -> Option<toml::Value> { table.get(name).cloned() };
        let mut defaults_problems = Vec::new();
        if let Some(d) = step(path, "defaults", take("defaults"), &mut defaults_problems) {
            m.defaults = d;
        }
        if !defaults_problems.is_empty() {
            let text: Vec<String> = defaults_problems.into_iter().map(|p| p.message).collect();
            m.defaults_problem = Some(text.join("; "));
        }
        m.ellipse = step(path, "ellipse", take("ellipse"), &mut m.problems);
        let (accel, mag) = sensors(path, "six_position", take("six_position"), &mut m.problems);
        m.six_position = SixPositionSteps { accel, mag };
        m.gyro_bias = step(path, "gyro_bias", take("gyro_bias"), &mut m.problems);
        m.gyro_drift = step(path, "gyro_drift", take("gyro_drift"), &mut m.problems);
        m.gyro_turns = step(path, "gyro_turns", take("gyro_turns"), &mut m.problems);
        let (accel, mag) = sensors(path, "tumble", take("tumble"), &mut m.problems);
        m.tumble = TumbleSteps { accel, mag };
        m.allan = step(path, "allan", take("allan"), &mut m.problems);
        m.multipos = step(path, "multipos", take("multipos"), &mut m.problems);
        Ok(m)
    }

    /// A path from the manifest, resolved against its directory. Off Windows, a relative
    /// path written with backslashes (a manifest from Windows, `logs\tumble.csv`) that does
    /// not exist as written is read with slashes.
    pub fn resolve(&self, file: &Path) -> PathBuf {
        if file.is_absolute() {
            return file.to_path_buf();
        }
        let joined = self.dir.join(file);
        match file.to_str() {
            Some(s) if !cfg!(windows) && s.contains('\\') && !joined.exists() => {
                self.dir.join(s.replace('\\', "/"))
            }
            _ => joined,
        }
    }
}

/// The two sensor tables of `[six_position]` or `[tumble]`, each parsed on its own: a bad
/// one fails only itself.
fn sensors<T: DeserializeOwned>(
    path: &Path,
    name: &str,
    value: Option<toml::Value>,
    problems: &mut Vec<StepProblem>,
) -> (Option<T>, Option<T>) {
    let Some(value) = value else {
        return (None, None);
    };
    let Some(table) = value.as_table() else {
        problems.push(StepProblem {
            step: name.to_string(),
            message: format!(
                "{}: [{name}] must be a table holding [{name}.accel] and/or [{name}.mag]",
                path.display()
            ),
        });
        return (None, None);
    };
    problems.extend(unknown_keys(path, name, &value));
    let mut one = |sensor: &str| {
        let full = format!("{name}.{sensor}");
        step(path, &full, table.get(sensor).cloned(), problems)
    };
    (one("accel"), one("mag"))
}

fn step<T: DeserializeOwned>(
    path: &Path,
    name: &str,
    value: Option<toml::Value>,
    problems: &mut Vec<StepProblem>,
) -> Option<T> {
    let value = value?;
    if !value.is_table() {
        problems.push(StepProblem {
            step: name.to_string(),
            message: format!(
                "{}: [{name}] must be a table (a `[{name}]` header followed by keys), found {}",
                path.display(),
                value.type_str()
            ),
        });
        return None;
    }
    let unknown = unknown_keys(path, name, &value);
    if !unknown.is_empty() {
        problems.extend(unknown);
        return None;
    }
    // Each key on its own first, so a bad value is named with its key and what it must be.
    if let Some(table) = value.as_table() {
        for (key, v) in table {
            let mut one = toml::Table::new();
            one.insert(key.clone(), v.clone());
            let one = toml::Value::Table(one);
            let checked = if INPUT_KEYS.contains(&key.as_str()) {
                one.try_into::<InputOptions>().map(drop)
            } else {
                one.try_into::<T>().map(drop)
            };
            if let Err(e) = checked {
                let msg = e.message().trim().to_string();
                if !msg.starts_with("missing field") {
                    problems.push(StepProblem {
                        step: name.to_string(),
                        message: format!(
                            "{}: [{name}]: `{key}` = {}: {msg}",
                            path.display(),
                            show(v)
                        ),
                    });
                    return None;
                }
            }
        }
    }
    match value.try_into::<T>() {
        Ok(v) => Some(v),
        Err(e) => {
            problems.push(problem(path, name, &e));
            None
        }
    }
}

/// A manifest value as the user wrote it (near enough), for messages.
fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("{s:?}"),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => f.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Datetime(d) => d.to_string(),
        toml::Value::Array(a) => format!("an array of {}", a.len()),
        toml::Value::Table(_) => "a table".to_string(),
    }
}

fn problem(path: &Path, name: &str, e: &toml::de::Error) -> StepProblem {
    StepProblem {
        step: name.to_string(),
        message: format!("{}: [{name}]: {}", path.display(), e.message().trim()),
    }
}

/// The candidate within edit distance 3 of `word`, if any (for "did you mean").
fn closest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    candidates
        .iter()
        .map(|c| (levenshtein(word, c), *c))
        .filter(|(d, _)| *d <= 3)
        .min()
        .map(|(_, c)| c)
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Manifest {
        Manifest::parse(Path::new("/d"), Path::new("/d/lab.toml"), text).unwrap()
    }

    #[test]
    fn full_manifest() {
        let m = parse(
            r#"
            [defaults]
            profile = "mpu9250"
            rate = 50
            [ellipse]
            file = "EllipseXYData.m"
            x = "Xmeas"
            y = "Ymeas"
            [gyro_bias]
            file = "GYRO_DATA.csv"
            [gyro_turns]
            angle = 90
            x = "x.csv"
            y = ["yp.csv", "ym.csv"]
            [tumble.accel]
            file = "a.csv"
            columns = "1,2,3"
            [tumble.mag]
            file = "m.csv"
            field = "auto"
            "#,
        );
        assert!(m.problems.is_empty(), "{:?}", m.problems);
        assert_eq!(m.defaults.rate, Some(50.0));
        assert_eq!(m.ellipse.unwrap().x, "Xmeas");
        let turns = m.gyro_turns.unwrap();
        assert_eq!(turns.x, Some(TurnFiles::One("x.csv".into())));
        assert_eq!(
            turns.y,
            Some(TurnFiles::Pair(["yp.csv".into(), "ym.csv".into()]))
        );
        assert_eq!(m.tumble.mag.unwrap().field, Some(Field::Auto));
        let bias = m.gyro_bias.unwrap();
        let opts = bias
            .input
            .or(&m.defaults)
            .read_options(Some(SensorKind::Gyro))
            .unwrap();
        assert_eq!(opts.scale, 1.0 / 131.0);
        assert_eq!(opts.rate_hz, Some(50.0));
        assert_eq!(m.dir.join("GYRO_DATA.csv"), Path::new("/d/GYRO_DATA.csv"));
        // A step's own scale replaces the default profile instead of clashing with it.
        let own = InputOptions {
            scale: Some(0.5),
            ..InputOptions::default()
        };
        let merged = own
            .or(&m.defaults)
            .read_options(Some(SensorKind::Gyro))
            .unwrap();
        assert_eq!(merged.scale, 0.5);
    }

    #[test]
    fn typo_skips_only_that_step() {
        let m = parse(
            r#"
            [gyro_bias]
            file = "still.csv"
            [gyro_drift]
            fiel = "hour.csv"
            [gyro_drfit]
            file = "x.csv"
            "#,
        );
        assert!(m.gyro_bias.is_some());
        assert!(m.gyro_drift.is_none());
        let msgs: Vec<&str> = m.problems.iter().map(|p| p.message.as_str()).collect();
        assert_eq!(m.problems.len(), 2, "{msgs:?}");
        let drift = m.problems.iter().find(|p| p.step == "gyro_drift").unwrap();
        assert!(
            drift
                .message
                .contains("unknown key `fiel` (did you mean `file`?)"),
            "{}",
            drift.message
        );
        let unknown = m.problems.iter().find(|p| p.step == "gyro_drfit").unwrap();
        assert!(
            unknown.message.contains("did you mean [gyro_drift]"),
            "{}",
            unknown.message
        );
    }

    #[test]
    fn typo_in_a_sensor_table_names_the_sensor() {
        let m = parse(
            r#"
            [tumble.accel]
            file = "a.csv"
            colums = "1,2,3"
            [tumble.mag]
            file = "m.csv"
            "#,
        );
        assert_eq!(m.problems.len(), 1, "{:?}", m.problems);
        let p = &m.problems[0];
        assert_eq!(p.step, "tumble.accel");
        assert!(m.tumble.accel.is_none());
        assert_eq!(m.tumble.mag.unwrap().file, Path::new("m.csv"));
        assert!(
            p.message.contains("[tumble.accel]") && p.message.contains("did you mean `columns`"),
            "{}",
            p.message
        );
    }

    #[test]
    fn a_bad_value_names_its_table_key_and_what_it_must_be_and_fails_only_its_sensor() {
        let m = parse(
            r#"
            [tumble.accel]
            file = "a.csv"
            [tumble.mag]
            file = "m.csv"
            field = "atuo"
            "#,
        );
        assert_eq!(m.problems.len(), 1, "{:?}", m.problems);
        let p = &m.problems[0];
        assert_eq!(p.step, "tumble.mag");
        assert!(
            p.message.contains("[tumble.mag]")
                && p.message.contains("`field`")
                && p.message.contains("\"auto\"")
                && p.message.contains("positive number")
                && !p.message.contains("untagged"),
            "{}",
            p.message
        );
        assert_eq!(m.tumble.accel.unwrap().file, Path::new("a.csv"));
        assert!(m.tumble.mag.is_none());
        // A wrong type in an input option names the key too.
        let m = parse("[gyro_bias]\nfile = \"s.csv\"\nrate = \"fast\"\n");
        let msg = &m.problems[0].message;
        assert!(
            msg.contains("[gyro_bias]") && msg.contains("`rate`"),
            "{msg}"
        );
        // A turn axis that is neither a file nor a pair says what it must be.
        let m = parse("[gyro_turns]\nangle = 90\nx = [\"a.csv\"]\n");
        let msg = &m.problems[0].message;
        assert!(
            msg.contains("`x`") && msg.contains("[plus, minus] pair"),
            "{msg}"
        );
    }

    #[test]
    fn a_bad_defaults_table_is_recorded_for_every_step() {
        let m = parse(
            r#"
            [defaults]
            profle = "mpu9250"
            [gyro_bias]
            file = "s.csv"
            "#,
        );
        let msg = m.defaults_problem.expect("a defaults problem");
        assert!(
            msg.contains("`profle`") && msg.contains("did you mean `profile`"),
            "{msg}"
        );
        assert!(m.problems.is_empty());
        assert!(m.gyro_bias.is_some());
    }

    #[test]
    fn turns_take_a_negative_angle_and_their_own_bias_and_the_ellipse_its_method() {
        let m = parse(
            r#"
            [gyro_turns]
            angle = -90
            z = "z.csv"
            bias_from = "still.csv"
            [ellipse]
            file = "e.csv"
            x = "1"
            y = "2"
            method = "general"
            "#,
        );
        assert!(m.problems.is_empty(), "{:?}", m.problems);
        let t = m.gyro_turns.unwrap();
        assert_eq!(t.angle, -90.0);
        assert_eq!(t.bias_from, Some(PathBuf::from("still.csv")));
        let e = m.ellipse.unwrap();
        assert_eq!(e.method(), crate::fit::ellipse::EllipseMethod::General);
        let m = parse("[ellipse]\nfile = \"e.csv\"\nx = \"1\"\ny = \"2\"\n");
        assert_eq!(
            m.ellipse.unwrap().method(),
            crate::fit::ellipse::EllipseMethod::Lab
        );
        let m = parse("[ellipse]\nfile = \"e.csv\"\nx = \"1\"\ny = \"2\"\nmethod = \"best\"\n");
        let msg = &m.problems[0].message;
        assert!(msg.contains("`method`") && msg.contains("general"), "{msg}");
    }

    #[test]
    fn not_toml_is_an_error() {
        assert!(Manifest::parse(Path::new("."), Path::new("lab.toml"), "[[[").is_err());
    }

    #[test]
    fn edit_distance() {
        assert_eq!(levenshtein("kitten", "sitting"), 3);
        assert_eq!(levenshtein("", "abc"), 3);
        assert_eq!(closest("allen", STEPS), Some("allan"));
        assert_eq!(closest("zzzzzzzzzz", STEPS), None);
    }

    /// A Windows path in a double-quoted TOML string is an invalid escape; the message says
    /// how to write it. Single quotes and forward slashes both parse.
    #[test]
    fn windows_paths_in_toml() {
        let e = Manifest::parse(
            Path::new("."),
            Path::new("lab.toml"),
            "[allan]\nfile = \"C:\\Users\\me\\gyro.csv\"\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("single quotes") && e.contains("lab.toml"), "{e}");
        for file in ["'C:\\Users\\me\\gyro.csv'", "\"C:/Users/me/gyro.csv\""] {
            let m = parse(&format!("[allan]\nfile = {file}\n"));
            assert!(m.allan.is_some(), "{file}");
        }
    }

    /// Off Windows, `logs\gyro.csv` from a Windows-written manifest finds `logs/gyro.csv`;
    /// a file really named with a backslash is still found as written.
    #[cfg(unix)]
    #[test]
    fn backslash_paths_resolve_off_windows() {
        let dir = std::env::temp_dir().join(format!("imucal-manifest-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("logs")).unwrap();
        std::fs::write(dir.join("logs/gyro.csv"), "1,2,3\n").unwrap();
        std::fs::write(dir.join("odd\\name.csv"), "1,2,3\n").unwrap();
        let m = Manifest::parse(&dir, &dir.join("lab.toml"), "").unwrap();
        let found = m.resolve(Path::new("logs\\gyro.csv"));
        let odd = m.resolve(Path::new("odd\\name.csv"));
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(found, dir.join("logs/gyro.csv"));
        assert_eq!(odd, dir.join("odd\\name.csv"));
    }
}
