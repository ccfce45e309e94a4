//! A calibration read from a target's file ([`Foreign`]), what the file alone cannot say
//! ([`ImportOptions`]), and how it becomes a calibration of raw counts: the types every
//! format module's `read` returns and [`super::import()`] dispatches to.

use super::format::Format;
use super::target;
use crate::calfile::CalibrationFile;
use crate::core::mat3::{Mat3, Vec3};
use crate::core::{Calibration, SensorKind};
use crate::error::{Error, Result};
use crate::units;

/// What a foreign calibration's input is.
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// Raw counts (LSB).
    Raw,
    /// A physical unit (`mGauss`, `gauss`, `m/s^2`, `rad/s`, `µT`...).
    Unit(String),
}

/// A calibration read from a target's file: `v = matrix · (x − offset)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Foreign {
    /// The format it was read from.
    pub format: Format,
    /// The sensor.
    pub sensor: SensorKind,
    /// The matrix, output unit per input unit.
    pub matrix: Mat3,
    /// The offset, in the input's unit.
    pub offset: Vec3,
    /// What `x` is.
    pub input: Input,
    /// The unit of `v` (`field units` when the file does not say).
    pub output_unit: String,
    /// The norm `v` should have, when the file says (Magneto's `Hm`, MATLAB's `expmfs`).
    pub field: Option<f64>,
    /// Which parameters were read, for messages.
    pub description: String,
}

/// What the file alone cannot say.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportOptions {
    /// The sensor, when the file holds several (or says none).
    pub sensor: Option<SensorKind>,
    /// Which instance (ArduPilot compass 1 = 0, PX4 `CAL_MAG0` = 0).
    pub instance: usize,
    /// The unit of the input the target was given, for Magneto, MATLAB and Fusion files
    /// whose input was not raw counts.
    pub input_unit: Option<String>,
    /// The unit of the calibrated output, where the file does not say.
    pub output_unit: Option<String>,
}

/// The sensor to read: the one asked for (which must be present), or the only one present.
pub(crate) fn pick_sensor(
    asked: Option<SensorKind>,
    present: &[SensorKind],
    what: &str,
) -> Result<SensorKind> {
    let names = || {
        present
            .iter()
            .map(|k| k.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    match (asked, present) {
        (Some(k), p) if p.contains(&k) => Ok(k),
        (Some(k), []) => Err(Error::Input(format!(
            "the {what} holds no calibration imucal recognises (looked for a {k} one)"
        ))),
        (Some(k), _) => Err(Error::Input(format!(
            "the {what} has no {k} calibration (it holds {})",
            names()
        ))),
        (None, [only]) => Ok(*only),
        (None, []) => Err(Error::Input(format!(
            "the {what} holds no calibration imucal recognises"
        ))),
        (None, _) => Err(Error::Input(format!(
            "the {what} holds {}: say which with --sensor",
            names()
        ))),
    }
}

impl Foreign {
    /// The calibration of raw counts that applies this map, with `x = input_scale · raw`
    /// (`input_scale` in the input unit per LSB; 1 for raw input) and `field` in the output
    /// unit. Errors: [`Error::Degenerate`] for a singular matrix.
    pub fn to_calfile(&self, input_scale: f64, field: f64) -> Result<CalibrationFile> {
        let cal = Calibration::new(self.matrix, self.offset, input_scale).map_err(|e| {
            Error::Degenerate(format!("{}: unusable calibration: {e}", self.description))
        })?;
        let mut f = CalibrationFile::new(
            self.sensor,
            "imported",
            self.format.name(),
            &cal,
            "LSB",
            &self.output_unit,
            field,
        );
        f.provenance.input = Some(self.description.clone());
        f.provenance.created = String::new();
        Ok(f)
    }

    /// The calibration of the raw counts `reference` takes: the input scale is `input_scale`
    /// if given, 1 for raw input, else the reference's `input_scale` converted to this
    /// input's unit; the field is `field` if given, else the file's, else the reference's in
    /// this output unit.
    pub fn resolve_against(
        &self,
        reference: &CalibrationFile,
        input_scale: Option<f64>,
        field: Option<f64>,
    ) -> Result<CalibrationFile> {
        let scale = match (input_scale, &self.input) {
            (Some(s), _) => s,
            (None, Input::Raw) => 1.0,
            (None, Input::Unit(u)) => {
                let from = target::scaled_unit(reference);
                let k = units::factor_for(self.sensor, from, u).map_err(|m| {
                    Error::Input(format!(
                        "{}: its input is in {u}, and the reference's input_scale · raw is in \
                         {from:?}: {m}; give --input-scale ({u} per LSB)",
                        self.description
                    ))
                })?;
                reference.input_scale * k
            }
        };
        let field = match (field, self.field) {
            (Some(f), _) | (None, Some(f)) => f,
            (None, None) => {
                let k = units::factor(&reference.output_unit, &self.output_unit).map_err(|m| {
                    Error::Input(format!(
                        "{} does not say the field its output should have, and the reference's \
                         field is in {:?}: {m}; give --field (in {})",
                        self.description, reference.output_unit, self.output_unit
                    ))
                })?;
                reference.field * k
            }
        };
        self.resolve(Some(scale), Some(field))
    }

    /// The calibration of raw counts with the given input scale (default: 1 for raw input)
    /// and field (default: the file's). Errors: [`Error::Input`] when a value the file does
    /// not hold is missing.
    pub fn resolve(&self, input_scale: Option<f64>, field: Option<f64>) -> Result<CalibrationFile> {
        let scale = match (input_scale, &self.input) {
            (Some(s), _) => s,
            (None, Input::Raw) => 1.0,
            (None, Input::Unit(u)) => {
                return Err(Error::Input(format!(
                    "{}: its input is in {u}: give --input-scale ({u} per raw LSB) or compare \
                     against a calibration of the same sensor",
                    self.description
                )))
            }
        };
        if !(scale.is_finite() && scale > 0.0) {
            return Err(Error::Input(format!(
                "input scale {scale} must be a positive number"
            )));
        }
        let field = field.or(self.field).ok_or_else(|| {
            Error::Input(format!(
                "{} does not say the field its output should have: give --field (in {})",
                self.description, self.output_unit
            ))
        })?;
        if !(field.is_finite() && field > 0.0) {
            return Err(Error::Input(format!(
                "field {field} must be a positive number"
            )));
        }
        self.to_calfile(scale, field)
    }
}
