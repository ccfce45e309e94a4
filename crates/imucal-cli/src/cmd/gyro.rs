//! `imucal gyro bias|drift|scale`: the lab's gyroscope workflow.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use imucal::core::SensorKind;
use imucal::gyro::{self, still, Axis, BiasEstimate, Stillness, Turn, TurnPair};
use imucal::io::{read_path_vec3s, AtomicFile, Vec3Log};
use imucal::profile::Profile;
use imucal::warning::Settings;
use serde::Serialize;

use crate::args::InputArgs;
use crate::cmd::plotarg::{relabel_y, PlotArg};
use crate::output::Ctx;

/// Gyroscope bias, drift of the integrated angle, and scale factor from turns.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Examples, the lab's workflow (MPU-9250 at 50 Hz, 131 LSB per deg/s):\n  imucal gyro bias still_10s.csv --profile mpu9250 --rate 50\n  imucal gyro drift still_1h.csv --profile mpu9250 --rate 50 \\\n      --bias-from still_10s.csv -o drift.csv\n  imucal gyro scale turn_x.csv --axis x --angle 180 --profile mpu9250 --bias-from still_10s.csv"
)]
pub struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(Debug, clap::Subcommand)]
enum Sub {
    Bias(BiasCmd),
    Drift(DriftCmd),
    Scale(ScaleCmd),
}

/// Per-axis bias (mean) and noise (standard deviation, N−1) of a still log.
///
/// Rates are in deg/s with --profile or --scale (0.0076336 = 1/131 for the MPU-9250 and
/// ICM-20948 at ±250 deg/s), else in raw counts. Leading all-zero rows (sensor start-up) are
/// dropped. Warns when the log does not look still: the rate wanders far more than its
/// sample-to-sample noise, trends over the log, or (with --profile and a time base) is far
/// noisier than the datasheet.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Example:\n  imucal gyro bias GYRO_DATA.csv --profile mpu9250 --rate 50\n  imucal --json gyro bias GYRO_DATA.csv --scale 0.0076336"
)]
struct BiasCmd {
    /// Still gyro log (x, y, z rate columns); `-` for standard input.
    file: PathBuf,
    #[command(flatten)]
    input: InputArgs,
}

/// Bias-corrected rate and the angle integrated by the trapezoid rule (MATLAB cumtrapz),
/// per axis, over a long still log: how far the heading drifts when only the bias is removed.
///
/// Time comes from --time-column (validated: strictly increasing) or --rate HZ. Reports the
/// duration (s), final and largest |angle| (deg) and the drift rate (deg/h, slope of a
/// least-squares line through the angle). -o writes the series as CSV:
/// time_s, rate_x_dps .. rate_z_dps, angle_x_deg .. angle_z_deg.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Example:\n  imucal gyro drift GYRO_1HR.csv --profile mpu9250 --rate 50 \\\n      --bias-from GYRO_DATA.csv -o drift.csv\n  imucal gyro drift GYRO_1HR.csv --scale 0.0076336 --rate 50 --bias -2.871,1.264,0.032\n  imucal gyro drift GYRO_1HR.csv --profile mpu9250 --rate 50 --bias-from GYRO_DATA.csv \\\n      --plot drift.png"
)]
struct DriftCmd {
    /// Still gyro log to integrate; `-` for standard input.
    file: PathBuf,
    #[command(flatten)]
    bias: BiasSource,
    /// Write the series to this CSV file (atomically).
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    #[command(flatten)]
    plot: PlotArg,
    #[command(flatten)]
    input: InputArgs,
}

/// Scale factor of one gyro axis from a turn through a known angle.
///
/// Integrates the bias-corrected rate of --axis, finds the peak integrated angle P in the
/// direction of --angle A (to the angle and back, as the lab does, or a one-way turn) and
/// reports the scale-factor correction s = A / P (multiply the rate by s). Given two files,
/// the first is the turn to +A and the second the turn to -A; both factors and their mean are
/// reported. A single file may turn to a negative angle: --angle -180.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Example:\n  imucal gyro scale plus180.csv minus180.csv --axis z --angle 180 --profile mpu9250 \\\n      --rate 50 --bias-from still.csv\n  imucal gyro scale part6_gyroY90.csv --axis y --angle 90 --scale 0.0076336 --rate 50 \\\n      --bias-from part6_rawgyro.csv\n  imucal gyro scale plus180.csv minus180.csv --axis z --angle 180 --profile mpu9250 \\\n      --rate 50 --bias-from still.csv --plot turns.svg"
)]
struct ScaleCmd {
    /// Turn log (x, y, z rates); optionally a second log with the opposite turn.
    #[arg(required = true, num_args = 1..=2, value_name = "FILE")]
    files: Vec<PathBuf>,
    /// Turning axis: x, y or z.
    #[arg(long, value_parser = parse_axis)]
    axis: Axis,
    /// True angle of the turn in degrees (e.g. 180; with two files, the magnitude).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    angle: f64,
    #[command(flatten)]
    bias: BiasSource,
    #[command(flatten)]
    plot: PlotArg,
    #[command(flatten)]
    input: InputArgs,
}

/// Where the bias to subtract comes from.
#[derive(Debug, Clone, clap::Args)]
#[group(required = true, multiple = false)]
struct BiasSource {
    /// Bias to subtract, `X,Y,Z` in the rate unit (deg/s with --profile/--scale), e.g. from
    /// `imucal gyro bias`.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    bias: Option<String>,
    /// Still log to measure the bias from (read with the same --columns/--scale/--profile).
    #[arg(long, value_name = "STILL_FILE")]
    bias_from: Option<PathBuf>,
}

fn parse_axis(s: &str) -> std::result::Result<Axis, String> {
    s.parse()
}

/// Runs a `gyro` subcommand.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    match args.command {
        Sub::Bias(a) => bias(a, ctx),
        Sub::Drift(a) => drift(a, ctx),
        Sub::Scale(a) => scale(a, ctx),
    }
}

/// Rate and angle units of the values the reader returns.
struct Units {
    rate: &'static str,
    angle: &'static str,
    per_hour: &'static str,
    csv_rate: &'static str,
    csv_angle: &'static str,
}

/// The units of the values: deg/s with --profile or --scale; else raw counts (LSB) when
/// `counts` (every value read is a whole number), else the input's own units.
fn units(input: &InputArgs, ctx: &Ctx, counts: bool) -> Units {
    if input.scale.is_some() || input.profile.is_some() {
        Units {
            rate: "deg/s",
            angle: "deg",
            per_hour: "deg/h",
            csv_rate: "dps",
            csv_angle: "deg",
        }
    } else if !counts {
        ctx.note(
            "no --profile or --scale and the values are not whole counts: results are in the \
             input's units (angles input units*s); give --scale to convert to deg/s",
        );
        Units {
            rate: "input units",
            angle: "input units*s",
            per_hour: "input units*s/h",
            csv_rate: "input",
            csv_angle: "input_s",
        }
    } else {
        ctx.note(
            "no --profile or --scale: values are raw counts (LSB), angles LSB*s; \
             give --profile mpu9250 or --scale 0.0076336 for deg/s",
        );
        Units {
            rate: "LSB",
            angle: "LSB*s",
            per_hour: "LSB*s/h",
            csv_rate: "lsb",
            csv_angle: "lsb_s",
        }
    }
}

fn read_gyro(path: &Path, input: &InputArgs, ctx: &Ctx) -> Result<Vec3Log> {
    let table = read_path_vec3s(path, &input.read_options(Some(SensorKind::Gyro))?)?;
    ctx.read_report(&table.source, &table.report);
    Ok(table)
}

/// The time stamps of a table: from its time column or --rate; an error naming the file
/// when neither was given.
fn time_base<'a>(table: &'a Vec3Log, input: &InputArgs, ctx: &Ctx) -> Result<&'a [f64]> {
    let Some(t) = table.time_s.as_deref() else {
        bail!(imucal::Error::Input(format!(
            "{}: no time base: the log has no time column selected and no rate was given; \
             add --rate HZ (the lab logs at --rate 50) or --time-column COL",
            table.source
        )));
    };
    gyro::check_time_stamps(&table.source, t)?;
    if let (Some(hz), Some(_)) = (input.rate, &input.time_column) {
        if let Some(w) = gyro::rate_mismatch(t, hz) {
            ctx.warn(&format!("{}: {w}", table.source));
        }
    }
    Ok(t)
}

/// The datasheet's per-sample noise for the chosen profile at the log's rate, if both known.
fn expected_noise(input: &InputArgs, est: &BiasEstimate) -> Option<f64> {
    let profile = Profile::find(input.profile.as_deref()?)?;
    let duration = est.duration_s.filter(|d| *d > 0.0)?;
    let rate_hz = (est.samples - 1) as f64 / duration;
    Some(still::datasheet_noise(
        profile.gyro_noise_dps_per_rthz,
        rate_hz,
    ))
}

fn estimate(
    path: &Path,
    input: &InputArgs,
    ctx: &Ctx,
) -> Result<(Vec3Log, BiasEstimate, Stillness)> {
    let table = read_gyro(path, input, ctx)?;
    let samples = &table.samples;
    if let Some(t) = table.time_s.as_deref() {
        gyro::check_time_stamps(&table.source, t)?;
    }
    let est = gyro::estimate_bias(&table.source, samples, table.time_s.as_deref())?;
    let verdict = gyro::check_still(&est, expected_noise(input, &est));
    for w in &verdict.warnings {
        ctx.warn(&format!("{}: {w}", table.source));
    }
    Ok((table, est, verdict))
}

#[derive(Serialize)]
struct BiasOut<'a> {
    file: &'a str,
    unit: &'a str,
    bias: [f64; 3],
    std: [f64; 3],
    samples: usize,
    std_error: [f64; 3],
    duration_s: Option<f64>,
    trend_change: [f64; 3],
    leading_zero_rows_dropped: usize,
    still: &'a Stillness,
}

/// Whether every value of the samples is a whole number (raw counts).
fn whole_counts(samples: &[[f64; 3]]) -> bool {
    samples.iter().flatten().all(|v| v.fract() == 0.0)
}

fn bias(a: BiasCmd, ctx: &Ctx) -> Result<()> {
    let (table, est, verdict) = estimate(&a.file, &a.input, ctx)?;
    let u = units(&a.input, ctx, whole_counts(&table.samples));
    if expected_noise(&a.input, &est).is_none() && a.input.profile.is_some() {
        ctx.note("give --rate HZ (or --time-column) to compare the noise with the datasheet");
    }
    let out = BiasOut {
        file: &table.source,
        unit: u.rate,
        bias: est.bias,
        std: est.std,
        samples: est.samples,
        std_error: est.std_error,
        duration_s: est.duration_s,
        trend_change: est.trend_change,
        leading_zero_rows_dropped: if table.report.zeros_dropped {
            table.report.leading_zero_rows
        } else {
            0
        },
        still: &verdict,
    };
    ctx.emit(&out, || {
        let dur = est
            .duration_s
            .map(|d| format!(", {d:.2} s"))
            .unwrap_or_default();
        let mut s = format!("gyro bias of {} ({} samples{dur})\n", out.file, est.samples);
        s += &format!(
            "axis  {:>14}  {:>14}  {:>14}\n",
            format!("bias ({})", u.rate),
            format!("std ({})", u.rate),
            "std error"
        );
        for (k, name) in ["x", "y", "z"].iter().enumerate() {
            s += &format!(
                "{name:<4}  {:>14.6}  {:>14.6}  {:>14.6}\n",
                est.bias[k], est.std[k], est.std_error[k]
            );
        }
        s += &format!(
            "still: {} (wander ratio {:.2} {:.2} {:.2}; 1 = white noise)\n",
            if verdict.still {
                "yes"
            } else {
                "NO, see warnings"
            },
            verdict.wander_ratio[0],
            verdict.wander_ratio[1],
            verdict.wander_ratio[2]
        );
        // The option for `gyro drift` / `gyro scale`, to the table's six decimals (far below
        // the standard error; `--json` keeps every digit).
        s += &format!(
            "--bias {:.6},{:.6},{:.6}\n",
            est.bias[0], est.bias[1], est.bias[2]
        );
        s
    })
}

fn parse_bias(s: &str) -> Result<[f64; 3]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| imucal::Error::Input(format!("--bias {s:?}: expected three numbers X,Y,Z")))?;
    match v[..] {
        [x, y, z] if v.iter().all(|x| x.is_finite()) => Ok([x, y, z]),
        _ => bail!(imucal::Error::Input(format!(
            "--bias {s:?}: expected three finite numbers X,Y,Z"
        ))),
    }
}

fn resolve_bias(src: &BiasSource, input: &InputArgs, ctx: &Ctx) -> Result<[f64; 3]> {
    if let Some(b) = &src.bias {
        return parse_bias(b);
    }
    let Some(path) = &src.bias_from else {
        bail!(imucal::Error::Input(
            "give --bias X,Y,Z or --bias-from STILL_FILE".into()
        ));
    };
    let (table, est, _) = estimate(path, input, ctx)?;
    ctx.note(&format!(
        "bias from {} ({} samples): {:.6}, {:.6}, {:.6}",
        table.source, est.samples, est.bias[0], est.bias[1], est.bias[2]
    ));
    Ok(est.bias)
}

#[derive(Serialize)]
struct DriftOut<'a> {
    file: &'a str,
    samples: usize,
    duration_s: f64,
    bias: [f64; 3],
    final_angle: [f64; 3],
    max_abs_angle: [f64; 3],
    drift_rate: [f64; 3],
    unit_rate: &'a str,
    unit_angle: &'a str,
    unit_drift_rate: &'a str,
    output: Option<String>,
}

fn drift(a: DriftCmd, ctx: &Ctx) -> Result<()> {
    let inputs: Vec<&Path> = std::iter::once(a.file.as_path())
        .chain(a.bias.bias_from.as_deref())
        .collect();
    a.plot.check(&inputs, &[("-o", a.output.as_deref())])?;
    let bias = resolve_bias(&a.bias, &a.input, ctx)?;
    let table = read_gyro(&a.file, &a.input, ctx)?;
    let samples = &table.samples;
    let u = units(&a.input, ctx, whole_counts(&table.samples));
    let t = time_base(&table, &a.input, ctx)?;
    let d = gyro::drift(&table.source, samples, t, bias)?;
    a.plot.save(ctx, || {
        let mut fig = imucal::plot::gyro_drift(&imucal::plot::DriftPlot {
            time_s: &d.time_s,
            rate_dps: &d.rate,
            angle_deg: &d.angle,
        })?;
        relabel_units(&mut fig, &u);
        Ok(fig)
    })?;
    if let Some(path) = &a.output {
        let mut f = AtomicFile::create(path)?;
        d.write_csv(&mut f, u.csv_rate, u.csv_angle)
            .map_err(|e| imucal::Error::io(path, e))?;
        f.commit()?;
        ctx.note(&format!(
            "wrote {} rows to {}",
            samples.len(),
            path.display()
        ));
    }
    let out = DriftOut {
        file: &table.source,
        samples: samples.len(),
        duration_s: d.duration_s,
        bias,
        final_angle: d.final_angle,
        max_abs_angle: d.max_abs_angle,
        drift_rate: d.drift_rate_per_h,
        unit_rate: u.rate,
        unit_angle: u.angle,
        unit_drift_rate: u.per_hour,
        output: a.output.as_ref().map(|p| p.display().to_string()),
    };
    ctx.emit(&out, || {
        let mut s = format!(
            "gyro drift of {} ({} samples, {:.1} s = {:.3} h)\n",
            out.file,
            out.samples,
            d.duration_s,
            d.duration_s / 3600.0
        );
        s += &format!(
            "axis  {:>14}  {:>17}  {:>19}  {:>20}\n",
            format!("bias ({})", u.rate),
            format!("final angle ({})", u.angle),
            format!("max abs angle ({})", u.angle),
            format!("drift rate ({})", u.per_hour)
        );
        for (k, name) in ["x", "y", "z"].iter().enumerate() {
            s += &format!(
                "{name:<4}  {:>14.6}  {:>17.4}  {:>19.4}  {:>20.4}\n",
                bias[k], d.final_angle[k], d.max_abs_angle[k], d.drift_rate_per_h[k]
            );
        }
        s
    })
}

fn analyse_turn(
    path: &Path,
    a: &ScaleCmd,
    bias: [f64; 3],
    angle: f64,
    ctx: &Ctx,
) -> Result<(String, Turn, TurnSeries)> {
    let table = read_gyro(path, &a.input, ctx)?;
    let samples = &table.samples;
    let t = time_base(&table, &a.input, ctx)?;
    let turn = gyro::turn_scale(&table.source, samples, t, bias, a.axis, angle)?;
    let series = if a.plot.plot.is_some() {
        let d = gyro::drift(&table.source, samples, t, bias)?;
        let k = a.axis.index();
        TurnSeries {
            label: format!(
                "{} ({angle} deg about {})",
                short_name(&table.source),
                a.axis
            ),
            angle_deg: d.angle.iter().map(|v| v[k]).collect(),
            time_s: d.time_s,
        }
    } else {
        TurnSeries::default()
    };
    if let Some(w) = gyro::scale_factor_warning(turn.scale_factor, Settings::Options) {
        ctx.warn(&format!("{}: {w}", table.source));
    }
    Ok((table.source, turn, series))
}

/// The integrated angle of a turn's axis against time, for the figure.
#[derive(Default)]
struct TurnSeries {
    label: String,
    time_s: Vec<f64>,
    angle_deg: Vec<f64>,
}

/// The file name of a source path, for legends.
fn short_name(source: &str) -> &str {
    Path::new(source)
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or(source)
}

/// Puts the data's units on a gyro figure when they are not deg/s (raw counts).
fn relabel_units(fig: &mut imucal::plot::Figure, u: &Units) {
    if u.rate != "deg/s" {
        relabel_y(fig, "(deg/s)", &format!("({})", u.rate));
        relabel_y(fig, "(deg)", &format!("({})", u.angle));
    }
}

/// Writes the turns' figure when --plot was given: angle against time, target ±|angle|.
fn plot_turns(a: &ScaleCmd, series: &[&TurnSeries], u: &Units, ctx: &Ctx) -> Result<()> {
    a.plot.save(ctx, || {
        let turns: Vec<imucal::plot::Turn> = series
            .iter()
            .map(|s| imucal::plot::Turn {
                label: &s.label,
                axis: a.axis.index(),
                time_s: &s.time_s,
                angle_deg: &s.angle_deg,
            })
            .collect();
        let mut fig = imucal::plot::gyro_turn(&turns, a.angle.abs())?;
        relabel_units(&mut fig, u);
        Ok(fig)
    })
}

#[derive(Serialize)]
struct TurnOut<'a> {
    file: &'a str,
    #[serde(flatten)]
    turn: &'a Turn,
}

#[derive(Serialize)]
struct PairOut<'a> {
    axis: Axis,
    angle: f64,
    peak_angle: [f64; 2],
    scale_factor: f64,
    scale_factor_plus: f64,
    scale_factor_minus: f64,
    plus: TurnOut<'a>,
    minus: TurnOut<'a>,
}

fn turn_text(file: &str, t: &Turn) -> String {
    format!(
        "{file}: turn to {} deg about {} ({}): peak {:.4} deg at {:.2} s, final {:.4} deg; \
         scale factor {:.6}\n",
        t.angle,
        t.axis,
        crate::output::json_name(&t.kind),
        t.peak_angle,
        t.peak_time_s,
        t.final_angle,
        t.scale_factor
    )
}

fn scale(a: ScaleCmd, ctx: &Ctx) -> Result<()> {
    let inputs: Vec<&Path> = a
        .files
        .iter()
        .map(PathBuf::as_path)
        .chain(a.bias.bias_from.as_deref())
        .collect();
    a.plot.check(&inputs, &[])?;
    let u = units(&a.input, ctx, true);
    let bias = resolve_bias(&a.bias, &a.input, ctx)?;
    match &a.files[..] {
        [one] => {
            let (file, turn, series) = analyse_turn(one, &a, bias, a.angle, ctx)?;
            plot_turns(&a, &[&series], &u, ctx)?;
            let out = TurnOut {
                file: &file,
                turn: &turn,
            };
            ctx.emit(&out, || turn_text(&file, &turn))
        }
        [plus, minus] => {
            if a.angle <= 0.0 {
                bail!(imucal::Error::Input(format!(
                    "with two files --angle is the magnitude of the turns (the first to +A, \
                     the second to -A); got {}",
                    a.angle
                )));
            }
            let (fp, tp, sp) = analyse_turn(plus, &a, bias, a.angle, ctx)?;
            let (fm, tm, sm) = analyse_turn(minus, &a, bias, -a.angle, ctx)?;
            let pair = TurnPair::new(tp, tm)?;
            plot_turns(&a, &[&sp, &sm], &u, ctx)?;
            let out = PairOut {
                axis: a.axis,
                angle: a.angle,
                peak_angle: [pair.plus.peak_angle, pair.minus.peak_angle],
                scale_factor: pair.scale_factor,
                scale_factor_plus: pair.plus.scale_factor,
                scale_factor_minus: pair.minus.scale_factor,
                plus: TurnOut {
                    file: &fp,
                    turn: &pair.plus,
                },
                minus: TurnOut {
                    file: &fm,
                    turn: &pair.minus,
                },
            };
            ctx.emit(&out, || {
                format!(
                    "{}{}mean scale factor about {}: {:.6} (plus {:.6}, minus {:.6})\n",
                    turn_text(&fp, &pair.plus),
                    turn_text(&fm, &pair.minus),
                    a.axis,
                    pair.scale_factor,
                    pair.plus.scale_factor,
                    pair.minus.scale_factor
                )
            })
        }
        _ => bail!(imucal::Error::Input(
            "give one turn log, or two (the turn to +A and the turn to -A)".into()
        )),
    }
}
