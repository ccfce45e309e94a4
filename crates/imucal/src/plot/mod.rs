//! Figures (PNG and SVG) for every analysis.
//!
//! Each analysis has a function that takes plain data (slices of `[f64; 3]`, numbers, labels)
//! and returns a [`Figure`]: [`ellipse_2d`], [`naive`], [`tumble`], [`gyro_drift`],
//! [`gyro_turn`], [`allan`] and [`multipos`]. A figure is written with [`Figure::save`] (PNG
//! or SVG chosen by the file extension, written atomically) or rendered in memory with
//! [`Figure::to_svg`] (for inlining into an HTML [`crate::report`]) and [`Figure::to_png`].
//!
//! Text is rendered with an embedded font (DejaVu Sans), so figures render the same on a bare
//! machine without fontconfig or system fonts. Long series are decimated (see [`decimate`]).
//!
//! # Example
//!
//! ```
//! use imucal::plot::{naive, NaivePlot};
//!
//! let positions = [("+Z up", [0.01, -0.02, 1.0]), ("-Z up", [0.0, 0.01, -0.99])];
//! let figure = naive(&NaivePlot {
//!     scale: [1.001, 0.998, 1.003],
//!     ideal_scale: Some(1.0),
//!     scale_unit: "1",
//!     null_shift: [0.02, -0.01, 0.03],
//!     null_unit: "g",
//!     positions: &positions,
//!     reference: 1.0,
//!     unit: "g",
//! })?;
//! let svg = figure.to_svg()?;
//! assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"));
//! // figure.save(Path::new("naive.png")) writes a PNG (or SVG, by extension) atomically.
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod allan;
mod check;
pub mod decimate;
mod ellipse;
mod figure;
mod gyro;
mod multipos;
mod naive;
mod png;
mod render;
pub mod shapes;
mod tumble;

use std::path::Path;

pub use figure::{
    palette, Dash, Figure, LegendPos, Panel, Rgb, Series, Series3d, Style, Style3d, View3dPanel,
    XyPanel,
};

pub use allan::{allan, allan_of, AllanAxis, AllanPlot, NoiseLine, ReadPoint};
pub use ellipse::{ellipse_2d, EllipsePlot};
pub use gyro::{gyro_drift, gyro_turn, DriftPlot, Turn};
pub use multipos::{multipos, MultiposPlot};
pub use naive::{naive, NaivePlot};
pub use shapes::{Ellipse2, Ellipsoid};
pub use tumble::{coverage_panel, histogram, tumble, TumblePlot};

pub(crate) use render::keeping_canvas;

use crate::{Error, Result};

/// Smallest accepted figure side in pixels.
const MIN_SIDE: u32 = 64;
/// Largest accepted figure side in pixels.
const MAX_SIDE: u32 = 8192;

/// The image format of a plot file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Portable Network Graphics (8-bit RGB).
    Png,
    /// Scalable Vector Graphics.
    Svg,
}

impl Format {
    /// The format named by `path`'s extension (`.png` or `.svg`, any case).
    pub fn from_path(path: &Path) -> Result<Format> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(Error::Input(format!(
                "{}: a plot file must end in .png or .svg",
                path.display()
            ))),
        }
    }
}

impl Figure {
    pub(crate) fn check_size(&self) -> Result<()> {
        let ok = |v: u32| (MIN_SIDE..=MAX_SIDE).contains(&v);
        if ok(self.width) && ok(self.height) {
            Ok(())
        } else {
            Err(Error::Input(format!(
                "figure \"{}\": size {}x{} px is outside {MIN_SIDE}..={MAX_SIDE} px",
                self.title, self.width, self.height
            )))
        }
    }

    /// Renders the figure as an SVG document (a `<svg>` element, `width` × `height` user units).
    pub fn to_svg(&self) -> Result<String> {
        self.check_size()?;
        render::to_svg(self).map_err(|m| render_error(self, Path::new("<svg>"), m))
    }

    /// Renders the figure as a PNG file's bytes (`width` × `height` pixels, 8-bit RGB).
    pub fn to_png(&self) -> Result<Vec<u8>> {
        self.check_size()?;
        render::to_png(self).map_err(|m| render_error(self, Path::new("<png>"), m))
    }

    /// Renders the figure and writes it atomically to `path`, as PNG or SVG by its extension.
    /// An existing file at `path` is replaced.
    pub fn save(&self, path: &Path) -> Result<()> {
        let bytes = match Format::from_path(path)? {
            Format::Png => self.to_png(),
            Format::Svg => self.to_svg().map(String::into_bytes),
        }
        .map_err(|e| match e {
            Error::Io { source, .. } => Error::io(path, source),
            other => other,
        })?;
        crate::io::write_atomic(path, &bytes)
    }
}

/// Renders any figure to an SVG string (same as [`Figure::to_svg`]).
pub fn render_svg(figure: &Figure) -> Result<String> {
    figure.to_svg()
}

fn render_error(fig: &Figure, path: &Path, message: String) -> Error {
    Error::io(
        path,
        std::io::Error::other(format!(
            "rendering figure \"{}\" failed: {message}",
            fig.title
        )),
    )
}
