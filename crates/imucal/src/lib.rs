//! `imucal`: calibrate MEMS inertial sensors from raw logs, and prove the result.
//!
//! The library behind the `imucal` command.
//!
//! # Brief overview
//!
//! A log as the sensor printed it goes through an [`io`] reader (any CSV dialect, terminal
//! captures, labelled fields, MATLAB arrays) and comes out as samples in physical units
//! ([`io::Vec3Log`]); a [`fit`] turns the samples into a calibration with its quality figures
//! ([`fit::ellipsoid::EllipsoidFit`]); [`calfile`] saves it as a versioned JSON file; and
//! [`imucal_core::Calibration::apply`] (re-exported here as [`core`]) applies it, on a PC or,
//! `no_std` and allocation-free, on the microcontroller itself.
//!
//! ```text
//! raw log ─ io::read_path_vec3s ─▶ samples ─ fit::ellipsoid::fit ─▶ EllipsoidFit
//!   ─ calibration_file ─▶ calfile::CalibrationFile (JSON) ─▶ imucal_core::Calibration::apply
//! ```
//!
//! # Example: read, fit, save, apply
//!
//! The log here comes from the tumble simulator ([`sim::tumble`]), so the example runs
//! anywhere and the result can be checked against the truth; with a real log, start at
//! step 1 with its path.
//!
//! ```
//! use imucal::calfile::CalibrationFile;
//! use imucal::core::SensorKind;
//! use imucal::fit::ellipsoid::{self, Field, FitOptions};
//! use imucal::io::{read_path_vec3s, ColumnSel, ReadOptions};
//! use imucal::sim::tumble;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let dir = std::env::temp_dir().join(format!("imucal-quickstart-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! // A raw log of an ICM-20948 tumbled by hand: header ax,ay,az,mx,my,mz, integer counts.
//! let sim = tumble::generate(&tumble::Config::new(2000, 7))?;
//! let log_path = dir.join("tumble.csv");
//! std::fs::write(&log_path, sim.to_csv())?;
//!
//! // 1. Read the accelerometer columns, scaled from counts to g (16384 LSB/g).
//! let scale = 1.0 / 16384.0;
//! let opts = ReadOptions {
//!     columns: Some(vec![ColumnSel::parse("ax")?, ColumnSel::parse("ay")?, ColumnSel::parse("az")?]),
//!     scale,
//!     ..ReadOptions::default()
//! };
//! let log = read_path_vec3s(&log_path, &opts)?;
//! assert_eq!(log.samples.len(), 2000);
//!
//! // 2. Fit the full ellipsoid model by maximum likelihood: |calibrated| = 1 g.
//! let fit = ellipsoid::fit(&log.samples, &FitOptions { field: Field::Value(1.0), ..FitOptions::default() })?;
//! assert!(fit.residual_rms < 0.005, "residual {} g", fit.residual_rms);
//!
//! // 3. Save it as a calibration file (what `imucal fit -o accel.json` writes).
//! let cal_path = dir.join("accel.json");
//! fit.calibration_file(SensorKind::Accel, scale, "g")?.write(&cal_path)?;
//!
//! // 4. Read it back and apply it to raw counts.
//! let cal = CalibrationFile::read(&cal_path)?.calibration()?;
//! let g = cal.apply(sim.accel_raw[0]);
//! let norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
//! assert!((norm - 1.0).abs() < 0.01, "|g| = {norm}");
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok(())
//! # }
//! ```
//!
//! On the device, `imucal-core` alone (`no_std`, `f32`) applies the numbers of that file;
//! see the [`imucal_core`] crate page for the firmware side.
//!
//! # Modules
//!
//! * [`io`]: reading raw logs as people save them (CSV of every dialect, terminal logs,
//!   labelled fields, MATLAB arrays), and writing outputs atomically;
//! * [`profile`]: sensor profiles (LSB per unit, ranges, noise) of common IMUs;
//! * [`calfile`]: the calibration file (JSON, versioned);
//! * [`compare`]: how far a calibration is from a reference (a simulation's truth);
//! * [`export`]: calibrations out to firmware, autopilots, estimators and MATLAB, and back in;
//! * [`stats`]: means, standard deviations (N−1) and norms;
//! * [`fit`]: 2-D ellipse, naive six-position / min-max, and 3-D ellipsoid fits;
//! * [`gyro`]: gyro bias, drift, integration and scale factor;
//! * [`allan`]: Allan-family deviations, confidence intervals, noise parameters;
//! * [`sim`]: simulators with known truth;
//! * [`serial`]: recording from a device's serial port, and a simulated device;
//! * [`serve`]: the browser view of a live session (an HTTP server on loopback, a page);
//! * [`plot`], [`report`], [`lab`]: figures, HTML reports and the whole lab workflow;
//! * [`warning`]: the verdicts on data (outliers, gaps, motion, ...) results carry.
//!
//! Calibrations are applied by [`imucal_core`], re-exported here as [`core`].

pub use imucal_core as core;

pub mod align;
pub mod allan;
pub mod apply;
pub mod calfile;
pub mod compare;
pub mod discrepancy;
pub mod error;
pub mod export;
pub mod fit;
pub mod gyro;
pub mod io;
pub mod lab;
pub mod live;
pub mod memory;
pub mod multipos;
pub mod plot;
pub mod profile;
pub mod report;
pub mod rotation;
pub mod serial;
pub mod serve;
pub mod sim;
pub mod sphere;
pub mod stats;
#[cfg(test)]
mod testing;
mod threads;
pub mod units;
pub mod warning;

pub use error::{Error, Result};

/// The README's Rust examples, compiled and run by `cargo test --doc`.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeDoctests;

/// The Rust examples of the user docs (docs/*.md), compiled and run by `cargo test --doc`.
#[cfg(doctest)]
#[doc = include_str!("../../../docs/reading-logs.md")]
struct ReadingLogsDoctests;

#[cfg(doctest)]
#[doc = include_str!("../../../docs/plots-and-reports.md")]
struct PlotsAndReportsDoctests;

#[cfg(doctest)]
#[doc = include_str!("../../../docs/simulation.md")]
struct SimulationDoctests;
