//! 3-D ellipsoid calibration of accelerometers and magnetometers from tumble data.
//!
//! A tumble log samples one field (gravity, the Earth's magnetic field) in every orientation;
//! the raw samples `x` (input units, i.e. raw counts times the input scale) lie on an
//! ellipsoid. The calibration is
//!
//! ```text
//! v = M (x − b),   |v| = F
//! ```
//!
//! with offset `b` (null shift, hard iron; input units), matrix `M` (output unit per input
//! unit) and field `F` (output units: 1 for g, the local field in µT).
//!
//! **Matrix convention.** Any `M` with the same `MᵀM` gives the same `|v|`, so tumble data
//! determines `M` only up to a rotation. imucal reports the unique *symmetric positive-definite*
//! `M` (the symmetric square root of the ellipsoid's quadric matrix `MᵀM`), as Magneto's `Ainv`
//! is; a non-symmetric result (the course method) is converted by `M = (MᵀM)^½`, which leaves
//! every `|v|` unchanged.
//!
//! **Models**: `sphere` (`M = g·I`, 4 parameters), `diag` (`M = diag(g)`, 6), `full` (symmetric
//! `M`: scale, cross-coupling, soft iron, 9).
//!
//! **Methods** (each first fits the unit sphere, `F = 1`, then scales `M` by `F`):
//! * `linear`: the algebraic fit of [`super::quadric`] (Li & Griffiths, as Magneto), one pass;
//! * `course`: the course's iterative method (Dorveaux et al. 2009): centre the data on its
//!   mean, then `K` times project the corrected samples radially onto the unit sphere and solve
//!   the affine map (restricted to the model) that best reaches them, by linear least squares;
//! * `radial`: nonlinear least squares of the radial residual `rᵢ = |M(xᵢ − b)| − 1` by
//!   Levenberg–Marquardt ([`super::lm`]), started from `linear`;
//! * `ml`: the maximum-likelihood fit under Gaussian noise on the raw vector: least squares of
//!   each sample's orthogonal distance to the ellipsoid, the foot points solved inside every
//!   Levenberg–Marquardt evaluation, started from `linear`, then the second-order bias
//!   correction.
//!
//! **Uncertainty.** `offset_std` and `matrix_std` are standard errors from the Fisher
//! information of the orthogonal model with the directions eliminated, `σ² (Σ gᵢgᵢᵀ)⁻¹` at the
//! reported solution, `σ² = Σ dᵢ² / (N − p)` (`dᵢ` the orthogonal distances), for every method;
//! for `ml` at noise above 4 % of the radius they come from the sandwich (Huber–White)
//! covariance `H⁻¹ (Σ dᵢ² gᵢgᵢᵀ) H⁻¹`, `H` the Hessian of the cost (the information
//! understates the errors there), and with a robust loss always from the M-estimator's
//! sandwich `H⁻¹ (Σ ψᵢ² gᵢgᵢᵀ) H⁻¹`, `ψᵢ = ρ'(dᵢ)`. Whether the data determines the model is
//! judged by the standard errors at the algebraic sphere fit (`relative_std`). With the known
//! field's constraint the covariance also carries the uncertainty of the constraint's target
//! ([`FitOptions::target_tolerance`]): `9σ_t²·v vᵀ`, `v` the solution's sensitivity to it.
//!
//! **`--field auto`** keeps the ellipsoid's own size: `F = det(M₁)^(−1/3)` for the unit-sphere
//! fit `M₁` (the radius of the sphere of equal volume, in input units), so that `det M = 1`.

use nalgebra::{Matrix3, Matrix4, SymmetricEigen};

use super::constraint::Volume;
pub use super::constraint::{
    TargetTolerance, DEFAULT_GAIN_TOLERANCE, GRAVITY_TOLERANCE, MAGNETIC_FIELD_TOLERANCE,
};
use super::coverage::{self, Coverage, Survey};
use super::orthogonal::{self, Loss};
use std::borrow::Cow;

use super::lm::{self, Normal};
use super::model;
pub use super::model::Model;
use super::parallel::par_sum;
use super::quadric::{self, QuadricShape, Scatter};
use super::radial;
use crate::calfile::{CalibrationFile, CoverageFigure, Quality};
use crate::core::mat3::{self, Mat3, Vec3};
use crate::core::{Calibration, SensorKind};
use crate::error::{Error, Result};
use crate::stats::{mean_std, MeanStd};
use crate::warning::Warning;

/// How to fit it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Algebraic least squares with Li & Griffiths' ellipsoid constraint (Magneto's fit).
    Linear,
    /// The course's iterative projection method, with at most this many iterations (it stops
    /// earlier once converged).
    Course(usize),
    /// Levenberg–Marquardt on the radial residual `|a(x − b)| − 1`, started from `Linear`.
    Radial,
    /// Maximum likelihood: Levenberg–Marquardt on the orthogonal distance of every sample to
    /// the ellipsoid (Gaussian noise on the raw vector, each sample's direction a nuisance
    /// parameter eliminated inside every iteration), started from `Linear`.
    Ml,
}

impl Method {
    /// `linear`, `course`, `radial` or `ml`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Linear => "linear",
            Method::Course(_) => "course",
            Method::Radial => "radial",
            Method::Ml => "ml",
        }
    }
}

/// The most iterations `Method::Course` accepts (each is a pass over the samples; the method
/// stops earlier once an iteration changes nothing).
pub const MAX_COURSE_ITERATIONS: usize = 100_000;

/// A robust loss for the orthogonal distances (`Method::Ml`), solved by iteratively reweighted
/// least squares inside Levenberg–Marquardt. The threshold is a multiple of the noise, which
/// is estimated robustly (`1.4826 ×` the median absolute distance) from a first, plain fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Robust {
    /// Huber's loss, quadratic within `1.345 σ` (95 % efficiency under Gaussian noise).
    Huber,
    /// Cauchy's loss with scale `2.385 σ` (95 % efficiency; outliers' weight tends to zero).
    Cauchy,
}

impl Robust {
    /// `huber` or `cauchy`.
    pub fn name(self) -> &'static str {
        match self {
            Robust::Huber => "huber",
            Robust::Cauchy => "cauchy",
        }
    }

    fn loss(self, sigma: f64) -> Loss {
        match self {
            Robust::Huber => Loss::Huber(1.345 * sigma),
            Robust::Cauchy => Loss::Cauchy(2.385 * sigma),
        }
    }
}

/// The magnitude calibrated samples should have.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Field {
    /// This value, in output units (1 for g, 47.64 for µT...).
    Value(f64),
    /// The fitted ellipsoid's equal-volume radius, in input units (`det M = 1`).
    Auto,
}

/// When the known field ([`Field::Value`]) also constrains the ellipsoid's size (a penalty on
/// `ln det`, see docs/ellipsoid-fit.md): the raw samples are then taken to be in the output's
/// unit by the sensor's nominal sensitivity, and the fit keeps the ellipsoid's equal-volume
/// radius at `F` input units (`det M = 1`: the geometric-mean gain is the nominal one). This
/// determines the scale a partial coverage leaves free (a cap, a flat vehicle); it biases the
/// gains by the error of that assumption (a field 2 % off moves them by about 2 %); the
/// standard errors include it as [`FitOptions::target_tolerance`] says. `Method::Ml` only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FieldConstraint {
    /// Never: the field only sets the scale of `M` (the samples alone determine the fit).
    #[default]
    Never,
    /// When the samples alone do not determine the model (the fit would be refused), fit
    /// again with the constraint ([`EllipsoidFit::field_constrained`] says it was used).
    WhenNeeded,
    /// Always.
    Always,
}

/// When a sample counts as saturated (a component at the sensor's full-scale limit).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Saturation {
    /// Never (the limit is unknown).
    #[default]
    Unknown,
    /// At a component of at least this magnitude, in input units.
    Limit(f64),
    /// At `32767·|scale|`, when the samples are the raw counts of a 16-bit sensor times
    /// `scale` ([`coverage::raw_16bit_counts`]); never otherwise. The raw-count test runs
    /// only when some component reaches the limit.
    Raw16 {
        /// Input units per count.
        scale: f64,
    },
}

/// What to fit and which samples to use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// The model.
    pub model: Model,
    /// The method.
    pub method: Method,
    /// The target magnitude.
    pub field: Field,
    /// Refit once after dropping samples whose residual is more than this many standard
    /// deviations (N − 1) from the mean residual.
    pub reject_sigma: Option<f64>,
    /// Magneto's prefilter: before fitting, drop samples whose norm differs from the mean norm
    /// by more than this many standard deviations (N − 1).
    pub prefilter_norm_sigma: Option<f64>,
    /// Which samples are saturated.
    pub saturation: Saturation,
    /// Drop saturated samples instead of failing.
    pub drop_saturated: bool,
    /// A robust loss for `Method::Ml` (`None`: least squares, the Gaussian likelihood).
    pub robust: Option<Robust>,
    /// Remove the second-order noise bias of `Method::Ml` (the noise inflates the fitted
    /// ellipsoid by about `σ²` times its curvature): one Gauss–Newton step with every
    /// distance reduced by `σ̂² hᵢ`, `hᵢ` the mean curvature at its foot point.
    pub bias_correction: bool,
    /// Whether the known field also constrains the ellipsoid's size.
    pub field_constraint: FieldConstraint,
    /// How well the constraint's target is known (relative, 1-sigma): the sensor's mean
    /// sensitivity against its nominal one and the field's magnitude. A constrained fit's
    /// standard errors include it (the covariance gains `9σ_t²·v vᵀ`, `v` the solution's
    /// sensitivity to the target); it changes nothing where the constraint is not used. The
    /// default, zero, takes the target as exact.
    pub target_tolerance: TargetTolerance,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            model: Model::Full,
            method: Method::Ml,
            field: Field::Auto,
            reject_sigma: None,
            prefilter_norm_sigma: None,
            saturation: Saturation::Unknown,
            drop_saturated: false,
            robust: None,
            bias_correction: true,
            field_constraint: FieldConstraint::Never,
            target_tolerance: TargetTolerance::default(),
        }
    }
}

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
    /// Whether the known field constrained the ellipsoid's size ([`FieldConstraint`]): the
    /// equal-volume radius is then `F` input units and `det M = 1`.
    pub field_constrained: bool,
    /// The target's relative tolerance `σ_t` the standard errors include
    /// ([`TargetTolerance::relative`]; 0 when the constraint was not used).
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

/// A unit-sphere solution in input units: `|a (x − b)| = 1`.
#[derive(Debug, Clone, Copy)]
struct Unit {
    a: Mat3,
    b: Vec3,
}

/// The data frame the solvers work in: `u = (x − origin) / scale`, with the origin at the
/// mean and the scale the RMS distance from it (so the numbers are of order one).
#[derive(Debug, Clone, Copy)]
struct Frame {
    origin: Vec3,
    scale: f64,
}

impl Frame {
    /// The frame of samples with mean `origin` and covariance `cov` (`1/N`).
    fn of_moments(origin: Vec3, cov: &Mat3) -> Frame {
        Frame {
            origin,
            scale: (cov[0][0] + cov[1][1] + cov[2][2]).max(0.0).sqrt(),
        }
    }

    fn normalise(&self, x: Vec3) -> Vec3 {
        mat3::scale(mat3::sub(x, self.origin), 1.0 / self.scale)
    }

    /// A unit solution in `u` coordinates, expressed in input units.
    fn unit_to_x(&self, a_u: &Mat3, b_u: Vec3) -> Unit {
        Unit {
            a: a_u.map(|r| r.map(|v| v / self.scale)),
            b: mat3::add(self.origin, mat3::scale(b_u, self.scale)),
        }
    }

    fn unit_to_u(&self, unit: &Unit) -> (Mat3, Vec3) {
        (
            unit.a.map(|r| r.map(|v| v * self.scale)),
            self.normalise(unit.b),
        )
    }
}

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

/// Fits an ellipsoid calibration to `samples` (input units).
///
/// Fails with [`Error::Degenerate`] when the samples cannot determine the model: too few,
/// constant, on a line or a plane, saturated, one hemisphere only for `diag`/`full` with the
/// methods other than `ml`, or (every method and model) a standard error above
/// [`MAX_RELATIVE_STD`] of the field; the message names the rotation to add and, for `full`
/// or `diag`, a smaller model the data does determine. Fails with [`Error::Input`] on
/// invalid options.
pub fn fit(samples: &[Vec3], opts: &FitOptions) -> Result<EllipsoidFit> {
    match fit_constrained(samples, opts)? {
        Ok(f) => Ok(f),
        Err(msg) => Err(Error::Degenerate(msg + &reduced_advice(samples, opts))),
    }
}

/// Fits `full`, `diag` and `sphere` and returns the one of least Bayesian information
/// criterion `N ln(Σd²/N) + p ln N` (`d` the orthogonal distances, `p` the parameters) among
/// those the data determines (`opts.model` is ignored). Fails as [`fit`] does for `full` when
/// no model is determined.
pub fn fit_auto(samples: &[Vec3], opts: &FitOptions) -> Result<EllipsoidFit> {
    let mut best: Option<(f64, EllipsoidFit)> = None;
    let mut first_refusal = None;
    for model in [Model::Full, Model::Diag, Model::Sphere] {
        let o = FitOptions { model, ..*opts };
        match fit_constrained(samples, &o) {
            Ok(Ok(f)) => {
                let n = f.samples as f64;
                let p = model.params() - usize::from(f.field_constrained);
                let bic =
                    n * (f.distance_rms * f.distance_rms).max(1e-300).ln() + p as f64 * n.ln();
                if best.as_ref().is_none_or(|(b, _)| bic < *b) {
                    best = Some((bic, f));
                }
            }
            Ok(Err(msg)) => {
                first_refusal.get_or_insert(Error::Degenerate(msg));
            }
            Err(e) => {
                first_refusal.get_or_insert(e);
            }
        }
    }
    match (best, first_refusal) {
        (Some((_, f)), _) => Ok(f),
        (None, Some(e)) => Err(e),
        (None, None) => Err(Error::Degenerate("no model could be fitted".into())),
    }
}

/// For a refused `full` or `diag` fit: the smaller models the data determines, in words.
fn reduced_advice(samples: &[Vec3], opts: &FitOptions) -> String {
    let smaller: &[Model] = match opts.model {
        Model::Full => &[Model::Diag, Model::Sphere],
        Model::Diag => &[Model::Sphere],
        Model::Sphere => &[],
    };
    for model in smaller {
        if let Ok(Ok(f)) = fit_constrained(
            samples,
            &FitOptions {
                model: *model,
                ..*opts
            },
        ) {
            return format!(
                ". The {m} model is determined by these samples (largest standard error {:.1} % \
                 of the field): fit it with --model {m}, or let --model auto choose",
                100.0 * f.relative_std,
                m = model.name()
            );
        }
    }
    String::new()
}

/// [`fit`] without the advice on smaller models, with the known field as a constraint as
/// `opts.field_constraint` says: `Ok(Err(message))` when the standard errors refuse the fit.
fn fit_constrained(
    samples: &[Vec3],
    opts: &FitOptions,
) -> Result<std::result::Result<EllipsoidFit, String>> {
    check_options(opts)?;
    let known = matches!(opts.field, Field::Value(_)) && opts.method == Method::Ml;
    match opts.field_constraint {
        FieldConstraint::Never => fit_one(samples, opts, false),
        FieldConstraint::Always => fit_one(samples, opts, true),
        FieldConstraint::WhenNeeded if !known => fit_one(samples, opts, false),
        FieldConstraint::WhenNeeded => match fit_one(samples, opts, false)? {
            Ok(f) => Ok(Ok(f)),
            Err(alone) => Ok(fit_one(samples, opts, true)?.map_err(|with| {
                format!("{alone}; with the known field as a constraint on the scale: {with}")
            })),
        },
    }
}

/// One fit, constrained by the known field (`constrained`) or not.
fn fit_one(
    samples: &[Vec3],
    opts: &FitOptions,
    constrained: bool,
) -> Result<std::result::Result<EllipsoidFit, String>> {
    // A finite sum means finite samples (NaN and ±inf propagate); only a non-finite sum,
    // which huge finite values can also give, needs the sample-by-sample look.
    let survey = coverage::survey(samples);
    let total = survey.sum;
    if !total.iter().all(|v| v.is_finite()) && samples.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::Input(
            "a sample is NaN or infinite; remove it from the log".into(),
        ));
    }
    let mut kept = vec![true; samples.len()];
    let mut rejected_saturated = 0;
    // The count (and the raw-count test) need their own passes only when some component
    // reaches the limit.
    let reached = |limit: f64| survey.max_abs.iter().any(|m| *m >= limit);
    let limit = match opts.saturation {
        Saturation::Unknown => None,
        Saturation::Limit(l) => Some(l),
        Saturation::Raw16 { scale } => Some(32767.0 * scale.abs())
            .filter(|l| reached(*l) && coverage::raw_16bit_counts(samples, scale)),
    };
    if let Some(limit) = limit.filter(|l| reached(*l)) {
        let (count, per_axis) = coverage::count_saturated(samples, limit);
        if !opts.drop_saturated {
            return Err(coverage::saturated_error(
                count,
                per_axis,
                samples.len(),
                limit,
            ));
        }
        for (k, v) in kept.iter_mut().zip(samples) {
            if v.iter().any(|c| c.abs() >= limit) {
                *k = false;
            }
        }
        rejected_saturated = count;
    }
    let mut rejected_prefilter = 0;
    if let Some(sig) = opts.prefilter_norm_sigma {
        let norms: Vec<f64> = samples.iter().map(|v| mat3::norm(*v)).collect();
        let ms = mean_std(
            norms
                .iter()
                .zip(&kept)
                .filter(|(_, k)| **k)
                .map(|(n, _)| *n),
        );
        for (k, n) in kept.iter_mut().zip(&norms) {
            if *k && (n - ms.mean).abs() > sig * ms.std {
                *k = false;
                rejected_prefilter += 1;
            }
        }
    }
    let (mut used, mut used_survey): (Cow<[Vec3]>, _) = if kept.iter().all(|k| *k) {
        (Cow::Borrowed(samples), survey)
    } else {
        let used = select(samples, &kept);
        let s = coverage::survey(&used);
        (Cow::Owned(used), s)
    };
    let mut solved = solve(&used, opts, &used_survey, constrained)?;
    let mut rejected_residual = 0;
    if let Some(sig) = opts.reject_sigma {
        let unit = solved.unit;
        let res: Vec<f64> = used.iter().map(|x| radial(&unit, *x)).collect();
        let ms = mean_std(res.iter().copied());
        let mut it = res.iter();
        for k in kept.iter_mut().filter(|k| **k) {
            let r = it.next().copied().unwrap_or(0.0);
            if (r - ms.mean).abs() > sig * ms.std {
                *k = false;
                rejected_residual += 1;
            }
        }
        if rejected_residual > 0 {
            used = Cow::Owned(select(samples, &kept));
            used_survey = coverage::survey(&used);
            solved = solve(&used, opts, &used_survey, constrained)?;
        }
    }
    let unit = solved.unit;
    let field = match opts.field {
        Field::Value(f) => f,
        Field::Auto => mat3::det(&unit.a).cbrt().recip(),
    };
    let matrix = unit.a.map(|r| r.map(|v| v * field));
    let frame = solved.frame;
    let (a_u, b_u) = frame.unit_to_u(&unit);
    let theta = model::pack(opts.model, &a_u, b_u);
    let not_converged = || {
        Error::Degenerate(
            "the fit did not converge to an ellipsoid: the samples do not cover enough \
             orientations; record a tumble that turns every axis up and down"
                .into(),
        )
    };
    let loss = solved.loss;
    // The normal equations at the solution come from the same pass over the foot points as
    // the distances, unless the method computed them (ml).
    let ne = solved.orthogonal.take();
    let need = ne.is_none().then_some(loss);
    let mut summary = match solved.summary.take() {
        Some(s) => s,
        None => orthogonal::summary(opts.model, &used, frame.origin, frame.scale, &theta, need)
            .ok_or_else(not_converged)?,
    };
    let normal = match ne.or_else(|| summary.normal.take()) {
        Some(ne) => ne,
        None => orthogonal::normal(opts.model, &used, frame.origin, frame.scale, &theta, loss),
    };
    let n = used.len();
    let volume = solved.volume;
    let free = opts.model.params() - usize::from(volume.is_some());
    let sigma2_u = noise_variance(&summary.d, frame.scale, loss, free);
    let coverage = Coverage::of(summary.occupied);
    // The information's covariance; the sandwich's (see [`sandwich_covariance`]) for a fit
    // from a minimum of its cost (ml) at high noise, where the information understates the
    // errors of least squares, and always with a robust loss, whose IRLS information
    // `σ² (JᵀWJ)⁻¹` is not the M-estimator's covariance.
    let Some(info_cov) = normal
        .jtj
        .clone()
        .cholesky()
        .map(|c| c.inverse() * sigma2_u)
    else {
        return Ok(Err(undetermined(opts, None, &coverage)));
    };
    let g_fit = mat3::det(&model::unpack(opts.model, &theta).0).cbrt();
    let sandwich = match loss {
        Loss::Squares => sigma2_u.sqrt() * g_fit > SANDWICH_NOISE,
        Loss::Huber(_) | Loss::Cauchy(_) => true,
    };
    let cov = match &solved.minimum {
        Some(minimum) if sandwich => sandwich_covariance(
            &used,
            &frame,
            opts.model,
            minimum,
            (loss, volume),
            &info_cov,
        )
        .unwrap_or(info_cov),
        _ => info_cov,
    };
    // By how much the covariance exceeds the information's on average over the parameters
    // (`tr(C·JᵀJ)/(σ²p)`, at least 1): the sphere's judgement below is scaled by it.
    let inflation =
        ((&cov * &normal.jtj).trace() / (sigma2_u * opts.model.params() as f64)).max(1.0);
    let sigma2_se = if inflation.is_finite() {
        sigma2_u * inflation
    } else {
        sigma2_u
    };
    // The constraint target's own uncertainty goes into the reported standard errors, not into
    // the determinacy judgement below (the data's, as without a tolerance). The sensitivity is
    // taken where the normal equations' penalty row was formed (the minimum, before the bias
    // correction's step): with `w²` of 10⁴·N, a gradient `∇c` from another point, however
    // near, leaves a component across the row that `H⁻¹` amplifies.
    let sigma_t = volume.map_or(0.0, |_| opts.target_tolerance.relative());
    let at_minimum = solved.minimum.as_deref().unwrap_or(&theta);
    let reported_cov = match volume {
        Some(v) if sigma_t > 0.0 => match v.target_covariance(&normal.jtj, at_minimum, sigma_t) {
            Some(extra) => Some(&cov + extra),
            None => return Ok(Err(undetermined(opts, None, &coverage))),
        },
        _ => None,
    };
    let Some(unc) = uncertainty(cov, &frame, opts.model, &theta, opts.field) else {
        return Ok(Err(undetermined(opts, None, &coverage)));
    };
    let reported = match reported_cov {
        Some(c) => match uncertainty(c, &frame, opts.model, &theta, opts.field) {
            Some(u) => u,
            None => return Ok(Err(undetermined(opts, None, &coverage))),
        },
        None => unc.clone(),
    };
    // Judged by the model's standard errors at a reference that does not move with the fit's
    // own error: the algebraic sphere fit (its centre and radius), which the data determines
    // far better than the model where the model is weakly determined. The fit's own standard
    // errors vary along its least determined direction (on a cap about z a fit whose centre
    // lands too far from the cap sees less of its ellipsoid covered, and reports larger
    // errors): judged by them, a coverage near the limit refuses the fits that erred one way
    // and keeps the others, whose errors are then smaller than their standard errors (60°
    // cap, 2000 samples, 2 % noise: 21 of 200 refused, reported over actual errors 1.22).
    // A sphere also avoids the shapes the data informs better, which a barely determined
    // matrix bends towards (and its own standard errors would come out too small there).
    // Without a sphere fit, the sphere of the same volume about the fitted centre stands in.
    let theta_iso = match solved.sphere.as_ref() {
        Some(sphere) => {
            let (a_s, b_s) = frame.unit_to_u(sphere);
            model::pack(opts.model, &a_s, b_s)
        }
        None => {
            let (a_fit, b_fit) = model::unpack(opts.model, &theta);
            let g = mat3::det(&a_fit).cbrt();
            model::pack(opts.model, &mat3::IDENTITY.map(|r| r.map(|v| v * g)), b_fit)
        }
    };
    // On many samples, the information of an evenly spaced subset scaled to their number: a
    // judgement, which a fraction of a percent of statistical error in it does not change.
    let iso_subset = subset(&used);
    let iso_samples = iso_subset.as_deref().unwrap_or(&used);
    let mut normal_iso = orthogonal::normal(
        opts.model,
        iso_samples,
        frame.origin,
        frame.scale,
        &theta_iso,
        loss,
    );
    // The subset's information scaled to all N samples, then the constraint's row (its
    // weight is already for N).
    normal_iso.jtj *= used.len() as f64 / iso_samples.len() as f64;
    let normal_iso = match volume {
        Some(v) => v.penalise(normal_iso, &theta_iso),
        None => normal_iso,
    };
    let relative_iso = normal_iso
        .jtj
        .clone()
        .cholesky()
        .and_then(|c| {
            uncertainty(
                c.inverse() * sigma2_se,
                &frame,
                opts.model,
                &theta_iso,
                opts.field,
            )
        })
        .map_or(f64::INFINITY, |u| u.relative);
    // The fit's own standard errors still refuse it beyond twice the limit: there the
    // sphere is no fair reference (a strongly non-spherical ellipsoid seen from one side),
    // or the fit is too far off for its errors to be linear.
    let mut judged = if unc.relative > 2.0 * MAX_RELATIVE_STD {
        unc.relative
    } else {
        relative_iso
    };
    // Where the standard errors are not small, the linearisation they rest on is tested
    // about the likelihood's minimum (ml): 3 standard errors along each of the three least
    // determined directions of the parameters, the cost must rise by at least half the 9σ²
    // the quadratic model predicts; a flatter likelihood means the data does not determine
    // that combination (and the errors would be optimistic).
    if solved.ambiguous {
        judged = f64::INFINITY;
    }
    if let Some(minimum) = solved.minimum.as_ref() {
        if judged > 0.2 * MAX_RELATIVE_STD && judged <= MAX_RELATIVE_STD {
            let rise = likelihood_rise(
                &used,
                &frame,
                opts.model,
                minimum,
                &unc.cov,
                (loss, volume),
                3.0,
            );
            if rise.is_nan() || rise < 0.5 * 9.0 * sigma2_u {
                judged = f64::INFINITY;
            }
        }
    }
    if judged.is_nan() || judged > MAX_RELATIVE_STD {
        let worse = Uncertainty {
            relative: judged,
            ..unc.clone()
        };
        return Ok(Err(undetermined(opts, Some(&worse), &coverage)));
    }
    // |M(x − b)| = F·|a(u − b_u)| = F·(1 + r).
    let norm_after = coverage::shifted_mean_std(
        n,
        field,
        (field * summary.radial.0, field * field * summary.radial.1),
    );
    let sq_residual = field * field * summary.radial.1;
    let distance_rms = (summary.d.iter().map(|d| d * d).sum::<f64>() / n as f64).sqrt();
    // Distances below a billionth of the samples' spread are rounding, not sensor noise (no
    // sensor resolves 30 bits): the noise figures never go below it, so noise-free samples
    // have no "outliers" and no residual "far above the noise".
    let rounding = RESOLUTION_FLOOR * frame.scale;
    let robust_sigma = robust_sigma(&summary.d).max(rounding);
    let outliers = summary
        .d
        .iter()
        .filter(|d| d.abs() > OUTLIER_SIGMAS * robust_sigma)
        .count();
    Ok(Ok(EllipsoidFit {
        model: opts.model,
        method: opts.method,
        matrix,
        offset: unit.b,
        field,
        samples: n,
        rejected: rejected_saturated + rejected_prefilter + rejected_residual,
        rejected_saturated,
        rejected_prefilter,
        rejected_residual,
        kept,
        residual_rms: (sq_residual / n as f64).sqrt(),
        norm_before: used_survey.norm,
        norm_after,
        offset_std: reported.offset_std,
        matrix_std: reported.matrix_std,
        field_std: reported.field_std,
        relative_std: judged,
        fit_relative_std: reported.relative,
        distance_rms,
        local_noise: coverage::local_noise(&used).map(|n| n.max(rounding)),
        typical_noise: robust_sigma,
        outliers,
        coverage,
        iterations: solved.iterations,
        field_constrained: volume.is_some(),
        target_tolerance: sigma_t,
    }))
}

/// The least rise of the cost `Σ 2ρ(d)` from `θ` to `θ ± k·√λ·v`, over the three largest
/// eigenpairs `(λ, v)` of the covariance `cov` (the least determined directions; a quadratic
/// likelihood rises by `k²σ²` along each). With the known field's constraint, each point is
/// first scaled onto it.
fn likelihood_rise(
    samples: &[Vec3],
    frame: &Frame,
    model: Model,
    theta: &[f64],
    cov: &nalgebra::DMatrix<f64>,
    (loss, volume): (Loss, Option<Volume>),
    k: f64,
) -> f64 {
    let eig = cov.clone().symmetric_eigen();
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|a, b| eig.eigenvalues[*b].total_cmp(&eig.eigenvalues[*a]));
    let base = orthogonal::normal(model, samples, frame.origin, frame.scale, theta, loss).cost;
    let mut least = f64::INFINITY;
    for &i in order.iter().take(3) {
        let l = eig.eigenvalues[i].max(0.0).sqrt();
        let v = eig.eigenvectors.column(i);
        for sign in [1.0, -1.0] {
            let t: Vec<f64> = theta
                .iter()
                .zip(v.iter())
                .map(|(t, v)| t + sign * k * l * v)
                .collect();
            let t = volume.map_or(t.clone(), |v| v.project(&t));
            let c = orthogonal::normal(model, samples, frame.origin, frame.scale, &t, loss).cost;
            least = least.min(c - base);
        }
    }
    least
}

/// Noise (per axis, over the radius) above which the standard errors of a least-squares fit
/// come from the sandwich covariance ([`sandwich_covariance`]). Below it the information describes the fit (its
/// standard errors are within a few % of the Monte Carlo errors from a full sphere down to a
/// hemisphere), and the sandwich would add only its own sampling noise.
const SANDWICH_NOISE: f64 = 0.04;

/// Samples (an evenly spaced subset) the sandwich covariance is estimated on.
const SANDWICH_SAMPLES: usize = 2000;

/// The step (frame units, where the parameters are of order one) of the central differences
/// that give the Hessian in [`sandwich_covariance`].
const HESSIAN_STEP: f64 = 1e-4;

/// The covariance of the fit whose minimum of `Σ ρ(dᵢ)` is `θ` (frame units; `ρ` the loss,
/// `d²/2` for least squares) by the sandwich (Huber–White) estimator of an M-estimator:
/// `H⁻¹ (Σ ψᵢ² gᵢgᵢᵀ) H⁻¹ · n/(n − p)`, with `gᵢ = ∂dᵢ/∂θ` the rows of the normal equations,
/// `ψᵢ = ρ'(dᵢ) = wᵢdᵢ` the score (`wᵢ` the IRLS weight: `dᵢ` itself for least squares,
/// bounded for Huber's loss, falling to zero for Cauchy's) and `H` the Hessian of `Σ ρ(dᵢ)`
/// (the central differences of its exact gradient `Σ ψᵢgᵢ`, which carry the IRLS Hessian
/// `Σ ρ''(dᵢ) gᵢgᵢᵀ` and the curvature term `Σ ψᵢ ∇²dᵢ`; with the known field's constraint,
/// plus the penalty's rows). It is estimated on an evenly spaced subset of
/// [`SANDWICH_SAMPLES`], scaled to all `N` samples, and returned as the information's
/// covariance `info` (all samples, `σ² (JᵀWJ)⁻¹`) plus the sandwich's excess over the
/// subset's own `σ² (Σ wᵢgᵢgᵢᵀ)⁻¹`, `σ² = Σ wᵢdᵢ²/(Σ wᵢ − p)` as [`noise_variance`]; `None`
/// where the Hessian is not positive definite or the sum is not a covariance (then `info`
/// stands).
///
/// Why: the information `Σ gᵢgᵢᵀ/σ²` (the Gauss–Newton part of `H`) describes the fit only
/// while the noise is small. Each foot point moves with its sample's tangential noise, so the
/// rows at the fitted foot points spread wider than at the true directions and overstate the
/// information; `H` carries the correction (`Σ dᵢ ∇²dᵢ`, which correlates with that spread),
/// and `Σ dᵢ² gᵢgᵢᵀ` the scores' true variance, σ⁴ terms and heavier tails included. On a
/// hemisphere at 10 % noise the information gives 0.72 of the actual errors, the sandwich
/// 0.92; at low noise the two agree within the sandwich's own sampling noise (a few %). With a
/// robust loss the IRLS information is not a covariance of the estimate at any noise: it
/// counts a down-weighted sample as a fraction of one and leaves out how the weights bend
/// the cost; the sandwich is the M-estimator's asymptotic covariance (Huber 1967).
fn sandwich_covariance(
    samples: &[Vec3],
    frame: &Frame,
    model: Model,
    theta: &[f64],
    (loss, volume): (Loss, Option<Volume>),
    info: &nalgebra::DMatrix<f64>,
) -> Option<nalgebra::DMatrix<f64>> {
    let step = (samples.len() / SANDWICH_SAMPLES).max(1);
    let xs: Vec<Vec3> = samples
        .iter()
        .step_by(step)
        .map(|x| frame.normalise(*x))
        .collect();
    let (n, p) = (xs.len(), model.params());
    if n <= 2 * p {
        return None;
    }
    let at = scores(model, &xs, theta, loss)?;
    let mut hess = nalgebra::DMatrix::<f64>::zeros(p, p);
    for k in 0..p {
        let gradient = |sign: f64| {
            let mut t = theta.to_vec();
            t[k] += sign * HESSIAN_STEP;
            scores(model, &xs, &t, loss).map(|s| s.gradient)
        };
        let column = (gradient(1.0)? - gradient(-1.0)?) / (2.0 * HESSIAN_STEP);
        hess.set_column(k, &column);
    }
    // The subset's sums scaled to all samples, with the constraint's rows.
    let to_all = samples.len() as f64 / n as f64;
    let with_constraint = |m: nalgebra::DMatrix<f64>| {
        let ne = Normal {
            jtj: m * to_all,
            jtr: nalgebra::DVector::zeros(p),
            cost: 0.0,
            sum: 0.0,
        };
        match volume {
            Some(v) => v.penalise(ne, theta).jtj,
            None => ne.jtj,
        }
    };
    let hess = with_constraint((&hess + hess.transpose()) * 0.5);
    let jtj = with_constraint(at.jtj);
    let meat = at.meat * (to_all * n as f64 / (n - p) as f64);
    let sigma2 = at.cost / (at.weights - p as f64).max(1.0);
    let h_inv = hess.cholesky()?.inverse();
    let sandwich = &h_inv * meat * &h_inv;
    let cov = info + sandwich - jtj.cholesky()?.inverse() * sigma2;
    let eig = cov.clone().symmetric_eigen().eigenvalues;
    let largest = eig.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    (eig.iter().all(|v| v.is_finite() && *v >= -1e-9 * largest) && largest > 0.0).then_some(cov)
}

/// The sums [`sandwich_covariance`] takes over samples (frame units), with the IRLS weights
/// `wᵢ` of the loss (1 for least squares) and the scores `ψᵢ = wᵢdᵢ`.
struct Scores {
    /// `Σ wᵢgᵢgᵢᵀ`.
    jtj: nalgebra::DMatrix<f64>,
    /// `Σ ψᵢ² gᵢgᵢᵀ`.
    meat: nalgebra::DMatrix<f64>,
    /// `Σ ψᵢgᵢ`, the gradient of `Σ ρ(dᵢ)`.
    gradient: nalgebra::DVector<f64>,
    /// `Σ wᵢdᵢ²`.
    cost: f64,
    /// `Σ wᵢ`.
    weights: f64,
}

/// The [`Scores`] of the normalised samples `xs` at `θ` under `loss` (the foot points by
/// [`orthogonal::foot`], the rows by [`orthogonal::gradient`]); `None` unless the matrix is
/// positive definite.
fn scores(model: Model, xs: &[Vec3], theta: &[f64], loss: Loss) -> Option<Scores> {
    fn sums<const P: usize>(shape: &orthogonal::Shape, xs: &[Vec3], loss: Loss) -> Scores {
        let mut s = Scores {
            jtj: nalgebra::DMatrix::zeros(P, P),
            meat: nalgebra::DMatrix::zeros(P, P),
            gradient: nalgebra::DVector::zeros(P),
            cost: 0.0,
            weights: 0.0,
        };
        for x in xs {
            let f = orthogonal::foot(shape, *x);
            let g = orthogonal::gradient::<P>(f.u, f.q, f.n, f.m);
            let w = loss.weight(f.d);
            let psi = w * f.d;
            s.cost += w * f.d * f.d;
            s.weights += w;
            for i in 0..P {
                s.gradient[i] += psi * g[i];
                for j in 0..P {
                    let gg = g[i] * g[j];
                    s.jtj[(i, j)] += w * gg;
                    s.meat[(i, j)] += psi * psi * gg;
                }
            }
        }
        s
    }
    let (a, b) = model::unpack(model, theta);
    let shape = orthogonal::Shape::new(&a, b)?;
    Some(match model {
        Model::Sphere => sums::<4>(&shape, xs, loss),
        Model::Diag => sums::<6>(&shape, xs, loss),
        Model::Full => sums::<9>(&shape, xs, loss),
    })
}

/// `1.4826 ×` the median of `|d|`: the noise standard deviation, robust to outliers.
fn robust_sigma(d: &[f64]) -> f64 {
    if d.is_empty() {
        return 0.0;
    }
    1.4826 * coverage::median_by(d.len(), |i| d[i].abs())
}

/// The noise variance per axis in frame units from the distances `d` (input units):
/// `Σ d²/(N − p)` for least squares; `Σ wd²/(Σ w − p)` with the IRLS weights of a robust loss.
fn noise_variance(d: &[f64], scale: f64, loss: Loss, p: usize) -> f64 {
    let (mut swd, mut sw) = (0.0, 0.0);
    for v in d {
        let du = v / scale;
        let w = loss.weight(du);
        swd += w * du * du;
        sw += w;
    }
    swd / (sw - p as f64).max(1.0)
}

/// Standard errors of a fit, from the Fisher information with the directions eliminated.
#[derive(Clone)]
struct Uncertainty {
    /// `σ² (JᵀJ)⁻¹`, frame units.
    cov: nalgebra::DMatrix<f64>,
    offset_std: Vec3,
    matrix_std: Mat3,
    field_std: f64,
    /// The largest relative standard error ([`EllipsoidFit::relative_std`]).
    relative: f64,
    /// The direction (sensor axes) along which the offset is least determined.
    worst: Vec3,
}

/// The standard errors of `b` (input units), `M` and `F` of `model` at `θ` (frame units) from
/// the covariance `σ² (JᵀJ)⁻¹` of the orthogonal normal equations `ne`; `None` when `JᵀJ` is
/// singular (a parameter not determined at all).
///
/// `M = F·a` with `a = a_u/s`: for a given `F`, `∂M/∂θ = (F/s)·∂a_u/∂θ`; for `--field auto`,
/// `M = a_u·det(a_u)^(−1/3)` and `F = s·det(a_u)^(−1/3)`, whose derivatives carry
/// `∂ ln det(a_u)/∂θ = tr(a_u⁻¹ ∂a_u/∂θ)`.
fn uncertainty(
    cov: nalgebra::DMatrix<f64>,
    frame: &Frame,
    model: Model,
    theta: &[f64],
    field: Field,
) -> Option<Uncertainty> {
    let p = model.params();
    if !cov.iter().all(|v| v.is_finite()) {
        return None;
    }
    let (a, _) = model::unpack(model, theta);
    let det = mat3::det(&a);
    let ainv = mat3::inverse(&a)?;
    let dcube = det.cbrt().recip();
    let s = frame.scale;
    // Patterns ∂a_u/∂θ_k and tr(a_u⁻¹ ∂a_u/∂θ_k).
    let pattern = |k: usize| {
        let mut e = vec![0.0; p];
        e[k] = 1.0;
        model::unpack(model, &e).0
    };
    let trace = |e: &Mat3| {
        (0..3)
            .map(|i| (0..3).map(|j| ainv[i][j] * e[j][i]).sum::<f64>())
            .sum::<f64>()
    };
    let var = |g: &[f64]| {
        let mut v = 0.0;
        for i in 0..p {
            for j in 0..p {
                v += g[i] * cov[(i, j)] * g[j];
            }
        }
        v.max(0.0)
    };
    let patterns: Vec<(Mat3, f64)> = (0..p - 3)
        .map(|k| {
            let e = pattern(k);
            let t = trace(&e);
            (e, t)
        })
        .collect();
    let (f_scale, matrix_scale) = match field {
        Field::Value(f) => (f / s, f / s * dcube),
        Field::Auto => (dcube, 1.0),
    };
    let mut matrix_std = [[0.0; 3]; 3];
    let mut relative: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let mut g = vec![0.0; p];
            for (k, (e, t)) in patterns.iter().enumerate() {
                g[k] = match field {
                    Field::Value(_) => f_scale * e[i][j],
                    Field::Auto => dcube * (e[i][j] - a[i][j] * t / 3.0),
                };
            }
            matrix_std[i][j] = var(&g).sqrt();
            relative = relative.max(matrix_std[i][j] / matrix_scale);
        }
    }
    let field_std = match field {
        Field::Value(_) => 0.0,
        Field::Auto => {
            let mut g = vec![0.0; p];
            for (k, (_, t)) in patterns.iter().enumerate() {
                g[k] = -s * dcube * t / 3.0;
            }
            var(&g).sqrt()
        }
    };
    let radius = dcube;
    let mut offset_std = [0.0; 3];
    for k in 0..3 {
        let sd = cov[(p - 3 + k, p - 3 + k)].max(0.0).sqrt();
        offset_std[k] = sd * s;
        relative = relative.max(sd / radius);
    }
    let block = Matrix3::from_fn(|i, j| cov[(p - 3 + i, p - 3 + j)]);
    let eig = SymmetricEigen::new(block);
    let (k, _) = (0..3)
        .map(|k| (k, eig.eigenvalues[k]))
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap_or((0, 0.0));
    let w = eig.eigenvectors.column(k);
    Some(Uncertainty {
        cov,
        offset_std,
        matrix_std,
        field_std,
        relative,
        worst: [w[0], w[1], w[2]],
    })
}

/// The refusal of a fit whose data leaves a parameter undetermined: how badly, along which
/// direction, which rotation would determine it, and which smaller model the data does
/// determine.
fn undetermined(opts: &FitOptions, unc: Option<&Uncertainty>, cov: &Coverage) -> String {
    let mut msg = match unc {
        Some(u) if u.relative.is_finite() => format!(
            "the samples do not determine the {} model: a parameter's standard error is {:.1} % \
             of the field (the limit is {:.0} %; the offset is least determined along the \
             sensor's {})",
            opts.model.name(),
            100.0 * u.relative,
            100.0 * MAX_RELATIVE_STD,
            coverage::direction_words(u.worst).trim_start_matches(['+', '-'])
        ),
        Some(u) => format!(
            "the samples do not determine the {} model: the likelihood is too flat for its \
             standard errors to hold (or has two minima the data cannot tell apart); the \
             offset is least determined along the sensor's {}",
            opts.model.name(),
            coverage::direction_words(u.worst).trim_start_matches(['+', '-'])
        ),
        None => format!(
            "the samples do not determine the {} model (its parameters are not independent \
             for this data)",
            opts.model.name()
        ),
    };
    msg += &format!(
        "; {} of {} equal-area regions of the sphere have no sample",
        cov.empty, cov.regions
    );
    match (cov.missing_towards, unc) {
        (Some(v), _) => {
            msg += &format!(
                "; no sample had the field along the sensor's {}: {} until that side has faced \
                 the field, and record again",
                coverage::direction_words(v),
                coverage::rotation_words(v)
            );
        }
        (None, Some(u)) => {
            msg += &format!(
                "; {} so that the sensor's {} points along and against the field, and record \
                 again",
                coverage::rotation_words(u.worst),
                coverage::direction_words(u.worst).trim_start_matches(['+', '-'])
            );
        }
        (None, None) => {
            msg += "; record a tumble that turns every axis up and down";
        }
    }
    msg
}

/// The Cramér–Rao bound of an ellipsoid fit: the smallest standard errors any unbiased
/// estimator can have.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// Of each offset component, input units.
    pub offset_std: Vec3,
    /// Of each matrix entry, output per input unit (0 for entries the model fixes).
    pub matrix_std: Mat3,
    /// `√(Σ var bₖ)`: the RMS length of the offset error, input units.
    pub offset_rms: f64,
    /// `√(Σᵢⱼ var Mᵢⱼ)`: the RMS Frobenius norm of the matrix error.
    pub matrix_rms: f64,
}

/// The Cramér–Rao bound for `model` with the true matrix `matrix` (`M`, symmetric), field
/// `field` (known), the true calibrated directions `directions` of the samples (any length;
/// the field's direction in sensor axes at each sample) and isotropic Gaussian noise `sigma`
/// per axis on the raw vector (input units).
///
/// **Derivation.** Sample `i` is `xᵢ = b + a⁻¹uᵢ + eᵢ` with `a = M/F`, the direction `uᵢ` (two
/// angles) unknown. The log-likelihood is `−Σ|xᵢ − b − a⁻¹uᵢ|²/(2σ²)`; its Fisher information
/// over `(θ, u₁ … u_N)` is `JᵀJ/σ²`, block-arrow shaped: the block of `uᵢ` is
/// `TᵢᵀTᵢ` (`Tᵢ = ∂pᵢ/∂uᵢ`, spanning the tangent plane at the foot point `pᵢ`) and couples only
/// to `θ`. Eliminating the directions (the Schur complement, which is the information about
/// `θ` when the directions are unknown) leaves `Σ Jᵢᵀ(I − Pᵢ)Jᵢ/σ²`, `Pᵢ` the projection on
/// the tangent plane, i.e. `Σ gᵢgᵢᵀ/σ²` with `gᵢ = n̂ᵢᵀJᵢ` the normal component of the foot
/// point's derivative: exactly the rows of the orthogonal fit's normal equations (the
/// orthogonal model of `fit/orthogonal.rs`), taken at the true parameters and directions. The
/// bound is its inverse; the matrix's follows by `M = F·a`. `None` when the information is singular (the
/// directions do not determine the model).
// The matrix's entries are computed by (row, column), which reads clearest as index loops.
#[allow(clippy::needless_range_loop)]
pub fn crlb(
    model: Model,
    matrix: &Mat3,
    field: f64,
    directions: &[Vec3],
    sigma: f64,
) -> Option<Bound> {
    let a = matrix.map(|r| r.map(|v| v / field));
    let info = orthogonal::information(model, &a, directions)?;
    let p = model.params();
    let cov = info.cholesky()?.inverse() * (sigma * sigma);
    let sd = |k: usize| cov[(k, k)].max(0.0).sqrt();
    let offset_std = [sd(p - 3), sd(p - 2), sd(p - 1)];
    let mut matrix_std = [[0.0; 3]; 3];
    let mut matrix_var = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let mut g = vec![0.0; p];
            for (k, gk) in g.iter_mut().enumerate().take(p - 3) {
                let mut e = vec![0.0; p];
                e[k] = 1.0;
                *gk = field * model::unpack(model, &e).0[i][j];
            }
            let mut v = 0.0;
            for x in 0..p {
                for y in 0..p {
                    v += g[x] * cov[(x, y)] * g[y];
                }
            }
            matrix_std[i][j] = v.max(0.0).sqrt();
            matrix_var += v.max(0.0);
        }
    }
    Some(Bound {
        offset_std,
        matrix_std,
        offset_rms: offset_std.iter().map(|v| v * v).sum::<f64>().sqrt(),
        matrix_rms: matrix_var.sqrt(),
    })
}

fn check_options(opts: &FitOptions) -> Result<()> {
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(Error::Input(format!(
                "{name} {v} must be a positive number"
            )))
        }
    };
    if let Field::Value(f) = opts.field {
        positive("--field", f)?;
    }
    if opts.field_constraint == FieldConstraint::Always {
        if opts.field == Field::Auto {
            return Err(Error::Input(
                "the known field's constraint needs a known field (--field F, not auto)".into(),
            ));
        }
        if opts.method != Method::Ml {
            return Err(Error::Input(
                "the known field's constraint applies to --method ml only".into(),
            ));
        }
    }
    let tol = opts.target_tolerance;
    for (name, v) in [("gain", tol.gain), ("field", tol.field)] {
        if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
            return Err(Error::Input(format!(
                "the {name} tolerance {v} must be a fraction from 0 to 1 (0.01 is 1 %)"
            )));
        }
    }
    if let Some(s) = opts.reject_sigma {
        positive("--reject", s)?;
    }
    if let Some(s) = opts.prefilter_norm_sigma {
        positive("--prefilter-norm", s)?;
    }
    match opts.saturation {
        Saturation::Unknown => {}
        Saturation::Limit(s) => positive("the saturation limit", s)?,
        Saturation::Raw16 { scale } => positive("the input scale", scale.abs())?,
    }
    if opts.method == Method::Course(0) {
        return Err(Error::Input("--iterations must be at least 1".into()));
    }
    if let Method::Course(k) = opts.method {
        if k > MAX_COURSE_ITERATIONS {
            return Err(Error::Input(format!(
                "--iterations {k} is more than {MAX_COURSE_ITERATIONS}: the course method \
                 converges in a few hundred iterations and stops there by itself"
            )));
        }
    }
    Ok(())
}

fn select(samples: &[Vec3], kept: &[bool]) -> Vec<Vec3> {
    samples
        .iter()
        .zip(kept)
        .filter(|(_, k)| **k)
        .map(|(v, _)| *v)
        .collect()
}

fn radial(unit: &Unit, x: Vec3) -> f64 {
    mat3::norm(mat3::mul_vec(&unit.a, mat3::sub(x, unit.b))) - 1.0
}

/// A unit-sphere solution with what produced it.
struct Solved {
    unit: Unit,
    /// Course: iterations run; radial, ml: Levenberg–Marquardt iterations; linear: 0.
    iterations: usize,
    /// The frame the solution was computed in.
    frame: Frame,
    /// The orthogonal normal equations at the solution, when the method computed them (ml).
    orthogonal: Option<Normal>,
    /// The loss the orthogonal normal equations carry.
    loss: Loss,
    /// The minimum of the orthogonal cost before the bias correction's step, frame
    /// parameters (ml).
    minimum: Option<Vec<f64>>,
    /// Two minima far apart that the data cannot tell apart (ml).
    ambiguous: bool,
    /// The known field's constraint the solution satisfies (ml).
    volume: Option<Volume>,
    /// The summary at the solution, when the method's last pass gave it (ml).
    summary: Option<orthogonal::Summary>,
    /// The algebraic sphere fit, the reference the fit's determinacy is judged at.
    sphere: Option<Unit>,
}

/// Coverage checks, then the method's unit-sphere solution.
///
/// The mean comes from the samples' survey; one pass gives the quadric scatter (on every
/// core); the spread check, the frame and the algebraic fits (the sphere for the hemisphere
/// check, the model's shape for `linear` and as the start of `radial` and `ml`) all come from
/// that scatter. The hemisphere check applies to the methods that are not the likelihood's
/// (`linear`, `course`, `radial`: they are biased on one hemisphere); `ml` is judged by its
/// standard errors instead.
fn solve(
    samples: &[Vec3],
    opts: &FitOptions,
    survey: &Survey,
    constrained: bool,
) -> Result<Solved> {
    coverage::check_count(samples.len(), opts.model.params(), opts.model.name())?;
    let mean = mat3::scale(survey.sum, 1.0 / samples.len() as f64);
    let scatter = par_sum(
        samples,
        |c| {
            let mut sc = Scatter::new(mean);
            sc.extend(c);
            sc
        },
        |mut a, b| {
            a.merge(&b);
            a
        },
    );
    let (_, cov) = scatter.moments();
    coverage::check_spread(mean, &cov)?;
    let frame = Frame::of_moments(mean, &cov);
    let volume = match opts.field {
        Field::Value(f) if constrained && opts.method == Method::Ml => {
            Some(Volume::new(opts.model, f, frame.scale, samples.len()))
        }
        _ => None,
    };
    if opts.model != Model::Sphere && opts.method != Method::Ml {
        let sphere = linear(&scatter, QuadricShape::Sphere)?;
        coverage::check_hemispheres(samples, mean, sphere.b)?;
    }
    let start =
        || linear(&scatter, opts.model.shape()).or_else(|_| linear(&scatter, QuadricShape::Sphere));
    let mut orthogonal = None;
    let mut summary = None;
    let mut minimum = None;
    let mut ambiguous = false;
    let mut loss = Loss::Squares;
    let (unit, iterations) = match opts.method {
        Method::Linear => (linear(&scatter, opts.model.shape())?, 0),
        Method::Course(k) => course(samples, &frame, opts.model, k)?,
        Method::Radial => {
            let (unit, iterations) = radial_lm(samples, &frame, &start()?, opts.model);
            (unit, iterations)
        }
        Method::Ml => {
            let first = start()?;
            let other = if opts.model == Model::Sphere {
                None
            } else {
                let sphere = linear(&scatter, QuadricShape::Sphere).ok();
                if sphere.is_some_and(|s| s.a == first.a && s.b == first.b) {
                    linear(&scatter, opts.model.shape()).ok()
                } else {
                    sphere
                }
            };
            let sol = ml(samples, &frame, &first, other, opts, volume)?;
            ambiguous = sol.ambiguous;
            orthogonal = Some(sol.normal);
            summary = sol.summary;
            minimum = Some(sol.minimum);
            loss = sol.loss;
            (sol.unit, sol.iterations)
        }
    };
    let finite = unit
        .a
        .iter()
        .flatten()
        .chain(unit.b.iter())
        .all(|v| v.is_finite());
    if !finite || mat3::det(&unit.a) <= 0.0 {
        return Err(Error::Degenerate(
            "the fit did not converge to an ellipsoid: the samples do not cover enough \
             orientations; record a tumble that turns every axis up and down"
                .into(),
        ));
    }
    Ok(Solved {
        unit,
        iterations,
        frame,
        orthogonal,
        loss,
        minimum,
        ambiguous,
        volume,
        summary,
        sphere: linear(&scatter, QuadricShape::Sphere).ok(),
    })
}

fn linear(scatter: &Scatter, shape: QuadricShape) -> Result<Unit> {
    let e = quadric::fit(scatter, shape)?;
    Ok(Unit {
        a: e.matrix,
        b: e.centre,
    })
}

/// The course's iterative method in frame coordinates (it is affine-equivariant, and the
/// frame's origin is the data mean, which is also the course's starting centre).
fn course(
    samples: &[Vec3],
    frame: &Frame,
    model: Model,
    iterations: usize,
) -> Result<(Unit, usize)> {
    let u: Vec<Vec3> = samples.iter().map(|x| frame.normalise(*x)).collect();
    let mut a = mat3::IDENTITY;
    let mut c = [0.0; 3];
    // Normal matrix of the regressors [u, 1], constant over the iterations.
    let mut g = Matrix4::<f64>::zeros();
    for v in &u {
        let r = [v[0], v[1], v[2], 1.0];
        for i in 0..4 {
            for j in 0..4 {
                g[(i, j)] += r[i] * r[j];
            }
        }
    }
    let g_chol = g.cholesky().ok_or_else(|| {
        Error::Degenerate("the samples do not span three dimensions; record a full tumble".into())
    })?;
    let n = u.len() as f64;
    let mean_u = u.iter().fold([0.0; 3], |s, v| mat3::add(s, *v));
    let mean_u = mat3::scale(mean_u, 1.0 / n);
    let var_axis: Vec3 = (0..3)
        .map(|k| u.iter().map(|v| (v[k] - mean_u[k]).powi(2)).sum::<f64>())
        .collect::<Vec<_>>()
        .try_into()
        .unwrap_or([1.0; 3]);
    let mut done = 0;
    while done < iterations {
        done += 1;
        let (a_prev, c_prev) = (a, c);
        let targets: Vec<Vec3> = u
            .iter()
            .map(|v| {
                let y = mat3::add(mat3::mul_vec(&a, *v), c);
                let ny = mat3::norm(y);
                if ny > 0.0 {
                    mat3::scale(y, 1.0 / ny)
                } else {
                    y
                }
            })
            .collect();
        match model {
            Model::Full => {
                let mut r = nalgebra::Matrix4x3::<f64>::zeros();
                for (v, t) in u.iter().zip(&targets) {
                    let reg = [v[0], v[1], v[2], 1.0];
                    for i in 0..4 {
                        for j in 0..3 {
                            r[(i, j)] += reg[i] * t[j];
                        }
                    }
                }
                let sol = g_chol.solve(&r);
                for i in 0..3 {
                    for j in 0..3 {
                        a[i][j] = sol[(j, i)];
                    }
                    c[i] = sol[(3, i)];
                }
            }
            Model::Diag | Model::Sphere => {
                let mean_t = targets.iter().fold([0.0; 3], |s, v| mat3::add(s, *v));
                let mean_t = mat3::scale(mean_t, 1.0 / n);
                let cov: Vec3 = (0..3)
                    .map(|k| {
                        u.iter()
                            .zip(&targets)
                            .map(|(v, t)| (v[k] - mean_u[k]) * (t[k] - mean_t[k]))
                            .sum::<f64>()
                    })
                    .collect::<Vec<_>>()
                    .try_into()
                    .unwrap_or([0.0; 3]);
                let gains: Vec3 = if model == Model::Sphere {
                    let g = cov.iter().sum::<f64>() / var_axis.iter().sum::<f64>();
                    [g; 3]
                } else {
                    [0, 1, 2].map(|k| cov[k] / var_axis[k])
                };
                a = [
                    [gains[0], 0.0, 0.0],
                    [0.0, gains[1], 0.0],
                    [0.0, 0.0, gains[2]],
                ];
                c = [0, 1, 2].map(|k| mean_t[k] - gains[k] * mean_u[k]);
            }
        }
        // Converged: an iteration that moves no coefficient by more than the rounding of
        // the sums (the map is then at its fixed point; more iterations change nothing).
        let moved = a
            .iter()
            .flatten()
            .zip(a_prev.iter().flatten())
            .chain(c.iter().zip(&c_prev))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        if moved <= 1e-13 {
            break;
        }
    }
    let inv = mat3::inverse(&a).ok_or_else(|| {
        Error::Degenerate("the course iteration collapsed; record a full tumble".into())
    })?;
    let centre = mat3::scale(mat3::mul_vec(&inv, c), -1.0);
    Ok((frame.unit_to_x(&symmetric_part_of(&a), centre), done))
}

/// The symmetric positive-definite square root of `aᵀa` (same `|a v|` for every `v`).
fn symmetric_part_of(a: &Mat3) -> Mat3 {
    let m = Matrix3::from_fn(|i, j| a[i][j]);
    let ata = m.transpose() * m;
    let eig = SymmetricEigen::new(ata);
    let s = eig.eigenvectors
        * Matrix3::from_diagonal(&eig.eigenvalues.map(|l| l.max(0.0).sqrt()))
        * eig.eigenvectors.transpose();
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| 0.5 * (s[(i, j)] + s[(j, i)])))
}

/// Levenberg–Marquardt's last step is below this many standard errors of every parameter.
const LAST_STEP_STANDARD_ERRORS: f64 = 1e-3;

/// Levenberg–Marquardt on the radial residual from `start`, in frame coordinates; returns
/// the solution and the iterations.
fn radial_lm(samples: &[Vec3], frame: &Frame, start: &Unit, model: Model) -> (Unit, usize) {
    let (a0, b0) = frame.unit_to_u(start);
    let p = model.params();
    let minimise = |xs: &[Vec3], theta: Vec<f64>| {
        lm::minimise(
            theta,
            |t| radial::normal(model, xs, frame.origin, frame.scale, t),
            200,
            lm::tolerance_for(LAST_STEP_STANDARD_ERRORS, xs.len().saturating_sub(p)),
        )
    };
    // As `ml` does: the iterations far from the minimum on an evenly spaced subset.
    let (theta, before) = match subset(samples) {
        Some(s) => {
            let pre = minimise(&s, model::pack(model, &a0, b0));
            (pre.theta, pre.iterations)
        }
        None => (model::pack(model, &a0, b0), 0),
    };
    let sol = minimise(samples, theta);
    let (a, b) = model::unpack(model, &sol.theta);
    (frame.unit_to_x(&a, b), before + sol.iterations)
}

/// Samples above which the Levenberg–Marquardt iterations far from the minimum run on an evenly
/// spaced subset of about this many (every k-th sample), and only the last ones on all.
const SUBSET: usize = 1 << 16;

/// Every k-th sample, about [`SUBSET`] of them; `None` when there are fewer than four times
/// that (the subset would save little).
fn subset(samples: &[Vec3]) -> Option<Vec<Vec3>> {
    (samples.len() >= 4 * SUBSET).then(|| {
        let k = samples.len() / SUBSET;
        samples.iter().step_by(k).copied().collect()
    })
}

/// The maximum-likelihood solution.
struct MlSolution {
    unit: Unit,
    iterations: usize,
    /// The orthogonal normal equations at the solution (before the bias correction's step).
    normal: Normal,
    loss: Loss,
    /// The minimum (before the bias correction's step), frame parameters.
    minimum: Vec<f64>,
    /// Two minima far apart that the data cannot tell apart.
    ambiguous: bool,
    /// The summary at the solution, when the last evaluation gave it
    /// ([`orthogonal::evaluate_and_summarise`]).
    summary: Option<orthogonal::Summary>,
}

/// Whether the offset's standard error from the normal equations `ne` (noise `σ²`, frame
/// units, where the radius is about 1) exceeds a fifth of [`MAX_RELATIVE_STD`].
fn loosely_determined(ne: &Normal, sigma2: f64, p: usize) -> bool {
    let Some(chol) = ne.jtj.clone().cholesky() else {
        return true;
    };
    let inv = chol.inverse();
    (p - 3..p).any(|k| (sigma2 * inv[(k, k)]).sqrt() > 0.2 * MAX_RELATIVE_STD)
}

/// The orthogonal-distance fit from `start` ([`orthogonal`]): least squares by
/// Levenberg–Marquardt; then, with a robust loss, again from there with the loss's threshold
/// set by the least-squares distances' robust scale; then the bias correction's step. With
/// the known field's constraint (`volume`), every start is scaled onto it and every cost
/// carries its penalty.
fn ml(
    samples: &[Vec3],
    frame: &Frame,
    start: &Unit,
    alternative: Option<Unit>,
    opts: &FitOptions,
    volume: Option<Volume>,
) -> Result<MlSolution> {
    let model = opts.model;
    let (a0, b0) = frame.unit_to_u(start);
    let p = model.params();
    let dof = samples.len().saturating_sub(p);
    let tol = lm::tolerance_for(LAST_STEP_STANDARD_ERRORS, dof);
    let sub = subset(samples);
    let penalise = |ne: Normal, t: &[f64]| match volume {
        Some(v) => v.penalise(ne, t),
        None => ne,
    };
    // Levenberg–Marquardt from `theta`: first on the subset while there is one (its minimum is
    // within a few of the full data's standard errors of the full minimum), then on every
    // sample, the curvature gradient of every evaluation kept for the bias correction (the
    // minimisation returns the point of its last accepted evaluation).
    let presolve = |theta: Vec<f64>, loss: Loss| {
        let theta = volume.map_or(theta.clone(), |v| v.project(&theta));
        match &sub {
            Some(s) => {
                let d = s.len().saturating_sub(p);
                let pre = lm::minimise(
                    theta,
                    |t| {
                        penalise(
                            orthogonal::normal(model, s, frame.origin, frame.scale, t, loss),
                            t,
                        )
                    },
                    200,
                    lm::tolerance_for(LAST_STEP_STANDARD_ERRORS, d),
                );
                (pre.theta, pre.iterations)
            }
            None => (theta, 0),
        }
    };
    let full = |(theta, before): (Vec<f64>, usize), loss: Loss| {
        let seen = std::cell::RefCell::new(Vec::new());
        let mut sol = lm::minimise(
            theta,
            |t| {
                let e = orthogonal::evaluate(model, samples, frame.origin, frame.scale, t, loss);
                seen.borrow_mut().push((t.to_vec(), e.curvature));
                penalise(e.normal, t)
            },
            200,
            tol,
        );
        sol.iterations += before;
        let curvature = seen
            .into_inner()
            .into_iter()
            .rev()
            .find(|(t, _)| *t == sol.theta)
            .map(|(_, c)| c);
        (sol, curvature)
    };
    let run = |theta: Vec<f64>, loss: Loss| full(presolve(theta, loss), loss);
    let first = presolve(model::pack(model, &a0, b0), Loss::Squares);
    if sub.is_some() && opts.robust.is_none() {
        if let Some(done) = one_step(samples, frame, model, volume, &first, tol, opts) {
            return Ok(done);
        }
    }
    let (mut sol, mut curvature) = full(first, Loss::Squares);
    let mut iterations = sol.iterations;
    // Where the data leaves the fit loosely determined, the likelihood may have more than one
    // minimum: a second run from the other start (the sphere, or the model's own linear fit)
    // finds another one if there is; the lower is kept, and two far apart (more than 4
    // standard errors) that the data cannot tell apart (costs within 9σ²) make the fit
    // ambiguous.
    let mut ambiguous = false;
    let sigma2 = sol.normal.cost / dof.max(1) as f64;
    if loosely_determined(&sol.normal, sigma2, p) {
        if let Some(alt) = alternative.filter(|alt| alt.a != start.a || alt.b != start.b) {
            let (a1, b1) = frame.unit_to_u(&alt);
            let (other, other_curvature) = run(model::pack(model, &a1, b1), Loss::Squares);
            iterations += other.iterations;
            let delta: Vec<f64> = other
                .theta
                .iter()
                .zip(&sol.theta)
                .map(|(x, y)| x - y)
                .collect();
            let dv = nalgebra::DVector::from_vec(delta);
            let apart = (dv.transpose() * &sol.normal.jtj * &dv)[(0, 0)] / sigma2;
            if apart > 16.0 {
                ambiguous = (other.normal.cost - sol.normal.cost).abs() < 9.0 * sigma2;
                if other.normal.cost < sol.normal.cost {
                    sol = other;
                    curvature = other_curvature;
                }
            }
        }
    }
    let mut loss = Loss::Squares;
    if let Some(r) = opts.robust {
        let d = orthogonal::summary(model, samples, frame.origin, frame.scale, &sol.theta, None)
            .map(|s| s.d)
            .unwrap_or_default();
        let sigma = robust_sigma(&d) / frame.scale;
        if sigma > 0.0 {
            loss = r.loss(sigma);
            (sol, curvature) = run(sol.theta, loss);
            iterations += sol.iterations;
        }
    }
    let mut theta = sol.theta.clone();
    if opts.bias_correction {
        let sigma2 = match loss {
            Loss::Squares => sol.normal.cost / dof.max(1) as f64,
            _ => {
                let d =
                    orthogonal::summary(model, samples, frame.origin, frame.scale, &theta, None)
                        .map(|s| s.d)
                        .unwrap_or_default();
                noise_variance(&d, frame.scale, loss, p)
            }
        };
        let hg = curvature.unwrap_or_else(|| {
            orthogonal::evaluate(model, samples, frame.origin, frame.scale, &theta, loss).curvature
        });
        if let Some(chol) = sol.normal.jtj.clone().cholesky() {
            bias_step(&mut theta, &chol, hg, sigma2, volume.as_ref());
        }
    }
    let (a, b) = model::unpack(model, &theta);
    Ok(MlSolution {
        unit: frame.unit_to_x(&a, b),
        iterations,
        normal: sol.normal,
        loss,
        minimum: sol.theta,
        ambiguous,
        summary: None,
    })
}

/// The full data's part of [`ml`] in two passes, from the subset's minimum `θ₀` (`first`,
/// with its iterations) where Gauss–Newton steps reach the full data's minimum: the
/// evaluation at `θ₀` gives the step to `θ₁` and the bias correction's step from there
/// (`σ² (JᵀJ)⁻¹ Σ hᵢgᵢ`, with `JᵀJ` and the curvature gradient of `θ₀`, which differ from
/// `θ₁`'s by the relative size of a few standard errors); the second pass evaluates `θ₁` and
/// summarises the bias-corrected `θ` ([`orthogonal::evaluate_and_summarise`]). Where `θ₁` is
/// not yet within the stop of [`lm::minimise`] (its Gauss–Newton step at most
/// [`LAST_STEP_STANDARD_ERRORS`]) but the steps' contraction shows that one more lands there,
/// that step is taken without a pass (the summary then belongs to a point within 1 % of a
/// standard error of the fit's). `None`, for the minimisation to continue from `θ₀`,
/// otherwise, where the step did not lower the cost, or where the data determines the offset
/// loosely (the likelihood may have another minimum there, which [`ml`] looks for).
fn one_step(
    samples: &[Vec3],
    frame: &Frame,
    model: Model,
    volume: Option<Volume>,
    (theta0, before): &(Vec<f64>, usize),
    tol: f64,
    opts: &FitOptions,
) -> Option<MlSolution> {
    let p = model.params();
    let dof = samples.len().saturating_sub(p).max(1) as f64;
    let penalise = |ne: Normal, t: &[f64]| match volume {
        Some(v) => v.penalise(ne, t),
        None => ne,
    };
    let (origin, scale) = (frame.origin, frame.scale);
    let e0 = orthogonal::evaluate(model, samples, origin, scale, theta0, Loss::Squares);
    let ne0 = penalise(e0.normal, theta0);
    if !ne0.cost.is_finite() || loosely_determined(&ne0, ne0.cost / dof, p) {
        return None;
    }
    let chol = ne0.jtj.clone().cholesky()?;
    let delta = chol.solve(&(-&ne0.jtr));
    let gain = -0.5 * delta.dot(&ne0.jtr);
    let (theta1, iterations) = if gain <= tol * ne0.cost {
        (theta0.clone(), *before)
    } else {
        let t: Vec<f64> = theta0
            .iter()
            .zip(delta.iter())
            .map(|(t, d)| t + d)
            .collect();
        (t, before + 1)
    };
    let mut theta = theta1.clone();
    if opts.bias_correction {
        // The cost at θ₁ as the quadratic model predicts it (the evaluation there comes later).
        let sigma2 = (ne0.cost - 2.0 * gain.max(0.0)) / dof;
        let step = chol.solve(&nalgebra::DVector::from_vec(e0.curvature)) * sigma2;
        if step.iter().all(|v| v.is_finite()) {
            for (t, s) in theta.iter_mut().zip(step.iter()) {
                *t += s;
            }
            if let Some(v) = volume {
                theta = v.project(&theta);
            }
        }
    }
    let (e1, summary) =
        orthogonal::evaluate_and_summarise(model, samples, origin, scale, &theta1, &theta)?;
    let ne1 = penalise(e1.normal, &theta1);
    if !ne1.cost.is_finite() || (theta1 != *theta0 && ne1.cost >= ne0.cost) {
        return None;
    }
    // The Gauss–Newton step at θ₁ in standard errors, (δ/σ)² = 2Δ·dof/Σd² ([`lm`]).
    let gain1 = lm::gauss_newton_gain(&ne1)?;
    let mut iterations = iterations;
    let mut minimum = theta1;
    let normal = ne1;
    if gain1 > tol * normal.cost {
        // Not yet within the stop: Gauss–Newton converges linearly here (at the rate of the
        // noise over the radius, squared), so a second step lands within `|δ₁|²/|δ₀|` of the
        // minimum. Taken where that is within the stop and `δ₁` is within 1 % of a standard
        // error (the summary, at the first step's end, then describes the fit to far better
        // than its own statistical error); otherwise the minimisation continues.
        let se = |g: f64, cost: f64| (2.0 * g * dof / cost).max(0.0).sqrt();
        let (s0, s1) = (se(gain, ne0.cost), se(gain1, normal.cost));
        if !(s1 <= 1e-2 && s1 * s1 <= LAST_STEP_STANDARD_ERRORS * s0) {
            return None;
        }
        let chol = normal.jtj.clone().cholesky()?;
        let delta = chol.solve(&(-&normal.jtr));
        minimum = minimum
            .iter()
            .zip(delta.iter())
            .map(|(t, d)| t + d)
            .collect();
        iterations += 1;
        theta = minimum.clone();
        if opts.bias_correction {
            let sigma2 = (normal.cost - 2.0 * gain1) / dof;
            bias_step(&mut theta, &chol, e1.curvature, sigma2, volume.as_ref());
        }
    }
    let (a, b) = model::unpack(model, &theta);
    Some(MlSolution {
        unit: frame.unit_to_x(&a, b),
        iterations,
        normal,
        loss: Loss::Squares,
        minimum,
        ambiguous: false,
        summary: Some(summary),
    })
}

/// The second-order noise-bias correction: `θ` moved by `σ̂²·(JᵀJ)⁻¹·h` (`chol` the
/// factor of `JᵀJ`, `h` the summed curvature terms), then put back onto the known field's
/// constraint; left as it is when the step is not finite.
fn bias_step(
    theta: &mut Vec<f64>,
    chol: &nalgebra::Cholesky<f64, nalgebra::Dyn>,
    curvature: Vec<f64>,
    sigma2: f64,
    volume: Option<&Volume>,
) {
    let step = chol.solve(&nalgebra::DVector::from_vec(curvature)) * sigma2;
    if !step.iter().all(|v| v.is_finite()) {
        return;
    }
    for (t, s) in theta.iter_mut().zip(step.iter()) {
        *t += s;
    }
    if let Some(v) = volume {
        *theta = v.project(theta);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tilted ellipsoid's `a⁻¹` (input units, radius about 1000).
    const TILTED: Mat3 = [
        [1020.0, 15.0, -8.0],
        [15.0, 990.0, 11.0],
        [-8.0, 11.0, 1005.0],
    ];

    /// `n` samples of the ellipsoid `inv` (its `a⁻¹`), offset, over the whole sphere with
    /// Gaussian noise `sigma` per axis.
    fn tumble(n: usize, inv: Mat3, sigma: f64) -> Vec<Vec3> {
        let mut rng = crate::sim::rng::SimRng::new(41);
        let b = [35.0, -20.0, 12.0];
        (0..n)
            .map(|_| {
                let g = rng.gaussian3();
                let u = mat3::scale(g, 1.0 / mat3::norm(g));
                let e = rng.gaussian3();
                let p = mat3::add(b, mat3::mul_vec(&inv, u));
                [0, 1, 2].map(|k| p[k] + sigma * e[k])
            })
            .collect()
    }

    /// `|δ|` in standard errors, `√(δᵀ JᵀJ δ / σ²)`.
    fn standard_errors(ne: &Normal, sigma2: f64, x: &[f64], y: &[f64]) -> f64 {
        let d = nalgebra::DVector::from_iterator(x.len(), x.iter().zip(y).map(|(x, y)| x - y));
        ((d.transpose() * &ne.jtj * &d)[(0, 0)] / sigma2).sqrt()
    }

    /// On many samples `ml` takes two passes over them from the subset's minimum (one
    /// Gauss–Newton step, then the evaluation fused with the summary at the bias-corrected
    /// parameters): the straightforward computation (Levenberg–Marquardt on every sample to
    /// a tight stop, the bias step from its minimum, a summary there) gives the same minimum
    /// within 1e-3 of a standard error (the minimisation's own stop), the same corrected
    /// parameters within 1e-2, and the same summary; at 0.1 % noise after one step, at 1 %
    /// after the second step the contraction allows.
    #[test]
    fn two_passes_give_the_straightforward_fit() {
        let diagonal = [[1020.0, 0.0, 0.0], [0.0, 990.0, 0.0], [0.0, 0.0, 1005.0]];
        for (model, inv, sigma) in [
            (Model::Full, TILTED, 1.0),
            (Model::Full, TILTED, 10.0),
            (Model::Diag, diagonal, 10.0),
        ] {
            let xs = tumble(5 * SUBSET, inv, sigma);
            let survey = coverage::survey(&xs);
            let opts = FitOptions {
                model,
                ..FitOptions::default()
            };
            let s = solve(&xs, &opts, &survey, false).unwrap();
            let fused = s.summary.as_ref().expect("the two-pass path ran");
            let (frame, p) = (s.frame, model.params());
            let dof = xs.len() - p;
            let minimum = s.minimum.clone().unwrap();
            let reference = lm::minimise(
                minimum.clone(),
                |t| orthogonal::normal(model, &xs, frame.origin, frame.scale, t, Loss::Squares),
                200,
                lm::tolerance_for(1e-6, dof),
            );
            let sigma2 = reference.normal.cost / dof as f64;
            let off = standard_errors(&reference.normal, sigma2, &minimum, &reference.theta);
            assert!(off < 1e-3, "{model:?}: minimum {off} standard errors off");
            let e = orthogonal::evaluate(
                model,
                &xs,
                frame.origin,
                frame.scale,
                &reference.theta,
                Loss::Squares,
            );
            let chol = reference.normal.jtj.clone().cholesky().unwrap();
            let step = chol.solve(&nalgebra::DVector::from_vec(e.curvature)) * sigma2;
            let corrected: Vec<f64> = reference
                .theta
                .iter()
                .zip(&step)
                .map(|(t, s)| t + s)
                .collect();
            let (a_u, b_u) = frame.unit_to_u(&s.unit);
            let theta = model::pack(model, &a_u, b_u);
            let off = standard_errors(&reference.normal, sigma2, &theta, &corrected);
            assert!(off < 1e-2, "{model:?}: corrected {off} standard errors off");
            // The bias step is several standard errors here: the test sees it.
            let moved = standard_errors(&reference.normal, sigma2, &reference.theta, &corrected);
            assert!(
                moved > 0.05 * sigma,
                "{model:?}: bias step {moved} standard errors"
            );
            let at = orthogonal::summary(model, &xs, frame.origin, frame.scale, &corrected, None)
                .unwrap();
            let rms = |d: &[f64]| (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
            let (x, y) = (rms(&fused.d), rms(&at.d));
            assert!(
                (x - y).abs() < 1e-6 * y,
                "{model:?}: distance RMS {x} vs {y}"
            );
            let n = xs.len() as f64;
            let (x, y) = (fused.radial.0 / n, at.radial.0 / n);
            let se = sigma2.sqrt() / n.sqrt();
            assert!((x - y).abs() < 1e-2 * se, "{model:?}: mean r {x} vs {y}");
            assert_eq!(fused.occupied, at.occupied);
        }
    }

    /// The constrained minimum's sensitivity to its target, `v = w²·H⁻¹∇c`
    /// ([`Volume::sensitivity`]), against central differences of refits with the target
    /// `t = 3 ln(s/F)` moved by `±h` (the field `F·e^{∓h/3}`): a 60° cap at 1 % noise, where
    /// the constraint decides the offset along z.
    #[test]
    fn the_constrained_minimum_moves_with_its_target_as_the_sensitivity_says() {
        use crate::fit::accuracy::{simulate, Scenario};
        let mut rng = crate::sim::rng::SimRng::new(5);
        let (xs, _) = simulate(Scenario::Cap(60.0), 0.01, 500, &mut rng);
        let survey = coverage::survey(&xs);
        let solve_at = |field: f64| {
            let opts = FitOptions {
                field: Field::Value(field),
                field_constraint: FieldConstraint::Always,
                bias_correction: false,
                ..FitOptions::default()
            };
            solve(&xs, &opts, &survey, true).expect("constrained fit")
        };
        let theta = |s: &Solved| {
            let (a, b) = s.frame.unit_to_u(&s.unit);
            nalgebra::DVector::from_vec(model::pack(Model::Full, &a, b))
        };
        let base = solve_at(1.0);
        let v = base
            .volume
            .expect("constrained")
            .sensitivity(
                &base.orthogonal.as_ref().expect("ml").jtj,
                theta(&base).as_slice(),
            )
            .expect("sensitivity");
        let h: f64 = 0.01;
        let fd =
            (theta(&solve_at((-h / 3.0).exp())) - theta(&solve_at((h / 3.0).exp()))) / (2.0 * h);
        eprintln!("v  {:?}\nfd {:?}", v.as_slice(), fd.as_slice());
        assert!((&v - &fd).norm() < 0.02 * fd.norm(), "{v} vs {fd}");
    }

    /// The radial fit's iterations on the subset first end at the full data's minimum (to
    /// the minimisation's stop, 1e-3 standard errors).
    #[test]
    fn radial_fit_from_the_subset_reaches_the_full_minimum() {
        let xs = tumble(5 * SUBSET, TILTED, 10.0);
        let survey = coverage::survey(&xs);
        let opts = FitOptions {
            method: Method::Radial,
            ..FitOptions::default()
        };
        let s = solve(&xs, &opts, &survey, false).unwrap();
        let frame = s.frame;
        let (a_u, b_u) = frame.unit_to_u(&s.unit);
        let theta = model::pack(Model::Full, &a_u, b_u);
        let dof = xs.len() - 9;
        let reference = lm::minimise(
            theta.clone(),
            |t| radial::normal(Model::Full, &xs, frame.origin, frame.scale, t),
            200,
            lm::tolerance_for(1e-6, dof),
        );
        let sigma2 = reference.normal.cost / dof as f64;
        let off = standard_errors(&reference.normal, sigma2, &theta, &reference.theta);
        assert!(off < 1e-3, "{off} standard errors off");
    }

    /// Samples pushed off the ellipsoid are outliers, and the residual is far above the noise
    /// the rest show; a fit already robust is not told to refit robustly.
    #[test]
    fn injected_outliers_are_warned_of_unless_the_fit_is_robust() {
        let mut xs = tumble(2000, TILTED, 1.0);
        for x in xs.iter_mut().step_by(50) {
            *x = mat3::scale(*x, 1.4);
        }
        let fit = fit(&xs, &FitOptions::default()).unwrap();
        let warnings = fit.warnings(false);
        assert!(
            warnings.iter().any(|w| matches!(
                w,
                Warning::Outliers { outliers, samples: 2000, .. } if *outliers >= 40
            )),
            "{warnings:?}"
        );
        assert!(
            warnings
                .iter()
                .any(|w| matches!(w, Warning::ResidualAboveNoise { .. })),
            "{warnings:?}"
        );
        let said = warnings[0].to_string();
        assert!(
            said.contains("refit with --reject 3 or --robust cauchy"),
            "{said}"
        );
        assert!(fit.warnings(true).is_empty(), "{:?}", fit.warnings(true));
    }

    /// A clean tumble over the whole sphere, noisy or noise-free, gives no warning.
    #[test]
    fn a_clean_tumble_gives_no_warning() {
        for sigma in [1.0, 0.0] {
            let fit = fit(&tumble(2000, TILTED, sigma), &FitOptions::default()).unwrap();
            assert!(
                fit.warnings(false).is_empty(),
                "sigma {sigma}: {:?}",
                fit.warnings(false)
            );
        }
    }

    /// Half a sphere is a gap in the coverage, said as the coverage's advice says it.
    #[test]
    fn half_a_sphere_is_a_coverage_warning() {
        let xs: Vec<Vec3> = tumble(4000, TILTED, 1.0)
            .into_iter()
            .filter(|x| x[2] > 12.0)
            .collect();
        let fit = fit(&xs, &FitOptions::default()).unwrap();
        let warnings = fit.warnings(false);
        let gaps: Vec<&Warning> = warnings
            .iter()
            .filter(|w| w.kind() == "coverage_gaps")
            .collect();
        assert_eq!(gaps.len(), 1, "{warnings:?}");
        assert_eq!(Some(gaps[0].to_string()), fit.coverage.advice());
    }
}
