//! Simulators with known truth: tumbles, six-position sets, still gyro logs, turns.
//!
//! Each simulator returns its data in memory (for `imucal lab` and tests) and can render it
//! as the CSV of raw counts a sensor would print, plus a [`truth::Truth`] holding the perfect
//! calibration of those counts. All randomness comes from one seeded ChaCha20 stream
//! ([`rng::SimRng`]): the same seed gives the same bytes.
//!
//! # Example
//!
//! ```
//! use imucal::sim::tumble::{generate, Config};
//!
//! // 500 orientations of a simulated ICM-20948; the same seed gives the same bytes.
//! let data = generate(&Config::new(500, 42))?;
//! assert_eq!(data.accel_raw.len(), 500);
//! assert!(data.to_csv().starts_with("ax,ay,az,mx,my,mz\n"));
//! assert_eq!(data.to_csv(), generate(&Config::new(500, 42))?.to_csv());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod course;
pub mod csv;
pub mod gyro;
pub mod motion;
pub mod rng;
pub mod rotation;
pub mod sensor;
pub mod six_position;
pub mod truth;
pub mod tumble;
pub mod turns;
