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
//!
//! **Rooms.** This file is the driver: [`fit`], [`fit_auto`], the choice of method, the
//! outlier pass and the likelihood-rise check, and what a refused fit says. One fit runs in
//! stages, a function each: `screen` (non-finite, saturated and pre-filtered samples),
//! `solve_kept` (the solve, again without the residual outliers), `at_solution` (distances
//! and normal equations), `standard_errors`, `judged_relative_std` (whether the data
//! determines the model). Below it, each used
//! only by the files above: `uncertainty.rs` (standard errors, the sandwich covariance, what an
//! undetermined fit should add, [`crlb`]), `solve.rs` (the four solvers in the data's frame,
//! and the noise figures), `result.rs` ([`EllipsoidFit`], its limits, its calibration file) and
//! `options.rs` ([`FitOptions`] and their checks). The model and its parameters are
//! `fit/model.rs`; the orthogonal distances, radial residuals and the known field's constraint
//! are `fit/orthogonal.rs`, `fit/radial.rs` and `fit/constraint.rs`.

use std::borrow::Cow;

use super::constraint::Volume;
pub use super::constraint::{
    TargetTolerance, DEFAULT_GAIN_TOLERANCE, GRAVITY_TOLERANCE, MAGNETIC_FIELD_TOLERANCE,
};
use super::coverage::{self, Coverage};
use super::lm::Normal;
use super::model;
pub use super::model::Model;
use super::orthogonal::{self, Loss};
use crate::core::mat3::{self, Vec3};
use crate::error::{Error, Result};
use crate::stats::mean_std;

mod options;
mod result;
mod solve;
mod uncertainty;

use options::check_options;
pub use options::{
    Field, FieldConstraint, FitOptions, Method, Robust, Saturation, MAX_COURSE_ITERATIONS,
};
pub use result::{
    AlreadyCalibrated, EllipsoidFit, ALREADY_CALIBRATED_SIGMAS, MAX_RELATIVE_STD,
    MAX_RESIDUAL_OVER_NOISE, NO_BETTER, OUTLIER_SIGMAS, REFERENCE_TOLERANCE, RESOLUTION_FLOOR,
};
use solve::{noise_variance, radial, robust_sigma, select, solve, subset, Frame, Solved};
pub use uncertainty::{crlb, Bound};
use uncertainty::{sandwich_covariance, uncertainty, undetermined, Uncertainty, SANDWICH_NOISE};

/// Working memory a fit holds at its peak beyond its samples, in bytes a sample: 16 (two
/// `f64`), under the 17 measured (peak resident size less the input's, 10^6 samples), so that
/// the check refuses no fit that would run.
const WORK_BYTES_PER_SAMPLE: usize = 16;

/// Fails with exit 1 (out of memory) before the work when the fit's working memory
/// ([`WORK_BYTES_PER_SAMPLE`]) cannot be had.
fn ensure_room(samples: &[Vec3]) -> Result<()> {
    crate::memory::ensure_room(
        &format!("the fit of {} samples", samples.len()),
        samples.len().saturating_mul(WORK_BYTES_PER_SAMPLE),
    )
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
    ensure_room(samples)?;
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
    ensure_room(samples)?;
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

/// One fit, constrained by the known field (`constrained`) or not: the samples are screened,
/// solved (and solved again without the residual outliers), their standard errors computed at
/// the solution and the data's determinacy judged, then the result put together.
fn fit_one(
    samples: &[Vec3],
    opts: &FitOptions,
    constrained: bool,
) -> Result<std::result::Result<EllipsoidFit, String>> {
    let screened = screen(samples, opts)?;
    let Solution {
        used,
        used_survey,
        mut solved,
        kept,
        rejected_residual,
    } = solve_kept(samples, opts, constrained, screened.survey, screened.kept)?;
    let (rejected_saturated, rejected_prefilter) =
        (screened.rejected_saturated, screened.rejected_prefilter);
    let unit = solved.unit;
    let field = match opts.field {
        Field::Value(f) => f,
        Field::Auto => mat3::det(&unit.a).cbrt().recip(),
    };
    let matrix = unit.a.map(|r| r.map(|v| v * field));
    let frame = solved.frame;
    let (a_u, b_u) = frame.unit_to_u(&unit);
    let theta = model::pack(opts.model, &a_u, b_u);
    let (summary, normal) = at_solution(&used, opts, &mut solved, &theta)?;
    let n = used.len();
    let loss = solved.loss;
    let volume = solved.volume;
    let free = opts.model.params() - usize::from(volume.is_some());
    let sigma2_u = noise_variance(&summary.d, frame.scale, loss, free);
    let coverage = Coverage::of(summary.occupied).with_poses(|| {
        used.iter()
            .map(|x| mat3::mul_vec(&unit.a, mat3::sub(*x, unit.b)))
    });
    let errors = match standard_errors(&used, opts, &solved, &theta, &normal, sigma2_u) {
        Some(errors) => errors,
        None => return Ok(Err(undetermined(opts, None, &coverage))),
    };
    let StandardErrors {
        unc,
        reported,
        sigma2_se,
        sigma_t,
    } = errors;
    let judged = judged_relative_std(&used, opts, &solved, &theta, &unc, sigma2_u, sigma2_se);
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

/// The samples a fit starts from, after the finiteness check and the saturation and norm
/// pre-filters.
struct Screened {
    /// The survey of all the samples.
    survey: coverage::Survey,
    /// Whether each sample is kept.
    kept: Vec<bool>,
    rejected_saturated: usize,
    rejected_prefilter: usize,
}

/// Screens `samples`: refuses a non-finite one, refuses (or, with `opts.drop_saturated`,
/// drops) the saturated ones, and drops those whose norm is beyond
/// `opts.prefilter_norm_sigma` standard deviations of the kept norms' mean.
fn screen(samples: &[Vec3], opts: &FitOptions) -> Result<Screened> {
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
    Ok(Screened {
        survey,
        kept,
        rejected_saturated,
        rejected_prefilter,
    })
}

/// A solution on the kept samples.
struct Solution<'s> {
    /// The samples the solution is from (all of them, or the kept ones).
    used: Cow<'s, [Vec3]>,
    used_survey: coverage::Survey,
    solved: Solved,
    /// Whether each sample is kept, the residual outliers dropped.
    kept: Vec<bool>,
    rejected_residual: usize,
}

/// Solves on the kept samples (`survey` is that of all of `samples`); with
/// `opts.reject_sigma`, drops the samples whose radial residual is beyond that many standard
/// deviations of the residuals' mean and solves again.
fn solve_kept<'s>(
    samples: &'s [Vec3],
    opts: &FitOptions,
    constrained: bool,
    survey: coverage::Survey,
    mut kept: Vec<bool>,
) -> Result<Solution<'s>> {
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
    Ok(Solution {
        used,
        used_survey,
        solved,
        kept,
        rejected_residual,
    })
}

/// The orthogonal distances' summary and the normal equations at the solution `theta` (frame
/// units), from the solver when it computed them; an error when the distances cannot be
/// found (no ellipsoid).
fn at_solution(
    used: &[Vec3],
    opts: &FitOptions,
    solved: &mut Solved,
    theta: &[f64],
) -> Result<(orthogonal::Summary, Normal)> {
    let frame = solved.frame;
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
        None => orthogonal::summary(opts.model, used, frame.origin, frame.scale, theta, need)
            .ok_or_else(not_converged)?,
    };
    let normal = match ne.or_else(|| summary.normal.take()) {
        Some(ne) => ne,
        None => orthogonal::normal(opts.model, used, frame.origin, frame.scale, theta, loss),
    };
    Ok((summary, normal))
}

/// The standard errors of a fit, and the noise variances they rest on.
struct StandardErrors {
    /// From the data alone (for the determinacy judgement).
    unc: Uncertainty,
    /// Reported: with the constraint target's own uncertainty when it has one.
    reported: Uncertainty,
    /// The noise variance scaled by the covariance's inflation over the information's
    /// (frame units²).
    sigma2_se: f64,
    /// The constraint target's relative standard deviation (0 without a constraint).
    sigma_t: f64,
}

/// The standard errors at the solution `theta` from the normal equations `normal` and the
/// noise variance `sigma2_u` (frame units²); `None` when the data does not determine a
/// parameter at all.
fn standard_errors(
    used: &[Vec3],
    opts: &FitOptions,
    solved: &Solved,
    theta: &[f64],
    normal: &Normal,
    sigma2_u: f64,
) -> Option<StandardErrors> {
    let frame = solved.frame;
    let loss = solved.loss;
    let volume = solved.volume;
    // The information's covariance; the sandwich's (see [`sandwich_covariance`]) for a fit
    // from a minimum of its cost (ml) at high noise, where the information understates the
    // errors of least squares, and always with a robust loss, whose IRLS information
    // `σ² (JᵀWJ)⁻¹` is not the M-estimator's covariance.
    let info_cov = normal
        .jtj
        .clone()
        .cholesky()
        .map(|c| c.inverse() * sigma2_u)?;
    let g_fit = mat3::det(&model::unpack(opts.model, theta).0).cbrt();
    let sandwich = match loss {
        Loss::Squares => sigma2_u.sqrt() * g_fit > SANDWICH_NOISE,
        Loss::Huber(_) | Loss::Cauchy(_) => true,
    };
    let cov = match &solved.minimum {
        Some(minimum) if sandwich => {
            sandwich_covariance(used, &frame, opts.model, minimum, (loss, volume), &info_cov)
                .unwrap_or(info_cov)
        }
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
    let at_minimum = solved.minimum.as_deref().unwrap_or(theta);
    let reported_cov = match volume {
        Some(v) if sigma_t > 0.0 => {
            Some(&cov + v.target_covariance(&normal.jtj, at_minimum, sigma_t)?)
        }
        _ => None,
    };
    let unc = uncertainty(cov, &frame, opts.model, theta, opts.field)?;
    let reported = match reported_cov {
        Some(c) => uncertainty(c, &frame, opts.model, theta, opts.field)?,
        None => unc.clone(),
    };
    Some(StandardErrors {
        unc,
        reported,
        sigma2_se,
        sigma_t,
    })
}

/// The largest relative standard error the fit is judged by (infinite when the data does
/// not determine the model): the model's at the algebraic sphere fit, its own beyond twice
/// [`MAX_RELATIVE_STD`], infinite for an ambiguous solution or a likelihood that rises too
/// little about its minimum.
fn judged_relative_std(
    used: &[Vec3],
    opts: &FitOptions,
    solved: &Solved,
    theta: &[f64],
    unc: &Uncertainty,
    sigma2_u: f64,
    sigma2_se: f64,
) -> f64 {
    let frame = solved.frame;
    let loss = solved.loss;
    let volume = solved.volume;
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
            let (a_fit, b_fit) = model::unpack(opts.model, theta);
            let g = mat3::det(&a_fit).cbrt();
            model::pack(opts.model, &mat3::IDENTITY.map(|r| r.map(|v| v * g)), b_fit)
        }
    };
    // On many samples, the information of an evenly spaced subset scaled to their number: a
    // judgement, which a fraction of a percent of statistical error in it does not change.
    let iso_subset = subset(used);
    let iso_samples = iso_subset.as_deref().unwrap_or(used);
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
                used,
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
    judged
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

#[cfg(test)]
mod tests {
    use super::solve::{Solved, SUBSET};
    use super::*;
    use crate::core::mat3::Mat3;
    use crate::fit::lm::{self, Normal};
    use crate::fit::radial;
    use crate::warning::Warning;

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
