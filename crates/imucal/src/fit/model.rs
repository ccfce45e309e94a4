//! The calibration matrix models of an ellipsoid fit ([`Model`]) and their parameter vectors
//! `θ` ([`pack`] / [`unpack`]): the free entries of the unit-sphere matrix `a`, then the
//! centre `b`. The radial, orthogonal and constrained solvers ([`super::radial`],
//! `orthogonal`, `constraint`) and [`super::ellipsoid`] all work on these vectors; this
//! module depends on none of them.

use super::quadric::QuadricShape;
use crate::core::mat3::{Mat3, Vec3};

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

    /// The quadric shape of the algebraic fit that starts this model.
    pub(crate) fn shape(self) -> QuadricShape {
        match self {
            Model::Sphere => QuadricShape::Sphere,
            Model::Diag => QuadricShape::Diagonal,
            Model::Full => QuadricShape::General,
        }
    }
}

/// Parameters `θ` of `model`: the free entries of `a`, then `b`.
pub(crate) fn pack(model: Model, a: &Mat3, b: Vec3) -> Vec<f64> {
    let mut t = match model {
        Model::Sphere => vec![(a[0][0] + a[1][1] + a[2][2]) / 3.0],
        Model::Diag => vec![a[0][0], a[1][1], a[2][2]],
        Model::Full => vec![a[0][0], a[1][1], a[2][2], a[1][2], a[0][2], a[0][1]],
    };
    t.extend_from_slice(&b);
    t
}

/// `a` and `b` from the parameters `θ` of `model`.
pub(crate) fn unpack(model: Model, t: &[f64]) -> (Mat3, Vec3) {
    let a = match model {
        Model::Sphere => [[t[0], 0.0, 0.0], [0.0, t[0], 0.0], [0.0, 0.0, t[0]]],
        Model::Diag => [[t[0], 0.0, 0.0], [0.0, t[1], 0.0], [0.0, 0.0, t[2]]],
        Model::Full => [[t[0], t[5], t[4]], [t[5], t[1], t[3]], [t[4], t[3], t[2]]],
    };
    let k = t.len() - 3;
    (a, [t[k], t[k + 1], t[k + 2]])
}
