//! `imucal`: calibrate MEMS inertial sensors from raw logs, and prove the result.
//!
//! The library behind the `imucal` command. Its parts, each in its own module:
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
//! * [`plot`], [`report`], [`lab`]: figures, HTML reports and the whole lab workflow.
//!
//! Calibrations are applied by [`imucal_core`], re-exported here as [`core`].

pub use imucal_core as core;

pub mod allan;
pub mod apply;
pub mod calfile;
pub mod compare;
pub mod error;
pub mod export;
pub mod fit;
pub mod gyro;
pub mod io;
pub mod lab;
pub mod multipos;
pub mod plot;
pub mod profile;
pub mod report;
pub mod serial;
pub mod sim;
pub mod stats;

pub use error::{Error, Result};
