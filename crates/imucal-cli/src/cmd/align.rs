//! `imucal align`: the rotation between the magnetometer's frame and the accelerometer's.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use imucal::align::{align, AlignOptions, Alignment};
use imucal::calfile::CalibrationFile;
use imucal::core::SensorKind;
use imucal::fit::ellipsoid::{fit_auto, FitOptions};
use imucal::io::{read_path, ColumnSel, Table};

use crate::args::InputArgs;
use crate::output::{shown, Ctx};

/// Align the magnetometer's frame with the accelerometer's: the rotation, the axes it swaps
/// or reverses, the dip angle and the compass heading error before and after
///
/// From a log holding both sensors side by side (a slow tumble, or still poses), imucal finds
/// the rotation R with field_accel = R · field_mag by the invariant that the angle between
/// gravity and the Earth's field is the same in every pose. It reports R as an axis map (the
/// axes reversed or swapped by the mounting, e.g. +x,-y,-z for the ICM-20948's AK09916) and
/// the small residual rotation beyond it, with standard errors in degrees, and the dip.
///
/// Each sensor is calibrated first: by --accel-cal / --mag-cal (calibration files from
/// `imucal fit` or `naive`, or `sim` truth files), else by the default ellipsoid fit of its
/// columns in this log. Samples taken while the board accelerated (norm more than 5 % off)
/// or near iron (field norm more than 10 % off) are left out. Exit code 3 when the poses do
/// not determine the rotation (the board only turned about the vertical, too few samples).
/// See docs/align.md for the model and the figures.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    mut_arg("columns", |a| a.hide(true)),
    mut_arg("scale", |a| a.hide(true)),
    after_help = "Example:\n  imucal sim tumble -n 3000 --mag-axes datasheet --mag-misalignment 0.02,-0.01,0.03 -o t.csv\n  imucal align t.csv --accel-columns ax,ay,az --mag-columns mx,my,mz --profile icm20948\n  imucal align acc.csv --mag-file mag.csv --accel-columns 1,2,3 --mag-columns 1,2,3"
)]
pub struct Args {
    /// Log holding both sensors, one row per sample (`-` for stdin).
    pub file: PathBuf,

    /// The accelerometer's three columns, by 1-based index or header name: `1,2,3`, `ax,ay,az`.
    #[arg(long, value_name = "LIST")]
    pub accel_columns: String,

    /// The magnetometer's three columns (of FILE, or of --mag-file).
    #[arg(long, value_name = "LIST")]
    pub mag_columns: String,

    /// The magnetometer's samples are in this log, row by row with FILE's (two logs written
    /// together, one row per sample in each).
    #[arg(long, value_name = "LOG")]
    pub mag_file: Option<PathBuf>,

    /// The accelerometer's calibration (a calibration or truth file); default: fitted here.
    #[arg(long, value_name = "CAL.json")]
    pub accel_cal: Option<PathBuf>,

    /// The magnetometer's calibration (a calibration or truth file); default: fitted here.
    #[arg(long, value_name = "CAL.json")]
    pub mag_cal: Option<PathBuf>,

    /// Leave out samples whose accelerometer norm is more than this fraction off its median
    /// (the board was accelerating).
    #[arg(long, value_name = "FRACTION", default_value_t = 0.05)]
    pub max_accel_deviation: f64,

    /// Leave out samples whose magnetometer norm is more than this fraction off its median
    /// (a magnetic disturbance).
    #[arg(long, value_name = "FRACTION", default_value_t = 0.10)]
    pub max_mag_deviation: f64,

    /// Write the alignment as JSON (schema imucal-alignment), atomically; `-` for stdout.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,

    #[command(flatten)]
    pub input: InputArgs,
}

/// The JSON written by `-o`.
#[derive(serde::Serialize)]
struct AlignmentFile<'a> {
    schema: &'static str,
    version: u32,
    command: String,
    accel_calibration: String,
    mag_calibration: String,
    #[serde(flatten)]
    alignment: &'a Alignment,
}

/// Calibrated samples of one sensor: through its calibration file, else fitted here.
fn calibrated(
    table: &Table,
    cols: std::ops::Range<usize>,
    cal: Option<&PathBuf>,
    kind: SensorKind,
    ctx: &Ctx,
) -> Result<(Vec<[f64; 3]>, String)> {
    let raw: Vec<[f64; 3]> = (0..table.rows())
        .map(|i| std::array::from_fn(|k| table.columns[cols.start + k][i]))
        .collect();
    let name = kind.name();
    if let Some(path) = cal {
        let file: CalibrationFile = imucal::compare::load(path, Some(kind))?;
        let c = file.calibration().map_err(|e| imucal::Error::CalFile {
            path: path.clone(),
            message: format!("unusable calibration: {e}"),
        })?;
        imucal::apply::check_finite(&c, &raw)?;
        return Ok((
            raw.iter().map(|r| c.apply(*r)).collect(),
            path.display().to_string(),
        ));
    }
    let fit = fit_auto(&raw, &FitOptions::default()).with_context(|| {
        format!("fitting the {name} columns to calibrate them (or give --{name}-cal)")
    })?;
    for w in fit.warnings(false) {
        ctx.warn(&format!("{name} fit: {w}"));
    }
    ctx.note(&format!(
        "{name} calibrated by the default ellipsoid fit of its columns ({} model); give --{name}-cal to use your own",
        fit.model.name()
    ));
    let c = imucal::core::Calibration::new(fit.matrix, fit.offset, 1.0)
        .map_err(|e| imucal::Error::Degenerate(format!("the {name} fit is unusable: {e}")))?;
    Ok((
        raw.iter().map(|r| c.apply(*r)).collect(),
        format!("fitted here ({} model)", fit.model.name()),
    ))
}

/// Runs `imucal align`.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    if args.input.columns.is_some() || args.input.scale.is_some() {
        bail!(imucal::Error::Input(
            "align takes --accel-columns and --mag-columns (not --columns), and each sensor's unit comes from its calibration (not --scale)".into()
        ));
    }
    for (flag, v) in [
        ("--max-accel-deviation", args.max_accel_deviation),
        ("--max-mag-deviation", args.max_mag_deviation),
    ] {
        if !(v.is_finite() && v > 0.0 && v < 1.0) {
            bail!(imucal::Error::Input(format!(
                "{flag} {v}: expected a fraction in (0, 1)"
            )));
        }
    }
    let mut inputs = vec![args.file.as_path()];
    inputs.extend(args.mag_file.as_deref());
    inputs.extend(args.accel_cal.as_deref());
    inputs.extend(args.mag_cal.as_deref());
    if let Some(out) = &args.output {
        imucal::io::check_outputs(&[("-o", out)], &inputs)?;
    }
    let parse = |flag: &str, s: &str| -> Result<Vec<ColumnSel>> {
        let cols = ColumnSel::parse_list(s).map_err(imucal::Error::Input)?;
        if cols.len() != 3 {
            bail!(imucal::Error::Input(format!(
                "{flag} {s:?}: expected three columns (x, y, z), got {}",
                cols.len()
            )));
        }
        Ok(cols)
    };
    let accel_cols = parse("--accel-columns", &args.accel_columns)?;
    let mag_cols = parse("--mag-columns", &args.mag_columns)?;
    let profile = args
        .input
        .profile
        .as_deref()
        .map(imucal::profile::Profile::named)
        .transpose()?;
    // The profile names the data sheet's axes; units come from each sensor's calibration.
    let raw_input = InputArgs {
        profile: None,
        ..args.input.clone()
    };
    let read = |path: &PathBuf, cols: Vec<ColumnSel>| -> Result<Table> {
        let mut opts = raw_input.read_options(None)?;
        opts.columns = Some(cols);
        let table = read_path(path, &opts)?;
        ctx.read_report(&table.source, &table.report);
        Ok(table)
    };
    let (table, mag_table) = match &args.mag_file {
        None => {
            let mut cols = accel_cols;
            cols.extend(mag_cols);
            (read(&args.file, cols)?, None)
        }
        Some(m) => (read(&args.file, accel_cols)?, Some(read(m, mag_cols)?)),
    };
    if let Some(mt) = &mag_table {
        if mt.rows() != table.rows() {
            bail!(imucal::Error::Input(format!(
                "{} has {} rows and {} has {}: --mag-file must hold one row per row of FILE (written together)",
                table.source,
                table.rows(),
                mt.source,
                mt.rows()
            )));
        }
    }
    let (accel, accel_from) = calibrated(
        &table,
        0..3,
        args.accel_cal.as_ref(),
        SensorKind::Accel,
        ctx,
    )?;
    let (mag, mag_from) = match &mag_table {
        None => calibrated(&table, 3..6, args.mag_cal.as_ref(), SensorKind::Mag, ctx)?,
        Some(mt) => calibrated(mt, 0..3, args.mag_cal.as_ref(), SensorKind::Mag, ctx)?,
    };
    let options = AlignOptions {
        max_accel_deviation: args.max_accel_deviation,
        max_mag_deviation: args.max_mag_deviation,
        expected_axes: profile.and_then(|p| p.mag_axes.map(|a| (a, p.name.to_string()))),
        ..AlignOptions::default()
    };
    let a = align(&accel, &mag, &options).with_context(|| {
        format!(
            "aligning the magnetometer of {} with its accelerometer",
            table.source
        )
    })?;
    for w in &a.warnings {
        ctx.warn(&w.to_string());
    }
    if let Some(out) = &args.output {
        let file = AlignmentFile {
            schema: "imucal-alignment",
            version: 1,
            command: crate::args::command_line(),
            accel_calibration: accel_from,
            mag_calibration: mag_from,
            alignment: &a,
        };
        let mut json = serde_json::to_string_pretty(&file)?;
        json.push('\n');
        imucal::io::write_atomic(out, json.as_bytes())?;
        ctx.wrote("alignment", out);
    }
    ctx.emit(&a, || text(&a, &table.source))
}

fn text(a: &Alignment, source: &str) -> String {
    let v = |x: [f64; 3], p: usize| format!("({:.p$}, {:.p$}, {:.p$})", x[0], x[1], x[2]);
    let expected = match (&a.expected_axes, a.axes_match_expected) {
        (Some(e), Some(true)) => format!(" (the data sheet's: {e})"),
        (Some(e), _) => format!(" (the data sheet says {e})"),
        _ => String::new(),
    };
    let mut s = format!(
        "magnetometer aligned onto the accelerometer from {}: {} of {} samples used\n",
        shown(source),
        a.used,
        a.samples
    );
    s += &format!("  axes: accel (x, y, z) = mag ({}){expected}\n", a.axes);
    s += &format!(
        "  residual rotation: {:.3} deg about {} (std {:.3} deg; about x, y, z: {} deg)\n",
        a.residual_angle_deg,
        v(a.residual_axis, 3),
        a.angle_std_deg,
        v(a.rotation_std_deg, 3)
    );
    s += "  rotation, mag -> accel:\n";
    for row in a.rotation {
        s += &format!("    [{:>10.6} {:>10.6} {:>10.6}]\n", row[0], row[1], row[2]);
    }
    s += &format!(
        "  dip: {:.3} +/- {:.3} deg (angle between up and the field {:.3} deg)\n",
        a.dip_deg, a.dip_std_deg, a.up_field_angle_deg
    );
    s += &format!(
        "  scatter of that angle: {:.3} deg unaligned, {:.3} deg with the axes only, {:.3} deg aligned\n",
        a.spread.unaligned_deg, a.spread.axes_only_deg, a.spread.aligned_deg
    );
    s += &format!(
        "  compass heading error: unaligned RMS {:.2} deg (max {:.2}); axes only RMS {:.2} deg (max {:.2}); aligned +/- {:.3} deg (1 SE)\n",
        a.heading.unaligned_rms_deg,
        a.heading.unaligned_max_deg,
        a.heading.axes_only_rms_deg,
        a.heading.axes_only_max_deg,
        a.heading.aligned_std_deg
    );
    s += &format!(
        "  standard errors: {}; {} degrees of freedom\n",
        a.standard_errors, a.degrees_of_freedom
    );
    s
}
