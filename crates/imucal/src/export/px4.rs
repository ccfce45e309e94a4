//! PX4 parameters, written as a QGroundControl `.params` file
//! (`VEHICLE<TAB>COMPONENT<TAB>NAME<TAB>VALUE<TAB>TYPE`, type 9 = 32-bit float).
//!
//! * Magnetometer (`calibration::Magnetometer::Correct`): the driver's field `m` in gauss
//!   becomes `S · (m − OFF)`, `OFF = CAL_MAG0_{X,Y,Z}OFF` **subtracted**, `S` symmetric with
//!   diagonal `CAL_MAG0_{X,Y,Z}SCALE` and off-diagonals `CAL_MAG0_XODIAG = S₁₂`,
//!   `CAL_MAG0_YODIAG = S₁₃`, `CAL_MAG0_ZODIAG = S₂₃`.
//! * Accelerometer (`calibration::Accelerometer::Correct`): `a` in m/s² becomes
//!   `(a − CAL_ACC0_{X,Y,Z}OFF) ∘ CAL_ACC0_{X,Y,Z}SCALE`: per axis, no cross-axis terms.
//! * Gyroscope: `g` in rad/s becomes `g − CAL_GYRO0_{X,Y,Z}OFF`; no scale.
//!
//! PX4 applies a calibration only when its `CAL_*_ID` matches the sensor's device id, which
//! imucal cannot know: the file says so and leaves the id alone.

use std::fmt::Write as _;

use super::ardupilot::{cal_field, dropped_off_diagonals, matrix_text};
use super::foreign::{Foreign, ImportOptions, Input};
use super::format::Format;
use super::params::Params;
use super::target::{describe, num, off_diagonal, physical_input, symmetric_part};
use crate::calfile::CalibrationFile;
use crate::core::mat3;
use crate::core::SensorKind;
use crate::error::{Error, Result};

fn prefix(kind: SensorKind, i: usize) -> Result<String> {
    if i > 3 {
        return Err(Error::Input(format!(
            "PX4 has four {kind} calibration slots: --instance {i} is out of range (0 to 3)"
        )));
    }
    Ok(match kind {
        SensorKind::Mag => format!("CAL_MAG{i}_"),
        SensorKind::Accel => format!("CAL_ACC{i}_"),
        SensorKind::Gyro => format!("CAL_GYRO{i}_"),
    })
}

/// The parameter file for `cal` (slot `instance`), and the warnings of what it drops.
pub fn write(
    cal: &CalibrationFile,
    kind: SensorKind,
    instance: usize,
) -> Result<(String, Vec<String>)> {
    let p = prefix(kind, instance)?;
    let mut warnings = Vec::new();
    let mut s = String::new();
    let _ = writeln!(s, "# PX4 parameters written by imucal: {}", describe(cal));
    let _ = writeln!(
        s,
        "# Load in QGroundControl (Parameters > Tools > Load from file). PX4 applies them only"
    );
    let _ = writeln!(
        s,
        "# when {p}ID is this sensor's device id: check it on the vehicle, it is not set here."
    );
    let mut rows: Vec<(String, f64)> = Vec::new();
    let axes = ["X", "Y", "Z"];
    match kind {
        SensorKind::Mag => {
            let a = physical_input(cal, kind, "gauss", "gauss")?;
            let (m, dropped) = symmetric_part(
                &a.matrix,
                "PX4's magnetometer matrix is symmetric (SCALE, ODIAG)",
            );
            warnings.extend(dropped);
            warnings.extend(super::target::field_strength_warning(
                "PX4",
                cal_field(cal, "gauss"),
                "gauss",
                0.1,
                1.0,
            ));
            let _ = writeln!(
                s,
                "# field (gauss) = S * (m - OFF), m in gauss; S = [XSCALE XODIAG YODIAG; XODIAG YSCALE ZODIAG; YODIAG ZODIAG ZSCALE]"
            );
            let _ = writeln!(
                s,
                "# expected |field|: {} gauss",
                num(cal_field(cal, "gauss"))
            );
            for (i, x) in axes.iter().enumerate() {
                rows.push((format!("{p}{x}OFF"), a.offset[i]));
            }
            for (i, x) in axes.iter().enumerate() {
                rows.push((format!("{p}{x}SCALE"), m[i][i]));
            }
            rows.push((format!("{p}XODIAG"), m[0][1]));
            rows.push((format!("{p}YODIAG"), m[0][2]));
            rows.push((format!("{p}ZODIAG"), m[1][2]));
        }
        SensorKind::Accel => {
            let a = physical_input(cal, kind, "m/s^2", "m/s^2")?;
            let _ = writeln!(
                s,
                "# accel (m/s^2) = (a - OFF) .* SCALE, per axis; a in m/s^2"
            );
            for (i, x) in axes.iter().enumerate() {
                rows.push((format!("{p}{x}OFF"), a.offset[i]));
            }
            for (i, x) in axes.iter().enumerate() {
                rows.push((format!("{p}{x}SCALE"), a.matrix[i][i]));
            }
            if off_diagonal(&a.matrix) > 1e-12 {
                warnings.push(dropped_off_diagonals("PX4", &a.matrix));
            }
        }
        SensorKind::Gyro => {
            let a = physical_input(cal, kind, "rad/s", "rad/s")?;
            let _ = writeln!(s, "# gyro (rad/s) = g - OFF; g in rad/s");
            for (i, x) in axes.iter().enumerate() {
                rows.push((format!("{p}{x}OFF"), a.offset[i]));
            }
            if mat3::max_abs_diff(&a.matrix, &mat3::IDENTITY) > 1e-12 {
                warnings.push(format!(
                    "PX4 has gyro offsets only: the scale and misalignment matrix {} is dropped",
                    matrix_text(&a.matrix)
                ));
            }
        }
    }
    let _ = writeln!(s, "#\n# Vehicle-Id Component-Id Name Value Type");
    for (name, v) in rows {
        let _ = writeln!(s, "1\t1\t{name}\t{}\t9", num(v));
    }
    Ok((s, warnings))
}

/// Reads one sensor slot's calibration from PX4 parameters (QGroundControl's `.params`,
/// `param show` output, or `NAME VALUE` lines).
pub fn read(text: &str, opts: &ImportOptions) -> Result<Foreign> {
    let p = Params::parse("PX4 parameters", text)?;
    let present: Vec<SensorKind> = [SensorKind::Mag, SensorKind::Accel, SensorKind::Gyro]
        .into_iter()
        .filter(|&k| prefix(k, opts.instance).is_ok_and(|n| p.xyz(&n, "OFF", 0.0).is_some()))
        .collect();
    let kind = super::foreign::pick_sensor(opts.sensor, &present, "PX4 parameter file")?;
    let pre = prefix(kind, opts.instance)?;
    let off = p.xyz(&pre, "OFF", 0.0).ok_or_else(|| {
        Error::Input(format!(
            "the PX4 parameter file has no {pre}XOFF/YOFF/ZOFF: no {kind} calibration in slot {}",
            opts.instance
        ))
    })?;
    let (matrix, unit) = match kind {
        SensorKind::Mag => {
            let d = p.xyz(&pre, "SCALE", 1.0).unwrap_or([1.0; 3]);
            let o = [
                p.get(&format!("{pre}XODIAG")).unwrap_or(0.0),
                p.get(&format!("{pre}YODIAG")).unwrap_or(0.0),
                p.get(&format!("{pre}ZODIAG")).unwrap_or(0.0),
            ];
            (
                [[d[0], o[0], o[1]], [o[0], d[1], o[2]], [o[1], o[2], d[2]]],
                "gauss",
            )
        }
        SensorKind::Accel => {
            let d = p.xyz(&pre, "SCALE", 1.0).unwrap_or([1.0; 3]);
            (
                [[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]],
                "m/s^2",
            )
        }
        SensorKind::Gyro => (mat3::IDENTITY, "rad/s"),
    };
    Ok(Foreign {
        format: Format::Px4,
        sensor: kind,
        matrix,
        offset: off,
        input: Input::Unit(unit.into()),
        output_unit: unit.into(),
        field: None,
        description: format!("PX4 {}*", pre),
    })
}
