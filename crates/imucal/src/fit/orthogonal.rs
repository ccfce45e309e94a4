//! The orthogonal distance of a sample to an ellipsoid, its gradient, and the normal equations
//! of the maximum-likelihood fit, in one pass.
//!
//! **Model.** Sample `i` is a point of the ellipsoid plus isotropic Gaussian noise on the raw
//! vector: `xᵢ = b + a⁻¹ uᵢ + eᵢ`, `|uᵢ| = 1`, `eᵢ ~ N(0, σ² I)`, with the direction `uᵢ` of
//! every sample unknown (a nuisance parameter). The likelihood is maximal where
//! `Σ |xᵢ − pᵢ|²` is least over the parameters and the foot points `pᵢ` on the ellipsoid
//! `|a(p − b)| = 1`; for given parameters each foot point is the point of the ellipsoid nearest
//! to its sample, so the fit minimises `Σ dᵢ²`, `dᵢ` the signed orthogonal distance (positive
//! outside).
//!
//! **Foot point.** With `a = Q diag(1/e) Qᵀ` (semi-axes `e`) and `y = Qᵀ(x − b)`, the nearest
//! point is `zₖ = eₖ² yₖ / (eₖ² + t)` for the root `t > −min eₖ²` of
//! `Σ (eₖ yₖ / (eₖ² + t))² = 1`, solved by a bracketed Newton iteration on
//! `ψ(t) = (Σ …)^(−½) − 1` (linear in `t` for a sphere, so one step from a good start). Then
//! `x − p = t·n̄` with `n̄ = Q (z/e²)` the (unnormalised) outward normal, `d = t |n̄|`.
//!
//! **Gradient (variable projection).** The foot points are eliminated inside every evaluation:
//! at the nearest point the residual is normal to the surface, so to first order only the
//! normal displacement of the surface changes `d` (the tangential freedom of `pᵢ` is projected
//! out, Kaufman's variable projection). With `u = a(p − b)` the direction, `q = p − b` and
//! `m = |a²q|`: `∂d/∂a_kk = u_k q_k / m`, `∂d/∂a_kl = (u_k q_l + u_l q_k)/m` for an
//! off-diagonal entry, `∂d/∂b = −n̂`. One evaluation is `O(N)`: a 3-vector foot point per
//! sample and a `p × p` accumulation, no `N × N` matrix.
//!
//! **Information.** The same rows give the Fisher information of the parameters with the
//! directions eliminated, `I = Σ gᵢgᵢᵀ / σ²` (the Schur complement of the direction blocks:
//! the residual's Jacobian `J_θ` projected on the normal `n̂ᵢ`, since the directions move `pᵢ`
//! in the tangent plane only); its inverse at the true parameters and directions is the
//! Cramér–Rao bound ([`super::ellipsoid::crlb`]).
//!
//! Coordinates are those of the solvers (see [`super::radial`]): `u = (x − o)/s`, `θ` from
//! [`super::radial::pack`].

use nalgebra::{Matrix3, SymmetricEigen};

use super::ellipsoid::Model;
use super::lm::Normal;
use super::parallel::par_sum;
use super::radial::unpack;
use crate::core::mat3::{self, Mat3, Vec3};

/// The loss applied to each orthogonal distance `d` (frame units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Loss {
    /// `d²`: the maximum-likelihood fit under Gaussian noise.
    Squares,
    /// Huber's loss with threshold `c`: `d²` inside, `2c|d| − c²` outside.
    Huber(f64),
    /// Cauchy's loss with scale `c`: `c² ln(1 + d²/c²)`.
    Cauchy(f64),
}

impl Loss {
    /// The IRLS weight `ρ'(d)/d` (1 for least squares).
    pub(crate) fn weight(self, d: f64) -> f64 {
        self.eval(d).1
    }

    /// `2ρ(d)` (so that `Squares` gives `d²`) and the IRLS weight `ρ'(d)/d`.
    #[inline(always)]
    fn eval(self, d: f64) -> (f64, f64) {
        match self {
            Loss::Squares => (d * d, 1.0),
            Loss::Huber(c) => {
                let ad = d.abs();
                if ad <= c {
                    (d * d, 1.0)
                } else {
                    (2.0 * c * ad - c * c, c / ad)
                }
            }
            Loss::Cauchy(c) => {
                let s = d * d / (c * c);
                (c * c * s.ln_1p(), 1.0 / (1.0 + s))
            }
        }
    }
}

/// An ellipsoid `|a(u − b)| = 1` ready for foot-point computations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shape {
    /// Principal axes (columns), frame coordinates.
    q: Mat3,
    /// Semi-axes `eₖ = 1/λₖ(a)`.
    e: Vec3,
    /// `eₖ²`.
    e2: Vec3,
    /// `1/eₖ = λₖ(a)` and `1/eₖ²` (the per-sample passes multiply instead of dividing).
    inv_e: Vec3,
    inv_e2: Vec3,
    /// The centre, frame coordinates.
    b: Vec3,
}

impl Shape {
    /// The shape of the symmetric `a` and centre `b`; `None` unless `a` is positive definite.
    pub(crate) fn new(a: &Mat3, b: Vec3) -> Option<Shape> {
        let m = Matrix3::from_fn(|i, j| 0.5 * (a[i][j] + a[j][i]));
        let eig = SymmetricEigen::new(m);
        let l = eig.eigenvalues;
        if !(l.iter().all(|v| v.is_finite() && *v > 0.0)) {
            return None;
        }
        let v = eig.eigenvectors;
        let e = [1.0 / l[0], 1.0 / l[1], 1.0 / l[2]];
        Some(Shape {
            q: [0, 1, 2].map(|i| [0, 1, 2].map(|j| v[(i, j)])),
            e,
            e2: e.map(|v| v * v),
            inv_e: [l[0], l[1], l[2]],
            inv_e2: [l[0] * l[0], l[1] * l[1], l[2] * l[2]],
            b,
        })
    }
}

/// The nearest point of the ellipsoid to `x` (frame coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Foot {
    /// Signed orthogonal distance (positive outside).
    pub d: f64,
    /// The direction `u = a(p − b)`, a unit vector (frame coordinates).
    pub u: Vec3,
    /// `q = p − b`.
    pub q: Vec3,
    /// The outward unit normal at `p`.
    pub n: Vec3,
    /// `|a² q|`, the gradient norm of `|a(p − b)|` at `p`.
    pub m: f64,
    /// The mean curvature of the ellipsoid at `p` (1/frame units).
    pub h: f64,
}

/// The foot point of `x` on `shape`.
#[inline]
pub(crate) fn foot(shape: &Shape, x: Vec3) -> Foot {
    let e = shape.e;
    let qm = &shape.q;
    let dx = mat3::sub(x, shape.b);
    // y = Qᵀ dx.
    let y = [0, 1, 2].map(|k| qm[0][k] * dx[0] + qm[1][k] * dx[1] + qm[2][k] * dx[2]);
    let (e2, inv_e, dd) = (shape.e2, shape.inv_e, shape.inv_e2);
    let t = root(shape, y);
    let den = [e2[0] + t, e2[1] + t, e2[2] + t];
    let (z, np) = if den.iter().all(|v| *v > 0.0) && t.is_finite() {
        let np = [y[0] / den[0], y[1] / den[1], y[2] / den[2]];
        ([e2[0] * np[0], e2[1] * np[1], e2[2] * np[2]], np)
    } else {
        // The centre itself (or no finite root): the end of the shortest semi-axis.
        let k = (0..3).min_by(|i, j| e[*i].total_cmp(&e[*j])).unwrap_or(0);
        let mut z = [0.0; 3];
        z[k] = e[k];
        let mut np = [0.0; 3];
        np[k] = 1.0 / e[k];
        (z, np)
    };
    let m2 = np[0] * np[0] + np[1] * np[1] + np[2] * np[2];
    let m = m2.sqrt();
    // Mean curvature of Σ zₖ²/eₖ² = 1 at z: with g = z/e², D = diag(1/e²),
    // H = (|g|² tr D − gᵀDg) / (2|g|³).
    let gdg = dd[0] * np[0] * np[0] + dd[1] * np[1] * np[1] + dd[2] * np[2] * np[2];
    let h = (m2 * (dd[0] + dd[1] + dd[2]) - gdg) / (2.0 * m2 * m);
    let up = [z[0] * inv_e[0], z[1] * inv_e[1], z[2] * inv_e[2]];
    let rot = |v: Vec3| mat3::mul_vec(qm, v);
    let d = if den.iter().all(|v| *v > 0.0) && t.is_finite() {
        t * m
    } else {
        -mat3::norm(mat3::sub(y, z))
    };
    Foot {
        d,
        u: rot(up),
        q: rot(z),
        n: rot(np.map(|v| v * (1.0 / m))),
        m,
        h,
    }
}

/// The root `t` of `Σ (eₖ yₖ/(eₖ² + t))² = 1` (NaN for `y = 0`).
#[inline]
fn root(shape: &Shape, y: Vec3) -> f64 {
    let (e, e2, inv_e, inv_e2) = (shape.e, shape.e2, shape.inv_e, shape.inv_e2);
    let ny = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt();
    if ny == 0.0 || !ny.is_finite() {
        return f64::NAN;
    }
    if e[0] == e[1] && e[1] == e[2] {
        // A sphere: e|y|/(e² + t) = 1.
        return e[0] * ny - e2[0];
    }
    let (emin2, emax) = (e2[0].min(e2[1]).min(e2[2]), e[0].max(e[1]).max(e[2]));
    // Bracket: at lo one term alone is 1 (the sum ≥ 1), at hi every denominator is at least
    // e_max·|y| (the sum ≤ 1).
    let mut lo = (0..3)
        .map(|k| e[k] * y[k].abs() - e2[k])
        .fold(f64::NEG_INFINITY, f64::max);
    let mut hi = emax * ny - emin2;
    // Start from the first-order (gradient-weighted) estimate: exact for a sphere.
    let ye = [y[0] * inv_e[0], y[1] * inv_e[1], y[2] * inv_e[2]];
    let rho = (ye[0] * ye[0] + ye[1] * ye[1] + ye[2] * ye[2]).sqrt();
    let ye2 = [y[0] * inv_e2[0], y[1] * inv_e2[1], y[2] * inv_e2[2]];
    let g2 = ye2[0] * ye2[0] + ye2[1] * ye2[1] + ye2[2] * ye2[2];
    let mut t = (rho - 1.0) * rho * rho / g2;
    // The start may be the upper end itself (a sphere, whose start is the root).
    if !(t > lo && t <= hi) {
        t = 0.5 * (lo + hi);
    }
    for _ in 0..60 {
        let r = [1.0 / (e2[0] + t), 1.0 / (e2[1] + t), 1.0 / (e2[2] + t)];
        let c = [e[0] * y[0] * r[0], e[1] * y[1] * r[1], e[2] * y[2] * r[2]];
        let c2 = [c[0] * c[0], c[1] * c[1], c[2] * c[2]];
        let s = c2[0] + c2[1] + c2[2];
        let s3 = c2[0] * r[0] + c2[1] * r[1] + c2[2] * r[2];
        let inv = 1.0 / s.sqrt();
        let psi = inv - 1.0;
        if psi < 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        // ψ' = s^(−3/2) Σ cₖ²/(eₖ² + t).
        let step = psi / (inv * inv * inv * s3);
        // Converged when the Newton step is below the rounding of t (tested before the
        // bracket: at the root, rounding can put t − step on a bracket end, and bisecting
        // there would throw the iteration away from the root).
        if step.abs() <= 1e-14 * (1.0 + t.abs()) || hi - lo <= 1e-15 * (1.0 + t.abs()) {
            return t - step;
        }
        let mut next = t - step;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        t = next;
    }
    t
}

/// The distance of `x` and its gradient with respect to `θ` (`P` = 4, 6 or 9 parameters).
#[inline(always)]
pub(crate) fn row<const P: usize>(shape: &Shape, x: Vec3) -> (f64, [f64; P]) {
    let f = foot(shape, x);
    (f.d, gradient::<P>(f.u, f.q, f.n, f.m))
}

/// `∂d/∂θ` at a foot point with direction `u`, `q = p − b`, outward unit normal `n` and
/// `m = |a²q|` (`P` = 4, 6 or 9 parameters).
#[inline(always)]
pub(crate) fn gradient<const P: usize>(u: Vec3, q: Vec3, n: Vec3, m: f64) -> [f64; P] {
    let im = 1.0 / m;
    let mut j = [0.0; P];
    match P {
        4 => j[0] = mat3::dot(u, q) * im,
        6 => {
            for k in 0..3 {
                j[k] = u[k] * q[k] * im;
            }
        }
        _ => {
            for k in 0..3 {
                j[k] = u[k] * q[k] * im;
            }
            j[3] = (u[1] * q[2] + u[2] * q[1]) * im;
            j[4] = (u[0] * q[2] + u[2] * q[0]) * im;
            j[5] = (u[0] * q[1] + u[1] * q[0]) * im;
        }
    }
    for k in 0..3 {
        j[P - 3 + k] = -n[k];
    }
    j
}

/// Weighted `JᵀJ` (upper triangle), `Jᵀr`, loss and `Σ d` over part of the samples.
#[derive(Clone, Copy)]
struct Sums<const P: usize> {
    jtj: [[f64; P]; P],
    jtr: [f64; P],
    cost: f64,
    sum: f64,
}

impl<const P: usize> Sums<P> {
    fn zero() -> Self {
        Sums {
            jtj: [[0.0; P]; P],
            jtr: [0.0; P],
            cost: 0.0,
            sum: 0.0,
        }
    }

    /// Adds the sample of distance `d` and gradient `j`.
    #[inline(always)]
    fn push(&mut self, loss: Loss, d: f64, j: &[f64; P]) {
        let (c, w) = loss.eval(d);
        self.cost += c;
        self.sum += d;
        for p in 0..P {
            let wj = w * j[p];
            self.jtr[p] += wj * d;
            for (acc, jq) in self.jtj[p][p..].iter_mut().zip(&j[p..]) {
                *acc += wj * jq;
            }
        }
    }

    fn add(mut self, o: Self) -> Self {
        for p in 0..P {
            self.jtr[p] += o.jtr[p];
            for q in p..P {
                self.jtj[p][q] += o.jtj[p][q];
            }
        }
        self.cost += o.cost;
        self.sum += o.sum;
        self
    }

    fn normal(self) -> Normal {
        let mut jtj = nalgebra::DMatrix::zeros(P, P);
        for p in 0..P {
            for q in p..P {
                jtj[(p, q)] = self.jtj[p][q];
                jtj[(q, p)] = self.jtj[p][q];
            }
        }
        Normal {
            jtj,
            jtr: nalgebra::DVector::from_column_slice(&self.jtr),
            cost: self.cost,
            sum: self.sum,
        }
    }
}

fn sums<const P: usize>(
    shape: &Shape,
    inv_s: f64,
    origin: Vec3,
    xs: &[Vec3],
    loss: Loss,
) -> Sums<P> {
    let mut s = Sums::<P>::zero();
    for x in xs {
        let u = mat3::scale(mat3::sub(*x, origin), inv_s);
        let (d, j) = row::<P>(shape, u);
        s.push(loss, d, &j);
    }
    s
}

/// The normal equations of `Σ 2ρ(dᵢ)` at `θ` (frame `origin`, `scale`), on every core:
/// `JᵀWJ`, `JᵀWd` with the IRLS weights `W` of `loss`, the loss as `cost` and `Σ d` as `sum`
/// (frame units). A `θ` whose matrix is not positive definite has an infinite cost.
pub(crate) fn normal(
    model: Model,
    samples: &[Vec3],
    origin: Vec3,
    scale: f64,
    theta: &[f64],
    loss: Loss,
) -> Normal {
    let (a, b) = unpack(model, theta);
    let p = model.params();
    let Some(shape) = Shape::new(&a, b) else {
        return Normal {
            jtj: nalgebra::DMatrix::zeros(p, p),
            jtr: nalgebra::DVector::zeros(p),
            cost: f64::INFINITY,
            sum: f64::NAN,
        };
    };
    let inv_s = 1.0 / scale;
    match model {
        Model::Sphere => par_sum(
            samples,
            |c| sums::<4>(&shape, inv_s, origin, c, loss),
            Sums::add,
        )
        .normal(),
        Model::Diag => par_sum(
            samples,
            |c| sums::<6>(&shape, inv_s, origin, c, loss),
            Sums::add,
        )
        .normal(),
        Model::Full => par_sum(
            samples,
            |c| sums::<9>(&shape, inv_s, origin, c, loss),
            Sums::add,
        )
        .normal(),
    }
}

/// What one pass at the solution tells: every sample's signed orthogonal distance (input
/// units, in order), the radial residuals' sums `(Σ r, Σ r²)` with `r = |a(x − b)| − 1`, which
/// equal-area regions of the sphere of directions hold a sample
/// ([`super::coverage::region`]), and, when asked for, the normal equations at the same
/// foot points (as [`normal`] gives them).
pub(crate) struct Summary {
    pub d: Vec<f64>,
    pub radial: (f64, f64),
    pub occupied: Vec<bool>,
    pub normal: Option<Normal>,
}

/// One part's share of a [`Summary`].
struct Part<const P: usize> {
    d: Vec<f64>,
    radial: (f64, f64),
    occupied: Vec<bool>,
    sums: Option<Sums<P>>,
}

impl<const P: usize> Part<P> {
    fn add(mut self, o: Self) -> Self {
        self.d.extend(o.d);
        self.radial = (self.radial.0 + o.radial.0, self.radial.1 + o.radial.1);
        for (a, b) in self.occupied.iter_mut().zip(&o.occupied) {
            *a |= *b;
        }
        self.sums = match (self.sums, o.sums) {
            (Some(x), Some(y)) => Some(x.add(y)),
            _ => None,
        };
        self
    }
}

/// The [`Summary`] of `samples` at `θ` (frame `origin`, `scale`), with the normal equations
/// of `loss` when `normal` is given; `None` unless the matrix is positive definite.
pub(crate) fn summary(
    model: Model,
    samples: &[Vec3],
    origin: Vec3,
    scale: f64,
    theta: &[f64],
    normal: Option<Loss>,
) -> Option<Summary> {
    fn pass<const P: usize>(
        sh: &Shape,
        a: &Mat3,
        samples: &[Vec3],
        origin: Vec3,
        scale: f64,
        loss: Option<Loss>,
    ) -> Summary {
        let inv_s = 1.0 / scale;
        let b = sh.b;
        let part = par_sum(
            samples,
            |xs| {
                let mut out = Part::<P> {
                    d: Vec::with_capacity(xs.len()),
                    radial: (0.0, 0.0),
                    occupied: vec![false; super::coverage::REGIONS],
                    sums: loss.map(|_| Sums::zero()),
                };
                for x in xs {
                    let u = mat3::scale(mat3::sub(*x, origin), inv_s);
                    let f = foot(sh, u);
                    out.d.push(scale * f.d);
                    // The direction of the sample itself (not of its foot point): a(u − b),
                    // the calibrated vector's direction.
                    let v = mat3::mul_vec(a, mat3::sub(u, b));
                    let r = mat3::norm(v) - 1.0;
                    out.radial.0 += r;
                    out.radial.1 += r * r;
                    out.occupied[super::coverage::region(v)] = true;
                    if let (Some(s), Some(loss)) = (out.sums.as_mut(), loss) {
                        s.push(loss, f.d, &gradient::<P>(f.u, f.q, f.n, f.m));
                    }
                }
                out
            },
            Part::add,
        );
        Summary {
            d: part.d,
            radial: part.radial,
            occupied: part.occupied,
            normal: part.sums.map(Sums::normal),
        }
    }
    let (a, b) = unpack(model, theta);
    let sh = Shape::new(&a, b)?;
    Some(match model {
        Model::Sphere => pass::<4>(&sh, &a, samples, origin, scale, normal),
        Model::Diag => pass::<6>(&sh, &a, samples, origin, scale, normal),
        Model::Full => pass::<9>(&sh, &a, samples, origin, scale, normal),
    })
}

/// `Σ wᵢ hᵢ gᵢ`: the gradient rows weighted by the mean curvature `hᵢ` at each foot point
/// (and the loss's IRLS weight), frame units. The noise pushes samples outwards on average by
/// `σ² hᵢ`, which is the second-order bias of the orthogonal fit; `σ² (JᵀWJ)⁻¹ Σ wᵢhᵢgᵢ` is
/// the Gauss–Newton step that removes it.
pub(crate) fn curvature_gradient(
    model: Model,
    samples: &[Vec3],
    origin: Vec3,
    scale: f64,
    theta: &[f64],
    loss: Loss,
) -> Vec<f64> {
    fn part<const P: usize>(sh: &Shape, inv_s: f64, o: Vec3, xs: &[Vec3], loss: Loss) -> Vec<f64> {
        let mut acc = [0.0; P];
        for x in xs {
            let f = foot(sh, mat3::scale(mat3::sub(*x, o), inv_s));
            let w = loss.eval(f.d).1 * f.h;
            let g = gradient::<P>(f.u, f.q, f.n, f.m);
            for k in 0..P {
                acc[k] += w * g[k];
            }
        }
        acc.to_vec()
    }
    let (a, b) = unpack(model, theta);
    let Some(sh) = Shape::new(&a, b) else {
        return vec![f64::NAN; model.params()];
    };
    let inv_s = 1.0 / scale;
    let add = |a: Vec<f64>, b: Vec<f64>| a.iter().zip(&b).map(|(x, y)| x + y).collect();
    match model {
        Model::Sphere => par_sum(samples, |c| part::<4>(&sh, inv_s, origin, c, loss), add),
        Model::Diag => par_sum(samples, |c| part::<6>(&sh, inv_s, origin, c, loss), add),
        Model::Full => par_sum(samples, |c| part::<9>(&sh, inv_s, origin, c, loss), add),
    }
}

/// `Σ gᵢgᵢᵀ` at the foot points `pᵢ = b + a⁻¹uᵢ` of the unit directions `uᵢ` on the ellipsoid
/// `|a(p − b)| = 1` (any consistent length unit): the Fisher information of `θ` (the model's
/// free entries of `a`, then `b`) times `σ²`, with the directions eliminated.
pub(crate) fn information(
    model: Model,
    a: &Mat3,
    directions: &[Vec3],
) -> Option<nalgebra::DMatrix<f64>> {
    fn acc<const P: usize>(a: &Mat3, inv: &Mat3, dirs: &[Vec3]) -> nalgebra::DMatrix<f64> {
        let mut m = nalgebra::DMatrix::zeros(P, P);
        for u in dirs {
            let nu = mat3::norm(*u);
            if nu.is_nan() || nu <= 0.0 {
                continue;
            }
            let u = mat3::scale(*u, 1.0 / nu);
            let q = mat3::mul_vec(inv, u);
            let au = mat3::mul_vec(a, u);
            let mm = mat3::norm(au);
            let g = gradient::<P>(u, q, mat3::scale(au, 1.0 / mm), mm);
            for i in 0..P {
                for j in 0..P {
                    m[(i, j)] += g[i] * g[j];
                }
            }
        }
        m
    }
    let inv = mat3::inverse(a)?;
    Some(match model {
        Model::Sphere => acc::<4>(a, &inv, directions),
        Model::Diag => acc::<6>(a, &inv, directions),
        Model::Full => acc::<9>(a, &inv, directions),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::radial::pack;

    fn shape() -> (Mat3, Vec3, Shape) {
        let a = [[1.3, 0.1, -0.05], [0.1, 0.8, 0.07], [-0.05, 0.07, 1.05]];
        let b = [0.2, -0.1, 0.3];
        (a, b, Shape::new(&a, b).unwrap())
    }

    /// The foot point is on the ellipsoid, `x − p` is along its normal, and no point of a
    /// fine grid of the surface is nearer (brute force, independent of the root finder).
    #[test]
    fn foot_point_is_the_nearest_point() {
        let (a, b, sh) = shape();
        let inv = mat3::inverse(&a).unwrap();
        for (i, x) in [
            [2.0, 0.3, -0.4],
            [0.25, -0.05, 0.35],
            [0.9, 0.8, 0.7],
            [-0.3, 1.4, 0.3],
            [0.2, -0.1, 1.2],
        ]
        .iter()
        .enumerate()
        {
            let f = foot(&sh, *x);
            let p = mat3::add(b, f.q);
            assert!(
                (mat3::norm(mat3::mul_vec(&a, f.q)) - 1.0).abs() < 1e-12,
                "{i}"
            );
            let r = mat3::sub(*x, p);
            let along = mat3::dot(r, f.n);
            assert!((along - f.d).abs() < 1e-12, "{i}: {along} vs {}", f.d);
            assert!(
                mat3::norm(mat3::sub(r, mat3::scale(f.n, along))) < 1e-12,
                "{i}"
            );
            let mut best = f64::INFINITY;
            let k = 400;
            for ti in 0..=k {
                let th = std::f64::consts::PI * ti as f64 / k as f64;
                for pi in 0..2 * k {
                    let ph = std::f64::consts::PI * pi as f64 / k as f64;
                    let u = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
                    let p = mat3::add(b, mat3::mul_vec(&inv, u));
                    best = best.min(mat3::norm(mat3::sub(*x, p)));
                }
            }
            assert!(f.d.abs() <= best + 1e-12, "{i}: {} vs grid {best}", f.d);
            assert!(best - f.d.abs() < 1e-4, "{i}: {} vs grid {best}", f.d);
            // Sign: outside positive.
            let outside = mat3::norm(mat3::mul_vec(&a, mat3::sub(*x, b))) > 1.0;
            assert_eq!(f.d > 0.0, outside, "{i}");
        }
    }

    /// The variable-projection gradient equals the derivative of the exact distance by
    /// central differences, for every model's parameters.
    #[test]
    fn gradient_matches_finite_differences() {
        let (a, b, _) = shape();
        let x = [1.4, -0.6, 0.9];
        for model in [Model::Sphere, Model::Diag, Model::Full] {
            let theta = pack(model, &a, b);
            let dist = |t: &[f64]| {
                let (a, b) = unpack(model, t);
                foot(&Shape::new(&a, b).unwrap(), x).d
            };
            let (a0, b0) = unpack(model, &theta);
            let sh = Shape::new(&a0, b0).unwrap();
            let (d, j): (f64, Vec<f64>) = match model {
                Model::Sphere => {
                    let (d, j) = row::<4>(&sh, x);
                    (d, j.to_vec())
                }
                Model::Diag => {
                    let (d, j) = row::<6>(&sh, x);
                    (d, j.to_vec())
                }
                Model::Full => {
                    let (d, j) = row::<9>(&sh, x);
                    (d, j.to_vec())
                }
            };
            assert!((d - dist(&theta)).abs() < 1e-15);
            for k in 0..theta.len() {
                let h = 1e-6;
                let mut tp = theta.clone();
                tp[k] += h;
                let mut tm = theta.clone();
                tm[k] -= h;
                let fd = (dist(&tp) - dist(&tm)) / (2.0 * h);
                assert!((fd - j[k]).abs() < 1e-7, "{model:?} θ{k}: {fd} vs {}", j[k]);
            }
        }
    }

    #[test]
    fn sphere_distance_is_radial() {
        let a = mat3::IDENTITY.map(|r| r.map(|v| v * 0.5));
        let sh = Shape::new(&a, [0.0; 3]).unwrap();
        let f = foot(&sh, [0.0, 3.0, 4.0]);
        assert!((f.d - 3.0).abs() < 1e-14);
        let f = foot(&sh, [0.0; 3]);
        assert!((f.d + 2.0).abs() < 1e-14);
    }

    #[test]
    fn losses_weight_large_residuals_down() {
        assert_eq!(Loss::Squares.eval(3.0), (9.0, 1.0));
        assert_eq!(Loss::Huber(1.0).eval(0.5), (0.25, 1.0));
        assert_eq!(Loss::Huber(1.0).eval(-3.0), (5.0, 1.0 / 3.0));
        let (c, w) = Loss::Cauchy(2.0).eval(2.0);
        assert!((c - 4.0 * 2f64.ln()).abs() < 1e-15 && (w - 0.5).abs() < 1e-15);
    }
}
