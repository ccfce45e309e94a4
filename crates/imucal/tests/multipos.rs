//! Multi-position calibration (accelerometer and gyroscope together) on the Xsens MTi logs
//! of Tedaldi et al. (imu_tk's test data), against imu_tk's own results, and on simulated
//! sessions with known truth.

use std::path::Path;

use imucal::io::{read_path_vec3s, ColumnSel, ReadOptions};
use imucal::multipos::{self, Logs, Options};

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
    // imu_tk kept 38 intervals (multiplier 6); this sweep keeps 40 (multiplier 3).
    assert!(r.poses.len() >= 36, "{} poses", r.poses.len());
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
    // Xsens factory values (PROVENANCE.tsv): accelerometer 415, 413, 415 LSB/(m/s²) and
    // offsets 33123, 33276, 32360 LSB; gyroscope 4778, 4758, 4766 LSB/(rad/s) and
    // misalignment within a few hundredths. Within 0.5 % and 10 LSB (the factory figures are
    // rounded to three digits and were measured at another time).
    let acc_scale = [415.0, 413.0, 415.0];
    let acc_off = [33123.0, 33276.0, 32360.0];
    let gyro_scale = [4778.0, 4758.0, 4766.0];
    for i in 0..3 {
        assert!((1.0 / r.accel.k[i] / acc_scale[i] - 1.0).abs() < 5e-3);
        assert!((r.accel.b[i] - acc_off[i]).abs() < 10.0);
        assert!((1.0 / r.gyro.k[i] / gyro_scale[i] - 1.0).abs() < 5e-3);
    }
}

/// A simulated session's logs and the options a caller would give for it.
fn session(seed: u64, poses: usize) -> (imucal::sim::multipos::MultiposData, Options) {
    let mut c = imucal::sim::multipos::Config::new(seed);
    c.poses = poses;
    c.init_still_s = 5.0;
    c.still_s = 3.0;
    c.move_min_s = 1.5;
    c.move_max_s = 2.5;
    let d = imucal::sim::multipos::generate(&c).unwrap();
    let opts = Options {
        init_still_s: 5.0,
        ..Options::default()
    };
    (d, opts)
}

fn logs(d: &imucal::sim::multipos::MultiposData) -> Logs<'_> {
    Logs {
        acc: &d.acc,
        acc_t: &d.time_s,
        gyro: &d.gyro,
        gyro_t: &d.time_s,
    }
}

/// Monte Carlo over seeds: the errors of the recovered parameters against the simulation's
/// truth fall inside one reported standard error about 68 % of the time (normal errors; the
/// window is ±4.5 binomial standard deviations of the pooled count), and inside three
/// standard errors nearly always.
#[test]
fn standard_errors_cover_the_truth() {
    let seeds = 30;
    let (mut acc_in, mut gyro_in, mut acc_n, mut gyro_n, mut far) = (0, 0, 0, 0, 0);
    for seed in 0..seeds {
        let (d, opts) = session(1000 + seed, 24);
        let r = multipos::calibrate(&logs(&d), &opts).unwrap();
        assert_eq!(r.poses.len(), 24, "seed {seed}");
        let mut tally = |err: f64, se: f64, inside: &mut usize, n: &mut usize| {
            assert!(se > 0.0 && se.is_finite());
            *n += 1;
            if err.abs() <= se {
                *inside += 1;
            }
            if err.abs() > 3.0 * se {
                far += 1;
            }
        };
        let (a, at) = (&r.accel, &d.acc_truth);
        let (g, gt) = (&r.gyro, &d.gyro_truth);
        for i in 0..3 {
            tally(a.k[i] - at.k[i], a.k_se[i], &mut acc_in, &mut acc_n);
            tally(a.b[i] - at.b[i], a.b_se[i], &mut acc_in, &mut acc_n);
            tally(g.k[i] - gt.k[i], g.k_se[i], &mut gyro_in, &mut gyro_n);
            for j in 0..3 {
                if i != j {
                    tally(
                        g.t[i][j] - gt.t[i][j],
                        g.t_se[i][j],
                        &mut gyro_in,
                        &mut gyro_n,
                    );
                }
            }
        }
        let upper = [(0, 1), (0, 2), (1, 2)];
        for (x, (i, j)) in upper.iter().enumerate() {
            tally(
                a.t[*i][*j] - at.t[*i][*j],
                a.t_se[x],
                &mut acc_in,
                &mut acc_n,
            );
        }
    }
    let frac = |i: usize, n: usize| i as f64 / n as f64;
    let band = |n: usize| 4.5 * (0.68 * 0.32 / n as f64).sqrt();
    eprintln!(
        "inside 1 SE: accel {:.3} of {acc_n}, gyro {:.3} of {gyro_n}; beyond 3 SE: {far}",
        frac(acc_in, acc_n),
        frac(gyro_in, gyro_n)
    );
    assert!((frac(acc_in, acc_n) - 0.68).abs() < band(acc_n));
    assert!((frac(gyro_in, gyro_n) - 0.68).abs() < band(gyro_n));
    assert!(
        far as f64 <= 0.02 * (acc_n + gyro_n) as f64,
        "{far} beyond 3 SE"
    );
}

/// The lab's optional `[multipos]` step on a simulated session: it runs, records T, K, b
/// close to the truth and draws its figure.
#[test]
fn lab_multipos_step() {
    let (d, _) = session(7, 20);
    let dir = std::env::temp_dir().join(format!("imucal-mp-lab-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("session.csv"), d.to_csv()).unwrap();
    std::fs::write(
        dir.join("lab.toml"),
        "[multipos]\nacc = \"session.csv\"\nacc_columns = \"ax,ay,az\"\n\
         gyro_columns = \"gx,gy,gz\"\ntime_column = \"t_s\"\ninit_still = 5\n",
    )
    .unwrap();
    let lab = imucal::lab::data::run(&dir, &mut |_| {}).unwrap();
    let step = lab
        .summary
        .steps
        .iter()
        .find(|s| s.step == "multipos")
        .expect("multipos step");
    assert_eq!(step.status, "ran", "{step:?}");
    let v = &lab.summary.values;
    assert_eq!(v["multipos.poses"], 20);
    let k = v["multipos.gyro.K_rad_s.z"].as_f64().unwrap();
    assert!((k / d.gyro_truth.k[2] - 1.0).abs() < 2e-3, "{k}");
    assert!(lab.figures.iter().any(|(n, _)| n == "multipos"));
}
