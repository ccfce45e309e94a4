//! The 3-D tumble figure: clouds, projections, norms and the norm-error histogram.

use super::check;
use super::ellipse::short;
use super::figure::{
    palette, Dash, Figure, LegendPos, Panel, Rgb, Series, Series3d, Style, Style3d, View3dPanel,
    XyPanel,
};
use super::shapes::{circle, ellipsoid_silhouette, ellipsoid_wireframe, Ellipsoid};
use crate::sphere::{self, REGIONS};
use crate::Result;

const NAME: &str = "3-D tumble";
/// Bins of the norm-error histogram.
const BINS: usize = 40;

/// Input of [`tumble`].
#[derive(Debug, Clone, Copy)]
pub struct TumblePlot<'a> {
    /// Raw points in the physical unit before correction (`s·raw`).
    pub raw: &'a [[f64; 3]],
    /// The same points corrected by the naive calibration, when there is one.
    pub naive: Option<&'a [[f64; 3]]>,
    /// The same points corrected by the least-squares (ellipsoid) fit.
    pub corrected: &'a [[f64; 3]],
    /// The fitted ellipsoid; its `radius` is the reference norm.
    pub fit: Ellipsoid,
    /// Unit of all points, e.g. `"g"`.
    pub unit: &'a str,
}

/// A marker series of 1-px dots (dense clouds stay readable and small as PNG).
fn dots(label: &str, color: Rgb, points: Vec<[f64; 2]>) -> Series {
    Series {
        label: label.to_string(),
        color,
        style: Style::Markers { size: 1 },
        points,
    }
}

/// The per-bucket minimum and maximum of `values` against the sample index (two polylines
/// broken by NaN): a band that shows the spread of thousands of samples without drawing each.
fn envelope(values: &[f64], buckets: usize) -> Vec<[f64; 2]> {
    let n = values.len();
    let size = n.div_ceil(buckets.max(1)).max(1);
    let mut lo = Vec::new();
    let mut hi = Vec::new();
    for (k, chunk) in values.chunks(size).enumerate() {
        let x = (k * size) as f64 + (chunk.len() as f64 - 1.0) / 2.0;
        let (a, b) = chunk
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        lo.push([x, a]);
        hi.push([x, b]);
    }
    lo.push([f64::NAN, f64::NAN]);
    lo.extend(hi);
    lo
}

/// Raw and corrected clouds in separate rows so neither hides the other: the raw samples in
/// three orthogonal projections (x–y, x–z, y–z) with the fitted ellipsoid's outline; the
/// least-squares corrected samples in the same projections with the reference circle; a
/// 3-D view of the corrected cloud inside the reference sphere; the envelope (per-bucket
/// minimum and maximum) of the norm per sample for the naive (dashed) and least-squares
/// (solid) calibrations; a histogram of their norm errors `|v| − r`; and the coverage map
/// ([`coverage_panel`]).
///
/// Errors: empty or non-finite points, a non-positive radius, a singular or degenerate
/// matrix ([`crate::Error::Input`]).
pub fn tumble(p: &TumblePlot) -> Result<Figure> {
    check::nonempty(NAME, "raw", p.raw.len())?;
    check::nonempty(NAME, "corrected", p.corrected.len())?;
    check::finite(NAME, "raw", p.raw)?;
    check::finite(NAME, "corrected", p.corrected)?;
    if let Some(n) = p.naive {
        check::nonempty(NAME, "naive", n.len())?;
        check::finite(NAME, "naive", n)?;
    }
    check::positive_scalar(NAME, "fit radius", p.fit.radius)?;
    check::finite(NAME, "fit center", &[p.fit.center])?;
    check::finite(NAME, "fit matrix", &p.fit.matrix)?;
    let (u, r) = (p.unit, p.fit.radius);
    let names = ["x", "y", "z"];
    let pairs = [(0, 1), (0, 2), (1, 2)];

    let mut panels = Vec::new();
    for (row, (what, pts)) in [("raw", p.raw), ("least squares", p.corrected)]
        .into_iter()
        .enumerate()
    {
        for (n, &(i, j)) in pairs.iter().enumerate() {
            let mut panel = XyPanel::new(
                &format!("{what}: {}–{}", names[i], names[j]),
                &format!("{} ({u})", names[i]),
                &format!("{} ({u})", names[j]),
            );
            panel.equal_aspect = true;
            let pick = pts.iter().map(|q| [q[i], q[j]]).collect::<Vec<_>>();
            // One legend per row, on its first panel, in the corner a round cloud leaves free.
            let label = |l: &str| if n == 0 { l.to_string() } else { String::new() };
            panel.legend = LegendPos::UpperLeft;
            if row == 0 {
                panel.series = vec![
                    dots(&label("raw"), palette::RAW, pick),
                    Series::line(
                        &label("fitted ellipsoid"),
                        palette::FIT,
                        ellipsoid_silhouette(&p.fit, i, j, 180)?,
                    ),
                ];
            } else {
                panel.series = vec![
                    dots(&label("least squares"), palette::CORRECTED, pick),
                    Series::dashed(
                        &label(&format!("sphere r = {}", short(r))),
                        palette::FIT,
                        circle(r, 180),
                    ),
                ];
            }
            panels.push(Panel::Xy(panel));
        }
    }

    let sphere = Ellipsoid {
        center: [0.0; 3],
        matrix: imucal_core::mat3::IDENTITY,
        radius: r,
    };
    panels.push(Panel::View3d(View3dPanel {
        title: format!("3-D: least squares in the sphere ({u}; z up)"),
        series: vec![
            Series3d {
                label: "least squares".to_string(),
                color: palette::CORRECTED,
                style: Style3d::Markers { size: 1 },
                points: p.corrected.to_vec(),
            },
            Series3d {
                label: format!("sphere r = {}", short(r)),
                color: palette::FIT,
                style: Style3d::Line { width: 1 },
                points: ellipsoid_wireframe(&sphere, 2, 3, 48)?,
            },
        ],
    }));

    let norm = |q: &[f64; 3]| imucal_core::mat3::norm(*q);
    let mut runs: Vec<(&str, Rgb, Dash, &[[f64; 3]])> = Vec::new();
    if let Some(n) = p.naive {
        runs.push(("naive", palette::NAIVE, Dash::Dashed, n));
    }
    runs.push((
        "least squares",
        palette::CORRECTED,
        Dash::Solid,
        p.corrected,
    ));
    let mut norms = XyPanel::new(
        "Norm per sample (min–max per bucket)",
        "sample",
        &format!("norm ({u})"),
    );
    for (label, color, dash, pts) in &runs {
        let v: Vec<f64> = pts.iter().map(norm).collect();
        norms.series.push(Series {
            label: label.to_string(),
            color: *color,
            style: Style::Line {
                width: 2,
                dash: *dash,
            },
            points: envelope(&v, 80),
        });
    }
    // Room above the bands for the legend, so it never covers the data.
    let (nlo, nhi) = norms
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|q| q[1]))
        .filter(|v| v.is_finite())
        .chain([r])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let pad = (nhi - nlo).max(1e-9 * r);
    norms.y_range = Some((nlo - 0.05 * pad, nhi + 0.45 * pad));
    let last = runs.iter().map(|r| r.3.len()).max().unwrap_or(1) as f64 - 1.0;
    norms.series.push(Series {
        label: format!("r = {}", short(r)),
        color: palette::REFERENCE,
        style: Style::Line {
            width: 2,
            dash: Dash::Dotted,
        },
        points: vec![[0.0, r], [last, r]],
    });
    panels.push(Panel::Xy(norms));

    let errors: Vec<(&str, Rgb, Dash, Vec<f64>)> = runs
        .iter()
        .map(|(label, color, dash, pts)| {
            (
                *label,
                *color,
                *dash,
                pts.iter().map(|q| norm(q) - r).collect(),
            )
        })
        .collect();
    let mut hist = XyPanel::new(
        "Norm error |v| − r",
        &format!("norm error ({u})"),
        "samples per bin",
    );
    let all = errors.iter().flat_map(|e| e.3.iter().copied());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    for (label, color, dash, e) in &errors {
        hist.series.push(Series {
            label: label.to_string(),
            color: *color,
            style: Style::Line {
                width: 2,
                dash: *dash,
            },
            points: histogram_outline(e, lo, hi, BINS),
        });
    }
    let top = hist
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|q| q[1]))
        .fold(1.0f64, f64::max);
    hist.y_range = Some((0.0, 1.35 * top));
    panels.push(Panel::Xy(hist));
    panels.push(Panel::Xy(coverage_panel(p.corrected)));

    Ok(Figure {
        title: "3-D tumble: ellipsoid fit".to_string(),
        width: 1500,
        height: 1800,
        columns: 3,
        panels,
    })
}

/// The most sample directions the coverage map draws (evenly picked).
const COVERAGE_DOTS: usize = 4000;

/// The coverage map of the calibrated samples `corrected`: the sphere of directions in
/// Lambert's cylindrical equal-area projection (longitude `atan2(y, x)` across, the
/// direction's z up), cut into the [`REGIONS`] equal-area regions the fit counts
/// ([`sphere::region`]; each a rectangle of the same area here), the sample directions as
/// dots and every region without a sample crossed out in [`palette::GAP`]. The title states
/// the count, `E of 100 equal-area regions empty`, and the crosses' series is labelled with
/// it. Series in order: the region grid, the empty regions' crosses (5 points per region: 2
/// strokes and a break), the dots.
pub fn coverage_panel(corrected: &[[f64; 3]]) -> XyPanel {
    let mut occupied = [false; REGIONS];
    for v in corrected {
        occupied[sphere::region(*v)] = true;
    }
    let empty = occupied.iter().filter(|o| !**o).count();
    let mut panel = XyPanel::new(
        &format!(
            "Coverage: {empty} of {REGIONS} equal-area regions empty ({:.0} % gaps)",
            100.0 * empty as f64 / REGIONS as f64
        ),
        "longitude of the calibrated direction, atan2(y, x) (deg)",
        "z of the direction (unit vector)",
    );
    panel.legend = LegendPos::UpperRight;
    let nan = [f64::NAN, f64::NAN];
    let mut grid = Vec::new();
    let mut crosses = Vec::new();
    for (k, occ) in occupied.iter().enumerate() {
        let ((z0, z1), (a, b)) = sphere::region_bounds(k);
        grid.extend([[a, z1], [b, z1], [b, z0], [a, z0], [a, z1], nan]);
        if !occ {
            crosses.extend([[a, z0], [b, z1], nan, [a, z1], [b, z0]]);
            crosses.push(nan);
        }
    }
    crosses.truncate(crosses.len().saturating_sub(1));
    let step = corrected.len().div_ceil(COVERAGE_DOTS).max(1);
    let dirs: Vec<[f64; 2]> = corrected
        .iter()
        .step_by(step)
        .filter_map(|v| {
            let n = imucal_core::mat3::norm(*v);
            (n > 0.0).then(|| {
                let phi = v[1].atan2(v[0]).to_degrees().rem_euclid(360.0);
                [phi, (v[2] / n).clamp(-1.0, 1.0)]
            })
        })
        .collect();
    panel.series.push(Series {
        label: String::new(),
        color: palette::REFERENCE,
        style: Style::Line {
            width: 1,
            dash: Dash::Solid,
        },
        points: grid,
    });
    if empty > 0 {
        panel.series.push(Series {
            label: format!("empty region ({empty} of {REGIONS})"),
            color: palette::GAP,
            style: Style::Line {
                width: 2,
                dash: Dash::Solid,
            },
            points: crosses,
        });
    }
    panel
        .series
        .push(dots("sample directions", palette::CORRECTED, dirs));
    // Room above the map (z = 1) for the legend, so it covers no region.
    panel.y_range = Some((-1.0, 1.5));
    panel
}

/// Counts of `values` in `bins` equal bins over `[lo, hi]` (values outside are not counted;
/// `hi` falls in the last bin).
pub fn histogram(values: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<usize> {
    let bins = bins.max(1);
    let mut counts = vec![0; bins];
    let width = hi - lo;
    for &v in values {
        if !(v >= lo && v <= hi) {
            continue;
        }
        let k = if width > 0.0 {
            (((v - lo) / width * bins as f64) as usize).min(bins - 1)
        } else {
            0
        };
        counts[k] += 1;
    }
    counts
}

/// The staircase outline of [`histogram`] as a polyline from the baseline at `lo` to the
/// baseline at `hi`.
fn histogram_outline(values: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<[f64; 2]> {
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let counts = histogram(values, lo, hi, bins);
    let w = (hi - lo) / counts.len() as f64;
    let mut out = vec![[lo, 0.0]];
    for (k, &c) in counts.iter().enumerate() {
        let x0 = lo + k as f64 * w;
        out.push([x0, c as f64]);
        out.push([x0 + w, c as f64]);
    }
    out.push([hi, 0.0]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_counts_match_a_hand_count() {
        let v = [0.0, 0.1, 0.26, 0.5, 0.74, 0.75, 1.0, 1.5, -0.1];
        // Bins of 0.25 over [0, 1]: [0, .25) [.25, .5) [.5, .75) [.75, 1].
        assert_eq!(histogram(&v, 0.0, 1.0, 4), vec![2, 1, 2, 2]);
        let outline = histogram_outline(&v, 0.0, 1.0, 4);
        assert_eq!(outline.first(), Some(&[0.0, 0.0]));
        assert_eq!(outline.last(), Some(&[1.0, 0.0]));
        assert_eq!(outline.len(), 2 + 2 * 4);
    }
}
