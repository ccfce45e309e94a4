//! The naive (six-position / min-max) calibration figure: how far each axis is from ideal.

use super::check;
use super::figure::{palette, Figure, LegendPos, Panel, Series, Style, XyPanel};
use crate::Result;

const NAME: &str = "naive calibration";

/// Input of [`naive`].
#[derive(Debug, Clone, Copy)]
pub struct NaivePlot<'a> {
    /// Per-axis scale factors (x, y, z).
    pub scale: [f64; 3],
    /// The scale an ideal sensor would have (the same unit), when known: then the scale panel
    /// shows the error `scale / ideal − 1` in %.
    pub ideal_scale: Option<f64>,
    /// The scale's unit, e.g. `"g/LSB"` or `"1"` for a dimensionless factor.
    pub scale_unit: &'a str,
    /// Per-axis null shift (offset, bias), ideally 0.
    pub null_shift: [f64; 3],
    /// The null shift's unit, e.g. `"LSB"`.
    pub null_unit: &'a str,
    /// Calibrated mean reading (x, y, z) in each position, with the position's name
    /// (e.g. `"+X up"`). Empty for none (a six-position fit reads exactly ±reference on each
    /// position's own axis by construction, so only off-axis readings carry information).
    pub positions: &'a [(&'a str, [f64; 3])],
    /// The reference magnitude each position should read on its vertical axis (1 g, ...).
    pub reference: f64,
    /// Unit of calibrated values, e.g. `"g"`.
    pub unit: &'a str,
}

/// Per-axis deviation from the ideal sensor: the scale error (in % when the ideal scale is
/// known, else the scales on an axis zoomed to their spread), the null shift, and, when
/// positions are given, each position's calibrated reading minus the ideal one (± reference
/// on the position's axis, 0 on the others), for x (red), y (green) and z (blue). A panel
/// whose values are all zero to rounding (constant by construction) is left out.
///
/// Errors: non-finite values, a non-positive reference ([`crate::Error::Input`]).
pub fn naive(p: &NaivePlot) -> Result<Figure> {
    check::finite(NAME, "scale", &[p.scale])?;
    check::finite(NAME, "null shift", &[p.null_shift])?;
    let values: Vec<[f64; 3]> = p.positions.iter().map(|(_, v)| *v).collect();
    check::finite(NAME, "positions", &values)?;
    check::positive_scalar(NAME, "reference", p.reference)?;
    let axes = ["X", "Y", "Z"];
    let bars = |v: [f64; 3]| {
        (0..3)
            .map(|k| Series {
                label: String::new(),
                color: palette::AXES[k],
                style: Style::Bars { width: 0.6 },
                points: vec![[k as f64, v[k]]],
            })
            .collect::<Vec<_>>()
    };
    let categories: Vec<String> = axes.iter().map(|a| a.to_string()).collect();
    let mut panels = Vec::new();

    let scale = match p.ideal_scale.filter(|s| s.is_finite() && *s != 0.0) {
        Some(ideal) => {
            let mut panel = XyPanel::new(
                "Scale error per axis (0 = ideal)",
                "axis",
                "scale / ideal − 1 (%)",
            );
            panel.series = bars(p.scale.map(|s| 100.0 * (s / ideal - 1.0)));
            panel
        }
        None => {
            // No ideal: the scales as markers on an axis spanning their spread, not bars
            // from 0 that hide percent-level differences.
            let mut panel = XyPanel::new(
                "Scale per axis",
                "axis",
                &format!("scale ({})", p.scale_unit),
            );
            panel.series = (0..3)
                .map(|k| Series {
                    label: String::new(),
                    color: palette::AXES[k],
                    style: Style::Markers { size: 7 },
                    points: vec![[k as f64, p.scale[k]]],
                })
                .collect();
            let (lo, hi) = p
                .scale
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let pad = ((hi - lo) * 0.3).max(hi.abs().max(lo.abs()) * 0.005);
            panel.y_range = Some((lo - pad, hi + pad));
            panel
        }
    };
    let mut scale = scale;
    scale.x_categories = categories.clone();
    panels.push(Panel::Xy(scale));

    let mut shift = XyPanel::new(
        "Null shift per axis (0 = ideal)",
        "axis",
        &format!("null shift ({})", p.null_unit),
    );
    shift.x_categories = categories;
    shift.series = bars(p.null_shift);
    panels.push(Panel::Xy(shift));

    // Each position's reading minus the ideal: ±reference on its own axis, 0 elsewhere.
    let ideal_axis = |label: &str| -> Option<(usize, f64)> {
        let l = label.to_ascii_lowercase();
        let k = l
            .find(['x', 'y', 'z'])
            .map(|i| usize::from(l.as_bytes()[i] - b'x'))?;
        let sign = if l.contains('-') || l.contains('−') {
            -1.0
        } else {
            1.0
        };
        Some((k, sign))
    };
    let deviations: Vec<[f64; 3]> = p
        .positions
        .iter()
        .map(|(label, v)| {
            let mut d = *v;
            if let Some((k, sign)) = ideal_axis(label) {
                d[k] -= sign * p.reference;
            }
            d
        })
        .collect();
    let informative = deviations
        .iter()
        .flatten()
        .any(|d| d.abs() > 1e-9 * p.reference);
    if informative {
        let mut per_position = XyPanel::new(
            "Calibrated reading − ideal, per position",
            "position",
            &format!("deviation ({})", p.unit),
        );
        per_position.x_categories = p.positions.iter().map(|(l, _)| l.to_string()).collect();
        per_position.legend = LegendPos::UpperRight;
        for k in 0..3 {
            per_position.series.push(Series {
                label: axes[k].to_string(),
                color: palette::AXES[k],
                style: Style::Bars { width: 0.26 },
                points: deviations
                    .iter()
                    .enumerate()
                    .map(|(i, v)| [i as f64 + (k as f64 - 1.0) * 0.27, v[k]])
                    .collect(),
            });
        }
        panels.push(Panel::Xy(per_position));
    }
    let columns = panels.len();
    Ok(Figure {
        title: "Naive calibration".to_string(),
        width: if columns >= 3 { 1500 } else { 1000 },
        height: 560,
        columns,
        panels,
    })
}
