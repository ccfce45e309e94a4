//! The 2-D ellipse fit of the lab: map points that lie on an ellipse onto a circle of radius `R`.
//!
//! Every method produces the same description of the fitted ellipse,
//!
//! ```text
//! (p − c)ᵀ S (p − c) = R²,     corrected point  q = M · (p − c) = M · p + t,   |q| ≈ R,
//! ```
//!
//! with centre `c = (x0, y0)`, `MᵀM = S`, and `a`, `b` the ellipse's parameters in its principal
//! frame, `(x′/a)² + (y′/b)² = R²` (semi-axes `R·a` and `R·b`; `a` belongs to the axis at
//! `angle_deg` from x, chosen within ±45°, so for an axis-aligned ellipse `a` is along x).
//! Units: `x0`, `y0` are in input units, `a` and `b` in input units per unit of `R`, `M` in
//! units of `R` per input unit.
//!
//! * [`EllipseMethod::Lab`]: the lab's axis-aligned model
//!   `(x − x0)²/a² + (y − y0)²/b² = R²`, rearranged into the linear least-squares problem
//!   `x² = [x, −y², y, 1] · k`, so `k = [2x0, a²/b², 2y0·a²/b², a²R² − x0² − (a²/b²)·y0²]`,
//!   hence `x0 = k₁/2`, `y0 = k₃/(2k₂)`, `a² = (k₄ + x0² + k₂y0²)/R²`, `b = a/√k₂`, and the
//!   corrected points are `((x − x0)/a, (y − y0)/b)` (`M = diag(1/a, 1/b)`).
//! * [`EllipseMethod::General`]: a rotated ellipse from the full conic
//!   `A x² + B xy + C y² + D x + E y + F = 0`, fitted by the ellipse-specific direct least
//!   squares of Fitzgibbon, Pilu & Fisher (1999) (constraint `4AC − B² = 1`) in the numerically
//!   stable block form of Halíř & Flusser (1998), on centred and scaled points. `M` is the
//!   symmetric square root of `S`, so the corrected axes stay aligned with the sensor's.
//! * [`EllipseMethod::Course`]: the course's iterative method. Start from `M = I`, `t = 0`;
//!   each iteration projects the current corrected points radially onto the circle,
//!   `q̂ᵢ = R·qᵢ/|qᵢ|`, and solves the linear least-squares problem `[pᵢᵀ 1]·[Mᵀ; tᵀ] = q̂ᵢᵀ`
//!   for the affine map that best reaches them. `M` is then a general (not symmetric) matrix.

use nalgebra::{Matrix2, Matrix3, Matrix4, Vector3, Vector4};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::stats::{mean_std, MeanStd};
use crate::warning::Warning;

/// Which ellipse fit to run; see the module documentation for the mathematics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EllipseMethod {
    /// Axis-aligned linear least squares, `x² = [x, −y², y, 1]·k` (the lab's method).
    Lab,
    /// Rotated ellipse, ellipse-specific direct least squares on the full conic.
    General,
    /// The course's iterative radial-projection method, with this many iterations.
    Course {
        /// Number of projection / least-squares iterations (the course's `kstep`), at least 1.
        iterations: usize,
    },
}

impl EllipseMethod {
    /// The method's name on the command line and in JSON: `lab`, `general`, `course`.
    pub fn name(&self) -> &'static str {
        match self {
            EllipseMethod::Lab => "lab",
            EllipseMethod::General => "general",
            EllipseMethod::Course { .. } => "course",
        }
    }

    /// Number of free parameters the method fits (the minimum number of points).
    pub fn parameters(&self) -> usize {
        match self {
            EllipseMethod::Lab => 4,
            EllipseMethod::General => 5,
            EllipseMethod::Course { .. } => 6,
        }
    }
}

/// A fitted ellipse and its correction onto the circle of radius `radius`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EllipseFit {
    /// `lab`, `general` or `course`.
    pub method: &'static str,
    /// The method's coefficients: for `lab` the four `k` of `x² = [x, −y², y, 1]·k`; for
    /// `general` the conic `[A, B, C, D, E, F]` scaled so that its quadratic part is `S`
    /// (the conic is `(p − c)ᵀS(p − c) − R²`); `None` for `course`.
    pub k: Option<Vec<f64>>,
    /// Centre x, input units.
    pub x0: f64,
    /// Centre y, input units.
    pub y0: f64,
    /// Principal-frame parameter of the first axis: semi-axis `R·a` (input units).
    pub a: f64,
    /// Principal-frame parameter of the second axis: semi-axis `R·b` (input units).
    pub b: f64,
    /// Angle of the `a` axis from the x axis, degrees, in (−45°, 45°].
    pub angle_deg: f64,
    /// The circle radius `R` the points are mapped to.
    pub radius: f64,
    /// `M`, row-major: corrected `q = M·p + t`.
    pub matrix: [[f64; 2]; 2],
    /// `t = −M·c`, units of `R`.
    pub translation: [f64; 2],
    /// Iterations run (`course` only): as asked, or fewer when the iteration reached its
    /// fixed point first.
    pub iterations: Option<usize>,
    /// Points used.
    pub samples: usize,
    /// Norm `|p|` of the input points (mean, `N − 1` std), input units.
    pub norm_before: MeanStd,
    /// Norm `|q|` of the corrected points (mean, `N − 1` std), units of `R`.
    pub norm_after: MeanStd,
    /// How far around the ellipse the points go, degrees: 360 minus the widest angle between
    /// neighbouring directions (see [`coverage_deg`]), the smaller of the two views: from the
    /// centre of the points' least-squares circle, and of the corrected points from the fitted
    /// centre. A fit is refused below [`MIN_COVERAGE_DEG`]; below [`FULL_COVERAGE_DEG`] the
    /// ellipse is extrapolated over the gap and callers should warn.
    pub coverage_deg: f64,
}

/// Most iterations of the course method: each costs one pass over the points, and the
/// iteration reaches its fixed point long before (it stops there, see [`CONVERGED`]).
pub const MAX_COURSE_ITERATIONS: usize = 100_000;

/// The course iteration stops when no parameter changed by more than this fraction of the
/// largest one: a fixed point to rounding, so further iterations return the same numbers.
pub const CONVERGED: f64 = 1e-14;

/// Coverage below which [`fit_ellipse`] refuses: the points then lie in a half-plane through
/// the centre of their circle (an arc of at most half a turn), which many ellipses fit about
/// as well, so the one returned would be an accident of the noise.
pub const MIN_COVERAGE_DEG: f64 = 180.0;

/// Coverage below which the fitted ellipse is extrapolated over a gap of more than 90°.
pub const FULL_COVERAGE_DEG: f64 = 270.0;

/// The angular coverage of points (in the centred, scaled frame `us`): 360° minus the widest
/// gap between neighbouring directions seen from the centre of the algebraic least-squares
/// circle `x² + y² + D x + E y + F = 0` (Kåsa), centre `(−D/2, −E/2)`.
///
/// The circle is checked before any ellipse is fitted because it has three parameters and a
/// definite curvature: on an arc its centre lies on the concave side, where the arc subtends
/// about its own angle, while an ellipse fitted to a short noisy arc can shrink onto the
/// points and see them "all around" from inside. On an eccentric ellipse the circle's centre
/// can sit off the ellipse's, so after the fit [`fit_ellipse`] also measures the corrected
/// points from the fitted centre and keeps the smaller coverage. `None` when the circle is
/// undetermined.
pub fn coverage_deg(us: &[[f64; 2]]) -> Option<f64> {
    circle_centre(us).map(|c| directions_coverage(us, c))
}

fn circle_centre(us: &[[f64; 2]]) -> Option<[f64; 2]> {
    let mut ata = Matrix3::<f64>::zeros();
    let mut atb = Vector3::<f64>::zeros();
    for u in us {
        let h = Vector3::new(u[0], u[1], 1.0);
        ata += h * h.transpose();
        atb -= h * (u[0] * u[0] + u[1] * u[1]);
    }
    let sol = ata.lu().solve(&atb)?;
    let c = [-sol[0] / 2.0, -sol[1] / 2.0];
    (c[0].is_finite() && c[1].is_finite()).then_some(c)
}

/// 360° minus the widest gap between neighbouring directions of `us` seen from `c`.
fn directions_coverage(us: &[[f64; 2]], c: [f64; 2]) -> f64 {
    let mut ang: Vec<f64> = us
        .iter()
        .map(|p| [p[0] - c[0], p[1] - c[1]])
        .filter(|p| p[0] != 0.0 || p[1] != 0.0)
        .map(|p| p[1].atan2(p[0]).to_degrees())
        .collect();
    if ang.len() < 2 {
        return 0.0;
    }
    ang.sort_by(f64::total_cmp);
    let wrap = ang[0] + 360.0 - ang[ang.len() - 1];
    let gap = ang.windows(2).map(|w| w[1] - w[0]).fold(wrap, f64::max);
    360.0 - gap
}

fn too_little_coverage(coverage: f64, seen_from: &str) -> Error {
    Error::Degenerate(format!(
        "the points cover only {coverage:.0} degrees of a turn (seen from {seen_from}; {:.0} \
         degrees have no points): an arc this short fits many ellipses about as well, so the \
         centre and axes would be guesses; record points while turning the sensor through a \
         full circle in the plane",
        360.0 - coverage
    ))
}

impl EllipseFit {
    /// The verdicts on this fit: [`EllipseFit::radius_warning`], then a gap in the turn
    /// (points covering less than [`FULL_COVERAGE_DEG`]: the ellipse is extrapolated there).
    pub fn warnings(&self) -> Vec<Warning> {
        let mut out: Vec<Warning> = self.radius_warning().into_iter().collect();
        if self.coverage_deg < FULL_COVERAGE_DEG {
            out.push(Warning::ArcGap {
                coverage_deg: self.coverage_deg,
            });
        }
        out
    }

    /// The corrected radius varies by more than 20 % (std/mean): the points do not lie on one
    /// ellipse.
    pub fn radius_warning(&self) -> Option<Warning> {
        (self.norm_after.std > 0.2 * self.norm_after.mean).then(|| Warning::RadiusVaries {
            percent: 100.0 * self.norm_after.std / self.norm_after.mean,
        })
    }

    /// The corrected point `M·p + t` (norm ≈ `R` for a point on the ellipse).
    pub fn correct(&self, p: [f64; 2]) -> [f64; 2] {
        let m = &self.matrix;
        [
            m[0][0] * p[0] + m[0][1] * p[1] + self.translation[0],
            m[1][0] * p[0] + m[1][1] * p[1] + self.translation[1],
        ]
    }

    /// Every point corrected.
    pub fn correct_all(&self, points: &[[f64; 2]]) -> Vec<[f64; 2]> {
        points.iter().map(|p| self.correct(*p)).collect()
    }

    /// The fit as the plot module's ellipse `{p : |M (p − c)| = R}`, with the centre
    /// `c = −M⁻¹ t` (input units) that the correction `M·p + t = M (p − c)` maps to the origin.
    ///
    /// Errors: [`Error::Degenerate`] when `M` is singular (no such centre).
    pub fn shape(&self) -> Result<crate::plot::Ellipse2> {
        let m = &self.matrix;
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        if !(det.is_finite() && det.abs() > f64::EPSILON * (m[0][0].abs() + m[1][1].abs()).powi(2))
        {
            return Err(Error::Degenerate(format!(
                "the ellipse correction matrix is singular (det = {det:e}); refit with more points around the ellipse"
            )));
        }
        let t = self.translation;
        let center = [
            -(m[1][1] * t[0] - m[0][1] * t[1]) / det,
            -(-m[1][0] * t[0] + m[0][0] * t[1]) / det,
        ];
        Ok(crate::plot::Ellipse2 {
            center,
            matrix: *m,
            radius: self.radius,
        })
    }
}

/// Fits an ellipse to `points` (input units) and the map onto the circle of radius `radius`.
///
/// Errors: [`Error::Input`] for a radius that is not positive and finite, non-finite points,
/// or zero course iterations; [`Error::Degenerate`] when the points cannot determine the
/// ellipse (fewer than the method's parameters, all on a line, or lying on a hyperbola or
/// parabola rather than an ellipse), with what to record instead.
pub fn fit_ellipse(points: &[[f64; 2]], radius: f64, method: EllipseMethod) -> Result<EllipseFit> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(Error::Input(format!(
            "radius {radius} must be a positive, finite number"
        )));
    }
    if let EllipseMethod::Course { iterations } = method {
        if !(1..=MAX_COURSE_ITERATIONS).contains(&iterations) {
            return Err(Error::Input(format!(
                "--iterations {iterations}: the course method runs 1 to {MAX_COURSE_ITERATIONS} \
                 iterations (it stops early once converged, usually within a few hundred)"
            )));
        }
    }
    if let Some(i) = points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(Error::Input(format!(
            "point {} is not finite ({}, {})",
            i + 1,
            points[i][0],
            points[i][1]
        )));
    }
    if points.len() < method.parameters() {
        return Err(Error::Degenerate(format!(
            "{} points cannot determine the {} ellipse fit ({} parameters); record at least {} points around the whole ellipse",
            points.len(),
            method.name(),
            method.parameters(),
            method.parameters().max(20)
        )));
    }
    let frame = Frame::of(points)?;
    let us: Vec<[f64; 2]> = points.iter().map(|p| frame.to_unit(*p)).collect();
    let coverage = coverage_deg(&us).unwrap_or(0.0);
    if coverage < MIN_COVERAGE_DEG {
        return Err(too_little_coverage(
            coverage,
            "the centre of their best circle",
        ));
    }
    let (k, centre, s, matrix, iterations) = match method {
        EllipseMethod::Lab => {
            let (k, c, s) = lab(points, &frame, radius)?;
            let m = [[s[0][0].sqrt(), 0.0], [0.0, s[1][1].sqrt()]];
            (Some(k.to_vec()), c, s, m, None)
        }
        EllipseMethod::General => {
            let (c, s) = general(points, &frame, radius)?;
            let m = sym_sqrt(&s);
            let k = conic_of(c, &s, radius);
            (Some(k.to_vec()), c, s, m, None)
        }
        EllipseMethod::Course { iterations } => {
            let (m, t, run) = course(points, &frame, radius, iterations)?;
            let mm = Matrix2::new(m[0][0], m[0][1], m[1][0], m[1][1]);
            let inv = mm.try_inverse().ok_or_else(|| {
                Error::Degenerate(
                    "the course iteration collapsed onto a line; record points around the whole ellipse".into(),
                )
            })?;
            let c = inv * nalgebra::Vector2::new(-t[0], -t[1]);
            if !inside_bounds(points, [c[0], c[1]]) {
                return Err(Error::Degenerate(format!(
                    "the course method did not converge (its centre ({:.6}, {:.6}) lies outside the data): it starts from the identity and needs points that surround the origin, but these are offset from it by more than the ellipse's size; centre the data first, or use --method lab or general",
                    c[0], c[1]
                )));
            }
            let st = mm.transpose() * mm;
            let s = [[st[(0, 0)], st[(0, 1)]], [st[(1, 0)], st[(1, 1)]]];
            (None, [c[0], c[1]], s, m, Some(run))
        }
    };
    let (a, b, angle_deg) = principal(&s);
    let translation = [
        -(matrix[0][0] * centre[0] + matrix[0][1] * centre[1]),
        -(matrix[1][0] * centre[0] + matrix[1][1] * centre[1]),
    ];
    let mut fit = EllipseFit {
        method: method.name(),
        k,
        x0: centre[0],
        y0: centre[1],
        a,
        b,
        angle_deg,
        radius,
        matrix,
        translation,
        iterations,
        samples: points.len(),
        norm_before: mean_std(points.iter().map(|p| p[0].hypot(p[1]))),
        norm_after: MeanStd {
            mean: f64::NAN,
            std: f64::NAN,
        },
        coverage_deg: coverage,
    };
    let corrected = fit.correct_all(points);
    fit.norm_after = mean_std(corrected.iter().map(|q| q[0].hypot(q[1])));
    let around_fit = directions_coverage(&corrected, [0.0, 0.0]);
    if around_fit < MIN_COVERAGE_DEG {
        return Err(too_little_coverage(
            around_fit,
            "the fitted ellipse's centre",
        ));
    }
    fit.coverage_deg = coverage.min(around_fit);
    Ok(fit)
}

/// Centring and scaling of the points, for well-conditioned linear algebra at any input scale.
struct Frame {
    mean: [f64; 2],
    scale: f64,
}

impl Frame {
    fn of(points: &[[f64; 2]]) -> Result<Frame> {
        let n = points.len() as f64;
        let mean = [
            points.iter().map(|p| p[0]).sum::<f64>() / n,
            points.iter().map(|p| p[1]).sum::<f64>() / n,
        ];
        let ms = points
            .iter()
            .map(|p| (p[0] - mean[0]).powi(2) + (p[1] - mean[1]).powi(2))
            .sum::<f64>()
            / n;
        let scale = ms.sqrt();
        if scale == 0.0 || !scale.is_finite() {
            return Err(Error::Degenerate(
                "all points are the same: the input is constant; record points while turning the sensor through a full circle".into(),
            ));
        }
        let frame = Frame { mean, scale };
        // Collinearity: the 2×2 scatter of the normalised points has a vanishing eigenvalue.
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in points {
            let u = frame.to_unit(*p);
            sxx += u[0] * u[0];
            sxy += u[0] * u[1];
            syy += u[1] * u[1];
        }
        let (sxx, sxy, syy) = (sxx / n, sxy / n, syy / n);
        let det = sxx * syy - sxy * sxy;
        if det < 1e-10 {
            return Err(Error::Degenerate(
                "all points lie on a line, so no ellipse is determined; record points while turning the sensor through a full circle in the plane".into(),
            ));
        }
        Ok(frame)
    }

    fn to_unit(&self, p: [f64; 2]) -> [f64; 2] {
        [
            (p[0] - self.mean[0]) / self.scale,
            (p[1] - self.mean[1]) / self.scale,
        ]
    }
}

fn not_an_ellipse(what: &str) -> Error {
    Error::Degenerate(format!(
        "the points do not lie on an ellipse ({what}); record points around the whole ellipse, not just an arc"
    ))
}

/// `k`, the centre and `S` of the lab fit.
type LabSolution = ([f64; 4], [f64; 2], [[f64; 2]; 2]);

/// The lab's axis-aligned least squares. Returns `k`, the centre and `S = diag(1/a², 1/b²)`.
///
/// Solved on the centred, scaled points `u = (p − mean)/scale`: the model's function space
/// `{x², x, y², y, 1}` is closed under that change of variables, so the least-squares ellipse
/// is the same, and the 4×4 normal equations (one streaming pass) are well conditioned at
/// any input scale. `k` is then rebuilt in input coordinates from the geometry.
fn lab(points: &[[f64; 2]], frame: &Frame, radius: f64) -> Result<LabSolution> {
    let mut n = Matrix4::<f64>::zeros();
    let mut r = Vector4::<f64>::zeros();
    for p in points {
        let u = frame.to_unit(*p);
        let h = Vector4::new(u[0], -u[1] * u[1], u[1], 1.0);
        n += h * h.transpose();
        r += h * (u[0] * u[0]);
    }
    // Equilibrate so the rank test does not depend on the spread of each term.
    let d = Vector4::from_fn(|j, _| 1.0 / n[(j, j)].sqrt());
    let ns = Matrix4::from_fn(|i, j| n[(i, j)] * d[i] * d[j]);
    let eig = ns.symmetric_eigen().eigenvalues;
    if eig.min().is_nan() || eig.min() <= 1e-12 * eig.max() {
        return Err(Error::Degenerate(
            "the points do not determine x0, y0, a and b (too few distinct x or y values); record points around the whole ellipse".into(),
        ));
    }
    let chol = ns.cholesky().ok_or_else(|| {
        Error::Degenerate(
            "the points do not determine x0, y0, a and b; record points around the whole ellipse"
                .into(),
        )
    })?;
    let ks = chol.solve(&r.component_mul(&d));
    let ku = ks.component_mul(&d);
    let k2 = ku[1];
    if k2.is_nan() || k2 <= 0.0 {
        return Err(not_an_ellipse("the fitted a²/b² is not positive"));
    }
    let (x0u, y0u) = (ku[0] / 2.0, ku[2] / (2.0 * k2));
    let a2u = (ku[3] + x0u * x0u + k2 * y0u * y0u) / (radius * radius);
    if a2u.is_nan() || a2u <= 0.0 {
        return Err(not_an_ellipse("the fitted a² is not positive"));
    }
    let sc = frame.scale;
    let x0 = frame.mean[0] + sc * x0u;
    let y0 = frame.mean[1] + sc * y0u;
    let a2 = sc * sc * a2u;
    let b2 = a2 / k2;
    let k = [
        2.0 * x0,
        k2,
        2.0 * k2 * y0,
        a2 * radius * radius - x0 * x0 - k2 * y0 * y0,
    ];
    Ok((k, [x0, y0], [[1.0 / a2, 0.0], [0.0, 1.0 / b2]]))
}

/// Ellipse-specific direct least squares (Fitzgibbon et al., Halíř–Flusser form) on the
/// normalised points. Returns the centre and `S` in input coordinates.
fn general(points: &[[f64; 2]], frame: &Frame, radius: f64) -> Result<([f64; 2], [[f64; 2]; 2])> {
    // Scatter blocks: D1 = [u², uv, v²], D2 = [u, v, 1].
    let mut s1 = Matrix3::<f64>::zeros();
    let mut s2 = Matrix3::<f64>::zeros();
    let mut s3 = Matrix3::<f64>::zeros();
    for p in points {
        let u = frame.to_unit(*p);
        let d1 = Vector3::new(u[0] * u[0], u[0] * u[1], u[1] * u[1]);
        let d2 = Vector3::new(u[0], u[1], 1.0);
        s1 += d1 * d1.transpose();
        s2 += d1 * d2.transpose();
        s3 += d2 * d2.transpose();
    }
    let s3inv = s3
        .try_inverse()
        .ok_or_else(|| not_an_ellipse("the linear part is singular"))?;
    let t = -s3inv * s2.transpose();
    let m = s1 + s2 * t;
    // Premultiply by C1⁻¹, C1 = [[0,0,2],[0,−1,0],[2,0,0]].
    let e = Matrix3::new(
        m[(2, 0)] / 2.0,
        m[(2, 1)] / 2.0,
        m[(2, 2)] / 2.0,
        -m[(1, 0)],
        -m[(1, 1)],
        -m[(1, 2)],
        m[(0, 0)] / 2.0,
        m[(0, 1)] / 2.0,
        m[(0, 2)] / 2.0,
    );
    let mut best: Option<(f64, Vector3<f64>)> = None;
    for lambda in e.complex_eigenvalues().iter() {
        if lambda.im.abs() > 1e-9 * (1.0 + lambda.re.abs()) {
            continue;
        }
        let Some(v) = null_vector(&(e - Matrix3::identity() * lambda.re)) else {
            continue;
        };
        let cons = 4.0 * v[0] * v[2] - v[1] * v[1];
        if cons > 0.0 && best.as_ref().is_none_or(|(c, _)| cons > *c) {
            best = Some((cons, v));
        }
    }
    let (_, a1) = best.ok_or_else(|| not_an_ellipse("no ellipse-specific solution exists"))?;
    let a2 = t * a1;
    let (ca, cb, cc, cd, ce, cf) = (a1[0], a1[1], a1[2], a2[0], a2[1], a2[2]);
    // Centre: gradient of the conic vanishes.
    let q = Matrix2::new(2.0 * ca, cb, cb, 2.0 * cc);
    let qinv = q
        .try_inverse()
        .ok_or_else(|| not_an_ellipse("the conic has no centre"))?;
    let uc = qinv * nalgebra::Vector2::new(-cd, -ce);
    let f_at_centre = cf + (cd * uc[0] + ce * uc[1]) / 2.0;
    if f_at_centre == 0.0 || !f_at_centre.is_finite() {
        return Err(not_an_ellipse("the conic is degenerate"));
    }
    // (u − uc)ᵀ Q (u − uc) = −F(uc); scale to R² and map back: u = (p − mean)/scale.
    let g = radius * radius / (-f_at_centre) / (frame.scale * frame.scale);
    let s = [[ca * g, cb / 2.0 * g], [cb / 2.0 * g, cc * g]];
    if !(s[0][0] > 0.0 && s[0][0] * s[1][1] - s[0][1] * s[0][1] > 0.0) {
        return Err(not_an_ellipse("the fitted conic is not an ellipse"));
    }
    let c = [
        frame.mean[0] + frame.scale * uc[0],
        frame.mean[1] + frame.scale * uc[1],
    ];
    Ok((c, s))
}

/// A unit vector spanning the null space of a (numerically) rank-2 3×3 matrix.
fn null_vector(m: &Matrix3<f64>) -> Option<Vector3<f64>> {
    let r: [Vector3<f64>; 3] = [
        m.row(0).transpose(),
        m.row(1).transpose(),
        m.row(2).transpose(),
    ];
    let v = [r[0].cross(&r[1]), r[0].cross(&r[2]), r[1].cross(&r[2])]
        .into_iter()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))?;
    let n = v.norm();
    (n > 0.0 && n.is_finite()).then(|| v / n)
}

/// The course's iteration, run on normalised points and returned in input coordinates.
fn course(
    points: &[[f64; 2]],
    frame: &Frame,
    radius: f64,
    iterations: usize,
) -> Result<([[f64; 2]; 2], [f64; 2], usize)> {
    let us: Vec<[f64; 2]> = points.iter().map(|p| frame.to_unit(*p)).collect();
    let mut hth = Matrix3::<f64>::zeros();
    for u in &us {
        let h = Vector3::new(u[0], u[1], 1.0);
        hth += h * h.transpose();
    }
    let hinv = hth.try_inverse().ok_or_else(|| {
        Error::Degenerate("all points lie on a line; record points around the whole ellipse".into())
    })?;
    // In unit coordinates p = mean + scale·u, so the identity map p ↦ p is
    // u ↦ scale·I·u + mean.
    let (s, mu) = (frame.scale, frame.mean);
    let mut m = [[s, 0.0], [0.0, s]];
    let mut t = mu;
    let mut run = 0;
    for _ in 0..iterations {
        let mut htq = [[0.0; 2]; 3];
        for (i, u) in us.iter().enumerate() {
            let q = [
                m[0][0] * u[0] + m[0][1] * u[1] + t[0],
                m[1][0] * u[0] + m[1][1] * u[1] + t[1],
            ];
            let r = q[0].hypot(q[1]);
            if r == 0.0 || !r.is_finite() {
                return Err(Error::Degenerate(format!(
                    "point {} is corrected onto the circle's centre, so it has no radial direction; the data do not surround the centre",
                    i + 1
                )));
            }
            let target = [radius * q[0] / r, radius * q[1] / r];
            for (row, h) in [u[0], u[1], 1.0].into_iter().enumerate() {
                htq[row][0] += h * target[0];
                htq[row][1] += h * target[1];
            }
        }
        let mut p = [[0.0; 2]; 3];
        for (row, prow) in p.iter_mut().enumerate() {
            for (col, v) in prow.iter_mut().enumerate() {
                *v = (0..3).map(|j| hinv[(row, j)] * htq[j][col]).sum();
            }
        }
        // Rows of P are [Mᵀ; tᵀ].
        let (m_new, t_new) = ([[p[0][0], p[1][0]], [p[0][1], p[1][1]]], [p[2][0], p[2][1]]);
        let size = m_new
            .iter()
            .flatten()
            .chain(&t_new)
            .fold(0.0f64, |a, x| a.max(x.abs()));
        let change = m_new
            .iter()
            .flatten()
            .zip(m.iter().flatten())
            .chain(t_new.iter().zip(&t))
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        (m, t) = (m_new, t_new);
        run += 1;
        // A fixed point to rounding: more iterations would return the same numbers.
        if change <= CONVERGED * size {
            break;
        }
    }
    // Back to input coordinates: q = M·(p − mean)/scale + t.
    let mp = [[m[0][0] / s, m[0][1] / s], [m[1][0] / s, m[1][1] / s]];
    let tp = [
        t[0] - (mp[0][0] * mu[0] + mp[0][1] * mu[1]),
        t[1] - (mp[1][0] * mu[0] + mp[1][1] * mu[1]),
    ];
    if !mp.iter().flatten().chain(tp.iter()).all(|x| x.is_finite()) {
        return Err(Error::Degenerate(
            "the course iteration diverged; record points around the whole ellipse".into(),
        ));
    }
    Ok((mp, tp, run))
}

/// Whether `c` lies within the bounding box of the points.
fn inside_bounds(points: &[[f64; 2]], c: [f64; 2]) -> bool {
    (0..2).all(|i| {
        let lo = points.iter().map(|p| p[i]).fold(f64::INFINITY, f64::min);
        let hi = points
            .iter()
            .map(|p| p[i])
            .fold(f64::NEG_INFINITY, f64::max);
        c[i] >= lo && c[i] <= hi
    })
}

/// Symmetric positive-definite square root of a 2×2 matrix.
fn sym_sqrt(s: &[[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let eig = Matrix2::new(s[0][0], s[0][1], s[1][0], s[1][1]).symmetric_eigen();
    let d = Matrix2::from_diagonal(&eig.eigenvalues.map(f64::sqrt));
    let r = eig.eigenvectors * d * eig.eigenvectors.transpose();
    [[r[(0, 0)], r[(0, 1)]], [r[(1, 0)], r[(1, 1)]]]
}

/// `a`, `b` and the angle of the `a` axis (degrees, in (−45°, 45°]) of `(p−c)ᵀS(p−c) = R²`.
fn principal(s: &[[f64; 2]; 2]) -> (f64, f64, f64) {
    // Angle of the eigenvector of S: tan 2θ = 2 s01 / (s00 − s11).
    let theta = 0.5 * (2.0 * s[0][1]).atan2(s[0][0] - s[1][1]);
    let (c, sn) = (theta.cos(), theta.sin());
    let l1 = c * c * s[0][0] + 2.0 * c * sn * s[0][1] + sn * sn * s[1][1];
    let l2 = sn * sn * s[0][0] - 2.0 * c * sn * s[0][1] + c * c * s[1][1];
    let mut deg = theta.to_degrees();
    let (mut a, mut b) = (1.0 / l1.sqrt(), 1.0 / l2.sqrt());
    if deg <= -45.0 {
        deg += 90.0;
        std::mem::swap(&mut a, &mut b);
    } else if deg > 45.0 {
        deg -= 90.0;
        std::mem::swap(&mut a, &mut b);
    }
    (a, b, deg)
}

/// The conic `[A, B, C, D, E, F]` of `(p − c)ᵀS(p − c) − R² = 0`.
fn conic_of(c: [f64; 2], s: &[[f64; 2]; 2], radius: f64) -> [f64; 6] {
    let (x0, y0) = (c[0], c[1]);
    [
        s[0][0],
        2.0 * s[0][1],
        s[1][1],
        -2.0 * (s[0][0] * x0 + s[0][1] * y0),
        -2.0 * (s[0][1] * x0 + s[1][1] * y0),
        s[0][0] * x0 * x0 + 2.0 * s[0][1] * x0 * y0 + s[1][1] * y0 * y0 - radius * radius,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on `(p − c)ᵀS(p − c) = R²` for an ellipse with semi-axes `R·a`, `R·b`, the `a`
    /// axis at `angle` radians, centre `c`; `n` points at uneven angles.
    fn ellipse_points(c: [f64; 2], a: f64, b: f64, angle: f64, r: f64, n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let t = 2.0 * std::f64::consts::PI * (i as f64 + 0.3 * (i as f64).sin()) / n as f64;
                let (u, v) = (r * a * t.cos(), r * b * t.sin());
                [
                    c[0] + angle.cos() * u - angle.sin() * v,
                    c[1] + angle.sin() * u + angle.cos() * v,
                ]
            })
            .collect()
    }

    fn close(x: f64, y: f64, tol: f64, what: &str) {
        assert!((x - y).abs() <= tol, "{what}: {x} vs {y}");
    }

    /// Points on one ellipse over a full turn give no warning; over 3/4 of a turn, the
    /// gap; scattered points, the radius that varies.
    #[test]
    fn warnings_judge_the_turn_and_the_spread() {
        let full = ellipse_points([1.0, 2.0], 1.3, 0.8, 0.0, 5.0, 120);
        let fit = fit_ellipse(&full, 1.0, EllipseMethod::General).unwrap();
        assert!(fit.warnings().is_empty(), "{:?}", fit.warnings());
        let arc: Vec<[f64; 2]> = full[..80].to_vec();
        let fit = fit_ellipse(&arc, 1.0, EllipseMethod::General).unwrap();
        assert!(
            matches!(fit.warnings()[..], [Warning::ArcGap { coverage_deg }] if coverage_deg < 270.0),
            "{:?}",
            fit.warnings()
        );
        let mut rng = crate::sim::rng::SimRng::new(5);
        let blob: Vec<[f64; 2]> = (0..200)
            .map(|_| {
                let g = rng.gaussian3();
                [g[0], g[1]]
            })
            .collect();
        let fit = fit_ellipse(&blob, 1.0, EllipseMethod::General).unwrap();
        let w = fit
            .radius_warning()
            .expect("scattered points vary in radius");
        assert!(matches!(w, Warning::RadiusVaries { percent } if percent > 20.0));
        assert_eq!(fit.warnings()[0], w);
    }

    #[test]
    fn shape_recovers_the_centre_and_maps_points_to_the_radius() {
        let c = [12.5, -7.25];
        let pts = ellipse_points(c, 1.3, 0.8, 0.4, 47.6, 90);
        for method in [EllipseMethod::General, EllipseMethod::Lab] {
            let pts = if matches!(method, EllipseMethod::Lab) {
                ellipse_points(c, 1.3, 0.8, 0.0, 47.6, 90)
            } else {
                pts.clone()
            };
            let fit = fit_ellipse(&pts, 47.6, method).unwrap();
            let shape = fit.shape().unwrap();
            close(shape.center[0], c[0], 1e-6, "centre x");
            close(shape.center[1], c[1], 1e-6, "centre y");
            for p in &pts {
                let d = [p[0] - shape.center[0], p[1] - shape.center[1]];
                let m = shape.matrix;
                let v = [
                    m[0][0] * d[0] + m[0][1] * d[1],
                    m[1][0] * d[0] + m[1][1] * d[1],
                ];
                close(v[0].hypot(v[1]), 47.6, 1e-6, "|M (p - c)|");
            }
        }
    }

    #[test]
    fn exact_axis_aligned_ellipse_all_methods() {
        let pts = ellipse_points([0.4, -0.3], 1.1, 2.1, 0.0, 1.0, 40);
        for method in [
            EllipseMethod::Lab,
            EllipseMethod::General,
            EllipseMethod::Course { iterations: 400 },
        ] {
            let f = fit_ellipse(&pts, 1.0, method).unwrap();
            let tol = if method == EllipseMethod::Lab || method == EllipseMethod::General {
                1e-9
            } else {
                1e-6
            };
            let name = method.name();
            close(f.x0, 0.4, tol, name);
            close(f.y0, -0.3, tol, name);
            close(f.a, 1.1, tol, name);
            close(f.b, 2.1, tol, name);
            close(f.norm_after.mean, 1.0, tol, name);
            assert!(f.norm_after.std < tol, "{name}: {}", f.norm_after.std);
        }
        // The lab's k follows from the parameters in closed form.
        let f = fit_ellipse(&pts, 1.0, EllipseMethod::Lab).unwrap();
        let k2 = (1.1f64 / 2.1).powi(2);
        let expect = [0.8, k2, -0.6 * k2, 1.1 * 1.1 - 0.16 - k2 * 0.09];
        for (got, want) in f.k.unwrap().iter().zip(expect) {
            close(*got, want, 1e-9, "k");
        }
    }

    #[test]
    fn raw_count_scale_is_handled() {
        // Magnetometer counts: centre far from the origin, axes of hundreds of LSB.
        let pts = ellipse_points([5000.0, -3000.0], 800.0, 600.0, 0.0, 1.0, 50);
        for method in [EllipseMethod::Lab, EllipseMethod::General] {
            let f = fit_ellipse(&pts, 1.0, method).unwrap();
            let tol = 1e-6 * 5000.0;
            close(f.x0, 5000.0, tol, method.name());
            close(f.y0, -3000.0, tol, method.name());
            close(f.a, 800.0, tol, method.name());
            close(f.b, 600.0, tol, method.name());
        }
        // The course iteration starts from the identity: with the data this far from the
        // origin every point projects onto nearly the same spot and the iteration collapses.
        let e = fit_ellipse(&pts, 1.0, EllipseMethod::Course { iterations: 50 }).unwrap_err();
        assert!(matches!(e, Error::Degenerate(_)));
        assert!(e.to_string().contains("did not converge"), "{e}");
        // Centred, the same ellipse is recovered by it.
        let centred: Vec<[f64; 2]> = pts.iter().map(|p| [p[0] - 5000.0, p[1] + 3000.0]).collect();
        let f = fit_ellipse(&centred, 1.0, EllipseMethod::Course { iterations: 500 }).unwrap();
        close(f.a, 800.0, 1e-3, "course a");
        close(f.b, 600.0, 1e-3, "course b");
    }

    #[test]
    fn rotated_ellipse_general_and_course_recover_it() {
        let angle = 30f64.to_radians();
        let r = 2.5;
        let pts = ellipse_points([120.0, -40.0], 300.0, 180.0, angle, r, 60);
        let g = fit_ellipse(&pts, r, EllipseMethod::General).unwrap();
        close(g.x0, 120.0, 1e-7, "x0");
        close(g.y0, -40.0, 1e-7, "y0");
        close(g.a, 300.0, 1e-7, "a");
        close(g.b, 180.0, 1e-7, "b");
        close(g.angle_deg, 30.0, 1e-8, "angle");
        assert!(g.norm_after.std < 1e-9);
        // The symmetric correction keeps the frame: corrected points are a scaled rotation-free
        // image, so the point at the end of the a axis maps onto that axis's direction.
        let tip = [
            120.0 + r * 300.0 * angle.cos(),
            -40.0 + r * 300.0 * angle.sin(),
        ];
        let q = g.correct(tip);
        close(q[0], r * angle.cos(), 1e-9, "qx");
        close(q[1], r * angle.sin(), 1e-9, "qy");
        // Conic coefficients vanish on the ellipse.
        let k = g.k.unwrap();
        for p in &pts {
            let v = k[0] * p[0] * p[0]
                + k[1] * p[0] * p[1]
                + k[2] * p[1] * p[1]
                + k[3] * p[0]
                + k[4] * p[1]
                + k[5];
            assert!(v.abs() < 1e-8, "{v}");
        }

        let c = fit_ellipse(&pts, r, EllipseMethod::Course { iterations: 500 }).unwrap();
        close(c.x0, 120.0, 1e-4, "course x0");
        close(c.a, 300.0, 1e-4, "course a");
        close(c.b, 180.0, 1e-4, "course b");
        close(c.angle_deg, 30.0, 1e-5, "course angle");
        // The lab's axis-aligned model cannot represent the rotation: it leaves a residual.
        let l = fit_ellipse(&pts, r, EllipseMethod::Lab).unwrap();
        assert!(l.norm_after.std > 1e-3, "{}", l.norm_after.std);
    }

    #[test]
    fn noisy_ellipse_within_noise() {
        // Deterministic pseudo-noise of amplitude 0.01 on a unit-scale ellipse.
        let mut pts = ellipse_points([0.2, 0.1], 1.3, 0.8, 0.4, 1.0, 400);
        for (i, p) in pts.iter_mut().enumerate() {
            p[0] += 0.01 * ((i as f64) * 12.9898).sin();
            p[1] += 0.01 * ((i as f64) * 78.233).sin();
        }
        let g = fit_ellipse(&pts, 1.0, EllipseMethod::General).unwrap();
        close(g.x0, 0.2, 3e-3, "x0");
        close(g.y0, 0.1, 3e-3, "y0");
        close(g.a, 1.3, 1e-2, "a");
        close(g.b, 0.8, 1e-2, "b");
        close(g.angle_deg, 0.4f64.to_degrees(), 1.0, "angle");
    }

    #[test]
    fn degenerate_inputs_are_refused() {
        let line: Vec<[f64; 2]> = (0..20).map(|i| [i as f64, 2.0 * i as f64 + 1.0]).collect();
        for m in [
            EllipseMethod::Lab,
            EllipseMethod::General,
            EllipseMethod::Course { iterations: 5 },
        ] {
            let e = fit_ellipse(&line, 1.0, m).unwrap_err();
            assert!(matches!(e, Error::Degenerate(_)), "{m:?}");
            assert!(e.to_string().contains("line"), "{e}");
            let e = fit_ellipse(&[[1.0, 2.0]; 30], 1.0, m).unwrap_err();
            assert!(e.to_string().contains("constant"), "{e}");
            let e = fit_ellipse(&line[..3], 1.0, m).unwrap_err();
            assert!(e.to_string().contains("3 points"), "{e}");
        }
        // A hyperbola x² − y² = 1 is not an ellipse.
        let hyp: Vec<[f64; 2]> = (0..30)
            .map(|i| {
                let t = (i as f64 - 15.0) / 10.0;
                [if i % 2 == 0 { t.cosh() } else { -t.cosh() }, t.sinh()]
            })
            .collect();
        let e = fit_ellipse(&hyp, 1.0, EllipseMethod::Lab).unwrap_err();
        assert!(e.to_string().contains("not lie on an ellipse"), "{e}");
        // The ellipse-specific fit always returns an ellipse, by construction; on a
        // hyperbola its residual shows that it does not fit.
        let g = fit_ellipse(&hyp, 1.0, EllipseMethod::General).unwrap();
        assert!(
            g.norm_after.std / g.norm_after.mean > 0.2,
            "{:?}",
            g.norm_after
        );
        assert!(matches!(
            fit_ellipse(&line, 0.0, EllipseMethod::Lab),
            Err(Error::Input(_))
        ));
        assert!(matches!(
            fit_ellipse(&line, 1.0, EllipseMethod::Course { iterations: 0 }),
            Err(Error::Input(_))
        ));
    }
}
