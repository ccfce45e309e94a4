//! The sphere of directions cut into [`REGIONS`] equal-area regions: which region a direction
//! is in, and each region's bounds and centre. `fit::coverage` counts the regions a fit's
//! samples reach and `plot::tumble` draws them; both take the regions from here, on the floor
//! below both (it uses only `core::mat3`).

use crate::core::mat3::{self, Vec3};

/// Rings of the equal-area partition of the sphere, from +z to −z: the number of regions in
/// each ring (a polar cap, then rings whose regions are roughly square).
pub(crate) const RINGS: [usize; 10] = [1, 6, 11, 15, 17, 17, 15, 11, 6, 1];

/// The number of equal-area regions of the sphere of directions that coverage is counted in.
pub const REGIONS: usize = 100;

/// The equal-area region (`0..REGIONS`) of the direction `v` (any length; the zero vector is
/// region 0). Ring `j` spans `z` from `1 − 2Cⱼ/100` down to `1 − 2Cⱼ₊₁/100` (`Cⱼ` the regions
/// before it), which by Archimedes' theorem holds exactly its share of the area, and splits
/// into equal longitude sectors.
pub fn region(v: Vec3) -> usize {
    ring(v).map_or(0, |(j, start)| sector(v, j, start))
}

/// The ring (`0..RINGS.len()`) of the direction `v` and the index of its first region; `None`
/// for the zero vector (and NaN), which [`region`] puts in region 0.
#[inline]
pub(crate) fn ring(v: Vec3) -> Option<(usize, usize)> {
    let n = mat3::norm(v);
    if n.is_nan() || n <= 0.0 {
        return None;
    }
    let z = (v[2] / n).clamp(-1.0, 1.0);
    let c = (1.0 - z) * 0.5 * REGIONS as f64;
    let mut start = 0;
    for (j, count) in RINGS.iter().enumerate() {
        if c < (start + count) as f64 || j == RINGS.len() - 1 {
            return Some((j, start));
        }
        start += count;
    }
    None
}

/// The region of `v` in ring `j` starting at region `start`: its longitude sector.
#[inline]
pub(crate) fn sector(v: Vec3, j: usize, start: usize) -> usize {
    let count = RINGS[j];
    let phi = v[1].atan2(v[0]).rem_euclid(std::f64::consts::TAU);
    let k = ((phi / std::f64::consts::TAU) * count as f64) as usize;
    start + k.min(count - 1)
}

/// The bounds of `region` (`0..REGIONS`): `(z_low, z_high)` of its ring (the direction's
/// component along the sensor's z axis, which is equal-area by Archimedes' theorem) and
/// `(from, to)` of its longitude sector in degrees (`atan2(y, x)` in `0..360`). Plotted
/// with the longitude across and `z` up (Lambert's cylindrical equal-area projection),
/// every region is a rectangle of the same area.
pub fn region_bounds(region: usize) -> ((f64, f64), (f64, f64)) {
    let mut start = 0;
    for count in RINGS {
        if region < start + count {
            let z_high = 1.0 - (2 * start) as f64 / REGIONS as f64;
            let z_low = 1.0 - (2 * (start + count)) as f64 / REGIONS as f64;
            let k = (region - start) as f64;
            let w = 360.0 / count as f64;
            return ((z_low, z_high), (k * w, (k + 1.0) * w));
        }
        start += count;
    }
    ((-1.0, -1.0), (0.0, 360.0))
}

/// The centre direction of `region` (a unit vector).
pub fn region_centre(region: usize) -> Vec3 {
    let mut start = 0;
    for count in RINGS {
        if region < start + count {
            let z = 1.0 - (2 * start + count) as f64 / REGIONS as f64;
            let phi = ((region - start) as f64 + 0.5) / count as f64 * std::f64::consts::TAU;
            let r = (1.0 - z * z).max(0.0).sqrt();
            return [r * phi.cos(), r * phi.sin(), z];
        }
        start += count;
    }
    [0.0, 0.0, -1.0]
}
