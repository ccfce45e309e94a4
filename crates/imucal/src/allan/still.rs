//! Is a rate log given to the Allan deviation still? The deviation reads the sensor's noise
//! from a log of a sensor at rest; motion or a trend in it is read as noise. Two tests on the
//! log's block means, each against what the log itself shows elsewhere, so that the noise a
//! still sensor has (white noise, bias instability, rate random walk, of any size) passes:
//!
//! * **motion** (`allan_motion`): the mean rate over blocks of [`BLOCK_S`] (shorter in a log
//!   of fewer than [`MIN_BLOCKS`] such blocks) jumps between neighbouring blocks by more than [`MOTION_LIMIT`]
//!   times the spread such jumps have: the robust standard deviation of the log's jumps
//!   (`1.4826 · MAD`), but at least what the white noise alone gives them and at most
//!   [`WHITE_FACTOR`] times that (`σ_w √(2/m)` for blocks of `m` samples, `σ_w` the per-sample noise from the robust
//!   spread of first differences, `/√2`), so that a log that moves most of the time is judged
//!   too. For a still sensor the jumps are Gaussian, white noise and the bias's wander alike
//!   (their spread is √2 times the Allan deviation at the block's tau, which the white noise
//!   sets at 1 s in MEMS gyros: the lab's hour-long logs give 0.95 to 1.23 times the white
//!   figure, their largest jump 3.4 to 4.4 spreads), so ten do not happen; a turn, a knock
//!   or a spike moves a block's mean by hundreds.
//! * **trend** (`allan_trend`): a least-squares line through the means of [`TREND_BLOCKS`]
//!   equal blocks changes over the log by more than [`TREND_LIMIT`] times the scatter of the
//!   block means about the line (their standard deviation, `N − 2`). White noise gives
//!   ratios under 3, flicker (bias instability) under 8 and even a pure random walk of the
//!   bias under 20 in 999 logs of 1000 (simulated); a warm-up or a temperature drift that
//!   the line follows gives hundreds.

use crate::stats::mean_std;
use crate::warning::Warning;

/// Length of a block of the motion test, s.
pub const BLOCK_S: f64 = 1.0;
/// Fewest blocks the motion test judges.
pub const MIN_BLOCKS: usize = 16;
/// A jump between neighbouring blocks beyond this many spreads of such jumps is motion.
pub const MOTION_LIMIT: f64 = 10.0;
/// The jumps' spread is taken as at least what white noise gives them, and at most this many
/// times that.
pub const WHITE_FACTOR: f64 = 3.0;
/// Blocks of the trend test.
pub const TREND_BLOCKS: usize = 20;
/// A line's change over the log beyond this many times the block means' scatter about it is
/// a trend.
pub const TREND_LIMIT: f64 = 25.0;

fn block_means(rate: &[f64], m: usize) -> Vec<f64> {
    rate.chunks_exact(m)
        .map(|c| c.iter().sum::<f64>() / m as f64)
        .collect()
}

/// The median of `v` (reordered), by selection in linear time: the middle element, or the
/// mean of the two middle ones, exactly as after a sort (a sort of every first difference of
/// an hour at 1 kHz took most of `allan`'s time).
fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    let (low, mid, _) = v.select_nth_unstable_by(n / 2, f64::total_cmp);
    let mid = *mid;
    if n % 2 == 1 {
        mid
    } else {
        let below = low.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (below + mid)
    }
}

/// The verdicts on one axis's rate samples `rate` taken every `tau0` seconds: an
/// [`Warning::AllanMotion`] and an [`Warning::AllanTrend`] when their tests fire (none for a
/// still log, or one too short to judge). `axis` and `unit` name the axis and the rate unit
/// in the warnings. Non-finite samples are the caller's to refuse; a log holding one is not
/// judged.
pub fn check_still(rate: &[f64], tau0: f64, axis: &str, unit: &str) -> Vec<Warning> {
    let mut out = Vec::new();
    if !(tau0.is_finite() && tau0 > 0.0) || rate.iter().any(|v| !v.is_finite()) {
        return out;
    }
    let n = rate.len();
    // Blocks of 1 s, shorter in a log too short for MIN_BLOCKS of them.
    let m = ((BLOCK_S / tau0).round() as usize)
        .min(n / MIN_BLOCKS)
        .max(1);
    if n / m >= MIN_BLOCKS {
        let means = block_means(rate, m);
        let jumps: Vec<f64> = means.windows(2).map(|w| w[1] - w[0]).collect();
        let mut v = jumps.clone();
        let centre = median(&mut v);
        for x in &mut v {
            *x = (*x - centre).abs();
        }
        let mut diffs: Vec<f64> = rate.windows(2).map(|w| w[1] - w[0]).collect();
        let dc = median(&mut diffs);
        for x in &mut diffs {
            *x = (*x - dc).abs();
        }
        let white =
            1.4826 * median(&mut diffs) / std::f64::consts::SQRT_2 * (2.0 / m as f64).sqrt();
        let mut sigma = 1.4826 * median(&mut v);
        if white > 0.0 {
            sigma = sigma.clamp(white, WHITE_FACTOR * white);
        }
        // Jumps that agree to rounding (a repeating pattern, not noise) cannot be judged.
        let size = rate.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if sigma > 1e-9 * size {
            let beyond: Vec<(usize, f64)> = jumps
                .iter()
                .enumerate()
                .map(|(j, d)| (j, (d - centre).abs() / sigma))
                .filter(|(_, r)| *r > MOTION_LIMIT)
                .collect();
            if let Some(&(j, ratio)) = beyond.iter().max_by(|a, b| a.1.total_cmp(&b.1)) {
                out.push(Warning::AllanMotion {
                    axis: axis.to_string(),
                    blocks: beyond.len(),
                    block_s: m as f64 * tau0,
                    at_s: (j + 1) as f64 * m as f64 * tau0,
                    jump: jumps[j],
                    ratio,
                    unit: unit.to_string(),
                });
            }
        }
    }
    let m = n / TREND_BLOCKS;
    if m >= 2 {
        let means = block_means(rate, m);
        let t: Vec<f64> = (0..TREND_BLOCKS).map(|j| j as f64).collect();
        let tm = mean_std(t.iter().copied()).mean;
        let ym = mean_std(means.iter().copied()).mean;
        let stt: f64 = t.iter().map(|x| (x - tm).powi(2)).sum();
        let slope = t
            .iter()
            .zip(&means)
            .map(|(x, y)| (x - tm) * (y - ym))
            .sum::<f64>()
            / stt;
        let resid: f64 = t
            .iter()
            .zip(&means)
            .map(|(x, y)| (y - ym - slope * (x - tm)).powi(2))
            .sum();
        let scatter = (resid / (TREND_BLOCKS - 2) as f64).sqrt();
        // The line's change from the first block's centre to the last's, scaled to the log.
        let change = slope * TREND_BLOCKS as f64;
        let ratio = if scatter > 0.0 {
            change.abs() / scatter
        } else if change != 0.0 {
            f64::INFINITY
        } else {
            0.0
        };
        if ratio > TREND_LIMIT {
            out.push(Warning::AllanTrend {
                axis: axis.to_string(),
                change,
                ratio,
                unit: unit.to_string(),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::gyro::{generate, Config};

    /// The three axes of a simulated still gyro log in deg/s.
    fn sim_axes(config: &Config) -> [Vec<f64>; 3] {
        let sim = generate(config).unwrap();
        let per_lsb = 1.0 / config.profile.gyro_lsb_per_dps;
        std::array::from_fn(|k| sim.raw.iter().map(|r| r[k] * per_lsb).collect())
    }

    /// An hour at 50 Hz of the simulator's still gyro (ICM-20948 noise density, bias
    /// instability 0.002 deg/s, rate random walk 2e-4 deg/s/√s), and of one with five times
    /// that instability and random walk: no warning on any axis.
    #[test]
    fn simulated_still_hours_pass() {
        for (seed, factor) in [(1, 1.0), (2, 1.0), (3, 5.0)] {
            let mut c = Config::new(3600.0, 50.0, seed);
            c.bias_instability *= factor;
            c.rrw *= factor;
            for (k, rate) in sim_axes(&c).iter().enumerate() {
                let w = check_still(rate, 0.02, "x", "deg/s");
                assert!(w.is_empty(), "seed {seed} axis {k}: {w:?}");
            }
        }
    }

    /// The same log with a 90 deg turn (2 s, raised cosine) is motion; with the rate ramping
    /// by 0.2 deg/s over the hour (4 times the per-sample noise) it is a trend.
    #[test]
    fn a_turn_is_motion_and_a_ramp_is_a_trend() {
        let c = Config::new(3600.0, 50.0, 4);
        let [_, still, _] = sim_axes(&c);
        let mut turned = still.clone();
        for (i, v) in turned.iter_mut().enumerate() {
            let t = i as f64 * 0.02;
            if (1000.0..1002.0).contains(&t) {
                *v += 45.0 * (1.0 - (std::f64::consts::PI * (t - 1000.0)).cos());
            }
        }
        let w = check_still(&turned, 0.02, "y", "deg/s");
        assert_eq!(w.len(), 1, "{w:?}");
        let Warning::AllanMotion { at_s, blocks, .. } = &w[0] else {
            panic!("{w:?}");
        };
        assert!((999.0..=1003.0).contains(at_s), "{at_s}");
        assert!(*blocks >= 2, "{blocks}");
        assert!(
            w[0].to_string().starts_with("axis y: not still"),
            "{}",
            w[0]
        );
        let n = still.len() as f64;
        let ramped: Vec<f64> = still
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.2 * i as f64 / n)
            .collect();
        let w = check_still(&ramped, 0.02, "z", "deg/s");
        assert_eq!(w.len(), 1, "{w:?}");
        let Warning::AllanTrend { change, .. } = &w[0] else {
            panic!("{w:?}");
        };
        assert!((change - 0.2).abs() < 0.02, "{change}");
        assert!(w[0].to_string().contains("straight line"), "{}", w[0]);
    }

    /// A log that turns most of the time (a hand turning the board back and forth through
    /// 90 deg every 4 s) is motion, though its jumps are its usual spread.
    #[test]
    fn a_log_that_moves_all_along_is_motion() {
        let c = Config::new(120.0, 50.0, 5);
        let [x, _, _] = sim_axes(&c);
        let moving: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| v + 70.0 * (std::f64::consts::PI * i as f64 * 0.02 / 2.0).sin())
            .collect();
        let w = check_still(&moving, 0.02, "x", "deg/s");
        assert!(
            matches!(w.first(), Some(Warning::AllanMotion { .. })),
            "{w:?}"
        );
        assert!(check_still(&x, 0.02, "x", "deg/s").is_empty());
    }

    /// The selection gives the sorted median exactly, for odd and even lengths, repeated
    /// values and signed data.
    #[test]
    fn the_median_by_selection_is_the_sorted_one() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for n in [1usize, 2, 3, 4, 15, 16, 1001, 1000] {
            let v: Vec<f64> = (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    ((x % 41) as f64 - 20.0) * 0.25
                })
                .collect();
            let mut sorted = v.clone();
            sorted.sort_unstable_by(f64::total_cmp);
            let want = if n % 2 == 1 {
                sorted[n / 2]
            } else {
                0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
            };
            assert_eq!(median(&mut v.clone()), want, "n = {n}");
        }
    }

    #[test]
    fn too_short_or_constant_logs_are_not_judged() {
        assert!(check_still(&[1.0; 10], 0.02, "x", "deg/s").is_empty());
        assert!(check_still(&[0.0; 5000], 0.02, "x", "deg/s").is_empty());
        assert!(check_still(&[f64::NAN; 5000], 0.02, "x", "deg/s").is_empty());
    }
}
