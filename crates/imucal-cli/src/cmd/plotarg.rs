//! `--plot FILE`, the option every analysis command shares.

use std::path::{Path, PathBuf};

use anyhow::Result;
use imucal::plot::{Figure, Format, Panel};

use crate::output::Ctx;

/// `--plot FILE`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlotArg {
    /// Draw the analysis's figure to FILE: PNG or SVG, chosen by the extension (.png, .svg);
    /// written atomically, replacing an existing file of that name.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

impl PlotArg {
    /// Checks the output names before any work is done: the plot's extension is known, and
    /// no output (the plot and the command's other `outputs`, by option) is one of `inputs`
    /// or the same file as another output.
    pub fn check(&self, inputs: &[&Path], outputs: &[(&str, Option<&Path>)]) -> Result<()> {
        let mut all: Vec<(&str, &Path)> = outputs
            .iter()
            .filter_map(|(flag, p)| p.map(|p| (*flag, p)))
            .collect();
        if let Some(p) = &self.plot {
            all.push(("--plot", p));
        }
        imucal::io::check_outputs(&all, inputs)?;
        if let Some(p) = &self.plot {
            Format::from_path(p)?;
        }
        Ok(())
    }

    /// Builds the figure (only when --plot was given) and writes it.
    pub fn save(&self, ctx: &Ctx, build: impl FnOnce() -> imucal::Result<Figure>) -> Result<()> {
        if let Some(p) = &self.plot {
            build()?.save(p)?;
            ctx.wrote("plot", p);
        }
        Ok(())
    }
}

/// Replaces `from` by `to` in the y-axis labels of every x-y panel (for units the figure
/// function assumes, e.g. `deg/s`, when the data are in another unit).
pub fn relabel_y(fig: &mut Figure, from: &str, to: &str) {
    for panel in &mut fig.panels {
        if let Panel::Xy(p) = panel {
            p.y_label = p.y_label.replace(from, to);
        }
    }
}
