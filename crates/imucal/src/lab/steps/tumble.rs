//! The lab's `[tumble]` step: naive min/max and least-squares ellipsoid fits of one tumble
//! log, the norms before and after, the figure, the verdict on the norm's unexplained spread
//! and both calibration files. Uses `verdict.rs` and `calfiles.rs` below it in `lab/steps/`.

use crate::calfile::CalibrationFile;
use crate::core::SensorKind;
use crate::fit::ellipsoid::{self, Field, FitOptions, Method, Model};
use crate::fit::naive::{self, OffsetRule};
use crate::lab::Lab;
use crate::plot;
use crate::profile::Profile;
use crate::report::Inline;
use crate::stats::norm_stats;
use crate::warning::Warning;
use crate::{Error, Result};

use super::calfiles::{ls_file, naive_file};
use super::verdict::{judged, norm, norms, rating};

/// The fitted calibrations of a tumble.
pub struct TumbleResult {
    /// The naive (min/max) calibration file.
    pub naive: CalibrationFile,
    /// The least-squares (full model, maximum likelihood) calibration file.
    pub ls: CalibrationFile,
}

/// Naive min/max and least-squares ellipsoid fits of one tumble log (`samples` in input
/// units, `scale` = input units per count); names under `prefix` (`tumble`, `real`...).
/// Samples with a component at or beyond `saturation` (input units) are dropped from both
/// fits, and said so. The verdicts of `imucal naive minmax` and `imucal fit` are the step's
/// warnings too, in their words: a min/max calibration that spreads the norm more than the raw
/// data ([`Warning::NormSpreadWorse`]), values that look already calibrated
/// ([`Warning::AlreadyCalibrated`]), a least-squares fit no better than the naive one
/// ([`Warning::LeastSquaresNotBetter`]).
pub fn tumble(
    lab: &mut Lab,
    prefix: &str,
    kind: SensorKind,
    all: &[[f64; 3]],
    field: Option<f64>,
    scale: f64,
    saturation: Option<f64>,
) -> Result<TumbleResult> {
    let unit = Profile::unit(kind);
    let kept: Vec<[f64; 3]> = match saturation {
        Some(limit) => all
            .iter()
            .filter(|v| v.iter().all(|x| x.abs() < limit))
            .copied()
            .collect(),
        None => all.to_vec(),
    };
    let dropped = all.len() - kept.len();
    if dropped > 0 {
        lab.warn(&format!(
            "dropped {dropped} of {} samples with a component at full scale (|x| >= {:.4} {unit}); the sensor saturated, so rotate more slowly or use a wider range",
            all.len(),
            saturation.unwrap_or(f64::NAN)
        ));
    }
    let samples = &kept[..];
    let nv = naive::minmax(samples, OffsetRule::Midrange)?;
    let opts = FitOptions {
        model: Model::Full,
        method: Method::Ml,
        field: field.map_or(Field::Auto, Field::Value),
        ..FitOptions::default()
    };
    let fit = ellipsoid::fit(samples, &opts)?;
    let nfield = field.unwrap_or(fit.field);
    let naive_file = naive_file(kind, &nv, nfield, scale, "minmax")?;
    let ls_file = ls_file(kind, &fit, scale)?;
    let ncal = naive_file
        .calibration()
        .map_err(|e| Error::Degenerate(e.to_string()))?;
    let lcal = ls_file
        .calibration()
        .map_err(|e| Error::Degenerate(e.to_string()))?;
    let to_counts = |v: &[f64; 3]| v.map(|x| x / scale);
    let naive_c: Vec<[f64; 3]> = samples.iter().map(|v| ncal.apply(to_counts(v))).collect();
    let ls_c: Vec<[f64; 3]> = samples.iter().map(|v| lcal.apply(to_counts(v))).collect();
    let before = norms(samples);
    let na = norms(&naive_c);
    let la = norms(&ls_c);
    let rms_err = |v: &[[f64; 3]]| {
        (v.iter().map(|x| (norm(x) - nfield).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    };
    let (nr, lr) = (rms_err(&naive_c), rms_err(&ls_c));
    if let Some(w) = naive::norm_spread_warning(norm_stats(samples), norm_stats(&naive_c)) {
        lab.warn(&w.to_string());
    }
    if let Some(a) = fit.already_calibrated(kind, field) {
        lab.warn(&a.warning(unit).to_string());
    }
    for (name, ms, r) in [("naive", na, nr), ("ls", la, lr)] {
        lab.value(&format!("{prefix}.{name}.norm_after.rms_error"), r);
        lab.value(
            &format!("{prefix}.{name}.norm_after.rel_std"),
            ms.std / ms.mean,
        );
        lab.value(&format!("{prefix}.{name}.norm_before.mean"), before.mean);
        lab.value(&format!("{prefix}.{name}.norm_before.std"), before.std);
        lab.value(&format!("{prefix}.{name}.norm_after.mean"), ms.mean);
        lab.value(&format!("{prefix}.{name}.norm_after.std"), ms.std);
    }
    lab.value3(&format!("{prefix}.naive.scale"), nv.scale);
    lab.value3(&format!("{prefix}.naive.offset"), nv.offset);
    lab.value(
        &format!("{prefix}.ls.matrix"),
        serde_json::json!(fit.matrix),
    );
    let norm_row = |lab: &Lab, name: &str, rms: bool| {
        let mut cell = vec![
            lab.named(&format!("{prefix}.{name}.norm_after.mean")),
            Inline::text(" ± "),
            lab.named(&format!("{prefix}.{name}.norm_after.std")),
            Inline::text(&format!(" {unit}")),
        ];
        if rms {
            cell.push(Inline::text(", RMS |v| − field "));
            cell.push(lab.named(&format!("{prefix}.{name}.norm_after.rms_error")));
            cell.push(Inline::text(&format!(" {unit}")));
        }
        cell
    };
    let norms_rows = vec![
        (
            "samples".to_string(),
            vec![
                lab.fig(&format!("{prefix}.samples"), samples.len() as f64),
                Inline::text(" ("),
                lab.fig(&format!("{prefix}.saturated_dropped"), dropped as f64),
                Inline::text(" dropped at full scale)"),
            ],
        ),
        (
            "field".to_string(),
            vec![
                lab.fig(&format!("{prefix}.field"), nfield),
                Inline::text(&format!(" {unit}")),
            ],
        ),
        (
            "raw".to_string(),
            vec![
                lab.named(&format!("{prefix}.ls.norm_before.mean")),
                Inline::text(" ± "),
                lab.named(&format!("{prefix}.ls.norm_before.std")),
                Inline::text(&format!(" {unit}")),
            ],
        ),
        ("naive (min/max)".to_string(), norm_row(lab, "naive", true)),
        (
            "least squares (full, ML)".to_string(),
            norm_row(lab, "ls", true),
        ),
    ];
    let matrix_row = |lab: &Lab, i: usize| {
        let mut cell = Vec::new();
        for j in 0..3 {
            if j > 0 {
                cell.push(Inline::text(", "));
            }
            cell.push(lab.named(&format!("{prefix}.ls.matrix[{i}][{j}]")));
        }
        cell
    };
    let ls_rows = vec![
        (
            "b".to_string(),
            lab.fig3(&format!("{prefix}.ls.offset"), fit.offset, unit),
        ),
        ("M row 1".to_string(), matrix_row(lab, 0)),
        ("M row 2".to_string(), matrix_row(lab, 1)),
        ("M row 3".to_string(), matrix_row(lab, 2)),
        (
            "fitted field".to_string(),
            vec![
                lab.fig(&format!("{prefix}.ls.field"), fit.field),
                Inline::text(&format!(" {unit}")),
            ],
        ),
        (
            "residual rms".to_string(),
            vec![
                lab.fig(&format!("{prefix}.ls.residual_rms"), fit.residual_rms),
                Inline::text(&format!(" {unit}")),
            ],
        ),
    ];
    let fig = plot::tumble(&plot::TumblePlot {
        raw: samples,
        naive: Some(&naive_c),
        corrected: &ls_c,
        fit: plot::Ellipsoid {
            center: fit.offset,
            matrix: fit.matrix,
            radius: fit.field,
        },
        unit,
    })?;
    let title = match prefix {
        "tumble" | "tumble_mag" => "Tumble",
        "real" | "real_mag" => "Simulated real tumble (hand-held motion)",
        other => other,
    };
    lab.report
        .section(&format!("{title}: {} ({prefix}.*)", kind.name()));
    lab.report.figures("Norm of the samples", norms_rows);
    lab.report
        .figures("Least-squares calibration: v = M (x − b)", ls_rows);
    if lr >= nr {
        let w = Warning::LeastSquaresNotBetter {
            ls_rms: lr,
            naive_rms: nr,
            unit: unit.to_string(),
        };
        lab.warn(&w.to_string());
    }
    // The part of the norm's spread that sample-to-sample noise does not explain: noise from
    // successive differences (neighbouring samples point almost the same way in a tumble).
    let ls_norms: Vec<f64> = ls_c.iter().map(norm).collect();
    let noise = if ls_norms.len() > 2 {
        let d2: f64 = ls_norms.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
        (d2 / (ls_norms.len() - 1) as f64 / 2.0).sqrt().min(la.std)
    } else {
        0.0
    };
    let unexplained = 100.0 * (la.std * la.std - noise * noise).max(0.0).sqrt() / la.mean;
    lab.value(&format!("{prefix}.ls.norm_after.noise_std"), noise);
    let name = format!("{prefix}.ls.norm_after.unexplained_std_percent");
    let (good, fair) = rating(unexplained, 1.0, 3.0);
    let sentence = vec![
        Inline::text("Norm std after least squares "),
        lab.fig(
            &format!("{prefix}.ls.norm_after.rel_std_percent"),
            100.0 * la.std / la.mean,
        ),
        Inline::text(" % of the field (naive "),
        lab.fig(
            &format!("{prefix}.naive.norm_after.rel_std_percent"),
            100.0 * na.std / na.mean,
        ),
        Inline::text(" %), of which "),
        lab.fig(&name, unexplained),
        Inline::text(&format!(
            " % is not sample-to-sample noise{}",
            judged(
                unexplained,
                1.0,
                3.0,
                " %",
                "the tumble may miss directions, hold motion (accelerations), or be disturbed"
            )
        )),
    ];
    lab.verdict(&name, good, fair, sentence);
    let stem = if prefix.ends_with("_mag") {
        prefix.to_string()
    } else {
        format!("{prefix}_{}", kind.name())
    };
    lab.figure(
        &stem,
        fig,
        true,
        "Raw, naive and least-squares calibrated samples; distribution of the norms.",
    )?;
    lab.calfiles
        .push((format!("{stem}_naive.cal.json"), naive_file.clone()));
    lab.calfiles
        .push((format!("{stem}_ls.cal.json"), ls_file.clone()));
    Ok(TumbleResult {
        naive: naive_file,
        ls: ls_file,
    })
}
