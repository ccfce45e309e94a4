//! The lab's `[six_position]` step: the naive six-position calibration of the accelerometer
//! or the magnetometer, its table (in counts when the inputs are raw), figure, verdict and
//! calibration file. Uses `verdict.rs` and `calfiles.rs` below it in `lab/steps/`.

use crate::calfile::CalibrationFile;
use crate::core::SensorKind;
use crate::fit::naive::{self, SixPositionOptions};
use crate::lab::Lab;
use crate::plot;
use crate::profile::Profile;
use crate::report::Inline;
use crate::Result;

use super::calfiles::naive_file;
use super::verdict::{verdict_on, Limits, AXES};

/// A naive six-position calibration: `plus[i]`/`minus[i]` are axis i's readings (input
/// units) along and against the reference; `scale` converts counts to input units (for the
/// calibration file and the table in counts). The reference is `field` (1 g; the local
/// field in µT) when given, else the mean of the six half-ranges (a magnetometer's local
/// field, unknown to the lab: the scale errors are then each axis's against the others').
///
/// When the inputs are raw counts (`scale` is not 1) the table gives the offsets in LSB and
/// the scale factors in LSB per reference unit (LSB per g), two decimals.
///
/// `noise` is the datasheet's noise of one reading in input units, each position's scatter
/// is judged against (`None`: against the other positions'), as `imucal naive six-position`
/// judges it; a position of a moving sensor is refused, in that command's words.
pub fn six_position(
    lab: &mut Lab,
    kind: SensorKind,
    plus: [&[f64]; 3],
    minus: [&[f64]; 3],
    field: Option<f64>,
    scale: f64,
    noise: Option<f64>,
) -> Result<CalibrationFile> {
    let opts = SixPositionOptions {
        allow_same_sign: kind == SensorKind::Mag,
        noise,
    };
    let fit = naive::six_position(plus, minus, opts)?;
    for w in &fit.warnings {
        lab.warn(&w.to_string());
    }
    let name = kind.name();
    let unit = Profile::unit(kind);
    let (field, reference) = match field {
        Some(f) => (f, "reference".to_string()),
        None => (
            fit.scale.iter().map(|s| s.abs()).sum::<f64>() / 3.0,
            "reference (no field given: the mean of the six half-ranges)".to_string(),
        ),
    };
    let file = naive_file(kind, &fit, field, scale, "six-position")?;
    let scale_error = fit.scale.map(|s| 100.0 * (s / field - 1.0));
    let offset_lsb = fit.offset.map(|o| o / scale);
    // Counts to two decimals, recorded as printed.
    let two = |lab: &mut Lab, fig: &str, v: [f64; 3], unit: &str| {
        let v = v.map(|x| (x * 100.0).round() / 100.0);
        lab.value3(fig, v);
        let mut out = Vec::new();
        for (k, x) in v.iter().enumerate() {
            if k > 0 {
                out.push(Inline::text(", "));
            }
            out.push(Inline::value(
                &format!("{fig}.{}", AXES[k]),
                &format!("{x:.2}"),
            ));
        }
        out.push(Inline::text(&format!(" {unit}")));
        out
    };
    let mut rows = vec![
        (
            "scale (half the +/− difference)".to_string(),
            lab.fig3(&format!("naive.{name}.scale"), fit.scale, unit),
        ),
        (
            "scale error (scale / reference − 1)".to_string(),
            lab.fig3(
                &format!("naive.{name}.scale_error_percent"),
                scale_error,
                "%",
            ),
        ),
        (
            "null shift".to_string(),
            lab.fig3(&format!("naive.{name}.offset"), fit.offset, unit),
        ),
    ];
    if scale != 1.0 {
        let per = fit.scale.map(|s| s / scale / field);
        rows.push((
            "offset in counts".to_string(),
            two(lab, &format!("naive.{name}.offset_lsb"), offset_lsb, "LSB"),
        ));
        rows.push((
            format!("scale factor in counts (LSB per {unit})"),
            two(
                lab,
                &format!("naive.{name}.scale_lsb_per_unit"),
                per,
                &format!("LSB per {unit}"),
            ),
        ));
    } else {
        lab.value3(&format!("naive.{name}.offset_lsb"), offset_lsb);
    }
    rows.push((
        reference,
        vec![
            lab.fig(&format!("naive.{name}.field"), field),
            Inline::text(&format!(" {unit}")),
        ],
    ));
    let fig = plot::naive(&plot::NaivePlot {
        scale: fit.scale,
        ideal_scale: Some(field),
        scale_unit: unit,
        null_shift: offset_lsb,
        null_unit: "LSB",
        positions: &[],
        reference: field,
        unit,
    })?;
    lab.report.section(&format!("Six-position {name} (naive)"));
    lab.report.figures("Per-axis scale and null shift", rows);
    let worst = scale_error.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let vname = format!("naive.{name}.max_abs_scale_error_percent");
    verdict_on(
        lab,
        &vname,
        worst,
        "Largest scale error ",
        " %",
        Limits {
            good: 3.0,
            fair: 10.0,
            unit: " %",
            advice: "check the reference magnitude, the units and that each position was aligned",
        },
    );
    lab.figure(
        &format!("naive_{name}"),
        fig,
        false,
        "Deviation of each axis from the ideal: scale error and null shift.",
    )?;
    let fname = format!("naive_{name}.cal.json");
    lab.calfiles.push((fname, file.clone()));
    Ok(file)
}
