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
//! dropped and what that costs, measured by [`crate::discrepancy::compare`] of the original with
//! the calibration the target will actually apply.

pub mod ardupilot;
pub mod c;
mod foreign;
mod format;
pub mod fusion;
pub mod import;
pub mod kalibr;
pub mod magneto;
pub mod matlab;
mod params;
pub mod px4;
mod target;

pub use crate::units;

use crate::calfile::CalibrationFile;
use crate::core::SensorKind;
use crate::error::{Error, Result};

pub use foreign::{Foreign, Input};
pub use format::Format;
pub use import::import;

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
    let c = crate::discrepancy::compare(cal, &applied)?;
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
