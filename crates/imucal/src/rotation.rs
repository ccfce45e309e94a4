//! Rotations as 3×3 matrices and rotation vectors: the exponential map (Rodrigues), its
//! inverse, and the rotation angle.
//!
//! A rotation vector `w` stands for the rotation about the axis `w/|w|` by the angle `|w|`
//! radians (right-handed). These sit on the foundations floor so that the simulator, the
//! joint fits and the alignment of two sensors' frames share one implementation.

use crate::core::mat3::{self, Mat3, Vec3};

/// The rotation by the rotation vector `w` (axis `w/|w|`, angle `|w|` rad), by Rodrigues'
/// formula `R = I + sin θ K + (1 − cos θ) K²` with `K` the cross-product matrix of the unit axis.
pub fn exp(w: Vec3) -> Mat3 {
    let theta = mat3::norm(w);
    if theta < 1e-12 {
        // First order: I + [w]×.
        return [[1.0, -w[2], w[1]], [w[2], 1.0, -w[0]], [-w[1], w[0], 1.0]];
    }
    let k = mat3::scale(w, 1.0 / theta);
    let (s, c) = theta.sin_cos();
    let v = 1.0 - c;
    [
        [
            c + k[0] * k[0] * v,
            k[0] * k[1] * v - k[2] * s,
            k[0] * k[2] * v + k[1] * s,
        ],
        [
            k[1] * k[0] * v + k[2] * s,
            c + k[1] * k[1] * v,
            k[1] * k[2] * v - k[0] * s,
        ],
        [
            k[2] * k[0] * v - k[1] * s,
            k[2] * k[1] * v + k[0] * s,
            c + k[2] * k[2] * v,
        ],
    ]
}

/// The rotation angle of `r`, in radians in `[0, π]`: `acos((trace − 1)/2)`.
pub fn angle(r: &Mat3) -> f64 {
    let t = (r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0;
    t.clamp(-1.0, 1.0).acos()
}

/// The rotation vector of `r` (angle in `[0, π]`), through its quaternion.
pub fn log(r: &Mat3) -> Vec3 {
    let tr = r[0][0] + r[1][1] + r[2][2];
    let q = if tr > 0.0 {
        let s = 2.0 * (1.0 + tr).sqrt();
        [
            0.25 * s,
            (r[2][1] - r[1][2]) / s,
            (r[0][2] - r[2][0]) / s,
            (r[1][0] - r[0][1]) / s,
        ]
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = 2.0 * (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt();
        [
            (r[2][1] - r[1][2]) / s,
            0.25 * s,
            (r[0][1] + r[1][0]) / s,
            (r[0][2] + r[2][0]) / s,
        ]
    } else if r[1][1] > r[2][2] {
        let s = 2.0 * (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt();
        [
            (r[0][2] - r[2][0]) / s,
            (r[0][1] + r[1][0]) / s,
            0.25 * s,
            (r[1][2] + r[2][1]) / s,
        ]
    } else {
        let s = 2.0 * (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt();
        [
            (r[1][0] - r[0][1]) / s,
            (r[0][2] + r[2][0]) / s,
            (r[1][2] + r[2][1]) / s,
            0.25 * s,
        ]
    };
    let q = if q[0] < 0.0 { q.map(|c| -c) } else { q };
    let v = [q[1], q[2], q[3]];
    let n = mat3::norm(v);
    if n < 1e-15 {
        return mat3::scale(v, 2.0);
    }
    mat3::scale(v, 2.0 * n.atan2(q[0]) / n)
}

/// A turn of the axes by multiples of 90°: each axis of one frame is an axis of another,
/// possibly reversed (a signed permutation matrix with determinant +1). Sensors in one
/// package are often mounted so: the ICM-20948's AK09916 magnetometer reads `y` and `z`
/// reversed against its accelerometer.
///
/// `axes[k] = (j, sign)` says that component `k` of the target frame is `sign` times
/// component `j` of the source frame: `target = matrix() · source`. Displayed and serialised
/// as the source components that make the target's `x, y, z`, e.g. `+x,-y,-z`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AxisMap {
    /// For each target axis, the source axis (0, 1, 2 for x, y, z) and its sign (±1).
    pub axes: [(u8, i8); 3],
}

impl AxisMap {
    /// The same axes.
    pub const IDENTITY: AxisMap = AxisMap {
        axes: [(0, 1), (1, 1), (2, 1)],
    };

    /// The signed permutation matrix: row `k` holds `sign` in column `j`.
    pub fn matrix(&self) -> Mat3 {
        let mut m = [[0.0; 3]; 3];
        for (k, &(j, sign)) in self.axes.iter().enumerate() {
            m[k][usize::from(j)] = f64::from(sign);
        }
        m
    }

    /// The 24 proper axis maps (the rotations of a cube), the identity first.
    pub fn all() -> Vec<AxisMap> {
        const PERMS: [[u8; 3]; 6] = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        let mut out = Vec::with_capacity(24);
        for p in PERMS {
            for signs in 0..8u8 {
                let sign = |k: u8| if signs >> k & 1 == 0 { 1i8 } else { -1 };
                let map = AxisMap {
                    axes: [(p[0], sign(0)), (p[1], sign(1)), (p[2], sign(2))],
                };
                if mat3::det(&map.matrix()) > 0.0 {
                    out.push(map);
                }
            }
        }
        out
    }

    /// The axis map nearest to the rotation `r` (largest `trace(Pᵀ r)`, the smallest angle
    /// between `P` and `r`).
    pub fn nearest(r: &Mat3) -> AxisMap {
        let score = |p: &AxisMap| -> f64 {
            p.axes
                .iter()
                .enumerate()
                .map(|(k, &(j, s))| f64::from(s) * r[k][usize::from(j)])
                .sum()
        };
        let all = AxisMap::all();
        let mut best = all[0];
        for p in &all[1..] {
            if score(p) > score(&best) {
                best = *p;
            }
        }
        best
    }

    /// Parses `+x,-y,-z` (signs optional for `+`); refuses a map that is not a proper
    /// rotation (a repeated axis, or a reflection).
    pub fn parse(text: &str) -> std::result::Result<AxisMap, String> {
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        let bad = || format!("{text:?}: expected three signed axes such as +x,-y,-z");
        if parts.len() != 3 {
            return Err(bad());
        }
        let mut axes = [(0u8, 1i8); 3];
        for (k, p) in parts.iter().enumerate() {
            let (sign, name) = match p.as_bytes().first() {
                Some(b'-') => (-1, &p[1..]),
                Some(b'+') => (1, &p[1..]),
                _ => (1, *p),
            };
            let j = match name.to_ascii_lowercase().as_str() {
                "x" => 0,
                "y" => 1,
                "z" => 2,
                _ => return Err(bad()),
            };
            axes[k] = (j, sign);
        }
        let map = AxisMap { axes };
        if mat3::det(&map.matrix()) <= 0.0 {
            return Err(format!(
                "{text:?}: not a rotation of the axes (an axis repeated, or one reversed alone: a mirror image)"
            ));
        }
        Ok(map)
    }
}

impl std::fmt::Display for AxisMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (k, &(j, s)) in self.axes.iter().enumerate() {
            let sep = if k == 0 { "" } else { "," };
            let sign = if s < 0 { '-' } else { '+' };
            write!(f, "{sep}{sign}{}", ['x', 'y', 'z'][usize::from(j)])?;
        }
        Ok(())
    }
}

impl serde::Serialize for AxisMap {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rotation vector round-trips through `exp`, also near a half turn.
    #[test]
    fn log_inverts_exp() {
        for w in [
            [0.3, -0.2, 0.1],
            [3.0, 0.5, -0.2],
            [0.0, 3.1, 0.0],
            [1e-9, 0.0, 0.0],
        ] {
            let back = log(&exp(w));
            assert!(mat3::norm(mat3::sub(back, w)) < 1e-9, "{w:?} -> {back:?}");
        }
    }

    /// The angle of `exp(w)` is `|w|` up to a half turn.
    #[test]
    fn angle_of_exp_is_the_norm() {
        for w in [[0.1, 0.2, -0.3], [0.0, 0.0, 3.0], [2.0, -1.0, 0.5]] {
            assert!((angle(&exp(w)) - mat3::norm(w)).abs() < 1e-12, "{w:?}");
        }
    }
    /// There are 24 proper axis maps, all distinct rotations, and each is its own nearest.
    #[test]
    fn twenty_four_axis_maps() {
        let all = AxisMap::all();
        assert_eq!(all.len(), 24);
        assert_eq!(all[0], AxisMap::IDENTITY);
        for (i, p) in all.iter().enumerate() {
            let m = p.matrix();
            assert!((mat3::det(&m) - 1.0).abs() < 1e-12);
            assert_eq!(AxisMap::nearest(&m), *p);
            assert_eq!(AxisMap::parse(&p.to_string()).unwrap(), *p);
            for q in &all[i + 1..] {
                assert_ne!(p.matrix(), q.matrix());
            }
        }
    }

    /// A few degrees off an axis map is still nearest to it; the map means `target = M source`.
    #[test]
    fn axis_map_meaning_and_nearest() {
        let flip = AxisMap::parse("+x,-y,-z").unwrap();
        assert_eq!(
            mat3::mul_vec(&flip.matrix(), [1.0, 2.0, 3.0]),
            [1.0, -2.0, -3.0]
        );
        let swap = AxisMap::parse("y,x,-z").unwrap();
        assert_eq!(
            mat3::mul_vec(&swap.matrix(), [1.0, 2.0, 3.0]),
            [2.0, 1.0, -3.0]
        );
        let r = mat3::mul(&exp([0.05, -0.1, 0.2]), &swap.matrix());
        assert_eq!(AxisMap::nearest(&r), swap);
        assert!(AxisMap::parse("x,x,z").is_err());
        assert!(AxisMap::parse("-x,y,z").unwrap_err().contains("mirror"));
        assert!(AxisMap::parse("x,y").is_err());
    }
}
