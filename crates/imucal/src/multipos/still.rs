//! Still-interval detection on the accelerometer, as imu_tk does it.
//!
//! For each sample `i` the per-axis sample variance (divisor `w − 1`) over the centred window
//! of `w` samples `[i − h, i + h]` (`w = 2h + 1`, odd, at least 11) is taken and its norm
//!
//! ```text
//! ς(i) = √(var_x² + var_y² + var_z²)        (LSB², the raw counts squared)
//! ```
//!
//! compared with a threshold: the runs of consecutive samples with `ς < threshold` are the
//! still intervals. Samples within `h` of either end have no full window and are never still.
//! The threshold is a multiple of `ς` over an initial still period (imu_tk's "init static
//! interval"), so it scales with the sensor's noise; [`super::calibrate`] sweeps the multiple
//! and keeps the one whose accelerometer fit is best.

/// A half-open range of sample indices `[start, end)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Interval {
    /// First sample.
    pub start: usize,
    /// One past the last sample.
    pub end: usize,
}

impl Interval {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// Whether the interval holds no sample.
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }
}

/// The window length used for `window_samples` requested: odd, at least 11 (imu_tk's rule).
pub fn window_len(window_samples: usize) -> usize {
    let w = window_samples.max(11);
    if w.is_multiple_of(2) {
        w + 1
    } else {
        w
    }
}

/// `ς(i)` for every sample (see the module docs); `+∞` where the window does not fit.
///
/// Running sums over the window, shifted by the first sample so that raw counts near 32768
/// keep their precision: `O(n)` whatever the window.
pub fn variance_norm(samples: &[[f64; 3]], window: usize) -> Vec<f64> {
    let w = window_len(window);
    let n = samples.len();
    let mut out = vec![f64::INFINITY; n];
    if n < w {
        return out;
    }
    let h = w / 2;
    let shift = samples[0];
    let mut s1 = [0.0; 3];
    let mut s2 = [0.0; 3];
    let add = |s1: &mut [f64; 3], s2: &mut [f64; 3], v: &[f64; 3], sign: f64| {
        for a in 0..3 {
            let d = v[a] - shift[a];
            s1[a] += sign * d;
            s2[a] += sign * d * d;
        }
    };
    for v in &samples[..w] {
        add(&mut s1, &mut s2, v, 1.0);
    }
    let wf = w as f64;
    for i in h..n - h {
        if i > h {
            add(&mut s1, &mut s2, &samples[i + h], 1.0);
            add(&mut s1, &mut s2, &samples[i - h - 1], -1.0);
        }
        let mut q = 0.0;
        for a in 0..3 {
            let var = ((s2[a] - s1[a] * s1[a] / wf) / (wf - 1.0)).max(0.0);
            q += var * var;
        }
        out[i] = q.sqrt();
    }
    out
}

/// `ς` of one block of samples (the whole block is the window), e.g. the initial still period.
pub fn block_variance_norm(samples: &[[f64; 3]]) -> f64 {
    let n = samples.len();
    if n < 2 {
        return f64::INFINITY;
    }
    let mut mean = [0.0; 3];
    for v in samples {
        for a in 0..3 {
            mean[a] += v[a];
        }
    }
    mean = mean.map(|m| m / n as f64);
    let mut var = [0.0; 3];
    for v in samples {
        for a in 0..3 {
            var[a] += (v[a] - mean[a]).powi(2);
        }
    }
    var.iter()
        .map(|s| (s / (n - 1) as f64).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The runs where `sigma < threshold`, keeping those of at least `min_len` samples.
pub fn detect(sigma: &[f64], threshold: f64, min_len: usize) -> Vec<Interval> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, s) in sigma.iter().enumerate() {
        match (start, *s < threshold) {
            (None, true) => start = Some(i),
            (Some(b), false) => {
                if i - b >= min_len.max(1) {
                    out.push(Interval { start: b, end: i });
                }
                start = None;
            }
            _ => {}
        }
    }
    if let Some(b) = start {
        if sigma.len() - b >= min_len.max(1) {
            out.push(Interval {
                start: b,
                end: sigma.len(),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The running variance equals the two-pass variance of each window.
    #[test]
    fn running_variance_matches_two_pass() {
        let mut g = crate::testing::Lcg(7);
        let samples: Vec<[f64; 3]> = (0..400)
            .map(|i| {
                std::array::from_fn(|a| {
                    32768.0 + (g.next_u64() >> 40) as f64 / 1e5 + (i * (a + 1)) as f64 * 0.01
                })
            })
            .collect();
        let s = variance_norm(&samples, 20);
        assert_eq!(window_len(20), 21);
        for (i, v) in s.iter().enumerate() {
            if !(10..390).contains(&i) {
                assert!(v.is_infinite());
            } else {
                let b = block_variance_norm(&samples[i - 10..=i + 10]);
                assert!((v - b).abs() < 1e-9 * b, "{i}: {v} vs {b}");
            }
        }
    }

    /// Steps between constant levels: the runs away from the steps are found, short ones
    /// dropped.
    #[test]
    fn finds_runs_between_motion() {
        let mut sigma = vec![1.0; 100];
        sigma.extend(vec![50.0; 20]);
        sigma.extend(vec![1.0; 5]);
        sigma.extend(vec![50.0; 20]);
        sigma.extend(vec![2.0; 60]);
        let iv = detect(&sigma, 3.0, 10);
        assert_eq!(
            iv,
            vec![
                Interval { start: 0, end: 100 },
                Interval {
                    start: 145,
                    end: 205
                }
            ]
        );
        assert!(detect(&sigma, 0.5, 1).is_empty());
    }
}
