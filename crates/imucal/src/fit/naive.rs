//! Naive per-axis calibrations: six-position and min/max.
//!
//! Both give, per axis `i`, a scale factor `sᵢ` (input units per unit of field) and a null
//! shift `oᵢ` (input units), so that the calibrated reading is
//!
//! ```text
//! vᵢ = field · (xᵢ − oᵢ) / sᵢ ,     i.e.  v = diag(field/s) · (x − o),
//! ```
//!
//! which is an [`imucal_core::Calibration`] with a diagonal matrix ([`NaiveFit::calibration`]).
//! Input units are whatever the samples are in (raw counts times the reader's `scale`).
//!
//! * **Six-position** ([`six_position`]): the sensor rests with each axis pointing along (`+`)
//!   and against (`−`) gravity or the field. With `m⁺ᵢ`, `m⁻ᵢ` the mean readings of axis `i` in
//!   those two positions, `sᵢ = (m⁺ᵢ − m⁻ᵢ)/2` and `oᵢ = (m⁺ᵢ + m⁻ᵢ)/2`.
//! * **Min/max** ([`minmax`]): from one tumble log, `sᵢ = (maxᵢ − minᵢ)/2` and
//!   `oᵢ = (maxᵢ + minᵢ)/2` (the midrange), or the mean of the axis with [`OffsetRule::Mean`].
//!
//! Neither models cross-axis coupling or misalignment; `imucal fit` does.

use serde::Serialize;

use crate::core::{Calibration, CoreError};
use crate::error::{Error, Result};
use crate::fit::naive_still;
use crate::stats::{mean_std, MeanStd};
use crate::warning::Warning;

const AXES: [&str; 3] = ["x", "y", "z"];

/// A naive per-axis calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NaiveFit {
    /// `six-position` or `minmax`.
    pub model: &'static str,
    /// Scale factor per axis `s`, input units per unit of field.
    pub scale: [f64; 3],
    /// Null shift per axis `o`, input units.
    pub offset: [f64; 3],
    /// Samples used per axis (six-position: plus and minus together).
    pub samples: [usize; 3],
    /// Six-position only: mean and `N − 1` std of each axis's `+` position, input units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plus: Option<[MeanStd; 3]>,
    /// Six-position only: mean and `N − 1` std of each axis's `−` position, input units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub minus: Option<[MeanStd; 3]>,
    /// Verdicts on the data: a six-position log that scatters far more than a resting sensor
    /// ([`naive_still::scatter_warnings`]), a min/max calibration that spreads the norm
    /// ([`norm_spread_warning`]).
    pub warnings: Vec<Warning>,
}

impl NaiveFit {
    /// The calibration `v = diag(field/s) · (input_scale · raw − o)`: `input_scale` converts raw
    /// counts into the input units the fit was made in (1 when the fit was made on raw
    /// counts), `field` is the magnitude calibrated vectors should have (1 for g).
    pub fn calibration(
        &self,
        field: f64,
        input_scale: f64,
    ) -> std::result::Result<Calibration<f64>, CoreError> {
        let s = self.scale;
        Calibration::new(
            [
                [field / s[0], 0.0, 0.0],
                [0.0, field / s[1], 0.0],
                [0.0, 0.0, field / s[2]],
            ],
            self.offset,
            input_scale,
        )
    }
}

/// Options of [`six_position`].
#[derive(Debug, Clone, Copy, Default)]
pub struct SixPositionOptions {
    /// Accept `+` and `−` means of the same sign. Off by default, because for an
    /// accelerometer that means the axis was not turned over; a magnetometer with a hard-iron
    /// offset larger than the field can legitimately need it.
    pub allow_same_sign: bool,
    /// The datasheet's noise of one reading, input units
    /// ([`naive_still::datasheet_noise`]), to judge each position's scatter against; `None`
    /// judges it against the other positions'.
    pub noise: Option<f64>,
}

/// Six-position calibration from the readings of each axis with the axis along (`plus[i]`)
/// and against (`minus[i]`) the reference field; values in input units.
///
/// Errors ([`Error::Degenerate`], naming the axis): a position with no samples, non-finite
/// samples, a position of a moving sensor ([`naive_still::check_moving`]), `+` and `−` means
/// of the same sign (the axis was not flipped) unless allowed, a `+` mean not above the `−`
/// mean (swapped files), and a zero scale. A position that scatters far more than a resting
/// sensor is a warning in [`NaiveFit::warnings`].
pub fn six_position(
    plus: [&[f64]; 3],
    minus: [&[f64]; 3],
    opts: SixPositionOptions,
) -> Result<NaiveFit> {
    let mut fit = NaiveFit {
        model: "six-position",
        scale: [0.0; 3],
        offset: [0.0; 3],
        samples: [0; 3],
        plus: None,
        minus: None,
        warnings: Vec::new(),
    };
    let mut plus_stats = [MeanStd {
        mean: 0.0,
        std: 0.0,
    }; 3];
    let mut minus_stats = plus_stats;
    for i in 0..3 {
        plus_stats[i] = position_stats(plus[i], AXES[i], '+')?;
        minus_stats[i] = position_stats(minus[i], AXES[i], '−')?;
    }
    naive_still::check_moving([plus[0], minus[0], plus[1], minus[1], plus[2], minus[2]])?;
    for i in 0..3 {
        let ax = AXES[i];
        let (p, m) = (plus_stats[i], minus_stats[i]);
        let scale = (p.mean - m.mean) / 2.0;
        if scale == 0.0 {
            return Err(Error::Degenerate(format!(
                "axis {ax}: the scale is zero ({ax}+ and {ax}− both read {}); the sensor did not respond, or the same file was given twice",
                p.mean
            )));
        }
        if !opts.allow_same_sign && p.mean.signum() == m.mean.signum() {
            return Err(Error::Degenerate(format!(
                "axis {ax}: {ax}+ and {ax}− have the same sign (means {} and {}), so the axis was not flipped between them; record {ax}− with the {ax} axis pointing the other way (or allow it for a magnetometer with a large hard-iron offset)",
                p.mean, m.mean
            )));
        }
        if scale < 0.0 {
            return Err(Error::Degenerate(format!(
                "axis {ax}: {ax}+ reads less than {ax}− (means {} and {}); the two files are swapped, or the axis was not flipped",
                p.mean, m.mean
            )));
        }
        fit.scale[i] = scale;
        fit.offset[i] = (p.mean + m.mean) / 2.0;
        fit.samples[i] = plus[i].len() + minus[i].len();
    }
    let (p, m) = (plus_stats, minus_stats);
    fit.warnings =
        naive_still::scatter_warnings(&[p[0], m[0], p[1], m[1], p[2], m[2]], fit.scale, opts.noise);
    fit.plus = Some(plus_stats);
    fit.minus = Some(minus_stats);
    Ok(fit)
}

fn position_stats(values: &[f64], ax: &str, sign: char) -> Result<MeanStd> {
    if values.is_empty() {
        return Err(Error::Degenerate(format!(
            "position {ax}{sign} has no samples; record a few seconds with the {ax} axis pointing {}",
            if sign == '+' {
                "along the field (up for gravity)"
            } else {
                "against the field (down for gravity)"
            }
        )));
    }
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(Error::Input(format!(
            "position {ax}{sign}: sample {} is not finite ({})",
            k + 1,
            values[k]
        )));
    }
    Ok(mean_std(values.iter().copied()))
}

/// Splits one axis's readings from a log that holds both of its positions (the axis first
/// one way, then the other) into the positive and the negative readings. Zero readings
/// belong to neither and are dropped.
pub fn split_by_sign(values: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let plus = values.iter().copied().filter(|v| *v > 0.0).collect();
    let minus = values.iter().copied().filter(|v| *v < 0.0).collect();
    (plus, minus)
}

/// How [`minmax`] sets the null shift.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OffsetRule {
    /// `(max + min)/2` per axis.
    #[default]
    Midrange,
    /// The mean of the axis (only right when the tumble covers every direction evenly).
    Mean,
}

/// Min/max calibration from one tumble log (samples in input units).
///
/// Errors: fewer than 2 samples, or an axis that never changes ([`Error::Degenerate`]);
/// non-finite samples ([`Error::Input`]).
pub fn minmax(samples: &[[f64; 3]], rule: OffsetRule) -> Result<NaiveFit> {
    if samples.len() < 2 {
        return Err(Error::Degenerate(format!(
            "{} sample(s) cannot give a min/max calibration; record the sensor while tumbling it through every orientation",
            samples.len()
        )));
    }
    if let Some(k) = samples
        .iter()
        .position(|v| v.iter().any(|x| !x.is_finite()))
    {
        return Err(Error::Input(format!("sample {} is not finite", k + 1)));
    }
    let mut fit = NaiveFit {
        model: "minmax",
        scale: [0.0; 3],
        offset: [0.0; 3],
        samples: [samples.len(); 3],
        plus: None,
        minus: None,
        warnings: Vec::new(),
    };
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for v in samples {
        for i in 0..3 {
            lo[i] = lo[i].min(v[i]);
            hi[i] = hi[i].max(v[i]);
        }
    }
    for i in 0..3 {
        if hi[i] <= lo[i] {
            return Err(Error::Degenerate(format!(
                "axis {}: every sample reads {}, so its range is zero; the log does not tumble (turn the sensor so the {} axis points both along and against the field)",
                AXES[i], lo[i], AXES[i]
            )));
        }
        fit.scale[i] = (hi[i] - lo[i]) / 2.0;
        fit.offset[i] = match rule {
            OffsetRule::Midrange => (hi[i] + lo[i]) / 2.0,
            OffsetRule::Mean => mean_std(samples.iter().map(|v| v[i])).mean,
        };
    }
    Ok(fit)
}

/// Refuses a min/max calibration of `samples` (input units) whose extremes are saturated:
/// samples with a component at or beyond the full-scale `limit` (input units), counted as
/// [`crate::fit::coverage::count_saturated`] counts them for `imucal fit`. A min or a max at
/// the limit is not the field along that axis but the sensor's range, so the scale and the
/// offset of that axis would be wrong (too small, and shifted).
///
/// Errors: [`Error::Degenerate`] naming each axis that reached the limit and how often.
pub fn check_saturated_extremes(samples: &[[f64; 3]], limit: f64) -> Result<()> {
    let (count, per_axis) = crate::fit::coverage::count_saturated(samples, limit);
    if count == 0 {
        return Ok(());
    }
    let axes: Vec<String> = (0..3)
        .filter(|k| per_axis[*k] > 0)
        .map(|k| {
            format!(
                "{} ({})",
                AXES[k],
                crate::io::counted(per_axis[k], "sample")
            )
        })
        .collect();
    Err(Error::Degenerate(format!(
        "{count} of {} samples are saturated (a component at the full-scale limit ±{limit}: \
         {}): the min/max calibration takes each axis's extremes, and there they are the \
         sensor's range, not the field, so that axis's scale and offset would be wrong; record \
         again with a larger full-scale range or gentler motion, or calibrate with imucal fit \
         --drop-saturated",
        samples.len(),
        axes.join(", ")
    )))
}

/// A calibrated norm spreading more than the raw one by this factor (relative spreads,
/// `std / mean`) is warned of.
pub const NORM_WORSE_FACTOR: f64 = 1.1;

/// The warning for a min/max calibration whose calibrated norm (`after`, output units)
/// varies relatively more than the raw norm (`before`, input units) by over
/// [`NORM_WORSE_FACTOR`]: the min and max came from spikes or saturation, not from the
/// field along each axis.
pub fn norm_spread_warning(before: MeanStd, after: MeanStd) -> Option<Warning> {
    let rel = |m: MeanStd| (m.mean > 0.0).then(|| m.std / m.mean);
    let (b, a) = (rel(before)?, rel(after)?);
    (a > NORM_WORSE_FACTOR * b).then_some(Warning::NormSpreadWorse {
        before: b,
        after: a,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_position_closed_form() {
        // Readings o ± s with symmetric noise: the means are exactly o + s and o − s.
        let (s, o) = ([1010.0, 990.0, 1003.5], [-20.0, 8.5, -11.0]);
        let pos = |i: usize, sign: f64| -> Vec<f64> {
            [-3.0, -1.0, 0.0, 1.0, 3.0]
                .iter()
                .map(|n| o[i] + sign * s[i] + n)
                .collect()
        };
        let (p, m): (Vec<_>, Vec<_>) = (0..3).map(|i| (pos(i, 1.0), pos(i, -1.0))).unzip();
        let fit = six_position(
            [&p[0], &p[1], &p[2]],
            [&m[0], &m[1], &m[2]],
            SixPositionOptions::default(),
        )
        .unwrap();
        for i in 0..3 {
            assert!((fit.scale[i] - s[i]).abs() < 1e-12);
            assert!((fit.offset[i] - o[i]).abs() < 1e-12);
            assert_eq!(fit.samples[i], 10);
        }
        // The calibration maps o ± s to ±1 (field 1) and raw counts through input_scale.
        let cal = fit.calibration(1.0, 0.5).unwrap();
        let v = cal.apply([2.0 * (o[0] + s[0]), 2.0 * (o[1] - s[1]), 2.0 * o[2]]);
        assert!((v[0] - 1.0).abs() < 1e-12 && (v[1] + 1.0).abs() < 1e-12 && v[2].abs() < 1e-12);
    }

    #[test]
    fn six_position_errors_name_the_problem() {
        let up = [1000.0, 1001.0];
        let down = [-1000.0, -999.0];
        let opts = SixPositionOptions::default();
        let e = six_position([&up, &up, &up], [&down, &up, &down], opts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("axis y") && e.contains("scale is zero"), "{e}");
        let not_flipped = [990.0, 991.0];
        let e = six_position([&up, &up, &up], [&down, &down, &not_flipped], opts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("axis z") && e.contains("not flipped"), "{e}");
        let ok = six_position(
            [&up, &up, &up],
            [&down, &down, &not_flipped],
            SixPositionOptions {
                allow_same_sign: true,
                noise: None,
            },
        )
        .unwrap();
        assert!((ok.scale[2] - 5.0).abs() < 1e-12);
        let e = six_position([&down, &up, &up], [&up, &down, &down], opts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("swapped"), "{e}");
        let e = six_position([&up, &up, &[]], [&down, &down, &down], opts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("z+ has no samples"), "{e}");
        assert!(matches!(
            six_position([&up, &up, &[f64::NAN]], [&down, &down, &down], opts),
            Err(Error::Input(_))
        ));
    }

    #[test]
    fn minmax_closed_form() {
        let samples = [
            [3.0, -1.0, 0.5],
            [-1.0, 5.0, 0.0],
            [1.0, 1.0, 2.5],
            [2.0, 0.0, -1.5],
        ];
        let fit = minmax(&samples, OffsetRule::Midrange).unwrap();
        assert_eq!(fit.scale, [2.0, 3.0, 2.0]);
        assert_eq!(fit.offset, [1.0, 2.0, 0.5]);
        let fit = minmax(&samples, OffsetRule::Mean).unwrap();
        assert_eq!(fit.offset, [1.25, 1.25, 0.375]);
        let flat = [[1.0, 2.0, 3.0], [2.0, 2.0, 4.0]];
        let e = minmax(&flat, OffsetRule::Midrange).unwrap_err().to_string();
        assert!(e.contains("axis y") && e.contains("does not tumble"), "{e}");
        assert!(minmax(&flat[..1], OffsetRule::Midrange).is_err());
    }

    #[test]
    fn a_norm_spread_beyond_the_raw_one_is_warned_of() {
        let m = |mean, std| MeanStd { mean, std };
        // Relative spreads 2 % raw, 2.1 % after: within the factor 1.1, no warning.
        assert_eq!(norm_spread_warning(m(500.0, 10.0), m(1.0, 0.021)), None);
        let w = norm_spread_warning(m(500.0, 10.0), m(1.0, 0.03)).expect("3 % against 2 %");
        assert_eq!(w.kind(), "norm_spread_worse");
        assert!(
            w.to_string().contains("3.00 % after it against 2.00 %"),
            "{w}"
        );
        assert_eq!(norm_spread_warning(m(0.0, 1.0), m(1.0, 0.5)), None);
    }

    #[test]
    fn split_keeps_signs_apart() {
        let (p, m) = split_by_sign(&[5.0, 4.0, 0.0, -3.0, 6.0, -2.0]);
        assert_eq!(p, [5.0, 4.0, 6.0]);
        assert_eq!(m, [-3.0, -2.0]);
    }
}
