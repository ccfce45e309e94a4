//! Still-sample selection for tumbles recorded by hand: an accelerometer measures gravity
//! only while it is still, so samples taken while the hand moved it (linear acceleration,
//! about 0.15 g RMS in a real hand tumble, a hundred times the sensor's noise) bend the fit.
//!
//! The gate is a window variance test: sample `i` is still when the samples of the centred
//! window of `w` samples around it scatter (RMS distance from the window's mean, all three
//! axes) by at most [`STILL_FACTOR`] times the scatter of the quietest tenth of all windows,
//! which is the sensor's noise when at least a tenth of the recording was still.
//!
//! Where the log also holds the gyroscope, [`gyro_still`] gates on the angular rate instead:
//! sample `i` is still when the rate, less the gyro's bias (the per-axis median of the
//! slower half of the rates), stays at most `max_rate` over the centred window of [`GYRO_WINDOW`] samples around
//! it. The window covers the moments a turn starts and stops, where the hand accelerates the
//! sensor most.

use crate::core::mat3::Vec3;
use crate::error::{Error, Result};

/// A window is still when it scatters by at most this many times the quietest decile's.
pub const STILL_FACTOR: f64 = 3.0;

/// The samples around each one (itself included) whose rate [`gyro_still`] checks.
pub const GYRO_WINDOW: usize = 5;

/// Which samples are still (`true`) by the gyro gate: `rates` the angular rate of each sample
/// (any unit; `max_rate` in the same), the bias removed as the per-axis median of the slower
/// half of the samples. Fails on a
/// `max_rate` that is not a positive number, on a non-finite rate, or without samples.
pub fn gyro_still(rates: &[Vec3], max_rate: f64) -> Result<Vec<bool>> {
    if !(max_rate.is_finite() && max_rate > 0.0) {
        return Err(Error::Input(format!(
            "--gyro-max {max_rate}: the largest angular rate must be a positive number"
        )));
    }
    if rates.is_empty() {
        return Err(Error::Input("the log holds no gyro samples".into()));
    }
    if let Some(i) = rates.iter().position(|r| r.iter().any(|v| !v.is_finite())) {
        return Err(Error::Input(format!(
            "the gyro sample of row {} is not a finite number",
            i + 1
        )));
    }
    // The bias: the per-axis median over the slower half of the samples (by |rate|), so
    // that turns at a steady rate, however long, do not pull it.
    let mut by_rate: Vec<(f64, usize)> = rates
        .iter()
        .enumerate()
        .map(|(i, r)| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2], i))
        .collect();
    let half_n = by_rate.len().div_ceil(2);
    by_rate.select_nth_unstable_by(half_n - 1, |a, b| a.0.total_cmp(&b.0));
    let slower = &by_rate[..half_n];
    let bias: Vec3 = [0, 1, 2].map(|k| {
        let mut v: Vec<f64> = slower.iter().map(|(_, i)| rates[*i][k]).collect();
        let mid = v.len() / 2;
        *v.select_nth_unstable_by(mid, f64::total_cmp).1
    });
    let slow: Vec<bool> = rates
        .iter()
        .map(|r| {
            let d = [r[0] - bias[0], r[1] - bias[1], r[2] - bias[2]];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() <= max_rate
        })
        .collect();
    let n = rates.len();
    let half = GYRO_WINDOW / 2;
    // Fast samples before each index: a window is still when it holds none.
    let mut fast = vec![0usize; n + 1];
    for (i, s) in slow.iter().enumerate() {
        fast[i + 1] = fast[i] + usize::from(!s);
    }
    Ok((0..n)
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(half), (i + half + 1).min(n));
            fast[hi] == fast[lo]
        })
        .collect())
}

/// Which samples are still (`true`), by the window test with windows of `window` samples.
/// Fails unless `3 <= window <= samples.len()`.
pub fn still_samples(samples: &[Vec3], window: usize) -> Result<Vec<bool>> {
    let n = samples.len();
    if window < 3 || window > n {
        return Err(Error::Input(format!(
            "--still {window}: the window must hold between 3 and the {n} samples of the log"
        )));
    }
    // Prefix sums of the samples shifted by their mean (so that the squares lose no digits).
    let mean = samples.iter().fold([0.0; 3], |s, x| {
        [
            s[0] + x[0] / n as f64,
            s[1] + x[1] / n as f64,
            s[2] + x[2] / n as f64,
        ]
    });
    let mut s1 = vec![[0.0f64; 3]; n + 1];
    let mut s2 = vec![0.0f64; n + 1];
    for (i, x) in samples.iter().enumerate() {
        let d = [x[0] - mean[0], x[1] - mean[1], x[2] - mean[2]];
        for k in 0..3 {
            s1[i + 1][k] = s1[i][k] + d[k];
        }
        s2[i + 1] = s2[i] + d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    }
    let half = window / 2;
    let scatter: Vec<f64> = (0..n)
        .map(|i| {
            let lo = i.saturating_sub(half).min(n - window);
            let hi = lo + window;
            let m = window as f64;
            let sum: f64 = (0..3).map(|k| (s1[hi][k] - s1[lo][k]).powi(2)).sum();
            ((s2[hi] - s2[lo] - sum / m) / m).max(0.0).sqrt()
        })
        .collect();
    let mut sorted = scatter.clone();
    let tenth = n / 10;
    let (_, quiet, _) = sorted.select_nth_unstable_by(tenth, f64::total_cmp);
    let limit = STILL_FACTOR * *quiet;
    Ok(scatter.iter().map(|s| *s <= limit).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::rng::SimRng;

    /// Still stretches with noise 0.002, moving stretches with 0.15 of motion on top: the gate
    /// keeps the still samples and drops the moving ones (but for the window's edges).
    #[test]
    fn keeps_still_and_drops_moving_samples() {
        let mut rng = SimRng::new(9);
        let mut x = Vec::new();
        let mut moving = Vec::new();
        for seg in 0..20 {
            let m = seg % 2 == 1;
            for _ in 0..200 {
                let g = rng.gaussian3();
                let a = if m { rng.gaussian3() } else { [0.0; 3] };
                x.push([
                    0.002 * g[0] + 0.15 * a[0],
                    0.002 * g[1] + 0.15 * a[1],
                    1.0 + 0.002 * g[2] + 0.15 * a[2],
                ]);
                moving.push(m);
            }
        }
        let keep = still_samples(&x, 20).unwrap();
        let kept_moving = keep.iter().zip(&moving).filter(|(k, m)| **k && **m).count();
        let kept_still = keep
            .iter()
            .zip(&moving)
            .filter(|(k, m)| **k && !**m)
            .count();
        assert!(kept_moving < 40, "{kept_moving}");
        assert!(kept_still > 1800, "{kept_still}");
        assert!(still_samples(&x, 2).is_err());
        assert!(gyro_still(&x, 0.0).is_err());
        assert!(still_samples(&x[..10], 20).is_err());
    }

    /// Still rates (noise 0.1 deg/s about a bias of (−2.9, 1.3, 0.03) deg/s) with turns of
    /// 40 deg/s between them: the gate keeps the still samples but the two next to each turn,
    /// and drops every turning one.
    #[test]
    fn gyro_gate_drops_turns_and_their_edges() {
        let mut rng = SimRng::new(10);
        let bias = [-2.9, 1.3, 0.03];
        let mut rates = Vec::new();
        let mut turning = Vec::new();
        for seg in 0..10 {
            let m = seg % 2 == 1;
            for _ in 0..100 {
                let g = rng.gaussian3();
                let w = if m { 40.0 } else { 0.0 };
                rates.push([
                    bias[0] + 0.1 * g[0] + w,
                    bias[1] + 0.1 * g[1],
                    bias[2] + 0.1 * g[2],
                ]);
                turning.push(m);
            }
        }
        let keep = gyro_still(&rates, 5.0).unwrap();
        assert!(keep.iter().zip(&turning).all(|(k, t)| !(*k && *t)));
        let kept = keep.iter().filter(|k| **k).count();
        // 5 still stretches of 100, less 2 samples at each of the 9 edges.
        assert_eq!(kept, 500 - 2 * 9);
        assert!(gyro_still(&rates, f64::NAN).is_err());
        assert!(gyro_still(&[[f64::NAN, 0.0, 0.0]], 5.0).is_err());
    }
}
