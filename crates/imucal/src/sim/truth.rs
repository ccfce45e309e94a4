//! The truth file a simulator writes beside its raw counts.
//!
//! ```json
//! {
//!   "schema": "imucal-sim-truth",
//!   "version": 1,
//!   "generator": "tumble",
//!   "seed": 1,
//!   "parameters": { "model": "realistic", "samples": 1000, ... },
//!   "accel": { ...calibration file, model "truth", method "simulated"... },
//!   "mag": { ... },
//!   "gyro": { ... }
//! }
//! ```
//!
//! Each sensor entry is a complete [`CalibrationFile`]: the perfect calibration of the raw
//! counts, so `imucal compare truth.json cal.json --sensor accel` can measure a fit against it.
//! `parameters` records how the data was made (and, for gyro simulations, the noise
//! parameters with their units). No creation time is stored: the same seed writes the same bytes.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::calfile::CalibrationFile;
use crate::core::SensorKind;
use crate::error::{Error, Result};

/// The `schema` string of a truth file.
pub const SCHEMA: &str = "imucal-sim-truth";
/// The truth-file version this build writes and reads.
pub const VERSION: u32 = 1;

/// A simulation's truth: one calibration per simulated sensor and the generator's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Always [`SCHEMA`].
    pub schema: String,
    /// At most [`VERSION`].
    pub version: u32,
    /// Which simulator: `tumble`, `six-position`, `gyro`, `turns`.
    pub generator: String,
    /// The seed of the random stream.
    pub seed: u64,
    /// How the data was made, by name (units in the names, e.g. `rate_hz`).
    #[serde(default)]
    pub parameters: BTreeMap<String, serde_json::Value>,
    /// Accelerometer truth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accel: Option<CalibrationFile>,
    /// Magnetometer truth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mag: Option<CalibrationFile>,
    /// Gyroscope truth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyro: Option<CalibrationFile>,
}

impl Truth {
    /// An empty truth for `generator` and `seed`.
    pub fn new(generator: &str, seed: u64) -> Truth {
        Truth {
            schema: SCHEMA.into(),
            version: VERSION,
            generator: generator.into(),
            seed,
            parameters: BTreeMap::new(),
            accel: None,
            mag: None,
            gyro: None,
        }
    }

    /// Records a parameter.
    pub fn set(&mut self, name: &str, value: impl Into<serde_json::Value>) {
        self.parameters.insert(name.into(), value.into());
    }

    /// The truth calibration of one sensor, if simulated.
    pub fn sensor(&self, kind: SensorKind) -> Option<&CalibrationFile> {
        match kind {
            SensorKind::Accel => self.accel.as_ref(),
            SensorKind::Mag => self.mag.as_ref(),
            SensorKind::Gyro => self.gyro.as_ref(),
        }
    }

    /// Pretty JSON with a trailing newline (deterministic: fields in a fixed order, floats in
    /// shortest round-trip form).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("truth serialises");
        s.push('\n');
        s
    }

    /// Writes the file atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::io::write_atomic(path, self.to_json().as_bytes())
    }

    /// Parses a truth file; `path` is used in messages.
    pub fn from_json(path: &Path, text: &str) -> Result<Truth> {
        let err = |message: String| Error::CalFile {
            path: path.to_path_buf(),
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| err(format!("not valid JSON: {e}")))?;
        Truth::from_value(path, value)
    }

    /// Builds a truth from parsed JSON, checking the schema, version and every calibration.
    pub fn from_value(path: &Path, value: serde_json::Value) -> Result<Truth> {
        let err = |message: String| Error::CalFile {
            path: path.to_path_buf(),
            message,
        };
        match value.get("schema").and_then(|s| s.as_str()) {
            Some(SCHEMA) => {}
            other => {
                return Err(err(format!(
                    "schema is {other:?}, expected {SCHEMA:?}: not an imucal truth file"
                )))
            }
        }
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v >= 1 && v <= u64::from(VERSION) => {}
            v => {
                return Err(err(format!(
                    "truth file version {v:?} is not supported (this imucal reads 1 to {VERSION})"
                )))
            }
        }
        let truth: Truth =
            serde_json::from_value(value).map_err(|e| err(format!("invalid field: {e}")))?;
        for cal in [&truth.accel, &truth.mag, &truth.gyro]
            .into_iter()
            .flatten()
        {
            CalibrationFile::from_json(path, &cal.to_json())?;
        }
        Ok(truth)
    }

    /// Reads a truth file.
    pub fn read(path: &Path) -> Result<Truth> {
        let text = crate::io::read_small_file(path, "truth file")?;
        Truth::from_json(path, &text)
    }
}
