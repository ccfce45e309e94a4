//! `imucal-core`: calibration types and their application, for any target.
//!
//! This crate is `#![no_std]` and allocation-free so that the same code that imucal's fits
//! produce calibrations with can apply them on a microcontroller. It holds:
//!
//! * [`Calibration`]: the affine sensor model `v = M (s·raw − b)`, generic over `f32`/`f64`;
//! * [`SensorKind`]: accelerometer, gyroscope or magnetometer, with their customary units;
//! * [`mat3`]: the handful of fixed-size 3-vector and 3×3-matrix operations the model needs.
//!
//! The `std` feature (on by default) only adds `std::error::Error` for [`CoreError`].
//!
//! # Example: on the device
//!
//! The numbers come from a calibration file written by `imucal fit -o accel.json` (its `matrix`,
//! `offset` and `input_scale`); the firmware keeps them in a `static` and calibrates every
//! sample without allocating:
//!
//! ```
//! use imucal_core::Calibration;
//!
//! static ACCEL: Calibration<f32> = Calibration {
//!     matrix: [[1.0294, 0.0031, -0.0001], [0.0031, 0.9980, -0.0019], [-0.0001, -0.0019, 0.9735]],
//!     offset: [0.0588, -0.0096, 0.0459], // g
//!     input_scale: 1.0 / 16384.0,        // g per LSB
//! };
//!
//! /// Called with each raw reading of the accelerometer registers.
//! fn on_sample(raw: [i16; 3]) -> [f32; 3] {
//!     ACCEL.apply(raw.map(f32::from))
//! }
//!
//! let g = on_sample([965, -125, 17582]); // lying flat, +Z up
//! let norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
//! assert!((norm - 1.0).abs() < 0.01, "|g| = {norm}");
//! ```
//!
//! `Calibration::new` does the same with checks (finite entries, invertible `M`) for values
//! that arrive at run time.
#![no_std]
#![deny(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod calibration;
pub mod mat3;

pub use calibration::{Calibration, CoreError, Real, SensorKind};
pub use mat3::{Mat3, Vec3};
