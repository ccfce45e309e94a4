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
//! * `ml`: nonlinear least squares of the radial residual `rᵢ = |M(xᵢ − b)| − 1` by
//!   Levenberg–Marquardt ([`super::lm`]), started from `linear`. With Gaussian noise along the
//!   field this is the maximum-likelihood fit.
//!
//! **Uncertainty.** `offset_std` and `matrix_std` are standard errors from the covariance
//! `σ² (JᵀJ)⁻¹` of the radial-residual model at the reported solution, with
//! `σ² = Σ rᵢ² / (N − p)` (for `linear` and `course` this is the same formula evaluated at
//! their solution).
//!
//! **`--field auto`** keeps the ellipsoid's own size: `F = det(M₁)^(−1/3)` for the unit-sphere
//! fit `M₁` (the radius of the sphere of equal volume, in input units), so that `det M = 1`.

use nalgebra::{Matrix3, Matrix4, SymmetricEigen};

use super::coverage::{self, Survey};
use std::borrow::Cow;

use super::lm::{self, Normal};
use super::parallel::par_sum;
use super::quadric::{self, QuadricShape, Scatter};
use super::radial;
use crate::calfile::{CalibrationFile, Quality};
use crate::core::mat3::{self, Mat3, Vec3};
use crate::core::{Calibration, SensorKind};
use crate::error::{Error, Result};
use crate::stats::{mean_std, MeanStd};

/// Which calibration matrix to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// Offset and one gain: `M = g·I`.
    Sphere,
    /// Offset and one gain per axis: `M = diag(g₁, g₂, g₃)`.
    Diag,
    /// Offset and a symmetric 3×3 matrix (gains, cross-coupling, soft iron).
    Full,
}

impl Model {
    /// Number of free parameters (offset included).
    pub fn params(self) -> usize {
        match self {
            Model::Sphere => 4,
            Model::Diag => 6,
            Model::Full => 9,
        }
    }

    /// `sphere`, `diag` or `full`.
    pub fn name(self) -> &'static str {
        match self {
            Model::Sphere => "sphere",
            Model::Diag => "diag",
            Model::Full => "full",
        }
    }

    fn shape(self) -> QuadricShape {
        match self {
            Model::Sphere => QuadricShape::Sphere,
            Model::Diag => QuadricShape::Diagonal,
            Model::Full => QuadricShape::General,
        }
    }
}

/// How to fit it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Algebraic least squares with Li & Griffiths' ellipsoid constraint (Magneto's fit).
    Linear,
    /// The course's iterative projection method, with this many iterations.
    Course(usize),
    /// Levenberg–Marquardt on the radial residual, started from `Linear`.
    Ml,
}

impl Method {
    /// `linear`, `course` or `ml`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Linear => "linear",
            Method::Course(_) => "course",
            Method::Ml => "ml",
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
    /// Iterations (course: as asked; ml: Levenberg–Marquardt iterations; linear: 0).
    pub iterations: usize,
}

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
            ..Quality::default()
        };
        file.quality.extra.insert(
            "matrix_std".into(),
            serde_json::to_value(self.matrix_std).expect("finite matrix serialises"),
        );
        Ok(file)
    }
}

/// Fits an ellipsoid calibration to `samples` (input units).
///
/// Fails with [`Error::Degenerate`] when the samples cannot determine the model (too few,
/// constant, on a line or a plane, one hemisphere only for `diag`/`full`, saturated), and with
/// [`Error::Input`] on invalid options.
pub fn fit(samples: &[Vec3], opts: &FitOptions) -> Result<EllipsoidFit> {
    check_options(opts)?;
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
    let mut solved = solve(&used, opts, &used_survey)?;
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
            solved = solve(&used, opts, &used_survey)?;
        }
    }
    let unit = solved.unit;
    let field = match opts.field {
        Field::Value(f) => f,
        Field::Auto => mat3::det(&unit.a).cbrt().recip(),
    };
    let matrix = unit.a.map(|r| r.map(|v| v * field));
    let normal = match solved.normal.take() {
        Some(ne) => ne,
        None => {
            let (a, b) = solved.frame.unit_to_u(&unit);
            let theta = radial::pack(opts.model, &a, b);
            let frame = &solved.frame;
            radial::normal(opts.model, &used, frame.origin, frame.scale, &theta)
        }
    };
    let (offset_std, matrix_std_unit) =
        uncertainty(&normal, &solved.frame, opts.model, used.len())?;
    // |M(x − b)| = F·|a(u − b_u)| = F·(1 + r): the norms after calibration and the residuals
    // are the radial residuals of the normal equations, scaled by the field.
    let norm_after = coverage::shifted_mean_std(
        used.len(),
        field,
        (field * normal.sum, field * field * normal.cost),
    );
    let sq_residual = field * field * normal.cost;
    Ok(EllipsoidFit {
        model: opts.model,
        method: opts.method,
        matrix,
        offset: unit.b,
        field,
        samples: used.len(),
        rejected: rejected_saturated + rejected_prefilter + rejected_residual,
        rejected_saturated,
        rejected_prefilter,
        rejected_residual,
        kept,
        residual_rms: (sq_residual / used.len() as f64).sqrt(),
        norm_before: used_survey.norm,
        norm_after,
        offset_std,
        matrix_std: matrix_std_unit.map(|r| r.map(|v| v * field.abs())),
        iterations: solved.iterations,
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
    /// Course: as asked; ml: Levenberg–Marquardt iterations; linear: 0.
    iterations: usize,
    /// The frame the solution was computed in.
    frame: Frame,
    /// The normal equations at the solution, when the method computed them (ml).
    normal: Option<Normal>,
}

/// Coverage checks, then the method's unit-sphere solution.
///
/// The mean comes from the samples' survey; one pass gives the quadric scatter (on every
/// core); the spread check, the frame and the algebraic fits (the sphere for the hemisphere
/// check, the model's shape for `linear` and as the start of `ml`) all come from that scatter.
fn solve(samples: &[Vec3], opts: &FitOptions, survey: &Survey) -> Result<Solved> {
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
    if opts.model != Model::Sphere {
        let sphere = linear(&scatter, QuadricShape::Sphere)?;
        coverage::check_hemispheres(samples, mean, sphere.b)?;
    }
    let (unit, iterations, normal) = match opts.method {
        Method::Linear => (linear(&scatter, opts.model.shape())?, 0, None),
        Method::Course(k) => (course(samples, &frame, opts.model, k)?, k, None),
        Method::Ml => {
            let start = linear(&scatter, opts.model.shape())
                .or_else(|_| linear(&scatter, QuadricShape::Sphere))?;
            let (unit, iterations, normal) = ml(samples, &frame, &start, opts.model);
            (unit, iterations, Some(normal))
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
        normal,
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
fn course(samples: &[Vec3], frame: &Frame, model: Model, iterations: usize) -> Result<Unit> {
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
    for _ in 0..iterations {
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
    }
    let inv = mat3::inverse(&a).ok_or_else(|| {
        Error::Degenerate("the course iteration collapsed; record a full tumble".into())
    })?;
    let centre = mat3::scale(mat3::mul_vec(&inv, c), -1.0);
    Ok(frame.unit_to_x(&symmetric_part_of(&a), centre))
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
/// the solution, the iterations and the final normal equations.
fn ml(samples: &[Vec3], frame: &Frame, start: &Unit, model: Model) -> (Unit, usize, Normal) {
    let (a0, b0) = frame.unit_to_u(start);
    let dof = samples.len().saturating_sub(model.params());
    let sol = lm::minimise(
        radial::pack(model, &a0, b0),
        |t| radial::normal(model, samples, frame.origin, frame.scale, t),
        200,
        lm::tolerance_for(LAST_STEP_STANDARD_ERRORS, dof),
    );
    let (a, b) = radial::unpack(model, &sol.theta);
    (frame.unit_to_x(&a, b), sol.iterations, sol.normal)
}

/// Standard errors of `b` (input units) and of the unit-sphere `a` (1/input units) of
/// `model`, from `σ² (JᵀJ)⁻¹` of the normal equations `ne` at the solution (`n` samples,
/// computed in `frame`).
fn uncertainty(ne: &Normal, frame: &Frame, model: Model, n: usize) -> Result<(Vec3, Mat3)> {
    let p = model.params();
    let dof = (n - p) as f64;
    let sigma2 = ne.cost / dof;
    let not_determined = || {
        Error::Degenerate(
            "the samples do not determine the model (its parameters are not independent for \
             this data); record a tumble that turns every axis up and down"
                .into(),
        )
    };
    let inv = ne
        .jtj
        .clone()
        .cholesky()
        .ok_or_else(not_determined)?
        .inverse();
    let sd = |k: usize| (sigma2 * inv[(k, k)]).max(0.0).sqrt();
    let offset_u = [sd(p - 3), sd(p - 2), sd(p - 1)];
    // An offset uncertain by a tenth of the radius is not a calibration.
    if offset_u.iter().any(|s| !(s.is_finite() && *s < 0.1)) {
        return Err(not_determined());
    }
    let s = frame.scale;
    let mut m = [[0.0; 3]; 3];
    match model {
        Model::Sphere => (0..3).for_each(|k| m[k][k] = sd(0) / s),
        Model::Diag => (0..3).for_each(|k| m[k][k] = sd(k) / s),
        Model::Full => {
            (0..3).for_each(|k| m[k][k] = sd(k) / s);
            m[1][2] = sd(3) / s;
            m[2][1] = m[1][2];
            m[0][2] = sd(4) / s;
            m[2][0] = m[0][2];
            m[0][1] = sd(5) / s;
            m[1][0] = m[0][1];
        }
    }
    Ok((offset_u.map(|v| v * s), m))
}
