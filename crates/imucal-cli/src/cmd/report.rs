//! `imucal report`: one calibration applied to one log, as a self-contained HTML report.

use std::path::PathBuf;

use anyhow::{bail, Result};
use imucal::calfile::CalibrationFile;
use imucal::io::read_path_vec3s;

use crate::args::InputArgs;
use crate::output::{shown, Ctx};

/// A self-contained HTML report of one calibration applied to one raw log.
///
/// Shows the norm of the samples before (raw x input_scale) and after calibration, for an
/// accelerometer or magnetometer the raw and calibrated clouds with the calibration's
/// ellipsoid (three projections and a 3-D view) and the norm per sample, the parameters and
/// the quality figures stored in the calibration file, and warnings in plain words (a norm
/// far from the target field, a large spread). The HTML has its CSS and figures inline: no
/// scripts, nothing fetched.
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment, mut_arg("scale", |a| a.hide(true)), mut_arg("profile", |a| a.hide(true)), after_help = "Example:\n  imucal fit tumble.csv --sensor accel --profile icm20948 -o accel.cal.json\n  imucal report --cal accel.cal.json tumble.csv -o accel.html")]
pub struct Args {
    /// The calibration file (from imucal fit, naive or lab).
    #[arg(long, value_name = "CAL.json")]
    pub cal: PathBuf,

    /// The raw log (counts, as the calibration's input).
    pub file: PathBuf,

    /// The report to write.
    #[arg(short, long, value_name = "FILE", default_value = "report.html")]
    pub output: PathBuf,

    /// Replace --output if it exists.
    #[arg(long)]
    pub force: bool,

    #[command(flatten)]
    pub input: InputArgs,
}

/// Runs `imucal report`.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    if args.input.scale.is_some() || args.input.profile.is_some() {
        bail!(imucal::Error::Input(
            "report reads raw values: the calibration file's input_scale converts them, so --scale and --profile are not accepted".into()
        ));
    }
    if !imucal::io::is_stdio(&args.output) && args.output.exists() && !args.force {
        bail!(imucal::Error::Input(format!(
            "-o {} exists; choose another name or pass --force to replace it",
            args.output.display()
        )));
    }
    imucal::io::check_outputs(&[("-o", &args.output)], &[&args.file, &args.cal])?;
    let cal = CalibrationFile::read(&args.cal)?;
    let opts = args.input.read_options(cal.sensor_kind())?;
    let table = read_path_vec3s(&args.file, &opts)?;
    ctx.read_report(&table.source, &table.report);
    let name = args.cal.display().to_string();
    let (report, summary) =
        imucal::lab::calreport::build(&name, &cal, &table.source, &table.samples)?;
    report.write(&args.output)?;
    for w in &summary.warnings {
        ctx.warn(w);
    }
    ctx.emit(&summary, || {
        format!(
            "{}: {} samples, norm before {:.6} ± {:.6}, after {:.6} ± {:.6} {} (field {})\nwrote {}\n",
            shown(&summary.file),
            summary.samples,
            summary.norm_before.mean,
            summary.norm_before.std,
            summary.norm_after.mean,
            summary.norm_after.std,
            cal.output_unit,
            imucal::report::sig(summary.field, 6),
            shown(&args.output.display().to_string())
        )
    })
}
