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

/// A sample farther from the ellipsoid than this many robust noise standard deviations counts
/// as an outlier in [`EllipsoidFit::outliers`].
pub const OUTLIER_SIGMAS: f64 = 5.0;

/// The smallest noise the fit's figures report, relative to the samples' spread: below it a
/// distance is floating-point rounding (a 30-bit sensor would resolve 1e-9 of its range).
pub const RESOLUTION_FLOOR: f64 = 1e-9;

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
        // The noise the data itself shows: the typical sample's distance (median-based), and
        // the local scatter of successive samples when the log is a continuous recording.
        let typical = self.typical_noise;
        let local = self.local_noise.filter(|n| *n > 0.0 && *n < typical);
        let noise = local.unwrap_or(typical);
        if noise > 0.0 && self.distance_rms > 3.0 * noise {
            out.push(Warning::ResidualAboveNoise {
                residual: self.distance_rms,
                noise,
                local: local.is_some(),
            });
        }
        out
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
