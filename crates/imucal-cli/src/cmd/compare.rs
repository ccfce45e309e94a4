//! `imucal compare`: how far a calibration is from a reference (usually a simulation's truth).

use std::path::PathBuf;

use anyhow::Result;
use imucal::compare::{load_any, LoadOptions};
use imucal::export::import::ImportOptions;
use imucal::export::Format;

use crate::args::parse_format;
use crate::output::Ctx;

/// Compare a calibration with a reference: offset, matrix and worst-case direction errors.
///
/// Each file may be a calibration file or a truth file from `imucal sim` (pick the sensor with
/// --sensor), or a calibration another tool printed: Magneto's output, MATLAB magcal's A and
/// b (.m), ArduPilot (.param) or PX4 (.params, param show) parameters, an imucal C header or
/// Fusion initialisers (format detected from the text, or say it with --format). Both must
/// take the same raw counts: an autopilot's input (mGauss, gauss, m/s^2, rad/s) is taken to
/// be the reference's input_scale x raw converted to that unit (else give --input-scale),
/// and a file that holds no field takes the reference's. Each calibration is normalised by
/// its field, so a fit normalised to 1 compares with a truth in µT. Figures (see
/// docs/simulation.md):
///   offset_error          zero-point distance, in the reference's unit (g, µT); also in LSB
///   matrix_error          Frobenius norm of L - I (L: linear part of cal after truth^-1)
///   shape_error           the same after removing the frame rotation (rotation_deg)
///   max_angle_error_deg   worst direction error over the sphere, degrees
///   max_norm_error        worst |norm - 1| over the sphere, fraction of the field
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Example:\n  imucal sim tumble -n 2000 -o tumble.csv --truth truth.json\n  imucal fit tumble.csv --sensor accel --columns ax,ay,az --profile icm20948 -o accel.json\n  imucal compare truth.json accel.json --sensor accel\n  imucal compare mag.json existing.param --sensor mag      (ArduPilot's current compass cal)\n  imucal compare mag.json magneto_output.txt"
)]
pub struct Args {
    /// The reference: a truth file or a calibration file.
    pub reference: PathBuf,

    /// The calibration to judge: a calibration file or a truth file.
    pub calibration: PathBuf,

    /// Which sensor: accel, mag or gyro (needed for truth files holding several).
    #[arg(long, value_name = "SENSOR")]
    pub sensor: Option<String>,

    /// Format of CALIBRATION when it is another tool's: magneto, matlab, ardupilot, px4, c,
    /// fusion, json (default: detected from the text).
    #[arg(long, value_name = "FORMAT", value_parser = parse_format)]
    pub format: Option<Format>,

    /// Format of REFERENCE, likewise.
    #[arg(long, value_name = "FORMAT", value_parser = parse_format)]
    pub reference_format: Option<Format>,

    /// Instance in a parameter file: 0 for COMPASS_OFS_* / CAL_MAG0_*, 1 for COMPASS_OFS2_* / CAL_MAG1_*.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub instance: usize,

    /// Input unit per raw LSB of a foreign calibration (e.g. 1.5 for mGauss from 0.15 µT/LSB counts).
    #[arg(long, value_name = "FACTOR")]
    pub input_scale: Option<f64>,

    /// The unit a Magneto, MATLAB or Fusion file (either side) took as input, when not raw counts (µT...).
    #[arg(long, value_name = "UNIT")]
    pub input_unit: Option<String>,

    /// The field a foreign calibration's output should have, in its output unit.
    #[arg(long, value_name = "F")]
    pub field: Option<f64>,
}

/// Runs `imucal compare`.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    let sensor = super::sensor_named(args.sensor.as_deref())?;
    let import = ImportOptions {
        sensor,
        instance: args.instance,
        input_unit: args.input_unit.clone(),
        output_unit: None,
    };
    let reference = load_any(
        &args.reference,
        &LoadOptions {
            sensor,
            format: args.reference_format,
            import: import.clone(),
            ..LoadOptions::default()
        },
        None,
    )?;
    let sensor = sensor.or_else(|| reference.sensor_kind());
    let cal = load_any(
        &args.calibration,
        &LoadOptions {
            sensor,
            format: args.format,
            import,
            input_scale: args.input_scale,
            field: args
                .field
                .map(|f| imucal::calfile::check_field("--field", f))
                .transpose()?,
        },
        Some(&reference),
    )?;
    let c = imucal::compare::compare(&reference, &cal)?;
    ctx.emit(&c, || {
        let u = &c.offset_unit;
        format!(
            "sensor               {}\n\
             offset error         {:.6} {u} ({:.2} LSB)\n\
             matrix error         {:.6} (Frobenius, dimensionless)\n\
             shape error          {:.6} (rotation removed)\n\
             frame rotation       {:.4} deg\n\
             max angle error      {:.4} deg (at direction [{:.3}, {:.3}, {:.3}])\n\
             max angle, no rot.   {:.4} deg\n\
             max norm error       {:.6} of the field (RMS {:.6})\n",
            c.sensor,
            c.offset_error,
            c.offset_error_lsb,
            c.matrix_error,
            c.shape_error,
            c.rotation_deg,
            c.max_angle_error_deg,
            c.worst_direction[0],
            c.worst_direction[1],
            c.worst_direction[2],
            c.max_angle_error_no_rotation_deg,
            c.max_norm_error,
            c.rms_norm_error
        )
    })
}
