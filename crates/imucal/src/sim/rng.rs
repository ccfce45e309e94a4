//! The simulators' only source of randomness: a seeded ChaCha20 stream.
//!
//! Every simulator takes a `u64` seed and draws from one [`SimRng`], so the same seed gives
//! the same numbers, and the same bytes in the files written from them, on every run. The
//! operating system's randomness is never used.

use crate::threads::{spawn_or_run, Task};
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// Box–Muller pairs from which [`SimRng::gaussians`] uses a second thread.
const PARALLEL_PAIRS: usize = 1 << 14;

/// A seeded random stream: uniform and Gaussian variates.
#[derive(Debug, Clone)]
pub struct SimRng {
    inner: ChaCha20Rng,
    spare: Option<f64>,
}

impl SimRng {
    /// The stream for `seed` (ChaCha20 seeded by `seed_from_u64`).
    pub fn new(seed: u64) -> SimRng {
        SimRng {
            inner: ChaCha20Rng::seed_from_u64(seed),
            spare: None,
        }
    }

    /// A uniform variate in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.inner.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform variate in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A standard normal variate (mean 0, standard deviation 1), by the Box–Muller transform
    /// `sqrt(-2 ln u1) · (cos, sin)(2π u2)`; the second value of each pair is kept for the next
    /// call.
    pub fn gaussian(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // 1 − u lies in (0, 1], so the logarithm is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    /// Fills `out` with the next `out.len()` standard normal variates: the values of as many
    /// [`gaussian`](Self::gaussian) calls, to the bit, and the stream left where those calls
    /// would leave it. Long runs are computed on two threads: ChaCha20 can start anywhere in
    /// its stream, and the `j`-th Box–Muller pair from here takes the stream's 32-bit words
    /// `4j..4j + 4` (two 64-bit draws).
    pub fn gaussians(&mut self, out: &mut [f64]) {
        let out = match out {
            [] => return,
            [first, rest @ ..] if self.spare.is_some() => {
                *first = self.spare.take().unwrap_or_default();
                rest
            }
            all => all,
        };
        let pairs = out.len().div_ceil(2);
        let start = self.inner.get_word_pos();
        // The first `split` pairs here, the rest on a second thread from their own position.
        let split = if pairs >= PARALLEL_PAIRS {
            pairs / 2
        } else {
            pairs
        };
        let (mine, theirs) = out.split_at_mut((2 * split).min(out.len()));
        let spare = std::thread::scope(|s| {
            let job = (!theirs.is_empty()).then(|| {
                let mut other = self.clone();
                other.inner.set_word_pos(start + 4 * split as u128);
                spawn_or_run(s, move || other.pairs_into(theirs))
            });
            let spare = self.pairs_into(mine);
            job.map_or(spare, Task::join)
        });
        self.inner.set_word_pos(start + 4 * pairs as u128);
        self.spare = spare;
    }

    /// Box–Muller pairs into `out`, in order; the unused second value of the last pair when
    /// `out`'s length is odd.
    fn pairs_into(&mut self, out: &mut [f64]) -> Option<f64> {
        let mut spare = None;
        for p in out.chunks_mut(2) {
            let (a, b) = (self.gaussian(), self.spare.take());
            p[0] = a;
            match p.get_mut(1) {
                Some(v) => *v = b.unwrap_or_default(),
                None => spare = b,
            }
        }
        spare
    }

    /// Three independent standard normal variates.
    pub fn gaussian3(&mut self) -> [f64; 3] {
        [self.gaussian(), self.gaussian(), self.gaussian()]
    }

    /// An independent stream derived from this one (for a sub-simulation whose number of
    /// draws must not shift the draws of the rest).
    pub fn fork(&mut self) -> SimRng {
        SimRng::new(self.inner.next_u64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream() {
        let mut a = SimRng::new(7);
        let mut b = SimRng::new(7);
        let mut c = SimRng::new(8);
        let xa: Vec<f64> = (0..100).map(|_| a.gaussian()).collect();
        let xb: Vec<f64> = (0..100).map(|_| b.gaussian()).collect();
        let xc: Vec<f64> = (0..100).map(|_| c.gaussian()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }

    #[test]
    fn a_run_of_gaussians_is_the_same_as_one_call_at_a_time() {
        // Odd and even lengths, short and long (two threads), after a spare and after an odd
        // number of uniform draws.
        for (len, uniforms, spare) in [
            (0, 0, true),
            (1, 0, false),
            (1, 0, true),
            (7, 3, true),
            (8, 1, false),
            (100_001, 0, true),
            (100_000, 5, false),
        ] {
            let mut one = SimRng::new(len as u64 + 3);
            for _ in 0..uniforms {
                one.uniform();
            }
            if spare {
                one.gaussian();
            }
            let mut run = one.clone();
            let want: Vec<u64> = (0..len).map(|_| one.gaussian().to_bits()).collect();
            let mut got = vec![0.0; len];
            run.gaussians(&mut got);
            assert_eq!(
                got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                want,
                "len {len}"
            );
            // The stream goes on the same way: the spare, then fresh pairs, then uniforms.
            for _ in 0..3 {
                assert_eq!(
                    run.gaussian().to_bits(),
                    one.gaussian().to_bits(),
                    "len {len}"
                );
            }
            assert_eq!(
                run.uniform().to_bits(),
                one.uniform().to_bits(),
                "len {len}"
            );
        }
    }

    #[test]
    fn moments_are_right() {
        // Mean and variance of 200 000 draws against their exact values, with tolerances of
        // about five standard errors.
        let mut r = SimRng::new(1);
        let n = 200_000;
        let u: Vec<f64> = (0..n).map(|_| r.uniform()).collect();
        let mean = u.iter().sum::<f64>() / n as f64;
        let var = u.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!((mean - 0.5).abs() < 5.0 * (1.0 / 12.0f64 / n as f64).sqrt());
        assert!((var - 1.0 / 12.0).abs() < 0.002);
        assert!(u.iter().all(|&x| (0.0..1.0).contains(&x)));

        let g: Vec<f64> = (0..n).map(|_| r.gaussian()).collect();
        let mean = g.iter().sum::<f64>() / n as f64;
        let var = g.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let kurt = g.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n as f64 / var.powi(2);
        assert!(mean.abs() < 5.0 / (n as f64).sqrt(), "mean {mean}");
        assert!(
            (var - 1.0).abs() < 5.0 * (2.0 / n as f64).sqrt(),
            "var {var}"
        );
        assert!((kurt - 3.0).abs() < 0.05, "kurtosis {kurt}");
        // Tail mass beyond 2 sigma: 4.55 %.
        let tail = g.iter().filter(|x| x.abs() > 2.0).count() as f64 / n as f64;
        assert!((tail - 0.0455).abs() < 0.003, "tail {tail}");
    }
}
