//! Means, sample standard deviations and vector norms.
//!
//! Standard deviations use the `N − 1` (Bessel-corrected) denominator everywhere, as MATLAB's
//! `std` does, so imucal's figures compare directly with the lab's.
//!
//! # Example
//!
//! ```
//! use imucal::stats::{mean_std, norm_stats};
//!
//! let m = mean_std([1.0, 2.0, 3.0, 4.0]);
//! assert_eq!(m.mean, 2.5);
//! assert!((m.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-12); // N − 1, as MATLAB's std
//! let n = norm_stats(&[[3.0, 4.0, 0.0], [0.0, 0.0, 5.0]]);
//! assert_eq!((n.mean, n.std), (5.0, 0.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use serde::{Deserialize, Serialize};

use crate::core::mat3;

/// A mean and an `N − 1` sample standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (`N − 1` denominator; 0 for a single sample).
    pub std: f64,
}

/// A numerically stable running mean and variance (Welford's algorithm); one pass, O(1) memory.
#[derive(Debug, Clone, Copy, Default)]
pub struct Running {
    n: u64,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl Running {
    /// An empty accumulator.
    pub fn new() -> Running {
        Running {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }

    /// Adds one value.
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Adds a block of values at once: the block's mean and sum of squared deviations are
    /// computed in two passes and merged with the running ones (Chan, Golub & LeVeque):
    /// `n = nₐ + n_b`, `δ = x̄_b − x̄ₐ`, `x̄ = x̄ₐ + δ·n_b/n`, `M₂ = M₂ₐ + M₂_b + δ²·nₐ·n_b/n`.
    /// One division per block instead of one per value, and at least as accurate as
    /// [`Running::push`] on each value.
    pub fn push_block(&mut self, xs: &[f64]) {
        if xs.is_empty() {
            return;
        }
        let nb = xs.len() as f64;
        let mean_b = xs.iter().sum::<f64>() / nb;
        let (mut m2_b, mut lo, mut hi) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
        for &x in xs {
            let d = x - mean_b;
            m2_b += d * d;
            lo = lo.min(x);
            hi = hi.max(x);
        }
        self.merge(&Running {
            n: xs.len() as u64,
            mean: mean_b,
            m2: m2_b,
            min: lo,
            max: hi,
        });
    }

    /// Adds everything `other` has seen (Chan, Golub & LeVeque's merge, as in
    /// [`Running::push_block`]), so parts of a sequence can be accumulated in parallel.
    pub fn merge(&mut self, other: &Running) {
        if other.n == 0 {
            return;
        }
        let (na, nb) = (self.n as f64, other.n as f64);
        self.n += other.n;
        let n = self.n as f64;
        let delta = other.mean - self.mean;
        self.mean += delta * (nb / n);
        self.m2 += other.m2 + delta * delta * (na * nb / n);
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// Number of values seen.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// Mean of the values (NaN when empty).
    pub fn mean(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.mean
        }
    }

    /// Sample variance with the `N − 1` denominator (0 for one value, NaN when empty).
    pub fn variance(&self) -> f64 {
        match self.n {
            0 => f64::NAN,
            1 => 0.0,
            n => self.m2 / (n - 1) as f64,
        }
    }

    /// Sample standard deviation (`N − 1`).
    pub fn std(&self) -> f64 {
        self.variance().sqrt()
    }

    /// Smallest value (+inf when empty).
    pub fn min(&self) -> f64 {
        self.min
    }

    /// Largest value (−inf when empty).
    pub fn max(&self) -> f64 {
        self.max
    }

    /// Mean and standard deviation together.
    pub fn mean_std(&self) -> MeanStd {
        MeanStd {
            mean: self.mean(),
            std: self.std(),
        }
    }
}

/// Mean and `N − 1` standard deviation of a sequence.
pub fn mean_std(values: impl IntoIterator<Item = f64>) -> MeanStd {
    let mut r = Running::new();
    values.into_iter().for_each(|x| r.push(x));
    r.mean_std()
}

/// Mean and `N − 1` standard deviation of the Euclidean norms of 3-vectors.
pub fn norm_stats(samples: &[[f64; 3]]) -> MeanStd {
    mean_std(samples.iter().map(|v| mat3::norm(*v)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_halves_equal_one_pass() {
        let xs: Vec<f64> = (0..1001).map(|i| 1e6 + f64::from(i % 37) * 0.25).collect();
        let mut whole = Running::new();
        xs.iter().for_each(|x| whole.push(*x));
        let (mut left, mut right) = (Running::new(), Running::new());
        xs[..400].iter().for_each(|x| left.push(*x));
        right.push_block(&xs[400..]);
        left.merge(&right);
        left.merge(&Running::new());
        assert_eq!(left.count(), 1001);
        assert!((left.mean() - whole.mean()).abs() < 1e-9);
        assert!((left.std() - whole.std()).abs() < 1e-9 * whole.std());
        assert_eq!((left.min(), left.max()), (1e6, 1e6 + 9.0));
    }

    #[test]
    fn matches_closed_form() {
        // 1..=10: mean 5.5, variance (N−1) = 55/6.
        let m = mean_std((1..=10).map(f64::from));
        assert!((m.mean - 5.5).abs() < 1e-15);
        assert!((m.std - (55.0f64 / 6.0).sqrt()).abs() < 1e-14);
    }

    #[test]
    fn stable_with_large_offset() {
        let m = mean_std([1e9 + 4.0, 1e9 + 7.0, 1e9 + 13.0, 1e9 + 16.0]);
        assert!((m.mean - (1e9 + 10.0)).abs() < 1e-6);
        assert!((m.std - 30.0f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn blocks_match_closed_form_and_offsets() {
        // 1..=1000 in uneven blocks: mean 500.5, variance (N−1) = N(N+1)/12 = 83416.67.
        let xs: Vec<f64> = (1..=1000).map(f64::from).collect();
        let mut r = Running::new();
        for chunk in xs.chunks(97) {
            r.push_block(chunk);
        }
        r.push_block(&[]);
        assert_eq!(r.count(), 1000);
        assert!((r.mean() - 500.5).abs() < 1e-12);
        assert!((r.variance() - 1000.0 * 1001.0 / 12.0).abs() < 1e-8);
        assert_eq!((r.min(), r.max()), (1.0, 1000.0));
        // A large offset must not cost precision; mixed with single pushes.
        let mut r = Running::new();
        r.push(1e9 + 4.0);
        r.push_block(&[1e9 + 7.0, 1e9 + 13.0]);
        r.push(1e9 + 16.0);
        assert!((r.mean() - (1e9 + 10.0)).abs() < 1e-6);
        assert!((r.std() - 30.0f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn norms() {
        let m = norm_stats(&[[3.0, 4.0, 0.0], [0.0, 0.0, 7.0]]);
        assert!((m.mean - 6.0).abs() < 1e-15);
        assert!((m.std - 2f64.sqrt()).abs() < 1e-15);
    }
}
