//! The whole lab workflow in one call, on built-in simulated data ([`builtin::run`]) or on a
//! manifest of real logs ([`data::run`]).
//!
//! Both modes feed the same analysis steps ([`steps`]), which collect into a [`Lab`]: the
//! figures (rendered by the caller as PNG and SVG), the calibration files, the HTML
//! [`Report`] and the [`Summary`] (every figure under a stable dotted name, the truth checks
//! with their tolerances, the steps that ran, were skipped or failed, with the reason, and
//! whether the whole run passed).
//!
//! Every number the report prints is a figure of the summary: the report's tables and
//! interpretation sentences are built from [`Lab::fig`] values, each rendered with its dotted
//! name (`data-name` in the HTML), so a reader (or a test) can match them one to one.
//!
//! # Example
//!
//! ```
//! use imucal::lab::data;
//! use imucal::sim::gyro::{generate, Config};
//!
//! // A manifest with one step, the gyro bias of a simulated still log; the other steps skip.
//! let dir = std::env::temp_dir().join(format!("imucal-lab-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! std::fs::write(dir.join("still.csv"), generate(&Config::new(10.0, 50.0, 5))?.to_csv())?;
//! std::fs::write(dir.join("lab.toml"), "[defaults]\nprofile = \"icm20948\"\n\n[gyro_bias]\nfile = \"still.csv\"\ncolumns = \"gx,gy,gz\"\ntime_column = \"t_s\"\n")?;
//! let lab = data::run(&dir, &mut |_step| {})?;
//! let ran: Vec<&str> = lab.summary.steps.iter().filter(|s| s.status == "ran").map(|s| s.step.as_str()).collect();
//! assert_eq!(ran, ["gyro_bias"], "{:?}", lab.summary.steps);
//! assert!(lab.summary.values.contains_key("gyro.bias"));
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod builtin;
pub mod calreport;
pub mod data;
mod file;
pub mod init;
pub mod manifest;
mod names;
pub mod outdir;
pub mod output;
pub mod steps;

use std::collections::BTreeMap;

use serde::Serialize;

use crate::calfile::CalibrationFile;
use crate::plot::{keeping_canvas, Figure};
use crate::report::{Inline, Report};
use crate::threads::spawn_or_run;

/// One check of a recovered figure: against the simulator's truth within a tolerance, or
/// against an upper limit (a difference that must not be positive).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// The dotted summary name of the figure checked, e.g. `gyro.bias.x`.
    pub name: String,
    /// The recovered value (for a limit check, the checked difference).
    pub value: f64,
    /// The true value (truth checks only).
    pub truth: Option<f64>,
    /// The largest accepted `|value − truth|` (truth checks only).
    pub tolerance: Option<f64>,
    /// The largest accepted `value` (limit checks only).
    pub limit: Option<f64>,
    /// How far inside its bound the value is: `tolerance − |value − truth|` or
    /// `limit − value` (negative when the check fails).
    pub margin: f64,
    /// Whether the value is within its bound.
    pub pass: bool,
    /// The unit of value, truth, tolerance, limit and margin.
    pub unit: String,
    /// What the value is made of, in words, e.g.
    /// `tumble.ls.norm_after.rms_error 0.0517 − tumble.naive.norm_after.rms_error 0.1093`.
    pub detail: String,
    /// For a difference check, the figures it subtracts (`terms[0] − terms[1]`).
    pub terms: Vec<String>,
}

/// Why a step did not run to the end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Failure {
    /// The manifest describes the step wrongly (unknown key, wrong type, bad `[defaults]`).
    Manifest,
    /// A file could not be read, or a value in it or in the manifest is invalid.
    Input,
    /// The data cannot support the step (too short, planar, not still...).
    Data,
}

impl Failure {
    /// The kind of failure an error is.
    pub fn of(e: &crate::Error) -> Failure {
        match e {
            crate::Error::Degenerate(_) => Failure::Data,
            _ => Failure::Input,
        }
    }
}

/// What happened to one step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepStatus {
    /// The step (`ellipse`, `tumble.mag`...).
    pub step: String,
    /// `ran`, `skipped` (not in the manifest) or `failed` (described wrongly, or its data
    /// could not be read or fitted).
    pub status: String,
    /// Why, in words (empty when it ran).
    pub message: String,
    /// For a failed step: `manifest`, `input` or `data`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<Failure>,
    /// The step's warnings (also in [`Summary::warnings`], prefixed with the step).
    pub warnings: Vec<String>,
}

/// A one-sentence reading of a step's key figure against its threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// The step.
    pub step: String,
    /// The figure judged (a name in [`Summary::values`]).
    pub name: String,
    /// Its value.
    pub value: f64,
    /// `good`, `fair` or `check`.
    pub rating: String,
    /// The sentence, as the report prints it.
    pub text: String,
}

/// The machine-readable outcome of a lab run (written as `summary.json`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Summary {
    /// `built-in` or the data directory.
    pub source: String,
    /// Every figure, by dotted name (see `docs/lab.md` for names and units).
    pub values: BTreeMap<String, serde_json::Value>,
    /// Truth and limit checks.
    pub checks: Vec<Check>,
    /// Every step, in order, with its status.
    pub steps: Vec<StepStatus>,
    /// One interpretation per step that ran.
    pub verdicts: Vec<Verdict>,
    /// Every warning, `step: text`.
    pub warnings: Vec<String>,
    /// Files read that lie outside the data directory (manifest runs).
    pub files_outside_dir: Vec<String>,
    /// The steps that failed.
    pub failed: Vec<String>,
    /// The checks that failed.
    pub failed_checks: Vec<String>,
    /// True when no requested step failed and every check passed.
    pub passed: bool,
}

impl Summary {
    /// The exit status for this run: 0 when it passed; 2 when a step failed on a bad
    /// manifest or an unreadable file or value; else 3 (data that could not support a step,
    /// or a failed check).
    pub fn exit_code(&self) -> i32 {
        if self.passed {
            return 0;
        }
        let bad_input = self
            .steps
            .iter()
            .any(|s| matches!(s.failure, Some(Failure::Manifest) | Some(Failure::Input)));
        if bad_input {
            2
        } else {
            3
        }
    }
}

/// A lab run in progress / finished: summary, report, figures and calibration files.
#[derive(Debug, Clone)]
pub struct Lab {
    /// The summary.
    pub summary: Summary,
    /// The HTML report.
    pub report: Report,
    /// Figures by file stem (`ellipse`, `tumble_accel`...).
    pub figures: Vec<(String, Figure)>,
    /// Calibration files by file name (`tumble_accel_ls.cal.json`...).
    pub calfiles: Vec<(String, CalibrationFile)>,
    /// Messages for the user's terminal only, never the report or the summary (they may
    /// quote files outside the data directory).
    pub terminal_notes: Vec<String>,
    /// Information for the user's terminal only (a note, nothing lost: the comment lines a
    /// log held).
    pub terminal_info: Vec<String>,
    /// How long each step (and each simulation run outside a step) took, wall time, in the
    /// order they are listed in the summary; for the user's terminal (`imucal lab
    /// --timings`), never the summary, which stays the same from run to run.
    pub timings: Vec<(String, std::time::Duration)>,
    /// The step running now (warnings are filed under it).
    current: Option<String>,
    /// Warnings of the current step.
    pending: Vec<String>,
    /// Routine things the current step's reads passed over (a banner, comment lines, a
    /// logger's leading zeros), one entry per file: one note for the step when it ends.
    routine: Vec<String>,
    /// Figure files rendered ahead of [`output::files`] (which then takes them as they are).
    rendered: Vec<file::LabFile>,
}

/// Runs two groups of a lab's steps: `mine` on the calling thread and `theirs` on a second
/// one (with `threads` below 2, `theirs` then `mine`, both on the calling thread). Each group
/// records into parts of its own, which the caller appends in the steps' order, so the lab is
/// the one a run of the steps one after another gives, whatever the timing. `theirs`, done
/// first, renders its parts' figure files (last part first) until `mine` ends: the bytes are
/// the same whichever thread renders them.
pub(crate) fn beside<T, const N: usize>(
    threads: usize,
    mine: impl FnOnce() -> T,
    theirs: impl FnOnce() -> [Lab; N] + Send,
) -> ([Lab; N], T) {
    if threads < 2 {
        let parts = theirs();
        return (parts, mine());
    }
    let done = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|s| {
        let other = spawn_or_run(s, || {
            let mut parts = theirs();
            for part in parts.iter_mut().rev() {
                part.render_ahead(&done);
            }
            parts
        });
        let result = mine();
        done.store(true, std::sync::atomic::Ordering::Relaxed);
        (other.join(), result)
    })
}

/// A figure as the report prints it: whole numbers as they are, else 6 significant digits,
/// in exponent form when very large or small.
pub fn format_value(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if v.fract() == 0.0 && v.abs() < 1e9 {
        return format!("{v:.0}");
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        format!("{v:.5e}")
    } else {
        let decimals = (5 - mag).max(0) as usize;
        format!("{v:.decimals$}")
    }
}

impl Lab {
    /// An empty lab reading from `source`.
    pub fn new(source: &str) -> Lab {
        let mut lab = Lab::part();
        lab.summary.source = source.to_string();
        lab.report = Report::new("imucal lab");
        lab.report.paragraph(&format!("Data: {source}."));
        lab
    }

    /// An empty part of a lab (no report title or source paragraph), built apart (e.g. on
    /// another thread) and added to a lab with [`Lab::append`].
    pub fn part() -> Lab {
        Lab {
            summary: Summary {
                passed: true,
                ..Summary::default()
            },
            report: Report::new(""),
            figures: Vec::new(),
            calfiles: Vec::new(),
            terminal_notes: Vec::new(),
            terminal_info: Vec::new(),
            timings: Vec::new(),
            current: None,
            pending: Vec::new(),
            routine: Vec::new(),
            rendered: Vec::new(),
        }
    }

    /// Adds everything `part` recorded after what this lab holds: the same lab as if its
    /// steps had run here, in this order.
    pub fn append(&mut self, part: Lab) {
        let (mine, theirs) = (&mut self.summary, part.summary);
        mine.values.extend(theirs.values);
        mine.checks.extend(theirs.checks);
        mine.steps.extend(theirs.steps);
        mine.verdicts.extend(theirs.verdicts);
        mine.warnings.extend(theirs.warnings);
        for f in theirs.files_outside_dir {
            if !mine.files_outside_dir.contains(&f) {
                mine.files_outside_dir.push(f);
            }
        }
        mine.failed.extend(theirs.failed);
        mine.failed_checks.extend(theirs.failed_checks);
        mine.passed &= theirs.passed;
        self.report.append(part.report);
        self.figures.extend(part.figures);
        self.calfiles.extend(part.calfiles);
        self.terminal_notes.extend(part.terminal_notes);
        self.terminal_info.extend(part.terminal_info);
        self.timings.extend(part.timings);
        self.pending.extend(part.pending);
        self.routine.extend(part.routine);
        self.rendered.extend(part.rendered);
    }

    /// Adds a figure, written as `stem.png` and `stem.svg`, and shows it in the report
    /// (as PNG when `png`, for dense point clouds, else as inline SVG) with a caption. The
    /// figure is rendered once per format when the lab is written ([`output`]).
    ///
    /// Errors: the figure's size out of range.
    pub fn figure(
        &mut self,
        stem: &str,
        figure: Figure,
        png: bool,
        caption: &str,
    ) -> crate::Result<()> {
        self.report.figure_deferred(stem, &figure, png, caption)?;
        self.figures.push((stem.to_string(), figure));
        Ok(())
    }

    /// Records a figure under a dotted name.
    pub fn value(&mut self, name: &str, v: impl Into<serde_json::Value>) {
        self.summary.values.insert(name.to_string(), v.into());
    }

    /// Records a 3-vector as `name` (an array) and `name.x`, `name.y`, `name.z`.
    pub fn value3(&mut self, name: &str, v: [f64; 3]) {
        self.value(name, v.to_vec());
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            self.value(&format!("{name}.{axis}"), v[k]);
        }
    }

    /// Records a figure and returns it as the report prints it, tagged with its name.
    pub fn fig(&mut self, name: &str, v: f64) -> Inline {
        self.value(name, v);
        Inline::value(name, &format_value(v))
    }

    /// A figure already recorded (a `name.x`-style component, a matrix entry `name[i][j]`)
    /// as the report prints it. Panics never: an unknown name prints `NaN`.
    pub fn named(&self, name: &str) -> Inline {
        Inline::value(name, &format_value(self.get(name)))
    }

    /// A recorded number, by name (`NaN` when absent). `name[i][j]` indexes an array figure.
    pub fn get(&self, name: &str) -> f64 {
        let (base, idx) = match name.find('[') {
            Some(i) => (&name[..i], &name[i..]),
            None => (name, ""),
        };
        let mut v = self.summary.values.get(base);
        for part in idx.split('[').skip(1) {
            let k: usize = part.trim_end_matches(']').parse().unwrap_or(usize::MAX);
            v = v.and_then(|x| x.get(k));
        }
        v.and_then(serde_json::Value::as_f64).unwrap_or(f64::NAN)
    }

    /// Records a 3-vector (as [`Lab::value3`]) and returns the report cell
    /// `x, y, z unit`, each component tagged with its name.
    pub fn fig3(&mut self, name: &str, v: [f64; 3], unit: &str) -> Vec<Inline> {
        self.value3(name, v);
        let mut out = Vec::new();
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            if k > 0 {
                out.push(Inline::text(", "));
            }
            out.push(self.named(&format!("{name}.{axis}")));
        }
        if !unit.is_empty() {
            out.push(Inline::text(&format!(" {unit}")));
        }
        out
    }

    /// Checks `value` against `truth` within `tolerance` and records the outcome.
    pub fn check(&mut self, name: &str, value: f64, truth: f64, tolerance: f64, unit: &str) {
        let margin = tolerance - (value - truth).abs();
        let pass = margin >= 0.0;
        self.push_check(Check {
            name: name.to_string(),
            value,
            truth: Some(truth),
            tolerance: Some(tolerance),
            limit: None,
            margin,
            pass,
            unit: unit.to_string(),
            detail: String::new(),
            terms: Vec::new(),
        });
    }

    /// Checks that the recorded figure `a` minus the recorded figure `b` is at most `limit`
    /// (e.g. least squares' RMS error minus naive's: at most 0).
    pub fn check_difference(&mut self, name: &str, a: &str, b: &str, limit: f64, unit: &str) {
        let (va, vb) = (self.get(a), self.get(b));
        let value = va - vb;
        let margin = limit - value;
        let detail = format!(
            "{a} {} − {b} {} = {} {unit}",
            format_value(va),
            format_value(vb),
            format_value(value)
        );
        self.push_check(Check {
            name: name.to_string(),
            value,
            truth: None,
            tolerance: None,
            limit: Some(limit),
            margin,
            pass: margin >= 0.0,
            unit: unit.to_string(),
            detail,
            terms: vec![a.to_string(), b.to_string()],
        });
    }

    fn push_check(&mut self, c: Check) {
        if !c.pass {
            self.summary.passed = false;
            self.summary.failed_checks.push(c.name.clone());
        }
        self.summary.checks.push(c);
    }

    /// Adds a warning (of the step running now) to the summary and the report.
    pub fn warn(&mut self, text: &str) {
        let full = match &self.current {
            Some(step) if !text.starts_with(step.as_str()) => format!("{step}: {text}"),
            _ => text.to_string(),
        };
        self.summary.warnings.push(full);
        self.pending.push(text.to_string());
        self.report.warning(text);
    }

    /// Records a routine thing a read of the current step passed over (`file: what`): the
    /// step's one note on the terminal lists them all when it ends ([`Lab::run_step`]);
    /// outside a step it is a note of its own.
    pub fn routine(&mut self, text: String) {
        if self.current.is_some() {
            self.routine.push(text);
        } else {
            self.terminal_info.push(text);
        }
    }

    /// One interpretation sentence of the current step: `parts` (text and figures) then the
    /// rating. Recorded in the summary's verdicts and printed in the report.
    pub fn verdict(&mut self, name: &str, good: bool, fair: bool, parts: Vec<Inline>) {
        let rating = if good {
            "good"
        } else if fair {
            "fair"
        } else {
            "check"
        };
        let text: String = parts.iter().map(Inline::plain).collect();
        self.summary.verdicts.push(Verdict {
            step: self.current.clone().unwrap_or_default(),
            name: name.to_string(),
            value: self.get(name),
            rating: rating.to_string(),
            text,
        });
        self.report.verdict(rating, parts);
    }

    /// Records a step's status (and, unless it ran, says why in the report).
    pub fn status(&mut self, step: &str, status: &str, message: &str) {
        self.status_with(step, status, message, None);
    }

    /// Records a failed step and why.
    pub fn fail(&mut self, step: &str, failure: Failure, message: &str) {
        self.status_with(step, "failed", message, Some(failure));
    }

    fn status_with(&mut self, step: &str, status: &str, message: &str, failure: Option<Failure>) {
        if status != "ran" {
            self.report.section(&format!("{step}: {status}"));
            self.report.paragraph(message);
        }
        if status == "failed" {
            self.summary.passed = false;
            self.summary.failed.push(step.to_string());
        }
        self.summary.steps.push(StepStatus {
            step: step.to_string(),
            status: status.to_string(),
            message: message.to_string(),
            failure,
            warnings: std::mem::take(&mut self.pending),
        });
    }

    /// Runs one step: an error marks it failed (with the message) and the lab goes on.
    pub fn run_step(&mut self, step: &str, f: impl FnOnce(&mut Lab) -> crate::Result<()>) {
        self.current = Some(step.to_string());
        let start = std::time::Instant::now();
        let r = f(self);
        self.timings.push((step.to_string(), start.elapsed()));
        if !self.routine.is_empty() {
            let files = std::mem::take(&mut self.routine);
            self.terminal_info.push(format!(
                "{step}: passed over routine lines, nothing that changes a result: {}",
                files.join("; ")
            ));
        }
        match r {
            Ok(()) => self.status(step, "ran", ""),
            Err(e) => self.fail(step, Failure::of(&e), &format!("step {step}: {e}")),
        }
        self.current = None;
    }

    /// Renders this lab's figure files (PNG, then SVG, figure by figure) ahead of
    /// [`output::files`], until `stop` is set: a thread whose steps are done renders while
    /// another's still run. A figure that fails to render is left to [`output::files`], which
    /// reports the error. The figures reuse one PNG pixel buffer, freed at the end.
    pub(crate) fn render_ahead(&mut self, stop: &std::sync::atomic::AtomicBool) {
        keeping_canvas(|| {
            for (stem, figure) in &self.figures {
                for png in [true, false] {
                    if stop.load(std::sync::atomic::Ordering::Relaxed) {
                        return;
                    }
                    if let Ok(done) = file::render(stem, figure, png) {
                        self.rendered.push(done);
                    }
                }
            }
        })
    }

    /// The figure file `name` if [`Lab::render_ahead`] rendered it.
    pub(crate) fn rendered(&self, name: &str) -> Option<&file::LabFile> {
        self.rendered.iter().find(|f| f.name == name)
    }

    /// Runs `f` (a simulation outside any step) and records how long it took as `what`.
    pub fn timed<T>(&mut self, what: &str, f: impl FnOnce() -> T) -> T {
        let start = std::time::Instant::now();
        let r = f();
        self.timings.push((what.to_string(), start.elapsed()));
        r
    }

    /// Adds the check table to the report (when there are checks).
    pub fn finish(&mut self) {
        if self.summary.checks.is_empty() {
            return;
        }
        let failed = self.summary.checks.iter().filter(|c| !c.pass).count();
        self.report.section("Truth checks");
        self.report.paragraph(&format!(
            "{} of {} checks pass.",
            self.summary.checks.len() - failed,
            self.summary.checks.len()
        ));
        let rows: Vec<(String, Vec<Inline>)> = self
            .summary
            .checks
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let v = |field: &str, x: f64| {
                    Inline::value(&format!("checks[{k}].{field}"), &format_value(x))
                };
                let mut cell = vec![
                    Inline::text(if c.pass { "pass: " } else { "FAIL: " }),
                    v("value", c.value),
                ];
                if let (Some(t), Some(tol)) = (c.truth, c.tolerance) {
                    cell.push(Inline::text(" vs truth "));
                    cell.push(v("truth", t));
                    cell.push(Inline::text(" (tolerance "));
                    cell.push(v("tolerance", tol));
                    cell.push(Inline::text(")"));
                }
                if let Some(l) = c.limit {
                    cell.push(Inline::text(" (at most "));
                    cell.push(v("limit", l));
                    cell.push(Inline::text(")"));
                }
                cell.push(Inline::text("; margin "));
                cell.push(v("margin", c.margin));
                cell.push(Inline::text(&format!(" {}", c.unit)));
                if let [a, b] = c.terms.as_slice() {
                    cell.push(Inline::text(&format!("; {a} ")));
                    cell.push(Inline::value(a, &format_value(self.get(a))));
                    cell.push(Inline::text(&format!(" − {b} ")));
                    cell.push(Inline::value(b, &format_value(self.get(b))));
                }
                (c.name.clone(), cell)
            })
            .collect();
        self.report.figures("Recovered vs true", rows);
    }
}
