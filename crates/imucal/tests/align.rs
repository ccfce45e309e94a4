//! `imucal::align`: the magnetometer-to-accelerometer rotation recovered from simulations
//! with known mounting, its standard errors by Monte Carlo, the course's `AlignMasterSlave`
//! reference, and a real ICM-20948 log whose magnetometer axes the data sheet gives.

use imucal::align::{align, AlignOptions, Alignment};
use imucal::core::mat3::{self, Mat3, Vec3};
use imucal::core::Calibration;
use imucal::fit::ellipsoid::{fit_auto, FitOptions};
use imucal::io::{read_path, ColumnSel, ReadOptions};
use imucal::profile::Profile;
use imucal::rotation::{self, AxisMap};
use imucal::sim::tumble::{generate, Config, TumbleData};
use imucal::Error;

/// The samples of a simulated tumble calibrated by the simulation's own truth, so that the
/// only rotation between the frames is the mounting.
fn truth_calibrated(d: &TumbleData) -> (Vec<Vec3>, Vec<Vec3>) {
    let t =
        |f: &Option<imucal::calfile::CalibrationFile>| f.as_ref().unwrap().calibration().unwrap();
    let (ta, tm) = (t(&d.truth.accel), t(&d.truth.mag));
    (
        d.accel_raw.iter().map(|r| ta.apply(*r)).collect(),
        d.mag_raw.iter().map(|r| tm.apply(*r)).collect(),
    )
}

fn mounted(seed: u64, n: usize, w: Vec3, axes: AxisMap) -> (Config, Mat3) {
    let mut c = Config::new(n, seed);
    c.mag_misalignment_rad = w;
    c.mag_axes = axes;
    (c, mat3::mul(&rotation::exp(w), &axes.matrix()))
}

/// The error of an estimate as a rotation vector, radians, accelerometer frame.
fn error(a: &Alignment, truth: &Mat3) -> Vec3 {
    rotation::log(&mat3::mul(&a.rotation, &mat3::transpose(truth)))
}

/// The ICM-20948's mounting (its data sheet's axes) and 2.1° more: the axes are found, the
/// rotation is within 0.3° and 4 standard errors, the dip is the simulated field's.
#[test]
fn recovers_the_simulated_mounting() {
    let icm = Profile::find("icm20948").unwrap();
    let (c, truth) = mounted(11, 4000, [0.02, -0.01, 0.03], icm.mag_axes.unwrap());
    let d = generate(&c).unwrap();
    let (acc, mag) = truth_calibrated(&d);
    let opts = AlignOptions {
        expected_axes: Some((icm.mag_axes.unwrap(), "icm20948".into())),
        ..AlignOptions::default()
    };
    let a = align(&acc, &mag, &opts).unwrap();
    assert_eq!(a.axes.to_string(), "+x,-y,-z");
    assert_eq!(a.axes_match_expected, Some(true));
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    let e = error(&a, &truth);
    assert!(mat3::norm(e).to_degrees() < 0.3, "error {e:?}");
    for (k, ek) in e.iter().enumerate() {
        let z = ek.to_degrees() / a.rotation_std_deg[k];
        assert!(z.abs() < 4.0, "axis {k}: z = {z}");
    }
    assert!((a.residual_angle_deg - mat3::norm([0.02, -0.01, 0.03]).to_degrees()).abs() < 0.3);
    let f = c.field_ut;
    let dip = (f[2] / (f[0] * f[0] + f[1] * f[1]).sqrt())
        .atan()
        .to_degrees();
    assert!(
        (a.dip_deg - dip).abs() < 4.0 * a.dip_std_deg + 0.05,
        "{} vs {dip}",
        a.dip_deg
    );
    // The unaligned compass is wrong by up to a half turn; with the axes only, by about the
    // residual rotation.
    assert!(a.heading.unaligned_max_deg > 170.0);
    assert!(a.heading.axes_only_rms_deg > 0.5 && a.heading.axes_only_rms_deg < 5.0);
    assert!(a.spread.aligned_deg < a.spread.axes_only_deg);
}

/// Over 40 simulated tumbles (seeds drawn per run), about 68 % of the rotation's errors fall
/// inside one reported standard error (three axes each: 120 values).
#[test]
fn standard_errors_cover_the_truth() {
    let base = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(1, |t| t.as_secs());
    let (mut inside, mut all) = (0, 0);
    for trial in 0..40u64 {
        let seed = base.wrapping_mul(1000).wrapping_add(trial);
        let w = [0.03, 0.01 * (trial as f64 % 3.0 - 1.0), -0.02];
        let (c, truth) = mounted(seed, 800, w, AxisMap::IDENTITY);
        let (acc, mag) = truth_calibrated(&generate(&c).unwrap());
        let a = align(&acc, &mag, &AlignOptions::default()).unwrap();
        let e = error(&a, &truth);
        for (ek, se) in e.iter().zip(a.rotation_std_deg) {
            inside += usize::from(ek.to_degrees().abs() <= se);
            all += 1;
        }
    }
    let share = inside as f64 / all as f64;
    println!(
        "align: {inside} of {all} errors inside 1 SE ({:.0} %), seeds from {base}",
        100.0 * share
    );
    assert!(
        (0.55..=0.82).contains(&share),
        "{share} (seeds from {base})"
    );
}

/// A board turned only about the vertical never shows the rotation about up: refused.
#[test]
fn turning_only_about_the_vertical_is_refused() {
    let field = [0.4, 0.0, -0.9];
    let (mut acc, mut mag) = (Vec::new(), Vec::new());
    for k in 0..500 {
        let yaw = rotation::exp([0.0, 0.0, k as f64 * 0.05]);
        let tilt = rotation::exp([1e-6 * (k % 7) as f64, 0.0, 0.0]);
        let body = mat3::transpose(&mat3::mul(&yaw, &tilt));
        acc.push(mat3::mul_vec(&body, [0.0, 0.0, 1.0]));
        mag.push(mat3::mul_vec(&body, field));
    }
    match align(&acc, &mag, &AlignOptions::default()) {
        Err(Error::Degenerate(m)) => assert!(m.contains("tilt the board"), "{m}"),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        align(&acc[..10], &mag[..10], &AlignOptions::default()),
        Err(Error::Degenerate(_))
    ));
    assert!(matches!(
        align(&acc, &mag[..9], &AlignOptions::default()),
        Err(Error::Input(_))
    ));
}

fn read3(rel: &str, cols: [usize; 3]) -> Option<Vec<Vec3>> {
    let path = imucal_testdata::shared_file(rel)?;
    let opts = ReadOptions {
        columns: Some(cols.iter().map(|&c| ColumnSel::Index(c)).collect()),
        keep_zeros: true,
        ..ReadOptions::default()
    };
    Some(read_path(&path, &opts).unwrap().vec3s().unwrap())
}

fn fitted(raw: &[Vec3]) -> Vec<Vec3> {
    let f = fit_auto(raw, &FitOptions::default()).unwrap();
    let c = Calibration::new(f.matrix, f.offset, 1.0).unwrap();
    raw.iter().map(|r| c.apply(*r)).collect()
}

/// The course's section 3 (`shared/data/lab/course_reference_outputs.txt`): each sensor of the
/// course's simulated tumble calibrated, the magnetometer's samples turned by
/// `Rtrue = expm(skew([0.05; -0.03; 0.10]))`. `AlignMasterSlave` returned a rotation
/// 3.36e-3 (Frobenius) from `Rtrue` with the course's calibrations. imucal, with its own
/// calibrations, finds the turn (its rotation takes the turned samples back, so its transpose
/// is `Rtrue`) within its standard errors, and the same rotation, turn removed, as without it.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn course_align_master_slave_reference() {
    let (Some(a_raw), Some(h_raw)) = (
        read3("lab/course_tumble_sim_1000.csv", [1, 2, 3]),
        read3("lab/course_tumble_sim_1000.csv", [4, 5, 6]),
    ) else {
        return;
    };
    let (acc, mag) = (fitted(&a_raw), fitted(&h_raw));
    let r_true = rotation::exp([0.05, -0.03, 0.10]);
    let course_rmis: Mat3 = [
        [0.9944124031, -0.1013919489, -0.0293878422],
        [0.0998332904, 0.9937279325, -0.0503796609],
        [0.0343116117, 0.0471642747, 0.9982976733],
    ];
    let frob = |a: &Mat3, b: &Mat3| -> f64 {
        (0..3)
            .flat_map(|i| (0..3).map(move |j| (a[i][j] - b[i][j]).powi(2)))
            .sum::<f64>()
            .sqrt()
    };
    assert!((frob(&course_rmis, &r_true) - 3.36e-3).abs() < 5e-5);
    let turned: Vec<Vec3> = mag.iter().map(|m| mat3::mul_vec(&r_true, *m)).collect();
    let a = align(&acc, &turned, &AlignOptions::default()).unwrap();
    let est = mat3::transpose(&a.rotation);
    let e = rotation::log(&mat3::mul(&est, &mat3::transpose(&r_true)));
    println!(
        "align on the course data: ||R - Rtrue||_F = {:.3e} (course 3.360e-3), error {:.3} deg, angle_std_deg {:.3}",
        frob(&est, &r_true),
        mat3::norm(e).to_degrees(),
        a.angle_std_deg
    );
    assert!(
        mat3::norm(e).to_degrees() < 3.0 * a.angle_std_deg,
        "{e:?} vs {}",
        a.angle_std_deg
    );
    assert!(frob(&est, &course_rmis) < 3.0 * a.angle_std_deg.to_radians() * 2f64.sqrt() + 3.36e-3);
    assert_eq!(a.axes, AxisMap::IDENTITY);
    let plain = align(&acc, &mag, &AlignOptions::default()).unwrap();
    let back = mat3::mul(&a.rotation, &r_true);
    assert!(mat3::max_abs_diff(&back, &plain.rotation) < 1e-9);
    assert!(plain.residual_angle_deg < 3.0 * plain.angle_std_deg);
}

/// jremington's ICM-20948 calibration logs (accelerometer and magnetometer printed together,
/// 300 rows each): the AK09916's data-sheet axes `+x,-y,-z` are found, with a small residual
/// rotation, and the dip of a mid-latitude place.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn real_icm20948_axes_are_the_data_sheets() {
    let (Some(a_raw), Some(m_raw)) = (
        read3("magnetometer/icm20948_acc.csv", [1, 2, 3]),
        read3("magnetometer/icm20948_mag.csv", [1, 2, 3]),
    ) else {
        return;
    };
    let icm = Profile::find("icm20948").unwrap();
    let opts = AlignOptions {
        expected_axes: Some((icm.mag_axes.unwrap(), "icm20948".into())),
        ..AlignOptions::default()
    };
    let a = align(&fitted(&a_raw), &fitted(&m_raw), &opts).unwrap();
    assert_eq!(a.axes.to_string(), "+x,-y,-z");
    assert_eq!(a.axes_match_expected, Some(true));
    assert!(a.residual_angle_deg < 5.0, "{}", a.residual_angle_deg);
    assert!((55.0..75.0).contains(&a.dip_deg), "{}", a.dip_deg);
    assert!(
        a.spread.unaligned_deg > 20.0 && a.spread.aligned_deg < 5.0,
        "{:?}",
        a.spread
    );
    // Without the axis flip the compass would point the wrong way.
    assert!(a.heading.unaligned_rms_deg > 60.0);
}
