//! ArduPilot parameter files (`.param`, `NAME,VALUE` per line).
//!
//! * Compass (`AP_Compass_Backend::correct_field`): the driver's field `m` in milligauss
//!   becomes `D · (COMPASS_SCALE · (m + OFS))`, with `OFS = COMPASS_OFS_{X,Y,Z}` **added**
//!   and `D` the symmetric matrix with diagonal `COMPASS_DIA_{X,Y,Z}` and off-diagonals
//!   `COMPASS_ODI_X = D₁₂ = D₂₁`, `COMPASS_ODI_Y = D₁₃ = D₃₁`, `COMPASS_ODI_Z = D₂₃ = D₃₂`.
//!   Compasses 2 and 3 use `COMPASS_OFS2_X`, `COMPASS_DIA2_X`, `COMPASS_SCALE2`...
//! * Accelerometer (`AP_InertialSensor_Backend::_rotate_and_correct_accel`): `a` in m/s²
//!   becomes `(a − INS_ACCOFFS) ∘ INS_ACCSCAL`, per axis (IMUs 2, 3: `INS_ACC2OFFS_X`...).
//!   There are no off-diagonal parameters: cross-axis terms are dropped.
//! * Gyroscope: `g` in rad/s becomes `g − INS_GYROFFS` (`INS_GYR2OFFS_X`...); no scale.
//!
//! imucal writes `OFS = −k b`, `D = M` (milligauss in and out, `k` the unit factor to
//! milligauss); `INS_ACCOFFS = k b`, `INS_ACCSCAL = diag M` (m/s²); `INS_GYROFFS = k b`.

use std::fmt::Write as _;

use super::foreign::{Foreign, ImportOptions, Input};
use super::format::Format;
use super::params::Params;
use super::target::{describe, num, off_diagonal, physical_input, symmetric_part};
use crate::calfile::CalibrationFile;
use crate::core::mat3::{self, Mat3};
use crate::core::SensorKind;
use crate::error::{Error, Result};

/// ArduPilot's default `COMPASS_OFFS_MAX` (milligauss): larger offsets fail its pre-arm check.
pub const OFFSETS_MAX_MGAUSS: f64 = 1250.0;

/// The parameter-name stems of instance `i` (0-based) of `kind`: the prefixes of the offset,
/// diagonal and off-diagonal (or scale) parameters, and the scale name for compasses.
fn names(kind: SensorKind, i: usize) -> Result<[String; 4]> {
    if i > 2 {
        return Err(Error::Input(format!(
            "ArduPilot has three {kind} instances: --instance {i} is out of range (0, 1 or 2)"
        )));
    }
    let n = if i == 0 {
        String::new()
    } else {
        (i + 1).to_string()
    };
    Ok(match kind {
        SensorKind::Mag => [
            format!("COMPASS_OFS{n}_"),
            format!("COMPASS_DIA{n}_"),
            format!("COMPASS_ODI{n}_"),
            format!("COMPASS_SCALE{n}"),
        ],
        SensorKind::Accel => [
            format!("INS_ACC{n}OFFS_"),
            format!("INS_ACC{n}SCAL_"),
            String::new(),
            String::new(),
        ],
        SensorKind::Gyro => [
            if i == 0 {
                "INS_GYROFFS_".into()
            } else {
                format!("INS_GYR{n}OFFS_")
            },
            String::new(),
            String::new(),
            String::new(),
        ],
    })
}

/// The parameter file for `cal` (instance `instance`), and the warnings of what it drops.
pub fn write(
    cal: &CalibrationFile,
    kind: SensorKind,
    instance: usize,
) -> Result<(String, Vec<String>)> {
    let [ofs, dia, odi, scale] = names(kind, instance)?;
    let mut warnings = Vec::new();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# ArduPilot parameters written by imucal: {}",
        describe(cal)
    );
    let axes = ["X", "Y", "Z"];
    match kind {
        SensorKind::Mag => {
            let a = physical_input(cal, kind, "mGauss", "mGauss")?;
            let (d, dropped) = symmetric_part(
                &a.matrix,
                "ArduPilot's compass matrix is symmetric (DIA, ODI)",
            );
            warnings.extend(dropped);
            warnings.extend(super::target::field_strength_warning(
                "ArduPilot",
                cal_field(cal, "mGauss"),
                "mGauss",
                100.0,
                1000.0,
            ));
            let _ = writeln!(
                s,
                "# field (mGauss) = D * (COMPASS_SCALE * (m + OFS)), m the driver's field in mGauss;"
            );
            let _ = writeln!(
                s,
                "# D = [DIA_X ODI_X ODI_Y; ODI_X DIA_Y ODI_Z; ODI_Y ODI_Z DIA_Z]. Expected |field|: {} mGauss",
                num(cal_field(cal, "mGauss"))
            );
            for (i, x) in axes.iter().enumerate() {
                let _ = writeln!(s, "{ofs}{x},{}", num(-a.offset[i]));
            }
            for (i, x) in axes.iter().enumerate() {
                let _ = writeln!(s, "{dia}{x},{}", num(d[i][i]));
            }
            let _ = writeln!(s, "{odi}X,{}", num(d[0][1]));
            let _ = writeln!(s, "{odi}Y,{}", num(d[0][2]));
            let _ = writeln!(s, "{odi}Z,{}", num(d[1][2]));
            let _ = writeln!(s, "{scale},1");
            let worst = a.offset.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if worst > OFFSETS_MAX_MGAUSS {
                warnings.push(format!(
                    "an offset of {worst:.0} mGauss exceeds ArduPilot's default COMPASS_OFFS_MAX \
                     ({OFFSETS_MAX_MGAUSS}): raise COMPASS_OFFS_MAX or arming will fail"
                ));
            }
        }
        SensorKind::Accel => {
            let a = physical_input(cal, kind, "m/s^2", "m/s^2")?;
            let _ = writeln!(
                s,
                "# accel (m/s^2) = (a - INS_ACCOFFS) .* INS_ACCSCAL, per axis; a in m/s^2"
            );
            for (i, x) in axes.iter().enumerate() {
                let _ = writeln!(s, "{ofs}{x},{}", num(a.offset[i]));
            }
            for (i, x) in axes.iter().enumerate() {
                let _ = writeln!(s, "{dia}{x},{}", num(a.matrix[i][i]));
            }
            if off_diagonal(&a.matrix) > 1e-12 {
                warnings.push(dropped_off_diagonals("ArduPilot", &a.matrix));
            }
        }
        SensorKind::Gyro => {
            let a = physical_input(cal, kind, "rad/s", "rad/s")?;
            let _ = writeln!(s, "# gyro (rad/s) = g - INS_GYROFFS; g in rad/s");
            for (i, x) in axes.iter().enumerate() {
                let _ = writeln!(s, "{ofs}{x},{}", num(a.offset[i]));
            }
            if mat3::max_abs_diff(&a.matrix, &mat3::IDENTITY) > 1e-12 {
                warnings.push(format!(
                    "ArduPilot has gyro offsets only: the scale and misalignment matrix {} is dropped",
                    matrix_text(&a.matrix)
                ));
            }
        }
    }
    Ok((s, warnings))
}

/// `cal.field` in `unit`, or `NaN` when the output unit is not convertible.
pub(crate) fn cal_field(cal: &CalibrationFile, unit: &str) -> f64 {
    crate::units::factor(&cal.output_unit, unit).map_or(f64::NAN, |k| k * cal.field)
}

/// The warning for a diagonal-only target.
pub(crate) fn dropped_off_diagonals(target: &str, m: &Mat3) -> String {
    format!(
        "{target} takes a per-axis scale only: the off-diagonal (cross-axis, misalignment) terms \
         M12 {:.3e}, M13 {:.3e}, M21 {:.3e}, M23 {:.3e}, M31 {:.3e}, M32 {:.3e} are dropped (imucal fit --model diag gives the best per-axis calibration)",
        m[0][1], m[0][2], m[1][0], m[1][2], m[2][0], m[2][1]
    )
}

pub(crate) fn matrix_text(m: &Mat3) -> String {
    let row = |r: [f64; 3]| format!("{:.6} {:.6} {:.6}", r[0], r[1], r[2]);
    format!("[{}; {}; {}]", row(m[0]), row(m[1]), row(m[2]))
}

/// Reads the calibration of one sensor instance from an ArduPilot parameter file.
pub fn read(text: &str, opts: &ImportOptions) -> Result<Foreign> {
    let p = Params::parse("ArduPilot parameters", text)?;
    let present: Vec<SensorKind> = [SensorKind::Mag, SensorKind::Accel, SensorKind::Gyro]
        .into_iter()
        .filter(|&k| names(k, opts.instance).is_ok_and(|n| p.xyz(&n[0], "", 0.0).is_some()))
        .collect();
    let kind = super::foreign::pick_sensor(opts.sensor, &present, "ArduPilot parameter file")?;
    let [ofs, dia, odi, scale] = names(kind, opts.instance)?;
    let offsets = p.xyz(&ofs, "", 0.0).ok_or_else(|| {
        Error::Input(format!(
            "the ArduPilot parameter file has no {ofs}X/Y/Z: no {kind} calibration for instance {}",
            opts.instance
        ))
    })?;
    let (matrix, offset, unit, what) = match kind {
        SensorKind::Mag => {
            let mut d = p.xyz(&dia, "", 1.0).unwrap_or([1.0; 3]);
            if d == [0.0; 3] {
                // ArduPilot treats all-zero diagonals as unset.
                d = [1.0; 3];
            }
            let o = p.xyz(&odi, "", 0.0).unwrap_or([0.0; 3]);
            let k = p.get(&scale).filter(|&v| v != 0.0).unwrap_or(1.0);
            let m = [[d[0], o[0], o[1]], [o[0], d[1], o[2]], [o[1], o[2], d[2]]]
                .map(|r| r.map(|x| x * k));
            (
                m,
                offsets.map(|x| -x),
                "mGauss",
                "COMPASS_OFS, DIA, ODI, SCALE",
            )
        }
        SensorKind::Accel => {
            let sc = p.xyz(&dia, "", 1.0).unwrap_or([1.0; 3]);
            let m = [[sc[0], 0.0, 0.0], [0.0, sc[1], 0.0], [0.0, 0.0, sc[2]]];
            (m, offsets, "m/s^2", "INS_ACCOFFS, INS_ACCSCAL")
        }
        SensorKind::Gyro => (mat3::IDENTITY, offsets, "rad/s", "INS_GYROFFS"),
    };
    Ok(Foreign {
        format: Format::Ardupilot,
        sensor: kind,
        matrix,
        offset,
        input: Input::Unit(unit.into()),
        output_unit: unit.into(),
        field: None,
        description: format!("ArduPilot {kind} instance {} ({what})", opts.instance),
    })
}
