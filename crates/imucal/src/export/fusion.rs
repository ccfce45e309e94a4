//! C initialisers for x-io Technologies' Fusion AHRS library (`FusionCalibration.h`).
//!
//! * Gyroscope and accelerometer, `FusionCalibrationInertial(uncalibrated, misalignment,
//!   sensitivity, offset) = misalignment · ((uncalibrated − offset) ∘ sensitivity)`, with
//!   `uncalibrated` in LSB and `sensitivity` in deg/s per LSB (gyroscope) or g per LSB
//!   (accelerometer): Fusion's AHRS takes degrees per second and g.
//! * Magnetometer, `FusionCalibrationMagnetic(uncalibrated, softIronMatrix, hardIronOffset)
//!   = softIronMatrix · (uncalibrated − hardIronOffset)`, in any unit (the AHRS normalises).
//!
//! imucal writes every input as raw counts: `offset = hardIronOffset = b / s` (LSB); for the
//! inertial sensors `sensitivity_i = k s M_ii` and `misalignment = M · diag(1/M_ii)` (unit
//! diagonal), so that `misalignment · diag(sensitivity) = k s M`; for the magnetometer
//! `softIronMatrix = s M`. `FusionMatrix` initialisers are row-major.

use std::fmt::Write as _;

use super::c::{float_literal, initialisers};
use super::foreign::{Foreign, ImportOptions, Input};
use super::format::Format;
use super::target::{describe, one_line, raw_input};
use crate::calfile::CalibrationFile;
use crate::core::mat3::Mat3;
use crate::core::SensorKind;
use crate::error::{Error, Result};

/// The variable-name stem and Fusion's unit for each inertial sensor.
fn inertial(kind: SensorKind) -> Option<(&'static str, &'static str)> {
    match kind {
        SensorKind::Gyro => Some(("gyroscope", "deg/s")),
        SensorKind::Accel => Some(("accelerometer", "g")),
        SensorKind::Mag => None,
    }
}

fn vector(v: [f64; 3]) -> String {
    format!(
        "{{{}, {}, {}}}",
        float_literal(v[0]),
        float_literal(v[1]),
        float_literal(v[2])
    )
}

fn matrix(m: &Mat3) -> String {
    let e: Vec<String> = m.iter().flatten().map(|&x| float_literal(x)).collect();
    format!(
        "{{{}, {}, {},\n    {}, {}, {},\n    {}, {}, {}}}",
        e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], e[8]
    )
}

/// The initialisers for `cal`.
pub fn write(cal: &CalibrationFile, kind: SensorKind) -> Result<String> {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* x-io Fusion calibration written by imucal: {}",
        describe(cal)
    );
    match inertial(kind) {
        Some((stem, unit)) => {
            let a = raw_input(cal, kind, Some(unit))?;
            let d: [f64; 3] = std::array::from_fn(|i| {
                let x = a.matrix[i][i];
                if x.abs() > f64::MIN_POSITIVE {
                    x
                } else {
                    1.0
                }
            });
            let mis: Mat3 = a.matrix.map(|r| std::array::from_fn(|j| r[j] / d[j]));
            let _ = writeln!(
                s,
                " * {stem} ({unit}) = FusionCalibrationInertial(raw, {stem}Misalignment, {stem}Sensitivity, {stem}Offset)"
            );
            let _ = writeln!(
                s,
                " *   = Misalignment * ((raw - Offset) .* Sensitivity); raw in LSB, Offset in LSB, Sensitivity in {unit} per LSB"
            );
            let _ = writeln!(s, " */");
            let _ = writeln!(
                s,
                "const FusionMatrix {stem}Misalignment = {};",
                matrix(&mis)
            );
            let _ = writeln!(s, "const FusionVector {stem}Sensitivity = {};", vector(d));
            let _ = writeln!(s, "const FusionVector {stem}Offset = {};", vector(a.offset));
        }
        None => {
            let a = raw_input(cal, kind, None)?;
            let unit = one_line(&cal.output_unit);
            let _ = writeln!(
                s,
                " * magnetometer = FusionCalibrationMagnetic(raw, softIronMatrix, hardIronOffset)"
            );
            let _ = writeln!(
                s,
                " *   = softIronMatrix * (raw - hardIronOffset); raw and hardIronOffset in LSB"
            );
            let _ = writeln!(s, " * imucal: magnetometer output unit {unit}");
            let _ = writeln!(s, " */");
            let _ = writeln!(
                s,
                "const FusionMatrix softIronMatrix = {};",
                matrix(&a.matrix)
            );
            let _ = writeln!(
                s,
                "const FusionVector hardIronOffset = {};",
                vector(a.offset)
            );
        }
    }
    Ok(s)
}

/// Reads Fusion initialisers (as imucal writes them, or a user's own with the same names).
/// A magnetometer's unit is read from imucal's comment, else taken from the options.
pub fn read(text: &str, opts: &ImportOptions) -> Result<Foreign> {
    let all = initialisers(text);
    let has = |n: &str| all.iter().any(|i| i.name == n);
    let mut present = Vec::new();
    if has("softIronMatrix") || has("hardIronOffset") {
        present.push(SensorKind::Mag);
    }
    for k in [SensorKind::Accel, SensorKind::Gyro] {
        let (stem, _) = inertial(k).expect("inertial");
        if has(&format!("{stem}Offset")) || has(&format!("{stem}Sensitivity")) {
            present.push(k);
        }
    }
    let kind = super::foreign::pick_sensor(opts.sensor, &present, "Fusion source")?;
    let get = |name: &str, len: usize, default: Option<Vec<f64>>| -> Result<Vec<f64>> {
        match all.iter().find(|i| i.name == name) {
            Some(init) if init.values.len() == len => Ok(init.values.clone()),
            Some(init) => Err(Error::Input(format!(
                "line {}: {name} has {} numbers, expected {len}",
                init.line,
                init.values.len()
            ))),
            None => default.ok_or_else(|| {
                Error::Input(format!(
                    "the Fusion source has no numeric initialiser {name}"
                ))
            }),
        }
    };
    let eye = vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let (m, offset, unit) = match inertial(kind) {
        Some((stem, unit)) => {
            let mis = get(&format!("{stem}Misalignment"), 9, Some(eye))?;
            let sens = get(&format!("{stem}Sensitivity"), 3, None)?;
            let off = get(&format!("{stem}Offset"), 3, Some(vec![0.0; 3]))?;
            let m: Mat3 =
                std::array::from_fn(|i| std::array::from_fn(|j| mis[3 * i + j] * sens[j]));
            (m, [off[0], off[1], off[2]], unit.to_string())
        }
        None => {
            let soft = get("softIronMatrix", 9, Some(eye))?;
            let hard = get("hardIronOffset", 3, Some(vec![0.0; 3]))?;
            let unit = text
                .lines()
                .find_map(|l| l.split("magnetometer output unit ").nth(1))
                .map(|u| u.trim().to_string())
                .or_else(|| opts.output_unit.clone())
                .unwrap_or_else(|| "field units".into());
            (
                std::array::from_fn(|i| std::array::from_fn(|j| soft[3 * i + j])),
                [hard[0], hard[1], hard[2]],
                unit,
            )
        }
    };
    Ok(Foreign {
        format: Format::Fusion,
        sensor: kind,
        matrix: m,
        offset,
        input: opts.input_unit.clone().map_or(Input::Raw, Input::Unit),
        output_unit: unit,
        field: None,
        description: format!("Fusion {kind} calibration"),
    })
}
