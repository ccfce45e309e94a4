//! Gyroscope figures: the long drift run and the integrated turns.

use super::ellipse::short;
use super::figure::{palette, Dash, Figure, LegendPos, Panel, Series, Style, XyPanel};
use super::{check, decimate, render};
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

/// Bias-corrected rate per axis (three panels) and the integrated angle versus time (the long
/// drift run: an hour at 50 Hz is decimated per pixel column of the figure's 1400 px width
/// as it is built, and keeps its envelope; a figure made wider afterwards draws those points).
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
    let (width, columns) = (1400, 2);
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
    // Each line decimated here as drawing would (to its panel's columns): the figure holds
    // at most four points per pixel column, not the whole hour.
    let line = |values: &[[f64; 3]], a: usize, panel: usize| {
        let cols = render::xy_plot_width(width, columns, panel % columns);
        let points = decimate::min_max_per_column_of(values.len(), cols, |i| {
            [p.time_s[i] * k, values[i][a]]
        });
        Series {
            label: names[a].to_string(),
            color: palette::AXES[a],
            style: Style::Line {
                width: 1,
                dash: Dash::Solid,
            },
            points,
        }
    };
    for (a, panel) in rates.iter_mut().enumerate() {
        panel.series.push(line(p.rate_dps, a, a));
        angle.series.push(line(p.angle_deg, a, 3));
    }
    Ok(Figure {
        title: "Gyroscope drift".to_string(),
        width,
        height: 900,
        columns,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The figure built with its lines decimated ahead draws, pixel for pixel and byte for
    /// byte, the figure that holds every sample (a random-walk angle over 40 minutes at 10 Hz,
    /// 24 000 points per line: far more than four per column of either panel column).
    #[test]
    fn lines_decimated_ahead_draw_the_full_figure() {
        let n = 24_000;
        let time: Vec<f64> = (0..n).map(|i| 3.0 + i as f64 * 0.1).collect();
        let rate: Vec<[f64; 3]> = (0..n)
            .map(|i| std::array::from_fn(|a| (((i * 7919 + a * 31) % 1013) as f64 - 506.0) * 1e-3))
            .collect();
        let mut acc = [0.0; 3];
        let angle: Vec<[f64; 3]> = rate
            .iter()
            .map(|r| {
                acc = std::array::from_fn(|a| acc[a] + 0.1 * r[a]);
                acc
            })
            .collect();
        let fig = gyro_drift(&DriftPlot {
            time_s: &time,
            rate_dps: &rate,
            angle_deg: &angle,
        })
        .unwrap();
        let mut full = fig.clone();
        let (k, _) = time_axis(&time);
        for (panel, values) in full.panels.iter_mut().zip([&rate, &rate, &rate, &angle]) {
            let Panel::Xy(xy) = panel else {
                panic!("x-y panels")
            };
            for s in xy.series.iter_mut() {
                assert!(s.points.len() <= 4 * 612, "{} points", s.points.len());
                let a = ["x", "y", "z"].iter().position(|l| *l == s.label).unwrap();
                s.points = time
                    .iter()
                    .zip(values.iter())
                    .map(|(t, v)| [t * k, v[a]])
                    .collect();
            }
        }
        assert!(
            fig.to_png().unwrap() == full.to_png().unwrap(),
            "PNG differs"
        );
        assert_eq!(fig.to_svg().unwrap(), full.to_svg().unwrap());
    }
}
