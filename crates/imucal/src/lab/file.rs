//! One file of a finished lab ([`LabFile`]) and the rendering of one figure into one.
//!
//! Both the [`Lab`](super::Lab) (`lab/mod.rs`, which renders figures ahead while other steps
//! run) and [`super::output`] (which renders the rest and writes every file) take these from
//! here, one floor below both, so neither imports the other's file.

use std::time::{Duration, Instant};

use crate::plot::Figure;
use crate::Result;

/// One output file: its name in the output directory and its bytes.
#[derive(Debug, Clone)]
pub struct LabFile {
    /// The file name (`tumble_accel.png`, `report.html`...).
    pub name: String,
    /// The bytes.
    pub bytes: Vec<u8>,
    /// How long rendering it took (wall time on its thread; zero for the small text files).
    pub took: Duration,
}

/// `STEM.png` (when `png`) or `STEM.svg` of `figure`, with the time rendering it took.
///
/// Errors: the figure's own (size out of range, rendering failure).
pub(crate) fn render(stem: &str, figure: &Figure, png: bool) -> Result<LabFile> {
    let start = Instant::now();
    let bytes = if png {
        figure.to_png()
    } else {
        figure.to_svg().map(String::into_bytes)
    }?;
    Ok(LabFile {
        name: format!("{stem}.{}", if png { "png" } else { "svg" }),
        bytes,
        took: start.elapsed(),
    })
}
