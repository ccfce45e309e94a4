//! Can these samples determine an ellipsoid? Checks run before a fit, each failing with an
//! [`Error::Degenerate`] that says what to record instead.
//!
//! * enough samples for the model's parameters;
//! * not constant (the sensor moved);
//! * not on a line or in a plane: with `λ₁ ≥ λ₂ ≥ λ₃` the eigenvalues of the samples'
//!   covariance, the data is planar when `√λ₃ < 0.05 √λ₁` (the out-of-plane spread is under
//!   5 % of the in-plane spread, i.e. the sensor tilted by less than about 3° out of one
//!   rotation plane) and on a line when `√λ₂ < 0.05 √λ₁`;
//! * both hemispheres (for models with per-axis gains): about a sphere-fit centre, at least
//!   2 % of the sample directions must lie more than 10° beyond the equator opposite the
//!   direction of the samples' mean (the side the data leans to), else one side of the sensor
//!   never faced the field;
//! * no saturated samples (a component at the sensor's full-scale limit).

use nalgebra::{Matrix3, SymmetricEigen};

use super::parallel::{par_ranges, par_sum};
use crate::core::mat3::{self, Mat3, Vec3};
use crate::error::{Error, Result};
pub use crate::sphere::{region, region_bounds, region_centre, REGIONS};
use crate::sphere::{ring, sector, RINGS};
use crate::stats::MeanStd;
use crate::warning::{MissingSide, Warning};

const AXES: [&str; 3] = ["x", "y", "z"];

/// Fails unless there are more than `params` samples.
pub fn check_count(n: usize, params: usize, model: &str) -> Result<()> {
    if n > params {
        return Ok(());
    }
    Err(Error::Degenerate(format!(
        "{n} samples for the {model} model, which has {params} parameters: record a tumble of \
         at least a few hundred samples that turns the sensor through all orientations"
    )))
}

/// Fails when the samples are constant, on a line or in a plane; the message names the axis
/// the user rotated about and the ones still needed. Takes the samples' mean and covariance
/// (`1/N`), which the fit's scatter pass has already computed ([`super::quadric::Scatter::moments`]).
pub fn check_spread(mean: Vec3, cov: &Mat3) -> Result<()> {
    let cov = Matrix3::from_fn(|i, j| cov[i][j]);
    let eig = SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let l: Vec<f64> = order.iter().map(|&i| eig.eigenvalues[i].max(0.0)).collect();
    let scale = mean.iter().map(|x| x.abs()).fold(0.0, f64::max);
    if l[0].sqrt().partial_cmp(&(1e-12 * scale.max(1e-300))) != Some(std::cmp::Ordering::Greater) {
        return Err(Error::Degenerate(
            "the input is constant: every sample is the same vector, so the sensor did not \
             move; record a tumble that turns the sensor slowly through all orientations"
                .into(),
        ));
    }
    let axis_name = |col: usize| {
        let v = eig.eigenvectors.column(order[col]);
        largest_axis([v[0], v[1], v[2]])
    };
    if l[1].sqrt() < 0.05 * l[0].sqrt() {
        let k = axis_name(0);
        return Err(Error::Degenerate(format!(
            "all samples lie on a line (along the sensor's {} axis): the sensor was only \
             flipped back and forth; record a tumble that turns every axis up and down",
            AXES[k]
        )));
    }
    if l[2].sqrt() < 0.05 * l[0].sqrt() {
        let v = eig.eigenvectors.column(order[2]);
        let axis = [v[0], v[1], v[2]];
        let k = axis_name(2);
        if axis[k].abs() >= 15f64.to_radians().cos() {
            let others: Vec<&str> = (0..3).filter(|i| *i != k).map(|i| AXES[i]).collect();
            return Err(Error::Degenerate(format!(
                "all samples lie in one plane: the sensor was only rotated about its {} axis; \
                 also rotate it about its {} and {} axes so that every axis points up and down",
                AXES[k], others[0], others[1]
            )));
        }
        let s = if axis[k] < 0.0 { -1.0 } else { 1.0 };
        return Err(Error::Degenerate(format!(
            "all samples lie in one plane: the sensor was only rotated about one axis, the \
             direction ({:.2}, {:.2}, {:.2}) in its own axes (not a sensor axis); also {} so that \
             every axis points up and down",
            s * axis[0],
            s * axis[1],
            s * axis[2],
            rotation_words(axis).trim_end_matches(',')
        )));
    }
    Ok(())
}

/// Fails when the sample directions about `centre` cover only one hemisphere; the message
/// says which sensor axis never pointed the other way and what to rotate about. `mean` is the
/// samples' mean: the data leans from `centre` towards it, and the check counts the samples
/// well on the other side. One pass, on every core, without square roots.
pub fn check_hemispheres(samples: &[Vec3], mean: Vec3, centre: Vec3) -> Result<()> {
    let m = mat3::sub(mean, centre);
    let mn = mat3::norm(m);
    if mn.is_nan() || mn <= 0.0 {
        return Ok(());
    }
    let m = mat3::scale(m, 1.0 / mn);
    // `d̂·m < −sin 10°` without a square root: `d·m < 0` and `(d·m)² > sin²10° |d|²`, both
    // tests always made (`&`, not `&&`: the sign is a coin toss on a tumble, a branch on it
    // mispredicts half the time and made this pass three times slower).
    let sin2 = 10f64.to_radians().sin().powi(2);
    let (far, count) = par_sum(
        samples,
        |xs| {
            xs.iter().fold((0usize, 0usize), |(far, count), x| {
                let d = mat3::sub(*x, centre);
                let (t, dd) = (mat3::dot(d, m), mat3::dot(d, d));
                (
                    far + usize::from((t < 0.0) & (t * t > sin2 * dd)),
                    count + usize::from(dd > 0.0),
                )
            })
        },
        |a, b| (a.0 + b.0, a.1 + b.1),
    );
    if far as f64 >= 0.02 * count as f64 {
        return Ok(());
    }
    let k = largest_axis(m);
    let sign = if m[k] > 0.0 { "+" } else { "-" };
    let other = if m[k] > 0.0 { "-" } else { "+" };
    let rot: Vec<&str> = (0..3).filter(|i| *i != k).map(|i| AXES[i]).collect();
    Err(Error::Degenerate(format!(
        "the samples cover only one hemisphere: the sensor's {sign}{ax} side always faced the \
         field (only {far} of {n} samples point the other way), so the gain and offset along \
         {ax} cannot be separated; rotate the sensor about its {r0} or {r1} axis until its \
         {other}{ax} side has faced the field too, and record again",
        ax = AXES[k],
        n = count,
        r0 = rot[0],
        r1 = rot[1],
    )))
}

/// How much of the sphere of directions the calibrated samples cover, counted in
/// [`REGIONS`] equal-area regions (like PJRC MotionCal's "gaps").
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Coverage {
    /// Regions counted.
    pub regions: usize,
    /// Regions with no sample.
    pub empty: usize,
    /// `empty / regions`.
    pub gap_share: f64,
    /// Which regions hold a sample (index by [`region`]).
    #[serde(skip)]
    pub occupied: Vec<bool>,
    /// The direction (sensor axes) the missing samples would point to: opposite the mean of
    /// the occupied regions' centres, normalised; `None` without gaps or when the recorded
    /// directions do not lean one way (their mean is under 0.3: a band, say).
    pub missing_towards: Option<Vec3>,
    /// Set when the samples are a few distinct still poses ([`poses`]), whose coverage is
    /// judged by the spread of their directions rather than by the regions they fill.
    pub poses: Option<Poses>,
}

/// The share of the [`REGIONS`] regions that may be empty before a tumble's coverage is
/// warned of ([`Coverage::warning`]): 10 %.
pub const MAX_GAP_SHARE: f64 = 0.1;

/// Directions closer than this (degrees) are one pose: a pose held still scatters by far
/// less, and a continuous tumble leaves many more such clusters than [`MAX_POSES`].
pub const POSE_CLUSTER_DEG: f64 = 5.0;

/// A pose's samples scatter about its direction by at most about this much (degrees, the
/// root mean square angle): a sensor held still scatters by its noise, a fraction of a
/// degree; a slow tumble over a small cap fills its clusters out to [`POSE_CLUSTER_DEG`].
pub const POSE_SCATTER_DEG: f64 = 1.5;

/// At most this many distinct directions make a log of poses: fewer than the
/// [`REGIONS`] regions (less 10 % of them, the gaps at which a tumble is warned of), so a
/// set of poses could never fill the regions however well spread it is.
pub const MAX_POSES: usize = 90;

/// Poses leaving a cap of directions of this angular radius (degrees) or more without a
/// pose are warned of. The six positions of the six-position method (every axis up and
/// down) leave no direction farther than 54.7° from a pose.
pub const POSE_GAP_DEG: f64 = 60.0;

/// The coverage of a log of distinct still poses (pose means, one row each, or still
/// intervals of many samples), by the spread of their directions.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Poses {
    /// Distinct directions: clusters of directions within [`POSE_CLUSTER_DEG`].
    pub count: usize,
    /// The angular radius of the largest cap of directions that holds no pose, degrees:
    /// how far the direction farthest from every pose is from the nearest one (to about 2°).
    pub largest_gap_deg: f64,
    /// The centre of that cap, the direction farthest from every pose (sensor axes, unit).
    pub gap_towards: Vec3,
}

/// The poses among `directions` (calibrated samples, any length): `None` when they form
/// more than [`MAX_POSES`] clusters of [`POSE_CLUSTER_DEG`], or clusters whose samples
/// scatter about their mean direction by more than about [`POSE_SCATTER_DEG`] (the mean
/// resultant length of the unit directions under `cos` of it): a tumble, whose coverage the
/// regions measure. Each pose's direction is the mean of its cluster's; the largest empty
/// cap is searched over 5000 directions evenly spread on a Fibonacci spiral (about 2.9°
/// apart).
pub fn poses(directions: impl IntoIterator<Item = Vec3>) -> Option<Poses> {
    let cos = POSE_CLUSTER_DEG.to_radians().cos();
    // (first direction, sum of the cluster's unit directions)
    let mut clusters: Vec<(Vec3, Vec3)> = Vec::new();
    let mut samples = 0usize;
    for v in directions {
        let n = mat3::norm(v);
        if !(n.is_finite() && n > 0.0) {
            continue;
        }
        let u = mat3::scale(v, 1.0 / n);
        samples += 1;
        match clusters
            .iter()
            .position(|(first, _)| mat3::dot(*first, u) > cos)
        {
            Some(k) => clusters[k].1 = mat3::add(clusters[k].1, u),
            None if clusters.len() == MAX_POSES => return None,
            None => clusters.push((u, u)),
        }
    }
    // Still poses: the samples lie within about POSE_SCATTER_DEG of their pose's direction
    // (a cap tumble's clusters are filled evenly out to POSE_CLUSTER_DEG).
    let resultant: f64 = clusters.iter().map(|(_, s)| mat3::norm(*s)).sum();
    if clusters.is_empty() || resultant < samples as f64 * POSE_SCATTER_DEG.to_radians().cos() {
        return None;
    }
    let poses: Vec<Vec3> = clusters
        .iter()
        .map(|(_, sum)| mat3::scale(*sum, 1.0 / mat3::norm(*sum)))
        .collect();
    const GRID: usize = 5000;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let (mut best, mut towards) = (1.0f64, [0.0, 0.0, 1.0]);
    for i in 0..GRID {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / GRID as f64;
        let r = (1.0 - z * z).sqrt();
        let a = golden * i as f64;
        let g = [r * a.cos(), r * a.sin(), z];
        let nearest = poses.iter().map(|p| mat3::dot(*p, g)).fold(-1.0, f64::max);
        if nearest < best {
            (best, towards) = (nearest, g);
        }
    }
    Some(Poses {
        count: poses.len(),
        largest_gap_deg: best.clamp(-1.0, 1.0).acos().to_degrees(),
        gap_towards: towards,
    })
}

impl Coverage {
    /// The coverage of the occupied regions.
    pub fn of(occupied: Vec<bool>) -> Coverage {
        let empty = occupied.iter().filter(|o| !**o).count();
        // The recorded directions lean one way when their regions' centres add up to a long
        // vector; the missing ones lie the other way.
        let full = occupied.len() - empty;
        let sum = occupied
            .iter()
            .enumerate()
            .filter(|(_, o)| **o)
            .fold([0.0; 3], |s, (k, _)| mat3::add(s, region_centre(k)));
        let n = mat3::norm(sum);
        let missing_towards =
            (empty > 0 && n > 0.3 * full as f64).then(|| mat3::scale(sum, -1.0 / n));
        Coverage {
            regions: occupied.len(),
            empty,
            gap_share: empty as f64 / occupied.len().max(1) as f64,
            occupied,
            missing_towards,
            poses: None,
        }
    }

    /// The same, judged as poses ([`poses`]) when the regions have gaps (10 % or more) and
    /// the calibrated `directions` are few distinct poses; the directions are only looked at
    /// then.
    pub fn with_poses<I: IntoIterator<Item = Vec3>>(
        self,
        directions: impl FnOnce() -> I,
    ) -> Coverage {
        if self.gap_share < MAX_GAP_SHARE {
            return self;
        }
        Coverage {
            poses: poses(directions()),
            ..self
        }
    }

    /// Advice on the gaps in words, naming the axis to rotate about; `None` under 10 % gaps
    /// (the text of [`Coverage::warning`]).
    pub fn advice(&self) -> Option<String> {
        self.warning().map(|w| w.to_string())
    }

    /// The warning on the gaps ([`Warning::CoverageGaps`]), naming the side no sample faced
    /// and the rotation that brings it in; `None` under 10 % gaps. For poses
    /// ([`Coverage::poses`]), [`Warning::PoseGap`] when a cap of [`POSE_GAP_DEG`] or more
    /// holds no pose, else `None`.
    pub fn warning(&self) -> Option<Warning> {
        if let Some(p) = &self.poses {
            return (p.largest_gap_deg >= POSE_GAP_DEG).then(|| Warning::PoseGap {
                poses: p.count,
                gap_deg: p.largest_gap_deg,
                missing: MissingSide {
                    direction: direction_words(p.gap_towards),
                    rotation: rotation_words(p.gap_towards),
                },
                covered: direction_words(mat3::scale(p.gap_towards, -1.0)),
            });
        }
        if self.gap_share < MAX_GAP_SHARE {
            return None;
        }
        Some(Warning::CoverageGaps {
            empty: self.empty,
            regions: self.regions,
            gap_share: self.gap_share,
            missing: self.missing_towards.map(|v| MissingSide {
                direction: direction_words(v),
                rotation: rotation_words(v),
            }),
        })
    }
}

/// The index of `v`'s component largest in magnitude: the sensor axis `v` is nearest to.
fn largest_axis(v: Vec3) -> usize {
    (0..3)
        .map(|k| (k, v[k].abs()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0, |(k, _)| k)
}

/// `v` as a unit vector, and the sensor axis nearest to it when within 15° of it.
fn unit_and_axis(v: Vec3) -> (Vec3, Option<usize>) {
    let u = mat3::scale(v, 1.0 / mat3::norm(v).max(1e-300));
    let k = largest_axis(u);
    (u, (u[k].abs() >= 15f64.to_radians().cos()).then_some(k))
}

/// A direction in the sensor's axes in words: `+z axis` when within 15° of an axis, else the
/// unit vector, `direction (0.71, 0.00, -0.71)`.
pub fn direction_words(v: Vec3) -> String {
    let (u, axis) = unit_and_axis(v);
    if let Some(k) = axis {
        format!("{}{} axis", if u[k] > 0.0 { "+" } else { "-" }, AXES[k])
    } else {
        format!("direction ({:.2}, {:.2}, {:.2})", u[0], u[1], u[2])
    }
}

/// How to bring the sensor's `v` side to face the field, in words: rotate about an axis at
/// right angles to `v` (named when `v` is within 15° of a sensor axis).
pub fn rotation_words(v: Vec3) -> String {
    let (u, axis) = unit_and_axis(v);
    if let Some(k) = axis {
        let rot: Vec<&str> = (0..3).filter(|i| *i != k).map(|i| AXES[i]).collect();
        format!("rotate the sensor about its {} or {} axis", rot[0], rot[1])
    } else {
        // Two axes at right angles to u: u × (the sensor axis least aligned with u), and u ×
        // that.
        let (least, _) = (0..3)
            .map(|k| (k, u[k].abs()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        let mut e = [0.0; 3];
        e[least] = 1.0;
        let p = mat3::cross(u, e);
        let p = mat3::scale(p, 1.0 / mat3::norm(p));
        let w = mat3::cross(u, p);
        format!(
            "rotate the sensor about an axis at right angles to that direction, such as \
             ({:.2}, {:.2}, {:.2}) or ({:.2}, {:.2}, {:.2}),",
            p[0], p[1], p[2], w[0], w[1], w[2]
        )
    }
}

/// The noise per axis from the samples' local scatter: `1.4826 × median |Δ²xₖ| / √6` over the
/// second differences `Δ²x = xᵢ₊₁ − 2xᵢ + xᵢ₋₁` of every axis (a second difference of white
/// noise has variance `6σ²`; slow motion cancels in it, and the median ignores spikes); `None`
/// for fewer than 16 samples.
pub fn local_noise(samples: &[Vec3]) -> Option<f64> {
    if samples.len() < 16 {
        return None;
    }
    let n = 3 * (samples.len() - 2);
    // Component k of sample j is flat[3j + k]: the value of index i = 3j + k needs no division.
    let flat = samples.as_flattened();
    let m = median_by(n, |i| (flat[i + 6] - 2.0 * flat[i + 3] + flat[i]).abs());
    Some(1.4826 * m / 6f64.sqrt())
}

/// Which equal-area regions hold a direction, filled one direction at a time: the same
/// regions as [`region`], but a direction whose ring has no empty region left costs no
/// longitude (an `atan2`), so a well-covered tumble is counted at the price of a square root
/// per sample, and once every region holds a direction, of a comparison.
#[derive(Debug, Clone)]
pub(crate) struct Occupancy {
    occupied: [bool; REGIONS],
    /// Empty regions left in each ring.
    empty: [usize; RINGS.len()],
    /// Empty regions left in all.
    left: usize,
}

impl Occupancy {
    pub(crate) fn new() -> Occupancy {
        Occupancy {
            occupied: [false; REGIONS],
            empty: RINGS,
            left: REGIONS,
        }
    }

    fn mark(&mut self, region: usize, ring: usize) {
        if !self.occupied[region] {
            self.occupied[region] = true;
            self.empty[ring] -= 1;
            self.left -= 1;
        }
    }

    /// Counts the direction `v` (any length).
    #[inline]
    pub(crate) fn add(&mut self, v: Vec3) {
        if self.left == 0 {
            return;
        }
        match ring(v) {
            None => self.mark(0, 0),
            Some((j, start)) if self.empty[j] > 0 => self.mark(sector(v, j, start), j),
            Some(_) => {}
        }
    }

    /// Adds the regions `o` holds.
    pub(crate) fn merge(&mut self, o: &Occupancy) {
        let mut start = 0;
        for (j, count) in RINGS.iter().enumerate() {
            for k in start..start + count {
                if o.occupied[k] {
                    self.mark(k, j);
                }
            }
            start += count;
        }
    }

    /// Which regions hold a direction (index by [`region`]).
    pub(crate) fn regions(&self) -> Vec<bool> {
        self.occupied.to_vec()
    }
}

/// The value of rank `n/2` (counting from 0, as `select_nth_unstable(n/2)` places it) among
/// `value(0) … value(n − 1)`, none NaN: in one pass on every core and little memory. The
/// ranks around the median of an evenly spaced subset of 4096 values bracket the median of
/// all with near certainty (the subset's quantiles are within ±5 of their standard
/// deviations `½/√4096`); the pass counts the values below the bracket and keeps those in
/// it, and the median is selected among those. Where the bracket misses (an unlucky subset),
/// every value is selected from, so the result is exact either way.
pub(crate) fn median_by(n: usize, value: impl Fn(usize) -> f64 + Sync) -> f64 {
    if n == 0 {
        return f64::NAN;
    }
    let mid = n / 2;
    const SUBSET: usize = 4096;
    let all = || {
        let mut v: Vec<f64> = (0..n).map(&value).collect();
        let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
        *m
    };
    if n < 8 * SUBSET {
        return all();
    }
    // Spaced by n/SUBSET exactly, not rounded down to a whole step: interleaved series (such
    // as the three axes of local_noise) then all appear in the subset, whatever n is.
    let mut subset: Vec<f64> = (0..SUBSET).map(|i| value(i * n / SUBSET)).collect();
    subset.sort_unstable_by(f64::total_cmp);
    // ±5 standard deviations of the subset's median rank, 0.5/√4096 = 1/128 of the ranks.
    let width = 5 * SUBSET / 128;
    let (lo, hi) = (subset[SUBSET / 2 - width], subset[SUBSET / 2 + width]);
    let (below, mut band) = par_ranges(
        n,
        |ix| {
            // Without a branch per value (whether a value is in the bracket is a coin toss
            // near its edges): each is written to a buffer and kept by advancing its end.
            const CHUNK: usize = 512;
            let mut below = 0usize;
            let mut band = Vec::with_capacity(ix.len() / 8);
            let mut buf = [0.0; CHUNK];
            let mut start = ix.start;
            while start < ix.end {
                let end = (start + CHUNK).min(ix.end);
                let mut kept = 0;
                for i in start..end {
                    let v = value(i);
                    below += usize::from(v < lo);
                    buf[kept] = v;
                    kept += usize::from(v >= lo && v <= hi);
                }
                band.extend_from_slice(&buf[..kept]);
                start = end;
            }
            (below, band)
        },
        |(a, mut x), (b, y)| {
            x.extend(y);
            (a + b, x)
        },
    );
    if mid < below || mid - below >= band.len() {
        return all();
    }
    let (_, m, _) = band.select_nth_unstable_by(mid - below, f64::total_cmp);
    *m
}

/// What one pass over the samples (on every core) tells before any fit: their count and sum,
/// the largest magnitude of each component, and the mean and `N − 1` standard deviation of
/// their norms `|x|`. A NaN or infinite sample makes the sum non-finite (the magnitudes skip
/// NaN).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Survey {
    /// Samples.
    pub n: usize,
    /// `Σ x`, per axis (input units).
    pub sum: Vec3,
    /// `max |x_k|`, per axis (input units).
    pub max_abs: Vec3,
    /// `|x|` (input units).
    pub norm: MeanStd,
}

/// One part's sums; the norms are shifted by a reference close to their mean (the first
/// sample's norm), so that the variance `(S₂ − S₁²/N)/(N − 1)` loses no digits.
#[derive(Clone, Copy)]
struct Part {
    n: usize,
    sum: Vec3,
    max_abs: Vec3,
    norm: (f64, f64),
}

/// The [`Survey`] of `samples`.
pub fn survey(samples: &[Vec3]) -> Survey {
    let reference = samples.first().map_or(0.0, |x| mat3::norm(*x));
    let p = par_sum(
        samples,
        |xs| survey_part(xs, reference),
        |a, b| Part {
            n: a.n + b.n,
            sum: mat3::add(a.sum, b.sum),
            max_abs: [0, 1, 2].map(|k| greater(a.max_abs[k], b.max_abs[k])),
            norm: (a.norm.0 + b.norm.0, a.norm.1 + b.norm.1),
        },
    );
    Survey {
        n: p.n,
        sum: p.sum,
        max_abs: p.max_abs,
        norm: shifted_mean_std(p.n, reference, p.norm),
    }
}

/// The mean and `N − 1` standard deviation of `n` values from their sums shifted by
/// `reference`: `(Σ(v − ref), Σ(v − ref)²)`.
pub(crate) fn shifted_mean_std(n: usize, reference: f64, (s1, s2): (f64, f64)) -> MeanStd {
    let n = n as f64;
    let var = if n > 1.0 {
        ((s2 - s1 * s1 / n) / (n - 1.0)).max(0.0)
    } else {
        0.0
    };
    MeanStd {
        mean: reference + if n > 0.0 { s1 / n } else { 0.0 },
        std: var.sqrt(),
    }
}

/// `a` if it is greater, else `b`: one `max` instruction (no NaN handling).
#[inline]
fn greater(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// One thread's sums: four samples per step in independent lanes (twelve for the
/// components, four for the norms), so that the additions and square roots overlap.
fn survey_part(xs: &[Vec3], reference: f64) -> Part {
    let (quads, rest) = xs.as_chunks::<4>();
    let mut sum = [0.0; 12];
    let mut max = [0.0; 12];
    let mut s1 = [0.0; 4];
    let mut s2 = [0.0; 4];
    for q in quads {
        for (j, v) in q.as_flattened().iter().enumerate() {
            sum[j] += v;
            max[j] = greater(v.abs(), max[j]);
        }
        for (l, x) in q.iter().enumerate() {
            let d = mat3::norm(*x) - reference;
            s1[l] += d;
            s2[l] += d * d;
        }
    }
    let mut out = Part {
        n: xs.len(),
        sum: [0.0; 3],
        max_abs: [0.0; 3],
        norm: (
            (s1[0] + s1[1]) + (s1[2] + s1[3]),
            (s2[0] + s2[1]) + (s2[2] + s2[3]),
        ),
    };
    for (j, (s, m)) in sum.iter().zip(&max).enumerate() {
        out.sum[j % 3] += s;
        out.max_abs[j % 3] = greater(*m, out.max_abs[j % 3]);
    }
    for x in rest {
        for (k, c) in x.iter().enumerate() {
            out.sum[k] += c;
            out.max_abs[k] = greater(c.abs(), out.max_abs[k]);
        }
        let d = mat3::norm(*x) - reference;
        out.norm = (out.norm.0 + d, out.norm.1 + d * d);
    }
    out
}

/// Counts samples with any component at or beyond `limit` in magnitude (input units), and
/// per axis.
pub fn count_saturated(samples: &[Vec3], limit: f64) -> (usize, [usize; 3]) {
    let part = |xs: &[Vec3]| {
        let mut per_axis = [0usize; 3];
        let mut total = 0;
        for v in xs {
            let hit = v.map(|c| c.abs() >= limit);
            for k in 0..3 {
                per_axis[k] += usize::from(hit[k]);
            }
            total += usize::from(hit[0] | hit[1] | hit[2]);
        }
        (total, per_axis)
    };
    par_sum(samples, part, |a, b| {
        (
            a.0 + b.0,
            [a.1[0] + b.1[0], a.1[1] + b.1[1], a.1[2] + b.1[2]],
        )
    })
}

/// Whether every component divided by `scale` is an integer (within 1e-6) in the signed
/// 16-bit range `−32768…32767`: the raw counts of a 16-bit sensor, whose full-scale limit is
/// then ±32767. One pass, on every core.
pub fn raw_16bit_counts(samples: &[Vec3], scale: f64) -> bool {
    // Rounding to the nearest integer by adding and removing 1.5·2⁵² (exact for |r| < 2⁵¹):
    // no library call, so the loop vectorises. NaN and ±inf fail every comparison.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let inv = 1.0 / scale;
    par_sum(
        samples,
        |xs| {
            xs.as_flattened().chunks(3072).all(|c| {
                c.iter().fold(true, |ok, v| {
                    let r = v * inv;
                    let near = (r - ((r + ROUND) - ROUND)).abs() < 1e-6;
                    ok & near & (-32768.0..=32767.0).contains(&r)
                })
            })
        },
        |a, b| a & b,
    )
}

/// The error for `count` saturated samples out of `n`.
pub fn saturated_error(count: usize, per_axis: [usize; 3], n: usize, limit: f64) -> Error {
    let axes: Vec<String> = (0..3)
        .filter(|k| per_axis[*k] > 0)
        .map(|k| format!("{} on {}", per_axis[k], AXES[k]))
        .collect();
    Error::Degenerate(format!(
        "{count} of {n} samples are saturated (a component at the full-scale limit ±{limit}: \
         {}), so their true value is unknown and they would bend the fit; record again with \
         a larger full-scale range or gentler motion, or drop them with --drop-saturated",
        axes.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every region's bounds hold its centre and the directions `region` puts in it, and
    /// the rectangles tile the projection (their areas add up to 2 × 360).
    #[test]
    fn region_bounds_hold_their_directions() {
        let mut area = 0.0;
        for k in 0..REGIONS {
            let ((zl, zh), (a, b)) = region_bounds(k);
            area += (zh - zl) * (b - a);
            assert!((((zh - zl) * (b - a)) - 2.0 * 360.0 / REGIONS as f64).abs() < 1e-9);
            let c = region_centre(k);
            assert_eq!(region(c), k);
            assert!((zl..=zh).contains(&c[2]));
            let phi = c[1].atan2(c[0]).to_degrees().rem_euclid(360.0);
            assert!(k == 0 || k == REGIONS - 1 || (a..=b).contains(&phi), "{k}");
        }
        assert!((area - 720.0).abs() < 1e-9);
    }

    #[test]
    fn survey_sums_and_bounds_every_sample() {
        // 4k + 3 samples: the four-sample steps and the remainder both count.
        let s: Vec<Vec3> = (0..4003)
            .map(|i| {
                let t = i as f64;
                [t.sin() * 100.0, -t * 0.5, (t * 0.37).cos() * 7.0]
            })
            .collect();
        let got = survey(&s);
        assert_eq!(got.n, s.len());
        let norms: Vec<f64> = s.iter().map(|v| mat3::norm(*v)).collect();
        let direct = crate::stats::mean_std(norms.iter().copied());
        assert!((got.norm.mean - direct.mean).abs() <= 1e-12 * direct.mean);
        assert!((got.norm.std - direct.std).abs() <= 1e-10 * direct.std);
        for k in 0..3 {
            let sum: f64 = s.iter().map(|v| v[k]).sum();
            let max = s.iter().map(|v| v[k].abs()).fold(0.0, f64::max);
            assert!(
                (got.sum[k] - sum).abs() <= 1e-9 * s.len() as f64,
                "axis {k}"
            );
            assert_eq!(got.max_abs[k], max, "axis {k}");
        }
        assert_eq!(got.max_abs[1], 2001.0);
        let mut bad = s.clone();
        bad[4001][2] = f64::NAN;
        assert!(survey(&bad).sum[2].is_nan());
    }

    /// The occupancy filled direction by direction (in two parts, merged) holds exactly the
    /// regions [`region`] gives, the zero vector and NaN included.
    #[test]
    fn occupancy_holds_the_regions_of_its_directions() {
        let mut state: u64 = 5;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        // A cap then 50 scattered directions, so some rings fill and others stay partial.
        let mut dirs: Vec<Vec3> = (0..3000)
            .map(|i| {
                let v = [next(), next(), next()];
                if i < 2950 {
                    [0.3 * v[0], 0.3 * v[1], 0.5 + v[2].abs()]
                } else {
                    v
                }
            })
            .collect();
        dirs.extend([
            [0.0; 3],
            [f64::NAN, 0.0, 1.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -2.0],
        ]);
        let mut want = vec![false; REGIONS];
        for v in &dirs {
            want[region(*v)] = true;
        }
        let (first, second) = dirs.split_at(1700);
        let mut a = Occupancy::new();
        first.iter().for_each(|v| a.add(*v));
        let mut b = Occupancy::new();
        second.iter().for_each(|v| b.add(*v));
        a.merge(&b);
        assert_eq!(a.regions(), want);
        assert!(want.iter().any(|o| !o) && want.iter().filter(|o| **o).count() > 20);
    }

    /// The local noise is the median of every axis's second differences, selected over all of
    /// them, on 100,000 samples whose axes have noise of 1, 2 and 3 (so the subset must see all
    /// three axes for its bracket to hold), and near the noise itself on white noise.
    #[test]
    fn local_noise_is_the_median_of_every_second_difference() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut gauss = move || {
            let (u, v) = (uniform().max(1e-300), uniform());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        let samples: Vec<Vec3> = (0..100_000)
            .map(|_| [1.0 * gauss(), 2.0 * gauss(), 3.0 * gauss()])
            .collect();
        let mut d: Vec<f64> = samples
            .windows(3)
            .flat_map(|w| (0..3).map(move |k| (w[2][k] - 2.0 * w[1][k] + w[0][k]).abs()))
            .collect();
        let mid = d.len() / 2;
        let want = 1.4826 * *d.select_nth_unstable_by(mid, f64::total_cmp).1 / 6f64.sqrt();
        assert_eq!(local_noise(&samples), Some(want));
        let white: Vec<Vec3> = samples
            .iter()
            .map(|x| [x[0], x[1] / 2.0, x[2] / 3.0])
            .collect();
        let sigma = local_noise(&white).unwrap();
        assert!((0.97..1.03).contains(&sigma), "{sigma}");
    }

    /// The bracketed median equals the selected one, including where the evenly spaced subset
    /// misleads the bracket (every subset value an outlier) and for small counts.
    #[test]
    fn median_by_equals_selection() {
        let selected = |v: &[f64]| {
            let mut v = v.to_vec();
            let mid = v.len() / 2;
            *v.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let n = 300_001;
        let spread: Vec<f64> = (0..n)
            .map(|i| ((i as f64) * 0.618_034).fract() * 7.0 - 1.0)
            .collect();
        // The subset's values (indices i·n/4096) all outliers.
        let mut tricky: Vec<f64> = (0..n).map(|i| (i % 1000) as f64).collect();
        for i in 0..4096 {
            tricky[i * n / 4096] = 1e9;
        }
        for v in [
            &spread,
            &tricky,
            &spread[..5].to_vec(),
            &spread[..40_000].to_vec(),
        ] {
            assert_eq!(median_by(v.len(), |i| v[i]), selected(v));
        }
        assert!(median_by(0, |_| 0.0).is_nan());
    }

    #[test]
    fn saturation_counts() {
        let s = [
            [1.0, 2.0, 3.0],
            [32767.0, 0.0, -32768.0],
            [0.0, -32768.0, 0.0],
        ];
        assert_eq!(count_saturated(&s, 32767.0), (2, [1, 1, 1]));
    }

    #[test]
    fn raw_counts_are_recognised() {
        let counts = [[1.0, -32768.0, 32767.0], [0.0, 5.0, -7.0]];
        assert!(raw_16bit_counts(&counts, 1.0));
        let g: Vec<Vec3> = counts.iter().map(|v| v.map(|c| c / 16384.0)).collect();
        assert!(raw_16bit_counts(&g, 1.0 / 16384.0));
        assert!(!raw_16bit_counts(&g, 1.0));
        assert!(!raw_16bit_counts(&[[0.5, 0.0, 0.0]], 1.0));
        assert!(!raw_16bit_counts(&[[32768.0, 0.0, 0.0]], 1.0));
        assert!(!raw_16bit_counts(&[[-32769.0, 0.0, 0.0]], 1.0));
        assert!(!raw_16bit_counts(&[[f64::NAN, 0.0, 0.0]], 1.0));
        assert!(!raw_16bit_counts(&[[f64::INFINITY, 0.0, 0.0]], 1.0));
        assert!(raw_16bit_counts(&[[3.0000001, 0.0, 0.0]], 1.0));
    }
}
