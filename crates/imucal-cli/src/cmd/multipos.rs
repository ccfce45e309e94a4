//! `imucal multipos`: accelerometer and gyroscope calibrated together from still poses and
//! the turns between them (Tedaldi et al., ICRA 2014; imu_tk).

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use imucal::calfile::CalibrationFile;
use imucal::core::mat3;
use imucal::core::{Calibration, SensorKind};
use imucal::io::{read_path, ColumnSel, ReadOptions};
use imucal::multipos::{self, BiasMode, Logs, Multipos, Options};
use serde::Serialize;

use crate::args::command_line;
use crate::cmd::plotarg::PlotArg;
use crate::output::Ctx;

/// Multi-position calibration of an accelerometer and a gyroscope together (imu_tk's method).
///
/// Hold the IMU still for the first --init-still seconds, then in 30 to 50 orientations for a
/// few seconds each, turning it by hand between them. The still intervals are found on the
/// accelerometer (variance over --window samples below a multiple of the initial period's;
/// the multiple is swept from 2 to 10 and the best accelerometer fit kept). Then
///   accelerometer  a = T K (raw - b)  (T upper triangular, K diagonal): |a| = g in every pose;
///   gyroscope      w = T K (raw - b)  (b from the first still interval, T full, K diagonal):
///                  integrating w over each turn carries one pose's gravity onto the next's.
/// Raw counts in, calibration files out: matrix = T K, offset = b (LSB), with T, K, b and
/// their standard errors kept. Units: g and deg/s, or m/s^2 (--gravity) and rad/s with --si.
///
/// Logs: two files (accelerometer, gyroscope) on one time base, or one file with
/// --acc-columns and --gyro-columns. Time from --time-column or --rate.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Examples:\n  imucal multipos xsens_acc.txt xsens_gyro.txt --time-column 1 --columns 2,3,4 \\\n      --init-still 50 --si --gravity 9.81744 -o cal\n  imucal multipos session.csv --acc-columns ax,ay,az --gyro-columns gx,gy,gz \\\n      --time-column t_s --plot mp.svg"
)]
pub struct Args {
    /// Accelerometer log, or one log holding both sensors.
    acc: PathBuf,
    /// Gyroscope log (same time base as the accelerometer's).
    gyro: Option<PathBuf>,

    /// Data columns of each of the two logs (index or name), e.g. `2,3,4`.
    #[arg(long, value_name = "LIST")]
    columns: Option<String>,
    /// Accelerometer columns (one log with both sensors, or the accelerometer log).
    #[arg(long, value_name = "LIST")]
    acc_columns: Option<String>,
    /// Gyroscope columns.
    #[arg(long, value_name = "LIST")]
    gyro_columns: Option<String>,
    /// Column holding time stamps (index or name).
    #[arg(long, value_name = "COL")]
    time_column: Option<String>,
    /// Seconds per unit of the time column (0.001 for milliseconds).
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    time_scale: f64,
    /// Sample rate in Hz when the logs have no time column.
    #[arg(long, value_name = "HZ")]
    rate: Option<f64>,

    /// The initial still period, seconds: its variance is the threshold's unit.
    #[arg(long, value_name = "S", default_value_t = 30.0)]
    init_still: f64,
    /// Shortest still interval kept, seconds.
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    min_still: f64,
    /// Variance window, samples (odd, at least 11).
    #[arg(long, value_name = "N", default_value_t = 101)]
    window: usize,
    /// One threshold multiplier instead of the sweep 2, 3, ..., 10.
    #[arg(long, value_name = "X")]
    multiplier: Option<f64>,
    /// Still intervals by hand instead of detection, seconds: `START:END,START:END,...`.
    #[arg(long, value_name = "LIST")]
    still: Option<String>,
    /// Gyroscope bias: mean over the first still interval, over all of them, or fitted.
    #[arg(long, value_name = "first|all|fit", default_value = "first", value_parser = parse_bias)]
    gyro_bias: BiasMode,
    /// Output in m/s^2 and rad/s (imu_tk's units) instead of g and deg/s.
    #[arg(long)]
    si: bool,
    /// Local gravity, m/s^2 (with --si; the g output is normalised to 1).
    #[arg(long, value_name = "M/S2", default_value_t = 9.80665)]
    gravity: f64,
    /// Fail on any line that is not data, instead of skipping it.
    #[arg(long)]
    strict: bool,
    /// Read only the lines of this record kind, from logs that print one line per sensor or
    /// message (`Accel: x= ...`, `$VNYMR,...`): the label starting its lines (both logs).
    #[arg(long, value_name = "LABEL")]
    record: Option<String>,
    /// The sensor's profile (e.g. mpu9250), for the gyroscope's full scale in raw counts:
    /// samples at it inside a turn are clipped (without one, a run of equal values at an
    /// axis's extreme counts as clipped).
    #[arg(long, value_name = "NAME")]
    profile: Option<String>,

    /// Write accel.json and gyro.json (calibration files) into this directory.
    #[arg(short, long, value_name = "DIR")]
    output: Option<PathBuf>,
    #[command(flatten)]
    plot: PlotArg,
}

fn parse_bias(s: &str) -> std::result::Result<BiasMode, String> {
    BiasMode::from_name(s).ok_or_else(|| format!("expected first, all or fit, got {s:?}"))
}

/// Parses `START:END,START:END`.
fn parse_still(s: &str) -> Result<Vec<[f64; 2]>> {
    s.split(',')
        .map(|p| {
            let (a, b) = p.split_once(':').ok_or_else(|| {
                imucal::Error::Input(format!(
                    "--still: {p:?} is not START:END in seconds (e.g. 0:30,35.5:39)"
                ))
            })?;
            let num = |x: &str| {
                x.trim().parse::<f64>().map_err(|e| {
                    imucal::Error::Input(format!("--still: {x:?} is not a number of seconds: {e}"))
                })
            };
            Ok([num(a)?, num(b)?])
        })
        .collect()
}

struct Read {
    acc: Vec<[f64; 3]>,
    acc_t: Vec<f64>,
    gyro: Vec<[f64; 3]>,
    gyro_t: Vec<f64>,
}

fn options(a: &Args, columns: Option<&str>) -> Result<ReadOptions> {
    let parse = |s: &str| ColumnSel::parse_list(s).map_err(imucal::Error::Input);
    if let Some(r) = a.rate {
        if !(r.is_finite() && r > 0.0) {
            bail!(imucal::Error::Input(format!(
                "--rate {r} must be a positive number of Hz"
            )));
        }
    }
    if a.time_column.is_none() && a.rate.is_none() {
        bail!(imucal::Error::Input(
            "give --time-column COL (the logs' time stamps) or --rate HZ: the gyroscope is \
             integrated over time"
                .into()
        ));
    }
    Ok(ReadOptions {
        columns: columns.map(parse).transpose()?,
        arrays: None,
        scale: 1.0,
        time_column: a
            .time_column
            .as_deref()
            .map(|s| ColumnSel::parse(s).map_err(imucal::Error::Input))
            .transpose()?,
        time_scale: a.time_scale,
        rate_hz: a.rate,
        keep_zeros: true,
        strict: a.strict,
        record: a.record.clone(),
        sensor: None,
    })
}

fn split3(table: &imucal::io::Table, at: usize) -> Vec<[f64; 3]> {
    let c = &table.columns;
    (0..table.rows())
        .map(|i| [c[at][i], c[at + 1][i], c[at + 2][i]])
        .collect()
}

fn read(a: &Args, ctx: &Ctx) -> Result<Read> {
    let reported = |t: &imucal::io::Table| {
        ctx.read_report(&t.source, &t.report);
    };
    let times = |t: &imucal::io::Table| -> Result<Vec<f64>> {
        let ts = t.time_s.clone().unwrap_or_default();
        imucal::gyro::check_time_stamps(&t.source, &ts)?;
        Ok(ts)
    };
    let three = |t: &imucal::io::Table, what: &str| -> Result<()> {
        if t.names.len() != 3 {
            bail!(imucal::Error::Input(format!(
                "{}: expected 3 {what} columns but {} are selected ({}); choose them with \
                 --columns or --{what}-columns",
                t.source,
                t.names.len(),
                t.names.join(", ")
            )));
        }
        Ok(())
    };
    match &a.gyro {
        None => {
            let (Some(ac), Some(gc)) = (&a.acc_columns, &a.gyro_columns) else {
                bail!(imucal::Error::Input(
                    "one log: give --acc-columns and --gyro-columns (e.g. ax,ay,az and \
                     gx,gy,gz), or two logs ACC GYRO"
                        .into()
                ));
            };
            let t = read_path(&a.acc, &options(a, Some(&format!("{ac},{gc}")))?)?;
            reported(&t);
            if t.names.len() != 6 {
                bail!(imucal::Error::Input(format!(
                    "{}: --acc-columns and --gyro-columns must name 3 columns each ({} given)",
                    t.source,
                    t.names.len()
                )));
            }
            let ts = times(&t)?;
            Ok(Read {
                acc: split3(&t, 0),
                gyro: split3(&t, 3),
                acc_t: ts.clone(),
                gyro_t: ts,
            })
        }
        Some(g) => {
            let cols = |own: &Option<String>| own.clone().or_else(|| a.columns.clone());
            let ta = read_path(&a.acc, &options(a, cols(&a.acc_columns).as_deref())?)?;
            reported(&ta);
            three(&ta, "acc")?;
            let tg = read_path(g, &options(a, cols(&a.gyro_columns).as_deref())?)?;
            reported(&tg);
            three(&tg, "gyro")?;
            Ok(Read {
                acc: split3(&ta, 0),
                acc_t: times(&ta)?,
                gyro: split3(&tg, 0),
                gyro_t: times(&tg)?,
            })
        }
    }
}

/// One sensor's result in the units written.
#[derive(Debug, Serialize)]
struct SensorOut {
    unit: String,
    /// The unit of the raw values (and of `bias_lsb`): `LSB` for raw counts, else the
    /// physical unit the fitted scale shows they were already in.
    input_unit: String,
    /// `T`, row-major.
    misalignment_t: [[f64; 3]; 3],
    misalignment_t_se: [[f64; 3]; 3],
    /// Diagonal of `K`, unit per LSB.
    scale_k: [f64; 3],
    scale_k_se: [f64; 3],
    /// `1/K`, LSB per unit.
    lsb_per_unit: [f64; 3],
    bias_lsb: [f64; 3],
    bias_lsb_se: Option<[f64; 3]>,
    /// `T K`, the calibration file's matrix.
    matrix: [[f64; 3]; 3],
    residual_rms: f64,
    residual_unit: String,
}

#[derive(Debug, Serialize)]
struct Out<'a> {
    accel: SensorOut,
    gyro: SensorOut,
    /// The fit in full: poses, motions, sweep, parameters in the fit's units (gyro rad/s).
    fit: &'a Multipos,
    files: Vec<String>,
    /// The verdicts on the data (as printed after `warning:`).
    warnings: Vec<imucal::warning::Warning>,
}

fn sensor_outputs(r: &Multipos, si: bool) -> (SensorOut, SensorOut) {
    let a = &r.accel;
    let t_se = [
        [0.0, a.t_se[0], a.t_se[1]],
        [0.0, 0.0, a.t_se[2]],
        [0.0, 0.0, 0.0],
    ];
    let acc_unit = if si { "m/s^2" } else { "g" };
    let acc_in = multipos::input_unit(a.k, acc_unit, &multipos::ACCEL_UNITS).unwrap_or("LSB");
    let acc = SensorOut {
        unit: acc_unit.into(),
        input_unit: acc_in.into(),
        misalignment_t: a.t,
        misalignment_t_se: t_se,
        scale_k: a.k,
        scale_k_se: a.k_se,
        lsb_per_unit: a.k.map(|k| 1.0 / k),
        bias_lsb: a.b,
        bias_lsb_se: Some(a.b_se),
        matrix: a.matrix(),
        residual_rms: a.residual_rms,
        residual_unit: if si { "m/s^2" } else { "g" }.into(),
    };
    let g = &r.gyro;
    let f = if si {
        1.0
    } else {
        180.0 / std::f64::consts::PI
    };
    let k = g.k.map(|k| k * f);
    let gyro_unit = if si { "rad/s" } else { "deg/s" };
    let gyro_in = multipos::input_unit(k, gyro_unit, &multipos::GYRO_UNITS).unwrap_or("LSB");
    let gyro = SensorOut {
        unit: gyro_unit.into(),
        input_unit: gyro_in.into(),
        misalignment_t: g.t,
        misalignment_t_se: g.t_se,
        scale_k: k,
        scale_k_se: g.k_se.map(|s| s * f),
        lsb_per_unit: k.map(|k| 1.0 / k),
        bias_lsb: g.b,
        bias_lsb_se: g.b_se,
        matrix: g.matrix().map(|row| row.map(|v| v * f)),
        residual_rms: g.residual_rms,
        residual_unit: "rad (gravity direction)".into(),
    };
    (acc, gyro)
}

fn file_for(
    kind: SensorKind,
    s: &SensorOut,
    field: f64,
    rms: f64,
    samples: usize,
    input: &str,
) -> Result<CalibrationFile> {
    let cal = Calibration::new(s.matrix, s.bias_lsb, 1.0).map_err(|e| {
        imucal::Error::Degenerate(format!("the {kind} calibration is unusable: {e}"))
    })?;
    let mut f = CalibrationFile::new(
        kind,
        "multipos",
        "imu_tk-lm",
        &cal,
        &s.input_unit,
        &s.unit,
        field,
    );
    f.quality.samples = Some(samples);
    f.quality.residual_rms = Some(rms);
    f.quality.offset_std = s.bias_lsb_se;
    let mut put = |k: &str, v: serde_json::Value| {
        f.quality.extra.insert(k.into(), v);
    };
    put("model_formula", "matrix = T K; v = T K (raw - b)".into());
    put("misalignment_T", serde_json::json!(s.misalignment_t));
    put("misalignment_T_std", serde_json::json!(s.misalignment_t_se));
    put("scale_K", serde_json::json!(s.scale_k));
    put("scale_K_std", serde_json::json!(s.scale_k_se));
    put("bias_b_lsb", serde_json::json!(s.bias_lsb));
    f.provenance.input = Some(input.into());
    f.provenance.command = command_line();
    Ok(f)
}

/// The files `-o DIR` holds: the accelerometer's and the gyroscope's calibration.
const FILES: [&str; 2] = ["accel.json", "gyro.json"];

fn write_files(dir: &Path, acc: CalibrationFile, gyro: CalibrationFile) -> Result<Vec<String>> {
    std::fs::create_dir_all(dir).map_err(|e| imucal::Error::io(dir, e))?;
    let mut out = Vec::new();
    for (name, f) in FILES.into_iter().zip([acc, gyro]) {
        let p = dir.join(name);
        f.write(&p)?;
        out.push(p.display().to_string());
    }
    Ok(out)
}

fn mat(m: &[[f64; 3]; 3], se: &[[f64; 3]; 3]) -> String {
    m.iter()
        .zip(se)
        .map(|(row, s)| {
            row.iter()
                .zip(s)
                .map(|(v, e)| {
                    if *e > 0.0 {
                        format!("{v:>10.6} ± {e:<9.2e}")
                    } else {
                        format!("{v:>10.6}            ")
                    }
                })
                .collect::<Vec<_>>()
                .join(" ")
        })
        .map(|r| format!("    {r}\n"))
        .collect()
}

fn human(o: &Out) -> String {
    let r = o.fit;
    let mut s = String::new();
    match (r.multiplier, r.threshold) {
        (Some(m), Some(t)) => {
            s += &format!(
            "still intervals: {} (threshold {m} x initial variance = {} {}^2, window {} samples)\n",
            r.poses.len(),
            if o.accel.input_unit == "LSB" {
                format!("{t:.4}")
            } else {
                format!("{t:.4e}")
            },
            o.accel.input_unit,
            r.window
        )
        }
        _ => s += &format!("still intervals: {} (given by hand)\n", r.poses.len()),
    }
    for t in &r.sweep {
        s += &format!(
            "  multiplier {:>4}: {:>3} intervals, {}\n",
            t.multiplier,
            t.poses,
            match (t.sigma, &t.refused) {
                (Some(sig), _) => format!("residual sd {sig:.3e}"),
                (None, Some(_)) => "refused".into(),
                _ => "no spare degree of freedom".into(),
            }
        );
    }
    for (name, x) in [("accelerometer", &o.accel), ("gyroscope", &o.gyro)] {
        s += &format!("{name} ({} = T K (raw - b)):\n  T =\n", x.unit);
        s += &mat(&x.misalignment_t, &x.misalignment_t_se);
        let input = &x.input_unit;
        s += &if input == "LSB" {
            "  K (unit/LSB)  1/K (LSB/unit)  b (LSB):\n".to_string()
        } else {
            format!("  K ({} per {input})  1/K  b ({input}):\n", x.unit)
        };
        for i in 0..3 {
            let b = match x.bias_lsb_se {
                Some(e) if input == "LSB" => format!("{:.2} ± {:.2}", x.bias_lsb[i], e[i]),
                Some(e) => format!("{} ± {:.2e}", imucal::report::sig(x.bias_lsb[i], 4), e[i]),
                None => imucal::report::sig(x.bias_lsb[i], 4),
            };
            s += &format!(
                "    {:.6e} ± {:.1e}   {:>10.3}   {b}\n",
                x.scale_k[i], x.scale_k_se[i], x.lsb_per_unit[i]
            );
        }
        s += &format!(
            "  residual rms {:.3e} {}\n",
            x.residual_rms, x.residual_unit
        );
    }
    let worst = r.motions.iter().map(|m| m.residual_deg).fold(0.0, f64::max);
    s += &format!(
        "gyro bias: {}; {} motions, worst gravity-direction residual {worst:.3} deg\n",
        crate::output::json_name(&r.gyro_bias_mode),
        r.motions.len()
    );
    s
}

/// Runs `imucal multipos`.
pub fn run(a: Args, ctx: &Ctx) -> Result<()> {
    let mut inputs: Vec<&Path> = vec![&a.acc];
    if let Some(g) = &a.gyro {
        inputs.push(g);
    }
    // The files inside -o DIR are checked against the inputs when DIR exists; a DIR that
    // does not exist yet is made, and holds no input.
    let written: Vec<PathBuf> = match &a.output {
        Some(dir) => {
            imucal::io::check_output_dir("-o", dir)?;
            if dir.is_dir() {
                FILES.iter().map(|n| dir.join(n)).collect()
            } else {
                Vec::new()
            }
        }
        None => Vec::new(),
    };
    let outputs: Vec<(&str, Option<&Path>)> =
        written.iter().map(|p| ("-o", Some(p.as_path()))).collect();
    a.plot.check(&inputs, &outputs)?;
    if !(a.gravity.is_finite() && a.gravity > 0.0) {
        bail!(imucal::Error::Input(format!(
            "--gravity {} must be a positive number of m/s^2",
            a.gravity
        )));
    }
    let d = read(&a, ctx)?;
    let field = if a.si { a.gravity } else { 1.0 };
    let opts = Options {
        window: a.window,
        init_still_s: a.init_still,
        min_still_s: a.min_still,
        multipliers: match a.multiplier {
            Some(m) => vec![m],
            None => multipos::DEFAULT_MULTIPLIERS.to_vec(),
        },
        still: a.still.as_deref().map(parse_still).transpose()?,
        gravity: field,
        gyro_bias: a.gyro_bias,
        gyro_full_scale: match &a.profile {
            Some(name) => {
                let p = imucal::profile::Profile::find(name).ok_or_else(|| {
                    imucal::Error::Input(format!(
                        "--profile {name:?}: no such profile (imucal profiles lists them)"
                    ))
                })?;
                Some(f64::from((1u32 << (p.bits - 1)) - 1))
            }
            None => None,
        },
    };
    let logs = Logs {
        acc: &d.acc,
        acc_t: &d.acc_t,
        gyro: &d.gyro,
        gyro_t: &d.gyro_t,
    };
    let r = multipos::calibrate(&logs, &opts)?;
    let warnings = r.warnings();
    for w in &warnings {
        ctx.warn(&w.to_string());
    }
    let (acc, gyro) = sensor_outputs(&r, a.si);
    let input = inputs
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(" ");
    let files = match &a.output {
        Some(dir) => {
            let fa = file_for(
                SensorKind::Accel,
                &acc,
                field,
                acc.residual_rms,
                r.poses.len(),
                &input,
            )?;
            let fg = file_for(
                SensorKind::Gyro,
                &gyro,
                1.0,
                gyro.residual_rms,
                r.motions.len(),
                &input,
            )?;
            let files = write_files(dir, fa, fg)?;
            for f in &files {
                ctx.wrote("calibration", Path::new(f));
            }
            files
        }
        None => Vec::new(),
    };
    a.plot.save(ctx, || {
        let m = r.accel.matrix();
        let norm: Vec<f64> = d
            .acc
            .iter()
            .map(|v| mat3::norm(mat3::mul_vec(&m, mat3::sub(*v, r.accel.b))))
            .collect();
        let iv: Vec<[f64; 2]> = r.poses.iter().map(|p| [p.start_s, p.end_s]).collect();
        let res: Vec<f64> = r.poses.iter().map(|p| p.acc_residual).collect();
        let gres: Vec<f64> = r.motions.iter().map(|m| m.residual_deg).collect();
        imucal::plot::multipos(&imucal::plot::MultiposPlot {
            time_s: &d.acc_t,
            acc_norm: &norm,
            intervals: &iv,
            acc_residual: &res,
            acc_unit: &acc.unit,
            gravity: field,
            gyro_residual_deg: &gres,
        })
    })?;
    let out = Out {
        accel: acc,
        gyro,
        fit: &r,
        files,
        warnings,
    };
    ctx.emit(&out, || human(&out))
}
