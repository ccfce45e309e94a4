//! The Allan deviation figure.

use super::check;
use super::figure::{palette, Dash, Figure, LegendPos, Panel, Series, Style, XyPanel};
use crate::allan::noise::Param;
use crate::allan::AllanResult;
use crate::{Error, Result};

const NAME: &str = "Allan deviation";

/// One axis's deviation curve for [`allan`].
#[derive(Debug, Clone, Copy)]
pub struct AllanAxis<'a> {
    /// Legend entry, e.g. `"gyro x"`.
    pub label: &'a str,
    /// Averaging times τ in seconds (> 0).
    pub tau_s: &'a [f64],
    /// Deviation σ(τ) in the plot's unit (> 0), one per τ.
    pub deviation: &'a [f64],
    /// Lower end of the confidence interval of each σ (> 0).
    pub lo: &'a [f64],
    /// Upper end of the confidence interval of each σ.
    pub hi: &'a [f64],
}

/// A fitted noise line `σ(τ) = at_1s · τ^slope` (slope −½ white noise / angle random walk,
/// 0 bias instability, +½ rate random walk). Lines of slope ≤ 0 are dashed, rising lines
/// dotted, so the N and K lines of one axis (one colour) differ; a line is drawn only within
/// the σ range of the data, so it never squashes the curves.
#[derive(Debug, Clone, Copy)]
pub struct NoiseLine<'a> {
    /// Legend entry, e.g. `"white noise N/√τ"`.
    pub label: &'a str,
    /// Log-log slope.
    pub slope: f64,
    /// Value at τ = 1 s (for slope −½ this is N; for +½ it is K/√3).
    pub at_1s: f64,
    /// Index into the axes whose colour the line takes.
    pub axis: usize,
}

/// A labelled read point (N at 1 s, B at the minimum, K at 3 s).
#[derive(Debug, Clone, Copy)]
pub struct ReadPoint<'a> {
    /// Text drawn beside the point, e.g. `"N = 0.0071 deg/√s"`.
    pub label: &'a str,
    /// τ in seconds.
    pub tau_s: f64,
    /// σ at that τ.
    pub deviation: f64,
}

/// Input of [`allan`].
#[derive(Debug, Clone, Copy)]
pub struct AllanPlot<'a> {
    /// Deviation per axis.
    pub axes: &'a [AllanAxis<'a>],
    /// Fitted noise lines (drawn dashed over the τ span of the data).
    pub lines: &'a [NoiseLine<'a>],
    /// Read points, labelled.
    pub points: &'a [ReadPoint<'a>],
    /// Unit of σ, e.g. `"deg/s"`.
    pub unit: &'a str,
}

/// Log-log Allan deviation per axis with confidence bars, the fitted noise lines and the
/// labelled read points.
///
/// Errors: no axes, empty or mismatched arrays, values that are not positive and finite, a
/// line that names an axis that does not exist ([`crate::Error::Input`]).
pub fn allan(p: &AllanPlot) -> Result<Figure> {
    check::nonempty(NAME, "axes", p.axes.len())?;
    let mut panel = XyPanel::new(
        "per axis, with confidence intervals",
        "averaging time τ (s)",
        &format!("σ(τ) ({})", p.unit),
    );
    panel.log_x = true;
    panel.log_y = true;
    panel.legend = LegendPos::LowerLeft;
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut s0, mut s1) = (f64::INFINITY, f64::NEG_INFINITY);
    for (k, a) in p.axes.iter().enumerate() {
        check::nonempty(NAME, a.label, a.tau_s.len())?;
        let n = (a.label, a.tau_s.len());
        check::same_len(NAME, n, ("its deviation", a.deviation.len()))?;
        check::same_len(NAME, n, ("its lower bound", a.lo.len()))?;
        check::same_len(NAME, n, ("its upper bound", a.hi.len()))?;
        check::positive(NAME, &format!("{} τ", a.label), a.tau_s)?;
        check::positive(NAME, &format!("{} σ", a.label), a.deviation)?;
        check::positive(NAME, &format!("{} lower bound", a.label), a.lo)?;
        check::positive(NAME, &format!("{} upper bound", a.label), a.hi)?;
        for &t in a.tau_s {
            t0 = t0.min(t);
            t1 = t1.max(t);
        }
        for (&l, &h) in a.lo.iter().zip(a.hi) {
            s0 = s0.min(l.min(h));
            s1 = s1.max(l.max(h));
        }
        let color = palette::AXES[k % 3];
        let points: Vec<[f64; 2]> = a
            .tau_s
            .iter()
            .zip(a.deviation)
            .map(|(t, s)| [*t, *s])
            .collect();
        panel.series.push(Series {
            label: String::new(),
            color,
            style: Style::ErrorBars {
                lo: a.lo.to_vec(),
                hi: a.hi.to_vec(),
            },
            points: points.clone(),
        });
        panel.series.push(Series::line(a.label, color, points));
    }
    for l in p.lines {
        check::finite1(NAME, &format!("line {} slope", l.label), &[l.slope])?;
        check::positive_scalar(NAME, &format!("line {} value at 1 s", l.label), l.at_1s)?;
        if l.axis >= p.axes.len() {
            return Err(crate::Error::Input(format!(
                "plot \"{NAME}\": line {} refers to axis {} but there are {} axes",
                l.label,
                l.axis,
                p.axes.len()
            )));
        }
        let steps = 64;
        let (lo, hi) = (s0 / 1.5, s1 * 1.5);
        let points = (0..=steps)
            .map(|i| {
                let t = t0 * (t1 / t0).powf(i as f64 / steps as f64);
                let y = l.at_1s * t.powf(l.slope);
                if (lo..=hi).contains(&y) {
                    [t, y]
                } else {
                    [f64::NAN, f64::NAN]
                }
            })
            .collect();
        let mut s = Series::dashed(l.label, palette::AXES[l.axis % 3], points);
        s.style = Style::Line {
            width: 2,
            dash: if l.slope > 0.0 {
                Dash::Dotted
            } else {
                Dash::Dashed
            },
        };
        panel.series.push(s);
    }
    if !p.points.is_empty() {
        let pts: Vec<[f64; 2]> = p.points.iter().map(|r| [r.tau_s, r.deviation]).collect();
        check::positive(
            NAME,
            "read point τ",
            &pts.iter().map(|q| q[0]).collect::<Vec<_>>(),
        )?;
        check::positive(
            NAME,
            "read point σ",
            &pts.iter().map(|q| q[1]).collect::<Vec<_>>(),
        )?;
        panel.series.push(Series {
            label: String::new(),
            color: palette::FIT,
            style: Style::Labels {
                texts: p.points.iter().map(|r| r.label.to_string()).collect(),
            },
            points: pts,
        });
    }
    Ok(Figure {
        title: "Allan deviation".to_string(),
        width: 1100,
        height: 800,
        columns: 1,
        panels: vec![Panel::Xy(panel)],
    })
}

/// The fitted line `(slope, σ at 1 s)` of each read point, in the order [`allan_of`] lists
/// the points (axis by axis, N, B, K).
fn line_specs_for_points(r: &AllanResult) -> Vec<Option<(f64, f64)>> {
    let mut out = Vec::new();
    for a in &r.axes {
        let Some(n) = &a.noise else { continue };
        for p in [&n.arw, &n.bias_instability, &n.rrw].into_iter().flatten() {
            out.push(p.line.as_ref().map(|l| (l.slope, l.coeff)));
        }
    }
    out
}

/// σ on a noise parameter's fitted line (or, for bias instability, 0.664·B) at its read τ.
fn read_sigma(p: &Param) -> f64 {
    match &p.line {
        Some(l) => l.coeff * p.read_at_tau.powf(l.slope),
        None => 0.664 * p.value,
    }
}

/// The Allan figure of an analysis: deviation per axis (named `names`, coloured x red,
/// y green, z blue) with its confidence bars (the deviation itself where no interval is
/// known), the fitted N and K lines, and the N, B, K read points, one label per parameter
/// listing every axis. `unit` is σ's unit.
///
/// Errors: an axis with no positive deviation (a constant column, [`Error::Degenerate`]),
/// and those of [`allan`].
pub fn allan_of(r: &AllanResult, names: &[&str], unit: &str) -> Result<Figure> {
    let usable = |v: f64| v.is_finite() && v > 0.0;
    let mut curves = Vec::new();
    for a in &r.axes {
        let (mut tau, mut dev, mut lo, mut hi) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (i, (&t, &d)) in r.tau.iter().zip(&a.dev).enumerate() {
            if usable(t) && usable(d) {
                tau.push(t);
                dev.push(d);
                lo.push(a.ci_low[i].filter(|v| usable(*v)).unwrap_or(d));
                hi.push(a.ci_high[i].filter(|v| usable(*v)).unwrap_or(d));
            }
        }
        curves.push((tau, dev, lo, hi));
    }
    if let Some(k) = curves.iter().position(|c| c.0.is_empty()) {
        return Err(Error::Degenerate(format!(
            "axis {}: no tau has a positive deviation to plot (a constant column?)",
            names.get(k).copied().unwrap_or("?")
        )));
    }
    let axes: Vec<AllanAxis> = curves
        .iter()
        .zip(names)
        .map(|(c, name)| AllanAxis {
            label: name,
            tau_s: &c.0,
            deviation: &c.1,
            lo: &c.2,
            hi: &c.3,
        })
        .collect();
    let mut line_specs = Vec::new();
    let mut point_specs = Vec::new();
    for (k, (a, name)) in r.axes.iter().zip(names).enumerate() {
        let Some(n) = &a.noise else { continue };
        for (sym, p) in [("N", &n.arw), ("B", &n.bias_instability), ("K", &n.rrw)] {
            let Some(p) = p else { continue };
            if let Some(l) = &p.line {
                line_specs.push((format!("{name} {sym} line"), l.slope, l.coeff, k));
            }
            point_specs.push((sym, format!("{name} {:.2e}", p.value), p.unit.clone(), p));
        }
    }
    // One label per parameter, listing every axis (the axes' points often overlap), at the
    // point with the shortest τ (most room to its right); the others are drawn unlabelled.
    let point_specs: Vec<(String, f64, f64)> = point_specs
        .iter()
        .enumerate()
        .map(|(i, (sym, _, unit, p))| {
            let first = point_specs
                .iter()
                .enumerate()
                .filter(|(_, q)| q.0 == *sym)
                .min_by(|a, b| a.1 .3.read_at_tau.total_cmp(&b.1 .3.read_at_tau))
                .map(|(j, _)| j)
                == Some(i);
            let label = if first {
                let values: Vec<&str> = point_specs
                    .iter()
                    .filter(|q| q.0 == *sym)
                    .map(|q| q.1.as_str())
                    .collect();
                format!("{sym} ({unit}): {}", values.join(", "))
            } else {
                String::new()
            };
            (label, p.read_at_tau, read_sigma(p))
        })
        .collect();
    // A read point far below the data (K read at 3 s on a rate-random-walk line that only
    // shows at long τ) would stretch the σ axis and squash the curves: such a point moves up
    // its line to where the line meets the data's σ range (its label still gives the value).
    let floor = curves
        .iter()
        .flat_map(|c| c.2.iter())
        .fold(f64::INFINITY, |m, v| m.min(*v))
        / 1.5;
    let point_specs: Vec<(String, f64, f64)> = point_specs
        .into_iter()
        .zip(line_specs_for_points(r))
        .map(|((label, tau, sigma), line)| match line {
            Some((slope, coeff)) if sigma < floor && slope > 0.0 && coeff > 0.0 => {
                let t = (floor / coeff).powf(1.0 / slope);
                (label, t, floor)
            }
            _ => (label, tau, sigma),
        })
        .collect();
    let lines: Vec<NoiseLine> = line_specs
        .iter()
        .filter(|l| usable(l.2))
        .map(|(label, slope, at_1s, axis)| NoiseLine {
            label,
            slope: *slope,
            at_1s: *at_1s,
            axis: *axis,
        })
        .collect();
    let points: Vec<ReadPoint> = point_specs
        .iter()
        .filter(|p| usable(p.1) && usable(p.2))
        .map(|(label, tau_s, deviation)| ReadPoint {
            label,
            tau_s: *tau_s,
            deviation: *deviation,
        })
        .collect();
    allan(&AllanPlot {
        axes: &axes,
        lines: &lines,
        points: &points,
        unit,
    })
}
