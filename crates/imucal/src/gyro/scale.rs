//! Gyro scale factor from a turn through a known angle.
//!
//! The lab turns the board by hand through a known angle `A` (to +180 deg and back, or a
//! one-way turn), integrates the bias-corrected rate of the turning axis by the trapezoid rule,
//! and takes the peak integrated angle `P`. The scale-factor correction is `s = A / P`:
//! multiply the gyro's rate by `s` to make it read the true angle. A pair of turns, one to
//! `+A` and one to `−A`, averages out a residual bias and an asymmetric scale.

use std::fmt;
use std::str::FromStr;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::gyro::integrate::{check_time_stamps, cumtrapz};
use crate::warning::{Settings, Warning};

/// A gyro axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// First column.
    X,
    /// Second column.
    Y,
    /// Third column.
    Z,
}

impl Axis {
    /// Column index 0, 1, 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(["x", "y", "z"][self.index()])
    }
}

impl FromStr for Axis {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Axis, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "x" | "1" => Ok(Axis::X),
            "y" | "2" => Ok(Axis::Y),
            "z" | "3" => Ok(Axis::Z),
            _ => Err(format!("axis {s:?} is not x, y or z")),
        }
    }
}

/// The shape of a turn, judged from where the integrated angle ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TurnKind {
    /// To the angle and back: the final angle is less than half the peak.
    Return,
    /// One way: the angle stays near the peak at the end of the log.
    OneWay,
}

/// Fraction of the nominal angle the peak must reach to count as the turn.
pub const MIN_PEAK_FRACTION: f64 = 0.25;
/// At a true peak the turning rate falls to (near) zero: a log whose largest angle is its last
/// sample while the rate is still above this fraction of the largest rate has not finished
/// turning.
pub const END_RATE_FRACTION: f64 = 0.1;

/// One analysed turn of a log of `N` axes (x, y, z, or the turning axis alone). Angles in
/// the rate unit times seconds (deg for deg/s).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(bound(serialize = "[f64; N]: Serialize"))]
pub struct Turn<const N: usize = 3> {
    /// The turning axis.
    pub axis: Axis,
    /// The true angle of the turn, signed (+180 or −180).
    pub angle: f64,
    /// The integrated angle at the peak, signed like `angle`.
    pub peak_angle: f64,
    /// Time of the peak, seconds from the start of the log.
    pub peak_time_s: f64,
    /// `angle / peak_angle`: multiply the axis's rate by this.
    pub scale_factor: f64,
    /// Integrated angle at the end of the log.
    pub final_angle: f64,
    /// To the angle and back, or one way.
    pub kind: TurnKind,
    /// Largest `|angle|` on each axis of the log (with three axes, the other two show
    /// misalignment or a tilted turn).
    pub max_abs_angle: [f64; N],
    /// `t_N − t_1`, seconds.
    pub duration_s: f64,
}

/// A scale factor more than 10 % from 1 is a wrong unit (scale, profile) or angle, not a
/// gyro's error: the warning for it, naming where those are set.
pub fn scale_factor_warning(scale_factor: f64, settings: Settings) -> Option<Warning> {
    ((scale_factor - 1.0).abs() > 0.1).then_some(Warning::ScaleFactorOff {
        scale_factor,
        settings,
    })
}

/// Analyses a turn log: `samples` (x, y, z rates, or with `N = 1` the rate of `axis` alone)
/// at `time_s` (seconds), `bias` subtracted, turning about `axis` through the signed `angle`.
///
/// The peak is the extreme of the integrated angle in the direction of `angle`.
/// Errors: [`Error::Input`] for bad time stamps or a zero/non-finite angle;
/// [`Error::Degenerate`] when the log is shorter than 3 samples, the integrated angle never
/// gets to [`MIN_PEAK_FRACTION`] of `angle` in its direction (wrong axis, sign, bias or
/// scale), or the log ends while the axis is still turning (no peak reached).
pub fn turn_scale<const N: usize>(
    source: &str,
    samples: &[[f64; N]],
    time_s: &[f64],
    bias: [f64; N],
    axis: Axis,
    angle: f64,
) -> Result<Turn<N>> {
    if !(angle.is_finite() && angle != 0.0) {
        return Err(Error::Input(format!(
            "the turn angle {angle} must be a non-zero number of degrees"
        )));
    }
    let n = samples.len();
    if time_s.len() != n {
        return Err(Error::Input(format!(
            "{source}: {} time stamps for {n} samples",
            time_s.len()
        )));
    }
    if n < 3 {
        return Err(Error::Degenerate(format!(
            "{source}: {n} sample(s) is too short a log for a turn; record the whole turn"
        )));
    }
    check_time_stamps(source, time_s)?;
    let t: Vec<f64> = time_s.iter().map(|x| x - time_s[0]).collect();
    let angles: [Vec<f64>; N] = std::array::from_fn(|k| {
        let y: Vec<f64> = samples.iter().map(|v| v[k] - bias[k]).collect();
        cumtrapz(&t, &y)
    });
    let max_abs_angle = angles
        .each_ref()
        .map(|a| a.iter().fold(0.0f64, |m, x| m.max(x.abs())));
    // A single-axis log holds the turning axis alone.
    let k = if N == 1 { 0 } else { axis.index() };
    let theta = &angles[k];
    let sign = angle.signum();
    let (p, &peak) = theta
        .iter()
        .enumerate()
        .max_by(|a, b| (sign * a.1).total_cmp(&(sign * b.1)))
        .ok_or_else(|| Error::Degenerate(format!("{source}: empty log")))?;
    if sign * peak < MIN_PEAK_FRACTION * angle.abs() {
        let other = theta
            .iter()
            .fold(0.0f64, |m, x| if sign * x < sign * m { *x } else { m });
        return Err(Error::Degenerate(format!(
            "{source}: no turn to {angle} deg about {axis}: the integrated angle only reaches \
             {peak:.2} deg in that direction (and {other:.2} deg the other way); check --axis, \
             the sign of --angle, the bias and the scale"
        )));
    }
    let rate_k: Vec<f64> = samples.iter().map(|v| v[k] - bias[k]).collect();
    let max_rate = rate_k.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if p == n - 1 && rate_k[n - 1].abs() > END_RATE_FRACTION * max_rate {
        return Err(Error::Degenerate(format!(
            "{source}: the log ends while still turning about {axis} ({:.2} deg/s at the last \
             sample, {peak:.2} deg so far): the turn never reached its peak; record until \
             the board is at rest",
            rate_k[n - 1]
        )));
    }
    let final_angle = theta[n - 1];
    Ok(Turn {
        axis,
        angle,
        peak_angle: peak,
        peak_time_s: t[p],
        scale_factor: angle / peak,
        final_angle,
        kind: if final_angle.abs() < 0.5 * peak.abs() {
            TurnKind::Return
        } else {
            TurnKind::OneWay
        },
        max_abs_angle,
        duration_s: t[n - 1],
    })
}

/// A pair of turns, to `+A` and to `−A`, about the same axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(bound(serialize = "[f64; N]: Serialize"))]
pub struct TurnPair<const N: usize = 3> {
    /// The turn to `+A`.
    pub plus: Turn<N>,
    /// The turn to `−A`.
    pub minus: Turn<N>,
    /// Mean of the two scale factors.
    pub scale_factor: f64,
}

impl<const N: usize> TurnPair<N> {
    /// Pairs two turns; an [`Error::Input`] unless they are about the same axis with
    /// opposite angles.
    pub fn new(plus: Turn<N>, minus: Turn<N>) -> Result<TurnPair<N>> {
        if plus.axis != minus.axis || plus.angle <= 0.0 || minus.angle >= 0.0 {
            return Err(Error::Input(format!(
                "a turn pair needs +A and −A about one axis; got {} about {} and {} about {}",
                plus.angle, plus.axis, minus.angle, minus.axis
            )));
        }
        let scale_factor = 0.5 * (plus.scale_factor + minus.scale_factor);
        Ok(TurnPair {
            plus,
            minus,
            scale_factor,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A noiseless one-way turn with a piecewise-linear rate (trapezoid-exact): ramp up over
    /// 1 s to 60 deg/s, hold 2 s, ramp down 1 s: 180 deg in total, read by a gyro 2% fast.
    fn one_way(gain: f64) -> (Vec<f64>, Vec<[f64; 3]>) {
        let t: Vec<f64> = (0..=600).map(|i| i as f64 * 0.01).collect();
        let w = |t: f64| -> f64 {
            let t = t - 1.0;
            if t <= 0.0 || t >= 4.0 {
                0.0
            } else if t < 1.0 {
                60.0 * t
            } else if t < 3.0 {
                60.0
            } else {
                60.0 * (4.0 - t)
            }
        };
        let s = t.iter().map(|&x| [0.5, gain * w(x) + 0.25, -0.1]).collect();
        (t, s)
    }

    #[test]
    fn a_scale_factor_beyond_ten_percent_is_warned_of() {
        assert_eq!(scale_factor_warning(1.09, Settings::Options), None);
        assert_eq!(scale_factor_warning(0.95, Settings::Manifest), None);
        let w = scale_factor_warning(0.64, Settings::Options).expect("36 % off");
        assert_eq!(w.kind(), "scale_factor_off");
        assert!(w
            .to_string()
            .starts_with("scale factor 0.6400 is more than 10% from 1"));
    }

    #[test]
    fn exact_one_way_turn() {
        let (t, s) = one_way(1.02);
        let turn = turn_scale("sim", &s, &t, [0.5, 0.25, -0.1], Axis::Y, 180.0).unwrap();
        assert!(
            (turn.peak_angle - 183.6).abs() < 1e-9,
            "{}",
            turn.peak_angle
        );
        assert!((turn.scale_factor - 1.0 / 1.02).abs() < 1e-12);
        assert_eq!(turn.kind, TurnKind::OneWay);
        assert_eq!(turn.max_abs_angle[0], 0.0);
    }

    /// The turning axis alone gives the turn that axis gives in a three-axis log.
    #[test]
    fn one_axis_log_gives_the_turn_of_its_axis() {
        let (t, s) = one_way(1.02);
        let three = turn_scale("sim", &s, &t, [0.5, 0.25, -0.1], Axis::Y, 180.0).unwrap();
        let y: Vec<[f64; 1]> = s.iter().map(|v| [v[1]]).collect();
        let one = turn_scale("sim", &y, &t, [0.25], Axis::Y, 180.0).unwrap();
        assert_eq!(one.peak_angle, three.peak_angle);
        assert_eq!(one.scale_factor, three.scale_factor);
        assert_eq!(one.axis, Axis::Y);
        assert_eq!(one.max_abs_angle, [three.max_abs_angle[1]]);
    }

    #[test]
    fn wrong_axis_or_sign_is_degenerate() {
        let (t, s) = one_way(1.0);
        let e = turn_scale("sim", &s, &t, [0.5, 0.25, -0.1], Axis::X, 180.0).unwrap_err();
        assert_eq!(e.exit_code(), 3);
        let e = turn_scale("sim", &s, &t, [0.5, 0.25, -0.1], Axis::Y, -180.0).unwrap_err();
        assert!(e.to_string().contains("no turn"), "{e}");
    }

    #[test]
    fn cut_off_turn_has_no_peak() {
        let (t, s) = one_way(1.0);
        // Stop the log in the middle of the constant-rate part (t = 3 s).
        let e = turn_scale(
            "sim",
            &s[..301],
            &t[..301],
            [0.5, 0.25, -0.1],
            Axis::Y,
            180.0,
        )
        .unwrap_err();
        assert!(e.to_string().contains("never reached its peak"), "{e}");
    }

    #[test]
    fn axis_parsing() {
        assert_eq!("X".parse::<Axis>().unwrap(), Axis::X);
        assert_eq!("3".parse::<Axis>().unwrap(), Axis::Z);
        assert!("w".parse::<Axis>().is_err());
    }
}
