//! Magnetometer-to-accelerometer alignment: the rotation that takes the magnetometer's
//! frame onto the accelerometer's, and the dip angle, from calibrated samples of both
//! sensors taken together (a tumble, or still poses).
//!
//! # The invariant
//!
//! Gravity and the Earth's field are fixed in the world, so in every pose the angle between
//! them is the same. With `u_i` the unit up direction the calibrated accelerometer reads
//! (a MEMS accelerometer reads +1 g pointing up when still) and `m_i` the unit field
//! direction the calibrated magnetometer reads, both in their own frames,
//!
//! ```text
//! u_i · R m_i = s = −sin δ      for every sample i,
//! ```
//!
//! where `R` (a rotation: magnetometer frame → accelerometer frame) and the dip `δ` (the
//! field's inclination below the horizon, positive in the northern hemisphere) are unknown.
//! [`align`] minimises `Σ (u_i · R m_i − s)²` over `R` and `s`:
//!
//! 1. **Axes first.** All 24 rotations of the axes by multiples of 90° ([`AxisMap::all`]) are
//!    scored by the spread of `u · P m`; the best few are refined by Gauss–Newton and the
//!    best refined solution is kept. A part mounted with reversed axes (the ICM-20948's
//!    AK09916: `+x,-y,-z`) is found without a starting guess, whatever the sign convention.
//! 2. **Refinement** on every sample kept, with a left perturbation `R ← exp(δ) R`; samples
//!    whose residual is beyond 5 robust standard deviations are dropped once and the fit is
//!    repeated.
//! 3. **Report** `R = exp(w) P`: the axis map `P` nearest to `R` and the small residual
//!    rotation `w` (the physical misalignment, radians, in the accelerometer's frame).
//!
//! A reflection (`−R`) fits the invariant as well as `R`, with `s` reversed; imucal only
//! considers rotations, so a magnetometer whose frame is a mirror image of the
//! accelerometer's (one axis reversed alone) shows as a dip of the wrong sign for the place.
//!
//! # Uncertainty
//!
//! The standard errors come from the larger (by the rotation part's trace) of two
//! covariances: `σ² (JᵀJ)⁻¹` with `σ` the residual scatter, and a cluster-robust sandwich
//! over contiguous blocks of the log, which holds when the errors are correlated in time
//! ([`Alignment::standard_errors`] says which). A direction about which the rotation is
//! uncertain by more than [`REFUSE_STD_DEG`] is refused ([`Error::Degenerate`]): gravity
//! must take several directions in the board's frame (a board turned only about the
//! vertical leaves the rotation about up undetermined).
//!
//! # Example
//!
//! ```
//! use imucal::align::{align, AlignOptions};
//! use imucal::core::mat3;
//! use imucal::rotation::{exp, AxisMap};
//!
//! // A board tumbled through many poses; its magnetometer reads y and z reversed and sits
//! // 1° off about x.
//! let mount = mat3::mul(&exp([1f64.to_radians(), 0.0, 0.0]), &AxisMap::parse("+x,-y,-z")?.matrix());
//! let (up, field) = ([0.0, 0.0, 1.0], [0.4226, 0.0, -0.9063]); // world: up, and a field 65° down
//! let (mut accel, mut mag) = (Vec::new(), Vec::new());
//! for k in 0..300 {
//!     let t = k as f64;
//!     let pose = mat3::transpose(&exp([(0.7 * t).sin() * 3.0, (0.3 * t).cos() * 3.0, 0.1 * t]));
//!     accel.push(mat3::mul_vec(&pose, up));
//!     mag.push(mat3::mul_vec(&mat3::transpose(&mount), mat3::mul_vec(&pose, field)));
//! }
//! let a = align(&accel, &mag, &AlignOptions::default())?;
//! assert_eq!(a.axes.to_string(), "+x,-y,-z");
//! assert!((a.residual_angle_deg - 1.0).abs() < 1e-6);
//! assert!((a.dip_deg - 65.0).abs() < 0.1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod heading;
mod solve;

use nalgebra::Matrix3;
use serde::Serialize;

use crate::core::mat3::{self, Mat3, Vec3};
use crate::error::{Error, Result};
use crate::rotation::{self, AxisMap};
use crate::warning::Warning;

/// Fewest samples (after the gates) an alignment takes.
pub const MIN_SAMPLES: usize = 20;
/// A rotation uncertain by more than this about some direction, degrees, is refused.
pub const REFUSE_STD_DEG: f64 = 5.0;
/// A rotation uncertain by more than this about some direction, degrees, is warned about.
pub const WARN_STD_DEG: f64 = 1.0;
/// An up–field angle scattering more than this after alignment, degrees, is warned about.
pub const WARN_SPREAD_DEG: f64 = 3.0;
/// The least scatter of `u · R m` (radians of direction noise) assumed when judging whether
/// the samples determine the rotation: a good MEMS pair's directions scatter more.
const DIRECTION_NOISE: f64 = 2e-3;
/// Samples scored in the search over axis maps (evenly spaced over a longer log).
const SEARCH_SAMPLES: usize = 4000;

/// What [`align`] takes besides the samples.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignOptions {
    /// Samples whose accelerometer norm is more than this fraction off the median norm (or 3
    /// robust standard deviations of the norm, when more) are left out (the board was
    /// accelerating, so the reading is not up).
    pub max_accel_deviation: f64,
    /// Samples whose magnetometer norm is more than this fraction off the median (or 3 robust
    /// standard deviations, when more) are left out (a disturbance).
    pub max_mag_deviation: f64,
    /// Contiguous blocks of the cluster-robust covariance (fewer when the log is short).
    pub blocks: usize,
    /// The axes a data sheet gives (`accel = P · mag`), with the profile's name: a different
    /// finding is warned about.
    pub expected_axes: Option<(AxisMap, String)>,
}

impl Default for AlignOptions {
    fn default() -> AlignOptions {
        AlignOptions {
            max_accel_deviation: 0.05,
            max_mag_deviation: 0.10,
            blocks: 40,
            expected_axes: None,
        }
    }
}

/// The scatter of the angle between up and the field, degrees (standard deviation over the
/// samples kept), with the frames taken three ways.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// The magnetometer's frame taken as the accelerometer's (no alignment).
    pub unaligned_deg: f64,
    /// With the axis map only.
    pub axes_only_deg: f64,
    /// With the full rotation.
    pub aligned_deg: f64,
}

/// What the alignment changes in a tilt-compensated compass's heading, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeadingError {
    /// RMS heading error of the unaligned compass (the aligned one taken as right).
    pub unaligned_rms_deg: f64,
    /// Largest heading error of the unaligned compass.
    pub unaligned_max_deg: f64,
    /// RMS heading error when only the axis map is applied (what the small residual
    /// rotation costs).
    pub axes_only_rms_deg: f64,
    /// Largest heading error with the axis map only.
    pub axes_only_max_deg: f64,
    /// RMS over the samples of the aligned compass's heading standard deviation, from the
    /// rotation's standard errors.
    pub aligned_std_deg: f64,
}

/// An estimated alignment (see the module docs). Angles in degrees unless named `_rad`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Alignment {
    /// `R`, magnetometer frame → accelerometer frame: `field_accel = R · field_mag`.
    pub rotation: Mat3,
    /// The axis map nearest to `R` (`accel = P · mag`), e.g. `+x,-y,-z`.
    pub axes: AxisMap,
    /// The residual rotation `w` (`R = exp(w) P`), radians, accelerometer frame.
    pub residual_rotation_vector_rad: Vec3,
    /// `|w|`, degrees: the mounting error beyond the axis map.
    pub residual_angle_deg: f64,
    /// `w / |w|` (zero when `|w|` is 0).
    pub residual_axis: Vec3,
    /// Standard errors of the rotation about the accelerometer's x, y and z axes, degrees.
    pub rotation_std_deg: Vec3,
    /// `√(trace Cov(w))`, degrees: the RMS size of the rotation's error.
    pub angle_std_deg: f64,
    /// The dip (inclination of the field below the horizon), degrees.
    pub dip_deg: f64,
    /// Its standard error.
    pub dip_std_deg: f64,
    /// The angle between up and the field, degrees (`90 + dip`).
    pub up_field_angle_deg: f64,
    /// The scatter of the up–field angle before and after.
    pub spread: Spread,
    /// The compass heading's error before and after.
    pub heading: HeadingError,
    /// Samples given.
    pub samples: usize,
    /// Samples used in the final fit.
    pub used: usize,
    /// Left out: the accelerometer's norm was off (moving).
    pub dropped_moving: usize,
    /// Left out: the magnetometer's norm was off (disturbed).
    pub dropped_disturbed: usize,
    /// Left out: residual beyond 5 robust standard deviations.
    pub outliers: usize,
    /// Degrees of freedom of the residual (`used − 4`).
    pub degrees_of_freedom: usize,
    /// How the standard errors were estimated.
    pub standard_errors: String,
    /// The data sheet's axes, when a profile gave them.
    pub expected_axes: Option<String>,
    /// Whether the axes found are the data sheet's.
    pub axes_match_expected: Option<bool>,
    /// Verdicts on the data.
    pub warnings: Vec<Warning>,
}

fn unit(v: Vec3) -> Vec3 {
    mat3::scale(v, 1.0 / mat3::norm(v))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The up–field angle of each sample with the field taken through `r`, degrees: std.
fn spread_deg(u: &[Vec3], m: &[Vec3], r: &Mat3) -> f64 {
    crate::stats::mean_std(u.iter().zip(m).map(|(ui, mi)| {
        mat3::dot(*ui, mat3::mul_vec(r, *mi))
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }))
    .std
}

/// Estimates the alignment of `mag` onto `accel` (calibrated samples taken together, any
/// units: only directions and norms relative to their medians are used).
///
/// Errors: [`Error::Input`] for logs of different lengths or a non-finite or zero sample;
/// [`Error::Degenerate`] when fewer than [`MIN_SAMPLES`] samples pass the gates or the
/// samples do not determine the rotation (the message says what to record).
pub fn align(accel: &[Vec3], mag: &[Vec3], opts: &AlignOptions) -> Result<Alignment> {
    if accel.len() != mag.len() {
        return Err(Error::Input(format!(
            "the accelerometer has {} samples and the magnetometer {}: alignment takes \
             samples taken together, one of each per row",
            accel.len(),
            mag.len()
        )));
    }
    for (i, (a, m)) in accel.iter().zip(mag).enumerate() {
        let bad = |v: &Vec3| !v.iter().all(|c| c.is_finite()) || mat3::norm(*v) == 0.0;
        if bad(a) || bad(m) {
            return Err(Error::Input(format!(
                "sample {} is zero or not finite (accelerometer {a:?}, magnetometer {m:?})",
                i + 1
            )));
        }
    }
    let n = accel.len();
    if n < MIN_SAMPLES {
        return Err(Error::Degenerate(format!(
            "{n} samples: alignment needs at least {MIN_SAMPLES} taken in different poses"
        )));
    }
    let na: Vec<f64> = accel.iter().map(|v| mat3::norm(*v)).collect();
    let nm: Vec<f64> = mag.iter().map(|v| mat3::norm(*v)).collect();
    let (ma, mm) = (median(na.clone()), median(nm.clone()));
    // A noisy sensor's norm scatters by its noise even when still: the gates are never
    // tighter than 3 robust standard deviations of the norm.
    let gate = |norms: &[f64], mid: f64, floor: f64| {
        let mad = median(norms.iter().map(|x| (x / mid - 1.0).abs()).collect());
        floor.max(3.0 * 1.4826 * mad)
    };
    let (gate_a, gate_m) = (
        gate(&na, ma, opts.max_accel_deviation),
        gate(&nm, mm, opts.max_mag_deviation),
    );
    let (mut u, mut m) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let (mut moving, mut disturbed) = (0, 0);
    for i in 0..n {
        let off_a = (na[i] / ma - 1.0).abs() > gate_a;
        let off_m = (nm[i] / mm - 1.0).abs() > gate_m;
        moving += usize::from(off_a);
        disturbed += usize::from(off_m && !off_a);
        if !off_a && !off_m {
            u.push(unit(accel[i]));
            m.push(unit(mag[i]));
        }
    }
    let too_few = |k: usize| {
        Error::Degenerate(format!(
            "{k} of {n} samples are usable ({moving} moving, {disturbed} disturbed): alignment \
             needs at least {MIN_SAMPLES}; turn the board slowly through many poses, away from iron"
        ))
    };
    if u.len() < MIN_SAMPLES {
        return Err(too_few(u.len()));
    }
    let step = u.len().div_ceil(SEARCH_SAMPLES);
    let (su, sm): (Vec<Vec3>, Vec<Vec3>) = u
        .iter()
        .zip(&m)
        .step_by(step)
        .map(|(a, b)| (*a, *b))
        .unzip();
    let undetermined = || {
        Error::Degenerate(
            "the samples do not determine the rotation: gravity must take several directions \
             in the board's frame (tilt the board about two horizontal axes, not only turn it \
             about the vertical)"
                .into(),
        )
    };
    let first = solve::search(&su, &sm).ok_or_else(undetermined)?;
    let mut sol = solve::refine(&u, &m, &first.rotation, 60).ok_or_else(undetermined)?;
    let residuals: Vec<f64> = u
        .iter()
        .zip(&m)
        .map(|(ui, mi)| mat3::dot(*ui, mat3::mul_vec(&sol.rotation, *mi)) - sol.cos_angle)
        .collect();
    let robust = 1.4826 * median(residuals.iter().map(|r| r.abs()).collect());
    let limit = 5.0 * robust.max(1e-12);
    let outliers = residuals.iter().filter(|r| r.abs() > limit).count();
    if outliers > 0 {
        let keep: Vec<bool> = residuals.iter().map(|r| r.abs() <= limit).collect();
        let pick = |v: &[Vec3]| -> Vec<Vec3> {
            v.iter()
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(x, _)| *x)
                .collect()
        };
        u = pick(&u);
        m = pick(&m);
        if u.len() < MIN_SAMPLES {
            return Err(too_few(u.len()));
        }
        sol = solve::refine(&u, &m, &sol.rotation, 60).ok_or_else(undetermined)?;
    }
    let cov = solve::covariance(&u, &m, &sol, opts.blocks).ok_or_else(undetermined)?;
    let cov_w: Matrix3<f64> = cov.matrix.fixed_view::<3, 3>(0, 0).into_owned();
    let eig = cov_w.symmetric_eigen();
    let (worst, worst_k) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .map(|(k, &l)| (l, k))
        .fold((f64::NEG_INFINITY, 0), |a, b| if b.0 > a.0 { b } else { a });
    // Noiseless or nearly noiseless samples make every standard error small; the data
    // still cannot determine a direction whose information is tiny. Judge determinacy with
    // at least DIRECTION_NOISE of scatter in `u · R m`.
    let floor = cov.information_inverse * DIRECTION_NOISE.powi(2);
    let floor_worst = floor
        .fixed_view::<3, 3>(0, 0)
        .into_owned()
        .symmetric_eigen();
    let (fl, fk) = floor_worst
        .eigenvalues
        .iter()
        .enumerate()
        .map(|(k, &l)| (l, k))
        .fold((f64::NEG_INFINITY, 0), |a, b| if b.0 > a.0 { b } else { a });
    let (worst, worst_dir): (f64, Vec3) = if fl > worst || !fl.is_finite() {
        (
            fl,
            std::array::from_fn(|i| floor_worst.eigenvectors[(i, fk)]),
        )
    } else {
        (
            worst,
            std::array::from_fn(|i| eig.eigenvectors[(i, worst_k)]),
        )
    };
    let worst_std_deg = worst.max(0.0).sqrt().to_degrees();
    if !worst_std_deg.is_finite() || worst_std_deg > REFUSE_STD_DEG {
        return Err(Error::Degenerate(format!(
            "the rotation about the direction ({:.2}, {:.2}, {:.2}) of the accelerometer's frame \
             is not determined (standard error {worst_std_deg:.1} deg, the limit is \
             {REFUSE_STD_DEG} deg): tilt the board about two horizontal axes so that gravity \
             takes many directions in its frame, then align again",
            worst_dir[0], worst_dir[1], worst_dir[2]
        )));
    }

    let axes = AxisMap::nearest(&sol.rotation);
    let p = axes.matrix();
    let w = rotation::log(&mat3::mul(&sol.rotation, &mat3::transpose(&p)));
    let angle = mat3::norm(w);
    let s = sol.cos_angle.clamp(-1.0, 1.0);
    let dip = (-s).asin();
    let var_s = cov.matrix[(3, 3)].max(0.0);
    let dip_std = if dip.cos() > 1e-6 {
        var_s.sqrt() / dip.cos()
    } else {
        f64::INFINITY
    };
    let (unaligned_rms, unaligned_max) =
        heading::change_deg(&u, &m, &mat3::IDENTITY, &sol.rotation);
    let (axes_rms, axes_max) = heading::change_deg(&u, &m, &p, &sol.rotation);
    let spread = Spread {
        unaligned_deg: spread_deg(&u, &m, &mat3::IDENTITY),
        axes_only_deg: spread_deg(&u, &m, &p),
        aligned_deg: spread_deg(&u, &m, &sol.rotation),
    };

    let mut warnings = Vec::new();
    if moving + disturbed > 0 {
        warnings.push(Warning::AlignSamplesDropped {
            moving,
            disturbed,
            of: n,
        });
    }
    if worst_std_deg > WARN_STD_DEG {
        warnings.push(Warning::AlignWeak {
            std_deg: worst_std_deg,
            direction: worst_dir,
        });
    }
    if spread.aligned_deg > WARN_SPREAD_DEG {
        warnings.push(Warning::AlignSpread {
            spread_deg: spread.aligned_deg,
        });
    }
    let (expected_axes, axes_match_expected) = match &opts.expected_axes {
        Some((e, name)) => {
            if *e != axes {
                warnings.push(Warning::AlignAxesDiffer {
                    found: axes.to_string(),
                    expected: e.to_string(),
                    profile: name.clone(),
                });
            }
            (Some(e.to_string()), Some(*e == axes))
        }
        None => (None, None),
    };
    let used = u.len();
    Ok(Alignment {
        rotation: sol.rotation,
        axes,
        residual_rotation_vector_rad: w,
        residual_angle_deg: angle.to_degrees(),
        residual_axis: if angle > 0.0 {
            mat3::scale(w, 1.0 / angle)
        } else {
            [0.0; 3]
        },
        rotation_std_deg: std::array::from_fn(|k| cov_w[(k, k)].max(0.0).sqrt().to_degrees()),
        angle_std_deg: cov_w.trace().max(0.0).sqrt().to_degrees(),
        dip_deg: dip.to_degrees(),
        dip_std_deg: dip_std.to_degrees(),
        up_field_angle_deg: s.acos().to_degrees(),
        spread,
        heading: HeadingError {
            unaligned_rms_deg: unaligned_rms,
            unaligned_max_deg: unaligned_max,
            axes_only_rms_deg: axes_rms,
            axes_only_max_deg: axes_max,
            aligned_std_deg: heading::std_deg(&u, &m, &sol.rotation, &cov_w),
        },
        samples: n,
        used,
        dropped_moving: moving,
        dropped_disturbed: disturbed,
        outliers,
        degrees_of_freedom: used.saturating_sub(4),
        standard_errors: match cov.blocks {
            Some(k) => {
                format!("cluster-robust over {k} contiguous blocks (errors correlated in time)")
            }
            None => "independent errors (residual scatter)".into(),
        },
        expected_axes,
        axes_match_expected,
        warnings,
    })
}
