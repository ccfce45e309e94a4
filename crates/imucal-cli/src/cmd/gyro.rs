//! `imucal gyro bias|drift|scale`: the lab's gyroscope workflow.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use imucal::core::SensorKind;
use imucal::gyro::{self, still, Axis, BiasEstimate, Stillness, Turn, TurnPair};
use imucal::io::{read_path, AtomicFile};
use imucal::profile::Profile;
use imucal::warning::Settings;
use serde::Serialize;

use crate::args::InputArgs;
use crate::cmd::plotarg::{relabel_y, PlotArg};
use crate::output::{shown, Ctx};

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

/// Per-axis bias (mean) and noise (standard deviation, N−1) of a still log of three axes
/// (x, y, z) or of one (a single column, or --columns naming one).
///
/// Rates are in deg/s with --profile or --scale (0.0076336 = 1/131 for the MPU-9250 and
/// ICM-20948 at ±250 deg/s), else in raw counts. Leading all-zero rows (sensor start-up) are
/// dropped. Warns when the log does not look still: the rate wanders far more than its
/// sample-to-sample noise, trends over the log, or (with --profile and a time base) is far
/// noisier than the datasheet. The --bias line to paste into gyro drift and gyro scale is
/// printed only for a log judged still.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Example:\n  imucal gyro bias GYRO_DATA.csv --profile mpu9250 --rate 50\n  imucal --json gyro bias GYRO_DATA.csv --scale 0.0076336"
)]
struct BiasCmd {
    /// Still gyro log (x, y, z rate columns, or one column); `-` for standard input.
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
    /// Still gyro log to integrate (x, y, z, or one axis); `-` for standard input.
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
/// reported. A single file may turn to a negative angle: --angle -180. A log of one column
/// is the rate of --axis alone (the course's one-file-per-axis turns); its --bias is one
/// number.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Example:\n  imucal gyro scale plus180.csv minus180.csv --axis z --angle 180 --profile mpu9250 \\\n      --rate 50 --bias-from still.csv\n  imucal gyro scale part6_gyroY90.csv --axis y --angle 90 --scale 0.0076336 --rate 50 \\\n      --bias-from part6_rawgyro.csv\n  imucal gyro scale plus180.csv minus180.csv --axis z --angle 180 --profile mpu9250 \\\n      --rate 50 --bias-from still.csv --plot turns.svg"
)]
struct ScaleCmd {
    /// Turn log (x, y, z rates, or the rate of --axis alone); optionally a second log with the
    /// opposite turn.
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
    /// `imucal gyro bias`; one number for a log of one axis.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    bias: Option<String>,
    /// Still log to measure the bias from (read with the same --columns/--scale/--profile);
    /// for a one-axis turn log, a three-axis still log gives its --axis component.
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

/// A gyro log as read: the rates of its `N` axes (x, y, z, or one axis) and their names.
struct Log<const N: usize> {
    source: String,
    /// The axes' names: `x`, `y`, `z`; a single axis is named by its column (or `--axis`).
    axes: [String; N],
    samples: Vec<[f64; N]>,
    time_s: Option<Vec<f64>>,
    zero_rows_dropped: usize,
}

/// A log of three axes or of one.
enum AnyLog {
    Three(Log<3>),
    One(Log<1>),
}

/// Reads a gyro log: three selected columns (x, y, z) or one (a single axis, as the course's
/// one-file-per-axis logs); any other number is refused, naming the columns.
fn read_gyro(path: &Path, input: &InputArgs, ctx: &Ctx) -> Result<AnyLog> {
    let table = read_path(path, &input.read_options(Some(SensorKind::Gyro))?)?;
    ctx.read_report(&table.source, &table.report);
    let zero_rows_dropped = if table.report.zeros_dropped {
        table.report.leading_zero_rows
    } else {
        0
    };
    match table.columns.len() {
        3 => Ok(AnyLog::Three(Log {
            samples: table.vec3s()?,
            axes: ["x", "y", "z"].map(String::from),
            source: table.source,
            time_s: table.time_s,
            zero_rows_dropped,
        })),
        1 => Ok(AnyLog::One(Log {
            samples: table.columns[0].iter().map(|v| [*v]).collect(),
            axes: [table.names[0].clone()],
            source: table.source,
            time_s: table.time_s,
            zero_rows_dropped,
        })),
        n => bail!(imucal::Error::Input(format!(
            "{}: {n} columns are selected ({}); a gyro log needs three (x, y, z) or one (a \
             single axis); choose them with --columns",
            table.source,
            table.names.join(", ")
        ))),
    }
}

/// The time stamps of a log: from its time column or --rate; an error naming the file
/// when neither was given.
fn time_base<'a, const N: usize>(
    log: &'a Log<N>,
    input: &InputArgs,
    ctx: &Ctx,
) -> Result<&'a [f64]> {
    let Some(t) = log.time_s.as_deref() else {
        bail!(imucal::Error::Input(format!(
            "{}: no time base: the log has no time column selected and no rate was given; \
             add --rate HZ (the lab logs at --rate 50) or --time-column COL",
            log.source
        )));
    };
    gyro::check_time_stamps(&log.source, t)?;
    if let (Some(hz), Some(_)) = (input.rate, &input.time_column) {
        if let Some(w) = gyro::rate_mismatch(t, hz) {
            ctx.warn(&format!("{}: {w}", log.source));
        }
    }
    Ok(t)
}

/// The datasheet's per-sample noise for the chosen profile at the log's rate, if both known.
pub(crate) fn expected_noise<const N: usize>(
    input: &InputArgs,
    est: &BiasEstimate<N>,
) -> Option<f64> {
    let profile = Profile::find(input.profile.as_deref()?)?;
    let duration = est.duration_s.filter(|d| *d > 0.0)?;
    let rate_hz = (est.samples - 1) as f64 / duration;
    Some(still::datasheet_noise(
        profile.gyro_noise_dps_per_rthz,
        rate_hz,
    ))
}

/// The bias of a still log and the judgement whether it was still (its warnings printed).
fn estimate<const N: usize>(
    log: &Log<N>,
    input: &InputArgs,
    ctx: &Ctx,
) -> Result<(BiasEstimate<N>, Stillness<N>)> {
    if let Some(t) = log.time_s.as_deref() {
        gyro::check_time_stamps(&log.source, t)?;
    }
    let est = gyro::estimate_bias(&log.source, &log.samples, log.time_s.as_deref())?;
    let verdict = gyro::check_still_axes(
        &est,
        expected_noise(input, &est),
        log.axes.each_ref().map(String::as_str),
    );
    for w in &verdict.warnings {
        ctx.warn(&format!("{}: {w}", log.source));
    }
    Ok((est, verdict))
}

#[derive(Serialize)]
#[serde(bound(serialize = "[f64; N]: Serialize"))]
pub(crate) struct BiasOut<'a, const N: usize> {
    pub(crate) file: &'a str,
    pub(crate) unit: &'a str,
    pub(crate) axes: &'a [String],
    pub(crate) bias: [f64; N],
    pub(crate) std: [f64; N],
    pub(crate) samples: usize,
    pub(crate) std_error: [f64; N],
    pub(crate) duration_s: Option<f64>,
    pub(crate) trend_change: [f64; N],
    pub(crate) leading_zero_rows_dropped: usize,
    pub(crate) still: &'a Stillness<N>,
    /// The `--bias` option to paste into `gyro drift` / `gyro scale`; `None` when the log was
    /// judged not still (its mean is then no bias).
    pub(crate) bias_option: Option<String>,
}

/// The option for `gyro drift` / `gyro scale`, to the table's six decimals (far below the
/// standard error; `--json` keeps every digit). A log judged not still gives none.
pub(crate) fn bias_option<const N: usize>(
    est: &BiasEstimate<N>,
    verdict: &Stillness<N>,
) -> Option<String> {
    verdict.still.then(|| {
        let v: Vec<String> = est.bias.iter().map(|b| format!("{b:.6}")).collect();
        format!("--bias {}", v.join(","))
    })
}

/// Whether every value of the samples is a whole number (raw counts).
fn whole_counts<const N: usize>(samples: &[[f64; N]]) -> bool {
    samples.iter().flatten().all(|v| v.fract() == 0.0)
}

/// How the header line names a log's axes: nothing for x, y, z; the column for one axis.
fn axes_phrase(axes: &[String]) -> String {
    match axes {
        [one] => format!("one axis, column {one}; "),
        _ => String::new(),
    }
}

fn bias(a: BiasCmd, ctx: &Ctx) -> Result<()> {
    match read_gyro(&a.file, &a.input, ctx)? {
        AnyLog::Three(log) => bias_of(&log, &a, ctx),
        AnyLog::One(log) => bias_of(&log, &a, ctx),
    }
}

fn bias_of<const N: usize>(log: &Log<N>, a: &BiasCmd, ctx: &Ctx) -> Result<()>
where
    [f64; N]: Serialize,
{
    let (est, verdict) = estimate(log, &a.input, ctx)?;
    let u = units(&a.input, ctx, whole_counts(&log.samples));
    if expected_noise(&a.input, &est).is_none() && a.input.profile.is_some() {
        ctx.note("give --rate HZ (or --time-column) to compare the noise with the datasheet");
    }
    let bias_option = bias_option(&est, &verdict);
    let out = BiasOut {
        file: &log.source,
        unit: u.rate,
        axes: &log.axes,
        bias: est.bias,
        std: est.std,
        samples: est.samples,
        std_error: est.std_error,
        duration_s: est.duration_s,
        trend_change: est.trend_change,
        leading_zero_rows_dropped: log.zero_rows_dropped,
        still: &verdict,
        bias_option,
    };
    ctx.emit(&out, || {
        let dur = est
            .duration_s
            .map(|d| format!(", {d:.2} s"))
            .unwrap_or_default();
        let mut s = format!(
            "gyro bias of {} ({}{} samples{dur})\n",
            shown(out.file),
            axes_phrase(&log.axes),
            est.samples
        );
        s += &format!(
            "axis  {:>14}  {:>14}  {:>14}\n",
            format!("bias ({})", u.rate),
            format!("std ({})", u.rate),
            "std error"
        );
        for (k, name) in log.axes.iter().enumerate() {
            s += &format!(
                "{name:<4}  {:>14.6}  {:>14.6}  {:>14.6}\n",
                est.bias[k], est.std[k], est.std_error[k]
            );
        }
        let ratios: Vec<String> = verdict
            .wander_ratio
            .iter()
            .map(|r| format!("{r:.2}"))
            .collect();
        s += &format!(
            "still: {} (wander ratio {}; 1 = white noise)\n",
            if verdict.still {
                "yes"
            } else {
                "NO, see warnings"
            },
            ratios.join(" ")
        );
        match &out.bias_option {
            Some(line) => s += &format!("{line}\n"),
            None => {
                s += "no --bias line: the log is not still (see the warnings), so its mean is \
                      not the gyro's bias; record the board at rest for 10 s or more and run \
                      gyro bias on that log\n"
            }
        }
        s
    })
}

fn parse_bias<const N: usize>(s: &str) -> Result<[f64; N]> {
    let want = if N == 1 {
        "one finite number (the log has one axis)"
    } else {
        "three finite numbers X,Y,Z"
    };
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| imucal::Error::Input(format!("--bias {s:?}: expected {want}")))?;
    match <[f64; N]>::try_from(v.as_slice()) {
        Ok(b) if b.iter().all(|x| x.is_finite()) => Ok(b),
        _ => bail!(imucal::Error::Input(format!(
            "--bias {s:?}: expected {want}"
        ))),
    }
}

/// The bias to subtract from a log of `N` axes: `--bias`, or the mean of `--bias-from`'s
/// still log. A still log of three axes gives a one-axis log the component of `axis` (the
/// turning axis of `gyro scale`).
fn resolve_bias<const N: usize>(
    src: &BiasSource,
    input: &InputArgs,
    axis: Option<Axis>,
    ctx: &Ctx,
) -> Result<[f64; N]> {
    if let Some(b) = &src.bias {
        return parse_bias(b);
    }
    let Some(path) = &src.bias_from else {
        bail!(imucal::Error::Input(
            "give --bias X,Y,Z or --bias-from STILL_FILE".into()
        ));
    };
    let (source, samples, bias): (String, usize, Vec<f64>) = match read_gyro(path, input, ctx)? {
        AnyLog::Three(log) => {
            let est = estimate(&log, input, ctx)?.0;
            (log.source, est.samples, est.bias.to_vec())
        }
        AnyLog::One(log) => {
            let est = estimate(&log, input, ctx)?.0;
            (log.source, est.samples, est.bias.to_vec())
        }
    };
    let picked: Vec<f64> = match (N, bias.len(), axis) {
        (n, m, _) if n == m => bias.clone(),
        (1, 3, Some(ax)) => {
            ctx.note(&format!(
                "the turn log has one axis: its bias is the {ax} component of {source}'s"
            ));
            vec![bias[ax.index()]]
        }
        (n, m, _) => bail!(imucal::Error::Input(format!(
            "--bias-from {source} has {m} ax{} but the log has {n}; give a still log of the \
             same axes, or --bias with {n} number{}",
            if m == 1 { "is" } else { "es" },
            if n == 1 { "" } else { "s" }
        ))),
    };
    let shown: Vec<String> = picked.iter().map(|b| format!("{b:.6}")).collect();
    ctx.note(&format!(
        "bias from {source} ({samples} samples): {}",
        shown.join(", ")
    ));
    Ok(<[f64; N]>::try_from(picked.as_slice()).expect("one bias per axis"))
}

#[derive(Serialize)]
#[serde(bound(serialize = "[f64; N]: Serialize"))]
struct DriftOut<'a, const N: usize> {
    file: &'a str,
    axes: &'a [String],
    samples: usize,
    duration_s: f64,
    bias: [f64; N],
    final_angle: [f64; N],
    max_abs_angle: [f64; N],
    drift_rate: [f64; N],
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
    match read_gyro(&a.file, &a.input, ctx)? {
        AnyLog::Three(log) => drift_of(&log, &a, ctx),
        AnyLog::One(log) => drift_of(&log, &a, ctx),
    }
}

fn drift_of<const N: usize>(log: &Log<N>, a: &DriftCmd, ctx: &Ctx) -> Result<()>
where
    [f64; N]: Serialize,
{
    let bias = resolve_bias::<N>(&a.bias, &a.input, None, ctx)?;
    let samples = &log.samples;
    let u = units(&a.input, ctx, whole_counts(samples));
    let t = time_base(log, &a.input, ctx)?;
    let d = gyro::drift(&log.source, samples, t, bias)?;
    let axes = log.axes.each_ref().map(String::as_str);
    a.plot.save(ctx, || {
        let pad = |v: &[[f64; N]]| -> Vec<[f64; 3]> {
            v.iter()
                .map(|r| std::array::from_fn(|k| r.get(k).copied().unwrap_or(0.0)))
                .collect()
        };
        let mut fig = imucal::plot::gyro_drift(&imucal::plot::DriftPlot {
            time_s: &d.time_s,
            rate_dps: &pad(&d.rate),
            angle_deg: &pad(&d.angle),
        })?;
        if let [one] = &axes[..] {
            keep_one_axis(&mut fig, one);
        }
        relabel_units(&mut fig, &u);
        Ok(fig)
    })?;
    if let Some(path) = &a.output {
        let mut f = AtomicFile::create(path)?;
        d.write_csv_axes(&mut f, axes, u.csv_rate, u.csv_angle)
            .map_err(|e| imucal::Error::io(path, e))?;
        f.commit()?;
        ctx.note(&format!(
            "wrote {} rows to {}",
            samples.len(),
            path.display()
        ));
    }
    let out = DriftOut {
        file: &log.source,
        axes: &log.axes,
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
            "gyro drift of {} ({}{} samples, {:.1} s = {:.3} h)\n",
            shown(out.file),
            axes_phrase(&log.axes),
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
        for (k, name) in log.axes.iter().enumerate() {
            s += &format!(
                "{name:<4}  {:>14.6}  {:>17.4}  {:>19.4}  {:>20.4}\n",
                bias[k], d.final_angle[k], d.max_abs_angle[k], d.drift_rate_per_h[k]
            );
        }
        s
    })
}

/// The drift figure of a single-axis log: the first rate panel, titled with the axis, and
/// the angle panel with its one line (the figure is drawn for three axes).
fn keep_one_axis(fig: &mut imucal::plot::Figure, name: &str) {
    use imucal::plot::Panel;
    let last = fig.panels.len() - 1;
    let mut k = 0;
    fig.panels.retain(|_| {
        k += 1;
        k == 1 || k - 1 == last
    });
    for panel in &mut fig.panels {
        if let Panel::Xy(p) = panel {
            p.series.truncate(1);
            if let Some(s) = p.series.first_mut() {
                s.label = name.to_string();
            }
            if p.title.starts_with("Bias-corrected rate") {
                p.title = format!("Bias-corrected rate, {name}");
            }
        }
    }
}

fn analyse_turn<const N: usize>(
    log: &Log<N>,
    a: &ScaleCmd,
    bias: [f64; N],
    angle: f64,
    ctx: &Ctx,
) -> Result<(Turn<N>, TurnSeries)> {
    let samples = &log.samples;
    let t = time_base(log, &a.input, ctx)?;
    let turn = gyro::turn_scale(&log.source, samples, t, bias, a.axis, angle)?;
    let series = if a.plot.plot.is_some() {
        let d = gyro::drift(&log.source, samples, t, bias)?;
        let k = if N == 1 { 0 } else { a.axis.index() };
        TurnSeries {
            label: format!("{} ({angle} deg about {})", short_name(&log.source), a.axis),
            angle_deg: d.angle.iter().map(|v| v[k]).collect(),
            time_s: d.time_s,
        }
    } else {
        TurnSeries::default()
    };
    if let Some(w) = gyro::scale_factor_warning(turn.scale_factor, Settings::Options) {
        ctx.warn(&format!("{}: {w}", log.source));
    }
    Ok((turn, series))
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
#[serde(bound(serialize = "[f64; N]: Serialize"))]
struct TurnOut<'a, const N: usize> {
    file: &'a str,
    #[serde(flatten)]
    turn: &'a Turn<N>,
}

#[derive(Serialize)]
#[serde(bound(serialize = "[f64; N]: Serialize"))]
struct PairOut<'a, const N: usize> {
    axis: Axis,
    angle: f64,
    peak_angle: [f64; 2],
    scale_factor: f64,
    scale_factor_plus: f64,
    scale_factor_minus: f64,
    plus: TurnOut<'a, N>,
    minus: TurnOut<'a, N>,
}

fn turn_text<const N: usize>(file: &str, t: &Turn<N>) -> String {
    format!(
        "{}: turn to {} deg about {} ({}): peak {:.4} deg at {:.2} s, final {:.4} deg; \
         scale factor {:.6}\n",
        shown(file),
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
    if a.files.len() == 2 && a.angle <= 0.0 {
        bail!(imucal::Error::Input(format!(
            "with two files --angle is the magnitude of the turns (the first to +A, the \
             second to -A); got {}",
            a.angle
        )));
    }
    let logs = a
        .files
        .iter()
        .map(|f| read_gyro(f, &a.input, ctx))
        .collect::<Result<Vec<AnyLog>>>()?;
    let mut three = Vec::new();
    let mut one = Vec::new();
    for log in logs {
        match log {
            AnyLog::Three(l) => three.push(l),
            AnyLog::One(mut l) => {
                // The one axis of a turn log is the turning axis.
                l.axes = [a.axis.to_string()];
                one.push(l)
            }
        }
    }
    match (three.is_empty(), one.is_empty()) {
        (false, true) => scale_of(&three, &a, ctx),
        (true, false) => scale_of(&one, &a, ctx),
        _ => bail!(imucal::Error::Input(format!(
            "{} has three axes and {} one: give the two turns as logs of the same axes",
            three[0].source, one[0].source
        ))),
    }
}

fn scale_of<const N: usize>(logs: &[Log<N>], a: &ScaleCmd, ctx: &Ctx) -> Result<()>
where
    [f64; N]: Serialize,
{
    let u = units(&a.input, ctx, true);
    let bias = resolve_bias::<N>(&a.bias, &a.input, Some(a.axis), ctx)?;
    match logs {
        [one] => {
            let (turn, series) = analyse_turn(one, a, bias, a.angle, ctx)?;
            plot_turns(a, &[&series], &u, ctx)?;
            let out = TurnOut {
                file: &one.source,
                turn: &turn,
            };
            ctx.emit(&out, || turn_text(&one.source, &turn))
        }
        [plus, minus] => {
            let (tp, sp) = analyse_turn(plus, a, bias, a.angle, ctx)?;
            let (tm, sm) = analyse_turn(minus, a, bias, -a.angle, ctx)?;
            let pair = TurnPair::new(tp, tm)?;
            plot_turns(a, &[&sp, &sm], &u, ctx)?;
            let (fp, fm) = (&plus.source, &minus.source);
            let out = PairOut {
                axis: a.axis,
                angle: a.angle,
                peak_angle: [pair.plus.peak_angle, pair.minus.peak_angle],
                scale_factor: pair.scale_factor,
                scale_factor_plus: pair.plus.scale_factor,
                scale_factor_minus: pair.minus.scale_factor,
                plus: TurnOut {
                    file: fp,
                    turn: &pair.plus,
                },
                minus: TurnOut {
                    file: fm,
                    turn: &pair.minus,
                },
            };
            ctx.emit(&out, || {
                format!(
                    "{}{}mean scale factor about {}: {:.6} (plus {:.6}, minus {:.6})\n",
                    turn_text(fp, &pair.plus),
                    turn_text(fm, &pair.minus),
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
