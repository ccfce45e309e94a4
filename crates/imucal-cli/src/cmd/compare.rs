//! `imucal compare`: how far a calibration is from a reference (usually a simulation's truth).

use std::path::PathBuf;

use anyhow::Result;
use imucal::core::SensorKind;

use crate::output::Ctx;

/// Compare a calibration with a reference: offset, matrix and worst-case direction errors.
///
/// Each file may be a calibration file or a truth file from `imucal sim` (pick the sensor with
/// --sensor). Both calibrations must take the same raw input; each is normalised by its field,
/// so a fit normalised to 1 compares with a truth in uT. Figures (see docs/simulation.md):
///   offset_error          zero-point distance, in the reference's unit (g, uT); also in LSB
///   matrix_error          Frobenius norm of L - I (L: linear part of cal after truth^-1)
///   shape_error           the same after removing the frame rotation (rotation_deg)
///   max_angle_error_deg   worst direction error over the sphere, degrees
///   max_norm_error        worst |norm - 1| over the sphere, fraction of the field
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Example:\n  imucal sim tumble -n 2000 -o tumble.csv --truth truth.json\n  imucal fit tumble.csv --sensor accel --columns ax,ay,az --profile icm20948 -o accel.json\n  imucal compare truth.json accel.json --sensor accel"
)]
pub struct Args {
    /// The reference: a truth file or a calibration file.
    pub reference: PathBuf,

    /// The calibration to judge: a calibration file or a truth file.
    pub calibration: PathBuf,

    /// Which sensor: accel, mag or gyro (needed for truth files holding several).
    #[arg(long, value_name = "SENSOR")]
    pub sensor: Option<String>,
}

/// Runs `imucal compare`.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    let sensor = match &args.sensor {
        None => None,
        Some(s) => Some(SensorKind::from_name(s).ok_or_else(|| {
            imucal::Error::Input(format!("--sensor {s:?}: expected accel, gyro or mag"))
        })?),
    };
    let reference = imucal::compare::load(&args.reference, sensor)?;
    let sensor = sensor.or_else(|| reference.sensor_kind());
    let cal = imucal::compare::load(&args.calibration, sensor)?;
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
