//! Drift of the integrated angle over a long still log: subtract the bias, integrate each axis
//! by the trapezoid rule, and measure how far and how fast the angle wanders.

use std::io::Write;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::gyro::integrate::check_time_stamps;
use crate::gyro::trend::linear_fits;

/// The bias-corrected rate, its integral, and summary figures, for each of the log's `N`
/// axes (x, y, z, or one).
///
/// Units: rates in the input's unit (deg/s after `--profile`/`--scale`), angles in that unit
/// times seconds (deg), drift rates in angle unit per hour (deg/h).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(bound(serialize = "[f64; N]: Serialize"))]
pub struct Drift<const N: usize = 3> {
    /// `t_N − t_1`, seconds.
    pub duration_s: f64,
    /// Integrated angle at the end of the log, per axis.
    pub final_angle: [f64; N],
    /// Largest `|angle|` reached anywhere in the log, per axis.
    pub max_abs_angle: [f64; N],
    /// Slope of a least-squares line through `angle(t)`, times 3600: the residual bias the
    /// subtraction left, per axis, in angle unit per hour.
    pub drift_rate_per_h: [f64; N],
    /// The bias that was subtracted, per axis.
    pub bias: [f64; N],
    /// Time of each sample, seconds from the start of the log.
    #[serde(skip)]
    pub time_s: Vec<f64>,
    /// Bias-corrected rate `ω_i − b`, per sample.
    #[serde(skip)]
    pub rate: Vec<[f64; N]>,
    /// Trapezoid integral of the corrected rate, per sample (0 at the first).
    #[serde(skip)]
    pub angle: Vec<[f64; N]>,
}

/// Integrates the bias-corrected rate of `samples` at times `time_s` (seconds).
///
/// Errors: [`Error::Input`] when the lengths differ or the time stamps repeat or go backwards
/// (naming the row); [`Error::Degenerate`] for fewer than two samples.
pub fn drift<const N: usize>(
    source: &str,
    samples: &[[f64; N]],
    time_s: &[f64],
    bias: [f64; N],
) -> Result<Drift<N>> {
    let n = samples.len();
    if time_s.len() != n {
        return Err(Error::Input(format!(
            "{source}: {} time stamps for {n} samples",
            time_s.len()
        )));
    }
    if n < 2 {
        return Err(Error::Degenerate(format!(
            "{source}: {n} sample(s) is too short a log to integrate; record the gyro still \
             for the whole period you want to see drift over"
        )));
    }
    check_time_stamps(source, time_s)?;
    let t0 = time_s[0];
    let t: Vec<f64> = time_s.iter().map(|x| x - t0).collect();
    // One pass: the corrected rate, its running trapezoid integral (as `cumtrapz`, term for
    // term) and the largest |angle|, with no per-axis copies.
    let mut rate: Vec<[f64; N]> = Vec::with_capacity(n);
    let mut angle: Vec<[f64; N]> = Vec::with_capacity(n);
    let mut acc = [0.0; N];
    let mut max_abs_angle = [0.0f64; N];
    for (i, v) in samples.iter().enumerate() {
        let r: [f64; N] = std::array::from_fn(|k| v[k] - bias[k]);
        if let Some(p) = rate.last() {
            let h = t[i] - t[i - 1];
            for k in 0..N {
                acc[k] += 0.5 * h * (r[k] + p[k]);
            }
        }
        for k in 0..N {
            max_abs_angle[k] = max_abs_angle[k].max(acc[k].abs());
        }
        rate.push(r);
        angle.push(acc);
    }
    let drift_rate_per_h = linear_fits(&t, &angle).map(|f| f.map_or(0.0, |f| f.slope * 3600.0));
    Ok(Drift {
        duration_s: t[n - 1],
        final_angle: angle[n - 1],
        max_abs_angle,
        drift_rate_per_h,
        bias,
        time_s: t,
        rate,
        angle,
    })
}

impl Drift {
    /// Writes the series as CSV: a header naming each column with its unit
    /// (`time_s,rate_x_<rate_unit>,...,angle_z_<angle_unit>`), then one row per sample.
    pub fn write_csv(
        &self,
        w: impl Write,
        rate_unit: &str,
        angle_unit: &str,
    ) -> std::io::Result<()> {
        self.write_csv_axes(w, ["x", "y", "z"], rate_unit, angle_unit)
    }
}

impl<const N: usize> Drift<N> {
    /// Writes the series as CSV with the axes named `axes`: `time_s`, then
    /// `rate_<axis>_<rate_unit>` for each axis, then `angle_<axis>_<angle_unit>` for each, then
    /// one row per sample.
    pub fn write_csv_axes(
        &self,
        mut w: impl Write,
        axes: [&str; N],
        rate_unit: &str,
        angle_unit: &str,
    ) -> std::io::Result<()> {
        let mut header = String::from("time_s");
        for (kind, unit) in [("rate", rate_unit), ("angle", angle_unit)] {
            for a in axes {
                header += &format!(",{kind}_{a}_{unit}");
            }
        }
        writeln!(w, "{header}")?;
        for i in 0..self.time_s.len() {
            write!(w, "{}", self.time_s[i])?;
            for v in self.rate[i].iter().chain(&self.angle[i]) {
                write!(w, ",{v}")?;
            }
            writeln!(w)?;
        }
        w.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_residual_bias_gives_a_straight_angle() {
        // Rate = bias + 0.01 deg/s on x, −0.02 on y, 0 on z at 10 Hz for 100 s: the angle is
        // 0.01 t, so the drift rate is 36 deg/h and the final angle 1 deg.
        let bias = [1.0, 2.0, 3.0];
        let t: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.1).collect();
        let s: Vec<[f64; 3]> = t.iter().map(|_| [1.01, 1.98, 3.0]).collect();
        let d = drift("sim", &s, &t, bias).unwrap();
        assert!((d.duration_s - 100.0).abs() < 1e-12);
        assert!((d.final_angle[0] - 1.0).abs() < 1e-9);
        assert!((d.final_angle[1] + 2.0).abs() < 1e-9);
        assert!((d.drift_rate_per_h[0] - 36.0).abs() < 1e-6);
        assert!((d.drift_rate_per_h[1] + 72.0).abs() < 1e-6);
        assert_eq!(d.max_abs_angle[2], 0.0);
        assert!((d.max_abs_angle[1] - 2.0).abs() < 1e-9);
    }

    /// The one-pass integral is, bit for bit, `cumtrapz` of each axis's corrected rate, and
    /// the drift rate `linear_fit`'s slope through it (uneven time stamps, noisy rates).
    #[test]
    fn one_pass_gives_the_bits_of_cumtrapz_and_linear_fit_per_axis() {
        use crate::gyro::integrate::cumtrapz;
        use crate::gyro::trend::linear_fit;
        let t: Vec<f64> = (0..5000)
            .map(|i| 7.0 + 0.02 * i as f64 + 1e-4 * ((i * 37) % 11) as f64)
            .collect();
        let s: Vec<[f64; 3]> = (0..5000)
            .map(|i| {
                let x = i as f64;
                [
                    (x * 0.1).sin(),
                    0.5 + (x * 0.37).cos(),
                    ((i * 7919) % 101) as f64 * 0.01,
                ]
            })
            .collect();
        let bias = [0.01, 0.49, 0.5];
        let d = drift("sim", &s, &t, bias).unwrap();
        let rel: Vec<f64> = t.iter().map(|x| x - t[0]).collect();
        for k in 0..3 {
            let y: Vec<f64> = s.iter().map(|v| v[k] - bias[k]).collect();
            let a = cumtrapz(&rel, &y);
            assert!(
                d.angle.iter().map(|v| v[k]).eq(a.iter().copied()),
                "axis {k}"
            );
            assert!(
                d.rate.iter().map(|v| v[k]).eq(y.iter().copied()),
                "axis {k}"
            );
            let slope = linear_fit(&rel, &a).unwrap().slope * 3600.0;
            assert_eq!(d.drift_rate_per_h[k], slope);
            assert_eq!(
                d.max_abs_angle[k],
                a.iter().fold(0.0f64, |m, x| m.max(x.abs()))
            );
        }
    }

    #[test]
    fn csv_has_units_in_the_header() {
        let t = [0.0, 0.5];
        let d = drift("sim", &[[1.0, 0.0, 0.0], [3.0, 0.0, 0.0]], &t, [0.0; 3]).unwrap();
        let mut buf = Vec::new();
        d.write_csv(&mut buf, "dps", "deg").unwrap();
        let text = String::from_utf8(buf).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next().unwrap(),
            "time_s,rate_x_dps,rate_y_dps,rate_z_dps,angle_x_deg,angle_y_deg,angle_z_deg"
        );
        assert_eq!(lines.nth(1).unwrap(), "0.5,3,0,0,1,0,0");
    }

    #[test]
    fn bad_time_and_short_logs() {
        let s = [[0.0; 3]; 3];
        let e = drift("f.csv", &s, &[0.0, 0.2, 0.1], [0.0; 3]).unwrap_err();
        assert!(e.to_string().contains("row 3"), "{e}");
        let e = drift("f.csv", &s[..1], &[0.0], [0.0; 3]).unwrap_err();
        assert_eq!(e.exit_code(), 3);
    }
}
