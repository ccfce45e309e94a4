//! Multi-position calibration of an accelerometer and a gyroscope together (Tedaldi, Pretto
//! and Menegatti, ICRA 2014; the imu_tk library).
//!
//! The device is held still in many orientations and turned by hand between them. From one
//! log of raw counts of both sensors:
//!
//! 1. [`still`]: the still intervals are found on the accelerometer, by the variance over a
//!    sliding window against a threshold that is a multiple of the variance over an initial
//!    still period; the multiple is swept (imu_tk's 2 to 10) and the one whose accelerometer
//!    fit leaves the smallest residual standard deviation is kept. Intervals shorter than a
//!    minimum are dropped. The intervals can be given by hand instead.
//! 2. [`accel`]: `a = T K (r − b)` (upper-triangular `T`, diagonal `K`, bias `b`) is fitted
//!    so that every still pose's mean reads `|a| = g`.
//! 3. [`gyro`]: `ω = T K (r − b)` with `b` the gyro's mean over the first still interval (or
//!    over all of them, or fitted), and `T`, `K` fitted so that the rotation integrated over
//!    each motion carries one pose's calibrated gravity direction onto the next's.
//!
//! [`calibrate`] runs the three steps; the result keeps every pose, motion and sweep trial for
//! reports and figures.

pub mod accel;
pub mod gyro;
pub mod still;

use serde::Serialize;

use crate::core::mat3::{self, Vec3};
use crate::error::{Error, Result};
pub use accel::AccelFit;
pub use gyro::{GyroFit, Motion};
pub use still::Interval;

/// imu_tk's threshold multipliers: 2, 3, ..., 10.
pub const DEFAULT_MULTIPLIERS: [f64; 9] = [2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0];

/// Where the gyroscope's bias comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BiasMode {
    /// The gyro's mean over the first still interval (imu_tk's choice).
    First,
    /// The gyro's mean over all still intervals' samples.
    All,
    /// Fitted with `T` and `K`, starting from the first interval's mean.
    Fit,
}

impl BiasMode {
    /// Parses `first`, `all` or `fit`.
    pub fn from_name(s: &str) -> Option<BiasMode> {
        match s {
            "first" => Some(BiasMode::First),
            "all" => Some(BiasMode::All),
            "fit" => Some(BiasMode::Fit),
            _ => None,
        }
    }
}

/// How to find the still poses and fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Variance window, samples (made odd, at least 11).
    pub window: usize,
    /// Initial still period whose variance sets the threshold's unit, seconds.
    pub init_still_s: f64,
    /// Shortest still interval kept, seconds.
    pub min_still_s: f64,
    /// Threshold multipliers to try.
    pub multipliers: Vec<f64>,
    /// Still intervals given by hand, `[start, end]` in seconds (no detection then).
    pub still: Option<Vec<[f64; 2]>>,
    /// Magnitude of calibrated gravity, in the accelerometer's output unit.
    pub gravity: f64,
    /// Gyro bias source.
    pub gyro_bias: BiasMode,
    /// The gyroscope's full scale in raw counts, when known (a profile's `2^(bits−1) − 1`):
    /// samples at or beyond it are clipped ([`clipped`]).
    pub gyro_full_scale: Option<f64>,
}

impl Default for Options {
    /// imu_tk's defaults at 100 Hz: a 101-sample window, 30 s initial still period, intervals
    /// of at least 1 s (100 samples), multipliers 2 to 10; gravity 1 (output in g).
    fn default() -> Self {
        Options {
            window: 101,
            init_still_s: 30.0,
            min_still_s: 1.0,
            multipliers: DEFAULT_MULTIPLIERS.to_vec(),
            still: None,
            gravity: 1.0,
            gyro_bias: BiasMode::First,
            gyro_full_scale: None,
        }
    }
}

/// The raw logs: accelerometer and gyroscope counts (LSB) with their time stamps (seconds,
/// strictly increasing). The two may have different lengths and rates; motions are cut
/// from the gyro log by time.
#[derive(Debug, Clone, Copy)]
pub struct Logs<'a> {
    /// Accelerometer samples, LSB.
    pub acc: &'a [Vec3],
    /// Their times, s.
    pub acc_t: &'a [f64],
    /// Gyroscope samples, LSB.
    pub gyro: &'a [Vec3],
    /// Their times, s.
    pub gyro_t: &'a [f64],
}

/// One still pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pose {
    /// Accelerometer sample range.
    pub interval: Interval,
    /// Start time, s.
    pub start_s: f64,
    /// End time (last sample), s.
    pub end_s: f64,
    /// Mean raw accelerometer sample, LSB.
    pub acc_mean: Vec3,
    /// `|a| − g` of the calibrated mean, accelerometer output unit.
    pub acc_residual: f64,
    /// Unit gravity direction of the calibrated mean (body frame).
    pub gravity_dir: Vec3,
}

/// One motion between consecutive poses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionReport {
    /// Index of the pose before (the one after is `from + 1`).
    pub from: usize,
    /// Gyro samples integrated.
    pub samples: usize,
    /// Angle between the two poses' gravity directions, degrees.
    pub turn_deg: f64,
    /// Angle between the carried and the measured gravity direction after calibration, deg.
    pub residual_deg: f64,
}

/// One threshold of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trial {
    /// Threshold multiplier.
    pub multiplier: f64,
    /// Threshold on the variance norm, LSB².
    pub threshold: f64,
    /// Still intervals found.
    pub poses: usize,
    /// Residual standard deviation of the accelerometer fit, `√(Σr²/(n − 9))`, output unit.
    pub sigma: Option<f64>,
    /// Why the fit was refused, if it was.
    pub refused: Option<String>,
}

/// The whole calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Multipos {
    /// Whether the intervals were given by hand.
    pub by_hand: bool,
    /// Variance window used, samples.
    pub window: usize,
    /// Variance norm of the initial still period, LSB² (the threshold's unit).
    pub base_sigma: Option<f64>,
    /// The sweep, one entry per multiplier tried.
    pub sweep: Vec<Trial>,
    /// The multiplier kept.
    pub multiplier: Option<f64>,
    /// The threshold kept, LSB².
    pub threshold: Option<f64>,
    /// The still poses used.
    pub poses: Vec<Pose>,
    /// The accelerometer fit.
    pub accel: AccelFit,
    /// The gyro bias source.
    pub gyro_bias_mode: BiasMode,
    /// The gyro samples the bias was averaged over (the first pose, or all poses).
    pub gyro_bias_samples: usize,
    /// The gyroscope fit (rates in rad/s).
    pub gyro: GyroFit,
    /// The motions between poses.
    pub motions: Vec<MotionReport>,
    /// Gyro samples inside the motions that reached full scale ([`clipped`]).
    pub saturated_samples: usize,
    /// Motions holding such samples.
    pub saturated_turns: usize,
}

/// Fewest degrees of freedom (equations less parameters) whose standard errors pass without
/// a warning: from 6 up the residual scatter is known to 30 % (`1/√(2ν)`) or better.
pub const MIN_DOF: usize = 6;

/// How close (a fraction) every axis's fitted scale must be to a unit conversion for the
/// raw values to count as already in that unit: 5 % (an uncalibrated sensor's scale error
/// is a few percent; raw counts are tens to thousands per unit).
pub const UNIT_TOLERANCE: f64 = 0.05;

/// The accelerometer's units its raw values may already be in.
pub const ACCEL_UNITS: [&str; 2] = ["g", "m/s^2"];
/// The gyroscope's units its raw values may already be in.
pub const GYRO_UNITS: [&str; 2] = ["deg/s", "rad/s"];

/// The physical unit the raw values were already in, judged from the fitted scale `k`
/// (`output` unit per input unit, per axis): the first of `units` whose conversion factor to
/// `output` every axis is within [`UNIT_TOLERANCE`] of; `None` for raw counts (LSB).
pub fn input_unit(k: Vec3, output: &str, units: &[&'static str]) -> Option<&'static str> {
    units.iter().copied().find(|u| {
        crate::units::factor(u, output)
            .is_ok_and(|f| k.iter().all(|k| (k / f - 1.0).abs() <= UNIT_TOLERANCE))
    })
}

/// A run of at least this many equal samples at an axis's extreme over the log is clipping.
pub const CLIP_RUN: usize = 3;

/// Which gyro samples (raw counts) are clipped at full scale: a component at or beyond
/// `limit` in magnitude (the gyroscope's full scale in counts, when known), or in a run of
/// [`CLIP_RUN`] or more equal values at the axis's largest or smallest value over the whole
/// log (a true rate does not hold its extreme exactly).
pub fn clipped(gyro: &[Vec3], limit: Option<f64>) -> Vec<bool> {
    let mut out: Vec<bool> = gyro
        .iter()
        .map(|v| limit.is_some_and(|l| v.iter().any(|c| c.abs() >= l)))
        .collect();
    for k in 0..3 {
        let (lo, hi) = gyro
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v[k]), hi.max(v[k]))
            });
        let mut i = 0;
        while i < gyro.len() {
            let x = gyro[i][k];
            let mut j = i + 1;
            while j < gyro.len() && gyro[j][k] == x {
                j += 1;
            }
            if (x == lo || x == hi) && lo < hi && j - i >= CLIP_RUN {
                out[i..j].iter_mut().for_each(|c| *c = true);
            }
            i = j;
        }
    }
    out
}

impl Multipos {
    /// The verdicts on this calibration: standard errors on fewer than [`MIN_DOF`] degrees
    /// of freedom (accelerometer: poses less 9; gyroscope: two equations per turn less its
    /// parameters), and clipped gyro samples inside the turns.
    pub fn warnings(&self) -> Vec<crate::warning::Warning> {
        use crate::warning::Warning;
        let mut out = Vec::new();
        let advice = "record more poses (imu_tk's protocol uses 30 to 50)";
        let n = self.poses.len();
        let dof = n.saturating_sub(accel::PARAMS);
        if dof < MIN_DOF {
            out.push(Warning::FewDegreesOfFreedom {
                sensor: "accelerometer",
                from: format!("{n} still poses"),
                params: accel::PARAMS,
                dof,
                advice,
            });
        }
        let p = gyro::PARAMS
            + if self.gyro_bias_mode == BiasMode::Fit {
                3
            } else {
                0
            };
        let m = self.motions.len();
        let dof = (2 * m).saturating_sub(p);
        if dof < MIN_DOF {
            out.push(Warning::FewDegreesOfFreedom {
                sensor: "gyroscope",
                from: format!("{m} turns of two equations each"),
                params: p,
                dof,
                advice,
            });
        }
        if self.saturated_samples > 0 {
            out.push(Warning::SaturatedInTurns {
                samples: self.saturated_samples,
                turns: self.saturated_turns,
                of: m,
            });
        }
        out
    }
}

fn mean(v: &[Vec3]) -> Vec3 {
    let mut s = [0.0; 3];
    for x in v {
        for a in 0..3 {
            s[a] += x[a];
        }
    }
    s.map(|x| x / v.len().max(1) as f64)
}

/// Per-axis variance of the mean of `v` (sample variance over its length), LSB².
fn mean_var(v: &[Vec3]) -> Vec3 {
    let m = mean(v);
    let n = v.len() as f64;
    let mut s = [0.0; 3];
    for x in v {
        for a in 0..3 {
            s[a] += (x[a] - m[a]).powi(2);
        }
    }
    s.map(|x| x / ((n - 1.0).max(1.0) * n))
}

fn check_log(name: &str, v: &[Vec3], t: &[f64]) -> Result<()> {
    if v.len() != t.len() {
        return Err(Error::Input(format!(
            "{name}: {} samples but {} time stamps",
            v.len(),
            t.len()
        )));
    }
    if let Some(i) = v.iter().position(|x| x.iter().any(|c| !c.is_finite())) {
        return Err(Error::Input(format!(
            "{name}: data row {} is not finite",
            i + 1
        )));
    }
    crate::gyro::check_time_stamps(name, t)
}

/// The acc sample range `[start, end)` covering the times `[t0, t1]`.
fn range_of(t: &[f64], t0: f64, t1: f64) -> Interval {
    Interval {
        start: t.partition_point(|x| *x < t0),
        end: t.partition_point(|x| *x <= t1),
    }
}

fn hand_intervals(acc_t: &[f64], still: &[[f64; 2]]) -> Result<Vec<Interval>> {
    let mut out: Vec<Interval> = Vec::with_capacity(still.len());
    for (i, [a, b]) in still.iter().enumerate() {
        if !(a.is_finite() && b.is_finite() && a < b) {
            return Err(Error::Input(format!(
                "still interval {} ({a} to {b} s) must run from an earlier to a later time",
                i + 1
            )));
        }
        let iv = range_of(acc_t, *a, *b);
        if iv.len() < 2 {
            return Err(Error::Input(format!(
                "still interval {} ({a} to {b} s) holds {} accelerometer samples; the log runs \
                 from {} to {} s",
                i + 1,
                iv.len(),
                acc_t.first().copied().unwrap_or(0.0),
                acc_t.last().copied().unwrap_or(0.0)
            )));
        }
        if let Some(prev) = out.last() {
            if iv.start < prev.end {
                return Err(Error::Input(format!(
                    "still interval {} ({a} to {b} s) overlaps or precedes the one before; give \
                     the intervals in time order",
                    i + 1
                )));
            }
        }
        out.push(iv);
    }
    Ok(out)
}

/// Runs the calibration (see the module docs) on raw logs.
///
/// Errors: inconsistent logs ([`Error::Input`]); no still interval, too few or too narrow
/// poses, no motion between them ([`Error::Degenerate`], with what to record instead).
pub fn calibrate(logs: &Logs, opts: &Options) -> Result<Multipos> {
    check_log("accelerometer log", logs.acc, logs.acc_t)?;
    check_log("gyroscope log", logs.gyro, logs.gyro_t)?;
    if logs.acc.len() < 2 || logs.gyro.len() < 2 {
        return Err(Error::Degenerate(
            "the logs hold fewer than 2 samples; record a multi-position session".into(),
        ));
    }
    let acc_t = logs.acc_t;
    let span = acc_t[acc_t.len() - 1] - acc_t[0];
    let rate = (acc_t.len() - 1) as f64 / span;
    let min_len = ((opts.min_still_s * rate).round() as usize).max(2);
    let window = still::window_len(opts.window);
    let mut sweep = Vec::new();
    let (intervals, base_sigma, multiplier, threshold, fit) = match &opts.still {
        Some(hand) => {
            let iv = hand_intervals(acc_t, hand)?;
            let means: Vec<Vec3> = iv.iter().map(|i| mean(&logs.acc[i.start..i.end])).collect();
            let fit = accel::fit(&means, opts.gravity)?;
            (iv, None, None, None, fit)
        }
        None => {
            if opts.multipliers.is_empty()
                || opts.multipliers.iter().any(|m| m.is_nan() || *m <= 0.0)
            {
                return Err(Error::Input(
                    "threshold multipliers must be positive numbers".into(),
                ));
            }
            let init = range_of(acc_t, acc_t[0], acc_t[0] + opts.init_still_s);
            if init.len() < window || opts.init_still_s >= span {
                return Err(Error::Input(format!(
                    "the initial still period ({} s, {} samples) must be shorter than the log \
                     ({span:.1} s) and hold at least the variance window ({window} samples)",
                    opts.init_still_s,
                    init.len()
                )));
            }
            let base = still::block_variance_norm(&logs.acc[init.start..init.end]);
            // A perfectly quiet start (a simulation without noise) still needs a threshold.
            let base = if base > 0.0 { base } else { 1e-12 };
            let sigma = still::variance_norm(logs.acc, window);
            let mut best: Option<(f64, f64, Vec<Interval>, AccelFit, f64)> = None;
            let mut last_err: Option<(usize, Error)> = None;
            for &m in &opts.multipliers {
                let th = m * base;
                let iv = still::detect(&sigma, th, min_len);
                let means: Vec<Vec3> = iv.iter().map(|i| mean(&logs.acc[i.start..i.end])).collect();
                let mut trial = Trial {
                    multiplier: m,
                    threshold: th,
                    poses: iv.len(),
                    sigma: None,
                    refused: None,
                };
                match accel::fit(&means, opts.gravity) {
                    Ok(f) => {
                        let dof = iv.len().saturating_sub(accel::PARAMS);
                        let s = if dof > 0 {
                            (f.residuals.iter().map(|r| r * r).sum::<f64>() / dof as f64).sqrt()
                        } else {
                            f64::INFINITY
                        };
                        trial.sigma = s.is_finite().then_some(s);
                        if best.as_ref().is_none_or(|b| s < b.4) {
                            best = Some((m, th, iv, f, s));
                        }
                    }
                    Err(e) => {
                        trial.refused = Some(e.to_string());
                        if last_err.as_ref().is_none_or(|(n, _)| iv.len() >= *n) {
                            last_err = Some((iv.len(), e));
                        }
                    }
                }
                sweep.push(trial);
            }
            match best {
                Some((m, th, iv, f, _)) => (iv, Some(base), Some(m), Some(th), f),
                None => {
                    let found = last_err.as_ref().map_or(0, |(n, _)| *n);
                    if found == 0 {
                        return Err(Error::Degenerate(format!(
                            "no still interval of {} s or more found at any threshold \
                             ({} to {} times the variance of the first {} s): the device must \
                             rest still for a few seconds in each pose, and be still during \
                             the first {} s (or give the intervals by hand)",
                            opts.min_still_s,
                            opts.multipliers[0],
                            opts.multipliers.last().copied().unwrap_or(0.0),
                            opts.init_still_s,
                            opts.init_still_s
                        )));
                    }
                    return Err(last_err.map(|(_, e)| e).unwrap_or_else(|| {
                        Error::Degenerate("no threshold gave a usable fit".into())
                    }));
                }
            }
        }
    };
    let poses: Vec<Pose> = intervals
        .iter()
        .zip(&fit.residuals)
        .map(|(iv, r)| {
            let m = mean(&logs.acc[iv.start..iv.end]);
            let a = fit.apply(m);
            Pose {
                interval: *iv,
                start_s: acc_t[iv.start],
                end_s: acc_t[iv.end - 1],
                acc_mean: m,
                acc_residual: *r,
                gravity_dir: mat3::scale(a, 1.0 / mat3::norm(a)),
            }
        })
        .collect();
    let gyro_t = logs.gyro_t;
    let gyro_in = |p: &Pose| range_of(gyro_t, p.start_s, p.end_s);
    // The gyro bias interval: the first pose, within the initial period the user declared
    // still when the intervals were detected (a detected interval may reach into the slow
    // start of the first turn, where the accelerometer barely changes but the gyro turns).
    let first = match &opts.still {
        Some(_) => gyro_in(&poses[0]),
        None => range_of(
            gyro_t,
            poses[0].start_s,
            poses[0].end_s.min(acc_t[0] + opts.init_still_s),
        ),
    };
    if first.len() < 2 {
        return Err(Error::Degenerate(format!(
            "the gyroscope log has {} samples in the first still interval ({} to {} s): are the \
             two logs on the same time base?",
            first.len(),
            poses[0].start_s,
            poses[0].end_s
        )));
    }
    let (bias, bias_var, bias_samples) = match opts.gyro_bias {
        BiasMode::First | BiasMode::Fit => {
            let s = &logs.gyro[first.start..first.end];
            (mean(s), mean_var(s), s.len())
        }
        BiasMode::All => {
            let all: Vec<Vec3> = poses
                .iter()
                .flat_map(|p| {
                    let g = gyro_in(p);
                    logs.gyro[g.start..g.end].iter().copied()
                })
                .collect();
            (mean(&all), mean_var(&all), all.len())
        }
    };
    let mut motions = Vec::new();
    let mut reports = Vec::new();
    let clip = clipped(logs.gyro, opts.gyro_full_scale);
    let (mut saturated_samples, mut saturated_turns) = (0, 0);
    for (j, w) in poses.windows(2).enumerate() {
        let g = range_of(gyro_t, w[0].end_s, w[1].start_s);
        if g.len() < 2 {
            continue;
        }
        let c = clip[g.start..g.end].iter().filter(|c| **c).count();
        saturated_samples += c;
        saturated_turns += usize::from(c > 0);
        let raw = logs.gyro[g.start..g.end].to_vec();
        let dt = gyro_t[g.start..g.end]
            .windows(2)
            .map(|x| x[1] - x[0])
            .collect();
        reports.push(MotionReport {
            from: j,
            samples: raw.len(),
            turn_deg: gyro::angle_deg(w[0].gravity_dir, w[1].gravity_dir),
            residual_deg: f64::NAN,
        });
        motions.push(Motion {
            g_before: w[0].gravity_dir,
            g_after: w[1].gravity_dir,
            raw,
            dt,
            dg_before: fit.direction_jacobian(w[0].acc_mean),
            dg_after: fit.direction_jacobian(w[1].acc_mean),
        });
    }
    // A gyro that does not move while the accelerometer turns: the wrong file or columns.
    let still_var = {
        let s = &logs.gyro[first.start..first.end];
        let v = mean_var(s);
        let n = s.len() as f64;
        v.iter().map(|x| x * n).sum::<f64>()
    };
    let (mut dev, mut count) = (0.0, 0usize);
    for m in &motions {
        for r in &m.raw {
            dev += (0..3).map(|a| (r[a] - bias[a]).powi(2)).sum::<f64>();
            count += 1;
        }
    }
    if count > 0 && dev / (count as f64) < 9.0 * still_var.max(0.25) {
        return Err(Error::Degenerate(format!(
            "the gyroscope log shows no rotation between the still poses (its rate spread while moving, {:.3} LSB rms, is within 3 times its still noise), though the accelerometer turns by {:.0} deg on average: check the gyroscope file, its columns and that both logs share one time base",
            (dev / count as f64).sqrt(),
            reports.iter().map(|r| r.turn_deg).sum::<f64>() / reports.len().max(1) as f64
        )));
    }
    let gfit = gyro::fit(
        &motions,
        bias,
        bias_var,
        opts.gyro_bias == BiasMode::Fit,
        &fit.covariance,
    )?;
    for (r, e) in reports.iter_mut().zip(&gfit.residual_deg) {
        r.residual_deg = *e;
    }
    Ok(Multipos {
        by_hand: opts.still.is_some(),
        window,
        base_sigma,
        sweep,
        multiplier,
        threshold,
        poses,
        accel: fit,
        gyro_bias_mode: opts.gyro_bias,
        gyro_bias_samples: bias_samples,
        gyro: gfit,
        motions: reports,
        saturated_samples,
        saturated_turns,
    })
}
