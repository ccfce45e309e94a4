//! Calibrations out to where they are used (firmware, autopilots, estimators, MATLAB), and
//! back in from the files those tools print.
//!
//! imucal's calibration is `v = M (s·r − b)` ([`crate::core::Calibration`]). Every target
//! writes the same map in its own convention: an offset added or subtracted, a matrix split
//! into diagonal and off-diagonal parameters (or only a diagonal), inputs in raw counts or in
//! the target's unit (milligauss, gauss, m/s², rad/s). Each format has one module that both
//! writes it ([`export()`]) and reads it back ([`import()`]); `docs/export.md` gives each target's
//! formula, units and source.
//!
//! | format | file | input the target feeds | what it applies |
//! | --- | --- | --- | --- |
//! | `c`, `arduino` | header with `const float` arrays | raw counts | `M (s·r − b)` |
//! | `ardupilot` | `.param` | mGauss, m/s², rad/s | `D (m + OFS)`, `(a − OFFS)∘SCAL` |
//! | `px4` | QGroundControl `.params` | gauss, m/s², rad/s | `S (m − OFF)`, `(a − OFF)∘SCALE` |
//! | `matlab` | `.m` with `A`, `b` | raw counts (rows) | `C = (D − b) A` |
//! | `magneto` | Magneto's printout | raw counts | `Hcalc = Ainv (H − B)` |
//! | `fusion` | C initialisers for x-io Fusion | raw counts | `Mis ((r − o)∘sens)`, `Soft (r − Hard)` |
//! | `json` | imucal's calibration file | raw counts | `M (s·r − b)` |
//! | `kalibr` | Kalibr `imu.yaml` (from `imucal allan --json`) | - | noise densities |
//!
//! A target that cannot hold the whole calibration (a diagonal-only scale, no gyro scale, a
//! symmetric-only matrix) gets the part it can hold, and [`Export::warnings`] says what was
//! dropped and what that costs, measured by [`crate::compare::compare`] of the original with
//! the calibration the target will actually apply.

pub mod ardupilot;
pub mod c;
pub mod fusion;
pub mod import;
pub mod kalibr;
pub mod magneto;
pub mod matlab;
mod params;
pub mod px4;
pub mod units;

use crate::calfile::CalibrationFile;
use crate::core::mat3::{self, Mat3, Vec3};
use crate::core::SensorKind;
use crate::error::{Error, Result};

pub use import::{import, Foreign, Input};

/// The formats `imucal export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// A C header for `float` firmware.
    C,
    /// The C header with an `int16_t` apply function and an Arduino sketch example.
    Arduino,
    /// An ArduPilot parameter file.
    Ardupilot,
    /// A PX4 parameter file (QGroundControl's format).
    Px4,
    /// A MATLAB script with `magcal`'s `A` and `b`.
    Matlab,
    /// Magneto's printed result.
    Magneto,
    /// C initialisers for x-io Technologies' Fusion library.
    Fusion,
    /// Kalibr's `imu.yaml` noise model, from an Allan analysis.
    Kalibr,
    /// imucal's own calibration file.
    Json,
}

impl Format {
    /// Every format, in the order the docs list them.
    pub const ALL: [Format; 9] = [
        Format::C,
        Format::Arduino,
        Format::Ardupilot,
        Format::Px4,
        Format::Matlab,
        Format::Magneto,
        Format::Fusion,
        Format::Kalibr,
        Format::Json,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Format::C => "c",
            Format::Arduino => "arduino",
            Format::Ardupilot => "ardupilot",
            Format::Px4 => "px4",
            Format::Matlab => "matlab",
            Format::Magneto => "magneto",
            Format::Fusion => "fusion",
            Format::Kalibr => "kalibr",
            Format::Json => "json",
        }
    }

    /// Parses [`Format::name`] (case-insensitive).
    pub fn from_name(name: &str) -> Option<Format> {
        let n = name.to_ascii_lowercase();
        Format::ALL.into_iter().find(|f| f.name() == n)
    }

    /// The customary file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::C | Format::Arduino | Format::Fusion => "h",
            Format::Ardupilot => "param",
            Format::Px4 => "params",
            Format::Matlab => "m",
            Format::Magneto => "txt",
            Format::Kalibr => "yaml",
            Format::Json => "json",
        }
    }
}

/// Choices that shape an export.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExportOptions {
    /// The unit of the calibrated output (and of `input_scale · raw`), when the file's
    /// `output_unit` is not a physical unit (`field units`) or is wrong.
    pub unit: Option<String>,
    /// Which sensor instance of the target (ArduPilot compass 1, 2, 3; PX4 `CAL_MAG0`...):
    /// 0 is the first.
    pub instance: usize,
}

/// A written export.
#[derive(Debug, Clone, PartialEq)]
pub struct Export {
    /// The file's text.
    pub text: String,
    /// What the target cannot hold and what dropping it costs, in plain words.
    pub warnings: Vec<String>,
}

/// Writes `cal` in `format`. Errors: [`Error::Input`] when the target cannot take this
/// sensor, or needs a physical unit the file does not name (give [`ExportOptions::unit`]).
/// For [`Format::Kalibr`] use [`kalibr::from_allan_json`] (it takes an Allan analysis, not a
/// calibration).
pub fn export(cal: &CalibrationFile, format: Format, opts: &ExportOptions) -> Result<Export> {
    let kind = cal
        .sensor_kind()
        .ok_or_else(|| Error::Input(format!("unknown sensor {:?}", cal.sensor)))?;
    let cal = &with_unit(cal, opts)?;
    let (text, mut warnings) =
        match format {
            Format::C => (c::header(cal, kind, c::Flavour::C), Vec::new()),
            Format::Arduino => (c::header(cal, kind, c::Flavour::Arduino), Vec::new()),
            Format::Ardupilot => ardupilot::write(cal, kind, opts.instance)?,
            Format::Px4 => px4::write(cal, kind, opts.instance)?,
            Format::Matlab => (matlab::write(cal, kind)?, Vec::new()),
            Format::Magneto => (magneto::write(cal, kind)?, Vec::new()),
            Format::Fusion => (fusion::write(cal, kind)?, Vec::new()),
            Format::Json => (cal.to_json(), Vec::new()),
            Format::Kalibr => return Err(Error::Input(
                "Kalibr's imu.yaml holds noise densities, not a calibration: export the JSON of \
                 an Allan analysis (imucal allan LOG --sensor gyro --json > allan.json, then \
                 imucal export allan.json --format kalibr)"
                    .into(),
            )),
        };
    // The cost of what a target drops, when it drops something (a field-strength warning
    // alone drops nothing).
    if warnings.iter().any(|w| w.contains("dropped")) {
        warnings.push(cost_of_export(cal, format, &text, opts.instance)?);
    }
    Ok(Export { text, warnings })
}

/// The file with `opts.unit` as its output unit, checked to fit the sensor.
fn with_unit(cal: &CalibrationFile, opts: &ExportOptions) -> Result<CalibrationFile> {
    let mut c = cal.clone();
    if let Some(u) = &opts.unit {
        let kind = cal.sensor_kind().expect("checked by the caller");
        match units::parse(u) {
            Some((dim, _)) if dim == units::Dim::of(kind) => {}
            _ => {
                return Err(Error::Input(format!(
                    "--unit {u}: not a unit of a {kind} (expected {})",
                    match kind {
                        SensorKind::Accel => "g or m/s^2",
                        SensorKind::Gyro => "deg/s or rad/s",
                        SensorKind::Mag => "µT, nT, gauss or mGauss",
                    }
                )))
            }
        }
        c.output_unit = units::canonical(u);
    }
    Ok(c)
}

/// What the calibration the target applies loses against `cal`, in plain words: the worst
/// direction and norm errors over the sphere of true directions.
fn cost_of_export(
    cal: &CalibrationFile,
    format: Format,
    text: &str,
    instance: usize,
) -> Result<String> {
    let kind = cal.sensor_kind().expect("checked by the caller");
    let foreign = import::import(
        format,
        text,
        &import::ImportOptions {
            sensor: Some(kind),
            instance,
            ..import::ImportOptions::default()
        },
    )?;
    let applied = foreign.resolve_against(cal, None, None)?;
    let c = crate::compare::compare(cal, &applied)?;
    let mut text = format!(
        "what the {} target applies instead of the full calibration: worst direction error \
         {:.4} deg, worst norm error {:.3}% of the field",
        format.name(),
        c.max_angle_error_deg,
        100.0 * c.max_norm_error,
    );
    if c.offset_error > 1e-9 * cal.field {
        text += &format!(
            ", zero point moved {:.3e} {}",
            c.offset_error, c.offset_unit
        );
    }
    Ok(text)
}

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
    let (r, p) = crate::compare::polar(m);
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
    fn names_round_trip() {
        for f in Format::ALL {
            assert_eq!(Format::from_name(f.name()), Some(f));
        }
        assert_eq!(Format::from_name("ArduPilot"), Some(Format::Ardupilot));
        assert_eq!(Format::from_name("csv"), None);
    }

    #[test]
    fn numbers_round_trip() {
        for x in [1.0 / 16384.0, -0.1, 1e-300, 123456.789, 0.0, 47.0] {
            assert_eq!(num(x).parse::<f64>().unwrap(), x);
        }
    }
}
