//! `imucal lab`: the whole lab in one command.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use imucal::lab::output::LabFile;
use imucal::lab::{self, Lab};

use crate::output::{shown, Ctx};

/// Run the whole lab end to end and write the report, every plot, the calibrations and a summary.
///
/// Without --data, every step runs on built-in simulated data (fixed seeds, in memory) and
/// each recovered figure is checked against the simulator's truth: the 2-D ellipse,
/// six-position naive accel and mag, gyro bias from 10 s still, the one-hour drift (50 Hz),
/// +/-180 deg turns on each axis, the course tumble and a simulated hand-held ("real")
/// tumble with naive (min/max) and least-squares fits, and the Allan deviation of the hour.
///
/// With --data DIR, the steps described by DIR/lab.toml run on real logs (see docs/lab.md);
/// `imucal lab --init DIR` writes a commented lab.toml guessed from the logs in DIR.
///
/// Writes into the output directory (-o): report.html (self-contained), <step>.png and
/// <step>.svg for every figure, *.cal.json calibration files, summary.json (every figure
/// under a dotted name, units in docs/lab.md). No file of an earlier run is left beside the
/// new report; only files the lab can prove it wrote (listed with their size and hash in
/// DIR/.imucal-lab) are ever replaced or removed, never a directory or a file of yours.
///
/// Exit status: 0 when every requested step ran and every check passed; 2 when a step is
/// described wrongly in lab.toml or a file cannot be read; 3 when the data could not support
/// a step or a truth check failed. A step absent from lab.toml is "skipped" and not a failure.
/// summary.json says "passed" and lists the failed steps and checks.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Examples:\n  imucal lab                        # built-in data into ./imucal-lab\n  imucal lab --init lab-logs        # guess lab-logs/lab.toml from the logs\n  imucal lab --data lab-logs -o results"
)]
pub struct Args {
    /// A directory holding lab.toml and the logs it names (default: built-in simulated data).
    #[arg(long, value_name = "DIR", conflicts_with = "init")]
    pub data: Option<PathBuf>,

    /// Write DIR/lab.toml, a commented manifest guessed from the logs in DIR, and stop.
    #[arg(long, value_name = "DIR")]
    pub init: Option<PathBuf>,

    /// Output directory (created if needed; replaced when it holds an earlier lab run).
    #[arg(
        short,
        long = "output",
        alias = "out",
        value_name = "DIR",
        default_value = "imucal-lab"
    )]
    pub out: PathBuf,

    /// Write into the output directory even when it holds files that are not from imucal lab
    /// (they are kept, and never replaced; an earlier run's files are removed). With --init:
    /// replace an existing lab.toml.
    #[arg(long)]
    pub force: bool,

    /// Print to stderr how long each step, each figure file and the writing took (wall time).
    #[arg(long)]
    pub timings: bool,
}

/// Runs `imucal lab`.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    if let Some(dir) = &args.init {
        return init(dir, args.force, ctx);
    }
    let plan = lab::outdir::plan(&args.out, args.force)?;
    let bar = if ctx.quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(7)
    };
    let mut progress = |step: &str| {
        bar.set_message(step.to_string());
        if bar.position() < 7 && step != "ellipse" {
            bar.inc(1);
        }
    };
    let start = Instant::now();
    let lab = match &args.data {
        None => lab::builtin::run(&mut progress)?,
        Some(dir) => lab::data::run(dir, &mut progress)?,
    };
    let steps = start.elapsed();
    bar.finish_and_clear();
    // The details of warnings about files outside DIR (kept out of the summary): the same
    // events, so the same word.
    for n in &lab.terminal_notes {
        ctx.warn(n);
    }
    for n in &lab.terminal_info {
        ctx.note(n);
    }
    // A step that failed while the others ran: a result to doubt, so a warning (the run's
    // verdict is the `error:` at the end).
    for s in lab.summary.steps.iter().filter(|s| s.status == "failed") {
        ctx.warn(&s.message);
    }
    if !ctx.quiet {
        for s in lab.summary.steps.iter().filter(|s| s.status == "skipped") {
            ctx.note(&s.message);
        }
    }
    for w in &lab.summary.warnings {
        ctx.warn(w);
    }
    let threads = lab::output::cores();
    let rendering = Instant::now();
    let files = lab::output::files(&lab, threads)?;
    let rendered = rendering.elapsed();
    let writing = Instant::now();
    plan.write(&files)?;
    if args.timings {
        let times = Timings {
            steps,
            rendered,
            written: writing.elapsed(),
            total: start.elapsed(),
            threads,
        };
        eprint!("{}", times.text(&lab, &files));
    }
    ctx.emit(&lab.summary, || text(&lab, &args.out))?;
    let s = &lab.summary;
    if !s.passed {
        let mut what = Vec::new();
        if !s.failed.is_empty() {
            what.push(format!("step(s) failed: {}", s.failed.join(", ")));
        }
        if !s.failed_checks.is_empty() {
            what.push(format!("check(s) failed: {}", s.failed_checks.join(", ")));
        }
        let msg = format!(
            "the lab did not pass: {} (see {})",
            what.join("; "),
            args.out.join("summary.json").display()
        );
        if s.exit_code() == 2 {
            bail!(imucal::Error::Input(msg));
        }
        bail!(imucal::Error::Degenerate(msg));
    }
    Ok(())
}

/// `--init DIR`: writes DIR/lab.toml guessed from the logs; each file it could not place is
/// a note on stderr with its reason (also a comment in lab.toml).
fn init(dir: &Path, force: bool, ctx: &Ctx) -> Result<()> {
    let (path, guessed) = lab::init::write(dir, force)?;
    for u in &guessed.unplaced {
        ctx.note(&format!("--init: not placed: {}: {}", u.file, u.reason));
    }
    ctx.note(&format!(
        "wrote {}: check every guess in it, then run `imucal lab --data {}`",
        path.display(),
        dir.display()
    ));
    ctx.emit(
        &serde_json::json!({
            "manifest": path.display().to_string(),
            "text": guessed.text,
            "unplaced": guessed.unplaced,
        }),
        || guessed.text.clone(),
    )
}

/// Wall times of one run, for `--timings`.
struct Timings {
    steps: Duration,
    rendered: Duration,
    written: Duration,
    total: Duration,
    threads: usize,
}

impl Timings {
    fn text(&self, lab: &Lab, files: &[LabFile]) -> String {
        let ms = |d: Duration| format!("{:8.1} ms", d.as_secs_f64() * 1e3);
        let mut t = format!(
            "timings (wall):\n  steps                         {}\n",
            ms(self.steps)
        );
        for (what, took) in &lab.timings {
            t += &format!("    {what:<26} {}\n", ms(*took));
        }
        t += &format!(
            "  rendering on {} thread(s)     {}\n",
            self.threads,
            ms(self.rendered)
        );
        for f in files.iter().filter(|f| !f.took.is_zero()) {
            t += &format!("    {:<26} {}\n", f.name, ms(f.took));
        }
        t += &format!(
            "  writing {} files             {}\n  total                         {}\n",
            files.len() + 1,
            ms(self.written),
            ms(self.total)
        );
        t
    }
}

fn text(lab: &Lab, out: &Path) -> String {
    let s = &lab.summary;
    let mut t = format!("imucal lab on {}\n", shown(&s.source));
    for st in &s.steps {
        t += &format!("  {:<22} {}\n", st.step, st.status);
    }
    for v in &s.verdicts {
        t += &format!("  {}: {}\n", v.step, v.text);
    }
    if !s.checks.is_empty() {
        let failed: Vec<_> = s.checks.iter().filter(|c| !c.pass).collect();
        t += &format!(
            "checks: {} of {} pass\n",
            s.checks.len() - failed.len(),
            s.checks.len()
        );
        for c in failed {
            t += &format!(
                "  FAIL {}: {} (margin {} {}) {}\n",
                c.name, c.value, c.margin, c.unit, c.detail
            );
        }
    }
    t += &format!(
        "{}: wrote {} figures (PNG + SVG), {} calibration files, report.html and summary.json to {}\n",
        if s.passed { "passed" } else { "NOT PASSED" },
        lab.figures.len(),
        lab.calfiles.len(),
        shown(&out.display().to_string())
    );
    t
}
