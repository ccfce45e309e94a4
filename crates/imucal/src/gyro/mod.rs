//! Gyroscope analyses: bias from a still period, drift of the integrated angle, scale factor
//! from turns.
//!
//! All routines take rates in whatever physical unit the caller converted the raw counts to
//! (deg/s with `--profile` or `--scale 0.0076336`); angles come out in that unit times seconds
//! (degrees for deg/s). Each submodule does one job:
//!
//! * [`integrate`]: trapezoid-rule integration (`cumtrapz`) and time-stamp validation;
//! * [`trend`]: least-squares straight line through a series;
//! * [`bias`]: per-axis mean and standard deviation of a still log;
//! * [`still`]: is a "still" log really still?
//! * [`mod@drift`]: bias-corrected rate and integrated angle over a long still log;
//! * [`scale`]: the scale factor from a turn through a known angle.
//!
//! # Example
//!
//! ```
//! use imucal::gyro::estimate_bias;
//! use imucal::sim::gyro::{generate, Config};
//!
//! // Ten still seconds at 50 Hz from the simulator, with a known bias, converted to deg/s.
//! let mut config = Config::new(10.0, 50.0, 3);
//! config.bias_dps = Some([0.8, -1.2, 0.45]);
//! let sim = generate(&config)?;
//! let per_lsb = 1.0 / config.profile.gyro_lsb_per_dps;
//! let rate: Vec<[f64; 3]> = sim.raw.iter().map(|r| r.map(|c| c * per_lsb)).collect();
//! let b = estimate_bias("still.csv", &rate, Some(&sim.time_s))?;
//! for (got, want) in b.bias.iter().zip([0.8, -1.2, 0.45]) {
//!     assert!((got - want).abs() < 0.05, "bias {got} against {want} deg/s");
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bias;
pub mod drift;
pub mod integrate;
pub mod scale;
pub mod still;
pub mod trend;

pub use bias::{estimate_bias, BiasEstimate, MIN_BIAS_SAMPLES};
pub use drift::{drift, Drift};
pub use integrate::{check_time_stamps, cumtrapz, cumtrapz_uniform, rate_mismatch};
pub use scale::{scale_factor_warning, turn_scale, Axis, Turn, TurnKind, TurnPair};
pub use still::{check_still, check_still_axes, Stillness};
pub use trend::{linear_fit, LineFit};
