//! Gyro bias from a still log: the per-axis mean rate, with the spread and trend that tell
//! whether the log was really still (see [`crate::gyro::still`]).

use serde::Serialize;

use crate::error::{Error, Result};
use crate::gyro::trend::linear_fit;
use crate::stats::Running;

/// Fewer still samples than this give no usable bias (at 50 Hz it is 0.2 s of data).
pub const MIN_BIAS_SAMPLES: usize = 10;

/// The bias of a gyro measured over a still period, in the rate unit of the input
/// (deg/s after `--profile` / `--scale`), for each of its `N` axes: three (x, y, z), or one
/// for a log of a single axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(bound(serialize = "[f64; N]: Serialize"))]
pub struct BiasEstimate<const N: usize = 3> {
    /// Per-axis mean rate: the bias to subtract, `b = (1/N) Σ ω_i`.
    pub bias: [f64; N],
    /// Per-axis sample standard deviation (`N − 1`) of the rate: the noise of one sample.
    pub std: [f64; N],
    /// Samples used.
    pub samples: usize,
    /// Time covered, `t_N − t_1` in seconds, when the log has a time base.
    pub duration_s: Option<f64>,
    /// Standard deviation of the first differences divided by √2, per axis: what the
    /// standard deviation would be if the samples were independent noise around a constant.
    /// Motion raises [`std`](Self::std) far above it; white noise leaves the two equal.
    pub diff_noise: [f64; N],
    /// Change of the rate over the log from a least-squares line, `slope · (t_N − t_1)`, per
    /// axis, in the rate unit (sample index stands in for time when there is no time base).
    pub trend_change: [f64; N],
    /// Standard error of the bias assuming white noise, `std / √N`, per axis.
    pub std_error: [f64; N],
}

/// Estimates the bias of a still log `samples` (the rates of its `N` axes: x, y, z, or one
/// axis); `time_s` optional time stamps (validated by the caller). `source` names the log in
/// errors.
///
/// Fails with [`Error::Degenerate`] when fewer than [`MIN_BIAS_SAMPLES`] samples are given or
/// a value is not finite.
pub fn estimate_bias<const N: usize>(
    source: &str,
    samples: &[[f64; N]],
    time_s: Option<&[f64]>,
) -> Result<BiasEstimate<N>> {
    let n = samples.len();
    if n < MIN_BIAS_SAMPLES {
        return Err(Error::Degenerate(format!(
            "{source}: {n} samples is too short a log for a bias (need at least \
             {MIN_BIAS_SAMPLES}); record the gyro still for 10 s or more"
        )));
    }
    if let Some(i) = samples
        .iter()
        .position(|v| v.iter().any(|x| !x.is_finite()))
    {
        return Err(Error::Input(format!(
            "{source}: data row {} holds a value that is not a finite number",
            i + 1
        )));
    }
    let mut acc = [Running::new(); N];
    let mut dacc = [Running::new(); N];
    for (i, v) in samples.iter().enumerate() {
        for k in 0..N {
            acc[k].push(v[k]);
            if i > 0 {
                dacc[k].push(v[k] - samples[i - 1][k]);
            }
        }
    }
    let index: Vec<f64>;
    let t: &[f64] = match time_s {
        Some(t) if t.len() == n => t,
        _ => {
            index = (0..n).map(|i| i as f64).collect();
            &index
        }
    };
    let span = t[n - 1] - t[0];
    let mut trend_change = [0.0; N];
    for (k, tc) in trend_change.iter_mut().enumerate() {
        let y: Vec<f64> = samples.iter().map(|v| v[k]).collect();
        *tc = linear_fit(t, &y).map_or(0.0, |f| f.slope * span);
    }
    let std = acc.map(|a| a.std());
    Ok(BiasEstimate {
        bias: acc.map(|a| a.mean()),
        std,
        samples: n,
        duration_s: time_s.filter(|t| t.len() == n).map(|_| span),
        diff_noise: dacc.map(|d| d.std() / std::f64::consts::SQRT_2),
        trend_change,
        std_error: std.map(|s| s / (n as f64).sqrt()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_mean_std_and_trend() {
        // x alternates 1, 3 (mean 2); y = 0.5·i (a ramp); z constant −4.
        let s: Vec<[f64; 3]> = (0..20)
            .map(|i| [if i % 2 == 0 { 1.0 } else { 3.0 }, 0.5 * i as f64, -4.0])
            .collect();
        let b = estimate_bias("t", &s, None).unwrap();
        assert!((b.bias[0] - 2.0).abs() < 1e-15);
        assert!((b.bias[1] - 4.75).abs() < 1e-14);
        assert_eq!(b.bias[2], -4.0);
        // x: 10 deviations of ±1 over N − 1 = 19: std = sqrt(20/19).
        assert!((b.std[0] - (20.0f64 / 19.0).sqrt()).abs() < 1e-14);
        // y is a ramp: the fitted change over the log is 0.5 · 19.
        assert!((b.trend_change[1] - 9.5).abs() < 1e-12);
        // z: no spread at all.
        assert_eq!(b.std[2], 0.0);
        assert_eq!(b.samples, 20);
        assert_eq!(b.duration_s, None);
    }

    /// One axis: the same figures as that axis of a three-axis log.
    #[test]
    fn one_axis_gives_the_figures_of_that_axis() {
        let s: Vec<[f64; 3]> = (0..50)
            .map(|i| [(i % 7) as f64, 0.1 * i as f64 + (i % 3) as f64, -2.0])
            .collect();
        let t: Vec<f64> = (0..50).map(|i| 0.02 * i as f64).collect();
        let three = estimate_bias("t", &s, Some(&t)).unwrap();
        let y: Vec<[f64; 1]> = s.iter().map(|v| [v[1]]).collect();
        let one = estimate_bias("t", &y, Some(&t)).unwrap();
        assert_eq!(one.bias, [three.bias[1]]);
        assert_eq!(one.std, [three.std[1]]);
        assert_eq!(one.diff_noise, [three.diff_noise[1]]);
        assert_eq!(one.trend_change, [three.trend_change[1]]);
        assert_eq!(one.duration_s, three.duration_s);
    }

    #[test]
    fn too_short_is_degenerate() {
        let e = estimate_bias("short.csv", &[[0.0; 3]; 5], None).unwrap_err();
        assert_eq!(e.exit_code(), 3);
        assert!(e.to_string().contains("short.csv"));
    }
}
