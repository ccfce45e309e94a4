//! Rendering a [`Figure`] with `plotters` to SVG text or to an RGB pixel buffer (then PNG).
//!
//! Text in PNGs is rasterised from DejaVu Sans, embedded in the binary (the `dejavu` crate),
//! so rendering needs no fontconfig and no system fonts. SVG text is written as `<text>`
//! elements in the generic `sans-serif` family, which every SVG viewer and browser has.

use std::cell::{Cell, RefCell};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::decimate;
use super::figure::{
    Dash, Figure, LegendPos, Panel, Rgb, Series, Style, Style3d, View3dPanel, XyPanel,
};
use super::png;

/// The font family name under which the embedded font is registered.
const FONT: &str = "sans-serif";
/// Pixels taken by the y tick labels and axis title.
const Y_LABEL_AREA: u32 = 72;
/// Pixels taken by the x tick labels and axis title.
const X_LABEL_AREA: u32 = 44;
/// Panel margin in pixels.
const MARGIN: u32 = 8;
/// Panel caption height in pixels (font size 17 plus padding).
const CAPTION: u32 = 30;
/// Above this many points a marker series is thinned to one point per 2 × 2 pixel cell.
const THIN_MARKERS_ABOVE: usize = 3000;
/// Above this many points a 3-D marker series is sub-sampled with a regular stride.
const THIN_3D_ABOVE: usize = 4000;

type Failure = String;

fn fail<E: std::fmt::Display>(e: E) -> Failure {
    e.to_string()
}

/// The legend of the labelled series of `chart` (2-D or 3-D), at `position`, in the figures'
/// one style: a light box over the plot.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), Failure> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(fail)
}

fn ensure_font() -> Result<(), Failure> {
    static LOADED: OnceLock<bool> = OnceLock::new();
    let ok = *LOADED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the embedded DejaVu Sans font could not be parsed".to_string())
    }
}

/// Renders `fig` as an SVG document.
pub(crate) fn to_svg(fig: &Figure) -> Result<String, Failure> {
    ensure_font()?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (fig.width, fig.height)).into_drawing_area();
        draw_figure(fig, &root)?;
        root.present().map_err(fail)?;
    }
    Ok(out)
}

thread_local! {
    /// The thread's pixel buffer, kept from one rendering to the next while the thread is
    /// inside [`keeping_canvas`]: memory touched for the first time costs a page fault per
    /// 4 KB (about 7 ms for the tumble's 8.1 MB on a VM), refilling it with white does not.
    /// Outside, it is freed after each rendering, so a long-lived thread holds no pixels.
    static CANVAS: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
    /// Whether the thread is inside [`keeping_canvas`].
    static KEEP: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f` with the thread's PNG pixel buffer kept from one rendering to the next (for a
/// batch of figures, as the lab renders them), then frees it when the outermost call ends
/// (also when `f` panics).
pub(crate) fn keeping_canvas<R>(f: impl FnOnce() -> R) -> R {
    /// Restores the outer state; the outermost frees the buffer.
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            KEEP.set(self.0);
            if !self.0 {
                CANVAS.take();
            }
        }
    }
    let _restore = Restore(KEEP.replace(true));
    f()
}

/// Renders `fig` to a PNG file's bytes.
pub(crate) fn to_png(fig: &Figure) -> Result<Vec<u8>, Failure> {
    ensure_font()?;
    let png = CANVAS.with_borrow_mut(|rgb| {
        rgb.clear();
        rgb.resize(fig.width as usize * fig.height as usize * 3, 255);
        {
            let root = BitMapBackend::with_buffer(rgb, (fig.width, fig.height)).into_drawing_area();
            draw_figure(fig, &root)?;
            root.present().map_err(fail)?;
        }
        png::encode_rgb(fig.width, fig.height, rgb)
    });
    if !KEEP.get() {
        CANVAS.take();
    }
    png
}

fn color(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn draw_figure<DB: DrawingBackend>(
    fig: &Figure,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), Failure> {
    root.fill(&WHITE).map_err(fail)?;
    let body = root
        .titled(&fig.title, (FONT, 24).into_font().color(&BLACK))
        .map_err(fail)?;
    let cells = body.split_evenly((fig.rows(), fig.columns.max(1)));
    for (panel, area) in fig.panels.iter().zip(cells.iter()) {
        match panel {
            Panel::Xy(p) => draw_xy(p, area)?,
            Panel::View3d(p) => draw_3d(p, area)?,
        }
    }
    Ok(())
}

/// The finite range of `values`, padded by 5 % (or ±1 when all are equal or none finite).
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * lo.abs().max(hi.abs()).max(1e-300) {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - d, hi + d);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// A linear-axis tick label for an axis spanning `span`: enough decimals to tell ticks apart
/// (ticks are about `span / 10` apart), trailing zeros dropped, and no `-0`: `200`, `0.15`.
fn linear_label(v: f64, span: f64) -> String {
    let step = (span / 10.0).abs();
    if v.abs() < 1e-9 * step.max(f64::MIN_POSITIVE) {
        return "0".to_string();
    }
    if v.abs() >= 1e6 || (v.abs() < 1e-3 && step < 1e-3) {
        return format!("{v:.2e}");
    }
    let decimals = if step > 0.0 {
        (1 - step.log10().floor() as i32).clamp(0, 6) as usize
    } else {
        3
    };
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".to_string()
    } else {
        s
    }
}

/// `10^k` as a short tick label: `0.01`, `1`, `1000`, `1e5`.
fn pow10_label(k: i32) -> String {
    if (-3..=4).contains(&k) {
        let v = 10f64.powi(k);
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("1e{k}")
    }
}

fn near_integer(v: f64) -> Option<i64> {
    let r = v.round();
    ((v - r).abs() < 1e-6).then_some(r as i64)
}

/// The plot area's width in pixels of an x–y panel `panel_width` pixels wide: the columns
/// its lines are decimated to ([`decimate::min_max_per_column`]).
fn plot_width(panel_width: u32) -> usize {
    panel_width
        .saturating_sub(Y_LABEL_AREA + 2 * MARGIN)
        .max(10) as usize
}

/// The plot area's width in pixels of the x–y panel in grid column `column` of a figure
/// `width` pixels wide with `columns` columns: what drawing it decimates its lines to, so a
/// figure may carry lines decimated ahead (see [`super::gyro_drift`]).
pub(crate) fn xy_plot_width(width: u32, columns: usize, column: usize) -> usize {
    // As plotters' `split_evenly` cuts the figure into columns.
    let n = columns.max(1) as u32;
    let c = column as u32;
    plot_width(width / n + u32::from(c < width % n))
}

/// A series with its points mapped to the panel's (possibly logarithmic) axes.
struct Mapped<'s> {
    series: &'s Series,
    points: Vec<[f64; 2]>,
    /// Error-bar ends (same mapping as y), when the series has them.
    bars: Vec<(f64, f64)>,
}

fn draw_xy<DB: DrawingBackend>(p: &XyPanel, area: &DrawingArea<DB, Shift>) -> Result<(), Failure> {
    let tx = |x: f64| if p.log_x { x.log10() } else { x };
    let ty = |y: f64| if p.log_y { y.log10() } else { y };
    let mapped: Vec<Mapped> = p
        .series
        .iter()
        .map(|s| Mapped {
            series: s,
            // Branch outside the loop: the optimiser evaluates `log10` speculatively inside it.
            points: if p.log_x || p.log_y {
                s.points.iter().map(|q| [tx(q[0]), ty(q[1])]).collect()
            } else {
                s.points.clone()
            },
            bars: match &s.style {
                Style::ErrorBars { lo, hi } => {
                    lo.iter().zip(hi).map(|(&a, &b)| (ty(a), ty(b))).collect()
                }
                _ => Vec::new(),
            },
        })
        .collect();

    let mut xr = padded_range(mapped.iter().flat_map(|m| m.points.iter().map(|q| q[0])));
    let mut yr = padded_range(mapped.iter().flat_map(|m| {
        let bar_base = matches!(m.series.style, Style::Bars { .. }).then_some(0.0);
        m.points
            .iter()
            .map(|q| q[1])
            .chain(m.bars.iter().flat_map(|b| [b.0, b.1]))
            .chain(bar_base)
    }));
    if !p.x_categories.is_empty() {
        xr = (-0.6, p.x_categories.len() as f64 - 0.4);
    }
    if let Some((lo, hi)) = p.y_range {
        yr = (ty(lo), ty(hi));
    }
    let (w, h) = area.dim_in_pixel();
    let plot_w = plot_width(w);
    let plot_h = h
        .saturating_sub(X_LABEL_AREA + CAPTION + 2 * MARGIN)
        .max(10) as usize;
    if p.equal_aspect {
        let per_px = ((xr.1 - xr.0) / plot_w as f64).max((yr.1 - yr.0) / plot_h as f64);
        let (cx, cy) = ((xr.0 + xr.1) / 2.0, (yr.0 + yr.1) / 2.0);
        let (hx, hy) = (per_px * plot_w as f64 / 2.0, per_px * plot_h as f64 / 2.0);
        xr = (cx - hx, cx + hx);
        yr = (cy - hy, cy + hy);
    }

    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 17))
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(fail)?;

    let categories = &p.x_categories;
    let category_label = |v: &f64| {
        near_integer(*v)
            .and_then(|k| usize::try_from(k).ok())
            .and_then(|k| categories.get(k).cloned())
            .unwrap_or_default()
    };
    let log_label = |v: &f64| {
        near_integer(*v)
            .map(|k| pow10_label(k as i32))
            .unwrap_or_default()
    };
    let x_linear = |v: &f64| linear_label(*v, xr.1 - xr.0);
    let y_linear = |v: &f64| linear_label(*v, yr.1 - yr.0);
    let decades = |r: (f64, f64)| ((r.1 - r.0).ceil() as usize + 1).clamp(2, 12);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(210, 210, 210));
    if !categories.is_empty() {
        mesh.x_labels(categories.len())
            .x_label_formatter(&category_label)
            .disable_x_mesh();
    } else if p.log_x {
        mesh.x_labels(decades(xr)).x_label_formatter(&log_label);
    } else {
        mesh.x_label_formatter(&x_linear);
    }
    if p.log_y {
        mesh.y_labels(decades(yr)).y_label_formatter(&log_label);
    } else {
        mesh.y_label_formatter(&y_linear);
    }
    mesh.draw().map_err(fail)?;

    let mut labelled = false;
    for m in &mapped {
        let s = m.series;
        let c = color(s.color);
        let legend_label = (!s.label.is_empty()).then_some(s.label.as_str());
        labelled |= legend_label.is_some();
        match &s.style {
            Style::Line { width, dash } => {
                let points = decimate::min_max_per_column(&m.points, plot_w);
                // Thick polylines are drawn as polygons with mitred joins, which spike at the
                // sharp turns of dense noisy data: dense lines are drawn 1 px wide.
                let width = if points.len() > plot_w / 2 { 1 } else { *width };
                let style = c.stroke_width(width);
                let mut legend = legend_label;
                for seg in points.split(|q| !(q[0].is_finite() && q[1].is_finite())) {
                    if seg.is_empty() {
                        continue;
                    }
                    let coords = seg.iter().map(|q| (q[0], q[1]));
                    let anno = match dash {
                        Dash::Dashed => {
                            chart.draw_series(DashedLineSeries::new(coords, 8, 5, style))
                        }
                        Dash::Dotted => {
                            chart.draw_series(DashedLineSeries::new(coords, 2, 4, style))
                        }
                        Dash::Solid => chart.draw_series(LineSeries::new(coords, style)),
                    }
                    .map_err(fail)?;
                    if let Some(label) = legend.take() {
                        let dash = *dash;
                        anno.label(label).legend(move |(x, y)| {
                            // The swatch shows the line's pattern (solid is one 20 px dash).
                            let (on, off) = match dash {
                                Dash::Solid => (20, 1),
                                Dash::Dashed => (8, 4),
                                Dash::Dotted => (2, 4),
                            };
                            DashedPathElement::new(vec![(x, y), (x + 20, y)], on, off, style)
                        });
                    }
                }
            }
            Style::Markers { size } => {
                let points = if m.points.len() > THIN_MARKERS_ABOVE {
                    decimate::one_per_cell(&m.points, plot_w / 2, plot_h / 2, xr, yr)
                } else {
                    m.points.clone()
                };
                let style = c.mix(0.75).filled();
                let size = *size;
                let anno = chart
                    .draw_series(
                        points
                            .iter()
                            .filter(|q| q[0].is_finite() && q[1].is_finite())
                            .map(|q| Circle::new((q[0], q[1]), size, style)),
                    )
                    .map_err(fail)?;
                if let Some(label) = legend_label {
                    anno.label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, style));
                }
            }
            Style::Bars { width } => {
                let style = c.mix(0.85).filled();
                let half = width / 2.0;
                let anno =
                    chart
                        .draw_series(m.points.iter().map(|q| {
                            Rectangle::new([(q[0] - half, 0.0), (q[0] + half, q[1])], style)
                        }))
                        .map_err(fail)?;
                if let Some(label) = legend_label {
                    anno.label(label).legend(move |(x, y)| {
                        Rectangle::new([(x + 2, y - 5), (x + 16, y + 5)], style)
                    });
                }
            }
            Style::ErrorBars { .. } => {
                let style = c.stroke_width(1);
                chart
                    .draw_series(
                        m.points
                            .iter()
                            .zip(&m.bars)
                            .map(|(q, b)| ErrorBar::new_vertical(q[0], b.0, q[1], b.1, style, 6)),
                    )
                    .map_err(fail)?;
                let anno = chart
                    .draw_series(
                        m.points
                            .iter()
                            .map(|q| Circle::new((q[0], q[1]), 3, c.filled())),
                    )
                    .map_err(fail)?;
                if let Some(label) = legend_label {
                    anno.label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
                }
            }
            Style::Labels { texts } => {
                let anno = chart
                    .draw_series(m.points.iter().zip(texts).map(|(q, t)| {
                        // Text to the right of the point, or to its left in the right half of
                        // the plot so it never runs off the edge (about 7.5 px per character).
                        let right_half = (q[0] - xr.0) > 0.5 * (xr.1 - xr.0);
                        let dx = if right_half {
                            -8 - (7.5 * t.chars().count() as f64) as i32
                        } else {
                            8
                        };
                        EmptyElement::at((q[0], q[1]))
                            + Circle::new((0, 0), 5, c.filled())
                            + Text::new(t.clone(), (dx, -18), (FONT, 14).into_font().color(&c))
                    }))
                    .map_err(fail)?;
                if let Some(label) = legend_label {
                    anno.label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
                }
            }
        }
    }
    if labelled {
        let position = match p.legend {
            LegendPos::UpperRight => SeriesLabelPosition::UpperRight,
            LegendPos::UpperLeft => SeriesLabelPosition::UpperLeft,
            LegendPos::LowerRight => SeriesLabelPosition::LowerRight,
            LegendPos::LowerLeft => SeriesLabelPosition::LowerLeft,
        };
        draw_legend(&mut chart, position)?;
    }
    Ok(())
}

fn draw_3d<DB: DrawingBackend>(
    p: &View3dPanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), Failure> {
    // One cube for all axes so spheres look round; z is drawn vertical.
    let ranges: Vec<(f64, f64)> = (0..3)
        .map(|k| {
            padded_range(
                p.series
                    .iter()
                    .flat_map(|s| s.points.iter().map(move |q| q[k])),
            )
        })
        .collect();
    let half = ranges
        .iter()
        .map(|r| (r.1 - r.0) / 2.0)
        .fold(0.0f64, f64::max);
    let centre: Vec<f64> = ranges.iter().map(|r| (r.0 + r.1) / 2.0).collect();
    let axis = |k: usize| centre[k] - half..centre[k] + half;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 17))
        .margin(MARGIN)
        .build_cartesian_3d(axis(0), axis(2), axis(1))
        .map_err(fail)?;
    chart.with_projection(|mut pb| {
        pb.yaw = 0.6;
        pb.pitch = 0.35;
        pb.scale = 0.8;
        pb.into_matrix()
    });
    // Few ticks with short labels, and none near the front corner where the x axis ends and
    // the depth axis (data y) begins: their end labels would overlap there.
    let span = 2.0 * half;
    let short = |v: &f64| linear_label(*v, span);
    let depth_end = centre[1] + 0.5 * half;
    let depth = move |v: &f64| {
        if *v > depth_end {
            String::new()
        } else {
            linear_label(*v, span)
        }
    };
    chart
        .configure_axes()
        .x_labels(4)
        .y_labels(4)
        .z_labels(4)
        .x_formatter(&short)
        .y_formatter(&short)
        .z_formatter(&depth)
        .label_style((FONT, 11))
        .light_grid_style(RGBColor(238, 238, 238))
        .bold_grid_style(RGBColor(215, 215, 215))
        .max_light_lines(2)
        .draw()
        .map_err(fail)?;
    let mut labelled = false;
    for s in &p.series {
        let c = color(s.color);
        let legend_label = (!s.label.is_empty()).then_some(s.label.as_str());
        labelled |= legend_label.is_some();
        let to3 = |q: &[f64; 3]| (q[0], q[2], q[1]);
        match s.style {
            Style3d::Line { width } => {
                let style = c.stroke_width(width);
                let mut legend = legend_label;
                for seg in s.points.split(|q| !q.iter().all(|v| v.is_finite())) {
                    if seg.is_empty() {
                        continue;
                    }
                    let anno = chart
                        .draw_series(LineSeries::new(seg.iter().map(to3), style))
                        .map_err(fail)?;
                    if let Some(label) = legend.take() {
                        anno.label(label).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], style)
                        });
                    }
                }
            }
            Style3d::Markers { size } => {
                let stride = s.points.len().div_ceil(THIN_3D_ABOVE).max(1);
                let style = c.mix(0.75).filled();
                let anno = chart
                    .draw_series(
                        s.points
                            .iter()
                            .step_by(stride)
                            .filter(|q| q.iter().all(|v| v.is_finite()))
                            .map(|q| Circle::new(to3(q), size, style)),
                    )
                    .map_err(fail)?;
                if let Some(label) = legend_label {
                    anno.label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, style));
                }
            }
        }
    }
    if labelled {
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The capacity of this thread's pixel buffer, in bytes.
    fn canvas_bytes() -> usize {
        CANVAS.with_borrow(Vec::capacity)
    }

    /// A large figure's pixels are freed after rendering it; inside [`keeping_canvas`] they
    /// are kept for the next figure (the same bytes come out) and freed when it ends.
    #[test]
    fn the_pixel_buffer_is_freed_unless_a_batch_keeps_it() {
        let fig = Figure {
            title: "large".into(),
            width: 1600,
            height: 1200,
            columns: 1,
            panels: vec![Panel::Xy(XyPanel::new("a panel", "x", "y"))],
        };
        let pixels = 1600 * 1200 * 3;
        let alone = to_png(&fig).expect("renders");
        assert_eq!(canvas_bytes(), 0, "a rendering alone keeps its pixels");
        keeping_canvas(|| {
            assert!(to_png(&fig).expect("renders") == alone);
            assert!(canvas_bytes() >= pixels, "the batch lost its buffer");
            keeping_canvas(|| to_png(&fig).expect("renders"));
            assert!(
                canvas_bytes() >= pixels,
                "an inner batch freed the outer one's buffer"
            );
        });
        assert_eq!(canvas_bytes(), 0, "the batch's end kept the pixels");
    }

    #[test]
    fn linear_labels_are_short_and_never_negative_zero() {
        assert_eq!(linear_label(200.0, 400.0), "200");
        assert_eq!(linear_label(0.15, 0.5), "0.15");
        assert_eq!(linear_label(-0.0, 0.5), "0");
        assert_eq!(linear_label(-1e-17, 0.5), "0");
        assert_eq!(linear_label(-0.05, 0.5), "-0.05");
        assert_eq!(linear_label(2.5, 10.0), "2.5");
        assert_eq!(linear_label(6000.0, 6300.0), "6000");
    }

    #[test]
    fn pow10_labels_are_short() {
        assert_eq!(pow10_label(-2), "0.01");
        assert_eq!(pow10_label(0), "1");
        assert_eq!(pow10_label(3), "1000");
        assert_eq!(pow10_label(6), "1e6");
        assert_eq!(pow10_label(-5), "1e-5");
    }

    /// The pixels of `text` drawn alone in the embedded font, size 24.
    fn drawn(text: &str) -> Vec<u8> {
        ensure_font().unwrap();
        let (w, h) = (64u32, 40u32);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            root.draw(&Text::new(
                text,
                (8, 6),
                (FONT, 24).into_font().color(&BLACK),
            ))
            .unwrap();
            root.present().unwrap();
        }
        rgb
    }

    /// Figure labels say µT and ± (MICRO SIGN U+00B5, PLUS-MINUS U+00B1): the embedded font
    /// has both glyphs, so they draw as themselves, not as the missing-glyph box a character
    /// outside the font gets (U+E000, private use) and not as blank.
    #[test]
    fn the_font_draws_the_micro_and_plus_minus_signs() {
        let blank = drawn("");
        let missing = drawn("\u{e000}");
        assert_ne!(missing, blank, "a missing glyph draws a box");
        for c in ["\u{b5}", "\u{b1}", "\u{b0}", "\u{b2}"] {
            let d = drawn(c);
            assert_ne!(d, blank, "{c} draws nothing");
            assert_ne!(d, missing, "{c} draws as a missing glyph");
        }
        // µ is not u: the two glyphs differ (µ has a descender).
        assert_ne!(drawn("\u{b5}T"), drawn("uT"));
    }

    #[test]
    fn padded_range_handles_constant_and_empty() {
        assert_eq!(padded_range([2.0, 2.0].into_iter()), (1.8, 2.2));
        assert_eq!(padded_range([f64::NAN].into_iter()), (-1.0, 1.0));
        let (a, b) = padded_range([0.0, 10.0].into_iter());
        assert!((a + 0.5).abs() < 1e-12 && (b - 10.5).abs() < 1e-12);
    }
}
