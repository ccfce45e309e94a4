//! `imucal apply`: apply a calibration file to a raw log and write calibrated CSV.

use std::path::PathBuf;

use anyhow::bail;
use std::io::Write;

use imucal::apply::{apply_to_csv, check_finite, refuse_to_overwrite, write_csv};
use imucal::calfile::CalibrationFile;
use imucal::io::read_path_vec3s;

use crate::args::InputArgs;
use crate::output::{stdout_result, Ctx};

/// Apply a calibration file (from `imucal fit` or `imucal naive`) to a raw log
///
/// Each raw sample r becomes v = matrix · (input_scale · r − offset), in the file's output
/// unit. The log is read as raw values (the calibration's input_scale converts them, so
/// --scale and --profile are refused). The CSV has a header with units:
/// `time_s` (if the log has a time column or --rate), `x_<unit>, y_<unit>, z_<unit>`, and
/// `norm_<unit>` (|v|, which should be close to the calibration's field). Without -o the CSV
/// goes to stdout. The output is written atomically and never over the input or the
/// calibration file.
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment, mut_arg("scale", |a| a.hide(true)), mut_arg("profile", |a| a.hide(true)), after_help = "Example:\n  imucal apply --cal accel.json tumble.csv -o calibrated.csv\n  imucal apply --cal mag.json log.csv --columns 2,3,4 --time-column 1 -o mag.csv")]
pub struct Args {
    /// Calibration file (JSON, schema imucal-calibration).
    #[arg(long, value_name = "CAL.json")]
    pub cal: PathBuf,

    /// Raw log to calibrate (three columns, or choose them with --columns); `-` for stdin.
    pub file: PathBuf,

    /// Output CSV (default: stdout).
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,

    #[command(flatten)]
    pub input: InputArgs,
}

/// Runs apply.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<()> {
    if args.input.scale.is_some() || args.input.profile.is_some() {
        bail!(imucal::Error::Input(
            "apply reads raw values: the calibration file's input_scale converts them, so --scale and --profile are not accepted".into()
        ));
    }
    let cal = CalibrationFile::read(&args.cal)?;
    if let Some(out) = &args.output {
        refuse_to_overwrite(out, &[&args.file, &args.cal])?;
    }
    let opts = args.input.read_options(cal.sensor_kind())?;
    let table = read_path_vec3s(&args.file, &opts)?;
    ctx.read_report(&table.source, &table.report);
    let Some(out) = &args.output else {
        if ctx.json {
            bail!(imucal::Error::Input(
                "--json prints a summary, so the calibrated CSV needs -o FILE".into()
            ));
        }
        let samples = &table.samples;
        let calibration = cal.calibration().map_err(|e| imucal::Error::CalFile {
            path: args.cal.clone(),
            message: format!("unusable calibration: {e}"),
        })?;
        check_finite(&calibration, samples)?;
        let mut out = std::io::BufWriter::new(ctx.stdout()?);
        let written = write_csv(
            &mut out,
            &calibration,
            &cal.output_unit,
            samples,
            table.time_s.as_deref(),
        )
        .and_then(|r| out.flush().map(|()| r));
        let (_, after) = match written {
            Ok(r) => r,
            Err(e) => return stdout_result(Err(e)),
        };
        ctx.note(&format!(
            "{} rows; norm after: mean {:.6} std {:.6} {} (field {})",
            samples.len(),
            after.mean,
            after.std,
            cal.output_unit,
            imucal::report::sig(cal.field, 6)
        ));
        return Ok(());
    };
    let summary = apply_to_csv(&cal, &table, out, &[&args.file, &args.cal])?;
    ctx.emit(&summary, || {
        format!(
            "applied {} ({} {}) to {}: {} rows written to {}\n  norm before (input × input_scale): mean {:.6} std {:.6}\n  norm after: mean {:.6} std {:.6} {} (field {})\n",
            args.cal.display(),
            cal.model,
            cal.method,
            table.source,
            summary.rows,
            out.display(),
            summary.norm_before.mean,
            summary.norm_before.std,
            summary.norm_after.mean,
            summary.norm_after.std,
            summary.unit,
            imucal::report::sig(summary.field, 6)
        )
    })
}
