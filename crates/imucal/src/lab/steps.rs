//! The lab's analysis steps on plain data, shared by the built-in and the manifest runs. Each
//! step records its figures under dotted names, adds its section to the report and its
//! figure to the lab, and returns what later steps or truth checks need.

use crate::calfile::CalibrationFile;
use crate::core::SensorKind;
use crate::fit::ellipse::{fit_ellipse, EllipseFit, EllipseMethod};
use crate::fit::ellipsoid::{self, EllipsoidFit, Field, FitOptions, Method, Model};
use crate::fit::naive::{self, NaiveFit, OffsetRule, SixPositionOptions};
use crate::gyro::{self, still, Axis, BiasEstimate, Drift, TurnPair};
use crate::lab::Lab;
use crate::plot;
use crate::profile::Profile;
use crate::report::Inline;
use crate::stats::{mean_std, MeanStd};
use crate::warning::Settings;
use crate::{allan, Error, Result};

const AXES: [&str; 3] = ["x", "y", "z"];

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Mean and std (N − 1) of the norms of `v`.
pub fn norms(v: &[[f64; 3]]) -> MeanStd {
    mean_std(v.iter().map(norm))
}

/// Rates `value` (smaller is better): good below `good`, fair below `fair`, else check.
fn rating(value: f64, good: f64, fair: f64) -> (bool, bool) {
    (value < good, value < fair)
}

/// The words of a rating, for the end of a verdict sentence.
fn judged(value: f64, good: f64, fair: f64, unit: &str, advice: &str) -> String {
    if value < good {
        format!(": good (< {good}{unit})")
    } else if value < fair {
        format!(": fair (< {fair}{unit}; good is < {good}{unit})")
    } else {
        format!(": check (>= {fair}{unit}); {advice}")
    }
}

/// The limits of a figure's rating: below `good` it is good, below `fair` fair, else to
/// check, with `advice`; `unit` follows each limit in the words.
struct Limits<'a> {
    good: f64,
    fair: f64,
    unit: &'a str,
    advice: &'a str,
}

/// One verdict on one figure: `lead`, the figure `name` = `value` (recorded), `after` (its
/// unit and words), then its rating by `limits` ([`judged`]).
fn verdict_on(lab: &mut Lab, name: &str, value: f64, lead: &str, after: &str, limits: Limits) {
    let Limits {
        good,
        fair,
        unit,
        advice,
    } = limits;
    let (is_good, is_fair) = rating(value, good, fair);
    let sentence = vec![
        Inline::text(lead),
        lab.fig(name, value),
        Inline::text(&format!(
            "{after}{}",
            judged(value, good, fair, unit, advice)
        )),
    ];
    lab.verdict(name, is_good, is_fair, sentence);
}

/// The 2-D ellipse fit of `points` (units `unit`) to a circle of `radius`, by `method`.
pub fn ellipse(
    lab: &mut Lab,
    points: &[[f64; 2]],
    radius: f64,
    unit: &str,
    method: EllipseMethod,
) -> Result<EllipseFit> {
    let fit = fit_ellipse(points, radius, method)?;
    lab.value("ellipse.method", fit.method);
    let rows = vec![
        (
            "centre x0, y0".to_string(),
            vec![
                lab.fig("ellipse.x0", fit.x0),
                Inline::text(", "),
                lab.fig("ellipse.y0", fit.y0),
                Inline::text(&format!(" {unit}")),
            ],
        ),
        (
            "semi-axes a, b".to_string(),
            vec![
                lab.fig("ellipse.a", fit.a * fit.radius),
                Inline::text(", "),
                lab.fig("ellipse.b", fit.b * fit.radius),
                Inline::text(&format!(" {unit}")),
            ],
        ),
        (
            "angle of a from x".to_string(),
            vec![
                lab.fig("ellipse.angle_deg", fit.angle_deg),
                Inline::text(" deg"),
            ],
        ),
        (
            "circle radius R".to_string(),
            vec![
                lab.fig("ellipse.radius", fit.radius),
                Inline::text(&format!(" {unit}")),
            ],
        ),
        (
            "samples".to_string(),
            vec![lab.fig("ellipse.samples", fit.samples as f64)],
        ),
        (
            "norm before".to_string(),
            vec![
                lab.fig("ellipse.norm_before.mean", fit.norm_before.mean),
                Inline::text(" ± "),
                lab.fig("ellipse.norm_before.std", fit.norm_before.std),
                Inline::text(&format!(" {unit}")),
            ],
        ),
        (
            "norm after".to_string(),
            vec![
                lab.fig("ellipse.norm_after.mean", fit.norm_after.mean),
                Inline::text(" ± "),
                lab.fig("ellipse.norm_after.std", fit.norm_after.std),
                Inline::text(&format!(" {unit}")),
            ],
        ),
    ];
    let rel = 100.0 * fit.norm_after.std / fit.norm_after.mean;
    if let Some(w) = fit.radius_warning() {
        lab.warn(&w.to_string());
    }
    let corrected = fit.correct_all(points);
    let fig = plot::ellipse_2d(&plot::EllipsePlot {
        raw: points,
        corrected: &corrected,
        fit: plot::Ellipse2 {
            center: [fit.x0, fit.y0],
            matrix: fit.matrix,
            radius: fit.radius,
        },
        unit,
    })?;
    lab.report.section("2-D ellipse");
    let caption = match method {
        EllipseMethod::Lab => "Fitted ellipse (axis-aligned, the lab's linear least squares)",
        EllipseMethod::General => "Fitted ellipse (general conic, direct least squares)",
        EllipseMethod::Course { .. } => "Fitted ellipse (the course's iterative method)",
    };
    lab.report.figures(caption, rows);
    let name = "ellipse.norm_after.rel_std_percent";
    verdict_on(
        lab,
        name,
        rel,
        "Corrected radius std ",
        " % of its mean",
        Limits {
            good: 1.0,
            fair: 5.0,
            unit: " %",
            advice: "the points may not lie on one ellipse",
        },
    );
    lab.figure(
        "ellipse",
        fig,
        false,
        "Raw and corrected points, fitted ellipse and circle.",
    )?;
    Ok(fit)
}

/// A naive six-position calibration: `plus[i]`/`minus[i]` are axis i's readings (input
/// units) along and against the reference; `scale` converts counts to input units (for the
/// calibration file and the table in counts). The reference is `field` (1 g; the local
/// field in µT) when given, else the mean of the six half-ranges (a magnetometer's local
/// field, unknown to the lab: the scale errors are then each axis's against the others').
///
/// When the inputs are raw counts (`scale` is not 1) the table gives the offsets in LSB and
/// the scale factors in LSB per reference unit (LSB per g), two decimals.
pub fn six_position(
    lab: &mut Lab,
    kind: SensorKind,
    plus: [&[f64]; 3],
    minus: [&[f64]; 3],
    field: Option<f64>,
    scale: f64,
) -> Result<CalibrationFile> {
    let opts = SixPositionOptions {
        allow_same_sign: kind == SensorKind::Mag,
        ..SixPositionOptions::default()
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

fn naive_file(
    kind: SensorKind,
    fit: &NaiveFit,
    field: f64,
    scale: f64,
    method: &str,
) -> Result<CalibrationFile> {
    // The fit is in input units; the file maps raw counts: v = diag(field/s)(scale*raw - o).
    let cal = fit
        .calibration(field, scale)
        .map_err(|e| Error::Degenerate(format!("the naive calibration is unusable: {e}")))?;
    let mut f = CalibrationFile::new(
        kind,
        "diag",
        method,
        &cal,
        "LSB",
        Profile::unit(kind),
        field,
    );
    f.provenance.command = "imucal lab".into();
    Ok(f)
}

/// The gyro bias from a still log (deg/s); `profile` gives the datasheet noise the log's
/// spread is judged against.
pub fn gyro_bias(
    lab: &mut Lab,
    source: &str,
    rate: &[[f64; 3]],
    t: &[f64],
    profile: Option<&Profile>,
) -> Result<BiasEstimate> {
    let est = gyro::estimate_bias(source, rate, Some(t))?;
    let expected = profile.and_then(|p| {
        let d = est.duration_s.filter(|d| *d > 0.0)?;
        let hz = (est.samples - 1) as f64 / d;
        Some(still::datasheet_noise(p.gyro_noise_dps_per_rthz, hz))
    });
    let verdict = gyro::check_still(&est, expected);
    let rows = vec![
        ("bias".to_string(), lab.fig3("gyro.bias", est.bias, "deg/s")),
        (
            "std".to_string(),
            lab.fig3("gyro.bias_std", est.std, "deg/s"),
        ),
        (
            "standard error".to_string(),
            lab.fig3("gyro.bias_std_error", est.std_error, "deg/s"),
        ),
        (
            "samples".to_string(),
            vec![lab.fig("gyro.bias_samples", est.samples as f64)],
        ),
    ];
    lab.report.section("Gyro bias");
    lab.report.figures("Bias from a still period", rows);
    for w in &verdict.warnings {
        lab.warn(&format!("{source}: {w}"));
    }
    let wander = verdict.wander_ratio.iter().fold(0.0f64, |m, r| m.max(*r));
    let name = "gyro.bias.max_wander_ratio";
    let mut sentence = vec![
        Inline::text("Spread of the rate over its sample-to-sample noise "),
        lab.fig(name, wander),
        Inline::text(&judged(
            wander,
            still::WANDER_LIMIT,
            2.0 * still::WANDER_LIMIT,
            "",
            "the sensor probably moved: record a still period again",
        )),
    ];
    if let Some(r) = verdict.noise_ratio {
        let worst = r.iter().fold(0.0f64, |m, x| m.max(*x));
        sentence.push(Inline::text("; noise "));
        sentence.push(lab.fig("gyro.bias.max_noise_ratio", worst));
        sentence.push(Inline::text(&format!(
            " times the datasheet's{}",
            if worst > still::NOISE_LIMIT {
                format!(
                    " (above {}: check the profile or vibration)",
                    still::NOISE_LIMIT
                )
            } else {
                format!(" (at most {})", still::NOISE_LIMIT)
            }
        )));
    }
    sentence.push(Inline::text("."));
    let (good, fair) = rating(wander, still::WANDER_LIMIT, 2.0 * still::WANDER_LIMIT);
    lab.verdict(name, good, fair, sentence);
    Ok(est)
}

/// The integrated angle of a still log with `bias` removed.
pub fn gyro_drift(
    lab: &mut Lab,
    source: &str,
    rate: &[[f64; 3]],
    t: &[f64],
    bias: [f64; 3],
) -> Result<Drift> {
    let d = gyro::drift(source, rate, t, bias)?;
    let rows = vec![
        (
            "duration".to_string(),
            vec![
                lab.fig("gyro.drift.duration_s", d.duration_s),
                Inline::text(" s"),
            ],
        ),
        (
            "final angle".to_string(),
            lab.fig3("gyro.drift.final_angle", d.final_angle, "deg"),
        ),
        (
            "largest |angle|".to_string(),
            lab.fig3("gyro.drift.max_abs_angle", d.max_abs_angle, "deg"),
        ),
        (
            "drift rate".to_string(),
            lab.fig3("gyro.drift.rate_per_h", d.drift_rate_per_h, "deg/h"),
        ),
    ];
    let fig = plot::gyro_drift(&plot::DriftPlot {
        time_s: &d.time_s,
        rate_dps: &d.rate,
        angle_deg: &d.angle,
    })?;
    lab.report.section("Gyro drift");
    lab.report
        .figures("Integrated angle with the bias removed", rows);
    let worst = d
        .drift_rate_per_h
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let name = "gyro.drift.max_abs_rate_per_h";
    verdict_on(
        lab,
        name,
        worst,
        "Largest drift rate after removing the bias ",
        " deg/h",
        Limits {
            good: 10.0,
            fair: 60.0,
            unit: " deg/h",
            advice: "the bias changed between the two logs (warm-up?) or was estimated from a log that was not still",
        },
    );
    lab.figure(
        "gyro_drift",
        fig,
        false,
        "Bias-corrected rate and integrated angle versus time.",
    )?;
    Ok(d)
}

/// One turn log: `(source, rate deg/s, time s, signed angle deg)`.
pub type TurnSegment<'a> = (String, &'a [[f64; 3]], &'a [f64], f64);

/// One axis's turn log for [`gyro_turns`]: either one log (turn and back) or a pair.
pub struct TurnLog<'a> {
    /// The axis.
    pub axis: usize,
    /// The logs: `(source, rate deg/s, time s, signed angle deg)`; one or two.
    pub logs: Vec<TurnSegment<'a>>,
}

/// Scale factors from turns; returns the factor per axis that was given. `angle` is the
/// nominal turn (degrees), drawn as the target lines of the figure.
pub fn gyro_turns(
    lab: &mut Lab,
    turns: &[TurnLog],
    bias: [f64; 3],
    angle: f64,
) -> Result<Vec<(usize, f64)>> {
    let axis_of = |k: usize| [Axis::X, Axis::Y, Axis::Z][k];
    let mut out = Vec::new();
    let mut curves: Vec<(String, usize, Vec<f64>, Vec<f64>)> = Vec::new();
    let mut rows = Vec::new();
    for tl in turns {
        let ax = AXES[tl.axis];
        let mut results = Vec::new();
        for (source, rate, t, a) in &tl.logs {
            results.push(gyro::turn_scale(
                source,
                rate,
                t,
                bias,
                axis_of(tl.axis),
                *a,
            )?);
            let y: Vec<f64> = rate.iter().map(|v| v[tl.axis] - bias[tl.axis]).collect();
            let t0: Vec<f64> = t.iter().map(|x| x - t[0]).collect();
            curves.push((
                format!("{ax} ({a:+} deg)"),
                tl.axis,
                t0.clone(),
                gyro::cumtrapz(&t0, &y),
            ));
        }
        let mut cell = Vec::new();
        let sf = if results.len() == 2 {
            let (p, m) = (results[0].clone(), results[1].clone());
            let (p, m) = if p.angle > 0.0 { (p, m) } else { (m, p) };
            let pair = TurnPair::new(p.clone(), m.clone())?;
            cell.push(lab.fig(&format!("gyro.turns.{ax}.scale_factor"), pair.scale_factor));
            cell.push(Inline::text(" (+ turn "));
            cell.push(lab.fig(
                &format!("gyro.turns.{ax}.plus_scale_factor"),
                p.scale_factor,
            ));
            cell.push(Inline::text(", − turn "));
            cell.push(lab.fig(
                &format!("gyro.turns.{ax}.minus_scale_factor"),
                m.scale_factor,
            ));
            cell.push(Inline::text(")"));
            pair.scale_factor
        } else {
            let sf = results[0].scale_factor;
            cell.push(lab.fig(&format!("gyro.turns.{ax}.scale_factor"), sf));
            sf
        };
        cell.push(Inline::text("; peak angle "));
        cell.push(lab.fig(
            &format!("gyro.turns.{ax}.peak_angle"),
            results[0].peak_angle,
        ));
        cell.push(Inline::text(" deg"));
        if let Some(w) = gyro::scale_factor_warning(sf, Settings::Manifest) {
            lab.warn(&format!("axis {ax}: {w}"));
        }
        rows.push((format!("scale factor {ax}"), cell));
        out.push((tl.axis, sf));
    }
    let plot_turns: Vec<plot::Turn> = curves
        .iter()
        .map(|(l, axis, t, a)| plot::Turn {
            label: l,
            axis: *axis,
            time_s: t,
            angle_deg: a,
        })
        .collect();
    let fig = plot::gyro_turn(&plot_turns, angle)?;
    lab.report.section("Gyro turns");
    lab.report.figures(
        "Scale factor = the angle turned / the integrated peak angle",
        rows,
    );
    let (worst, wax) = out
        .iter()
        .map(|(a, f)| (100.0 * (f - 1.0).abs(), *a))
        .fold((0.0f64, 0), |m, x| if x.0 > m.0 { x } else { m });
    let name = "gyro.turns.max_abs_scale_error_percent";
    verdict_on(
        lab,
        name,
        worst,
        &format!("Largest |scale factor − 1| ({} axis) ", AXES[wax]),
        " %",
        Limits {
            good: 2.0,
            fair: 10.0,
            unit: " %",
            advice: "check the turn angle, the units (scale/profile) and that the turn was about one axis",
        },
    );
    lab.figure(
        "gyro_turns",
        fig,
        false,
        "Integrated angle of each turn (bias removed, before scaling).",
    )?;
    Ok(out)
}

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
/// fits, and said so.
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
        lab.warn(&format!(
            "the least-squares calibration's RMS norm error ({lr:.4} {unit}) is not below \
             the naive one ({nr:.4} {unit}); the tumble may not cover enough directions"
        ));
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

fn ls_file(kind: SensorKind, fit: &EllipsoidFit, scale: f64) -> Result<CalibrationFile> {
    let mut f = fit.calibration_file(kind, scale, Profile::unit(kind))?;
    f.provenance.command = "imucal lab".into();
    Ok(f)
}

/// Allan deviation of a still gyro log (deg/s at `rate_hz`), with its noise parameters;
/// `profile` gives the datasheet noise density the angle random walk is judged against.
/// Returns `(arw, bias instability, rrw)` per axis in (deg/s)/√Hz, deg/s, (deg/s)·√Hz
/// (NaN where a term could not be read).
pub fn allan(
    lab: &mut Lab,
    rate: &[[f64; 3]],
    rate_hz: f64,
    profile: Option<&Profile>,
) -> Result<[[f64; 3]; 3]> {
    let columns: Vec<Vec<f64>> = (0..3)
        .map(|k| rate.iter().map(|v| v[k]).collect())
        .collect();
    let mut opts = allan::Options::new(1.0 / rate_hz);
    opts.unit = allan::RateUnit::DegPerS;
    let res = allan::analyse(columns, &opts, &|| {})?;
    let mut params = [[f64::NAN; 3]; 3];
    let mut units = ["", "", ""].map(String::from);
    for (a, ax) in res.axes.iter().enumerate() {
        let Some(noise) = &ax.noise else { continue };
        for (j, p) in [&noise.arw, &noise.bias_instability, &noise.rrw]
            .into_iter()
            .enumerate()
        {
            if let Some(p) = p {
                params[j][a] = p.value;
                units[j].clone_from(&p.unit);
            }
        }
    }
    lab.value("allan.tau_s", res.tau.clone());
    for (a, ax) in res.axes.iter().enumerate() {
        lab.value(&format!("allan.dev.{}", AXES[a]), ax.dev.clone());
    }
    let mut rows = Vec::new();
    for (j, (name, label)) in [
        ("arw", "angle random walk N"),
        ("bias_instability", "bias instability B"),
        ("rrw", "rate random walk K"),
    ]
    .into_iter()
    .enumerate()
    {
        let unit = if units[j].is_empty() {
            "(not read)".to_string()
        } else {
            units[j].clone()
        };
        rows.push((
            label.to_string(),
            lab.fig3(&format!("allan.noise.{name}"), params[j], &unit),
        ));
    }
    let fig = plot::allan_of(&res, &["gyro x", "gyro y", "gyro z"], "deg/s")?;
    lab.report.section("Allan deviation");
    lab.report.figures("Noise parameters per axis", rows);
    let worst = params[0]
        .iter()
        .fold(0.0f64, |m, x| if x.is_finite() { m.max(*x) } else { m });
    match profile {
        Some(p) if p.gyro_noise_dps_per_rthz > 0.0 && worst > 0.0 => {
            let ratio = worst / p.gyro_noise_dps_per_rthz;
            if ratio > still::NOISE_LIMIT {
                lab.warn(&format!(
                    "the angle random walk ({worst:.4} (deg/s)/√Hz) is {ratio:.1} times the {} datasheet's {} (deg/s)/√Hz: check the profile or scale, or vibration during the log",
                    p.name, p.gyro_noise_dps_per_rthz
                ));
            }
            let name = "allan.noise.arw_datasheet_ratio";
            let (good, fair) = rating(ratio, 2.0, still::NOISE_LIMIT);
            let sentence = vec![
                Inline::text("Largest angle random walk "),
                lab.named(&format!(
                    "allan.noise.arw.{}",
                    AXES[params[0].iter().position(|x| *x == worst).unwrap_or(0)]
                )),
                Inline::text(" (deg/s)/√Hz, "),
                lab.fig(name, ratio),
                Inline::text(&format!(
                    " times the datasheet's{}",
                    judged(
                        ratio,
                        2.0,
                        still::NOISE_LIMIT,
                        "x",
                        "check the profile or scale, or vibration during the log"
                    )
                )),
            ];
            lab.verdict(name, good, fair, sentence);
        }
        _ => {
            let read = params.iter().flatten().filter(|x| x.is_finite()).count();
            let name = "allan.noise.terms_read";
            let sentence = vec![
                lab.fig(name, read as f64),
                Inline::text(&format!(
                    " of 9 noise terms could be read from the curves{}",
                    if read >= 6 {
                        ": good (at least 6)"
                    } else {
                        ": check (fewer than 6); a longer still log shows more of the curve"
                    }
                )),
            ];
            lab.verdict(name, read >= 6, read >= 3, sentence);
        }
    }
    lab.figure(
        "allan",
        fig,
        false,
        "Overlapping Allan deviation per axis (x red, y green, z blue) with confidence bars, \
         the fitted N (dashed) and K (dotted) lines and the N, B, K read points.",
    )?;
    Ok(params)
}

/// `[multipos]`: records the multi-position calibration (T, K, b of both sensors with their
/// standard errors, the poses and residuals) and its figure. `gravity` is the local gravity
/// in m/s² when the accelerometer was fitted in m/s² (else in g).
pub fn multipos(
    lab: &mut Lab,
    r: &crate::multipos::Multipos,
    acc: &[[f64; 3]],
    acc_t: &[f64],
    gravity: Option<f64>,
) -> Result<()> {
    let (a, g) = (&r.accel, &r.gyro);
    lab.value("multipos.poses", r.poses.len());
    lab.value("multipos.accel.T", serde_json::json!(a.t));
    lab.value3("multipos.accel.K", a.k);
    lab.value3("multipos.accel.K_std", a.k_se);
    lab.value3("multipos.accel.b_lsb", a.b);
    lab.value3("multipos.accel.b_std_lsb", a.b_se);
    lab.value("multipos.accel.residual_rms", a.residual_rms);
    lab.value("multipos.gyro.T", serde_json::json!(g.t));
    lab.value("multipos.gyro.T_std", serde_json::json!(g.t_se));
    lab.value3("multipos.gyro.K_rad_s", g.k);
    lab.value3("multipos.gyro.K_std_rad_s", g.k_se);
    lab.value3("multipos.gyro.b_lsb", g.b);
    lab.value("multipos.gyro.residual_rms", g.residual_rms);
    let m = a.matrix();
    let norm: Vec<f64> = acc
        .iter()
        .map(|v| {
            use crate::core::mat3;
            mat3::norm(mat3::mul_vec(&m, mat3::sub(*v, a.b)))
        })
        .collect();
    let iv: Vec<[f64; 2]> = r.poses.iter().map(|p| [p.start_s, p.end_s]).collect();
    let res: Vec<f64> = r.poses.iter().map(|p| p.acc_residual).collect();
    let gres: Vec<f64> = r.motions.iter().map(|m| m.residual_deg).collect();
    let fig = plot::multipos(&plot::MultiposPlot {
        time_s: acc_t,
        acc_norm: &norm,
        intervals: &iv,
        acc_residual: &res,
        acc_unit: if gravity.is_some() { "m/s^2" } else { "g" },
        gravity: gravity.unwrap_or(1.0),
        gyro_residual_deg: &gres,
    })?;
    lab.figures.push(("multipos".into(), fig));
    Ok(())
}
