//! Still-sample selection for tumbles recorded by hand: an accelerometer measures gravity
//! only while it is still, so samples taken while the hand moved it (linear acceleration,
//! about 0.15 g RMS in a real hand tumble, a hundred times the sensor's noise) bend the fit.
//!
//! The gate is a window variance test: sample `i` is still when the samples of the centred
//! window of `w` samples around it scatter (RMS distance from the window's mean, all three
//! axes) by at most [`STILL_FACTOR`] times the scatter of the quietest tenth of all windows,
//! which is the sensor's noise when at least a tenth of the recording was still.

use crate::core::mat3::Vec3;
use crate::error::{Error, Result};

/// A window is still when it scatters by at most this many times the quietest decile's.
pub const STILL_FACTOR: f64 = 3.0;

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
        assert!(still_samples(&x[..10], 20).is_err());
    }
}
