//! `imucal export`: a calibration in the format of the firmware, autopilot, estimator or tool
//! that applies it.

use std::path::PathBuf;

use anyhow::{bail, Result};
use imucal::export::{self, ExportOptions, Format};
use serde::Serialize;

use crate::args::parse_format;
use crate::output::{shown, Ctx};

/// Write a calibration where it is used: firmware, autopilots, estimators, MATLAB
///
/// CAL is a calibration file (imucal fit / naive) or a truth file from imucal sim (pick the
/// sensor with --sensor); for --format kalibr it is the JSON of imucal allan --json.
/// Formats (conventions, units and each target's formula: docs/export.md):
///   c          C header: const float arrays and imucal_<s>_apply(float raw[3], float out[3])
///   arduino    the same for sketches: apply(const int16_t raw[3], float out[3])
///   ardupilot  .param: COMPASS_OFS/DIA/ODI (mGauss, offsets added), INS_ACCOFFS/ACCSCAL
///              (m/s^2, per axis only), INS_GYROFFS (rad/s)
///   px4        QGroundControl .params: CAL_MAG0_*OFF/*SCALE/*ODIAG (gauss), CAL_ACC0_*
///              (m/s^2, per axis only), CAL_GYRO0_*OFF (rad/s)
///   matlab     .m with magcal's A, b, expmfs: C = (D - b) * A, D raw counts as rows
///   magneto    Magneto's B and Ainv (Hcalc = Ainv*(H-B)), H raw counts
///   fusion     x-io Fusion initialisers: misalignment/sensitivity/offset, soft/hard iron
///   kalibr     Kalibr imu.yaml (noise densities) from an Allan analysis
///   json       imucal's calibration file (e.g. one sensor out of a truth file)
/// A target that cannot hold the whole calibration (per-axis scale only, no gyro scale,
/// symmetric matrices only) gets what it can hold; a warning says what is dropped and the
/// worst direction and norm error that costs. Without -o the file goes to stdout.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Examples:\n  imucal export mag.json --format ardupilot -o mag.param\n  imucal export accel.json --format c -o imucal_accel.h\n  imucal export truth.json --sensor mag --format matlab -o magcal_truth.m\n  imucal allan still.csv --rate 100 --sensor gyro --json > allan.json\n  imucal export allan.json --format kalibr -o imu.yaml"
)]
pub struct Args {
    /// The calibration (or truth) file; for kalibr, the JSON of imucal allan.
    pub cal: PathBuf,

    /// Target format: c, arduino, ardupilot, px4, matlab, magneto, fusion, kalibr, json.
    #[arg(long, short, value_name = "FORMAT", value_parser = parse_format)]
    pub format: Format,

    /// Write to this file (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,

    /// Which sensor of a truth file: accel, gyro or mag.
    #[arg(long, value_name = "SENSOR")]
    pub sensor: Option<String>,

    /// The unit of the calibrated output (and of input_scale x raw) when the file does not
    /// name a physical one: g, m/s^2, deg/s, rad/s, µT, gauss, mGauss.
    #[arg(long, value_name = "UNIT")]
    pub unit: Option<String>,

    /// Target sensor instance, 0 for the first (ArduPilot COMPASS_OFS2_* is 1; PX4 CAL_MAG1_* is 1).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub instance: usize,
}

#[derive(Serialize)]
struct Summary<'a> {
    format: &'static str,
    input: String,
    output: Option<String>,
    warnings: &'a [String],
    #[serde(skip_serializing_if = "Option::is_none")]
    text: Option<&'a str>,
}

/// Runs `imucal export`.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    let sensor = super::sensor_named(args.sensor.as_deref())?;
    if let Some(out) = &args.output {
        imucal::io::check_outputs(&[("-o", out)], &[&args.cal])?;
    }
    let exported = if args.format == Format::Kalibr {
        let text =
            std::fs::read_to_string(&args.cal).map_err(|e| imucal::Error::io(&args.cal, e))?;
        export::Export {
            text: export::kalibr::from_allan_json(&text)?,
            warnings: Vec::new(),
        }
    } else {
        let cal = imucal::compare::load(&args.cal, sensor)?;
        let opts = ExportOptions {
            unit: args.unit.clone(),
            instance: args.instance,
        };
        export::export(&cal, args.format, &opts)?
    };
    for w in &exported.warnings {
        ctx.warn(w);
    }
    match &args.output {
        Some(out) => {
            imucal::io::write_atomic(out, exported.text.as_bytes())?;
            let summary = Summary {
                format: args.format.name(),
                input: args.cal.display().to_string(),
                output: Some(out.display().to_string()),
                warnings: &exported.warnings,
                text: None,
            };
            ctx.emit(&summary, || {
                format!(
                    "wrote {} ({} format) from {}\n",
                    shown(&out.display().to_string()),
                    args.format.name(),
                    shown(&args.cal.display().to_string())
                )
            })
        }
        None if ctx.json => {
            let summary = Summary {
                format: args.format.name(),
                input: args.cal.display().to_string(),
                output: None,
                warnings: &exported.warnings,
                text: Some(&exported.text),
            };
            ctx.emit(&summary, String::new)
        }
        None => {
            use std::io::Write;
            let mut out = std::io::stdout().lock();
            match out
                .write_all(exported.text.as_bytes())
                .and_then(|()| out.flush())
            {
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
                Err(e) => bail!(imucal::Error::io("<stdout>", e)),
                Ok(()) => Ok(()),
            }
        }
    }
}
