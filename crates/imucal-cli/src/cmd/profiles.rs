//! `imucal profiles`: the sensor profiles `--profile` accepts.

use imucal::profile::PROFILES;
use serde::Serialize;

use crate::output::Ctx;

/// Arguments of `imucal profiles` (none).
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Examples:\n  imucal profiles\n  imucal fit tumble.csv --sensor accel --profile mpu9250 -o accel.json"
)]
pub struct Args {}

#[derive(Serialize)]
struct Row {
    name: &'static str,
    description: &'static str,
    accel_lsb_per_g: f64,
    gyro_lsb_per_dps: f64,
    mag_ut_per_lsb: Option<f64>,
}

/// Lists the profiles.
pub fn run(_args: Args, ctx: &Ctx) -> anyhow::Result<()> {
    let rows: Vec<Row> = PROFILES
        .iter()
        .map(|p| Row {
            name: p.name,
            description: p.description,
            accel_lsb_per_g: p.accel_lsb_per_g,
            gyro_lsb_per_dps: p.gyro_lsb_per_dps,
            mag_ut_per_lsb: p.mag_ut_per_lsb,
        })
        .collect();
    ctx.emit(&rows, || {
        let mut s = format!(
            "{:<10} {:>12} {:>14} {:>12}  description\n",
            "profile", "LSB/g", "LSB/(deg/s)", "µT/LSB"
        );
        for r in &rows {
            let mag = r.mag_ut_per_lsb.map_or("-".to_string(), |m| format!("{m}"));
            s += &format!(
                "{:<10} {:>12} {:>14} {:>12}  {}\n",
                r.name, r.accel_lsb_per_g, r.gyro_lsb_per_dps, mag, r.description
            );
        }
        s
    })
}
