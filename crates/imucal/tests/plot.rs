//! Renders every figure to PNG and SVG in a temporary directory and checks the files: a PNG
//! that an independent decoder (the `png` crate) reads, of the expected size, with the series'
//! colours actually drawn; an SVG that is well-formed, carries its title and has one element
//! per data point or series.

use std::path::{Path, PathBuf};

use crate::support::demo_data;
use imucal::plot::{self, palette, Figure, Rgb};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imucal-plot-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

struct Image {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

fn decode_png(path: &Path) -> Image {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .expect("PNG header decodes");
    let mut buf = vec![0; reader.output_buffer_size().expect("a PNG of our own size")];
    let info = reader.next_frame(&mut buf).expect("PNG data decodes");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    Image {
        width: info.width,
        height: info.height,
        rgb: buf,
    }
}

impl Image {
    fn pixels(&self) -> impl Iterator<Item = [u8; 3]> + '_ {
        self.rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]])
    }
    fn distinct_colours(&self) -> usize {
        let mut v: Vec<[u8; 3]> = self.pixels().collect();
        v.sort_unstable();
        v.dedup();
        v.len()
    }
    fn non_white_fraction(&self) -> f64 {
        let n = self.pixels().filter(|p| *p != [255, 255, 255]).count();
        n as f64 / (self.width * self.height) as f64
    }
    /// Pixels within `tol` (per channel) of `c` drawn at opacity `alpha` over white.
    fn count_near(&self, c: Rgb, alpha: f64, tol: i32) -> usize {
        let blend = |v: u8| (alpha * v as f64 + (1.0 - alpha) * 255.0).round() as i32;
        let t = [blend(c.0), blend(c.1), blend(c.2)];
        self.pixels()
            .filter(|p| (0..3).all(|k| (p[k] as i32 - t[k]).abs() <= tol))
            .count()
    }
}

/// Tag balance of an XML document (no DTD, no CDATA: what our SVG writer emits).
fn assert_well_formed(xml: &str) {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = xml;
    while let Some(start) = rest.find('<') {
        let end = rest[start..].find('>').expect("unclosed tag") + start;
        let tag = &rest[start + 1..end];
        if tag.starts_with('?') || tag.starts_with('!') {
        } else if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(
                stack.pop().as_deref(),
                Some(name.trim()),
                "mismatched </{name}>"
            );
        } else if !tag.ends_with('/') {
            let name = tag.split_whitespace().next().unwrap_or("");
            stack.push(name.to_string());
        }
        rest = &rest[end + 1..];
    }
    assert!(stack.is_empty(), "unclosed elements {stack:?}");
}

fn hex(c: Rgb) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

fn count_elements(svg: &str, element: &str, attr: &str, color: Rgb) -> usize {
    let needle = format!("{attr}=\"{}\"", hex(color));
    svg.split(&format!("<{element} "))
        .skip(1)
        .filter(|e| e.split('>').next().unwrap_or("").contains(&needle))
        .count()
}

/// Saves `fig` as PNG and SVG and runs the checks common to all figures; returns both.
fn render_both(fig: &Figure, name: &str) -> (Image, String) {
    let dir = temp_dir(name);
    let png_path = dir.join(format!("{name}.png"));
    let svg_path = dir.join(format!("{name}.SVG"));
    fig.save(&png_path).unwrap();
    fig.save(&svg_path).unwrap();
    let img = decode_png(&png_path);
    assert_eq!((img.width, img.height), (fig.width, fig.height));
    assert!(
        img.distinct_colours() > 64,
        "{} colours",
        img.distinct_colours()
    );
    let ink = img.non_white_fraction();
    assert!(ink > 0.03 && ink < 0.9, "non-white fraction {ink}");
    // The title is rendered: dark text pixels in the top 30 rows.
    let title_ink = img.rgb[..(30 * img.width * 3) as usize]
        .chunks_exact(3)
        .filter(|p| p.iter().all(|&v| v < 100))
        .count();
    assert!(title_ink > 100, "title pixels {title_ink}");

    let svg = std::fs::read_to_string(&svg_path).unwrap();
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains(&format!(
        "width=\"{}\" height=\"{}\"",
        fig.width, fig.height
    )));
    assert_well_formed(&svg);
    assert!(
        svg.contains(&format!(">\n{}\n</text>", fig.title)),
        "title text"
    );
    assert_eq!(fig.to_svg().unwrap(), svg, "to_svg and save agree");
    std::fs::remove_dir_all(&dir).unwrap();
    (img, svg)
}

#[test]
fn ellipse_figure_draws_every_point_the_fit_and_the_circle() {
    let (raw, cor, fit) = demo_data::ellipse();
    let fig = plot::ellipse_2d(&plot::EllipsePlot {
        raw: &raw,
        corrected: &cor,
        fit,
        unit: "µT",
    })
    .unwrap();
    let (img, svg) = render_both(&fig, "ellipse");
    // One circle per point plus one in the legend.
    assert_eq!(
        count_elements(&svg, "circle", "fill", palette::RAW),
        raw.len() + 1
    );
    assert_eq!(
        count_elements(&svg, "circle", "fill", palette::CORRECTED),
        cor.len() + 1
    );
    // The fitted ellipse and its legend entry.
    assert_eq!(count_elements(&svg, "polyline", "stroke", palette::FIT), 2);
    // Norm lines before/after (1 each, plus legend).
    assert_eq!(count_elements(&svg, "polyline", "stroke", palette::RAW), 2);
    for label in [
        "raw",
        "corrected",
        "fitted ellipse",
        "circle r = 40.00",
        "x (µT)",
        "norm (µT)",
    ] {
        assert!(svg.contains(&format!(">\n{label}\n</text>")), "{label}");
    }
    assert!(img.count_near(palette::RAW, 0.75, 30) > 500);
    assert!(img.count_near(palette::CORRECTED, 0.75, 30) > 500);
    assert!(img.count_near(palette::FIT, 1.0, 30) > 300);
}

/// The naive figure of a calibration of scale (1.02, 0.98, 1.01) and null shift (0.03,
/// -0.02, 0.05) g with the readings `positions`.
fn naive_figure(positions: &[(&str, [f64; 3])]) -> plot::Figure {
    plot::naive(&plot::NaivePlot {
        scale: [1.02, 0.98, 1.01],
        ideal_scale: Some(1.0),
        scale_unit: "1",
        null_shift: [0.03, -0.02, 0.05],
        null_unit: "g",
        positions,
        reference: 1.0,
        unit: "g",
    })
    .unwrap()
}

#[test]
fn naive_figure_shows_deviations_from_ideal_per_axis_and_position() {
    let positions = [
        ("+X up", [0.998, 0.004, -0.003]),
        ("-X up", [-1.002, -0.002, 0.006]),
        ("+Z up", [0.005, -0.003, 1.003]),
        ("-Z up", [-0.004, 0.002, -0.997]),
    ];
    let fig = naive_figure(&positions);
    let (img, svg) = render_both(&fig, "naive");
    // Per axis colour: 1 scale-error bar + 1 shift bar + 4 position bars + 1 legend swatch.
    for c in palette::AXES {
        assert_eq!(
            count_elements(&svg, "rect", "fill", c),
            1 + 1 + positions.len() + 1
        );
        assert!(img.count_near(c, 0.85, 20) > 1000);
    }
    for label in [
        "+X up",
        "-Z up",
        "null shift (g)",
        "scale / ideal − 1 (%)",
        "deviation (g)",
    ] {
        assert!(svg.contains(&format!(">\n{label}\n</text>")), "{label}");
    }
    // Readings that are exactly ideal (a six-position fit's own axes) carry nothing: the
    // per-position panel is dropped.
    let exact = [("+X up", [1.0, 0.0, 0.0]), ("-X up", [-1.0, 0.0, 0.0])];
    let fig = naive_figure(&exact);
    assert_eq!(fig.panels.len(), 2);
}

#[test]
fn tumble_figure_has_projections_3d_view_norms_and_histogram() {
    let tb = demo_data::tumble();
    let raw = &tb.raw;
    let fig = plot::tumble(&plot::TumblePlot {
        raw,
        naive: Some(&tb.naive),
        corrected: &tb.ls,
        fit: tb.fit,
        unit: "g",
    })
    .unwrap();
    // Raw and corrected in separate rows of projections, then the 3-D view, the norm
    // envelope, the histogram and the coverage map.
    assert_eq!(fig.panels.len(), 10);
    let (img, svg) = render_both(&fig, "tumble");
    // The raw row draws every raw point in each of its three projections (plus one legend
    // marker); the corrected row and the 3-D view draw the corrected points, never raw ones.
    assert_eq!(
        count_elements(&svg, "circle", "fill", palette::RAW),
        3 * raw.len() + 1
    );
    assert!(count_elements(&svg, "circle", "fill", palette::CORRECTED) >= 4 * tb.ls.len());
    for label in [
        "raw: x–y",
        "raw: y–z",
        "least squares: x–z",
        "naive",
        "least squares",
        "Norm per sample (min–max per bucket)",
    ] {
        assert!(svg.contains(&format!(">\n{label}\n</text>")), "{label}");
    }
    assert!(svg.contains("3-D: least squares in the sphere"));
    assert!(
        img.count_near(palette::NAIVE, 1.0, 30) > 300,
        "naive envelope and histogram drawn"
    );
    // The norm panel is an envelope, not every sample: its lines hold far fewer points.
    let points = svg.matches(',').count();
    assert!(points < 9 * raw.len(), "{points} coordinates in the SVG");
}

/// Calibrated directions of a tumble: `n` uniform unit vectors, only those with z >= `zmin`.
fn directions(n: usize, zmin: f64) -> Vec<[f64; 3]> {
    let mut g = crate::support::Lcg(77);
    let mut next = move || g.uniform();
    (0..n)
        .map(|_| {
            let z = zmin + (1.0 - zmin) * next();
            let phi = std::f64::consts::TAU * next();
            let r = (1.0 - z * z).sqrt();
            [r * phi.cos(), r * phi.sin(), z]
        })
        .collect()
}

/// The tumble figure's coverage map: a hemisphere (z >= 0) leaves the 50 regions below the
/// equator empty, which the title counts, the crosses' series draws (5 points a region less
/// the last break) and the PNG shows in the gap colour; a full sphere of 5000 samples leaves
/// none, and no gap colour is drawn.
#[test]
fn tumble_figure_draws_the_empty_coverage_regions() {
    let panel_of = |fig: &plot::Figure| match fig.panels.last() {
        Some(plot::Panel::Xy(p)) => p.clone(),
        other => panic!("the coverage map is the last panel: {other:?}"),
    };
    let fig_of = |corrected: &[[f64; 3]]| {
        plot::tumble(&plot::TumblePlot {
            raw: corrected,
            naive: None,
            corrected,
            fit: plot::Ellipsoid {
                center: [0.0; 3],
                matrix: imucal_core::mat3::IDENTITY,
                radius: 1.0,
            },
            unit: "g",
        })
        .unwrap()
    };
    let half = directions(5000, 0.0);
    let fig = fig_of(&half);
    let panel = panel_of(&fig);
    assert!(
        panel
            .title
            .starts_with("Coverage: 50 of 100 equal-area regions empty"),
        "{}",
        panel.title
    );
    let crosses = panel
        .series
        .iter()
        .find(|s| s.color == palette::GAP)
        .expect("the empty regions are drawn");
    assert_eq!(crosses.label, "empty region (50 of 100)");
    assert_eq!(crosses.points.len(), 6 * 50 - 1);
    // Every cross lies in the southern half of the map.
    assert!(crosses
        .points
        .iter()
        .filter(|p| p[1].is_finite())
        .all(|p| p[1] <= 0.0));
    let (img, svg) = render_both(&fig, "coverage-half");
    assert!(svg.contains("Coverage: 50 of 100 equal-area regions empty"));
    let gap_pixels = img.count_near(palette::GAP, 1.0, 20);
    assert!(gap_pixels > 50 * 20, "{gap_pixels} gap pixels");

    let full = directions(5000, -1.0);
    let fig = fig_of(&full);
    let panel = panel_of(&fig);
    assert!(
        panel
            .title
            .starts_with("Coverage: 0 of 100 equal-area regions empty"),
        "{}",
        panel.title
    );
    assert!(panel.series.iter().all(|s| s.color != palette::GAP));
    let (img, _) = render_both(&fig, "coverage-full");
    assert_eq!(img.count_near(palette::GAP, 1.0, 20), 0);
}

#[test]
fn drift_figure_decimates_an_hour_at_50_hz() {
    let (t, rate, angle) = demo_data::drift();
    assert_eq!(t.len(), 180_000);
    let fig = plot::gyro_drift(&plot::DriftPlot {
        time_s: &t,
        rate_dps: &rate,
        angle_deg: &angle,
    })
    .unwrap();
    let (img, svg) = render_both(&fig, "drift");
    assert!(svg.contains(">\ntime (min)\n</text>"));
    // 6 series of 180 000 points; decimated to ≤ 4 points per pixel column each.
    let points = svg.matches(',').count();
    assert!(points < 6 * 4 * 700 + 2000, "{points} points in the SVG");
    assert!(svg.len() < 600_000, "SVG of {} bytes", svg.len());
    for c in palette::AXES {
        assert!(img.count_near(c, 1.0, 30) > 2000);
    }
}

#[test]
fn turn_figure_has_each_turn_and_the_target_lines() {
    let turns: Vec<(Vec<f64>, Vec<f64>)> = [181.0, -179.0]
        .iter()
        .map(|a| demo_data::turn(*a))
        .collect();
    let refs = [
        plot::Turn {
            label: "+Z turn",
            axis: 2,
            time_s: &turns[0].0,
            angle_deg: &turns[0].1,
        },
        plot::Turn {
            label: "-Z turn",
            axis: 2,
            time_s: &turns[1].0,
            angle_deg: &turns[1].1,
        },
    ];
    let fig = plot::gyro_turn(&refs, 180.0).unwrap();
    let (img, svg) = render_both(&fig, "turn");
    assert!(svg.contains(">\ntarget ±180.0 deg\n</text>"));
    assert!(svg.contains(">\n-Z turn\n</text>"));
    // Dashed targets at +180 and −180 are drawn as many short segments.
    assert!(count_elements(&svg, "polyline", "stroke", palette::REFERENCE) > 40);
    // Both turns are about z, so both are blue; the second is dashed (many short segments).
    assert!(img.count_near(palette::Z, 1.0, 30) > 500);
    assert!(
        count_elements(&svg, "polyline", "stroke", palette::Z) > 20,
        "second turn drawn dashed"
    );
    assert_eq!(
        img.count_near(palette::Y, 1.0, 30),
        0,
        "no y colour for z turns"
    );
}

#[test]
fn allan_figure_is_log_log_with_bars_lines_and_read_points() {
    let (tau, sig, lo, hi) = demo_data::allan(0.012, 0.002, 0.0004);
    let axes = [plot::AllanAxis {
        label: "gyro x",
        tau_s: &tau,
        deviation: &sig,
        lo: &lo,
        hi: &hi,
    }];
    let lines = [plot::NoiseLine {
        label: "N/√τ",
        slope: -0.5,
        at_1s: 0.012,
        axis: 0,
    }];
    let points = [plot::ReadPoint {
        label: "N = 0.012 deg/√s",
        tau_s: 1.0,
        deviation: 0.012,
    }];
    let fig = plot::allan(&plot::AllanPlot {
        axes: &axes,
        lines: &lines,
        points: &points,
        unit: "deg/s",
    })
    .unwrap();
    let (_, svg) = render_both(&fig, "allan");
    // Decade tick labels of a log axis.
    for label in ["0.1", "1", "10", "100", "1000", "0.01"] {
        assert!(
            svg.contains(&format!(">\n{label}\n</text>")),
            "tick {label}"
        );
    }
    assert!(svg.contains(">\nN = 0.012 deg/√s\n</text>"));
    // One marker per τ (the error bar's centre; the legend shows the curve as a line).
    assert_eq!(
        count_elements(&svg, "circle", "fill", palette::X),
        tau.len()
    );
}

#[test]
fn bad_inputs_are_clear_errors() {
    let (raw, cor, fit) = demo_data::ellipse();
    let mut bad = raw.clone();
    bad[17][1] = f64::NAN;
    let e = plot::ellipse_2d(&plot::EllipsePlot {
        raw: &bad,
        corrected: &cor,
        fit,
        unit: "µT",
    })
    .unwrap_err();
    assert!(matches!(e, imucal::Error::Input(_)));
    assert!(e.to_string().contains("raw[17]"), "{e}");

    let e = plot::ellipse_2d(&plot::EllipsePlot {
        raw: &[],
        corrected: &cor,
        fit,
        unit: "µT",
    })
    .unwrap_err();
    assert!(e.to_string().contains("raw is empty"), "{e}");

    let (t, a) = demo_data::turn(180.0);
    let e = plot::gyro_turn(
        &[plot::Turn {
            label: "+X turn",
            axis: 0,
            time_s: &t,
            angle_deg: &a[..10],
        }],
        180.0,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("+X turn time has 600 values but +X turn angle has 10"),
        "{e}"
    );

    let axes = [plot::AllanAxis {
        label: "gyro x",
        tau_s: &[0.1, 0.0],
        deviation: &[1.0, 1.0],
        lo: &[0.5, 0.5],
        hi: &[2.0, 2.0],
    }];
    let e = plot::allan(&plot::AllanPlot {
        axes: &axes,
        lines: &[],
        points: &[],
        unit: "deg/s",
    })
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("gyro x τ[1] = 0 must be a positive number"),
        "{e}"
    );

    let fig = plot::gyro_turn(
        &[plot::Turn {
            label: "+X turn",
            axis: 0,
            time_s: &t,
            angle_deg: &a,
        }],
        180.0,
    )
    .unwrap();
    let dir = temp_dir("errors");
    let e = fig.save(&dir.join("turn.jpg")).unwrap_err();
    assert!(matches!(e, imucal::Error::Input(_)));
    assert!(e.to_string().contains(".png or .svg"), "{e}");
    let e = fig.save(&dir.join("missing/turn.png")).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().contains("missing does not exist"), "{e}");
    let mut tiny = fig.clone();
    tiny.width = 10;
    assert!(matches!(tiny.to_png(), Err(imucal::Error::Input(_))));
    std::fs::remove_dir_all(&dir).unwrap();
}
