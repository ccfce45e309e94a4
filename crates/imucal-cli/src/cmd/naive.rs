//! `imucal naive`: per-axis scale and null shift, from six static positions or a tumble's
//! min/max.

use std::path::PathBuf;

use anyhow::{bail, Context};
use imucal::calfile::CalibrationFile;
use imucal::core::SensorKind;
use imucal::fit::naive::{
    check_saturated_extremes, minmax, norm_spread_warning, six_position, split_by_sign, NaiveFit,
    OffsetRule, SixPositionOptions,
};
use imucal::fit::naive_still;
use imucal::io::{read_path, read_path_vec3s, ColumnSel, ReadOptions};
use imucal::profile::Profile;
use imucal::stats::{norm_stats, MeanStd};
use serde::Serialize;

use crate::args::{command_line, InputArgs};
use crate::cmd::plotarg::PlotArg;
use crate::output::Ctx;

/// Naive per-axis calibration: scale factor and null shift for each axis, no cross-coupling.
///
/// The calibrated reading is v = field · (x − offset) / scale per axis, with x in input units
/// (raw counts times --scale or the profile's unit per LSB). `imucal fit` also models
/// cross-axis coupling and misalignment; use it when you have a tumble log.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Examples:\n  imucal naive six-position --x accelx.txt --y accely.txt --z accelz.txt --profile bno055 \\\n      --sensor accel\n  imucal naive minmax tumble.csv --columns 1,2,3 --profile mpu9250 --sensor accel -o cal.json"
)]
pub struct Args {
    #[command(subcommand)]
    pub command: NaiveCommand,
}

/// The naive methods.
#[derive(Debug, clap::Subcommand)]
pub enum NaiveCommand {
    /// Six static positions: each axis along (+) and against (−) gravity or the field.
    ///
    /// Per axis: scale = (mean₊ − mean₋)/2, offset (null shift) = (mean₊ + mean₋)/2, in input
    /// units (raw units times --scale). A file with one column is that axis's reading; a file
    /// with three or more columns uses the column of its axis (1st for x, 2nd for y, 3rd for
    /// z) unless --columns names the x, y, z columns. A MATLAB .m file holding several arrays
    /// is given as FILE.m:ARRAY. --x/--y/--z take one file holding both positions of an axis
    /// (one run with the axis up, one with it down): readings are split by sign.
    ///
    /// Each position must be still: one whose readings scatter by more than 5 % of the field
    /// is refused (exit 3), and so are --x/--y/--z files that are the x, y and z columns of
    /// one tumble (calibrate that with imucal fit); one that scatters far more than the
    /// datasheet's noise (--profile, and --rate for the accelerometer) or than the other
    /// positions is warned of.
    #[command(verbatim_doc_comment, mut_arg("columns", |a| a.alias("column")), after_help = "Examples:\n  imucal naive six-position --x-plus xup.csv --x-minus xdown.csv --y-plus yup.csv \\\n      --y-minus ydown.csv --z-plus zup.csv --z-minus zdown.csv --profile bno055 --sensor accel\n  imucal naive six-position --x-plus Accel.m:xpos --x-minus Accel.m:xneg ... -o accel.json\n  imucal naive six-position --x accelx.txt --y accely.txt --z accelz.txt --plot six.png")]
    SixPosition(SixArgs),

    /// Min/max of one tumble log: per axis scale = (max − min)/2, offset = (max + min)/2.
    ///
    /// Min and max are single samples, so one spike moves them: look at the log first
    /// (`imucal inspect`) and prefer `imucal fit` for real calibrations.
    #[command(
        verbatim_doc_comment,
        after_help = "Example:\n  imucal naive minmax tumble.csv --columns 1,2,3 --profile mpu9250 --sensor accel -o cal.json\n  imucal naive minmax tumble.csv --profile mpu9250 --sensor accel --plot minmax.svg"
    )]
    Minmax(MinmaxArgs),
}

/// Options every naive method shares.
#[derive(Debug, clap::Args)]
pub struct Common {
    /// Sensor: accel, gyro or mag (needed for --profile and for -o).
    #[arg(long, value_name = "KIND")]
    pub sensor: Option<String>,

    /// Magnitude a calibrated vector should have, in the output unit (1 for g, or the local
    /// field in µT; 1 normalises a magnetometer).
    #[arg(long, value_name = "F", default_value_t = 1.0)]
    pub field: f64,

    /// Unit of the calibrated output written to the calibration file (default: g for accel,
    /// µT for mag unless --field 1, then `normalised`, deg/s for gyro).
    #[arg(long, value_name = "UNIT")]
    pub output_unit: Option<String>,

    /// Write the calibration file (model six-position or minmax, method naive) here.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,

    #[command(flatten)]
    pub plot: PlotArg,
}

/// Arguments of `imucal naive six-position`.
#[derive(Debug, clap::Args)]
pub struct SixArgs {
    /// Log with the x axis pointing along the field (up, for gravity).
    #[arg(long, value_name = "FILE")]
    pub x_plus: Option<String>,
    /// Log with the x axis pointing against the field (down, for gravity).
    #[arg(long, value_name = "FILE")]
    pub x_minus: Option<String>,
    /// Log with the y axis pointing along the field.
    #[arg(long, value_name = "FILE")]
    pub y_plus: Option<String>,
    /// Log with the y axis pointing against the field.
    #[arg(long, value_name = "FILE")]
    pub y_minus: Option<String>,
    /// Log with the z axis pointing along the field.
    #[arg(long, value_name = "FILE")]
    pub z_plus: Option<String>,
    /// Log with the z axis pointing against the field.
    #[arg(long, value_name = "FILE")]
    pub z_minus: Option<String>,

    /// One log holding both x positions (split by the sign of the reading).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["x_plus", "x_minus"])]
    pub x: Option<String>,
    /// One log holding both y positions.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["y_plus", "y_minus"])]
    pub y: Option<String>,
    /// One log holding both z positions.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["z_plus", "z_minus"])]
    pub z: Option<String>,

    /// Accept + and − means of the same sign (a magnetometer whose hard-iron offset exceeds
    /// the field); for an accelerometer it means the axis was not flipped, an error.
    #[arg(long)]
    pub allow_same_sign: bool,

    #[command(flatten)]
    pub common: Common,

    #[command(flatten)]
    pub input: InputArgs,
}

/// Arguments of `imucal naive minmax`.
#[derive(Debug, clap::Args)]
pub struct MinmaxArgs {
    /// Tumble log (three columns, or choose them with --columns); `-` for stdin.
    pub file: PathBuf,

    /// Null shift: `midrange` ((max + min)/2) or `mean` (the axis mean).
    #[arg(long, default_value = "midrange", value_parser = ["midrange", "mean"])]
    pub offset: String,

    #[command(flatten)]
    pub common: Common,

    #[command(flatten)]
    pub input: InputArgs,
}

#[derive(Serialize)]
struct Report<'a> {
    #[serde(flatten)]
    fit: &'a NaiveFit,
    method: &'static str,
    field: f64,
    input_scale: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    norm_before: Option<MeanStd>,
    #[serde(skip_serializing_if = "Option::is_none")]
    norm_after: Option<MeanStd>,
    #[serde(skip_serializing_if = "Option::is_none")]
    output: Option<String>,
}

/// Runs a naive calibration.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<()> {
    match args.command {
        NaiveCommand::SixPosition(a) => run_six(a, ctx),
        NaiveCommand::Minmax(a) => run_minmax(a, ctx),
    }
}

fn sensor(common: &Common) -> anyhow::Result<Option<SensorKind>> {
    common
        .sensor
        .as_deref()
        .map(|s| {
            SensorKind::from_name(s).ok_or_else(|| {
                imucal::Error::Input(format!("--sensor {s:?} is not one of accel, gyro, mag"))
                    .into()
            })
        })
        .transpose()
}

fn check_field(field: f64) -> anyhow::Result<()> {
    imucal::calfile::check_field("--field", field)?;
    Ok(())
}

/// A position file as given: `PATH`, or `PATH.m:ARRAY` for one array of a MATLAB file.
fn split_spec(spec: &str) -> (PathBuf, Option<String>) {
    let whole = PathBuf::from(spec);
    if whole.exists() {
        return (whole, None);
    }
    if let Some((path, array)) = spec.rsplit_once(':') {
        let p = PathBuf::from(path);
        if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("m")) && !array.is_empty() {
            return (p, Some(array.to_string()));
        }
    }
    (whole, None)
}

/// Reads the values of axis `axis` (0, 1, 2) from one position file.
fn axis_values(
    spec: &str,
    axis: usize,
    base: &ReadOptions,
    columns: Option<&Vec<ColumnSel>>,
    ctx: &Ctx,
) -> anyhow::Result<Vec<f64>> {
    let (path, array) = split_spec(spec);
    let mut opts = base.clone();
    if let Some(a) = array {
        opts.arrays = Some(vec![a]);
    }
    let table = read_path(&path, &opts)?;
    ctx.read_report(&table.source, &table.report);
    let n = table.columns.len();
    let col = match (n, columns) {
        (1, _) => 0,
        (_, Some(sel)) => {
            let mut o = opts.clone();
            o.columns = Some(vec![sel[axis].clone()]);
            return Ok(read_path(&path, &o)?.columns.swap_remove(0));
        }
        (n, None) if n >= 3 => axis,
        (n, None) => bail!(imucal::Error::Input(format!(
            "{}: {n} columns ({}); a position file needs one column, or three or more (x, y, z); choose them with --columns X,Y,Z",
            table.source,
            table.names.join(", ")
        ))),
    };
    Ok(table.columns[col].clone())
}

fn run_six(a: SixArgs, ctx: &Ctx) -> anyhow::Result<()> {
    check_field(a.common.field)?;
    let kind = sensor(&a.common)?;
    // --columns names the axis columns of each position file, read one at a time below.
    let base = ReadOptions {
        columns: None,
        ..a.input.read_options(kind)?
    };
    let given: Vec<PathBuf> = [
        &a.x, &a.y, &a.z, &a.x_plus, &a.x_minus, &a.y_plus, &a.y_minus, &a.z_plus, &a.z_minus,
    ]
    .into_iter()
    .flatten()
    .map(|f| split_spec(f).0)
    .collect();
    a.common.plot.check(
        &given.iter().map(PathBuf::as_path).collect::<Vec<_>>(),
        &[("-o", a.common.output.as_deref())],
    )?;
    let columns = a
        .input
        .columns
        .as_deref()
        .map(|s| ColumnSel::parse_list(s).map_err(imucal::Error::Input))
        .transpose()?;
    if let Some(c) = &columns {
        if c.len() != 3 {
            bail!(imucal::Error::Input(format!(
                "--columns needs three columns (x, y, z), got {}",
                c.len()
            )));
        }
    }
    let names = ["x", "y", "z"];
    let singles = [&a.x, &a.y, &a.z];
    let pluses = [&a.x_plus, &a.y_plus, &a.z_plus];
    let minuses = [&a.x_minus, &a.y_minus, &a.z_minus];
    let mut plus: Vec<Vec<f64>> = Vec::new();
    let mut minus: Vec<Vec<f64>> = Vec::new();
    let mut inputs: Vec<String> = Vec::new();
    let mut whole: Vec<Vec<f64>> = Vec::new();
    for i in 0..3 {
        let ax = names[i];
        if let Some(f) = singles[i] {
            let v = axis_values(f, i, &base, columns.as_ref(), ctx)
                .with_context(|| format!("reading --{ax} {f}"))?;
            let (p, m) = split_by_sign(&v);
            plus.push(p);
            minus.push(m);
            inputs.push(f.clone());
            whole.push(v);
            continue;
        }
        for (list, sign, slot) in [(pluses, "plus", &mut plus), (minuses, "minus", &mut minus)] {
            let Some(f) = list[i] else {
                bail!(imucal::Error::Input(format!(
                    "missing --{ax}-{sign} FILE: six-position needs a log for each of x+, x−, y+, y−, z+, z− (or --{ax} FILE holding both {ax} positions)"
                )));
            };
            let v = axis_values(f, i, &base, columns.as_ref(), ctx)
                .with_context(|| format!("reading --{ax}-{sign} {f}"))?;
            slot.push(v);
            inputs.push(f.clone());
        }
    }
    if let [x, y, z] = &whole[..] {
        let files = [&inputs[0], &inputs[1], &inputs[2]].map(|f| short_name(f));
        naive_still::check_split_tumble(files, [x, y, z])?;
    }
    let noise = datasheet_noise(&a.input, kind);
    let fit = six_position(
        [&plus[0], &plus[1], &plus[2]],
        [&minus[0], &minus[1], &minus[2]],
        SixPositionOptions {
            allow_same_sign: a.allow_same_sign,
            noise,
        },
    )?;
    for w in &fit.warnings {
        ctx.warn(&w.to_string());
    }
    a.common.plot.save(ctx, || {
        let cal = fit.calibration(a.common.field, 1.0).map_err(|e| {
            imucal::Error::Degenerate(format!("the six-position calibration is unusable: {e}"))
        })?;
        let (Some(plus), Some(minus)) = (&fit.plus, &fit.minus) else {
            return Err(imucal::Error::Degenerate(
                "the six-position fit has no position means to plot".into(),
            ));
        };
        // Each position's calibrated mean on its own axis; the other axes were not read
        // from that log in this method and are drawn at 0.
        let mut positions = Vec::new();
        for (i, name) in ["X", "Y", "Z"].iter().enumerate() {
            for (sign, m) in [("+", plus[i].mean), ("−", minus[i].mean)] {
                let mut x = fit.offset;
                x[i] = m;
                let mut v = [0.0; 3];
                v[i] = cal.apply(x)[i];
                positions.push((format!("{sign}{name}"), v));
            }
        }
        naive_figure(
            &fit,
            &a.common,
            kind,
            &a.input,
            &positions,
            "on its own axis",
        )
    })?;
    finish(
        &fit,
        &a.common,
        kind,
        base.scale,
        &inputs.join(", "),
        None,
        ctx,
    )
}

/// A position file's name without its directory, for messages that name the three files.
fn short_name(spec: &str) -> &str {
    std::path::Path::new(spec)
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or(spec)
}

/// The datasheet's noise of one reading in input units, when the profile gives the input
/// units (--profile without --scale) and, for the accelerometer and gyro, --rate is given.
fn datasheet_noise(input: &InputArgs, kind: Option<SensorKind>) -> Option<f64> {
    if input.scale.is_some() {
        return None;
    }
    let profile = Profile::find(input.profile.as_deref()?)?;
    naive_still::datasheet_noise(profile, kind?, input.rate)
}

fn run_minmax(a: MinmaxArgs, ctx: &Ctx) -> anyhow::Result<()> {
    check_field(a.common.field)?;
    a.common
        .plot
        .check(&[&a.file], &[("-o", a.common.output.as_deref())])?;
    let kind = sensor(&a.common)?;
    let opts = a.input.read_options(kind)?;
    let table = read_path_vec3s(&a.file, &opts)?;
    ctx.read_report(&table.source, &table.report);
    let samples = &table.samples;
    let rule = if a.offset == "mean" {
        OffsetRule::Mean
    } else {
        OffsetRule::Midrange
    };
    // Saturated extremes, as `imucal fit` finds saturated samples: the profile's full scale,
    // else a 16-bit sensor's when the values are its raw counts.
    let limit = match a.input.profile.as_deref().and_then(Profile::find) {
        Some(p) => Some(f64::from((1u32 << (p.bits - 1)) - 1) * opts.scale.abs()),
        None => imucal::fit::coverage::raw_16bit_counts(samples, opts.scale)
            .then(|| 32767.0 * opts.scale.abs()),
    };
    if let Some(limit) = limit {
        check_saturated_extremes(samples, limit)
            .with_context(|| format!("min/max of {}", table.source))?;
    }
    let mut fit = minmax(samples, rule).with_context(|| format!("min/max of {}", table.source))?;
    let cal = fit.calibration(a.common.field, 1.0)?;
    let calibrated: Vec<[f64; 3]> = samples.iter().map(|s| cal.apply(*s)).collect();
    a.common.plot.save(ctx, || {
        // The calibrated sample at each axis's maximum and minimum.
        let mut positions = Vec::new();
        for (i, name) in ["X", "Y", "Z"].iter().enumerate() {
            let by_axis = |p: &&[f64; 3], q: &&[f64; 3]| p[i].total_cmp(&q[i]);
            let hi = calibrated.iter().max_by(by_axis);
            let lo = calibrated.iter().min_by(by_axis);
            if let (Some(hi), Some(lo)) = (hi, lo) {
                positions.push((format!("{name} max"), *hi));
                positions.push((format!("{name} min"), *lo));
            }
        }
        naive_figure(
            &fit,
            &a.common,
            kind,
            &a.input,
            &positions,
            "at each axis's extreme",
        )
    })?;
    let (before, after) = (norm_stats(samples), norm_stats(&calibrated));
    if let Some(w) = norm_spread_warning(before, after) {
        ctx.warn(&format!("{}: {w}", table.source));
        fit.warnings.push(w);
    }
    let norms = Some((before, after));
    finish(
        &fit,
        &a.common,
        kind,
        opts.scale,
        &a.file.display().to_string(),
        norms,
        ctx,
    )
}

/// The naive figure: scale and null shift in input units, calibrated `positions` in output
/// units against ±field.
fn naive_figure(
    fit: &NaiveFit,
    common: &Common,
    kind: Option<SensorKind>,
    input: &InputArgs,
    positions: &[(String, [f64; 3])],
    how: &str,
) -> imucal::Result<imucal::plot::Figure> {
    let converted = input.scale.is_some() || input.profile.is_some();
    let in_unit = match kind {
        Some(k) if converted => Profile::unit(k).to_string(),
        None if converted => "input units".to_string(),
        _ => "LSB".to_string(),
    };
    let out_unit = kind.map_or_else(|| "field units".to_string(), |k| output_unit(common, k));
    let scale_unit = if common.field == 1.0 {
        format!("{in_unit} per {out_unit}")
    } else {
        format!("{in_unit} per {} {out_unit}", common.field)
    };
    let named: Vec<(&str, [f64; 3])> = positions.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    let mut fig = imucal::plot::naive(&imucal::plot::NaivePlot {
        scale: fit.scale,
        ideal_scale: None,
        scale_unit: &scale_unit,
        null_shift: fit.offset,
        null_unit: &in_unit,
        positions: &named,
        reference: common.field,
        unit: &out_unit,
    })?;
    fig.title = format!("Naive {} calibration", fit.model);
    if let Some(imucal::plot::Panel::Xy(p)) = fig.panels.get_mut(2) {
        p.title = format!("Calibrated values per position ({how})");
    }
    Ok(fig)
}

fn output_unit(common: &Common, kind: SensorKind) -> String {
    if let Some(u) = &common.output_unit {
        // `uT` as typed is written as `µT`, the one spelling.
        return imucal::export::units::canonical(u);
    }
    match kind {
        SensorKind::Mag if common.field == 1.0 => "normalised".into(),
        k => Profile::unit(k).into(),
    }
}

fn finish(
    fit: &NaiveFit,
    common: &Common,
    kind: Option<SensorKind>,
    input_scale: f64,
    input: &str,
    norms: Option<(MeanStd, MeanStd)>,
    ctx: &Ctx,
) -> anyhow::Result<()> {
    let mut written = None;
    if let Some(out) = &common.output {
        let Some(kind) = kind else {
            bail!(imucal::Error::Input(
                "-o writes a calibration file, which records the sensor: add --sensor accel|gyro|mag".into()
            ));
        };
        let cal = fit.calibration(common.field, input_scale)?;
        let mut file = CalibrationFile::new(
            kind,
            fit.model,
            "naive",
            &cal,
            "LSB",
            &output_unit(common, kind),
            common.field,
        );
        file.quality.samples = Some(if fit.plus.is_some() {
            fit.samples.iter().sum()
        } else {
            fit.samples[0]
        });
        if let Some((before, after)) = norms {
            file.quality.norm_before = Some(before);
            file.quality.norm_after = Some(after);
        }
        file.provenance.input = Some(input.to_string());
        file.provenance.command = command_line();
        file.write(out)?;
        ctx.wrote("calibration", out);
        written = Some(out.display().to_string());
    }
    let report = Report {
        fit,
        method: "naive",
        field: common.field,
        input_scale,
        norm_before: norms.map(|n| n.0),
        norm_after: norms.map(|n| n.1),
        output: written,
    };
    ctx.emit(&report, || text(&report))
}

fn text(r: &Report) -> String {
    let f = r.fit;
    let mut s = format!(
        "naive {} calibration (v = field·(x − offset)/scale per axis, field = {}; input units = raw × {})\n",
        f.model,
        imucal::report::sig(r.field, 6),
        r.input_scale
    );
    s += &format!(
        "  {:<5} {:>14} {:>14} {:>9}\n",
        "axis", "scale", "offset", "samples"
    );
    for (i, ax) in ["x", "y", "z"].iter().enumerate() {
        s += &format!(
            "  {:<5} {:>14.6} {:>14.6} {:>9}\n",
            ax, f.scale[i], f.offset[i], f.samples[i]
        );
    }
    if let (Some(p), Some(m)) = (&f.plus, &f.minus) {
        s += "  positions (mean ± std, N−1):\n";
        for (i, ax) in ["x", "y", "z"].iter().enumerate() {
            s += &format!(
                "    {ax}+ {:.6} ± {:.6}   {ax}− {:.6} ± {:.6}\n",
                p[i].mean, p[i].std, m[i].mean, m[i].std
            );
        }
    }
    if let (Some(b), Some(a)) = (r.norm_before, r.norm_after) {
        let rel = |m: MeanStd| 100.0 * m.std / m.mean;
        s += &format!(
            "  norm before: mean {:.6} std {:.6} ({:.2} % of the mean)\n  norm after:  mean {:.6} std {:.6} ({:.2} % of the mean)\n",
            b.mean, b.std, rel(b), a.mean, a.std, rel(a)
        );
    }
    s
}
