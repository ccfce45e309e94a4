//! Simulators with known truth: tumbles, six-position sets, still gyro logs, turns.
//!
//! Each simulator returns its data in memory (for `imucal lab` and tests) and can render it
//! as the CSV of raw counts a sensor would print, plus a [`truth::Truth`] holding the perfect
//! calibration of those counts. All randomness comes from one seeded ChaCha20 stream
//! ([`rng::SimRng`]): the same seed gives the same bytes.

pub mod course;
pub mod csv;
pub mod gyro;
pub mod motion;
pub mod multipos;
pub mod rng;
pub mod rotation;
pub mod sensor;
pub mod six_position;
pub mod truth;
pub mod tumble;
pub mod turns;
