//! Calibration fits: the 2-D ellipse, naive six-position and min/max, and 3-D ellipsoids.
//!
//! # Example
//!
//! ```
//! use imucal::fit::ellipsoid::{fit, Field, FitOptions, Model};
//!
//! // Points on a sphere of radius 2 around (0.1, -0.2, 0.3): the sphere model recovers both.
//! let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
//! let samples: Vec<[f64; 3]> = (0..200)
//!     .map(|i| {
//!         let z = 1.0 - 2.0 * (i as f64 + 0.5) / 200.0;
//!         let r = (1.0 - z * z).sqrt();
//!         let (s, c) = (golden * i as f64).sin_cos();
//!         [0.1 + 2.0 * r * c, -0.2 + 2.0 * r * s, 0.3 + 2.0 * z]
//!     })
//!     .collect();
//! let opts = FitOptions { model: Model::Sphere, field: Field::Value(1.0), ..FitOptions::default() };
//! let cal = fit(&samples, &opts)?;
//! assert!((cal.offset[0] - 0.1).abs() < 1e-9 && (cal.offset[2] - 0.3).abs() < 1e-9);
//! assert!((cal.matrix[0][0] - 0.5).abs() < 1e-9); // gain 1/2 brings radius 2 to 1
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod accuracy;
mod constraint;
pub mod coverage;
pub mod ellipse;
pub mod ellipsoid;
pub mod lm;
mod model;
pub mod naive;
pub mod naive_still;
mod orthogonal;
mod parallel;
pub mod quadric;
mod radial;
pub mod still;
