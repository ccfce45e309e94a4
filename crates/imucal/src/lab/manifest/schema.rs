//! The lab manifest's schema: the steps ([`STEPS`], in the order the lab runs them), the keys
//! each step's table may hold, and the typed tables serde reads them into. Uses `input.rs`
//! ([`InputOptions`], flattened into every step) below it; `check.rs` above it checks a table
//! against these keys before reading it.

use std::path::PathBuf;

use serde::Deserialize;

use super::input::InputOptions;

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

/// The keys a step's table may hold besides [`INPUT_KEYS`]. The tables of sensors
/// (`six_position`, `tumble`) hold `accel` and `mag`, whose own keys are listed here under
/// `six_position.accel`, `tumble.mag`...
pub(super) fn step_keys(step: &str) -> &'static [&'static str] {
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
