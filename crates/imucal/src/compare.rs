//! Comparing a calibration with a reference (usually a simulator's truth): loading either
//! side from an imucal calibration or truth file ([`load`]) or from a target's file
//! ([`load_any`]), and the figures of [`compare`] (defined in [`crate::discrepancy`], which
//! says what each figure means and how it is found).
//!
//! # Example
//!
//! ```
//! use imucal::calfile::CalibrationFile;
//! use imucal::compare::compare;
//! use imucal::core::{Calibration, SensorKind};
//!
//! let file = |offset: [f64; 3]| -> Result<CalibrationFile, imucal::core::CoreError> {
//!     let cal = Calibration::new([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], offset, 1.0 / 16384.0)?;
//!     Ok(CalibrationFile::new(SensorKind::Accel, "full", "ml", &cal, "LSB", "g", 1.0))
//! };
//! let truth = file([0.0, 0.0, 0.0])?;
//! let fitted = file([0.001, 0.0, 0.0])?; // 1 mg off on x
//! let c = compare(&truth, &fitted)?;
//! assert!((c.offset_error - 0.001).abs() < 1e-12);
//! assert!((c.offset_error_lsb - 16.384).abs() < 1e-9);
//! assert!(c.matrix_error < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::Path;

use crate::calfile::{self, CalibrationFile};
use crate::core::SensorKind;
use crate::error::{Error, Result};
use crate::export::{self, import::ImportOptions, Format};
use crate::sim::truth::{self, Truth};

pub use crate::discrepancy::{compare, fibonacci_sphere, Comparison};

/// Loads the calibration of `sensor` from either a calibration file or a simulator's truth
/// file. With a calibration file, `sensor` (if given) must match; with a truth file it picks
/// the entry, and may be omitted when the truth holds a single sensor.
pub fn load(path: &Path, sensor: Option<SensorKind>) -> Result<CalibrationFile> {
    let text = crate::io::read_small_file(path, "calibration or truth file")?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| Error::CalFile {
        path: path.to_path_buf(),
        message: format!("not valid JSON: {e}"),
    })?;
    let schema = value.get("schema").and_then(|s| s.as_str()).unwrap_or("");
    if schema == truth::SCHEMA {
        let t = Truth::from_value(path, value)?;
        let present: Vec<SensorKind> = [SensorKind::Accel, SensorKind::Mag, SensorKind::Gyro]
            .into_iter()
            .filter(|&k| t.sensor(k).is_some())
            .collect();
        let names = present
            .iter()
            .map(|k| k.name())
            .collect::<Vec<_>>()
            .join(", ");
        let kind = match (sensor, present.as_slice()) {
            (Some(k), _) => k,
            (None, [only]) => *only,
            (None, _) => {
                return Err(Error::Input(format!(
                    "{}: the truth file holds {names}; say which with --sensor",
                    path.display()
                )))
            }
        };
        return t.sensor(kind).cloned().ok_or_else(|| {
            Error::Input(format!(
                "{}: the truth file has no {kind} calibration (it holds {names})",
                path.display()
            ))
        });
    }
    if schema != calfile::SCHEMA {
        return Err(Error::CalFile {
            path: path.to_path_buf(),
            message: format!(
                "schema is {schema:?}: expected an imucal calibration file ({:?}) or truth file ({:?})",
                calfile::SCHEMA,
                truth::SCHEMA
            ),
        });
    }
    let f = CalibrationFile::from_json(path, &text)?;
    if let Some(k) = sensor {
        if f.sensor != k.name() {
            return Err(Error::Input(format!(
                "{}: this is a {} calibration, not {k}",
                path.display(),
                f.sensor
            )));
        }
    }
    Ok(f)
}

/// How to read a file for [`load_any`]: its format (`None`: from the text), and what a
/// target's file may not say.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoadOptions {
    /// The sensor (needed for files holding several).
    pub sensor: Option<SensorKind>,
    /// The format; `None` detects it ([`export::import::detect`]).
    pub format: Option<Format>,
    /// Instance, input and output units of a target's file.
    pub import: ImportOptions,
    /// The target's input unit per raw LSB (default: from the reference).
    pub input_scale: Option<f64>,
    /// The field the target's output should have (default: the file's, else the reference's).
    pub field: Option<f64>,
}

/// Loads a calibration from an imucal calibration or truth file ([`load`]) or from a
/// target's file that [`export::import()`] reads (Magneto output, MATLAB `A`/`b`, ArduPilot
/// and PX4 parameters, C headers, Fusion initialisers), expressed as a calibration of the raw
/// counts that `reference` takes (see [`export::Foreign::resolve_against`]).
pub fn load_any(
    path: &Path,
    opts: &LoadOptions,
    reference: Option<&CalibrationFile>,
) -> Result<CalibrationFile> {
    let text = crate::io::read_small_file(path, "calibration file")?;
    let format = match opts.format.or_else(|| export::import::detect(&text)) {
        Some(f) => f,
        None => {
            return Err(Error::CalFile {
                path: path.to_path_buf(),
                message:
                    "not a calibration imucal reads (imucal JSON, truth file, Magneto output, \
                          MATLAB A/b, ArduPilot or PX4 parameters, C header, Fusion): give --format"
                        .into(),
            })
        }
    };
    if format == Format::Json {
        return load(path, opts.sensor);
    }
    let in_file = |e: Error| match e {
        Error::Input(message) => Error::CalFile {
            path: path.to_path_buf(),
            message,
        },
        other => other,
    };
    let import = ImportOptions {
        sensor: opts.sensor,
        ..opts.import.clone()
    };
    let foreign = export::import(format, &text, &import).map_err(in_file)?;
    match reference {
        Some(r) => foreign.resolve_against(r, opts.input_scale, opts.field),
        None => foreign.resolve(opts.input_scale, opts.field),
    }
    .map_err(in_file)
}
