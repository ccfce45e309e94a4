//! The multi-position calibration's figure: the still intervals over the accelerometer norm,
//! and the residual of every pose and motion.

use super::check;
use super::figure::{palette, Dash, Figure, Panel, Series, Style, XyPanel};
use crate::Result;

/// Input of [`multipos`].
#[derive(Debug, Clone, Copy)]
pub struct MultiposPlot<'a> {
    /// Accelerometer sample times, s.
    pub time_s: &'a [f64],
    /// Norm of each calibrated accelerometer sample, in `acc_unit`.
    pub acc_norm: &'a [f64],
    /// Still intervals kept, `[start, end]` s.
    pub intervals: &'a [[f64; 2]],
    /// `|a| − g` of each pose's calibrated mean, in `acc_unit`.
    pub acc_residual: &'a [f64],
    /// Unit of the accelerometer's output (`g`, `m/s^2`).
    pub acc_unit: &'a str,
    /// Magnitude of gravity in `acc_unit`.
    pub gravity: f64,
    /// Angle between carried and measured gravity after each motion, degrees.
    pub gyro_residual_deg: &'a [f64],
}

/// Three panels: the calibrated accelerometer norm versus time with the still intervals drawn
/// over it at the gravity level; the accelerometer residual per pose (bars); the gyroscope
/// residual per motion (bars).
///
/// Errors: empty or non-finite inputs, lengths that differ ([`crate::Error::Input`]).
pub fn multipos(p: &MultiposPlot) -> Result<Figure> {
    const NAME: &str = "multipos";
    check::nonempty(NAME, "time", p.time_s.len())?;
    check::same_len(NAME, ("time", p.time_s.len()), ("norm", p.acc_norm.len()))?;
    check::finite1(NAME, "time", p.time_s)?;
    check::finite1(NAME, "norm", p.acc_norm)?;
    check::nonempty(NAME, "poses", p.acc_residual.len())?;
    check::finite1(NAME, "accelerometer residual", p.acc_residual)?;
    check::finite1(NAME, "gyroscope residual", p.gyro_residual_deg)?;
    check::finite(NAME, "intervals", p.intervals)?;
    let mut norm = XyPanel::new(
        "Still intervals over the calibrated accelerometer norm",
        "time (s)",
        &format!("|a| ({})", p.acc_unit),
    );
    norm.series.push(Series {
        label: "|a|".into(),
        color: palette::RAW,
        style: Style::Line {
            width: 1,
            dash: Dash::Solid,
        },
        points: p
            .time_s
            .iter()
            .zip(p.acc_norm)
            .map(|(t, a)| [*t, *a])
            .collect(),
    });
    let mut spans = Vec::with_capacity(3 * p.intervals.len());
    for [a, b] in p.intervals {
        spans.extend([[*a, p.gravity], [*b, p.gravity], [f64::NAN, f64::NAN]]);
    }
    norm.series.push(Series {
        label: format!("still ({} intervals)", p.intervals.len()),
        color: palette::FIT,
        style: Style::Line {
            width: 5,
            dash: Dash::Solid,
        },
        points: spans,
    });
    let bars = |title: &str, x: &str, y: &str, values: &[f64], scale: f64, color| {
        let mut panel = XyPanel::new(title, x, y);
        panel.series.push(Series {
            label: String::new(),
            color,
            style: Style::Bars { width: 0.8 },
            points: values
                .iter()
                .enumerate()
                .map(|(i, v)| [i as f64, v * scale])
                .collect(),
        });
        panel
    };
    let milli = if p.acc_unit == "g" { "mg" } else { "mm/s^2" };
    let acc = bars(
        "Accelerometer residual |a| - g per pose",
        "pose",
        &format!("residual ({milli})"),
        p.acc_residual,
        1e3,
        palette::CORRECTED,
    );
    let gyro = bars(
        "Gyroscope residual per motion (carried vs measured gravity)",
        "motion",
        "angle (deg)",
        p.gyro_residual_deg,
        1.0,
        palette::NAIVE,
    );
    Ok(Figure {
        title: "Multi-position calibration".to_string(),
        width: 1400,
        height: 1000,
        columns: 1,
        panels: vec![Panel::Xy(norm), Panel::Xy(acc), Panel::Xy(gyro)],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_and_checks_its_input() {
        let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.01).collect();
        let n: Vec<f64> = t.iter().map(|x| 1.0 + 0.01 * x.sin()).collect();
        let p = MultiposPlot {
            time_s: &t,
            acc_norm: &n,
            intervals: &[[0.0, 1.0], [2.0, 3.5]],
            acc_residual: &[1e-4, -2e-4],
            acc_unit: "g",
            gravity: 1.0,
            gyro_residual_deg: &[0.3],
        };
        let svg = multipos(&p).unwrap().to_svg().unwrap();
        assert!(svg.contains("Accelerometer residual"));
        let bad = MultiposPlot {
            acc_norm: &n[..10],
            ..p
        };
        assert!(multipos(&bad).is_err());
    }
}
