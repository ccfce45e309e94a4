//! The robust losses (`--robust huber|cauchy`) against simulations with known truth and
//! injected gross outliers, and the coverage advice for a gap along an oblique direction.

use imucal::core::mat3::{self, Vec3};
use imucal::fit::accuracy::{simulate, Scenario, TRUE_MATRIX, TRUE_OFFSET};
use imucal::fit::ellipsoid::{fit, EllipsoidFit, Field, FitOptions, Model, Robust};
use imucal::sim::rng::SimRng;

fn opts(robust: Option<Robust>) -> FitOptions {
    FitOptions {
        field: Field::Value(1.0),
        robust,
        ..FitOptions::default()
    }
}

/// The largest error of an offset component or diagonal entry in the fit's own standard
/// errors, and the RMS offset error (field units).
fn errors(f: &EllipsoidFit) -> (f64, f64) {
    let mut z: f64 = 0.0;
    let mut e2 = 0.0;
    for k in 0..3 {
        let eo = f.offset[k] - TRUE_OFFSET[k];
        let em = f.matrix[k][k] - TRUE_MATRIX[k][k];
        z = z
            .max((eo / f.offset_std[k]).abs())
            .max((em / f.matrix_std[k][k]).abs());
        e2 += eo * eo;
    }
    (z, e2.sqrt())
}

/// A full-sphere tumble of 2000 samples at 1 % noise with 5 % of them gross outliers: one
/// axis, at random, reads 0.3 to 0.8 of the field too high (spikes, bumps of the hand). Over
/// 10 trials the plain least-squares fit's offset is pulled towards the spikes by more than
/// 10 of the robust fits' standard errors on average (its own standard errors, inflated by the
/// outliers, hide it); Huber's and Cauchy's losses stay within 4 of their standard errors of
/// the truth, and Cauchy's offset error is under a tenth of the plain fit's.
#[test]
fn robust_losses_recover_the_truth_through_five_percent_outliers() {
    let mut rng = SimRng::new(31);
    let (mut worst_huber, mut worst_cauchy): (f64, f64) = (0.0, 0.0);
    let (mut e_plain, mut e_cauchy, mut sd_cauchy) = (0.0, 0.0, 0.0);
    let trials = 10;
    for _ in 0..trials {
        let (mut raw, _) = simulate(Scenario::Full, 0.01, 2000, &mut rng);
        for x in raw.iter_mut() {
            if rng.uniform() < 0.05 {
                let axis = ((3.0 * rng.uniform()) as usize).min(2);
                x[axis] += 0.3 + 0.5 * rng.uniform();
            }
        }
        let plain = fit(&raw, &opts(None)).expect("plain fit");
        let huber = fit(&raw, &opts(Some(Robust::Huber))).expect("huber fit");
        let cauchy = fit(&raw, &opts(Some(Robust::Cauchy))).expect("cauchy fit");
        let (_, ep) = errors(&plain);
        let (zh, _) = errors(&huber);
        let (zc, ec) = errors(&cauchy);
        worst_huber = worst_huber.max(zh);
        worst_cauchy = worst_cauchy.max(zc);
        e_plain += ep;
        e_cauchy += ec;
        sd_cauchy += mat3::norm(cauchy.offset_std);
        assert!(plain.outliers > 50, "{}", plain.outliers);
    }
    let k = trials as f64;
    println!(
        "mean offset error: plain {:.4}, cauchy {:.4} (cauchy's standard error {:.4}); \
         largest |z| huber {worst_huber:.2}, cauchy {worst_cauchy:.2}",
        e_plain / k,
        e_cauchy / k,
        sd_cauchy / k
    );
    assert!(e_plain > 10.0 * sd_cauchy, "{e_plain} vs {sd_cauchy}");
    assert!(worst_huber < 4.0, "{worst_huber}");
    assert!(worst_cauchy < 4.0, "{worst_cauchy}");
    assert!(e_cauchy < 0.1 * e_plain, "{e_cauchy} vs {e_plain}");
}

/// On clean data (a full sphere, 1 % noise, 2000 samples) the robust fits match the plain
/// one. Both losses are tuned for 95 % efficiency under Gaussian noise, so a robust estimate
/// differs from the plain one by about `√(1/0.95 − 1) ≈ 0.23` standard errors RMS: over 5
/// trials (30 values per loss) the RMS difference is under 0.35 and none over 1; the standard
/// errors agree within 10 %.
#[test]
fn robust_losses_match_least_squares_on_clean_data() {
    let mut rng = SimRng::new(32);
    let mut diffs: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for _ in 0..5 {
        let (raw, _) = simulate(Scenario::Full, 0.01, 2000, &mut rng);
        let plain = fit(&raw, &opts(None)).expect("plain fit");
        for (r, out) in [Robust::Huber, Robust::Cauchy]
            .into_iter()
            .zip(diffs.iter_mut())
        {
            let f = fit(&raw, &opts(Some(r))).expect("robust fit");
            for k in 0..3 {
                out.push((f.offset[k] - plain.offset[k]) / plain.offset_std[k]);
                out.push((f.matrix[k][k] - plain.matrix[k][k]) / plain.matrix_std[k][k]);
                let s = f.offset_std[k] / plain.offset_std[k];
                assert!(
                    (0.9..1.1).contains(&s),
                    "{}: offset std ratio {s}",
                    r.name()
                );
            }
        }
    }
    for (r, d) in ["huber", "cauchy"].iter().zip(&diffs) {
        let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
        let max = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        println!("{r}: RMS difference from least squares {rms:.3} SE, largest {max:.3}");
        assert!(rms < 0.35 && max < 1.0, "{r}: {d:?}");
    }
}

/// A hemisphere about the oblique direction (1, 1, −1)/√3 (a board mounted at an angle):
/// the advice names the missing side as a vector near (−0.58, −0.58, 0.58), and two rotation
/// axes at right angles to it, not a sensor axis.
#[test]
fn a_gap_along_an_oblique_direction_is_named_as_a_vector() {
    let s3 = 3f64.sqrt();
    let centre: Vec3 = [1.0 / s3, 1.0 / s3, -1.0 / s3];
    let mut rng = SimRng::new(33);
    let raw: Vec<Vec3> = (0..1000)
        .map(|_| {
            let d = rng.gaussian3();
            let u = mat3::scale(d, 1.0 / mat3::norm(d));
            let u = if mat3::dot(u, centre) < 0.0 {
                mat3::scale(u, -1.0)
            } else {
                u
            };
            let e = rng.gaussian3();
            mat3::add(mat3::add(u, [0.1, -0.2, 0.05]), mat3::scale(e, 0.002))
        })
        .collect();
    let f = fit(
        &raw,
        &FitOptions {
            model: Model::Sphere,
            ..opts(None)
        },
    )
    .expect("a hemisphere determines the sphere model");
    assert!(
        (35..=55).contains(&f.coverage.empty),
        "{:?}",
        f.coverage.empty
    );
    let advice = f.coverage.advice().expect("half the sphere is a gap");
    let vector = |from: usize| -> Vec3 {
        let nums: Vec<f64> = advice[from..]
            .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
            .filter(|t| !t.is_empty() && *t != "-" && *t != ".")
            .take(3)
            .map(|t| t.parse().expect("a number"))
            .collect();
        [nums[0], nums[1], nums[2]]
    };
    // The missing side, named as a vector within 10 degrees of the true one (the regions'
    // centres estimate it).
    let at = advice
        .find("along the sensor's direction (")
        .expect("named as a vector");
    let missing = vector(at + "along the sensor's direction".len());
    assert!(
        mat3::dot(missing, centre) < -10f64.to_radians().cos(),
        "{advice}"
    );
    // The two axes it names are unit vectors at right angles to that side.
    let at = advice.find("such as (").expect("axes named") + "such as".len();
    let first = vector(at);
    let second = vector(at + advice[at..].find(") or (").expect("two axes") + 3);
    for axis in [first, second] {
        assert!((mat3::norm(axis) - 1.0).abs() < 0.01, "{advice}");
        assert!(mat3::dot(axis, missing).abs() < 0.01, "{advice}");
    }
}
