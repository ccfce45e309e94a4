//! The whole lab workflow in one call, on built-in simulated data ([`builtin::run`]) or on a
//! manifest of real logs ([`data::run`]).
//!
//! Both modes feed the same analysis steps ([`steps`]), which collect into a [`Lab`]: the
//! figures (rendered by the caller as PNG and SVG), the calibration files, the HTML
//! [`Report`] and the [`Summary`] (every figure under a stable dotted name, the truth checks
//! with their tolerances, and the steps that ran or were skipped, with the reason).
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
pub mod manifest;
pub mod steps;

use std::collections::BTreeMap;

use serde::Serialize;

use crate::calfile::CalibrationFile;
use crate::plot::Figure;
use crate::report::Report;

/// One comparison of a recovered figure with the simulator's truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// The dotted summary name of the figure checked, e.g. `gyro.bias.x`.
    pub name: String,
    /// The recovered value.
    pub value: f64,
    /// The true value (0 for error figures that should vanish).
    pub truth: f64,
    /// The largest accepted `|value − truth|`.
    pub tolerance: f64,
    /// Whether `|value − truth| <= tolerance`.
    pub pass: bool,
    /// The unit of value, truth and tolerance.
    pub unit: String,
}

/// What happened to one step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepStatus {
    /// The step (`ellipse`, `tumble.mag`...).
    pub step: String,
    /// `ran`, `skipped` (not described, or described wrongly) or `failed` (its data could not
    /// be read or fitted).
    pub status: String,
    /// Why, in words (empty when it ran).
    pub message: String,
}

/// The machine-readable outcome of a lab run (written as `summary.json`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Summary {
    /// `built-in` or the data directory.
    pub source: String,
    /// Every figure, by dotted name (see `docs/lab.md` for names and units).
    pub values: BTreeMap<String, serde_json::Value>,
    /// Truth checks (built-in data only).
    pub checks: Vec<Check>,
    /// Every step, in order, with its status.
    pub steps: Vec<StepStatus>,
    /// Warnings in plain words.
    pub warnings: Vec<String>,
    /// True when every check passed.
    pub passed: bool,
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
}

impl Lab {
    /// An empty lab reading from `source`.
    pub fn new(source: &str) -> Lab {
        let mut report = Report::new("imucal lab");
        report.paragraph(&format!("Data: {source}."));
        Lab {
            summary: Summary {
                source: source.to_string(),
                passed: true,
                ..Summary::default()
            },
            report,
            figures: Vec::new(),
            calfiles: Vec::new(),
        }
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

    /// Checks `value` against `truth` within `tolerance` and records the outcome.
    pub fn check(&mut self, name: &str, value: f64, truth: f64, tolerance: f64, unit: &str) {
        let pass = (value - truth).abs() <= tolerance;
        self.summary.passed &= pass;
        self.summary.checks.push(Check {
            name: name.to_string(),
            value,
            truth,
            tolerance,
            pass,
            unit: unit.to_string(),
        });
    }

    /// Adds a warning to the summary and the report.
    pub fn warn(&mut self, text: &str) {
        self.summary.warnings.push(text.to_string());
        self.report.warning(text);
    }

    /// Records a step's status (and, unless it ran, says why in the report).
    pub fn status(&mut self, step: &str, status: &str, message: &str) {
        if status != "ran" {
            self.report.section(&format!("{step}: {status}"));
            self.report.paragraph(message);
        }
        self.summary.steps.push(StepStatus {
            step: step.to_string(),
            status: status.to_string(),
            message: message.to_string(),
        });
    }

    /// Runs one step: an error marks it failed (with the message) and the lab goes on.
    pub fn run_step(&mut self, step: &str, f: impl FnOnce(&mut Lab) -> crate::Result<()>) {
        match f(self) {
            Ok(()) => self.status(step, "ran", ""),
            Err(e) => self.status(step, "failed", &format!("step {step}: {e}")),
        }
    }

    /// Adds the truth-check table to the report (when there are checks).
    pub fn finish(&mut self) {
        if self.summary.checks.is_empty() {
            return;
        }
        let failed = self.summary.checks.iter().filter(|c| !c.pass).count();
        self.report.section("Truth checks");
        self.report.paragraph(&format!(
            "{} of {} figures are within tolerance of the simulator's truth.",
            self.summary.checks.len() - failed,
            self.summary.checks.len()
        ));
        let rows: Vec<(String, String)> = self
            .summary
            .checks
            .iter()
            .map(|c| {
                (
                    c.name.clone(),
                    format!(
                        "{}: {:.6} vs truth {:.6} (tolerance {:.3e} {})",
                        if c.pass { "pass" } else { "FAIL" },
                        c.value,
                        c.truth,
                        c.tolerance,
                        c.unit
                    ),
                )
            })
            .collect();
        self.report.params("Recovered vs true", &rows);
    }
}
