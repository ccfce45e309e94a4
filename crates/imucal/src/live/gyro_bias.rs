//! The `gyro-bias` mode: a still board until the gyro's bias is known well enough. Each
//! update estimates the bias of every sample so far with [`crate::gyro::estimate_bias`]
//! and judges the samples still with [`crate::gyro::check_still`] (the judgement of
//! `imucal gyro bias`); the session is good when the samples are still and the largest
//! per-axis standard error of the bias, `σ_k / √N`, is at most the limit.

use super::event::Criterion;
use crate::core::mat3::Vec3;
use crate::gyro::still::{TREND_LIMIT, WANDER_LIMIT};
use crate::gyro::{check_still, estimate_bias, BiasEstimate, Stillness, MIN_BIAS_SAMPLES};

/// The default limit of the bias's standard error, deg/s (`--max-bias-se`): a tenth of
/// the bias instability of a consumer MEMS gyro; about 20 s still at 100 Hz for an
/// MPU-9250 (noise 0.1 deg/s per sample).
pub const DEFAULT_MAX_BIAS_SE: f64 = 0.01;

/// Below this many samples the advice does not name motion: the still tests' ratios of a
/// few samples scatter past their limits by chance (at 11 samples a still log's wander
/// ratio can reach 1.5). The criteria still judge every update.
pub const MOTION_ADVICE_SAMPLES: usize = 100;

/// The bias and the still judgement of `samples` (input units); `None` below
/// [`MIN_BIAS_SAMPLES`]. The trend is fitted against the sample index.
pub fn judge(samples: &[Vec3]) -> Option<(BiasEstimate, Stillness)> {
    let est = estimate_bias("live", samples, None).ok()?;
    let still = check_still(&est, None);
    Some((est, still))
}

fn largest(v: &[f64; 3]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// The criteria of `--until good` in gyro-bias mode: `wander` and `trend` (the largest
/// per-axis ratio of `imucal gyro bias`'s still tests, limits [`WANDER_LIMIT`] and
/// [`TREND_LIMIT`]) and `bias_std_error` (the largest per-axis standard error, input rate
/// unit, at most `max_se`).
pub fn criteria(judged: Option<&(BiasEstimate, Stillness)>, max_se: f64) -> Vec<Criterion> {
    let wander = judged.map(|(_, s)| largest(&s.wander_ratio));
    let trend = judged.map(|(_, s)| largest(&s.trend_ratio));
    let se = judged.map(|(e, _)| largest(&e.std_error));
    vec![
        Criterion {
            name: "wander",
            value: wander,
            limit: WANDER_LIMIT,
            met: wander.is_some_and(|r| r <= WANDER_LIMIT),
        },
        Criterion {
            name: "trend",
            value: trend,
            limit: TREND_LIMIT,
            met: trend.is_some_and(|r| r <= TREND_LIMIT),
        },
        Criterion {
            name: "bias_std_error",
            value: se,
            limit: max_se,
            met: se.is_some_and(|s| s <= max_se),
        },
    ]
}

/// What to do next, in words; `n` the samples so far, `unit` the rate unit.
pub fn advice(
    judged: Option<&(BiasEstimate, Stillness)>,
    n: usize,
    max_se: f64,
    unit: &str,
) -> String {
    let Some((est, still)) = judged else {
        return format!("hold the board still: {n} of {MIN_BIAS_SAMPLES} samples so far");
    };
    if !still.still && n < MOTION_ADVICE_SAMPLES {
        return format!("hold the board still: {n} samples so far");
    }
    if !still.still {
        return format!(
            "hold the board still: the rate wanders or trends (largest wander ratio {:.2}, \
             limit {WANDER_LIMIT}; trend ratio {:.2}, limit {TREND_LIMIT}); the motion so \
             far fades as still samples add up, or stop and start again at rest",
            largest(&still.wander_ratio),
            largest(&still.trend_ratio)
        );
    }
    let se = largest(&est.std_error);
    if se > max_se {
        let need = (largest(&est.std) / max_se).powi(2).ceil() as usize;
        return format!(
            "keep the board still: bias standard error {se:.4} {unit} (limit {max_se} {unit}); \
             about {} more samples",
            need.saturating_sub(n).max(1)
        );
    }
    format!("good: the board is still and the bias standard error is {se:.4} {unit}")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gaussian-free white noise: a deterministic sequence with known mean and spread.
    fn noise(n: usize, bias: Vec3) -> Vec<Vec3> {
        let mut s = 0x2545F4914F6CDD1Du64;
        (0..n)
            .map(|_| {
                let mut u = || {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                };
                [bias[0] + u(), bias[1] + u(), bias[2] + u()]
            })
            .collect()
    }

    #[test]
    fn still_noise_meets_the_limit_once_enough_samples() {
        // Uniform noise of width 1: std 1/√12 ≈ 0.2887; the standard error falls below
        // 0.01 after (0.2887 / 0.01)² ≈ 834 samples.
        let few = noise(400, [1.0, -2.0, 0.5]);
        let j = judge(&few).unwrap();
        let c = criteria(Some(&j), 0.01);
        assert!(c[0].met && c[1].met, "{c:?}");
        assert!(!c[2].met, "{c:?}");
        assert!(advice(Some(&j), few.len(), 0.01, "deg/s").contains("more samples"));
        let many = noise(2000, [1.0, -2.0, 0.5]);
        let j = judge(&many).unwrap();
        assert!(criteria(Some(&j), 0.01).iter().all(|c| c.met));
        assert!((j.0.bias[1] + 2.0).abs() < 4.0 * j.0.std_error[1]);
    }

    #[test]
    fn a_turn_is_not_still() {
        let mut s = noise(1000, [0.0; 3]);
        for (i, v) in s.iter_mut().enumerate().skip(300).take(200) {
            v[2] += 30.0 * ((i - 300) as f64 / 200.0 * std::f64::consts::PI).sin();
        }
        let j = judge(&s).unwrap();
        let c = criteria(Some(&j), 1.0);
        assert!(!c[0].met, "{c:?}");
        assert!(advice(Some(&j), s.len(), 1.0, "deg/s").starts_with("hold the board still"));
    }

    #[test]
    fn few_samples_name_no_motion() {
        let mut s = noise(50, [0.0; 3]);
        for (i, v) in s.iter_mut().enumerate() {
            v[0] += 0.5 * i as f64;
        }
        let j = judge(&s).unwrap();
        assert!(!j.1.still);
        assert_eq!(
            advice(Some(&j), s.len(), 1.0, "deg/s"),
            "hold the board still: 50 samples so far"
        );
    }

    #[test]
    fn too_few_samples_judge_nothing() {
        assert!(judge(&noise(MIN_BIAS_SAMPLES - 1, [0.0; 3])).is_none());
        assert!(criteria(None, 0.01)
            .iter()
            .all(|c| !c.met && c.value.is_none()));
    }
}
