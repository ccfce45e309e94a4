//! Reading calibrations back from the files targets print, so that [`crate::compare`] can
//! hold an existing calibration against a new one or a simulation's truth.
//!
//! A target's file gives a map `v = matrix · (x − offset)` ([`Foreign`]) whose input `x` is
//! raw counts ([`Input::Raw`]: C headers, Magneto, MATLAB, Fusion) or a physical unit
//! ([`Input::Unit`]: ArduPilot's milligauss, PX4's gauss, m/s², rad/s). To compare it with a
//! calibration of raw counts it needs how the same counts become `x` (the input scale) and
//! the field its output should have; [`Foreign::resolve_against`] takes both from the
//! reference calibration (the same counts through the reference's `input_scale`, converted
//! to the target's unit; the reference's field in the target's output unit), or from what
//! the user says.

use super::format::Format;
use crate::calfile::CalibrationFile;
use crate::error::{Error, Result};

pub use super::foreign::{Foreign, ImportOptions, Input};

/// Reads a calibration in `format` from `text`.
pub fn import(format: Format, text: &str, opts: &ImportOptions) -> Result<Foreign> {
    match format {
        Format::C | Format::Arduino => super::c::read(text, opts),
        Format::Ardupilot => super::ardupilot::read(text, opts),
        Format::Px4 => super::px4::read(text, opts),
        Format::Matlab => super::matlab::read(text, opts),
        Format::Magneto => super::magneto::read(text, opts),
        Format::Fusion => super::fusion::read(text, opts),
        Format::Json => {
            let f = CalibrationFile::from_json(std::path::Path::new("calibration"), text)?;
            let kind = f.sensor_kind().expect("validated");
            if let Some(k) = opts.sensor.filter(|&k| k != kind) {
                return Err(Error::Input(format!(
                    "this is a {kind} calibration, not {k}"
                )));
            }
            let s = f.input_scale;
            Ok(Foreign {
                format,
                sensor: kind,
                matrix: f.matrix.map(|r| r.map(|m| m * s)),
                offset: f.offset.map(|b| b / s),
                input: Input::Raw,
                output_unit: f.output_unit.clone(),
                field: Some(f.field),
                description: "imucal calibration file".into(),
            })
        }
        Format::Kalibr => Err(Error::Input(
            "a Kalibr imu.yaml holds noise densities, not a calibration: nothing to import".into(),
        )),
    }
}

/// Guesses the format of a file from its text (`None`: not one imucal reads).
pub fn detect(text: &str) -> Option<Format> {
    let t = text.trim_start();
    if t.starts_with('{') {
        return Some(Format::Json);
    }
    if text.contains("Combined bias vector B") {
        return Some(Format::Magneto);
    }
    if text.contains("IMUCAL_") && text.contains("_MATRIX") {
        return Some(Format::C);
    }
    if text.contains("FusionMatrix") || text.contains("FusionVector") {
        return Some(Format::Fusion);
    }
    if text.contains("COMPASS_OFS") || text.contains("INS_ACC") || text.contains("INS_GYR") {
        return Some(Format::Ardupilot);
    }
    if text.contains("CAL_MAG") || text.contains("CAL_ACC") || text.contains("CAL_GYRO") {
        return Some(Format::Px4);
    }
    let assigns = |name: &str| {
        text.lines().any(|l| {
            l.trim_start()
                .strip_prefix(name)
                .is_some_and(|r| r.trim_start().starts_with('='))
        })
    };
    if assigns("A") && assigns("b") {
        return Some(Format::Matlab);
    }
    None
}
