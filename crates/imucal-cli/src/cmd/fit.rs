//! `imucal fit`: 3-D ellipsoid calibration of an accelerometer or magnetometer tumble log.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::ValueEnum;
use imucal::core::{Calibration, SensorKind};
use imucal::fit::coverage::Coverage;
use imucal::fit::ellipsoid::{
    self, AlreadyCalibrated, EllipsoidFit, Field, FieldConstraint, FitOptions, Method, Model,
    Robust, Saturation, TargetTolerance,
};
use imucal::fit::naive::{minmax, OffsetRule};
use imucal::io::counted;
use imucal::profile::Profile;
use imucal::stats::MeanStd;
use imucal::warning::{MotionGate, Warning};
use serde::Serialize;

use crate::args::{command_line, InputArgs, OutputArg};
use crate::cmd::plotarg::PlotArg;
use crate::output::{shown, Ctx};

/// Fit an ellipsoid calibration (offset and matrix) to a tumble log of an accelerometer or
/// magnetometer: the calibrated vector matrix·(x·scale − offset) has magnitude --field.
///
/// Record the log while slowly turning the sensor through every orientation (every axis up
/// and down, or towards and away from the magnetic field).
///
/// Magneto users: `--method linear --prefilter-norm 2 --field <Hm>` reproduces Magneto 1.4.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Examples:\n  imucal fit tumble.csv --sensor accel --profile mpu9250 --columns 1,2,3 -o accel.json\n  imucal fit mag.csv --sensor mag --profile icm20948 --field 47.64 --json\n  imucal fit tumble.csv --sensor accel --profile mpu9250 --plot tumble.png\n  imucal fit hand.csv --sensor accel --profile mpu9250 --columns 1,2,3 --gyro-columns 4,5,6\n  imucal fit drone.csv --sensor mag --profile icm20948 --field 47.64 --field-constraint always\n  imucal fit car.csv --sensor mag --profile icm20948 --field 47.64 --gain-tolerance 2\n  imucal fit spiky.csv --sensor accel --profile mpu9250 --robust cauchy"
)]
pub struct Args {
    /// The tumble log (CSV or other delimited text; `-` for standard input).
    pub file: PathBuf,

    /// Which sensor the log is from (sets the unit and the --profile scale): accel or mag.
    #[arg(long, value_enum)]
    pub sensor: SensorArg,

    /// Calibration model: sphere (offset + one gain), diag (offset + per-axis gains),
    /// full (offset + symmetric matrix: gains, cross-coupling, soft iron), auto (the one of
    /// least Bayesian information criterion among those the data determines).
    #[arg(long, value_enum, default_value_t = ModelArg::Full)]
    pub model: ModelArg,

    /// Fit method: ml (maximum likelihood: orthogonal distance of every sample to the
    /// ellipsoid, started from linear; fits partial coverage and judges it by its standard
    /// errors), radial (Levenberg-Marquardt on the radial residual |M(x-b)|-F), linear
    /// (algebraic, Li & Griffiths, as Magneto), course (the course's iterative method).
    #[arg(long, value_enum, default_value_t = MethodArg::Ml)]
    pub method: MethodArg,

    /// Most iterations of --method course (it stops earlier once converged; at most 100000).
    #[arg(long, value_name = "K", default_value_t = 20)]
    pub iterations: usize,

    /// Robust loss for --method ml (iteratively reweighted): huber or cauchy (for logs with
    /// spikes or bumps; cauchy ignores gross outliers almost entirely).
    #[arg(long, value_enum, value_name = "LOSS")]
    pub robust: Option<RobustArg>,

    /// Keep --method ml's raw estimate: skip the correction of the noise bias (the noise
    /// inflates the fitted ellipsoid by about sigma^2 of the field; matters above 3 % noise).
    #[arg(long)]
    pub no_bias_correction: bool,

    /// Fit only still samples (hand tumbles): drop samples whose centred window of N samples
    /// scatters more than 3 times the quietest tenth of the windows (the sensor's noise).
    #[arg(long, value_name = "N")]
    pub still: Option<usize>,

    /// Gyro gate for hand tumbles of an accelerometer: the log's three gyro columns (names or
    /// 1-based numbers, as --columns, which must then be given too). A sample is fitted only
    /// when the angular rate, less the gyro's bias (the per-axis median of the slower half of
    /// the samples), is at most --gyro-max at it and at the 2 samples either side: the
    /// accelerometer measures gravity alone only while it does not turn.
    #[arg(long, value_name = "LIST")]
    pub gyro_columns: Option<String>,

    /// The gyro gate's largest angular rate, deg/s (a still sensor's gyro noise is about 0.1
    /// deg/s; a hand turning it slowly, 20 to 90 deg/s).
    #[arg(long, value_name = "DEG/S", default_value_t = 5.0)]
    pub gyro_max: f64,

    /// Degrees per second per raw gyro count, for --gyro-columns (default: the --profile's
    /// gyro, e.g. 1/131 for InvenSense parts at +/-250 deg/s; 1 for rates already in deg/s).
    #[arg(long, value_name = "FACTOR")]
    pub gyro_scale: Option<f64>,

    /// Magnitude of a calibrated sample, in output units: `1` (g), `47.64` (µT), or `auto`
    /// (keep the ellipsoid's equal-volume radius, in input units; the matrix gets det = 1).
    /// Default: 1 for an accelerometer read with --profile or --scale, else auto.
    #[arg(long, value_name = "F|auto")]
    pub field: Option<String>,

    /// Use the known --field also as a constraint on the ellipsoid's size, for partial
    /// coverage (a flat vehicle, a cap, a mounted sensor): the raw samples, in the output's
    /// unit by --profile or --scale, are taken to lie on an ellipsoid of equal-volume radius
    /// F (the sensor's mean gain is its nominal one, det matrix = 1). This fixes the scale
    /// along the poorly seen axis that the samples alone leave undetermined; a field (or a
    /// mean gain) 2 % off moves the offset along that axis by about 3 % of the field.
    /// needed: only when the samples alone do not determine the model (a note says so);
    /// always; never. Needs --method ml, a number for --field (or an accelerometer's
    /// default of 1 g) and --profile or --scale. The standard errors of a constrained fit
    /// include how well that radius is known: --gain-tolerance and --field-tolerance.
    #[arg(long, value_enum, value_name = "WHEN", default_value_t = ConstraintArg::Needed)]
    pub field_constraint: ConstraintArg,

    /// For a fit the known field constrained: the 1-sigma uncertainty, in percent, of the
    /// sensor's mean sensitivity against its nominal one (--profile, --scale). Default: the
    /// profile's datasheet initial sensitivity tolerance, its +/- figure taken as 1 sigma
    /// (ICM-20948 accelerometer 0.5, MPU-9250 and MPU-6050 accelerometers 3), else 3 (the
    /// magnetometers' and the BNO055's data sheets give none; --scale).
    #[arg(long, value_name = "PCT")]
    pub gain_tolerance: Option<f64>,

    /// For a fit the known field constrained: the 1-sigma uncertainty, in percent, of the
    /// --field magnitude. Default: 0.25 for an accelerometer (local gravity runs from 9.78 to
    /// 9.83 m/s^2 against 1 g = 9.80665 m/s^2), 1 for a magnetometer (a geomagnetic model's
    /// total intensity is good to about 0.3 % outdoors; indoors steel moves it more).
    #[arg(long, value_name = "PCT")]
    pub field_tolerance: Option<f64>,

    /// Refit after dropping samples whose residual is more than SIGMA standard deviations
    /// from the mean residual (e.g. 3).
    #[arg(long, value_name = "SIGMA")]
    pub reject: Option<f64>,

    /// Magneto's prefilter: before fitting, drop samples whose raw norm differs from the mean
    /// raw norm by more than SIGMA sample standard deviations (Magneto uses 2).
    #[arg(long, value_name = "SIGMA")]
    pub prefilter_norm: Option<f64>,

    /// Full-scale limit in raw counts (LSB): samples with a component at or beyond it are
    /// saturated. Default: the profile's (32767 for 16-bit parts); without a profile, 32767
    /// when every value is an integer count within the 16-bit range.
    #[arg(long, value_name = "LSB")]
    pub saturation: Option<f64>,

    /// Drop saturated samples instead of refusing to fit.
    #[arg(long)]
    pub drop_saturated: bool,

    #[command(flatten)]
    pub input: InputArgs,

    #[command(flatten)]
    pub out: OutputArg,

    #[command(flatten)]
    pub plot: PlotArg,
}

/// `--sensor`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SensorArg {
    /// Accelerometer (output unit g).
    Accel,
    /// Magnetometer (output unit µT, or the input unit with --field auto).
    Mag,
}

/// `--model`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ModelArg {
    /// Offset and one gain.
    Sphere,
    /// Offset and per-axis gains.
    Diag,
    /// Offset and a symmetric 3x3 matrix.
    Full,
    /// The determined model of least BIC.
    Auto,
}

/// `--field-constraint`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ConstraintArg {
    /// Only when the samples alone do not determine the model.
    Needed,
    /// Always (with a known field, --method ml, --profile or --scale).
    Always,
    /// Never: the field only sets the output's scale.
    Never,
}

/// `--robust`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum RobustArg {
    /// Huber's loss (quadratic within 1.345 sigma).
    Huber,
    /// Cauchy's loss (scale 2.385 sigma).
    Cauchy,
}

/// `--method`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum MethodArg {
    /// Maximum likelihood (orthogonal distance).
    Ml,
    /// Levenberg-Marquardt on the radial residual.
    Radial,
    /// Algebraic least squares (Li & Griffiths).
    Linear,
    /// The course's iterative method.
    Course,
}

#[derive(Serialize)]
struct Report {
    file: String,
    sensor: &'static str,
    model: &'static str,
    method: &'static str,
    iterations: usize,
    input_unit: String,
    output_unit: String,
    input_scale: f64,
    matrix: [[f64; 3]; 3],
    offset: [f64; 3],
    field: f64,
    /// The field was given (`--field`), not fitted: it has no standard error.
    field_given: bool,
    samples: usize,
    rejected: usize,
    rejected_saturated: usize,
    rejected_prefilter: usize,
    rejected_residual: usize,
    residual_rms: f64,
    norm_before: MeanStd,
    norm_after: MeanStd,
    offset_std: [f64; 3],
    matrix_std: [[f64; 3]; 3],
    field_std: f64,
    /// The figure determinacy is judged by: the largest relative standard error at the
    /// algebraic sphere fit (refused above `determinacy_limit`).
    determinacy_relative_std: f64,
    determinacy_limit: f64,
    /// The largest relative standard error of this fit's own reported parameters.
    fit_relative_std: f64,
    distance_rms: f64,
    local_noise: Option<f64>,
    typical_noise: f64,
    outliers: usize,
    rejected_motion: usize,
    field_constrained: bool,
    /// The constraint target's tolerance the standard errors include (constrained fits only).
    #[serde(skip_serializing_if = "Option::is_none")]
    target_tolerance: Option<ToleranceReport>,
    coverage: Coverage,
    /// Set when the raw values look already calibrated (the fit is a pure scale within its
    /// standard errors, their length a reference's): the fit is then the identity.
    already_calibrated: Option<AlreadyCalibrated>,
    output: Option<String>,
}

/// The constraint target's relative tolerances (1-sigma fractions) a constrained fit's
/// standard errors include.
#[derive(Serialize)]
struct ToleranceReport {
    /// The sensor's mean sensitivity against its nominal one.
    gain: f64,
    /// The field's magnitude.
    field: f64,
    /// `sqrt(gain^2 + field^2)`.
    relative: f64,
}

/// Keeps the samples whose `keep` flag is set (in order); returns how many were dropped.
fn keep_only<T>(samples: &mut Vec<T>, keep: &[bool]) -> usize {
    let before = samples.len();
    let mut flags = keep.iter();
    samples.retain(|_| flags.next().copied().unwrap_or(false));
    before - samples.len()
}

/// Runs `imucal fit`: read, gate the moving samples, fit, say what the fit rests on, warn,
/// write and print.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    let kind = match args.sensor {
        SensorArg::Accel => SensorKind::Accel,
        SensorArg::Mag => SensorKind::Mag,
    };
    args.plot
        .check(&[&args.file], &[("-o", args.out.output.as_deref())])?;
    let (
        Samples {
            source,
            mut samples,
            rates,
        },
        scale,
    ) = read_samples(&args, kind, ctx)?;
    let rejected_motion = gate_motion(&args, &mut samples, rates.as_deref(), ctx)?;
    let converted = args.input.scale.is_some() || args.input.profile.is_some();
    let opts = fit_options(&args, kind, converted, scale)?;
    let fit = fit_samples(&args, kind, &samples, &opts, &source, ctx)?;
    let (input_unit, output_unit) = units(converted, kind, opts.field);
    let given_field = match opts.field {
        Field::Value(f) => Some(f),
        Field::Auto => None,
    };
    let already_calibrated = fit.already_calibrated(kind, given_field);
    if let Some(a) = &already_calibrated {
        ctx.warn(&a.warning(&input_unit).to_string());
    }
    args.plot.save(ctx, || {
        tumble_figure(&samples, &fit, &input_unit, &output_unit)
    })?;
    if let Some(path) = &args.out.output {
        write_calfile(path, &args.file, kind, &fit, scale, &output_unit)?;
        ctx.wrote("calibration", path);
    }
    let report = Report {
        file: source.clone(),
        sensor: kind.name(),
        model: fit.model.name(),
        method: opts.method.name(),
        iterations: fit.iterations,
        input_unit,
        output_unit,
        input_scale: scale,
        matrix: fit.matrix,
        offset: fit.offset,
        field: fit.field,
        field_given: matches!(opts.field, Field::Value(_)),
        samples: fit.samples,
        rejected: fit.rejected,
        rejected_saturated: fit.rejected_saturated,
        rejected_prefilter: fit.rejected_prefilter,
        rejected_residual: fit.rejected_residual,
        residual_rms: fit.residual_rms,
        norm_before: fit.norm_before,
        norm_after: fit.norm_after,
        offset_std: fit.offset_std,
        matrix_std: fit.matrix_std,
        field_std: fit.field_std,
        determinacy_relative_std: fit.relative_std,
        determinacy_limit: ellipsoid::MAX_RELATIVE_STD,
        fit_relative_std: fit.fit_relative_std,
        distance_rms: fit.distance_rms,
        local_noise: fit.local_noise,
        typical_noise: fit.typical_noise,
        outliers: fit.outliers,
        rejected_motion,
        field_constrained: fit.field_constrained,
        target_tolerance: fit.field_constrained.then_some(ToleranceReport {
            gain: opts.target_tolerance.gain,
            field: opts.target_tolerance.field,
            relative: fit.target_tolerance,
        }),
        coverage: fit.coverage.clone(),
        already_calibrated,
        output: args.out.output.as_ref().map(|p| p.display().to_string()),
    };
    ctx.emit(&report, || text(&report))
}

/// Reads the log's samples (and the gyro's rates with `--gyro-columns`), and the samples'
/// unit per raw count.
fn read_samples(args: &Args, kind: SensorKind, ctx: &Ctx) -> Result<(Samples, f64)> {
    let read = args.input.read_options(Some(kind))?;
    let scale = read.scale;
    let samples = match &args.gyro_columns {
        None => {
            let table = imucal::io::read_path_vec3s(&args.file, &read)?;
            ctx.read_report(&table.source, &table.report);
            Samples {
                source: table.source,
                samples: table.samples,
                rates: None,
            }
        }
        Some(list) => read_with_gyro(args, list, read, kind, ctx)?,
    };
    Ok((samples, scale))
}

/// Fits the model `--model` names (or the one `auto` chooses) to `samples` from `source`,
/// and prints the notes and warnings the library's fit gives.
fn fit_samples(
    args: &Args,
    kind: SensorKind,
    samples: &[[f64; 3]],
    opts: &FitOptions,
    source: &str,
    ctx: &Ctx,
) -> Result<EllipsoidFit> {
    let auto = matches!(args.model, ModelArg::Auto);
    let fit = if auto {
        ellipsoid::fit_auto(samples, opts)
    } else {
        ellipsoid::fit(samples, opts)
    }
    .with_context(|| {
        let name = if auto { "auto" } else { opts.model.name() };
        format!("{}: cannot fit the {name} model", source)
    })?;
    if auto {
        ctx.note(&format!(
            "--model auto chose the {} model (least BIC among the determined models)",
            fit.model.name()
        ));
    }
    if fit.field_constrained {
        ctx.note(&constraint_note(args, kind, opts, &fit));
    }
    for w in fit.warnings(args.reject.is_some() || opts.robust.is_some()) {
        ctx.warn(&w.to_string());
    }
    Ok(fit)
}

/// The unit of the samples and of the calibrated output, in words (`converted`: the samples
/// are in the sensor's unit).
fn units(converted: bool, kind: SensorKind, field: Field) -> (String, String) {
    let input_unit = if converted {
        Profile::unit(kind).to_string()
    } else {
        "LSB".to_string()
    };
    let output_unit = match field {
        Field::Auto => input_unit.clone(),
        Field::Value(_) if converted => Profile::unit(kind).to_string(),
        Field::Value(_) => "field units".to_string(),
    };
    (input_unit, output_unit)
}

/// Drops the samples taken while the sensor moved, by the gyro gate (`rates`, from
/// `--gyro-columns`) and then `--still`, each with its warning; returns how many were dropped.
fn gate_motion(
    args: &Args,
    samples: &mut Vec<[f64; 3]>,
    rates: Option<&[[f64; 3]]>,
    ctx: &Ctx,
) -> Result<usize> {
    let mut dropped = 0;
    let mut drop_moving = |samples: &mut Vec<[f64; 3]>, keep: &[bool], gate: MotionGate| {
        let of = samples.len();
        let n = keep_only(samples, keep);
        dropped += n;
        ctx.warn(
            &Warning::MotionDropped {
                gate,
                dropped: n,
                of,
            }
            .to_string(),
        );
    };
    if let Some(rates) = rates {
        let keep = imucal::fit::still::gyro_still(rates, args.gyro_max)?;
        let max_dps = args.gyro_max;
        drop_moving(samples, &keep, MotionGate::Gyro { max_dps });
    }
    if let Some(window) = args.still {
        let keep = imucal::fit::still::still_samples(samples, window)?;
        drop_moving(samples, &keep, MotionGate::Still { window });
    }
    Ok(dropped)
}

/// `--field` and `--saturation` as `imucal fit` reads them (`live` too): the field a number
/// or `auto` (1 for an accelerometer in g, else auto); the full-scale limit in raw counts, else
/// the profile's, else 16-bit counts. `scale` is the samples' unit per raw count.
pub(crate) fn field_and_saturation(
    field: Option<&str>,
    saturation: Option<f64>,
    profile: Option<&str>,
    kind: SensorKind,
    converted: bool,
    scale: f64,
) -> Result<(Field, Saturation)> {
    let field = match field {
        Some("auto") => Field::Auto,
        Some(s) => Field::Value(imucal::calfile::check_field(
            "--field",
            s.trim().parse::<f64>().map_err(|_| {
                imucal::Error::Input(format!("--field {s:?}: expected a number or `auto`"))
            })?,
        )?),
        None if matches!(kind, SensorKind::Accel) && converted => Field::Value(1.0),
        None => Field::Auto,
    };
    let saturation = match (saturation, profile) {
        (Some(l), _) => Saturation::Limit(l * scale.abs()),
        (None, Some(name)) => Profile::find(name).map_or(Saturation::Unknown, |p| {
            Saturation::Limit(f64::from((1u32 << (p.bits - 1)) - 1) * scale.abs())
        }),
        (None, None) => Saturation::Raw16 { scale },
    };
    Ok((field, saturation))
}

/// The fit's options from the command line; `converted`: the samples are in the sensor's
/// unit (`--profile` or `--scale`), `scale` their unit per raw count.
fn fit_options(args: &Args, kind: SensorKind, converted: bool, scale: f64) -> Result<FitOptions> {
    let (field, saturation) = field_and_saturation(
        args.field.as_deref(),
        args.saturation,
        args.input.profile.as_deref(),
        kind,
        converted,
        scale,
    )?;
    let model = match args.model {
        ModelArg::Sphere => Model::Sphere,
        ModelArg::Diag => Model::Diag,
        ModelArg::Full | ModelArg::Auto => Model::Full,
    };
    let method = match args.method {
        MethodArg::Ml => Method::Ml,
        MethodArg::Radial => Method::Radial,
        MethodArg::Linear => Method::Linear,
        MethodArg::Course => Method::Course(args.iterations),
    };
    let field_constraint = match args.field_constraint {
        ConstraintArg::Never => FieldConstraint::Never,
        ConstraintArg::Always => {
            if !converted || field == Field::Auto || method != Method::Ml {
                bail!(imucal::Error::Input(
                    "--field-constraint always needs a known field (--field F), --method ml \
                     and raw samples in the field's unit (--profile or --scale)"
                        .into()
                ));
            }
            FieldConstraint::Always
        }
        ConstraintArg::Needed if converted => FieldConstraint::WhenNeeded,
        ConstraintArg::Needed => FieldConstraint::Never,
    };
    let profile = args.input.profile.as_deref().and_then(Profile::find);
    let expected = TargetTolerance::expected(kind, profile);
    let percent = |name: &str, v: Option<f64>, default: f64| -> Result<f64> {
        match v {
            None => Ok(default),
            Some(p) if p.is_finite() && (0.0..=100.0).contains(&p) => Ok(p / 100.0),
            Some(p) => bail!(imucal::Error::Input(format!(
                "--{name}-tolerance {p}: expected a percentage from 0 to 100"
            ))),
        }
    };
    let target_tolerance = TargetTolerance {
        gain: percent("gain", args.gain_tolerance, expected.gain)?,
        field: percent("field", args.field_tolerance, expected.field)?,
    };
    let opts = FitOptions {
        field_constraint,
        target_tolerance,
        model,
        method,
        field,
        reject_sigma: args.reject,
        prefilter_norm_sigma: args.prefilter_norm,
        saturation,
        drop_saturated: args.drop_saturated,
        robust: args.robust.map(|r| match r {
            RobustArg::Huber => Robust::Huber,
            RobustArg::Cauchy => Robust::Cauchy,
        }),
        bias_correction: !args.no_bias_correction,
    };
    if opts.robust.is_some() && method != Method::Ml {
        bail!(imucal::Error::Input(
            "--robust applies to --method ml only".into()
        ));
    }
    Ok(opts)
}

/// The note on a fit the known field constrained: why, what it assumes, and where the
/// tolerance its standard errors include came from.
fn constraint_note(args: &Args, kind: SensorKind, opts: &FitOptions, fit: &EllipsoidFit) -> String {
    let (f, u, model) = (fit.field, Profile::unit(kind), fit.model.name());
    let why = if opts.field_constraint == FieldConstraint::Always {
        format!("the known field {f} {u} constrained the {model} model's scale (always)")
    } else {
        format!(
            "the samples alone do not determine the {model} model's scale: the known field \
             {f} {u} constrained it"
        )
    };
    let profile = args.input.profile.as_deref().and_then(Profile::find);
    let gain_from = match (args.gain_tolerance, profile) {
        (Some(_), _) => "--gain-tolerance".to_string(),
        (None, Some(p)) if p.gain_tolerance(kind).is_some() => format!(
            "the {} profile's datasheet sensitivity tolerance taken as 1 sigma; set it with \
             --gain-tolerance",
            p.name
        ),
        (None, _) => "no datasheet figure: assumed; set it with --gain-tolerance".to_string(),
    };
    let field_from = match (args.field_tolerance, kind) {
        (Some(_), _) => "--field-tolerance",
        (None, SensorKind::Accel) => "local gravity against 1 g; set it with --field-tolerance",
        (None, _) => "assumed; set it with --field-tolerance",
    };
    format!(
        "{why} (the raw ellipsoid's equal-volume radius is taken as {f} {u}: the sensor's mean \
         gain as its nominal one; a field or mean gain 2 % off moves the offset along the \
         least seen axis by about 3 % of the field); the standard errors include that \
         radius's uncertainty, {t:.2} % (1 sigma): mean gain {g:.2} % ({gain_from}), field \
         {fl:.2} % ({field_from})",
        t = 100.0 * fit.target_tolerance,
        g = 100.0 * opts.target_tolerance.gain,
        fl = 100.0 * opts.target_tolerance.field,
    )
}

/// A log's samples as read, with the gyro's rates of the same rows when asked for.
struct Samples {
    source: String,
    samples: Vec<[f64; 3]>,
    /// Angular rates, deg/s.
    rates: Option<Vec<[f64; 3]>>,
}

/// The accelerometer's samples (input units) and the gyro's rates (deg/s) of the same rows,
/// read in one pass over the columns `--columns` then `--gyro-columns`.
fn read_with_gyro(
    args: &Args,
    gyro_list: &str,
    mut read: imucal::io::ReadOptions,
    kind: SensorKind,
    ctx: &Ctx,
) -> Result<Samples> {
    let input = imucal::Error::Input;
    if kind != SensorKind::Accel {
        bail!(input(
            "--gyro-columns gates an accelerometer's samples (--sensor accel)".into()
        ));
    }
    let Some(mut columns) = read.columns.take() else {
        bail!(input(
            "--gyro-columns needs --columns for the accelerometer's three columns".into()
        ));
    };
    let gyro = imucal::io::ColumnSel::parse_list(gyro_list).map_err(input)?;
    if columns.len() != 3 || gyro.len() != 3 {
        bail!(input(format!(
            "--columns and --gyro-columns must each name three columns (x, y, z); got {} and {}",
            columns.len(),
            gyro.len()
        )));
    }
    let gyro_scale = match (args.gyro_scale, &args.input.profile) {
        (Some(s), _) => s,
        (None, Some(_)) => args.input.unit_scale(Some(SensorKind::Gyro))?,
        (None, None) => bail!(input(
            "--gyro-columns needs the gyro's unit: --gyro-scale (deg/s per count) or --profile"
                .into()
        )),
    };
    imucal::profile::check_scale("--gyro-scale", gyro_scale)?;
    let accel_scale = read.scale;
    columns.extend(gyro);
    read.columns = Some(columns);
    read.scale = 1.0;
    let table = imucal::io::read_path(&args.file, &read)?;
    ctx.read_report(&table.source, &table.report);
    if table.columns.len() != 6 {
        bail!(input(format!(
            "{}: expected the six columns of --columns and --gyro-columns, read {}",
            table.source,
            table.columns.len()
        )));
    }
    let c = &table.columns;
    let rows = table.rows();
    let pick = |at: usize, k: f64| -> Vec<[f64; 3]> {
        (0..rows)
            .map(|r| [c[at][r] * k, c[at + 1][r] * k, c[at + 2][r] * k])
            .collect()
    };
    Ok(Samples {
        source: table.source.clone(),
        samples: pick(0, accel_scale),
        rates: Some(pick(3, gyro_scale)),
    })
}

/// The tumble figure: raw samples (input units), the least-squares and, for comparison, the
/// naive min/max calibration (output units).
fn tumble_figure(
    samples: &[[f64; 3]],
    fit: &EllipsoidFit,
    input_unit: &str,
    output_unit: &str,
) -> imucal::Result<imucal::plot::Figure> {
    let unusable = |e: imucal::core::CoreError| {
        imucal::Error::Degenerate(format!("the fitted calibration is unusable: {e}"))
    };
    let ls = Calibration::new(fit.matrix, fit.offset, 1.0).map_err(unusable)?;
    let corrected: Vec<[f64; 3]> = samples.iter().map(|s| ls.apply(*s)).collect();
    // The naive calibration sees the samples the fit kept (no saturated spikes or outliers).
    let kept: Vec<[f64; 3]> = samples
        .iter()
        .zip(&fit.kept)
        .filter_map(|(s, keep)| keep.then_some(*s))
        .collect();
    let naive = ellipsoid_naive(&kept, samples, fit.field);
    let unit = if input_unit == output_unit {
        input_unit.to_string()
    } else {
        format!("raw {input_unit}, calibrated {output_unit}")
    };
    imucal::plot::tumble(&imucal::plot::TumblePlot {
        raw: samples,
        naive: naive.as_deref(),
        corrected: &corrected,
        fit: imucal::plot::Ellipsoid {
            center: fit.offset,
            matrix: fit.matrix,
            radius: fit.field,
        },
        unit: &unit,
    })
}

/// `samples` calibrated by the naive min/max method fitted on `fit_on`, to norm `field`, when
/// it applies.
fn ellipsoid_naive(fit_on: &[[f64; 3]], samples: &[[f64; 3]], field: f64) -> Option<Vec<[f64; 3]>> {
    let naive = minmax(fit_on, OffsetRule::Midrange).ok()?;
    let cal = naive.calibration(field, 1.0).ok()?;
    Some(samples.iter().map(|s| cal.apply(*s)).collect())
}

fn write_calfile(
    path: &std::path::Path,
    input: &std::path::Path,
    kind: SensorKind,
    fit: &EllipsoidFit,
    scale: f64,
    output_unit: &str,
) -> Result<()> {
    let mut file = fit.calibration_file(kind, scale, output_unit)?;
    file.provenance.input = Some(input.display().to_string());
    file.provenance.command = command_line();
    file.write(path)?;
    Ok(())
}

fn text(r: &Report) -> String {
    let mut s = format!(
        "{}: {} model, {} method ({} samples, {} rejected)\n",
        shown(&r.file),
        r.model,
        r.method,
        r.samples,
        r.rejected
    );
    s += &format!(
        "calibrated = matrix * (x*{} - offset), |calibrated| = {} {}\n",
        r.input_scale,
        imucal::report::sig(r.field, 6),
        r.output_unit
    );
    s += &format!("offset ({}):\n", r.input_unit);
    s += &format!(
        "  {:>14.6} {:>14.6} {:>14.6}\n  +/- {:.2e} {:.2e} {:.2e} (standard error)\n",
        r.offset[0], r.offset[1], r.offset[2], r.offset_std[0], r.offset_std[1], r.offset_std[2]
    );
    s += &format!("matrix ({} per {}):\n", r.output_unit, r.input_unit);
    for row in &r.matrix {
        s += &format!("  {:>14.8} {:>14.8} {:>14.8}\n", row[0], row[1], row[2]);
    }
    s += &format!(
        "norm before: mean {:.6} std {:.6} {}\nnorm after:  mean {:.6} std {:.6} {}\nresidual rms {:.6} {}\n",
        r.norm_before.mean,
        r.norm_before.std,
        r.input_unit,
        r.norm_after.mean,
        r.norm_after.std,
        r.output_unit,
        r.residual_rms,
        r.output_unit
    );
    let field = if r.field_given {
        format!("{} (given)", imucal::report::sig(r.field, 6))
    } else {
        format!(
            "{} +/- {:.2e}",
            imucal::report::sig(r.field, 6),
            r.field_std
        )
    };
    s += &format!(
        "matrix standard errors: largest {:.2e}; field {field}; largest relative standard \
         error of this fit {:.2} %\n",
        r.matrix_std.iter().flatten().fold(0.0f64, |a, b| a.max(*b)),
        100.0 * r.fit_relative_std,
    );
    s += &format!(
        "determinacy (sphere fit): largest relative standard error {:.2} % (limit {:.0} %)\n",
        100.0 * r.determinacy_relative_std,
        100.0 * r.determinacy_limit
    );
    s += &format!(
        "distance rms (orthogonal) {:.6} {} per axis; {}\n",
        r.distance_rms,
        r.input_unit,
        counted(r.outliers, "outlier")
    );
    s += &match &r.coverage.poses {
        Some(p) => format!(
            "coverage: {} still poses; the farthest direction from every pose is {:.0} deg from \
             the nearest\n",
            p.count, p.largest_gap_deg
        ),
        None => format!(
            "coverage: {} of {} equal-area sphere regions without a sample ({:.0} % gaps)\n",
            r.coverage.empty,
            r.coverage.regions,
            100.0 * r.coverage.gap_share
        ),
    };
    if r.field_constrained {
        let known = r.target_tolerance.as_ref().map_or(0.0, |t| t.relative);
        s += &format!(
            "scale constrained by the known field ({} {}: equal-volume radius of the raw \
             ellipsoid, known to {:.2} % (1 sigma), which the standard errors include)\n",
            imucal::report::sig(r.field, 6),
            r.output_unit,
            100.0 * known
        );
    }
    s
}
