//! The 3-D ellipsoid fit against the course reference, Magneto, and simulations with known
//! truth; and its degenerate-data errors.
// Matrix entries are compared by (row, column) index, which reads clearest as index loops.
#![allow(clippy::needless_range_loop)]

use imucal::core::mat3::{self, Mat3, Vec3};
use imucal::fit::ellipsoid::{fit, EllipsoidFit, Field, FitOptions, Method, Model, Saturation};
use imucal::io::{read_path, ColumnSel, ReadOptions};
use imucal::Error;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};

fn read(rel: &str, scale: f64) -> Option<Vec<Vec3>> {
    let path = imucal_testdata::shared_file(rel)?;
    let opts = ReadOptions {
        columns: Some(vec![
            ColumnSel::Index(1),
            ColumnSel::Index(2),
            ColumnSel::Index(3),
        ]),
        scale,
        keep_zeros: true,
        ..ReadOptions::default()
    };
    Some(read_path(&path, &opts).unwrap().vec3s().unwrap())
}

fn mtm(m: &Mat3) -> Mat3 {
    mat3::mul(&mat3::transpose(m), m)
}

fn opts(model: Model, method: Method, field: Field) -> FitOptions {
    FitOptions {
        model,
        method,
        field,
        ..FitOptions::default()
    }
}

/// The course reference (`lab/course_reference_outputs.txt`, section 2): Atilde and Btilde of
/// `CalibrateEllipsoidData3D` on the seed-42 tumble (accel = counts / 16383.5), corrected
/// v = Atilde·x + Btilde, so the centre is −Atilde⁻¹·Btilde; and the corrected-norm figures.
struct CourseRef {
    k: usize,
    atilde: Mat3,
    btilde: Vec3,
    mean: f64,
    std: f64,
}

const COURSE: [CourseRef; 2] = [
    CourseRef {
        k: 10,
        atilde: [
            [0.9749389388, -0.0136896167, 0.0123733826],
            [-0.0166975499, 1.1215386029, 0.0111650432],
            [0.0096897188, 0.0088063177, 1.0516794193],
        ],
        btilde: [0.6116215412, 0.6936433778, 0.6767367087],
        mean: 0.997230,
        std: 0.052575,
    },
    CourseRef {
        k: 20,
        atilde: [
            [0.9749078054, -0.0139971574, 0.0129016332],
            [-0.0170020675, 1.1224422259, 0.0110487540],
            [0.0099431483, 0.0086636719, 1.0489122989],
        ],
        btilde: [0.6116815711, 0.6936754344, 0.6703326536],
        mean: 0.997237,
        std: 0.052515,
    },
];

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn course_method_matches_course_reference() {
    let Some(x) = read("lab/course_tumble_sim_1000.csv", 1.0 / 16383.5) else {
        return;
    };
    for r in &COURSE {
        let f = fit(
            &x,
            &opts(Model::Full, Method::Course(r.k), Field::Value(1.0)),
        )
        .unwrap();
        assert!(
            (f.norm_after.mean - r.mean).abs() < 1e-5,
            "k={} {:?}",
            r.k,
            f.norm_after
        );
        assert!(
            (f.norm_after.std - r.std).abs() < 1e-5,
            "k={} {:?}",
            r.k,
            f.norm_after
        );
        assert!((f.norm_before.mean - 1.424837).abs() < 1e-6);
        assert!((f.norm_before.std - 0.464235).abs() < 1e-6);
        let want = mtm(&r.atilde);
        assert!(
            mat3::max_abs_diff(&mtm(&f.matrix), &want) < 1e-6,
            "k={}: {:?} vs {want:?}",
            r.k,
            mtm(&f.matrix)
        );
        let inv = mat3::inverse(&r.atilde).unwrap();
        let centre = mat3::scale(mat3::mul_vec(&inv, r.btilde), -1.0);
        for i in 0..3 {
            assert!(
                (f.offset[i] - centre[i]).abs() < 1e-6,
                "k={} {:?}",
                r.k,
                f.offset
            );
        }
        assert!(
            f.matrix[0][1] == f.matrix[1][0],
            "reported matrix is symmetric"
        );
    }
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn ml_beats_course_and_recovers_the_course_distortion() {
    let Some(x) = read("lab/course_tumble_sim_1000.csv", 1.0 / 16383.5) else {
        return;
    };
    let ml = fit(&x, &opts(Model::Full, Method::Ml, Field::Value(1.0))).unwrap();
    let radial = fit(&x, &opts(Model::Full, Method::Radial, Field::Value(1.0))).unwrap();
    let course = fit(
        &x,
        &opts(Model::Full, Method::Course(20), Field::Value(1.0)),
    )
    .unwrap();
    assert!(radial.norm_after.std < course.norm_after.std);
    assert!(radial.residual_rms < course.residual_rms);
    assert!(ml.distance_rms < course.distance_rms);
    // Truth printed in the reference: calibrated = inv(Adist)·(x − c) with
    // c = |G|·sum(Bdist)·[1,1,1] = −0.6247419418 g on every axis.
    let ideal: Mat3 = [
        [0.9834919575, -0.0172973854, 0.0191609803],
        [-0.0105629773, 1.1257505074, 0.0130557014],
        [-0.0073117083, 0.0038086716, 1.0467800784],
    ];
    let c = -0.6247419418;
    for i in 0..3 {
        let z = (ml.offset[i] - c) / ml.offset_std[i];
        assert!(
            z.abs() < 4.0,
            "offset axis {i}: {} vs {c}, z = {z}",
            ml.offset[i]
        );
    }
    // The symmetric representative of the truth, compared entry by entry in units of the fit's
    // own standard errors.
    let truth = symmetric_sqrt(&mtm(&ideal));
    for i in 0..3 {
        for j in 0..3 {
            let z = (ml.matrix[i][j] - truth[i][j]) / ml.matrix_std[i][j];
            assert!(
                z.abs() < 4.0,
                "M[{i}][{j}] {} vs {} (z = {z})",
                ml.matrix[i][j],
                truth[i][j]
            );
        }
    }
}

/// Symmetric square root by Denman–Beavers iteration (independent of the library's
/// eigen-decomposition route).
fn symmetric_sqrt(a: &Mat3) -> Mat3 {
    let mut y = *a;
    let mut z = mat3::IDENTITY;
    for _ in 0..60 {
        let yi = mat3::inverse(&y).unwrap();
        let zi = mat3::inverse(&z).unwrap();
        let ny = [0, 1, 2].map(|i| [0, 1, 2].map(|j| 0.5 * (y[i][j] + zi[i][j])));
        let nz = [0, 1, 2].map(|i| [0, 1, 2].map(|j| 0.5 * (z[i][j] + yi[i][j])));
        y = ny;
        z = nz;
    }
    y
}

/// Magneto 1.4's results in the `.lis` files: B and Ainv, with Hm as printed.
struct MagnetoRef {
    file: &'static str,
    hm: f64,
    rejected: usize,
    b: Vec3,
    ainv: Mat3,
}

const MAGNETO: [MagnetoRef; 2] = [
    MagnetoRef {
        file: "magnetometer/icm20948_mag.csv",
        hm: 369.4,
        rejected: 10,
        b: [-156.70, -52.79, -141.07],
        ainv: [
            [1.12823, -0.01142, 0.00980],
            [-0.01142, 1.09539, 0.00927],
            [0.00980, 0.00927, 1.10625],
        ],
    },
    MagnetoRef {
        file: "magnetometer/icm20948_acc.csv",
        hm: 16604.0,
        rejected: 11,
        b: [79.60, -18.56, 383.31],
        ainv: [
            [1.00847, 0.00470, -0.00428],
            [0.00470, 1.00846, -0.00328],
            [-0.00428, -0.00328, 0.99559],
        ],
    },
];

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn linear_reproduces_magneto() {
    for r in &MAGNETO {
        let Some(x) = read(r.file, 1.0) else {
            return;
        };
        let o = FitOptions {
            prefilter_norm_sigma: Some(2.0),
            ..opts(Model::Full, Method::Linear, Field::Value(r.hm))
        };
        let f = fit(&x, &o).unwrap();
        assert_eq!(f.rejected, r.rejected, "{}", r.file);
        assert_eq!(f.samples, 300 - r.rejected);
        for i in 0..3 {
            assert!(
                (f.offset[i] - r.b[i]).abs() < 0.5,
                "{}: {:?}",
                r.file,
                f.offset
            );
        }
        let d = mat3::max_abs_diff(&f.matrix, &r.ainv);
        assert!(d < 1e-3, "{}: {:?} ({d})", r.file, f.matrix);

        // ml on the same samples lands close: offsets within 3 of its standard errors plus
        // Magneto's print rounding, matrix within 1e-2.
        let ml = fit(
            &x,
            &FitOptions {
                method: Method::Ml,
                ..o
            },
        )
        .unwrap();
        for i in 0..3 {
            let tol = 3.0 * ml.offset_std[i] + 0.005;
            assert!(
                (ml.offset[i] - r.b[i]).abs() < tol,
                "{}: ml {:?}",
                r.file,
                ml.offset
            );
        }
        assert!(
            mat3::max_abs_diff(&ml.matrix, &r.ainv) < 1e-2,
            "{}: {:?}",
            r.file,
            ml.matrix
        );
        // Each least-squares method has the least of its own residual: the radial fit of the
        // radial one, the maximum-likelihood fit of the orthogonal distance.
        let radial = fit(
            &x,
            &FitOptions {
                method: Method::Radial,
                ..o
            },
        )
        .unwrap();
        assert!(radial.residual_rms <= f.residual_rms * (1.0 + 1e-12));
        let plain_ml = fit(
            &x,
            &FitOptions {
                method: Method::Ml,
                bias_correction: false,
                ..o
            },
        )
        .unwrap();
        for other in [&f, &radial] {
            assert!(plain_ml.distance_rms <= other.distance_rms * (1.0 + 1e-9));
        }
    }
}

/// A tumble with known truth: field directions uniform on the sphere (a random rotation of a
/// fixed field), raw = M⁻¹·F·u + b + Gaussian noise of `sigma` per axis.
fn simulate(m: &Mat3, b: Vec3, field: f64, sigma: f64, n: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, sigma).unwrap();
    let inv = mat3::inverse(m).unwrap();
    (0..n)
        .map(|_| {
            let g: Vec3 = [0; 3].map(|_| StandardNormal.sample(&mut rng));
            let u = mat3::scale(g, field / mat3::norm(g));
            let raw = mat3::add(mat3::mul_vec(&inv, u), b);
            raw.map(|c| c + noise.sample(&mut rng))
        })
        .collect()
}

/// Cramér–Rao standard errors at `M ≈ I`, uniform directions, isotropic noise σ, N samples,
/// unit field. The radial residual's gradient is `−u` for the offset (information
/// `N/(3σ²)` per axis), `uᵢ²` for a diagonal gain (information matrix `(N/σ²)·E[uᵢ²uⱼ²]`,
/// `1/5` on and `1/15` off the diagonal, whose inverse has `6σ²/N` on the diagonal), `1` for
/// the sphere's single gain, and `2uᵢuⱼ` for an off-diagonal entry (`E[4uᵢ²uⱼ²] = 4/15`).
/// Returns (offset, diagonal, off-diagonal) standard errors.
fn crlb(model: Model, sigma: f64, n: usize) -> (f64, f64, f64) {
    let n = n as f64;
    let diag = match model {
        Model::Sphere => sigma * (1.0 / n).sqrt(),
        Model::Diag | Model::Full => sigma * (6.0 / n).sqrt(),
    };
    (
        sigma * (3.0 / n).sqrt(),
        diag,
        sigma * (15.0 / (4.0 * n)).sqrt(),
    )
}

#[test]
fn all_models_and_methods_recover_simulated_truth() {
    let sigma = 0.01;
    let n = 4000;
    let b = [0.08, -0.05, 0.12];
    let truths: [(Model, Mat3); 3] = [
        (
            Model::Sphere,
            [[1.04, 0.0, 0.0], [0.0, 1.04, 0.0], [0.0, 0.0, 1.04]],
        ),
        (
            Model::Diag,
            [[0.97, 0.0, 0.0], [0.0, 1.05, 0.0], [0.0, 0.0, 1.02]],
        ),
        (
            Model::Full,
            [
                [1.03, 0.02, -0.015],
                [0.02, 0.96, 0.01],
                [-0.015, 0.01, 1.01],
            ],
        ),
    ];
    for (seed, (model, m)) in truths.iter().enumerate() {
        let x = simulate(m, b, 1.0, sigma, n, 100 + seed as u64);
        let (s_off, s_diag, s_cross) = crlb(*model, sigma, n);
        for method in [Method::Linear, Method::Course(60), Method::Ml] {
            let f = fit(&x, &opts(*model, method, Field::Value(1.0))).unwrap();
            for i in 0..3 {
                let e = (f.offset[i] - b[i]).abs();
                assert!(
                    e < 5.0 * s_off,
                    "{model:?} {method:?} offset {i}: {e} vs {s_off}"
                );
                for j in 0..3 {
                    let s = if i == j { s_diag } else { s_cross };
                    let e = (f.matrix[i][j] - m[i][j]).abs();
                    assert!(e < 5.0 * s, "{model:?} {method:?} M[{i}][{j}]: {e} vs {s}");
                }
            }
            if method == Method::Ml {
                // The fit's own standard errors agree with the bound within 15 %.
                for i in 0..3 {
                    let r = f.offset_std[i] / s_off;
                    assert!(
                        (0.85..1.15).contains(&r),
                        "{model:?} offset_std {i}: ratio {r}"
                    );
                    let r = f.matrix_std[i][i] / s_diag;
                    assert!(
                        (0.85..1.15).contains(&r),
                        "{model:?} matrix_std {i}: ratio {r}"
                    );
                }
                assert!(
                    (f.residual_rms / sigma - 1.0).abs() < 0.05,
                    "{}",
                    f.residual_rms
                );
            }
        }
    }
}

#[test]
fn reject_drops_outliers_and_auto_field_keeps_the_radius() {
    let m = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]].map(|r| r.map(|v| v / 300.0));
    let mut x = simulate(&m, [20.0, -10.0, 5.0], 1.0, 1.0, 2000, 7);
    for k in 0..20 {
        x[k * 97] = mat3::scale(x[k * 97], 1.3);
    }
    let plain = fit(&x, &opts(Model::Full, Method::Ml, Field::Auto)).unwrap();
    let o = FitOptions {
        reject_sigma: Some(4.0),
        ..opts(Model::Full, Method::Ml, Field::Auto)
    };
    let f = fit(&x, &o).unwrap();
    assert!(
        f.rejected_residual >= 20 && f.rejected_residual < 30,
        "{}",
        f.rejected_residual
    );
    assert!((0..20).all(|k| !f.kept[k * 97]));
    assert!(f.residual_rms < plain.residual_rms);
    assert!((f.field - 300.0).abs() < 0.5, "{}", f.field);
    assert!((mat3::det(&f.matrix) - 1.0).abs() < 1e-9);
}

/// The quality figures (norms before and after, residual RMS) are those of the returned
/// calibration applied to the samples it kept, for every method and model, with the field
/// given or automatic, with and without rejected samples.
#[test]
fn quality_figures_are_those_of_the_calibration_applied() {
    let m = [
        [1.03, 0.02, -0.015],
        [0.02, 0.96, 0.01],
        [-0.015, 0.01, 1.01],
    ];
    let mut x = simulate(&m, [0.08, -0.05, 0.12], 1.0, 0.01, 3001, 11);
    for k in 0..10 {
        x[k * 211] = mat3::scale(x[k * 211], 1.2);
    }
    let mean_std = |v: &[f64]| {
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var.sqrt())
    };
    let close = |got: f64, want: f64, what: &str| {
        assert!(
            (got - want).abs() <= 1e-9 * want.abs(),
            "{what}: {got} vs {want}"
        );
    };
    for model in [Model::Sphere, Model::Diag, Model::Full] {
        for method in [Method::Linear, Method::Course(10), Method::Ml] {
            for (field, reject) in [(Field::Value(2.5), None), (Field::Auto, Some(4.0))] {
                let o = FitOptions {
                    reject_sigma: reject,
                    ..opts(model, method, field)
                };
                let f = fit(&x, &o).unwrap();
                let what = format!("{model:?} {method:?} {field:?} reject {reject:?}");
                let kept: Vec<Vec3> = x
                    .iter()
                    .zip(&f.kept)
                    .filter(|(_, k)| **k)
                    .map(|(v, _)| *v)
                    .collect();
                assert_eq!(kept.len(), f.samples, "{what}");
                assert!(reject.is_none() || f.rejected_residual >= 10, "{what}");
                let before: Vec<f64> = kept.iter().map(|v| mat3::norm(*v)).collect();
                let after: Vec<f64> = kept
                    .iter()
                    .map(|v| mat3::norm(mat3::mul_vec(&f.matrix, mat3::sub(*v, f.offset))))
                    .collect();
                let (bm, bs) = mean_std(&before);
                let (am, as_) = mean_std(&after);
                let rms = (after.iter().map(|a| (a - f.field).powi(2)).sum::<f64>()
                    / after.len() as f64)
                    .sqrt();
                close(f.norm_before.mean, bm, &format!("{what} before mean"));
                close(f.norm_before.std, bs, &format!("{what} before std"));
                close(f.norm_after.mean, am, &format!("{what} after mean"));
                close(f.norm_after.std, as_, &format!("{what} after std"));
                close(f.residual_rms, rms, &format!("{what} residual rms"));
            }
        }
    }
}

fn degenerate(x: &[Vec3], model: Model) -> String {
    match fit(x, &opts(model, Method::Ml, Field::Value(1.0))) {
        Err(Error::Degenerate(m)) => m,
        other => panic!("expected Degenerate, got {other:?}"),
    }
}

#[test]
fn degenerate_data_is_refused_with_advice() {
    let m = mat3::IDENTITY;
    let x = simulate(&m, [0.0; 3], 1.0, 0.01, 8, 1);
    let e = degenerate(&x, Model::Full);
    assert!(e.contains("8 samples") && e.contains("9 parameters"), "{e}");

    let e = degenerate(&vec![[0.1, 0.2, 0.98]; 500], Model::Full);
    assert!(e.contains("constant"), "{e}");

    let line: Vec<Vec3> = (0..400)
        .map(|i| [0.0, 0.0, (i as f64 * 0.1).sin()])
        .collect();
    let e = degenerate(&line, Model::Sphere);
    assert!(e.contains("line") && e.contains("z axis"), "{e}");

    // Rotated about z only: gravity sweeps the sensor's x-y plane.
    let plane: Vec<Vec3> = (0..400)
        .map(|i| {
            let t = i as f64 * 0.05;
            [t.cos(), t.sin(), 0.001 * (t * 7.0).sin()]
        })
        .collect();
    for model in [Model::Sphere, Model::Diag, Model::Full] {
        let e = degenerate(&plane, model);
        assert!(e.contains("plane") && e.contains("about its z axis"), "{e}");
        assert!(e.contains("x and y"), "{e}");
    }

    // Upper hemisphere only: +z always up. The methods other than ml refuse it; ml fits it,
    // with standard errors that cover the truth (identity, zero offset) and are larger along z.
    let mut x = simulate(&m, [0.0; 3], 1.0, 0.005, 2000, 3);
    for v in x.iter_mut() {
        v[2] = v[2].abs();
    }
    for model in [Model::Diag, Model::Full] {
        let e = match fit(&x, &opts(model, Method::Radial, Field::Value(1.0))) {
            Err(Error::Degenerate(m)) => m,
            other => panic!("expected Degenerate, got {other:?}"),
        };
        assert!(e.contains("one hemisphere") && e.contains("+z"), "{e}");
        assert!(
            e.contains("about its x or y axis") && e.contains("-z side"),
            "{e}"
        );
        let f = fit(&x, &opts(model, Method::Ml, Field::Value(1.0))).unwrap();
        for k in 0..3 {
            assert!(f.offset[k].abs() < 4.0 * f.offset_std[k], "{model:?} {f:?}");
            assert!((f.matrix[k][k] - 1.0).abs() < 4.0 * f.matrix_std[k][k]);
        }
        assert!(f.offset_std[2] > 3.0 * f.offset_std[0]);
        assert_eq!(f.coverage.regions, 100);
        assert!(
            (45..=55).contains(&f.coverage.empty),
            "{:?}",
            f.coverage.empty
        );
        let advice = f.coverage.advice().unwrap();
        assert!(
            advice.contains("-z axis") && advice.contains("about its x or y axis"),
            "{advice}"
        );
    }
    assert!(fit(&x, &opts(Model::Sphere, Method::Ml, Field::Value(1.0))).is_ok());

    // A 30-degree cap: diag and full are refused by their standard errors (every method), with
    // the rotation to add; the sphere is determined at this noise, and its standard errors
    // cover the truth (the radial fit's were 14 times too small here before).
    let cap: Vec<Vec3> = x
        .iter()
        .filter(|v| v[2] > 30f64.to_radians().cos())
        .copied()
        .collect();
    assert!(cap.len() > 100);
    for model in [Model::Sphere, Model::Diag, Model::Full] {
        for method in [Method::Ml, Method::Radial, Method::Linear] {
            match fit(&cap, &opts(model, method, Field::Value(1.0))) {
                Err(Error::Degenerate(e)) => {
                    assert_ne!(model, Model::Sphere, "{method:?}: {e}");
                    assert!(
                        e.contains("about its x or y axis") || e.contains("one hemisphere"),
                        "{model:?} {method:?}: {e}"
                    );
                }
                Ok(f) => {
                    assert_eq!(model, Model::Sphere, "{method:?}");
                    for k in 0..3 {
                        let z = f.offset[k] / f.offset_std[k];
                        assert!(z.abs() < 4.0, "{method:?} offset {k}: z = {z}");
                    }
                    let z = (f.matrix[0][0] - 1.0) / f.matrix_std[0][0];
                    assert!(z.abs() < 4.0, "{method:?} gain: z = {z}");
                }
                Err(e) => panic!("{e}"),
            }
        }
    }
    let e = degenerate(&cap, Model::Full);
    assert!(
        e.contains("do not determine the full model") && e.contains("-z axis"),
        "{e}"
    );
    assert!(e.contains("The sphere model is determined"), "{e}");

    // Saturation: clip a 16-bit accelerometer at ±32767 counts.
    let m_counts = m.map(|r| r.map(|v| v / 30000.0));
    let mut x = simulate(&m_counts, [4000.0, 0.0, 0.0], 1.0, 5.0, 1000, 4);
    for v in x.iter_mut() {
        for c in v.iter_mut() {
            *c = c.clamp(-32768.0, 32767.0).round();
        }
    }
    let clipped = x
        .iter()
        .filter(|v| v.iter().any(|c| c.abs() >= 32767.0))
        .count();
    assert!(clipped > 10);
    let o = FitOptions {
        saturation: Saturation::Limit(32767.0),
        ..opts(Model::Full, Method::Ml, Field::Value(1.0))
    };
    match fit(&x, &o) {
        Err(Error::Degenerate(e)) => {
            assert!(
                e.contains(&format!("{clipped} of 1000 samples are saturated")),
                "{e}"
            );
            assert!(e.contains("on x"), "{e}");
        }
        other => panic!("expected saturation error, got {other:?}"),
    }
    let f: EllipsoidFit = fit(
        &x,
        &FitOptions {
            drop_saturated: true,
            ..o
        },
    )
    .unwrap();
    assert_eq!(f.rejected_saturated, clipped);
    assert!((f.offset[0] - 4000.0).abs() < 5.0, "{:?}", f.offset);

    // Raw16: the same limit for raw counts (times any scale), no limit for other values.
    let in_g: Vec<Vec3> = x.iter().map(|v| v.map(|c| c / 16384.0)).collect();
    for (samples, scale) in [(&x, 1.0), (&in_g, 1.0 / 16384.0)] {
        let raw = FitOptions {
            saturation: Saturation::Raw16 { scale },
            ..opts(Model::Full, Method::Ml, Field::Value(1.0))
        };
        let e = fit(samples, &raw).unwrap_err().to_string();
        assert!(e.contains(&format!("{clipped} of 1000 samples")), "{e}");
    }
    let not_counts: Vec<Vec3> = x.iter().map(|v| v.map(|c| c + 0.25)).collect();
    let raw = FitOptions {
        saturation: Saturation::Raw16 { scale: 1.0 },
        ..opts(Model::Full, Method::Ml, Field::Value(1.0))
    };
    assert!(fit(&not_counts, &raw).is_ok());
}

/// The course method stops once converged: asked for 100 000 iterations on a full tumble, it
/// runs far fewer and lands where 2 000 iterations land.
#[test]
fn course_stops_when_converged() {
    let x = simulate(&mat3::IDENTITY, [0.1, 0.0, -0.1], 1.0, 0.01, 2000, 12);
    let many = fit(
        &x,
        &opts(Model::Full, Method::Course(100_000), Field::Value(1.0)),
    )
    .unwrap();
    let some = fit(
        &x,
        &opts(Model::Full, Method::Course(2000), Field::Value(1.0)),
    )
    .unwrap();
    assert!(many.iterations < 2000, "{}", many.iterations);
    assert!(mat3::max_abs_diff(&many.matrix, &some.matrix) < 1e-10);
}

#[test]
fn bad_options_are_input_errors() {
    let x = simulate(&mat3::IDENTITY, [0.0; 3], 1.0, 0.01, 100, 9);
    for o in [
        opts(Model::Full, Method::Ml, Field::Value(-1.0)),
        opts(Model::Full, Method::Course(0), Field::Value(1.0)),
        opts(
            Model::Full,
            Method::Course(4_000_000_000),
            Field::Value(1.0),
        ),
    ] {
        assert!(matches!(fit(&x, &o), Err(Error::Input(_))));
    }
}
