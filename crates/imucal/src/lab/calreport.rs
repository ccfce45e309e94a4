//! The report of one calibration applied to one log (`imucal report`): norms before and
//! after, the figure that fits the calibration's sensor, the file's parameters and quality
//! figures, and the calibration as the C header `imucal export --format c` writes.

use serde::Serialize;

use crate::calfile::CalibrationFile;
use crate::core::SensorKind;
use crate::export;
use crate::lab::steps::norms;
use crate::plot;
use crate::report::Report;
use crate::stats::MeanStd;
use crate::{Error, Result};

/// The figures of a calibration report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalReportSummary {
    /// The log.
    pub file: String,
    /// The sensor of the calibration.
    pub sensor: String,
    /// Samples in the log.
    pub samples: usize,
    /// Norm of `input_scale · raw` (mean, N − 1 std), input units.
    pub norm_before: MeanStd,
    /// Norm of the calibrated samples, output units.
    pub norm_after: MeanStd,
    /// The magnitude calibrated samples should have, output units.
    pub field: f64,
    /// Warnings in plain words.
    pub warnings: Vec<String>,
}

/// Builds the report of `cal` applied to `raw` (raw counts of the log named `source`).
///
/// Errors: an unusable calibration ([`Error::CalFile`]-like [`Error::Degenerate`]), an empty
/// log ([`Error::Input`]).
pub fn build(
    cal_name: &str,
    cal: &CalibrationFile,
    source: &str,
    raw: &[[f64; 3]],
) -> Result<(Report, CalReportSummary)> {
    if raw.is_empty() {
        return Err(Error::Input(format!("{source}: no samples to report on")));
    }
    let c = cal
        .calibration()
        .map_err(|e| Error::Degenerate(format!("{cal_name}: unusable calibration: {e}")))?;
    let scaled: Vec<[f64; 3]> = raw.iter().map(|v| v.map(|x| x * cal.input_scale)).collect();
    let corrected: Vec<[f64; 3]> = raw.iter().map(|v| c.apply(*v)).collect();
    let before = norms(&scaled);
    let after = norms(&corrected);
    let mut warnings = Vec::new();
    if cal.field > 0.0 && (after.mean - cal.field).abs() > 0.05 * cal.field {
        warnings.push(format!(
            "the calibrated norm averages {:.4} {} but the calibration targets {:.4}: this log may be from another sensor, another place, or be in other units",
            after.mean, cal.output_unit, cal.field
        ));
    }
    if after.mean > 0.0 && after.std > 0.05 * after.mean && cal.sensor != "gyro" {
        warnings.push(format!(
            "the calibrated norm varies by {:.1}% (std/mean): the calibration does not fit this log well, or the log holds motion or disturbances",
            100.0 * after.std / after.mean
        ));
    }
    let mut r = Report::new(&format!("Calibration report: {cal_name} on {source}"));
    r.paragraph(&format!(
        "{} calibration ({} model, {} method): calibrated = matrix · (raw · {} − offset), in {}.",
        cal.sensor, cal.model, cal.method, cal.input_scale, cal.output_unit
    ));
    for w in &warnings {
        r.warning(w);
    }
    r.section("Norms before and after");
    r.params(
        "",
        &[
            ("samples", raw.len().to_string()),
            (
                "before (raw × input_scale)",
                format!("{:.6} ± {:.6}", before.mean, before.std),
            ),
            (
                "after",
                format!("{:.6} ± {:.6} {}", after.mean, after.std, cal.output_unit),
            ),
            (
                "target field",
                format!("{} {}", crate::report::sig(cal.field, 6), cal.output_unit),
            ),
        ],
    );
    if cal.sensor_kind() != Some(SensorKind::Gyro) {
        let fig = plot::tumble(&plot::TumblePlot {
            raw: &scaled,
            naive: None,
            corrected: &corrected,
            fit: plot::Ellipsoid {
                center: cal.offset,
                matrix: cal.matrix,
                radius: cal.field,
            },
            unit: &cal.output_unit,
        })?;
        r.figure(
            &fig,
            "Raw and calibrated samples, the calibration's ellipsoid, norms per sample.",
        )?;
    }
    r.section("Parameters");
    let row = |v: [f64; 3]| format!("{:.8}, {:.8}, {:.8}", v[0], v[1], v[2]);
    r.params(
        "From the calibration file",
        &[
            ("offset", row(cal.offset)),
            ("matrix row 1", row(cal.matrix[0])),
            ("matrix row 2", row(cal.matrix[1])),
            ("matrix row 3", row(cal.matrix[2])),
            ("input", format!("{} × {}", cal.input_unit, cal.input_scale)),
            ("created", cal.provenance.created.clone()),
            ("command", cal.provenance.command.clone()),
        ],
    );
    let q = &cal.quality;
    let mut rows: Vec<(String, String)> = Vec::new();
    if let Some(n) = q.samples {
        rows.push(("fitted samples".into(), n.to_string()));
    }
    if let Some(n) = q.rejected {
        rows.push(("rejected".into(), n.to_string()));
    }
    if let Some(x) = q.residual_rms {
        rows.push(("residual rms".into(), format!("{x:.6} {}", cal.output_unit)));
    }
    if let Some(m) = q.norm_after {
        rows.push((
            "norm after (fit)".into(),
            format!("{:.6} ± {:.6}", m.mean, m.std),
        ));
    }
    if let Some(o) = q.offset_std {
        rows.push(("offset standard error".into(), row(o)));
    }
    if !rows.is_empty() {
        r.params("Quality of the fit (from the file)", &rows);
    }
    if let Some(kind) = cal.sensor_kind() {
        r.section("For firmware (imucal export --format c)");
        r.code("C", &export::c::header(cal, kind, export::c::Flavour::C));
    }
    Ok((
        r,
        CalReportSummary {
            file: source.to_string(),
            sensor: cal.sensor.clone(),
            samples: raw.len(),
            norm_before: before,
            norm_after: after,
            field: cal.field,
            warnings,
        },
    ))
}
