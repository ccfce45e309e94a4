//! The tumble simulator against things it did not produce: closed-form truth, the course's
//! own output (shared data), binomial and noise statistics.

use imucal::core::mat3::{self, Mat3, Vec3};
use imucal::core::Calibration;
use imucal::sim::course;
use imucal::sim::tumble::{self, Config, Model, Motion, Outlier};

fn cal_of(f: &imucal::calfile::CalibrationFile) -> Calibration<f64> {
    f.calibration().unwrap()
}

fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, v.sqrt())
}

#[test]
fn same_seed_same_bytes() {
    for model in [Model::Realistic, Model::Course { scalar_bias: true }] {
        let mut c = Config::new(500, 42);
        c.model = model;
        let a = tumble::generate(&c).unwrap();
        let b = tumble::generate(&c).unwrap();
        assert_eq!(a.to_csv().as_bytes(), b.to_csv().as_bytes());
        assert_eq!(a.truth.to_json().as_bytes(), b.truth.to_json().as_bytes());
        c.seed = 43;
        let other = tumble::generate(&c).unwrap();
        assert_ne!(a.to_csv(), other.to_csv());
    }
    let mut h = Config::new(300, 7);
    h.motion = Motion::Hand;
    h.cap_deg = Some(60.0);
    h.outliers = 0.1;
    let a = tumble::generate(&h).unwrap();
    assert_eq!(a.to_csv(), tumble::generate(&h).unwrap().to_csv());
    assert!(a.to_csv().starts_with("t_s,ax,ay,az,mx,my,mz\n0.000000,"));
}

#[test]
fn truth_maps_counts_to_true_vectors() {
    // Realistic and course models: the truth calibration applied to the raw counts returns
    // the true vector up to the sensor noise, whose measured standard deviation matches the
    // model's (course: 5 % of the field; realistic: the profile's).
    for model in [
        Model::Realistic,
        Model::Course { scalar_bias: false },
        Model::Course { scalar_bias: true },
    ] {
        let mut c = Config::new(4000, 3);
        c.model = model;
        let d = tumble::generate(&c).unwrap();
        for (raw, truev, file, sensor) in [
            (
                &d.accel_raw,
                &d.accel_true,
                d.truth.accel.as_ref().unwrap(),
                &d.accel_sensor,
            ),
            (
                &d.mag_raw,
                &d.mag_true,
                d.truth.mag.as_ref().unwrap(),
                &d.mag_sensor,
            ),
        ] {
            let cal = cal_of(file);
            assert_eq!(file.model, "truth");
            assert_eq!(file.method, "simulated");
            // True vectors have the field's length (no hand motion).
            for t in truev {
                assert!((mat3::norm(*t) - file.field).abs() < 1e-9 * file.field);
            }
            // Residuals in the distorted (sensor) frame: D (v − t) is the added noise.
            let mut resid = Vec::new();
            for (r, t) in raw.iter().zip(truev) {
                let v = cal.apply(*r);
                let e = mat3::mul_vec(&sensor.distortion, mat3::sub(v, *t));
                resid.extend_from_slice(&e);
            }
            let (m, s) = mean_std(&resid);
            // Quantisation adds s²/12 in variance.
            let expect = (sensor.noise_sigma.powi(2) + sensor.unit_per_lsb.powi(2) / 12.0).sqrt();
            assert!(
                (s / expect - 1.0).abs() < 0.03,
                "{model:?} {}: std {s} vs {expect}",
                file.sensor
            );
            assert!(
                m.abs() < 5.0 * s / (resid.len() as f64).sqrt(),
                "{model:?} mean {m}"
            );
        }
    }
}

#[test]
fn course_noise_is_five_percent_of_the_field() {
    let mut c = Config::new(10, 1);
    c.model = Model::Course { scalar_bias: false };
    let d = tumble::generate(&c).unwrap();
    assert_eq!(d.accel_sensor.noise_sigma, 0.05);
    assert!((d.mag_sensor.noise_sigma - 0.05 * 47.644_156).abs() < 1e-4);
    assert_eq!(d.accel_sensor.unit_per_lsb, 1.0 / 16383.5);
    assert_eq!(d.mag_sensor.unit_per_lsb, 0.15);
}

#[test]
fn course_distortion_statistics() {
    // Over many draws: diagonal 1 + 0.2 (U − 0.5) + 0.04 (U − 0.5), off-diagonal
    // 0.04 (U − 0.5), bias U − 0.5 -- ranges and variances of those sums.
    let mut diag = Vec::new();
    let mut off = Vec::new();
    let mut bias = Vec::new();
    for seed in 0..2000 {
        let mut rng = imucal::sim::rng::SimRng::new(seed);
        let (a, b) = course::distortion(&mut rng);
        for (i, row) in a.iter().enumerate() {
            for (j, &x) in row.iter().enumerate() {
                if i == j {
                    diag.push(x);
                } else {
                    off.push(x);
                }
            }
        }
        bias.extend_from_slice(&b);
    }
    let (md, sd) = mean_std(&diag);
    let (mo, so) = mean_std(&off);
    let (mb, sb) = mean_std(&bias);
    let var_d: f64 = (0.2f64.powi(2) + 0.04f64.powi(2)) / 12.0;
    assert!(
        (md - 1.0).abs() < 0.003 && (sd / var_d.sqrt() - 1.0).abs() < 0.04,
        "{md} {sd}"
    );
    assert!(
        mo.abs() < 0.001 && (so / (0.04 / 12f64.sqrt()) - 1.0).abs() < 0.04,
        "{mo} {so}"
    );
    assert!(
        mb.abs() < 0.01 && (sb / (1.0 / 12f64.sqrt()) - 1.0).abs() < 0.04,
        "{mb} {sb}"
    );
    let max = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max);
    let min = |v: &[f64]| v.iter().cloned().fold(f64::MAX, f64::min);
    assert!(max(&diag) <= 1.12 && min(&diag) >= 0.88 && max(&diag) > 1.1 && min(&diag) < 0.9);
    assert!(max(&off).abs() <= 0.02 && min(&off) >= -0.02 && max(&off) > 0.019);
    assert!(max(&bias) < 0.5 && min(&bias) >= -0.5 && max(&bias) > 0.49);
}

/// Reads `name =` followed by `rows` lines of numbers from the course reference outputs.
fn block(text: &str, name: &str, rows: usize) -> Vec<Vec<f64>> {
    let mut lines = text.lines().skip_while(|l| l.trim() != format!("{name} ="));
    lines.next().expect("block header");
    lines
        .filter(|l| !l.trim().is_empty())
        .take(rows)
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect()
}

/// Two-sample Kolmogorov–Smirnov statistic.
fn ks(mut a: Vec<f64>, mut b: Vec<f64>) -> f64 {
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0, 0, 0.0f64);
    while i < a.len() && j < b.len() {
        if a[i] <= b[j] {
            i += 1;
        } else {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn course_model_matches_the_courses_own_output() {
    let (Some(csv), Some(refs)) = (
        imucal_testdata::shared_file("lab/course_tumble_sim_1000.csv"),
        imucal_testdata::shared_file("lab/course_reference_outputs.txt"),
    ) else {
        return;
    };
    let text = std::fs::read_to_string(refs).unwrap();
    let adist = block(&text, "Adist", 3);
    let bdist = block(&text, "Bdist", 3);
    let a: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| adist[i][j]));
    let b: Vec3 = std::array::from_fn(|i| bdist[i][0]);
    // The reference draw lies in the model's ranges.
    for (i, row) in a.iter().enumerate() {
        for (j, &x) in row.iter().enumerate() {
            let dev = x - f64::from(u8::from(i == j));
            let lim = if i == j { 0.12 } else { 0.02 };
            assert!(dev.abs() <= lim, "Adist[{i}][{j}] = {x}");
        }
        assert!(b[i].abs() <= 0.5);
    }
    let theirs: Vec<[f64; 6]> = std::fs::read_to_string(csv)
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
            std::array::from_fn(|i| v[i])
        })
        .collect();
    assert_eq!(theirs.len(), 1000);
    // Our generator with the course's own distortion and its scalar-bias quirk.
    let (sa, sm) = course::course_sensors(a, b, true);
    let ta = cal_of(&sa.truth_file("").unwrap());
    let tm = cal_of(&sm.truth_file("").unwrap());
    let mut c = Config::new(1000, 5);
    c.model = Model::Course { scalar_bias: true };
    let ours = tumble::generate(&c).unwrap();
    let oa = cal_of(ours.truth.accel.as_ref().unwrap());
    let om = cal_of(ours.truth.mag.as_ref().unwrap());

    // Counts are integers and span similar ranges (about ±16384 |row of A| plus bias).
    for row in &theirs {
        assert!(row.iter().all(|x| x.fract() == 0.0));
    }
    for axis in 0..3 {
        let span = |v: &Vec<f64>| {
            v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
        };
        let t_acc: Vec<f64> = theirs.iter().map(|r| r[axis]).collect();
        let o_acc: Vec<f64> = ours.accel_raw.iter().map(|r| r[axis]).collect();
        let t_mag: Vec<f64> = theirs.iter().map(|r| r[3 + axis]).collect();
        let o_mag: Vec<f64> = ours.mag_raw.iter().map(|r| r[axis]).collect();
        for (s, what) in [(span(&t_acc), "their accel"), (span(&o_acc), "our accel")] {
            assert!((27_000.0..42_000.0).contains(&s), "{what} span {s}");
        }
        for (s, what) in [(span(&t_mag), "their mag"), (span(&o_mag), "our mag")] {
            assert!((540.0..840.0).contains(&s), "{what} span {s}");
        }
    }
    // Noise level: with the ideal calibration the norm scatters by about 5 % of the field in
    // both (N − 1 standard deviation; ±20 % for 1000 samples and one distortion draw).
    let norms = |rows: &mut dyn Iterator<Item = [f64; 3]>, cal: &Calibration<f64>, f: f64| {
        let n: Vec<f64> = rows.map(|r| mat3::norm(cal.apply(r)) / f).collect();
        mean_std(&n)
    };
    let field = mat3::norm(course::FIELD_UT);
    let (tma, tsa) = norms(&mut theirs.iter().map(|r| [r[0], r[1], r[2]]), &ta, 1.0);
    let (tmm, tsm) = norms(&mut theirs.iter().map(|r| [r[3], r[4], r[5]]), &tm, field);
    let (oma, osa) = norms(&mut ours.accel_raw.iter().copied(), &oa, 1.0);
    let (omm, osm) = norms(&mut ours.mag_raw.iter().copied(), &om, field);
    for (m, s, what) in [
        (tma, tsa, "their accel"),
        (tmm, tsm, "their mag"),
        (oma, osa, "our accel"),
        (omm, osm, "our mag"),
    ] {
        assert!((m - 1.0).abs() < 0.01, "{what} corrected norm mean {m}");
        assert!((0.04..0.06).contains(&s), "{what} corrected norm std {s}");
    }
    // Orientations: the direction of gravity and of the field, after ideal calibration, have
    // the same distribution in both (two-sample KS, critical value 0.087 at α = 0.001).
    for axis in 0..3 {
        let dir = |r: [f64; 3], cal: &Calibration<f64>| {
            let v = cal.apply(r);
            v[axis] / mat3::norm(v)
        };
        let t: Vec<f64> = theirs
            .iter()
            .map(|r| dir([r[0], r[1], r[2]], &ta))
            .collect();
        let o: Vec<f64> = ours.accel_raw.iter().map(|&r| dir(r, &oa)).collect();
        let d = ks(t, o);
        assert!(d < 0.087, "accel axis {axis}: KS {d}");
        let t: Vec<f64> = theirs
            .iter()
            .map(|r| dir([r[3], r[4], r[5]], &tm))
            .collect();
        let o: Vec<f64> = ours.mag_raw.iter().map(|&r| dir(r, &om)).collect();
        let d = ks(t, o);
        assert!(d < 0.087, "mag axis {axis}: KS {d}");
    }
    // The quirk: the reference's stated per-axis bias is one scalar, B1 + B2 + B3.
    let scalar = b[0] + b[1] + b[2];
    assert!((scalar - (-0.624_741_941_8)).abs() < 1e-9);
    assert_eq!(sa.offset, [scalar; 3]);
}

#[test]
fn realistic_options_do_what_they_say() {
    // --cap: every (noise-free, hand-free) up direction within the cap.
    let mut c = Config::new(3000, 9);
    c.cap_deg = Some(25.0);
    let d = tumble::generate(&c).unwrap();
    for t in &d.accel_true {
        let up = mat3::scale(*t, 1.0 / mat3::norm(*t));
        assert!(up[2] >= 25f64.to_radians().cos() - 1e-9);
    }
    // --outliers: binomial count, half magnetic and half spikes, and they really are far off.
    let mut c = Config::new(20_000, 10);
    c.outliers = 0.05;
    let d = tumble::generate(&c).unwrap();
    let nm = d
        .outlier
        .iter()
        .filter(|&&o| o == Outlier::Magnetic)
        .count() as f64;
    let ns = d.outlier.iter().filter(|&&o| o == Outlier::Spike).count() as f64;
    // Expected 500 each, binomial sd ≈ 22: 5 sd.
    assert!(
        (nm - 500.0).abs() < 110.0 && (ns - 500.0).abs() < 110.0,
        "{nm} {ns}"
    );
    let tm = cal_of(d.truth.mag.as_ref().unwrap());
    for (i, o) in d.outlier.iter().enumerate() {
        let err = mat3::norm(mat3::sub(tm.apply(d.mag_raw[i]), d.mag_true[i]));
        match o {
            Outlier::Magnetic => assert!(err > 15.0, "disturbance {err} uT"),
            _ => assert!(err < 5.0, "clean sample off by {err} uT"),
        }
    }
    // --motion hand: a time column, |a| varies by the hand's accelerations (~0.1 g).
    let mut c = Config::new(2000, 11);
    c.motion = Motion::Hand;
    let d = tumble::generate(&c).unwrap();
    let t = d.time_s.as_ref().unwrap();
    assert_eq!(t[1], 0.02);
    let norms: Vec<f64> = d.accel_true.iter().map(|v| mat3::norm(*v)).collect();
    let (m, s) = mean_std(&norms);
    assert!(
        (m - 1.0).abs() < 0.05 && (0.03..0.3).contains(&s),
        "{m} {s}"
    );
    assert_eq!(d.saturated, 0);
    // Bad options are refused with the option's name.
    let mut c = Config::new(10, 1);
    c.outliers = 1.5;
    assert!(tumble::generate(&c)
        .unwrap_err()
        .to_string()
        .contains("--outliers"));
    let mut c = Config::new(10, 1);
    c.model = Model::Course { scalar_bias: false };
    c.cap_deg = Some(10.0);
    assert!(tumble::generate(&c)
        .unwrap_err()
        .to_string()
        .contains("--model realistic"));
    assert!(tumble::generate(&Config::new(0, 1)).is_err());
}
