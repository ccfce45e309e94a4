//! `imucal ellipse`: the lab's 2-D ellipse fit, mapping ellipse points onto a circle.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use imucal::fit::ellipse::{fit_ellipse, EllipseFit, EllipseMethod};
use imucal::io::{read_path, AtomicFile, ColumnSel};

use crate::args::InputArgs;
use crate::cmd::plotarg::PlotArg;
use crate::output::{shown, Ctx};

/// Fit a 2-D ellipse to points and map them onto a circle of radius R
///
/// The model is `(p − c)ᵀ S (p − c) = R²`; the corrected points `q = M·p + t` have norm ≈ R.
/// Methods:
///   lab      axis-aligned (x−x0)²/a² + (y−y0)²/b² = R², solved linearly as
///            x² = [x, −y², y, 1]·k  (the lab's method; default)
///   general  rotated ellipse from the full conic, ellipse-specific direct least squares
///            (Fitzgibbon / Halíř–Flusser); a, b along the ellipse's own axes, angle_deg
///   course   the course's iteration: start from the identity, project the corrected points
///            radially onto the circle, solve the affine map that best reaches them, repeat
///            (--iterations, the course's kstep)
///
/// x0, y0 are in input units; the ellipse's semi-axes are R·a and R·b.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Example (the course's simulated data; R is read from the file's `R = 1;`):\n  imucal ellipse EllipseXYData.m --x Xmeas --y Ymeas\n  imucal ellipse points.csv --x mx --y my --method general --radius 47.6 -o corrected.csv\n  imucal ellipse points.csv --x mx --y my --plot ellipse.png"
)]
pub struct Args {
    /// Input log (CSV, text, or a MATLAB .m file with the arrays); `-` for stdin.
    pub file: PathBuf,

    /// The x values: a MATLAB array name in a .m file, else a column (1-based index or header name).
    #[arg(long, value_name = "NAME")]
    pub x: Option<String>,

    /// The y values: a MATLAB array name in a .m file, else a column (index or header name).
    #[arg(long, value_name = "NAME")]
    pub y: Option<String>,

    /// Fit method: lab, general or course.
    #[arg(long, default_value = "lab", value_parser = ["lab", "general", "course"])]
    pub method: String,

    /// Iterations of the course method (its kstep).
    #[arg(long, value_name = "K", default_value_t = 20)]
    pub iterations: usize,

    /// Radius R of the circle to map onto, in the unit you want the corrected points in.
    /// Default: the `R = ...;` line of a .m file, else 1.
    #[arg(long, value_name = "R")]
    pub radius: Option<f64>,

    /// Write the corrected points as CSV (x, y, x_corrected, y_corrected, norm_corrected).
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,

    #[command(flatten)]
    pub plot: PlotArg,

    #[command(flatten)]
    pub input: InputArgs,
}

fn is_matlab(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("m"))
}

/// Runs the fit.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<()> {
    args.plot
        .check(&[&args.file], &[("-o", args.output.as_deref())])?;
    let mut opts = args.input.read_options(None)?;
    let matlab = is_matlab(&args.file);
    match (&args.x, &args.y) {
        (Some(x), Some(y)) => {
            if opts.columns.is_some() || opts.arrays.is_some() {
                bail!(imucal::Error::Input(
                    "give --x/--y or --columns/--array, not both".into()
                ));
            }
            if matlab {
                opts.arrays = Some(vec![x.clone(), y.clone()]);
            } else {
                let sel = |s: &str| ColumnSel::parse(s).map_err(imucal::Error::Input);
                opts.columns = Some(vec![sel(x)?, sel(y)?]);
            }
        }
        (None, None) => {}
        _ => bail!(imucal::Error::Input(
            "give both --x and --y (or neither, for a file of exactly two columns)".into()
        )),
    }
    let table = read_path(&args.file, &opts)?;
    ctx.read_report(&table.source, &table.report);
    let radius = match (args.radius, table.report.scalar("R")) {
        (Some(r), _) => r,
        (None, Some(r)) => {
            ctx.note(&format!("radius R = {r}, from the file's `R = ...;`"));
            r
        }
        (None, None) => 1.0,
    };
    if table.columns.len() != 2 {
        bail!(imucal::Error::Input(format!(
            "{}: the ellipse fit needs two columns (x and y) but {} are selected ({}); choose them with --x and --y",
            table.source,
            table.columns.len(),
            table.names.join(", ")
        )));
    }
    let points: Vec<[f64; 2]> = table.columns[0]
        .iter()
        .zip(&table.columns[1])
        .map(|(x, y)| [*x, *y])
        .collect();
    let method = match args.method.as_str() {
        "general" => EllipseMethod::General,
        "course" => EllipseMethod::Course {
            iterations: args.iterations,
        },
        _ => EllipseMethod::Lab,
    };
    let fit = fit_ellipse(&points, radius, method)
        .with_context(|| format!("fitting an ellipse to {}", table.source))?;
    for w in fit.warnings() {
        ctx.warn(&w.to_string());
    }
    if let Some(out) = &args.output {
        write_corrected(out, &fit, &points, &table.names)?;
        ctx.wrote("corrected points", out);
    }
    args.plot.save(ctx, || {
        let corrected = fit.correct_all(&points);
        imucal::plot::ellipse_2d(&imucal::plot::EllipsePlot {
            raw: &points,
            corrected: &corrected,
            fit: fit.shape()?,
            unit: "input units",
        })
    })?;
    ctx.emit(&fit, || text(&fit, &table.source))
}

fn write_corrected(
    out: &Path,
    fit: &EllipseFit,
    points: &[[f64; 2]],
    names: &[String],
) -> anyhow::Result<()> {
    let mut f = AtomicFile::create(out)?;
    let io = |e| imucal::Error::io(out, e);
    writeln!(
        f,
        "{x},{y},{x}_corrected,{y}_corrected,norm_corrected",
        x = names[0],
        y = names[1]
    )
    .map_err(io)?;
    for p in points {
        let q = fit.correct(*p);
        writeln!(
            f,
            "{},{},{},{},{}",
            p[0],
            p[1],
            q[0],
            q[1],
            q[0].hypot(q[1])
        )
        .map_err(io)?;
    }
    f.commit()?;
    Ok(())
}

fn text(f: &EllipseFit, source: &str) -> String {
    let mut s = format!(
        "ellipse fit ({} method) of {}: {} points, R = {}\n",
        f.method,
        shown(source),
        f.samples,
        f.radius
    );
    if let Some(k) = &f.k {
        let name = if f.method == "lab" {
            "k (x² = [x −y² y 1]·k)"
        } else {
            "conic [A B C D E F]"
        };
        let ks: Vec<String> = k.iter().map(|v| format!("{v:.6}")).collect();
        s += &format!("  {name} = [{}]\n", ks.join(" "));
    }
    if let Some(it) = f.iterations {
        s += &format!("  iterations = {it}\n");
    }
    s += &format!(
        "  x0 = {:.6}  y0 = {:.6}  a = {:.6}  b = {:.6}  angle = {:.3} deg\n",
        f.x0, f.y0, f.a, f.b, f.angle_deg
    );
    s += &format!(
        "  correction q = M·p + t:  M = [[{:.10}, {:.10}], [{:.10}, {:.10}]]  t = [{:.10}, {:.10}]\n",
        f.matrix[0][0], f.matrix[0][1], f.matrix[1][0], f.matrix[1][1], f.translation[0], f.translation[1]
    );
    s += &format!(
        "  radius before: mean {:.6} std {:.6}\n  radius after:  mean {:.6} std {:.6}  (std with N−1)\n",
        f.norm_before.mean, f.norm_before.std, f.norm_after.mean, f.norm_after.std
    );
    s
}
