//! `imucal lab`: the whole lab in one command.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use imucal::lab::{self, Lab};

use crate::output::Ctx;

/// The file that marks a directory as an imucal-lab output (so a rerun may overwrite it).
const MARKER: &str = ".imucal-lab";

/// Run the whole lab end to end and write the report, every plot, the calibrations and a summary.
///
/// Without --data, every step runs on built-in simulated data (fixed seeds, in memory) and
/// each recovered figure is checked against the simulator's truth: the 2-D ellipse,
/// six-position naive accel and mag, gyro bias from 10 s still, the one-hour drift (50 Hz),
/// +/-180 deg turns on each axis, the course tumble and a simulated hand-held ("real")
/// tumble with naive (min/max) and least-squares fits, and the Allan deviation of the hour.
///
/// With --data DIR, the steps described by DIR/lab.toml run on real logs (see docs/lab.md);
/// steps that are absent, misspelt or whose files cannot be read are skipped and said so.
///
/// Writes into the output directory (-o): report.html (self-contained), <step>.png and <step>.svg for every
/// figure, *.cal.json calibration files, summary.json (every figure under a dotted name,
/// units in docs/lab.md). Exit code 0 even when a step is skipped; 3 when a truth check of
/// the built-in run fails.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Examples:\n  imucal lab                        # built-in data into ./imucal-lab\n  imucal lab --data lab-logs -o results"
)]
pub struct Args {
    /// A directory holding lab.toml and the logs it names (default: built-in simulated data).
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,

    /// Output directory (created if needed).
    #[arg(
        short,
        long = "output",
        alias = "out",
        value_name = "DIR",
        default_value = "imucal-lab"
    )]
    pub out: PathBuf,

    /// Write into the output directory even when it holds files that are not from a previous imucal lab run.
    #[arg(long)]
    pub force: bool,
}

/// Runs `imucal lab`.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    prepare_out(&args.out, args.force)?;
    let bar = if ctx.quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(7)
    };
    let mut progress = |step: &str| {
        bar.set_message(step.to_string());
        if bar.position() < 7 && step != "ellipse" {
            bar.inc(1);
        }
    };
    let lab = match &args.data {
        None => lab::builtin::run(&mut progress)?,
        Some(dir) => lab::data::run(dir, &mut progress)?,
    };
    bar.finish_and_clear();
    for s in lab.summary.steps.iter().filter(|s| s.status != "ran") {
        ctx.warn(&s.message);
    }
    write_all(&lab, &args.out)?;
    ctx.emit(&lab.summary, || text(&lab, &args.out))?;
    if !lab.summary.passed {
        bail!(imucal::Error::Degenerate(
            "some figures are outside their tolerance of the simulator's truth (see summary.json checks)".into()
        ));
    }
    Ok(())
}

fn prepare_out(out: &Path, force: bool) -> Result<()> {
    if out.exists() {
        if !out.is_dir() {
            bail!(imucal::Error::Input(format!(
                "-o {}: exists and is not a directory",
                out.display()
            )));
        }
        let non_empty = std::fs::read_dir(out)
            .with_context(|| format!("reading {}", out.display()))?
            .next()
            .is_some();
        if non_empty && !out.join(MARKER).exists() && !force {
            bail!(imucal::Error::Input(format!(
                "-o {}: the directory holds files that are not from imucal lab; choose an empty or new directory, or pass --force",
                out.display()
            )));
        }
    } else {
        std::fs::create_dir_all(out).map_err(|e| imucal::Error::io(out, e))?;
    }
    imucal::io::write_atomic(&out.join(MARKER), b"written by imucal lab\n")?;
    Ok(())
}

fn write_all(lab: &Lab, out: &Path) -> Result<()> {
    for (stem, fig) in &lab.figures {
        fig.save(&out.join(format!("{stem}.png")))?;
        fig.save(&out.join(format!("{stem}.svg")))?;
    }
    for (name, file) in &lab.calfiles {
        file.write(&out.join(name))?;
    }
    lab.report.write(&out.join("report.html"))?;
    let json = serde_json::to_string_pretty(&lab.summary)? + "\n";
    imucal::io::write_atomic(&out.join("summary.json"), json.as_bytes())?;
    Ok(())
}

fn text(lab: &Lab, out: &Path) -> String {
    let s = &lab.summary;
    let mut t = format!("imucal lab on {}\n", s.source);
    for st in &s.steps {
        t += &format!("  {:<22} {}\n", st.step, st.status);
    }
    if !s.checks.is_empty() {
        let failed: Vec<_> = s.checks.iter().filter(|c| !c.pass).collect();
        t += &format!(
            "truth checks: {} of {} pass\n",
            s.checks.len() - failed.len(),
            s.checks.len()
        );
        for c in failed {
            t += &format!(
                "  FAIL {}: {} vs truth {} (tolerance {} {})\n",
                c.name, c.value, c.truth, c.tolerance, c.unit
            );
        }
    }
    for w in &s.warnings {
        t += &format!("warning: {w}\n");
    }
    t += &format!(
        "wrote {} figures (PNG + SVG), {} calibration files, report.html and summary.json to {}\n",
        lab.figures.len(),
        lab.calfiles.len(),
        out.display()
    );
    t
}
