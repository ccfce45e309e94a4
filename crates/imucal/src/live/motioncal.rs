//! PJRC MotionCal's four quality figures (its `quality.c` and `magcal.c`), computed on
//! imucal's 100 equal-area regions ([`crate::sphere`]) for comparison with the figures
//! imucal judges by. For `N` calibrated samples `vᵢ` (output units) with norms `|vᵢ|`:
//!
//! * **gaps** (%): over the 100 regions, an empty region counts 1, a region with one sample
//!   0.2, with two 0.01, with more 0 (so 100 empty regions are 100 %);
//! * **variance** (%): `100 · std(|v|) / mean(|v|)` (the population standard deviation);
//! * **wobble** (%): `R = mean(|v|)`; for each occupied region the mean of its samples less
//!   `R` times the region's centre direction (the pole for the two polar caps); the mean of those offsets over the occupied
//!   regions, `100 · |mean offset| / R` (a sphere off centre, or filled on one side only);
//! * **fit error** (%): MotionCal's `100 · √(Σ(|vᵢ|² − F²)² / N) / (2F²)`, `F` the field of
//!   the fit (to first order the RMS radial residual over `F`).
//!
//! Its "Send Cal" button enables when gaps < 15 %, variance < 4.5 %, wobble < 4 % and fit
//! error < 5 % ([`SEND_CAL`]).

use serde::Serialize;

use crate::core::mat3::{self, Vec3};
use crate::sphere::{region, region_centre, REGIONS};

/// MotionCal's "Send Cal" limits, percent: gaps, variance, wobble, fit error.
pub const SEND_CAL: [f64; 4] = [15.0, 4.5, 4.0, 5.0];

/// MotionCal's figures, percent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MotionCal {
    /// Gaps, % (empty region 1, one sample 0.2, two 0.01).
    pub gaps_percent: f64,
    /// `std(|v|) / mean(|v|)`, %.
    pub variance_percent: f64,
    /// The region means' offset from the ideal sphere over its radius, %.
    pub wobble_percent: f64,
    /// MotionCal's algebraic fit error, %.
    pub fit_error_percent: f64,
    /// All four under [`SEND_CAL`]: MotionCal would enable its "Send Cal" button.
    pub send_cal: bool,
}

/// Sums over calibrated samples from which [`MotionCal`] is read; add samples one at a time.
#[derive(Debug, Clone)]
pub struct MotionCalSums {
    count: [u64; REGIONS],
    sum: [Vec3; REGIONS],
    n: u64,
    norm: f64,
    norm2: f64,
    field: f64,
    algebraic2: f64,
}

impl MotionCalSums {
    /// Empty sums, for a fit of field `field` (output units, the fit error's `F`).
    pub fn new(field: f64) -> MotionCalSums {
        MotionCalSums {
            count: [0; REGIONS],
            sum: [[0.0; 3]; REGIONS],
            n: 0,
            norm: 0.0,
            norm2: 0.0,
            field,
            algebraic2: 0.0,
        }
    }

    /// Adds one calibrated sample (output units).
    pub fn add(&mut self, v: Vec3) {
        let r = region(v);
        self.count[r] += 1;
        self.sum[r] = mat3::add(self.sum[r], v);
        let n2 = mat3::dot(v, v);
        self.n += 1;
        self.norm += n2.sqrt();
        self.norm2 += n2;
        let e = n2 - self.field * self.field;
        self.algebraic2 += e * e;
    }

    /// Samples per region ([`crate::sphere::region`] numbering).
    pub fn regions(&self) -> &[u64; REGIONS] {
        &self.count
    }

    /// The four figures; all 100 % without samples.
    pub fn figures(&self) -> MotionCal {
        if self.n == 0 {
            return MotionCal {
                gaps_percent: 100.0,
                variance_percent: 100.0,
                wobble_percent: 100.0,
                fit_error_percent: 100.0,
                send_cal: false,
            };
        }
        let gaps_percent: f64 = self
            .count
            .iter()
            .map(|&c| match c {
                0 => 1.0,
                1 => 0.2,
                2 => 0.01,
                _ => 0.0,
            })
            .sum::<f64>()
            * (100.0 / REGIONS as f64);
        let n = self.n as f64;
        let mean = self.norm / n;
        let var = (self.norm2 / n - mean * mean).max(0.0);
        let variance_percent = 100.0 * var.sqrt() / mean;
        let (mut off, mut occupied) = ([0.0; 3], 0usize);
        for k in 0..REGIONS {
            if self.count[k] > 0 {
                let m = mat3::scale(self.sum[k], 1.0 / self.count[k] as f64);
                off = mat3::add(off, mat3::sub(m, mat3::scale(ideal(k), mean)));
                occupied += 1;
            }
        }
        let wobble_percent = 100.0 * mat3::norm(off) / occupied as f64 / mean;
        let f2 = self.field * self.field;
        let fit_error_percent = 100.0 * (self.algebraic2 / n).sqrt() / (2.0 * f2);
        let figures = [
            gaps_percent,
            variance_percent,
            wobble_percent,
            fit_error_percent,
        ];
        MotionCal {
            gaps_percent,
            variance_percent,
            wobble_percent,
            fit_error_percent,
            send_cal: figures.iter().zip(SEND_CAL).all(|(f, l)| *f < l),
        }
    }
}

/// The ideal direction of region `k`: its centre, the pole itself for the two polar caps
/// (as MotionCal's `sphereideal`).
fn ideal(k: usize) -> Vec3 {
    match k {
        0 => [0.0, 0.0, 1.0],
        k if k == REGIONS - 1 => [0.0, 0.0, -1.0],
        k => region_centre(k),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sums(samples: &[Vec3], field: f64) -> MotionCal {
        let mut s = MotionCalSums::new(field);
        samples.iter().for_each(|v| s.add(*v));
        s.figures()
    }

    /// Ten samples at each region's centre on a sphere of radius 2: no gaps, no variance,
    /// no wobble, no fit error; "Send Cal" enabled.
    #[test]
    fn a_perfect_sphere_scores_zero() {
        let pts: Vec<Vec3> = (0..REGIONS)
            .flat_map(|k| std::iter::repeat_n(mat3::scale(ideal(k), 2.0), 10))
            .collect();
        let m = sums(&pts, 2.0);
        assert_eq!(m.gaps_percent, 0.0);
        assert!(m.variance_percent < 1e-9, "{m:?}");
        assert!(m.wobble_percent < 1e-9, "{m:?}");
        assert!(m.fit_error_percent < 1e-9, "{m:?}");
        assert!(m.send_cal);
    }

    /// Closed forms: one sample in 50 regions and two in 10 (40 empty) give gaps
    /// 40 + 50·0.2 + 10·0.01 = 50.1 %; half the samples at radius 1 and half at 3 give
    /// variance 100·1/2 = 50 %; samples of radius R shifted by d along x give wobble
    /// 100·d/R (every region mean moves by d); radius 1.1 against a field of 1 gives a fit
    /// error of 100·(1.21 − 1)/2 = 10.5 %.
    #[test]
    fn closed_forms() {
        let c = ideal;
        let mut pts: Vec<Vec3> = (0..50).map(c).collect();
        for k in 50..60 {
            pts.push(c(k));
            pts.push(c(k));
        }
        assert!((sums(&pts, 1.0).gaps_percent - 50.1).abs() < 1e-9);
        let pts: Vec<Vec3> = (0..REGIONS)
            .flat_map(|k| [mat3::scale(c(k), 1.0), mat3::scale(c(k), 3.0)])
            .collect();
        assert!((sums(&pts, 2.0).variance_percent - 50.0).abs() < 1e-9);
        // A small shift keeps every centre in its region, so every region mean moves by d.
        let (r, d) = (10.0, 0.01);
        let pts: Vec<Vec3> = (0..REGIONS)
            .map(|k| mat3::add(mat3::scale(c(k), r), [d, 0.0, 0.0]))
            .collect();
        let m = sums(&pts, r);
        let mean: f64 = pts.iter().map(|p| mat3::norm(*p)).sum::<f64>() / pts.len() as f64;
        assert!((m.wobble_percent - 100.0 * d / mean).abs() < 1e-9, "{m:?}");
        let pts: Vec<Vec3> = (0..REGIONS).map(|k| mat3::scale(c(k), 1.1)).collect();
        let m = sums(&pts, 1.0);
        assert!((m.fit_error_percent - 10.5).abs() < 1e-9, "{m:?}");
        assert!(!m.send_cal);
    }
}
