//! The solvers of an ellipsoid fit, each to the unit sphere in the data's own frame
//! ([`Frame`], [`Unit`]): `linear` (algebraic), `course` (iterative projection), `radial`
//! (Levenberg–Marquardt on `|a(x − b)| − 1`) and `ml` (orthogonal distances, on a subset then
//! one step on all samples, with the bias correction). The driver (`mod.rs`) picks one;
//! `uncertainty.rs` takes its figures at the solution.

use nalgebra::{Matrix3, Matrix4, SymmetricEigen};

use super::options::{Field, FitOptions, Method};
use super::result::MAX_RELATIVE_STD;
use crate::core::mat3::{self, Mat3, Vec3};
use crate::error::{Error, Result};
use crate::fit::constraint::Volume;
use crate::fit::coverage::{self, Survey};
use crate::fit::lm::{self, Normal};
use crate::fit::model::{self, Model};
use crate::fit::orthogonal::{self, Loss};
use crate::fit::parallel::par_sum;
use crate::fit::quadric::{self, QuadricShape, Scatter};
use crate::fit::radial;

/// A unit-sphere solution in input units: `|a (x − b)| = 1`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Unit {
    pub(super) a: Mat3,
    pub(super) b: Vec3,
}

/// The data frame the solvers work in: `u = (x − origin) / scale`, with the origin at the
/// mean and the scale the RMS distance from it (so the numbers are of order one).
#[derive(Debug, Clone, Copy)]
pub(super) struct Frame {
    pub(super) origin: Vec3,
    pub(super) scale: f64,
}

impl Frame {
    /// The frame of samples with mean `origin` and covariance `cov` (`1/N`).
    pub(super) fn of_moments(origin: Vec3, cov: &Mat3) -> Frame {
        Frame {
            origin,
            scale: (cov[0][0] + cov[1][1] + cov[2][2]).max(0.0).sqrt(),
        }
    }

    pub(super) fn normalise(&self, x: Vec3) -> Vec3 {
        mat3::scale(mat3::sub(x, self.origin), 1.0 / self.scale)
    }

    /// A unit solution in `u` coordinates, expressed in input units.
    pub(super) fn unit_to_x(&self, a_u: &Mat3, b_u: Vec3) -> Unit {
        Unit {
            a: a_u.map(|r| r.map(|v| v / self.scale)),
            b: mat3::add(self.origin, mat3::scale(b_u, self.scale)),
        }
    }

    pub(super) fn unit_to_u(&self, unit: &Unit) -> (Mat3, Vec3) {
        (
            unit.a.map(|r| r.map(|v| v * self.scale)),
            self.normalise(unit.b),
        )
    }
}
pub(super) fn radial(unit: &Unit, x: Vec3) -> f64 {
    mat3::norm(mat3::mul_vec(&unit.a, mat3::sub(x, unit.b))) - 1.0
}

/// A unit-sphere solution with what produced it.
pub(super) struct Solved {
    pub(super) unit: Unit,
    /// Course: iterations run; radial, ml: Levenberg–Marquardt iterations; linear: 0.
    pub(super) iterations: usize,
    /// The frame the solution was computed in.
    pub(super) frame: Frame,
    /// The orthogonal normal equations at the solution, when the method computed them (ml).
    pub(super) orthogonal: Option<Normal>,
    /// The loss the orthogonal normal equations carry.
    pub(super) loss: Loss,
    /// The minimum of the orthogonal cost before the bias correction's step, frame
    /// parameters (ml).
    pub(super) minimum: Option<Vec<f64>>,
    /// Two minima far apart that the data cannot tell apart (ml).
    pub(super) ambiguous: bool,
    /// The known field's constraint the solution satisfies (ml).
    pub(super) volume: Option<Volume>,
    /// The summary at the solution, when the method's last pass gave it (ml).
    pub(super) summary: Option<orthogonal::Summary>,
    /// The algebraic sphere fit, the reference the fit's determinacy is judged at.
    pub(super) sphere: Option<Unit>,
}

/// Coverage checks, then the method's unit-sphere solution.
///
/// The mean comes from the samples' survey; one pass gives the quadric scatter (on every
/// core); the spread check, the frame and the algebraic fits (the sphere for the hemisphere
/// check, the model's shape for `linear` and as the start of `radial` and `ml`) all come from
/// that scatter. The hemisphere check applies to the methods that are not the likelihood's
/// (`linear`, `course`, `radial`: they are biased on one hemisphere); `ml` is judged by its
/// standard errors instead.
pub(super) fn solve(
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

pub(super) fn linear(scatter: &Scatter, shape: QuadricShape) -> Result<Unit> {
    let e = quadric::fit(scatter, shape)?;
    Ok(Unit {
        a: e.matrix,
        b: e.centre,
    })
}

/// The course's iterative method in frame coordinates (it is affine-equivariant, and the
/// frame's origin is the data mean, which is also the course's starting centre).
pub(super) fn course(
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
pub(super) const SUBSET: usize = 1 << 16;

/// Every k-th sample, about [`SUBSET`] of them; `None` when there are fewer than four times
/// that (the subset would save little).
pub(super) fn subset(samples: &[Vec3]) -> Option<Vec<Vec3>> {
    (samples.len() >= 4 * SUBSET).then(|| {
        let k = samples.len() / SUBSET;
        samples.iter().step_by(k).copied().collect()
    })
}

/// The maximum-likelihood solution.
pub(super) struct MlSolution {
    pub(super) unit: Unit,
    pub(super) iterations: usize,
    /// The orthogonal normal equations at the solution (before the bias correction's step).
    pub(super) normal: Normal,
    pub(super) loss: Loss,
    /// The minimum (before the bias correction's step), frame parameters.
    pub(super) minimum: Vec<f64>,
    /// Two minima far apart that the data cannot tell apart.
    pub(super) ambiguous: bool,
    /// The summary at the solution, when the last evaluation gave it
    /// ([`orthogonal::evaluate_and_summarise`]).
    pub(super) summary: Option<orthogonal::Summary>,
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
pub(super) fn ml(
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

/// `1.4826 ×` the median of `|d|`: the noise standard deviation, robust to outliers.
pub(super) fn robust_sigma(d: &[f64]) -> f64 {
    if d.is_empty() {
        return 0.0;
    }
    1.4826 * coverage::median_by(d.len(), |i| d[i].abs())
}

/// The noise variance per axis in frame units from the distances `d` (input units):
/// `Σ d²/(N − p)` for least squares; `Σ wd²/(Σ w − p)` with the IRLS weights of a robust loss.
pub(super) fn noise_variance(d: &[f64], scale: f64, loss: Loss, p: usize) -> f64 {
    let (mut swd, mut sw) = (0.0, 0.0);
    for v in d {
        let du = v / scale;
        let w = loss.weight(du);
        swd += w * du * du;
        sw += w;
    }
    swd / (sw - p as f64).max(1.0)
}

/// The samples whose flag in `kept` is set.
pub(super) fn select(samples: &[Vec3], kept: &[bool]) -> Vec<Vec3> {
    samples
        .iter()
        .zip(kept)
        .filter(|(_, k)| **k)
        .map(|(v, _)| *v)
        .collect()
}
