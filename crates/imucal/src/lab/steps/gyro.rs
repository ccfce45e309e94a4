//! The lab's gyroscope steps: `[gyro_bias]` (the bias of a still log, judged still or not),
//! `[gyro_drift]` (the integrated angle with the bias removed) and `[gyro_turns]` (scale
//! factors from turns). Uses `verdict.rs` below it in `lab/steps/`; the Allan deviation of
//! a still log is `allan.rs` beside it.

use crate::gyro::{self, still, Axis, BiasEstimate, Drift, TurnPair};
use crate::lab::Lab;
use crate::plot;
use crate::profile::Profile;
use crate::report::Inline;
use crate::warning::Settings;
use crate::Result;

use super::verdict::{judged, rating, verdict_on, Limits, AXES};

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
