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

use crate::error::{Error, Result};

/// Most rows one simulation makes: the simulators build their data and CSV in memory (for
/// `imucal lab` and the tests), at most about 250 bytes per row, so this bounds a run to about
/// 2.5 GB. The check runs before anything is allocated.
pub const MAX_ROWS: usize = 10_000_000;

/// Checks a row count computed in `f64` (so that no product of options overflows first)
/// against [`MAX_ROWS`]; `what` names the command, `hint` the option to lower.
pub(crate) fn check_rows(what: &str, rows: f64, hint: &str) -> Result<usize> {
    if rows.is_nan() || rows > MAX_ROWS as f64 {
        return Err(Error::Input(format!(
            "{what}: that is {rows:.4e} rows, more than the simulator makes in one run \
             ({MAX_ROWS}, about 2.5 GB of memory); {hint}"
        )));
    }
    Ok(rows.max(0.0) as usize)
}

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
