//! Multi-position calibration (accelerometer and gyroscope together) on the Xsens MTi logs
//! of Tedaldi et al. (imu_tk's test data), against imu_tk's own results, and on simulated
//! sessions with known truth.

use std::path::Path;

use imucal::io::{read_path_vec3s, ColumnSel, ReadOptions};
use imucal::multipos::{self, BiasMode, Logs, Options};

/// imu_tk's output on these logs (`xsens_acc_imu_tk.calib`, `xsens_gyro_imu_tk.calib` in the
/// shared data, as listed in PROVENANCE.tsv): `T` row-major, `K` diagonal, `b` in LSB.
const IMU_TK_ACC_T: [[f64; 3]; 3] = [
    [1.0, -0.0033593, -0.00890639],
    [0.0, 1.0, -0.0213341],
    [0.0, 0.0, 1.0],
];
const IMU_TK_ACC_K: [f64; 3] = [0.00241278, 0.00242712, 0.00241168];
const IMU_TK_ACC_B: [f64; 3] = [33124.2, 33275.2, 32364.4];
const IMU_TK_GYRO_T: [[f64; 3]; 3] = [
    [1.0, 0.00593634, 0.00111101],
    [0.00808812, 1.0, -0.0535569],
    [0.0253067, -0.0025513, 1.0],
];
const IMU_TK_GYRO_K: [f64; 3] = [0.000209295, 0.000209899, 0.000209483];
const IMU_TK_GYRO_B: [f64; 3] = [32777.1, 32459.8, 32511.8];
/// imu_tk's test program's gravity (m/s²) and initial still period (s).
const IMU_TK_G: f64 = 9.81744;
const IMU_TK_INIT_S: f64 = 50.0;

fn read(path: &Path) -> (Vec<[f64; 3]>, Vec<f64>) {
    let opts = ReadOptions {
        columns: Some(ColumnSel::parse_list("2,3,4").unwrap()),
        time_column: Some(ColumnSel::Index(1)),
        ..ReadOptions::default()
    };
    let log = read_path_vec3s(path, &opts).unwrap();
    (log.samples, log.time_s.unwrap())
}

#[test]
fn xsens_agrees_with_imu_tk() {
    let (Some(acc), Some(gyro)) = (
        imucal_testdata::shared_file("multiposition/xsens_acc.txt"),
        imucal_testdata::shared_file("multiposition/xsens_gyro.txt"),
    ) else {
        return;
    };
    let (a, at) = read(&acc);
    let (g, gt) = read(&gyro);
    assert_eq!(a.len(), 51_175);
    let opts = Options {
        init_still_s: IMU_TK_INIT_S,
        gravity: IMU_TK_G,
        ..Options::default()
    };
    let logs = Logs {
        acc: &a,
        acc_t: &at,
        gyro: &g,
        gyro_t: &gt,
    };
    let r = multipos::calibrate(&logs, &opts).unwrap();
    eprintln!("sweep {:#?}", r.sweep);
    eprintln!("poses {} multiplier {:?}", r.poses.len(), r.multiplier);
    eprintln!("accel {:?}", r.accel);
    eprintln!("gyro {:?}", r.gyro);
    for i in 0..3 {
        assert!(
            (r.accel.k[i] / IMU_TK_ACC_K[i] - 1.0).abs() < 1e-3,
            "acc K {:?}",
            r.accel.k
        );
        assert!(
            (r.accel.b[i] - IMU_TK_ACC_B[i]).abs() < 5.0,
            "acc b {:?}",
            r.accel.b
        );
        assert!(
            (r.gyro.k[i] / IMU_TK_GYRO_K[i] - 1.0).abs() < 1e-3,
            "gyro K {:?}",
            r.gyro.k
        );
        assert!(
            (r.gyro.b[i] - IMU_TK_GYRO_B[i]).abs() < 5.0,
            "gyro b {:?}",
            r.gyro.b
        );
        for j in 0..3 {
            assert!(
                (r.accel.t[i][j] - IMU_TK_ACC_T[i][j]).abs() < 2e-3,
                "acc T {:?}",
                r.accel.t
            );
            assert!(
                (r.gyro.t[i][j] - IMU_TK_GYRO_T[i][j]).abs() < 2e-3,
                "gyro T {:?}",
                r.gyro.t
            );
        }
    }
    let _ = BiasMode::All;
}
