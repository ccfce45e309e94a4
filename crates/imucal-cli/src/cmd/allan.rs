//! `imucal allan`: Allan-family deviations, confidence intervals and noise parameters.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use imucal::allan::kalibr::{self, Sensor};
use imucal::allan::noise::Param;
use imucal::allan::{self as al, InputKind, Kind, NoiseParams, RateUnit, TauGrid};
use imucal::core::SensorKind;
use imucal::Error;
use serde::Serialize;

use crate::args::InputArgs;
use crate::cmd::plotarg::PlotArg;
use crate::output::{shown, Ctx};

/// Allan deviation (and modified, Hadamard, total, time deviations) of a still log, with
/// confidence intervals and the noise parameters a filter needs.
///
/// Each selected column is one axis. Rate samples (gyro deg/s, accelerometer g, or raw counts
/// with --scale/--profile) are integrated to phase; `--input phase` takes phase (angle, clock
/// error) as is. Deviations are in the data's units; tau in seconds. Confidence intervals use
/// the equivalent degrees of freedom for the noise type identified at each tau (lag-1
/// autocorrelation, B1 for short records), as NIST SP 1065 / Stable32.
///
/// Noise parameters (Allan deviations of rate data): quantization Q (slope -1), angle/velocity
/// random walk N (slope -1/2, read at tau = 1 s), bias instability B (minimum / 0.664), rate
/// random walk K (slope +1/2, read at tau = 3 s), rate ramp R (slope +1), each with its unit
/// and the tau range it was read from.
///
/// A rate log is judged still first: a warning names the axis and the test when the mean rate
/// over 1 s blocks jumps far beyond how such jumps scatter elsewhere in the log (motion, a
/// knock, spikes), or follows a straight line far beyond its blocks' scatter (warm-up).
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Examples:\n  imucal allan still_1h.csv --rate 50 --profile mpu9250 --sensor gyro --columns gx,gy,gz\n  imucal allan gyro.csv --rate 100 --sensor gyro --unit rad/s --kalibr imu.yaml\n  imucal allan PHASE.DAT --input phase --rate 1 --kind adev --taus all --json\n  imucal allan still_1h.csv --rate 50 --profile mpu9250 --sensor gyro --plot allan.png"
)]
pub struct Args {
    /// The log (CSV / whitespace columns; `-` for standard input).
    pub file: PathBuf,

    #[command(flatten)]
    pub input: InputArgs,

    /// Deviation: oadev (overlapping Allan, default), adev, mdev, hdev, ohdev, tdev, totdev.
    #[arg(long, default_value = "oadev", value_parser = parse_kind)]
    pub kind: Kind,

    /// What the samples are: `rate` (gyro/accelerometer readings, default) or `phase`
    /// (leading zero rows are then kept: a phase record may start at 0).
    #[arg(long = "input", default_value = "rate", value_parser = parse_input)]
    pub input_kind: InputKind,

    /// Taus: octave (1,2,4.. x tau0), decade (1,2,5,10..), log:N (N log-spaced), all (every
    /// multiple of tau0; slow on long logs), or a list of seconds such as 1,10,100.
    #[arg(long, default_value = "octave", value_parser = TauGrid::parse)]
    pub taus: TauGrid,

    /// Confidence of the intervals (0.683 = +/-1 sigma, Stable32's default; 0.95 ...).
    #[arg(long, default_value_t = 0.683)]
    pub confidence: f64,

    /// Which sensor the columns are: gyro or accel (picks --profile's unit, the default --unit
    /// and the Kalibr field names).
    #[arg(long, value_parser = parse_sensor)]
    pub sensor: Option<SensorKind>,

    /// Unit of the (scaled) samples: deg/s, rad/s, g, m/s^2, or any name. Defaults to deg/s for
    /// --sensor gyro and g for --sensor accel (the profiles' units).
    #[arg(long)]
    pub unit: Option<String>,

    /// Write Kalibr's imu.yaml (noise density, random walk in SI units, update_rate) here.
    #[arg(long, value_name = "FILE")]
    pub kalibr: Option<PathBuf>,

    /// Run the tau grid (e.g. `--taus all`) even when it is estimated to take more than 10
    /// minutes.
    #[arg(long)]
    pub force: bool,

    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,

    #[command(flatten)]
    pub plot: PlotArg,
}

fn parse_kind(s: &str) -> std::result::Result<Kind, String> {
    Kind::parse(s).ok_or_else(|| {
        let names: Vec<&str> = Kind::ALL.iter().map(|k| k.name()).collect();
        format!(
            "unknown deviation {s:?}; expected one of {}",
            names.join(", ")
        )
    })
}

fn parse_input(s: &str) -> std::result::Result<InputKind, String> {
    match s {
        "rate" => Ok(InputKind::Rate),
        "phase" => Ok(InputKind::Phase),
        _ => Err(format!("{s:?}: expected rate or phase")),
    }
}

fn parse_sensor(s: &str) -> std::result::Result<SensorKind, String> {
    match s {
        "gyro" => Ok(SensorKind::Gyro),
        "accel" => Ok(SensorKind::Accel),
        _ => Err(format!("{s:?}: expected gyro or accel")),
    }
}

#[derive(Serialize)]
struct Output<'a> {
    kind: &'static str,
    input: InputKind,
    file: String,
    samples: usize,
    rate_hz: f64,
    tau0: f64,
    unit: &'a str,
    axes: &'a [String],
    tau: &'a [f64],
    m: &'a [usize],
    n: &'a [usize],
    dev: Vec<&'a [f64]>,
    confidence: f64,
    ci_low: Vec<&'a [Option<f64>]>,
    ci_high: Vec<&'a [Option<f64>]>,
    edf: Vec<&'a [Option<f64>]>,
    alpha: Vec<&'a [Option<i32>]>,
    noise: Vec<Option<&'a NoiseParams>>,
    /// Verdicts on the log: a "still" log that moved or trends (rate input only).
    warnings: &'a [imucal::warning::Warning],
}

/// The grid as `--taus` spells it, for messages.
fn grid_name(g: &TauGrid) -> String {
    match g {
        TauGrid::Octave => "octave".into(),
        TauGrid::Decade => "decade".into(),
        TauGrid::Log(n) => format!("log:{n}"),
        TauGrid::All => "all".into(),
        TauGrid::List(v) => format!("with {} listed taus", v.len()),
    }
}

/// Runs `imucal allan`.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    args.plot
        .check(&[&args.file], &[("--kalibr", args.kalibr.as_deref())])?;
    let t_read = Instant::now();
    let mut opts_read = args.input.read_options(args.sensor)?;
    // A phase record may well start at 0; only rate logs have sensor start-up zero rows.
    opts_read.keep_zeros |= args.input_kind == InputKind::Phase;
    // With --rate the time base is tau0 alone: a time vector per sample would double the memory.
    opts_read.rate_hz = None;
    let table = imucal::io::read_path(&args.file, &opts_read)?;
    ctx.read_report(&table.source, &table.report);
    let samples = table.rows();
    let file = table.source.clone();
    let tau0 = match (args.input.rate, &table.time_s) {
        (Some(r), _) => 1.0 / r,
        (None, Some(t)) => al::interval_from_timestamps(&file, t)?,
        (None, None) => bail!(Error::Input(format!(
            "{file}: the sample rate is missing: give --rate HZ (or --time-column)"
        ))),
    };
    ctx.note(&format!(
        "read {samples} samples x {} axes from {file} in {:.3} s",
        table.columns.len(),
        t_read.elapsed().as_secs_f64()
    ));
    let unit = match (&args.unit, args.sensor) {
        (Some(u), _) => RateUnit::parse(u),
        (None, Some(SensorKind::Gyro)) => RateUnit::DegPerS,
        (None, Some(SensorKind::Accel)) => RateUnit::G,
        _ => RateUnit::Other("input units".into()),
    };
    let opts = al::Options {
        kind: args.kind,
        input: args.input_kind,
        tau0,
        grid: args.taus.clone(),
        confidence: args.confidence,
        unit: unit.clone(),
        threads: args.threads,
    };
    let ms = al::plan(samples, &opts)?;
    let axes_n = table.columns.len();
    {
        let cores = if args.threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            args.threads
        };
        let n_phase = samples + usize::from(args.input_kind == InputKind::Rate);
        let est = al::taus::cost_seconds(args.kind, n_phase, &ms) * axes_n as f64 / cores as f64;
        let msg = format!(
            "--taus {} computes {} taus per axis on {samples} samples: about {} on {cores} core(s)",
            grid_name(&args.taus),
            ms.len(),
            human_duration(est)
        );
        if est > 600.0 && !args.force {
            bail!(Error::Input(format!(
                "{msg}; refusing without --force (log:200 gives a smooth curve in a fraction of that)"
            )));
        }
        if est > 10.0 {
            ctx.warn(&msg);
        }
    }
    // A headerless log's columns are c1, c2, c3; a sensor's three axes are x, y, z.
    let names = if args.sensor.is_some() && table.names == ["c1", "c2", "c3"] {
        ["x", "y", "z"].map(String::from).to_vec()
    } else {
        table.names.clone()
    };
    // A rate log is judged still or not before its columns go to the analysis.
    let mut warnings = Vec::new();
    if args.input_kind == InputKind::Rate {
        for (c, name) in table.columns.iter().zip(&names) {
            for w in al::still::check_still(c, tau0, name, unit.name()) {
                ctx.warn(&format!("{file}: {w}"));
                warnings.push(w);
            }
        }
    }
    let bar = if ctx.quiet || ms.len() * axes_n < 8 {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new((ms.len() * axes_n) as u64)
    };
    let t_comp = Instant::now();
    let inc = || bar.inc(1);
    let result = al::analyse(table.columns, &opts, &inc)?;
    bar.finish_and_clear();
    ctx.note(&format!(
        "computed {} {} taus x {axes_n} axes in {:.3} s",
        result.tau.len(),
        args.kind.name(),
        t_comp.elapsed().as_secs_f64()
    ));
    args.plot.save(ctx, || {
        allan_figure(&result, &names, args.kind, unit.name())
    })?;
    if let Some(path) = &args.kalibr {
        let sensor = match args.sensor {
            Some(SensorKind::Gyro) => Sensor::Gyro,
            Some(SensorKind::Accel) => Sensor::Accel,
            _ => bail!(Error::Input(
                "--kalibr needs --sensor gyro or --sensor accel".into()
            )),
        };
        let noise: Vec<NoiseParams> = result.axes.iter().filter_map(|a| a.noise.clone()).collect();
        if noise.len() != result.axes.len() {
            bail!(Error::Input(
                "--kalibr reads the noise from an Allan deviation of rate data: use --kind oadev \
                 (or adev) with --input rate"
                    .into()
            ));
        }
        if path == &args.file {
            bail!(Error::Input(format!(
                "--kalibr {} is the input file; choose another name",
                path.display()
            )));
        }
        let yaml = kalibr::imu_yaml(sensor, &noise, &names, &unit, 1.0 / tau0)?;
        imucal::io::write_atomic(path, yaml.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        ctx.wrote("Kalibr noise model", path);
    }
    let out = Output {
        kind: args.kind.name(),
        input: args.input_kind,
        file: file.clone(),
        samples,
        rate_hz: 1.0 / tau0,
        tau0,
        unit: unit.name(),
        axes: &names,
        tau: &result.tau,
        m: &result.m,
        n: &result.n,
        dev: result.axes.iter().map(|a| a.dev.as_slice()).collect(),
        confidence: result.confidence,
        ci_low: result.axes.iter().map(|a| a.ci_low.as_slice()).collect(),
        ci_high: result.axes.iter().map(|a| a.ci_high.as_slice()).collect(),
        edf: result.axes.iter().map(|a| a.edf.as_slice()).collect(),
        alpha: result.axes.iter().map(|a| a.alpha.as_slice()).collect(),
        noise: result.axes.iter().map(|a| a.noise.as_ref()).collect(),
        warnings: &warnings,
    };
    ctx.emit(&out, || text(&out))
}

/// The Allan figure of the library ([`imucal::plot::allan_of`]) titled with the deviation
/// kind and the confidence level.
fn allan_figure(
    r: &al::AllanResult,
    names: &[String],
    kind: Kind,
    unit: &str,
) -> imucal::Result<imucal::plot::Figure> {
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut fig = imucal::plot::allan_of(r, &names, unit)?;
    fig.title = format!(
        "{} ({:.1}% intervals)",
        kind_title(kind),
        100.0 * r.confidence
    );
    Ok(fig)
}

fn kind_title(kind: Kind) -> String {
    match kind.name() {
        "oadev" => "Overlapping Allan deviation".into(),
        "adev" => "Allan deviation".into(),
        "mdev" => "Modified Allan deviation".into(),
        "hdev" => "Hadamard deviation".into(),
        "ohdev" => "Overlapping Hadamard deviation".into(),
        "tdev" => "Time deviation".into(),
        "totdev" => "Total deviation".into(),
        other => other.to_string(),
    }
}

fn human_duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.4e}"))
}

fn param_line(name: &str, p: Option<&Param>) -> String {
    let Some(p) = p else {
        return format!("  {name:<18} not seen on this curve\n");
    };
    let alt = match (p.value_alt, &p.unit_alt) {
        (Some(v), Some(u)) => format!(" = {v:.4e} {u}"),
        _ => String::new(),
    };
    let how = match p.estimate {
        al::noise::Estimate::Fit => "",
        al::noise::Estimate::UpperBound => " (upper bound)",
    };
    format!(
        "  {name:<18} {:.4e} {}{alt}{how}  [tau {}..{} s]\n",
        p.value, p.unit, p.tau_min, p.tau_max
    )
}

fn text(o: &Output) -> String {
    let mut s = format!(
        "{} of {} ({} samples at {} Hz, {} input, unit {}), {:.1}% intervals\n",
        o.kind,
        shown(&o.file),
        o.samples,
        o.rate_hz,
        match o.input {
            InputKind::Rate => "rate",
            InputKind::Phase => "phase",
        },
        o.unit,
        100.0 * o.confidence
    );
    for (a, name) in o.axes.iter().enumerate() {
        s += &format!(
            "\naxis {name}\n{:>12} {:>10} {:>5} {:>12} {:>12} {:>12}\n",
            "tau_s", "n", "alpha", "ci_low", "dev", "ci_high"
        );
        for i in 0..o.tau.len() {
            s += &format!(
                "{:>12.4e} {:>10} {:>5} {:>12} {:>12.4e} {:>12}\n",
                o.tau[i],
                o.n[i],
                o.alpha[a][i].map_or("-".into(), |v| v.to_string()),
                opt(o.ci_low[a][i]),
                o.dev[a][i],
                opt(o.ci_high[a][i]),
            );
        }
        if let Some(n) = o.noise[a] {
            s += "noise parameters:\n";
            s += &param_line("quantization Q", n.quantization.as_ref());
            s += &param_line("random walk N", n.arw.as_ref());
            s += &param_line("bias instability B", n.bias_instability.as_ref());
            s += &param_line("rate random walk K", n.rrw.as_ref());
            s += &param_line("rate ramp R", n.rate_ramp.as_ref());
        }
    }
    s
}
