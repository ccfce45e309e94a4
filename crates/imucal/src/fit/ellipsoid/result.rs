//! What an ellipsoid fit returns: [`EllipsoidFit`] with its quality figures, the limits
//! they are judged by, and [`EllipsoidFit::calibration_file`]. Filled in by the driver
//! (`mod.rs`); the limits are used by `solve.rs` and `uncertainty.rs`; uses only `options.rs`.

use super::options::Method;
use crate::calfile::{CalibrationFile, CoverageFigure, Quality};
use crate::core::mat3::{Mat3, Vec3};
use crate::core::{Calibration, SensorKind};
use crate::error::{Error, Result};
use crate::fit::coverage::Coverage;
use crate::fit::model::Model;
use crate::stats::MeanStd;
use crate::warning::Warning;

/// A fitted ellipsoid calibration and its quality figures.
#[derive(Debug, Clone, PartialEq)]
pub struct EllipsoidFit {
    /// The model fitted.
    pub model: Model,
    /// The method used.
    pub method: Method,
    /// `M`, symmetric, output unit per input unit.
    pub matrix: Mat3,
    /// `b`, input units.
    pub offset: Vec3,
    /// `F`, output units.
    pub field: f64,
    /// Samples the final fit used.
    pub samples: usize,
    /// Samples dropped in total (saturated, prefilter, residual rejection).
    pub rejected: usize,
    /// Of those, dropped as saturated.
    pub rejected_saturated: usize,
    /// Of those, dropped by the norm prefilter.
    pub rejected_prefilter: usize,
    /// Of those, dropped by residual rejection.
    pub rejected_residual: usize,
    /// Per-sample keep flags, in input order (false: dropped).
    pub kept: Vec<bool>,
    /// RMS of `|M(x − b)| − F` over the used samples, output units.
    pub residual_rms: f64,
    /// `|x|` of the used samples, input units.
    pub norm_before: MeanStd,
    /// `|M(x − b)|` of the used samples, output units.
    pub norm_after: MeanStd,
    /// Standard errors of `b`, input units.
    pub offset_std: Vec3,
    /// Standard errors of the entries of `M`, output per input unit (0 for fixed entries).
    pub matrix_std: Mat3,
    /// Standard error of `F` (0 for a given field), output units.
    pub field_std: f64,
    /// The largest standard error of a parameter relative to the field (offsets over the
    /// ellipsoid's radius, matrix entries over the matrix's scale): the figure the data's
    /// coverage is judged by ([`MAX_RELATIVE_STD`]), taken at the algebraic sphere fit's
    /// centre and radius (a reference the data determines well), so it does not follow the
    /// fit's own error along its least determined direction; infinite where the likelihood
    /// is flatter than its quadratic model (ml). The target's tolerance of a constrained fit
    /// is not in it (the data's determinacy is judged, not the prior's).
    pub relative_std: f64,
    /// The largest relative standard error of this fit's own parameters, as `relative_std`
    /// measures it (offsets over the ellipsoid's radius, matrix entries over the matrix's
    /// scale) but at the fitted solution and from the reported standard errors (the target's
    /// tolerance included).
    pub fit_relative_std: f64,
    /// RMS orthogonal distance of the used samples to the fitted ellipsoid, input units (the
    /// noise per axis the fit sees).
    pub distance_rms: f64,
    /// The noise per axis estimated from the samples' own local scatter (second differences
    /// of successive samples, median-based, so slow motion and rare spikes do not count),
    /// input units; `None` for fewer than 16 samples.
    pub local_noise: Option<f64>,
    /// The noise per axis of a typical sample: `1.4826 ×` the median absolute orthogonal
    /// distance (robust to outliers), input units; never below rounding ([`RESOLUTION_FLOOR`]
    /// of the samples' spread).
    pub typical_noise: f64,
    /// Used samples whose orthogonal distance is more than [`OUTLIER_SIGMAS`] robust noise
    /// standard deviations (`1.4826 ×` the median absolute distance).
    pub outliers: usize,
    /// How much of the sphere of directions the calibrated samples cover.
    pub coverage: Coverage,
    /// Iterations (course: until converged, at most as asked; radial, ml: Levenberg–Marquardt
    /// iterations; linear: 0).
    pub iterations: usize,
    /// Whether the known field constrained the ellipsoid's size ([`FieldConstraint`](super::FieldConstraint)): the
    /// equal-volume radius is then `F` input units and `det M = 1`.
    pub field_constrained: bool,
    /// The target's relative tolerance `σ_t` the standard errors include
    /// ([`TargetTolerance::relative`](super::TargetTolerance::relative); 0 when the constraint was not used).
    pub target_tolerance: f64,
}

/// The largest relative standard error ([`EllipsoidFit::relative_std`]) of a fit that is
/// accepted: 4 %. Beyond it the data leaves a parameter effectively undetermined (the error
/// is no longer small enough for a linearised standard error to describe it), and the fit is
/// refused with the rotation that would determine it.
pub const MAX_RELATIVE_STD: f64 = 0.04;

/// A fit whose RMS orthogonal distance is more than this many times the noise the samples
/// show ([`EllipsoidFit::noise`]) is warned of ([`Warning::ResidualAboveNoise`]): motion,
/// spikes or a wrong model.
pub const MAX_RESIDUAL_OVER_NOISE: f64 = 3.0;

/// A sample farther from the ellipsoid than this many robust noise standard deviations counts
/// as an outlier in [`EllipsoidFit::outliers`].
pub const OUTLIER_SIGMAS: f64 = 5.0;

/// The smallest noise the fit's figures report, relative to the samples' spread: below it a
/// distance is floating-point rounding (a 30-bit sensor would resolve 1e-9 of its range).
pub const RESOLUTION_FLOOR: f64 = 1e-9;

/// Raw values that look already calibrated ([`EllipsoidFit::already_calibrated`]): the
/// fitted calibration is a pure scale within its own standard errors, and the raw values
/// have the length of a reference (1, the field, gravity in m/s², the Earth's field).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AlreadyCalibrated {
    /// The raw samples' radius, input units: the field over the fitted matrix's mean gain,
    /// `F / det(M)^(1/3)`.
    pub radius: f64,
    /// The reference that radius matches, in input units.
    pub reference: f64,
    /// What the reference is, e.g. `1 (g, or vectors normalised to length 1)`.
    pub reference_name: String,
    /// The largest departure of the fit from a pure scale (an offset component, or a matrix
    /// entry off `g·I`), in its standard errors (at most [`ALREADY_CALIBRATED_SIGMAS`]; the
    /// offset's alone when the matrix passed by leaving the norms' scatter as it was).
    pub sigmas: f64,
    /// When the matrix passed by the norms' scatter, not its standard errors: the relative
    /// scatter (std/mean) of the calibrated and of the raw norms.
    pub scatter: Option<[f64; 2]>,
}

/// A fit whose offset and matrix lie within this many standard errors of a pure scale
/// `g·I` (and no offset) cannot be told from no calibration at all.
pub const ALREADY_CALIBRATED_SIGMAS: f64 = 3.0;

impl AlreadyCalibrated {
    /// The warning ([`Warning::AlreadyCalibrated`]), the raw radius in `input_unit`.
    pub fn warning(&self, input_unit: &str) -> Warning {
        Warning::AlreadyCalibrated {
            radius: self.radius,
            unit: input_unit.to_string(),
            reference: self.reference_name.clone(),
            sigmas: self.sigmas,
            scatter: self.scatter,
        }
    }
}

/// A matrix whose calibrated norms keep at least this share of the raw norms' relative
/// scatter (std/mean) does not correct anything the data can see.
pub const NO_BETTER: f64 = 0.9;

/// How far, as a fraction, the raw radius may be from a reference and still match it: an
/// on-board calibration or a unit conversion leaves the length within a few percent (local
/// gravity is 9.78 to 9.83 m/s²).
pub const REFERENCE_TOLERANCE: f64 = 0.03;

impl EllipsoidFit {
    /// The verdicts on this fit, in the order the command line prints them: a constrained
    /// fit's standard error that the target's tolerance dominates, gaps in the coverage,
    /// outliers and a residual far above the noise the samples show (both only when the fit
    /// was not already robust or rejecting: `robust_already`), and saturated samples dropped.
    pub fn warnings(&self, robust_already: bool) -> Vec<Warning> {
        let mut out = Vec::new();
        if self.field_constrained && self.fit_relative_std > MAX_RELATIVE_STD {
            out.push(Warning::ToleranceDominates {
                relative_std: self.fit_relative_std,
                limit: MAX_RELATIVE_STD,
                tolerance: self.target_tolerance,
            });
        }
        out.extend(self.coverage.warning());
        if !robust_already {
            out.extend(self.quality_warnings());
        }
        if self.rejected_saturated > 0 {
            out.push(Warning::SaturatedDropped {
                count: self.rejected_saturated,
            });
        }
        out
    }

    /// Whether the raw values look already calibrated (on board, or normalised before they
    /// were logged), so that this fit only confirms that calibration: every offset component
    /// within [`ALREADY_CALIBRATED_SIGMAS`] standard errors of zero; every entry of `M − g·I`
    /// (`g = det(M)^(1/3)`) within as many standard errors of zero, or else a matrix that
    /// leaves the calibrated norms' relative scatter at [`NO_BETTER`] of the raw norms' or
    /// more (it corrects nothing the data can see); a millionth of the radius or gain is
    /// allowed for rounding; and the raw radius `F/g` within [`REFERENCE_TOLERANCE`] (or 3 standard errors of `g`, when
    /// larger) of a reference length:
    ///
    /// * 1 (an accelerometer in g, or vectors normalised to length 1), any sensor;
    /// * `given_field`, the field the fit was asked for (the values are already in its unit);
    /// * an accelerometer's 9.80665 (m/s²);
    /// * a magnetometer's Earth field, 25 to 65 µT, read as µT, nT (×1000) or gauss (×0.01).
    ///
    /// `None` when the fit is a real correction or the length matches no reference.
    pub fn already_calibrated(
        &self,
        kind: SensorKind,
        given_field: Option<f64>,
    ) -> Option<AlreadyCalibrated> {
        let g = crate::core::mat3::det(&self.matrix).cbrt();
        if !(g.is_finite() && g > 0.0) {
            return None;
        }
        let radius = self.field / g;
        // A departure from zero in standard errors, beyond a rounding floor.
        let off = |value: f64, std: f64, floor: f64| {
            let excess = value.abs() - floor;
            match excess > 0.0 {
                false => 0.0,
                true if std > 0.0 => excess / std,
                true => f64::INFINITY,
            }
        };
        let centred = (0..3)
            .map(|k| off(self.offset[k], self.offset_std[k], 1e-6 * radius))
            .fold(0.0, f64::max);
        let sigmas = (0..9)
            .map(|i| {
                let (k, j) = (i / 3, i % 3);
                let pure = if j == k { g } else { 0.0 };
                off(self.matrix[k][j] - pure, self.matrix_std[k][j], 1e-6 * g)
            })
            .fold(centred, f64::max);
        // Errors correlated from sample to sample (a hand's motion) make the standard errors
        // optimistic; a matrix that leaves the norms as scattered as they were is no better
        // than a pure scale either.
        let relative = |n: &MeanStd| n.std / n.mean;
        let no_better = relative(&self.norm_after) >= NO_BETTER * relative(&self.norm_before);
        if centred > ALREADY_CALIBRATED_SIGMAS || (sigmas > ALREADY_CALIBRATED_SIGMAS && !no_better)
        {
            return None;
        }
        // Which test the matrix passed: its standard errors, or the norms' scatter.
        let (sigmas, scatter) = if sigmas > ALREADY_CALIBRATED_SIGMAS {
            let r = [relative(&self.norm_after), relative(&self.norm_before)];
            (centred, Some(r))
        } else {
            (sigmas, None)
        };
        let gain_std = (0..3).map(|k| self.matrix_std[k][k]).fold(0.0, f64::max) / g;
        let tolerance = REFERENCE_TOLERANCE.max(3.0 * gain_std);
        let near = |r: f64| (radius / r - 1.0).abs() <= tolerance;
        let mut references: Vec<(f64, String)> =
            vec![(1.0, "1 (g, or vectors normalised to length 1)".into())];
        if let Some(f) = given_field {
            references.push((
                f,
                format!("the field {f} asked for (values already in its unit)"),
            ));
        }
        match kind {
            SensorKind::Accel => references.push((9.80665, "1 g in m/s^2 (9.80665)".into())),
            SensorKind::Mag => {
                for (per_ut, unit) in [(1.0, "µT"), (1000.0, "nT"), (0.01, "gauss")] {
                    let ut = radius / per_ut;
                    if (25.0..=65.0).contains(&ut) {
                        references
                            .push((radius, format!("the Earth's field in {unit} ({ut:.1} µT)")));
                    }
                }
            }
            SensorKind::Gyro => {}
        }
        let (reference, reference_name) = references.into_iter().find(|(r, _)| near(*r))?;
        Some(AlreadyCalibrated {
            radius,
            reference,
            reference_name,
            sigmas,
            scatter,
        })
    }

    /// Warnings on the residuals: samples that look like outliers, and a residual far above
    /// the noise the samples' own scatter shows (motion, spikes, a wrong model).
    fn quality_warnings(&self) -> Vec<Warning> {
        let mut out = Vec::new();
        if self.outliers > 0 {
            out.push(Warning::Outliers {
                outliers: self.outliers,
                samples: self.samples,
                sigmas: OUTLIER_SIGMAS,
            });
        }
        if let Some((noise, local)) = self.noise() {
            if self.distance_rms > MAX_RESIDUAL_OVER_NOISE * noise {
                out.push(Warning::ResidualAboveNoise {
                    residual: self.distance_rms,
                    noise,
                    local,
                });
            }
        }
        out
    }

    /// The noise per axis the data itself shows, input units, and whether it is the local
    /// scatter of successive samples (a continuous recording) rather than the typical
    /// sample's distance (median-based): the smaller of the two; `None` when zero.
    pub fn noise(&self) -> Option<(f64, bool)> {
        let typical = self.typical_noise;
        let local = self.local_noise.filter(|n| *n > 0.0 && *n < typical);
        let noise = local.unwrap_or(typical);
        (noise > 0.0).then_some((noise, local.is_some()))
    }

    /// The fit as a calibration file for `kind`: `input_scale` is the unit per raw LSB the
    /// fitted samples were scaled by, `output_unit` the unit of `field`. The quality figures
    /// (samples, rejected, residual RMS, norms, offset and matrix standard errors) go with it.
    pub fn calibration_file(
        &self,
        kind: SensorKind,
        input_scale: f64,
        output_unit: &str,
    ) -> Result<CalibrationFile> {
        let cal = Calibration::new(self.matrix, self.offset, input_scale)
            .map_err(|e| Error::Degenerate(format!("the fitted calibration is unusable: {e}")))?;
        let mut file = CalibrationFile::new(
            kind,
            self.model.name(),
            self.method.name(),
            &cal,
            "LSB",
            output_unit,
            self.field,
        );
        file.quality = Quality {
            samples: Some(self.samples),
            rejected: Some(self.rejected),
            residual_rms: Some(self.residual_rms),
            norm_before: Some(self.norm_before),
            norm_after: Some(self.norm_after),
            offset_std: Some(self.offset_std),
            coverage: Some(CoverageFigure {
                regions: self.coverage.regions,
                empty: self.coverage.empty,
            }),
            ..Quality::default()
        };
        file.quality.extra.insert(
            "matrix_std".into(),
            serde_json::to_value(self.matrix_std).expect("finite matrix serialises"),
        );
        if self.field_constrained {
            file.quality
                .extra
                .insert("field_constrained".into(), serde_json::json!(true));
            file.quality.extra.insert(
                "target_tolerance".into(),
                serde_json::json!(self.target_tolerance),
            );
        }
        for (key, v) in [
            ("field_std", self.field_std),
            ("determinacy_relative_std", self.relative_std),
            ("fit_relative_std", self.fit_relative_std),
            ("distance_rms", self.distance_rms),
        ] {
            file.quality.extra.insert(key.into(), serde_json::json!(v));
        }
        Ok(file)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{fit, Field, FitOptions};
    use super::*;
    use crate::sim::rng::SimRng;
    use crate::testing::spiral;

    /// `n` directions on a Fibonacci spiral, mapped by `raw(direction)` and noised by
    /// `noise` per axis.
    fn tumble(n: usize, noise: f64, seed: u64, mut raw: impl FnMut(Vec3) -> Vec3) -> Vec<Vec3> {
        let mut rng = SimRng::new(seed);
        spiral(n)
            .into_iter()
            .map(|d| {
                let v = raw(d);
                let e = rng.gaussian3();
                [0, 1, 2].map(|k| v[k] + noise * e[k])
            })
            .collect()
    }

    fn fitted(samples: &[Vec3], field: Field) -> EllipsoidFit {
        fit(
            samples,
            &FitOptions {
                field,
                ..FitOptions::default()
            },
        )
        .unwrap()
    }

    #[test]
    fn unit_vectors_and_calibrated_values_look_already_calibrated() {
        // Normalised before logging: exactly unit vectors.
        let unit = tumble(2000, 0.0, 1, |d| d);
        let f = fitted(&unit, Field::Value(1.0));
        let a = f.already_calibrated(SensorKind::Accel, Some(1.0)).unwrap();
        assert_eq!(a.reference, 1.0);
        assert!(a.scatter.is_none(), "{a:?}");
        // On-board calibrated in g with noise and a tiny offset well inside its errors.
        let g = tumble(3000, 0.01, 2, |d| [d[0] + 1e-4, d[1], d[2]]);
        let a = fitted(&g, Field::Value(1.0))
            .already_calibrated(SensorKind::Accel, Some(1.0))
            .unwrap();
        assert!(a.sigmas <= ALREADY_CALIBRATED_SIGMAS, "{a:?}");
        // In m/s^2, fitted with --field auto.
        let si = tumble(3000, 0.05, 3, |d| d.map(|v| 9.80665 * v));
        let a = fitted(&si, Field::Auto)
            .already_calibrated(SensorKind::Accel, None)
            .unwrap();
        assert_eq!(a.reference, 9.80665, "{a:?}");
        // A magnetometer calibrated in µT (45 µT), --field auto: the Earth's field.
        let ut = tumble(3000, 0.2, 4, |d| d.map(|v| 45.0 * v));
        let f = fitted(&ut, Field::Auto);
        let a = f.already_calibrated(SensorKind::Mag, None).unwrap();
        assert!(a.reference_name.contains("µT"), "{a:?}");
        assert!(f.already_calibrated(SensorKind::Accel, None).is_none());
        let w = a.warning("LSB").to_string();
        assert!(w.starts_with("these values look already calibrated"), "{w}");
        assert!(w.contains("log its raw values"), "{w}");
    }

    #[test]
    fn a_real_correction_or_an_unknown_length_is_not_already_calibrated() {
        // A raw accelerometer in g by its nominal scale: 2 % gain error, 30 mg offset.
        let raw = tumble(3000, 0.005, 5, |d| {
            [1.02 * d[0] + 0.03, d[1], 0.99 * d[2] - 0.01]
        });
        let f = fitted(&raw, Field::Value(1.0));
        assert!(f.already_calibrated(SensorKind::Accel, Some(1.0)).is_none());
        // A small offset the data resolves (5 mg at 1 mg noise over 3000 samples).
        let off = tumble(3000, 0.001, 6, |d| [d[0] + 0.005, d[1], d[2]]);
        let f = fitted(&off, Field::Value(1.0));
        assert!(f.already_calibrated(SensorKind::Accel, Some(1.0)).is_none());
        // A perfect sphere of 16384 counts (raw, no offset): no reference has that length.
        let counts = tumble(3000, 5.0, 7, |d| d.map(|v| 16384.0 * v));
        let f = fitted(&counts, Field::Auto);
        assert!(f.already_calibrated(SensorKind::Accel, None).is_none());
    }

    #[test]
    fn motion_that_hides_the_matrix_is_judged_by_the_norms_scatter() {
        // Calibrated values whose errors are correlated from sample to sample (a hand's
        // linear acceleration, slow against the sampling): the matrix's standard errors are
        // optimistic, the norms' scatter is not improved by it.
        let mut rng = SimRng::new(8);
        let mut push = [0.0; 3];
        let shaky = tumble(3000, 0.0, 9, |d| {
            for p in &mut push {
                *p = 0.8 * *p + 0.1 * rng.gaussian();
            }
            [0, 1, 2].map(|k| d[k] + push[k])
        });
        let f = fitted(&shaky, Field::Value(1.0));
        if let Some(a) = f.already_calibrated(SensorKind::Accel, Some(1.0)) {
            assert!(a.sigmas <= ALREADY_CALIBRATED_SIGMAS, "{a:?}");
            let [after, before] = a.scatter.expect("judged by the norms' scatter");
            assert!(after >= NO_BETTER * before, "{a:?}");
            assert!(a.warning("g").to_string().contains("--still 20"));
        } else {
            panic!(
                "shaky calibrated values: {:?} {:?} {:?} {:?} {:?} {:?}",
                f.offset, f.offset_std, f.matrix, f.matrix_std, f.norm_before, f.norm_after
            );
        }
    }

    /// `n` pose directions: a Fibonacci spiral over the cap within `cap_deg` of +z (180:
    /// the whole sphere), each held for `hold` noisy samples of a raw sensor (offset, gains).
    fn poses(n: usize, cap_deg: f64, hold: usize, seed: u64) -> Vec<Vec3> {
        let mut rng = SimRng::new(seed);
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let low = cap_deg.to_radians().cos();
        let mut out = Vec::new();
        for i in 0..n {
            let z = 1.0 - (1.0 - low) * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            let d = [r * a.cos(), r * a.sin(), z];
            for _ in 0..hold {
                let e = rng.gaussian3();
                out.push([
                    1.02 * d[0] + 0.03 + 1e-3 * e[0],
                    0.98 * d[1] - 0.02 + 1e-3 * e[1],
                    d[2] + 0.01 + 1e-3 * e[2],
                ]);
            }
        }
        out
    }

    #[test]
    fn well_spread_poses_are_not_a_tumble_with_gaps() {
        for hold in [1, 200] {
            let f = fitted(&poses(30, 180.0, hold, 11), Field::Value(1.0));
            let p = f.coverage.poses.as_ref().expect("30 poses");
            assert_eq!(p.count, 30, "{p:?}");
            assert!(p.largest_gap_deg < 40.0, "{p:?}");
            assert!(f.coverage.gap_share > 0.5, "the regions alone see gaps");
            assert!(f.coverage.warning().is_none(), "{:?}", f.coverage.warning());
        }
    }

    #[test]
    fn poses_on_one_side_are_warned_of_in_words_for_poses() {
        for hold in [1, 100] {
            let f = fitted(&poses(30, 70.0, hold, 12), Field::Value(1.0));
            let p = f.coverage.poses.as_ref().expect("30 poses");
            assert_eq!(p.count, 30);
            // The farthest direction from the cap within 70 deg of +z is -z, 110 deg away.
            assert!((p.largest_gap_deg - 110.0).abs() < 3.0, "{p:?}");
            let w = f.coverage.warning().expect("a pose gap").to_string();
            let covered = format!(
                "within {:.0} deg of the sensor's +z axis",
                180.0 - p.largest_gap_deg
            );
            assert!(w.starts_with("30 poses cover the directions "), "{w}");
            assert!(w.contains(&covered), "{w}");
            assert!(
                w.contains(&format!(
                    "within {:.0} deg of its -z axis",
                    p.largest_gap_deg
                )),
                "{w}"
            );
            assert!(w.contains("rotate the sensor about its x or y axis"), "{w}");
            assert!(!w.contains("% gaps"), "{w}");
        }
        // A continuous tumble is judged by its regions, as before.
        let half = tumble(3000, 1e-3, 13, |d| [d[0], d[1], d[2].abs()]);
        let f = fitted(&half, Field::Value(1.0));
        assert!(f.coverage.poses.is_none());
        assert!(f.coverage.warning().unwrap().to_string().contains("% gaps"));
    }

    #[test]
    fn the_largest_empty_cap_of_six_positions_is_the_cube_corner() {
        let six = [
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        let p = crate::fit::coverage::poses(six).unwrap();
        assert_eq!(p.count, 6);
        // acos(1/sqrt 3) = 54.74 deg, found on the grid to within its spacing.
        assert!((p.largest_gap_deg - 54.74).abs() < 2.0, "{p:?}");
        assert!(p.largest_gap_deg < crate::fit::coverage::POSE_GAP_DEG);
    }
}
