//! The figure model: plain data that the renderer turns into SVG or PNG.
//!
//! A [`Figure`] is a title and a grid of [`Panel`]s; a panel is either a 2-D chart
//! ([`XyPanel`]) or a 3-D view ([`View3dPanel`]) holding [`Series`]. The analysis functions in
//! this module ([`super::ellipse_2d`], [`super::tumble`], ...) build figures; callers can also
//! build their own.
//!
//! In line series a non-finite point (NaN) breaks the line, so one series can hold several
//! polylines (an ellipsoid's wireframe, a histogram's outline).

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

/// Colours used across the figures, chosen to stay distinct in print and for common colour
/// blindness (after the Tableau 10 palette).
pub mod palette {
    use super::Rgb;
    /// X axis, first series.
    pub const X: Rgb = Rgb(214, 39, 40);
    /// Y axis, second series.
    pub const Y: Rgb = Rgb(44, 160, 44);
    /// Z axis, third series.
    pub const Z: Rgb = Rgb(31, 119, 180);
    /// Raw data.
    pub const RAW: Rgb = Rgb(255, 127, 14);
    /// Corrected data.
    pub const CORRECTED: Rgb = Rgb(31, 119, 180);
    /// A naive calibration.
    pub const NAIVE: Rgb = Rgb(148, 103, 189);
    /// A fitted curve.
    pub const FIT: Rgb = Rgb(40, 40, 40);
    /// A reference (target) value.
    pub const REFERENCE: Rgb = Rgb(127, 127, 127);
    /// The three axes in order.
    pub const AXES: [Rgb; 3] = [X, Y, Z];
    /// Gaps: the regions of the sphere of directions with no sample.
    pub const GAP: Rgb = Rgb(220, 20, 60);
}

/// The stroke pattern of a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Solid.
    Solid,
    /// Long dashes (references, targets, first fitted lines).
    Dashed,
    /// Short dots (a second line of the same colour).
    Dotted,
}

/// How a series is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Style {
    /// A polyline `width` pixels wide, solid, dashed or dotted. Long series are decimated
    /// to the minimum and maximum per pixel column, which draws the same picture.
    Line {
        /// Stroke width in pixels.
        width: u32,
        /// The stroke pattern.
        dash: Dash,
    },
    /// Filled circles of radius `size` pixels. Dense clouds are thinned to one point per
    /// pixel cell.
    Markers {
        /// Radius in pixels.
        size: u32,
    },
    /// Bars from 0 to each point's y, centred on its x, `width` x-units wide.
    Bars {
        /// Bar width in x units.
        width: f64,
    },
    /// A marker at each point with a vertical bar from `lo[i]` to `hi[i]` (same units as y).
    ErrorBars {
        /// Lower ends, one per point.
        lo: Vec<f64>,
        /// Upper ends, one per point.
        hi: Vec<f64>,
    },
    /// A marker at each point with the text `texts[i]` beside it.
    Labels {
        /// One text per point.
        texts: Vec<String>,
    },
}

/// One data series of a 2-D panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend entry; empty for none.
    pub label: String,
    /// Colour.
    pub color: Rgb,
    /// How it is drawn.
    pub style: Style,
    /// Points `[x, y]` in the panel's units.
    pub points: Vec<[f64; 2]>,
}

impl Series {
    /// A solid line.
    pub fn line(label: &str, color: Rgb, points: Vec<[f64; 2]>) -> Series {
        Series {
            label: label.to_string(),
            color,
            style: Style::Line {
                width: 2,
                dash: Dash::Solid,
            },
            points,
        }
    }

    /// A dashed line (references and targets).
    pub fn dashed(label: &str, color: Rgb, points: Vec<[f64; 2]>) -> Series {
        Series {
            label: label.to_string(),
            color,
            style: Style::Line {
                width: 2,
                dash: Dash::Dashed,
            },
            points,
        }
    }

    /// Markers of radius 2 px.
    pub fn markers(label: &str, color: Rgb, points: Vec<[f64; 2]>) -> Series {
        Series {
            label: label.to_string(),
            color,
            style: Style::Markers { size: 2 },
            points,
        }
    }
}

/// Where a panel's legend sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegendPos {
    /// Top right corner of the plot area.
    UpperRight,
    /// Top left corner.
    UpperLeft,
    /// Bottom right corner.
    LowerRight,
    /// Bottom left corner.
    LowerLeft,
}

/// A 2-D chart.
#[derive(Debug, Clone, PartialEq)]
pub struct XyPanel {
    /// Panel title.
    pub title: String,
    /// X axis label, with its unit, e.g. `"time (s)"`.
    pub x_label: String,
    /// Y axis label, with its unit.
    pub y_label: String,
    /// Logarithmic x axis (all x must be > 0).
    pub log_x: bool,
    /// Logarithmic y axis (all y, and error-bar ends, must be > 0).
    pub log_y: bool,
    /// Same scale on both axes (circles look round).
    pub equal_aspect: bool,
    /// Category names for x = 0, 1, 2, ... (bar charts); empty for a numeric axis.
    pub x_categories: Vec<String>,
    /// Legend position.
    pub legend: LegendPos,
    /// Fixed y range `(min, max)` in data units instead of the data's padded range
    /// (for log axes, in data units too).
    pub y_range: Option<(f64, f64)>,
    /// The series, drawn in order.
    pub series: Vec<Series>,
}

impl XyPanel {
    /// An empty linear panel.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> XyPanel {
        XyPanel {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            log_x: false,
            log_y: false,
            equal_aspect: false,
            x_categories: Vec::new(),
            legend: LegendPos::UpperRight,
            y_range: None,
            series: Vec::new(),
        }
    }
}

/// How a 3-D series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style3d {
    /// A polyline (NaN points break it) of the given width in pixels.
    Line {
        /// Stroke width in pixels.
        width: u32,
    },
    /// Filled circles of the given radius in pixels.
    Markers {
        /// Radius in pixels.
        size: u32,
    },
}

/// One series of a 3-D view.
#[derive(Debug, Clone, PartialEq)]
pub struct Series3d {
    /// Legend entry; empty for none.
    pub label: String,
    /// Colour.
    pub color: Rgb,
    /// How it is drawn.
    pub style: Style3d,
    /// Points `[x, y, z]`.
    pub points: Vec<[f64; 3]>,
}

/// A 3-D view (an oblique projection with yaw 0.6 rad and pitch 0.35 rad).
#[derive(Debug, Clone, PartialEq)]
pub struct View3dPanel {
    /// Panel title (name the unit here: 3-D axes carry no titles).
    pub title: String,
    /// The series, drawn in order.
    pub series: Vec<Series3d>,
}

/// A panel of a figure.
#[derive(Debug, Clone, PartialEq)]
pub enum Panel {
    /// A 2-D chart.
    Xy(XyPanel),
    /// A 3-D view.
    View3d(View3dPanel),
}

/// A figure: a title over a grid of panels, filled row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title drawn at the top.
    pub title: String,
    /// Width in pixels (PNG) or user units (SVG).
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Number of grid columns; rows follow from the number of panels.
    pub columns: usize,
    /// The panels.
    pub panels: Vec<Panel>,
}

impl Figure {
    /// The number of grid rows.
    pub fn rows(&self) -> usize {
        let c = self.columns.max(1);
        self.panels.len().div_ceil(c).max(1)
    }
}
