//! MATLAB's `magcal` convention: `C = (D − b) · A`, with `D` the N×3 uncalibrated samples as
//! **rows**, `b` a 1×3 row (hard iron) and `A` 3×3 (soft iron); `C` lies on a sphere of radius
//! `expmfs`.
//!
//! Rows multiply from the left, so `A` is the transpose of a column-vector matrix: imucal
//! writes `A = (s M)ᵀ` and `b = (b / s)ᵀ` for `D` in raw counts (LSB), and `expmfs = F`.
//! Reading accepts any script that assigns a 3×3 `A` and a 3-element `b` (and optionally
//! `expmfs`), as `[A, b, expmfs] = magcal(D)` followed by `disp`/`mat2str` or a saved script.

use std::fmt::Write as _;

use super::foreign::{Foreign, ImportOptions, Input};
use super::format::Format;
use super::target::{describe, num, raw_input};
use crate::calfile::CalibrationFile;
use crate::core::mat3;
use crate::core::SensorKind;
use crate::error::{Error, Result};
use crate::io::matlab::parse_matlab;

/// The script for `cal`.
pub fn write(cal: &CalibrationFile, kind: SensorKind) -> Result<String> {
    let a = raw_input(cal, kind, None)?;
    let at = mat3::transpose(&a.matrix);
    let mut s = String::new();
    let _ = writeln!(s, "% {}", describe(cal));
    let _ = writeln!(
        s,
        "% magcal's convention: C = (D - b) * A, D the N-by-3 raw samples (LSB) as rows."
    );
    let _ = writeln!(
        s,
        "% units: D in LSB, C in {} (norm close to expmfs)",
        cal.output_unit.replace(['\n', '\r'], " ")
    );
    let row = |r: [f64; 3]| format!("{} {} {}", num(r[0]), num(r[1]), num(r[2]));
    let _ = writeln!(s, "A = [{}; {}; {}];", row(at[0]), row(at[1]), row(at[2]));
    let _ = writeln!(s, "b = [{}];", row(a.offset));
    let _ = writeln!(s, "expmfs = {};", num(cal.field));
    Ok(s)
}

/// Reads `A`, `b` and (if present) `expmfs` from a MATLAB script.
pub fn read(text: &str, opts: &ImportOptions) -> Result<Foreign> {
    let file = parse_matlab("MATLAB script", text.as_bytes())?;
    let a = file.array("A").ok_or_else(|| {
        Error::Input("the MATLAB script assigns no array A (magcal's soft-iron matrix)".into())
    })?;
    if a.rows != 3 || a.cols != 3 {
        return Err(Error::Input(format!(
            "line {}: A is {}x{}, expected 3x3",
            a.line, a.rows, a.cols
        )));
    }
    let b = file.array("b").ok_or_else(|| {
        Error::Input("the MATLAB script assigns no array b (magcal's hard-iron offset)".into())
    })?;
    if b.data.len() != 3 {
        return Err(Error::Input(format!(
            "line {}: b has {} elements, expected 3",
            b.line,
            b.data.len()
        )));
    }
    let field = file
        .scalars
        .iter()
        .find(|s| s.name == "expmfs")
        .map(|s| s.value);
    // C = (D − b) A, so as columns c = Aᵀ (d − b).
    let m = std::array::from_fn(|i| std::array::from_fn(|j| a.data[3 * j + i]));
    let unit_line = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("% units: D in "))
        .and_then(|r| r.split_once(", C in "))
        .map(|(d, c)| {
            (
                d.trim().to_string(),
                c.split(" (").next().unwrap_or(c).trim().to_string(),
            )
        });
    let input = match (&opts.input_unit, &unit_line) {
        (Some(u), _) => Input::Unit(u.clone()),
        (None, Some((d, _))) if d != "LSB" => Input::Unit(d.clone()),
        _ => Input::Raw,
    };
    let output_unit = unit_line
        .map(|(_, c)| c)
        .or_else(|| opts.output_unit.clone())
        .unwrap_or_else(|| "field units".into());
    Ok(Foreign {
        format: Format::Matlab,
        sensor: opts.sensor.unwrap_or(SensorKind::Mag),
        matrix: m,
        offset: [b.data[0], b.data[1], b.data[2]],
        input,
        output_unit,
        field,
        description: "MATLAB magcal A, b".into(),
    })
}
