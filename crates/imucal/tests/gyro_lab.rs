//! The lab's real gyro logs (shared data, `lab/`), checked against an independent hand
//! computation with numpy. Each expected value was computed with this script (rows of three
//! numbers, CR/LF/CRLF endings, leading all-zero rows dropped, MPU-9250 counts × 1/131):
//!
//! ```text
//! d = np.array(rows); d = d[first non-zero row:]
//! bias: d.mean(0), d.std(0, ddof=1)
//! drift: r = d − bias; ang = [0, cumsum((r[1:] + r[:-1]) / 2 · 0.02)]
//!        final ang[-1], max |ang|, np.polyfit(t, ang, 1)[0] · 3600 (deg/h)
//! turn:  same on one axis; peak = ang.max() (ang.min() for the −90 turn)
//! ```

use imucal::gyro::{self, Axis, BiasEstimate, TurnKind};
use imucal::io::{read_path, ReadOptions, Table};
use imucal_testdata::shared_file;

const MPU_DPS_PER_LSB: f64 = 1.0 / 131.0;

fn read(rel: &str, scale: f64) -> Option<(Table, Vec<[f64; 3]>)> {
    let path = shared_file(rel)?;
    let opts = ReadOptions {
        scale,
        rate_hz: Some(50.0),
        ..ReadOptions::default()
    };
    let t = read_path(&path, &opts).unwrap();
    let s = t.vec3s().unwrap();
    Some((t, s))
}

fn close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol, "{a} vs {b} (tol {tol})");
}

/// The reference figures of a still log's bias: samples, per-axis mean and std (N−1).
struct Still {
    samples: usize,
    mean: [f64; 3],
    std: [f64; 3],
    tol: f64,
}

/// The bias of the still log `rel` (read at `scale`, with its time stamps when `timed`),
/// checked against `want`; `None` when the shared file is absent.
fn checked_bias(rel: &str, scale: f64, timed: bool, want: Still) -> Option<(Table, BiasEstimate)> {
    let (t, s) = read(rel, scale)?;
    let time = if timed { t.time_s.as_deref() } else { None };
    let b = gyro::estimate_bias(&t.source, &s, time).unwrap();
    assert_eq!(b.samples, want.samples, "{rel}");
    for k in 0..3 {
        close(b.bias[k], want.mean[k], want.tol);
        close(b.std[k], want.std[k], want.tol);
    }
    Some((t, b))
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn mpu9250_ten_second_bias() {
    let want = Still {
        samples: 501,
        mean: [-2.8709451326, 1.2637016044, 0.0324389389],
        std: [0.0627707383, 0.0508516589, 0.054195046],
        tol: 1e-9,
    };
    let Some((_, b)) = checked_bias(
        "lab/xingyuzhou_2020_MPU9250/GYRO_DATA.csv",
        MPU_DPS_PER_LSB,
        true,
        want,
    ) else {
        return;
    };
    close(b.duration_s.unwrap(), 10.0, 1e-12);
    let v = gyro::check_still(&b, Some(gyro::still::datasheet_noise(0.01, 50.0)));
    assert!(v.still, "{:?}", v.warnings);
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn mpu9250_one_hour_drift() {
    let Some((bt, bs)) = read("lab/xingyuzhou_2020_MPU9250/GYRO_DATA.csv", MPU_DPS_PER_LSB) else {
        return;
    };
    let Some((t, s)) = read("lab/xingyuzhou_2020_MPU9250/GYRO_1HR.csv", MPU_DPS_PER_LSB) else {
        return;
    };
    let bias = gyro::estimate_bias(&bt.source, &bs, None).unwrap().bias;
    let d = gyro::drift(&t.source, &s, t.time_s.as_deref().unwrap(), bias).unwrap();
    assert_eq!(s.len(), 180_001);
    close(d.duration_s, 3600.0, 1e-9);
    let fin = [-145.2425606802, 61.4141477351, 191.8995145587];
    let max = [145.2425606802, 62.4257923847, 191.8995145587];
    let rate = [-150.3247524576, 64.2889943075, 190.1836849006];
    for k in 0..3 {
        close(d.final_angle[k], fin[k], 1e-6);
        close(d.max_abs_angle[k], max[k], 1e-6);
        close(d.drift_rate_per_h[k], rate[k], 1e-6);
    }
    // The one-hour log itself is still (the drift is the bias mismatch, not motion).
    let b1 = gyro::estimate_bias(&t.source, &s, t.time_s.as_deref()).unwrap();
    let v = gyro::check_still(&b1, None);
    assert!(v.still, "{:?}", v.warnings);
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn mpu9250_ninety_degree_turns_about_y() {
    let Some((bt, bs)) = read(
        "lab/xingyuzhou_2020_MPU9250/part6_rawgyro.csv",
        MPU_DPS_PER_LSB,
    ) else {
        return;
    };
    let Some((t, s)) = read(
        "lab/xingyuzhou_2020_MPU9250/part6_gyroY90.csv",
        MPU_DPS_PER_LSB,
    ) else {
        return;
    };
    let bias = gyro::estimate_bias(&bt.source, &bs, None).unwrap().bias;
    let ts = t.time_s.as_deref().unwrap();
    let plus = gyro::turn_scale(&t.source, &s, ts, bias, Axis::Y, 90.0).unwrap();
    close(plus.peak_angle, 93.07939022717925, 1e-9);
    close(plus.peak_time_s, 20.32, 1e-9);
    close(plus.scale_factor, 90.0 / 93.07939022717925, 1e-12);
    assert_eq!(plus.kind, TurnKind::Return);
    let minus = gyro::turn_scale(&t.source, &s, ts, bias, Axis::Y, -90.0).unwrap();
    close(minus.peak_angle, -93.04805274946281, 1e-9);
    close(minus.peak_time_s, 11.9, 1e-9);
    let pair = gyro::TurnPair::new(plus, minus).unwrap();
    close(
        pair.scale_factor,
        0.5 * (90.0 / 93.07939022717925 + 90.0 / 93.04805274946281),
        1e-12,
    );
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn a_turn_log_is_not_still() {
    let Some((t, s)) = read(
        "lab/xingyuzhou_2020_MPU9250/part6_gyroX90.csv",
        MPU_DPS_PER_LSB,
    ) else {
        return;
    };
    let b = gyro::estimate_bias(&t.source, &s, t.time_s.as_deref()).unwrap();
    let v = gyro::check_still(&b, None);
    assert!(!v.still);
    assert!(v
        .warnings
        .iter()
        .any(|w| w.to_string().starts_with("axis x")));
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn bno055_start_up_zero_row_is_dropped() {
    // Gyro10sec_data.csv starts with one "0,0,0" row; raw counts (no scale).
    let want = Still {
        samples: 499,
        mean: [-7.7595190381, -17.9138276553, 29.0721442886],
        std: [15.6138867167, 22.5746994976, 22.1238483151],
        tol: 1e-9,
    };
    let Some((t, _)) = checked_bias(
        "lab/jakerevino_2022_BNO055/Gyro10sec_data.csv",
        1.0,
        false,
        want,
    ) else {
        return;
    };
    assert_eq!(t.report.leading_zero_rows, 1);
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn bno055_cr_only_log() {
    // gyro_10sec.csv has CR-only line endings and ", " separators; raw counts.
    let want = Still {
        samples: 498,
        mean: [-14.4417670683, -16.3152610442, 5.8473895582],
        std: [70.8660539902, 51.257143665, 70.5267961634],
        tol: 1e-9,
    };
    checked_bias("lab/jameshuan_2025_BNO055/gyro_10sec.csv", 1.0, false, want);
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn bno055_labelled_putty_log() {
    // gyro_XYZ_hour.txt holds "X: 19, Y: -40, Z: 24" lines; expected values from the lines
    // matching r"X:\s*(-?\d+),\s*Y:\s*(-?\d+),\s*Z:\s*(-?\d+)" with numpy as above.
    let want = Still {
        samples: 2023,
        mean: [-4.72367771, -41.80177954, 11.70242215],
        std: [15.67789866, 22.04854272, 20.16145094],
        tol: 1e-7,
    };
    let Some((_, b)) = checked_bias("lab/kuipman_2022_BNO055/gyro_XYZ_hour.txt", 1.0, true, want)
    else {
        return;
    };
    // White noise (still), though far noisier than the BNO055 datasheet.
    let v = gyro::check_still(&b, Some(gyro::still::datasheet_noise(0.014 * 16.0, 50.0)));
    assert!(v.still && v.noisy, "{:?}", v.warnings);
}
