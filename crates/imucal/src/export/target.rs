//! What the format modules share to write a target's file: the map a target applies
//! ([`Affine`]) from a calibration in raw counts or in the target's units, the symmetric part
//! of a matrix for targets that hold no rotation, the field-strength check of autopilots, and
//! numbers and comments written the same way in every file.

use crate::calfile::CalibrationFile;
use crate::core::mat3::{self, Mat3, Vec3};
use crate::core::SensorKind;
use crate::error::{Error, Result};
use crate::units;

/// A calibration written for a target: `v = matrix · (x − offset)`, with `x` the target's
/// input and `v` its output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Affine {
    pub matrix: Mat3,
    pub offset: Vec3,
}

/// The physical unit of `input_scale · raw` in `cal`: the input unit when it is physical and
/// unscaled, else (imucal's convention: `M` is dimensionless) the output unit.
pub(crate) fn scaled_unit(cal: &CalibrationFile) -> &str {
    if cal.input_scale == 1.0 && units::parse(&cal.input_unit).is_some() {
        &cal.input_unit
    } else {
        &cal.output_unit
    }
}

/// `cal` for a target whose input is raw counts and whose output is in `out_unit` (`None`:
/// the file's own): `matrix = k s M`, `offset = b / s`.
pub(crate) fn raw_input(
    cal: &CalibrationFile,
    kind: SensorKind,
    out_unit: Option<&str>,
) -> Result<Affine> {
    let k = match out_unit {
        None => 1.0,
        Some(u) => units::factor_for(kind, &cal.output_unit, u).map_err(|m| unit_error(cal, m))?,
    };
    let s = cal.input_scale;
    Ok(Affine {
        matrix: cal.matrix.map(|r| r.map(|m| m * k * s)),
        offset: cal.offset.map(|b| b / s),
    })
}

/// `cal` for a target whose input is `input_scale · raw` converted to `in_unit` and whose
/// output is in `out_unit`: `matrix = (k_out / k_in) M`, `offset = k_in b`.
pub(crate) fn physical_input(
    cal: &CalibrationFile,
    kind: SensorKind,
    in_unit: &str,
    out_unit: &str,
) -> Result<Affine> {
    let k_in =
        units::factor_for(kind, scaled_unit(cal), in_unit).map_err(|m| unit_error(cal, m))?;
    let k_out =
        units::factor_for(kind, &cal.output_unit, out_unit).map_err(|m| unit_error(cal, m))?;
    Ok(Affine {
        matrix: cal.matrix.map(|r| r.map(|m| m * k_out / k_in)),
        offset: cal.offset.map(|b| b * k_in),
    })
}

fn unit_error(cal: &CalibrationFile, m: String) -> Error {
    Error::Input(format!(
        "{m}; this target needs the calibration's physical unit: give --unit (the unit of the \
         calibrated output, which input_scale · raw is also in; the {} file says {:?})",
        cal.sensor, cal.output_unit
    ))
}

/// `m` as a target with a symmetric matrix holds it: `m` itself when symmetric, else its
/// symmetric polar factor `P` (`m = R P`), which keeps every field strength, with the warning
/// naming the rotation `R` dropped. `what` names the target's matrix, e.g.
/// `"ArduPilot's compass matrix is symmetric (DIA, ODI)"`.
pub(crate) fn symmetric_part(m: &Mat3, what: &str) -> (Mat3, Option<String>) {
    if asymmetry(m) <= 1e-9 {
        return (*m, None);
    }
    let (r, p) = crate::discrepancy::polar(m);
    let warning = format!(
        "{what}: the calibration's rotation of {:.4} deg is dropped (field strengths are kept)",
        crate::sim::rotation::angle(&r).to_degrees()
    );
    (p, Some(warning))
}

/// A warning when a magnetometer's expected field, `field` in `unit`, is outside the Earth's
/// (20 to 70 µT, with a wide margin: `lo` to `hi` in `unit`): the autopilot checks the field
/// strength, so a calibration normalised to 1 (or in other units) would fail there.
pub(crate) fn field_strength_warning(
    target: &str,
    field: f64,
    unit: &str,
    lo: f64,
    hi: f64,
) -> Option<String> {
    (!(lo..=hi).contains(&field)).then(|| {
        format!(
            "{target} expects the Earth's field at its real strength (about {lo} to {hi} {unit}), \
             but this calibration's output has norm {field:.4} {unit}: refit with --field set to \
             the local field in µT (or give the right --unit)"
        )
    })
}

/// Largest `|M − Mᵀ|` relative to the largest entry of `M`.
fn asymmetry(m: &Mat3) -> f64 {
    let big = m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    mat3::max_abs_diff(m, &mat3::transpose(m)) / big.max(f64::MIN_POSITIVE)
}

/// Largest off-diagonal `|M_ij|` relative to the smallest diagonal `|M_ii|`.
pub(crate) fn off_diagonal(m: &Mat3) -> f64 {
    let mut off = 0.0f64;
    let mut diag = f64::INFINITY;
    for (i, row) in m.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            if i == j {
                diag = diag.min(x.abs());
            } else {
                off = off.max(x.abs());
            }
        }
    }
    off / diag.max(f64::MIN_POSITIVE)
}

/// A number written so that parsing it gives the same `f64` (Rust's shortest round-trip form).
pub(crate) fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    format!("{x:?}")
}

/// The calibration's origin, for a comment line: sensor, model, method, command.
pub(crate) fn describe(cal: &CalibrationFile) -> String {
    let mut s = format!(
        "{} calibration ({} model, {} method), imucal {}",
        cal.sensor, cal.model, cal.method, cal.provenance.imucal_version
    );
    if !cal.provenance.command.is_empty() {
        s += &format!("; made by: {}", one_line(&cal.provenance.command));
    }
    s
}

/// `text` on one line, with comment terminators defused.
pub(crate) fn one_line(text: &str) -> String {
    text.replace(['\n', '\r'], " ").replace("*/", "* /")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for x in [1.0 / 16384.0, -0.1, 1e-300, 123456.789, 0.0, 47.0] {
            assert_eq!(num(x).parse::<f64>().unwrap(), x);
        }
    }
}
