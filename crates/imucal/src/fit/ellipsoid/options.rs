//! What an ellipsoid fit is asked for: the [`FitOptions`] (method, field, robust loss,
//! saturation, the known field's constraint) and their checks. Used by every other room of
//! `fit/ellipsoid/`; uses none of them.

use crate::error::{Error, Result};
use crate::fit::constraint::TargetTolerance;
use crate::fit::model::Model;
use crate::fit::orthogonal::Loss;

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

    pub(super) fn loss(self, sigma: f64) -> Loss {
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
    /// again with the constraint ([`EllipsoidFit::field_constrained`](super::EllipsoidFit::field_constrained) says it was used).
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
    /// `scale` ([`coverage::raw_16bit_counts`](crate::fit::coverage::raw_16bit_counts)); never otherwise. The raw-count test runs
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
pub(super) fn check_options(opts: &FitOptions) -> Result<()> {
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
