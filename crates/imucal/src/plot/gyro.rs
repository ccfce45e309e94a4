//! Gyroscope figures: the long drift run and the integrated turns.

use super::check;
use super::ellipse::short;
use super::figure::{palette, Dash, Figure, LegendPos, Panel, Series, Style, XyPanel};
use crate::Result;

/// Above this span (s) the time axis is in minutes.
const MINUTES_ABOVE_S: f64 = 1200.0;

/// Input of [`gyro_drift`].
#[derive(Debug, Clone, Copy)]
pub struct DriftPlot<'a> {
    /// Sample times in seconds.
    pub time_s: &'a [f64],
    /// Bias-corrected rate (x, y, z) in deg/s, one per time.
    pub rate_dps: &'a [[f64; 3]],
    /// Integrated angle (x, y, z) in degrees, one per time.
    pub angle_deg: &'a [[f64; 3]],
}

fn time_axis(time_s: &[f64]) -> (f64, &'static str) {
    let span = time_s.last().copied().unwrap_or(0.0) - time_s.first().copied().unwrap_or(0.0);
    if span > MINUTES_ABOVE_S {
        (1.0 / 60.0, "time (min)")
    } else {
        (1.0, "time (s)")
    }
}

fn per_axis(time: &[f64], k: f64, values: &[[f64; 3]], axis: usize) -> Vec<[f64; 2]> {
    time.iter()
        .zip(values)
        .map(|(t, v)| [t * k, v[axis]])
        .collect()
}

/// Bias-corrected rate per axis (three panels) and the integrated angle versus time (the long drift run: an hour
/// at 50 Hz is decimated per pixel column and keeps its envelope).
///
/// Errors: empty or non-finite inputs, lengths that differ ([`crate::Error::Input`]).
pub fn gyro_drift(p: &DriftPlot) -> Result<Figure> {
    const NAME: &str = "gyro drift";
    check::nonempty(NAME, "time", p.time_s.len())?;
    check::finite1(NAME, "time", p.time_s)?;
    check::same_len(NAME, ("time", p.time_s.len()), ("rate", p.rate_dps.len()))?;
    check::same_len(NAME, ("time", p.time_s.len()), ("angle", p.angle_deg.len()))?;
    check::finite(NAME, "rate", p.rate_dps)?;
    check::finite(NAME, "angle", p.angle_deg)?;
    let (k, t_label) = time_axis(p.time_s);
    let names = ["x", "y", "z"];
    let mut rates: Vec<XyPanel> = names
        .iter()
        .map(|n| {
            XyPanel::new(
                &format!("Bias-corrected rate, {n}"),
                t_label,
                "rate (deg/s)",
            )
        })
        .collect();
    let mut angle = XyPanel::new("Integrated angle (drift)", t_label, "angle (deg)");
    angle.legend = LegendPos::UpperLeft;
    for (a, name) in names.iter().enumerate() {
        let thin = |points| Series {
            label: name.to_string(),
            color: palette::AXES[a],
            style: Style::Line {
                width: 1,
                dash: Dash::Solid,
            },
            points,
        };
        rates[a]
            .series
            .push(thin(per_axis(p.time_s, k, p.rate_dps, a)));
        angle
            .series
            .push(thin(per_axis(p.time_s, k, p.angle_deg, a)));
    }
    Ok(Figure {
        title: "Gyroscope drift".to_string(),
        width: 1400,
        height: 900,
        columns: 2,
        panels: rates.into_iter().chain([angle]).map(Panel::Xy).collect(),
    })
}

/// One integrated turn for [`gyro_turn`].
#[derive(Debug, Clone, Copy)]
pub struct Turn<'a> {
    /// Legend entry, e.g. `"+Z turn"`.
    pub label: &'a str,
    /// The turn's axis (0 x, 1 y, 2 z): its colour (x red, y green, z blue).
    pub axis: usize,
    /// Sample times in seconds.
    pub time_s: &'a [f64],
    /// Integrated angle in degrees about the turn's axis, one per time.
    pub angle_deg: &'a [f64],
}

/// Turn angle versus time for each turn, coloured by axis (a second turn about the same axis
/// dashed, a third dotted), with the target lines at `±target_deg` (grey, dashed).
///
/// Errors: no turns, empty or non-finite data, lengths that differ, a non-positive target
/// ([`crate::Error::Input`]).
pub fn gyro_turn(turns: &[Turn], target_deg: f64) -> Result<Figure> {
    const NAME: &str = "gyro turn";
    check::nonempty(NAME, "turns", turns.len())?;
    check::positive_scalar(NAME, "target", target_deg)?;
    let mut all_t = Vec::new();
    for t in turns {
        check::nonempty(NAME, t.label, t.time_s.len())?;
        check::same_len(
            NAME,
            (&format!("{} time", t.label), t.time_s.len()),
            (&format!("{} angle", t.label), t.angle_deg.len()),
        )?;
        check::finite1(NAME, t.label, t.time_s)?;
        check::finite1(NAME, t.label, t.angle_deg)?;
        all_t.extend_from_slice(t.time_s);
    }
    let (t0, t1) = all_t
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (k, t_label) = time_axis(&[t0, t1]);
    let mut panel = XyPanel::new("Integrated turn angle", t_label, "angle (deg)");
    panel.legend = LegendPos::UpperLeft;
    let mut seen = [0usize; 3];
    for t in turns {
        let axis = t.axis.min(2);
        let dash = [Dash::Solid, Dash::Dashed, Dash::Dotted][seen[axis] % 3];
        seen[axis] += 1;
        let mut s = Series::line(
            t.label,
            palette::AXES[axis],
            t.time_s
                .iter()
                .zip(t.angle_deg)
                .map(|(s, a)| [s * k, *a])
                .collect(),
        );
        s.style = Style::Line { width: 2, dash };
        panel.series.push(s);
    }
    let negative = turns.iter().any(|t| t.angle_deg.iter().any(|a| *a < 0.0));
    let mut target = vec![[t0 * k, target_deg], [t1 * k, target_deg]];
    if negative {
        target.extend([
            [f64::NAN, f64::NAN],
            [t0 * k, -target_deg],
            [t1 * k, -target_deg],
        ]);
    }
    panel.series.push(Series::dashed(
        &format!("target ±{} deg", short(target_deg)),
        palette::REFERENCE,
        target,
    ));
    Ok(Figure {
        title: "Gyroscope turns".to_string(),
        width: 1200,
        height: 640,
        columns: 1,
        panels: vec![Panel::Xy(panel)],
    })
}
