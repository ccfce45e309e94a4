//! The lab's analysis steps on plain data, shared by the built-in and the manifest runs. Each
//! step records its figures under dotted names, adds its section to the report and its
//! figure to the lab, and returns what later steps or truth checks need.

use crate::calfile::CalibrationFile;
use crate::core::SensorKind;
use crate::fit::ellipse::{fit_ellipse, EllipseFit, EllipseMethod};
use crate::fit::ellipsoid::{self, EllipsoidFit, Field, FitOptions, Method, Model};
use crate::fit::naive::{self, NaiveFit, OffsetRule, SixPositionOptions};
use crate::gyro::{self, Axis, BiasEstimate, Drift, TurnPair};
use crate::lab::Lab;
use crate::plot;
use crate::profile::Profile;
use crate::stats::{mean_std, MeanStd};
use crate::{allan, Error, Result};

const AXES: [&str; 3] = ["x", "y", "z"];

fn fmt3(v: [f64; 3], unit: &str) -> String {
    format!("{:.6}, {:.6}, {:.6} {unit}", v[0], v[1], v[2])
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Mean and std (N − 1) of the norms of `v`.
pub fn norms(v: &[[f64; 3]]) -> MeanStd {
    mean_std(v.iter().map(norm))
}

/// The 2-D ellipse fit of `points` (units `unit`) to a circle of `radius`.
pub fn ellipse(lab: &mut Lab, points: &[[f64; 2]], radius: f64, unit: &str) -> Result<EllipseFit> {
    let fit = fit_ellipse(points, radius, EllipseMethod::General)?;
    lab.value("ellipse.x0", fit.x0);
    lab.value("ellipse.y0", fit.y0);
    lab.value("ellipse.a", fit.a * fit.radius);
    lab.value("ellipse.b", fit.b * fit.radius);
    lab.value("ellipse.angle_deg", fit.angle_deg);
    lab.value("ellipse.radius", fit.radius);
    lab.value("ellipse.samples", fit.samples);
    lab.value("ellipse.norm_before.mean", fit.norm_before.mean);
    lab.value("ellipse.norm_before.std", fit.norm_before.std);
    lab.value("ellipse.norm_after.mean", fit.norm_after.mean);
    lab.value("ellipse.norm_after.std", fit.norm_after.std);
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
    lab.report.params(
        "Fitted ellipse (general conic, direct least squares)",
        &[
            ("centre", format!("{:.6}, {:.6} {unit}", fit.x0, fit.y0)),
            (
                "semi-axes a, b",
                format!("{:.6}, {:.6} {unit}", fit.a, fit.b),
            ),
            ("angle", format!("{:.3} deg", fit.angle_deg)),
            ("samples", fit.samples.to_string()),
            (
                "norm before",
                format!(
                    "{:.6} ± {:.6} {unit}",
                    fit.norm_before.mean, fit.norm_before.std
                ),
            ),
            (
                "norm after",
                format!(
                    "{:.6} ± {:.6} {unit}",
                    fit.norm_after.mean, fit.norm_after.std
                ),
            ),
        ],
    );
    lab.report
        .figure(&fig, "Raw and corrected points, fitted ellipse and circle.")?;
    lab.figures.push(("ellipse".into(), fig));
    Ok(fit)
}

/// A naive six-position calibration: `plus[i]`/`minus[i]` are axis i's readings (input
/// units) along and against the reference of magnitude `field`; `scale` converts counts to
/// input units (for the calibration file).
pub fn six_position(
    lab: &mut Lab,
    kind: SensorKind,
    plus: [&[f64]; 3],
    minus: [&[f64]; 3],
    field: f64,
    scale: f64,
) -> Result<CalibrationFile> {
    let opts = SixPositionOptions {
        allow_same_sign: kind == SensorKind::Mag,
    };
    let fit = naive::six_position(plus, minus, opts)?;
    let name = kind.name();
    let unit = Profile::unit(kind);
    lab.value3(&format!("naive.{name}.scale"), fit.scale);
    lab.value3(&format!("naive.{name}.offset"), fit.offset);
    let file = naive_file(kind, &fit, field, scale, "six-position")?;
    let positions: Vec<(String, [f64; 3])> = (0..3)
        .flat_map(|i| {
            let mp = mean_std(plus[i].iter().copied()).mean;
            let mm = mean_std(minus[i].iter().copied()).mean;
            let cp = field * (mp - fit.offset[i]) / fit.scale[i];
            let cm = field * (mm - fit.offset[i]) / fit.scale[i];
            let mut vp = [0.0; 3];
            vp[i] = cp;
            let mut vm = [0.0; 3];
            vm[i] = cm;
            [(format!("{}+", AXES[i]), vp), (format!("{}-", AXES[i]), vm)]
        })
        .collect();
    let refs: Vec<(&str, [f64; 3])> = positions.iter().map(|(l, v)| (l.as_str(), *v)).collect();
    let fig = plot::naive(&plot::NaivePlot {
        scale: fit.scale,
        scale_unit: unit,
        null_shift: fit.offset,
        positions: &refs,
        reference: field,
        unit,
    })?;
    lab.report.section(&format!("Six-position {name} (naive)"));
    lab.report.params(
        "Per-axis scale and null shift",
        &[
            ("scale", fmt3(fit.scale, unit)),
            ("null shift", fmt3(fit.offset, unit)),
            ("reference", format!("{field} {unit}")),
        ],
    );
    lab.report.figure(
        &fig,
        "Scale and null shift per axis; calibrated value per position.",
    )?;
    lab.figures.push((format!("naive_{name}"), fig));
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

/// The gyro bias from a still log (deg/s).
pub fn gyro_bias(
    lab: &mut Lab,
    source: &str,
    rate: &[[f64; 3]],
    t: &[f64],
) -> Result<BiasEstimate> {
    let est = gyro::estimate_bias(source, rate, Some(t))?;
    lab.value3("gyro.bias", est.bias);
    lab.value3("gyro.bias_std", est.std);
    lab.value3("gyro.bias_std_error", est.std_error);
    lab.value("gyro.bias_samples", est.samples);
    let still = gyro::check_still(&est, None);
    lab.report.section("Gyro bias");
    lab.report.params(
        "Bias from a still period",
        &[
            ("bias", fmt3(est.bias, "deg/s")),
            ("std", fmt3(est.std, "deg/s")),
            ("standard error", fmt3(est.std_error, "deg/s")),
            ("samples", est.samples.to_string()),
        ],
    );
    for w in &still.warnings {
        lab.warn(&format!("gyro bias: {w}"));
    }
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
    lab.value("gyro.drift.duration_s", d.duration_s);
    lab.value3("gyro.drift.final_angle", d.final_angle);
    lab.value3("gyro.drift.max_abs_angle", d.max_abs_angle);
    lab.value3("gyro.drift.rate_per_h", d.drift_rate_per_h);
    let fig = plot::gyro_drift(&plot::DriftPlot {
        time_s: &d.time_s,
        rate_dps: &d.rate,
        angle_deg: &d.angle,
    })?;
    lab.report.section("Gyro drift");
    lab.report.params(
        &format!(
            "Integrated angle over {:.0} s with the bias removed",
            d.duration_s
        ),
        &[
            ("final angle", fmt3(d.final_angle, "deg")),
            ("largest |angle|", fmt3(d.max_abs_angle, "deg")),
            ("drift rate", fmt3(d.drift_rate_per_h, "deg/h")),
        ],
    );
    lab.report.figure(
        &fig,
        "Bias-corrected rate and integrated angle versus time.",
    )?;
    lab.figures.push(("gyro_drift".into(), fig));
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

/// Scale factors from turns; returns the factor per axis that was given.
pub fn gyro_turns(
    lab: &mut Lab,
    turns: &[TurnLog],
    bias: [f64; 3],
    angle: f64,
) -> Result<Vec<(usize, f64)>> {
    let axis_of = |k: usize| [Axis::X, Axis::Y, Axis::Z][k];
    let mut out = Vec::new();
    let mut curves: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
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
                t0.clone(),
                gyro::cumtrapz(&t0, &y),
            ));
        }
        let sf = if results.len() == 2 {
            let (p, m) = (results[0].clone(), results[1].clone());
            let (p, m) = if p.angle > 0.0 { (p, m) } else { (m, p) };
            lab.value(
                &format!("gyro.turns.{ax}.plus_scale_factor"),
                p.scale_factor,
            );
            lab.value(
                &format!("gyro.turns.{ax}.minus_scale_factor"),
                m.scale_factor,
            );
            TurnPair::new(p, m)?.scale_factor
        } else {
            results[0].scale_factor
        };
        lab.value(&format!("gyro.turns.{ax}.scale_factor"), sf);
        lab.value(
            &format!("gyro.turns.{ax}.peak_angle"),
            results[0].peak_angle,
        );
        rows.push((format!("scale factor {ax}"), format!("{sf:.6}")));
        out.push((tl.axis, sf));
    }
    let plot_turns: Vec<plot::Turn> = curves
        .iter()
        .map(|(l, t, a)| plot::Turn {
            label: l,
            time_s: t,
            angle_deg: a,
        })
        .collect();
    let fig = plot::gyro_turn(&plot_turns, angle)?;
    lab.report.section("Gyro turns");
    lab.report.params(
        &format!("Scale factor = {angle} deg / integrated peak angle"),
        &rows,
    );
    lab.report.figure(
        &fig,
        "Integrated angle of each turn (bias removed, before scaling).",
    )?;
    lab.figures.push(("gyro_turns".into(), fig));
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
    lab.value(&format!("{prefix}.saturated_dropped"), dropped);
    if dropped > 0 {
        lab.warn(&format!(
            "{prefix}: dropped {dropped} of {} samples with a component at full scale (|x| >= {:.4} {unit}); the sensor saturated, so rotate more slowly or use a wider range",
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
    lab.value(&format!("{prefix}.samples"), samples.len());
    lab.value(&format!("{prefix}.field"), nfield);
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
    lab.value3(&format!("{prefix}.ls.offset"), fit.offset);
    lab.value(
        &format!("{prefix}.ls.matrix"),
        serde_json::json!(fit.matrix),
    );
    lab.value(&format!("{prefix}.ls.residual_rms"), fit.residual_rms);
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
    lab.report.params(
        "Norm of the samples",
        &[
            (
                "raw",
                format!("{:.6} ± {:.6} {unit}", before.mean, before.std),
            ),
            (
                "naive (min/max)",
                format!(
                    "{:.6} ± {:.6} {unit}, RMS |v| − field {nr:.6} {unit}",
                    na.mean, na.std
                ),
            ),
            (
                "least squares (full, ML)",
                format!(
                    "{:.6} ± {:.6} {unit}, RMS |v| − field {lr:.6} {unit}",
                    la.mean, la.std
                ),
            ),
        ],
    );
    lab.report.params(
        "Least-squares calibration: v = M (x − b)",
        &[
            ("b", fmt3(fit.offset, unit)),
            ("M row 1", fmt3(fit.matrix[0], "")),
            ("M row 2", fmt3(fit.matrix[1], "")),
            ("M row 3", fmt3(fit.matrix[2], "")),
            ("field", format!("{:.6} {unit}", fit.field)),
            ("residual rms", format!("{:.6} {unit}", fit.residual_rms)),
        ],
    );
    if lr >= nr {
        lab.warn(&format!(
            "{prefix}: the least-squares calibration's RMS norm error ({lr:.4} {unit}) is not below \
             the naive one ({nr:.4} {unit}); the tumble may not cover enough directions"
        ));
    }
    lab.report.figure(
        &fig,
        "Raw, naive and least-squares calibrated samples; norms per sample.",
    )?;
    let stem = if prefix.ends_with("_mag") {
        prefix.to_string()
    } else {
        format!("{prefix}_{}", kind.name())
    };
    lab.figures.push((stem.clone(), fig));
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

/// Allan deviation of a still gyro log (deg/s at `rate_hz`), with its noise parameters.
/// Returns `(arw, bias instability, rrw)` per axis in (deg/s)/√Hz, deg/s, (deg/s)·√Hz
/// (NaN where a term could not be read).
pub fn allan(lab: &mut Lab, rate: &[[f64; 3]], rate_hz: f64) -> Result<[[f64; 3]; 3]> {
    let columns: Vec<Vec<f64>> = (0..3)
        .map(|k| rate.iter().map(|v| v[k]).collect())
        .collect();
    let mut opts = allan::Options::new(1.0 / rate_hz);
    opts.unit = allan::RateUnit::DegPerS;
    let res = allan::analyse(columns, &opts, &|| {})?;
    let mut params = [[f64::NAN; 3]; 3];
    let mut rows = Vec::new();
    let mut lines = Vec::new();
    let mut labels = Vec::new();
    for (a, ax) in res.axes.iter().enumerate() {
        let Some(noise) = &ax.noise else { continue };
        for (j, (name, p)) in [
            ("arw", &noise.arw),
            ("bias_instability", &noise.bias_instability),
            ("rrw", &noise.rrw),
        ]
        .into_iter()
        .enumerate()
        {
            if let Some(p) = p {
                params[j][a] = p.value;
                rows.push((
                    format!("{name} {}", AXES[a]),
                    format!("{:.6} {}", p.value, p.unit),
                ));
                if let Some(l) = &p.line {
                    labels.push((format!("{name} {}", AXES[a]), l.slope, l.coeff, a));
                }
            }
        }
    }
    for (j, name) in ["arw", "bias_instability", "rrw"].iter().enumerate() {
        lab.value3(&format!("allan.noise.{name}"), params[j]);
    }
    lab.value("allan.tau_s", res.tau.clone());
    for (a, ax) in res.axes.iter().enumerate() {
        lab.value(&format!("allan.dev.{}", AXES[a]), ax.dev.clone());
    }
    for (label, slope, coeff, a) in &labels {
        lines.push(plot::NoiseLine {
            label,
            slope: *slope,
            at_1s: *coeff,
            axis: *a,
        });
    }
    let bounds: Vec<(Vec<f64>, Vec<f64>)> = res
        .axes
        .iter()
        .map(|ax| {
            let lo = ax
                .ci_low
                .iter()
                .zip(&ax.dev)
                .map(|(l, d)| l.unwrap_or(*d))
                .collect();
            let hi = ax
                .ci_high
                .iter()
                .zip(&ax.dev)
                .map(|(h, d)| h.unwrap_or(*d))
                .collect();
            (lo, hi)
        })
        .collect();
    let names = ["gyro x", "gyro y", "gyro z"];
    let axes: Vec<plot::AllanAxis> = res
        .axes
        .iter()
        .enumerate()
        .map(|(a, ax)| plot::AllanAxis {
            label: names[a],
            tau_s: &res.tau,
            deviation: &ax.dev,
            lo: &bounds[a].0,
            hi: &bounds[a].1,
        })
        .collect();
    let fig = plot::allan(&plot::AllanPlot {
        axes: &axes,
        lines: &lines,
        points: &[],
        unit: "deg/s",
    })?;
    lab.report.section("Allan deviation");
    lab.report.params("Noise parameters per axis", &rows);
    lab.report.figure(
        &fig,
        "Overlapping Allan deviation per axis with confidence bars and fitted noise lines.",
    )?;
    lab.figures.push(("allan".into(), fig));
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
