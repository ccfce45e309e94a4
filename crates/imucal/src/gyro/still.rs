//! Is a "still" log still? Three tests on a [`BiasEstimate`], each a ratio against what a
//! motionless sensor would show:
//!
//! * **wander**: `std / diff_noise`. For independent noise around a constant the spread of
//!   the samples equals the spread of first differences over √2 (ratio ≈ 1). Motion is slow
//!   compared with the sample rate, so it raises the spread but hardly the differences: a
//!   turn gives ratios of 2 to 20. Warned above [`WANDER_LIMIT`].
//! * **trend**: the fitted change of the rate over the log divided by the per-sample std.
//!   Bias instability over an hour of the lab's MPU-9250 log gives 0.6; a slow rotation
//!   gives far more. Warned above [`TREND_LIMIT`].
//! * **noise**: `std / σ_datasheet` with `σ_datasheet = ND · √(f_s / 2)` from the profile's
//!   rate noise density ND ((deg/s)/√Hz) over the Nyquist band of the sample rate `f_s`.
//!   Warned above [`NOISE_LIMIT`] (a wrong scale, vibration, or a sensor that is not still).
//!   This test alone sets [`Stillness::noisy`], not `still = false`: the lab's BNO055 logs are
//!   white noise (wander ratio 1.0) at 14 to 60 times the datasheet figure.

use serde::Serialize;

use crate::gyro::bias::BiasEstimate;
use crate::warning::Warning;

/// `std / diff_noise` above this means the rate wandered: the sensor moved.
pub const WANDER_LIMIT: f64 = 1.5;
/// `|trend change| / std` above this means the rate trended over the log.
pub const TREND_LIMIT: f64 = 2.0;
/// `std / σ_datasheet` above this means far noisier than the sensor should be.
pub const NOISE_LIMIT: f64 = 5.0;

/// Per-sample rate noise a datasheet predicts: `noise_density · √(rate_hz / 2)`
/// (noise density in unit/√Hz, result in unit).
pub fn datasheet_noise(noise_density: f64, rate_hz: f64) -> f64 {
    noise_density * (rate_hz / 2.0).sqrt()
}

/// The verdict on a still log of `N` axes (three, or one).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(bound(serialize = "[f64; N]: Serialize"))]
pub struct Stillness<const N: usize = 3> {
    /// True when neither the wander nor the trend test fired.
    pub still: bool,
    /// True when the noise test fired (far noisier than the datasheet; the log may still
    /// be still, e.g. a wrong profile or a noisier part than its datasheet).
    pub noisy: bool,
    /// Per-axis `std / diff_noise`.
    pub wander_ratio: [f64; N],
    /// Per-axis `|trend change| / std`.
    pub trend_ratio: [f64; N],
    /// Per-axis `std / σ_datasheet`, when an expected noise was given.
    pub noise_ratio: Option<[f64; N]>,
    /// One warning per test that fired, naming the axis and the figures.
    pub warnings: Vec<Warning>,
}

/// `a / b`, and 1.0 for 0/0 (no spread and no noise: the spread is the noise).
fn ratio(a: f64, b: f64) -> f64 {
    crate::stats::ratio(a, b, 1.0)
}

/// Checks a bias estimate of the x, y and z axes for stillness; `expected_std` is the
/// datasheet's per-sample noise in the same unit (see [`datasheet_noise`]), if known.
pub fn check_still(est: &BiasEstimate, expected_std: Option<f64>) -> Stillness {
    check_still_axes(est, expected_std, ["x", "y", "z"])
}

/// [`check_still`] for a log of `N` axes named `axes` in the warnings (`["x", "y", "z"]`, or
/// the one axis of a single-axis log).
pub fn check_still_axes<const N: usize>(
    est: &BiasEstimate<N>,
    expected_std: Option<f64>,
    axes: [&str; N],
) -> Stillness<N> {
    let wander_ratio: [f64; N] = std::array::from_fn(|k| ratio(est.std[k], est.diff_noise[k]));
    let trend_ratio: [f64; N] = std::array::from_fn(|k| {
        if est.std[k] > 0.0 {
            est.trend_change[k].abs() / est.std[k]
        } else {
            0.0
        }
    });
    let noise_ratio = expected_std
        .filter(|s| *s > 0.0)
        .map(|s| est.std.map(|x| x / s));
    let mut warnings = Vec::new();
    let mut moving = false;
    let mut noisy = false;
    for k in 0..N {
        if wander_ratio[k] > WANDER_LIMIT {
            moving = true;
            warnings.push(Warning::Wanders {
                axis: axes[k].to_string(),
                ratio: wander_ratio[k],
                std: est.std[k],
                diff_noise: est.diff_noise[k],
            });
        }
        if trend_ratio[k] > TREND_LIMIT {
            moving = true;
            warnings.push(Warning::Trending {
                axis: axes[k].to_string(),
                change: est.trend_change[k],
                ratio: trend_ratio[k],
            });
        }
        if let (Some(r), Some(s)) = (noise_ratio, expected_std) {
            if r[k] > NOISE_LIMIT {
                noisy = true;
                warnings.push(Warning::NoisierThanDatasheet {
                    axis: axes[k].to_string(),
                    std: est.std[k],
                    ratio: r[k],
                    datasheet: s,
                });
            }
        }
    }
    Stillness {
        still: !moving,
        noisy,
        wander_ratio,
        trend_ratio,
        noise_ratio,
        warnings,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gyro::bias::estimate_bias;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn noise(n: usize, sigma: f64, seed: u64) -> Vec<[f64; 3]> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let d = Normal::new(0.0, sigma).unwrap();
        (0..n)
            .map(|_| [d.sample(&mut rng), d.sample(&mut rng), d.sample(&mut rng)])
            .collect()
    }

    #[test]
    fn white_noise_is_still() {
        let s = noise(5000, 0.07, 1);
        let b = estimate_bias("sim", &s, None).unwrap();
        let v = check_still(&b, Some(datasheet_noise(0.01, 50.0)));
        assert!(v.still && !v.noisy, "{:?}", v.warnings);
        for r in v.wander_ratio {
            assert!((r - 1.0).abs() < 0.05, "{r}");
        }
    }

    #[test]
    fn a_turn_is_not_still() {
        // A 90 deg turn about y in 2 s (raised-cosine rate) inside 10 s at 50 Hz.
        let mut s = noise(500, 0.07, 2);
        for (i, v) in s.iter_mut().enumerate() {
            let t = i as f64 / 50.0;
            if (4.0..6.0).contains(&t) {
                v[1] += 45.0 * (1.0 - (std::f64::consts::PI * (t - 4.0)).cos());
            }
        }
        let b = estimate_bias("sim", &s, None).unwrap();
        let v = check_still(&b, None);
        assert!(!v.still);
        assert!(v
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::Wanders { axis, .. } if axis == "y")));
        assert!(v
            .warnings
            .iter()
            .any(|w| w.to_string().starts_with("axis y")));
        assert!(!v
            .warnings
            .iter()
            .any(|w| w.to_string().starts_with("axis x")));
    }

    #[test]
    fn a_ramp_is_trending_and_noise_is_compared() {
        let mut s = noise(3000, 0.05, 3);
        for (i, v) in s.iter_mut().enumerate() {
            v[2] += 0.5 * i as f64 / 3000.0;
        }
        let b = estimate_bias("sim", &s, None).unwrap();
        let v = check_still(&b, Some(0.001));
        assert!(!v.still && v.noisy);
        assert!(v
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::Trending { axis, .. } if axis == "z")));
        assert!(v
            .warnings
            .iter()
            .any(|w| w.to_string().contains("trending")));
        assert!(v
            .warnings
            .iter()
            .any(|w| w.kind() == "noisier_than_datasheet" && w.to_string().contains("datasheet")));
        // Noise alone does not make a log "not still".
        let quiet = estimate_bias("sim", &noise(3000, 0.05, 4), None).unwrap();
        let v = check_still(&quiet, Some(0.001));
        assert!(v.still && v.noisy, "{:?}", v.warnings);
    }
}
