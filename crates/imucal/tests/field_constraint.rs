//! The known field as a constraint on the ellipsoid's size, against simulations with known
//! truth: a partial coverage the samples alone leave undetermined (refused) is fitted once
//! the field is known, with standard errors that cover the truth; a wrong field biases it.
//!
//! The truth is the simulator's matrix scaled to `det M = 1` (a sensor whose nominal
//! sensitivity is right on average: the raw samples are in the output's unit), so the field
//! `F = 1` is the raw ellipsoid's equal-volume radius, which is what the constraint assumes.

use imucal::core::mat3::{self, Mat3, Vec3};
use imucal::fit::accuracy::{simulate, Scenario, TRUE_MATRIX, TRUE_OFFSET};
use imucal::fit::ellipsoid::{fit, Field, FieldConstraint, FitOptions, Method, Model};
use imucal::sim::rng::SimRng;

/// The truth in the raw units of samples scaled by `det(TRUE_MATRIX)^(1/3)`.
fn truth() -> (Mat3, Vec3, f64) {
    let c = mat3::det(&TRUE_MATRIX).cbrt();
    (
        TRUE_MATRIX.map(|r| r.map(|v| v / c)),
        mat3::scale(TRUE_OFFSET, c),
        c,
    )
}

#[derive(Debug, Default)]
struct Outcome {
    trials: usize,
    refused: usize,
    constrained: usize,
    /// Share of offset components and diagonal entries within one standard error.
    inside_one_se: f64,
    max_z: f64,
    /// RMS reported standard error over RMS actual error (offsets and diagonal entries).
    reported_over_actual: f64,
    /// Mean relative error of each diagonal entry (the gain bias).
    gain_bias: [f64; 3],
    /// Mean offset error along z, field units.
    offset_z_bias: f64,
    /// The largest diagonal standard error, relative.
    worst_gain_std: f64,
}

fn study(
    scenario: Scenario,
    sigma: f64,
    n: usize,
    trials: usize,
    opts: &FitOptions,
    seed: u64,
) -> Outcome {
    let (m, b, c) = truth();
    let mut rng = SimRng::new(seed);
    let mut o = Outcome {
        trials,
        ..Outcome::default()
    };
    let (mut inside, mut count, mut s2, mut a2, mut fitted) = (0usize, 0usize, 0.0, 0.0, 0usize);
    for _ in 0..trials {
        let (raw, _) = simulate(scenario, sigma, n, &mut rng);
        let raw: Vec<Vec3> = raw.iter().map(|x| mat3::scale(*x, c)).collect();
        let Ok(f) = fit(&raw, opts) else {
            o.refused += 1;
            continue;
        };
        fitted += 1;
        o.constrained += usize::from(f.field_constrained);
        for k in 0..3 {
            let eo = f.offset[k] - b[k];
            let em = f.matrix[k][k] - m[k][k];
            o.gain_bias[k] += f.matrix[k][k] / m[k][k] - 1.0;
            o.worst_gain_std = o.worst_gain_std.max(f.matrix_std[k][k] / m[k][k]);
            for (e, s) in [(eo, f.offset_std[k]), (em, f.matrix_std[k][k])] {
                let z = (e / s).abs();
                inside += usize::from(z <= 1.0);
                count += 1;
                o.max_z = o.max_z.max(z);
                s2 += s * s;
                a2 += e * e;
            }
        }
        o.offset_z_bias += f.offset[2] - b[2];
    }
    o.inside_one_se = inside as f64 / count.max(1) as f64;
    o.reported_over_actual = (s2 / a2.max(1e-300)).sqrt();
    o.gain_bias = o.gain_bias.map(|g| g / fitted.max(1) as f64);
    o.offset_z_bias /= fitted.max(1) as f64;
    o
}

fn ml(field: Field, constraint: FieldConstraint) -> FitOptions {
    FitOptions {
        model: Model::Full,
        method: Method::Ml,
        field,
        field_constraint: constraint,
        ..FitOptions::default()
    }
}

/// The goals of issue #14 on a cell (60–76 % inside one standard error, none beyond 4,
/// reported errors within 20 % of the actual ones), each widened by two Monte Carlo standard
/// deviations for `6·trials` values.
fn check(o: &Outcome, what: &str) {
    let k = 6.0 * (o.trials - o.refused) as f64;
    let share = 2.0 * (0.68f64 * 0.32 / k).sqrt();
    assert!(
        (0.60 - share..=0.76 + share).contains(&o.inside_one_se),
        "{what}: {o:?}"
    );
    assert!(o.max_z < 4.0, "{what}: {o:?}");
    let rms_noise = 2.0 / (2.0 * k).sqrt();
    assert!(
        (o.reported_over_actual - 1.0).abs() < 0.2 + rms_noise,
        "{what}: {o:?}"
    );
}

/// A flat vehicle (yaw 360°, tilt ±30°) and a 60-degree cap at 2 % noise, 300 samples: every
/// trial is refused with `--field auto` and with the field known but unconstrained; with the
/// known field as the constraint (when needed) every one is fitted, and the errors cover the
/// truth.
#[test]
fn partial_coverage_refused_alone_is_fitted_with_the_known_field() {
    for (scenario, seed) in [(Scenario::FlatVehicle, 11), (Scenario::Cap(60.0), 12)] {
        let what = scenario.name();
        let alone = study(
            scenario,
            0.02,
            300,
            10,
            &ml(Field::Auto, FieldConstraint::Never),
            seed,
        );
        assert_eq!(alone.refused, alone.trials, "{what} auto: {alone:?}");
        let unconstrained = study(
            scenario,
            0.02,
            300,
            10,
            &ml(Field::Value(1.0), FieldConstraint::Never),
            seed,
        );
        assert_eq!(
            unconstrained.refused, unconstrained.trials,
            "{what}: {unconstrained:?}"
        );
        let known = study(
            scenario,
            0.02,
            300,
            60,
            &ml(Field::Value(1.0), FieldConstraint::WhenNeeded),
            seed,
        );
        assert_eq!(
            (known.refused, known.constrained),
            (0, 60),
            "{what}: {known:?}"
        );
        println!("{what}, 2 %, known field: {known:?}");
        check(&known, &what);
    }
}

/// Where the samples alone determine the fit (a flat vehicle at 0.5 % noise), the constraint
/// makes the offset along the poorly seen axis (z) better determined: its standard error
/// shrinks, and the truth stays covered.
#[test]
fn the_constraint_shrinks_the_standard_error_along_the_poorly_seen_axis() {
    let (_, b, c) = truth();
    let mut rng = SimRng::new(13);
    let (raw, _) = simulate(Scenario::FlatVehicle, 0.005, 300, &mut rng);
    let raw: Vec<Vec3> = raw.iter().map(|x| mat3::scale(*x, c)).collect();
    let free = fit(&raw, &ml(Field::Value(1.0), FieldConstraint::Never)).expect("determined");
    let with = fit(&raw, &ml(Field::Value(1.0), FieldConstraint::Always)).expect("determined");
    assert!(!free.field_constrained && with.field_constrained);
    assert!(
        with.offset_std[2] < 0.5 * free.offset_std[2],
        "{:?} vs {:?}",
        with.offset_std,
        free.offset_std
    );
    assert!((with.offset[2] - b[2]).abs() < 4.0 * with.offset_std[2]);
    // WhenNeeded leaves a determined fit alone.
    let needed = fit(&raw, &ml(Field::Value(1.0), FieldConstraint::WhenNeeded)).expect("fit");
    assert!(!needed.field_constrained);
    assert_eq!(needed.offset, free.offset);
}

/// A field 2 % off the raw ellipsoid's true equal-volume radius biases the fit where the
/// constraint does the work: on a flat vehicle at 2 % noise the offset along z moves by about
/// 1.7 × 2 % of the field (the family the constraint picks from trades the radius along z
/// against the offset), the gain along z drops by about 1.5 % and those across rise by about
/// 0.8 % (their geometric mean stays), and the standard errors no longer cover the truth.
#[test]
fn a_wrong_known_field_biases_the_offset_along_the_poorly_seen_axis() {
    let wrong = study(
        Scenario::FlatVehicle,
        0.02,
        300,
        20,
        &ml(Field::Value(1.02), FieldConstraint::Always),
        11,
    );
    println!("flat, 2 %, field 2 % off: {wrong:?}");
    assert_eq!(wrong.refused, 0, "{wrong:?}");
    assert!(
        (0.025..0.045).contains(&wrong.offset_z_bias.abs()),
        "{wrong:?}"
    );
    assert!((-0.02..-0.01).contains(&wrong.gain_bias[2]), "{wrong:?}");
    assert!(wrong.max_z > 4.0, "{wrong:?}");
}

/// At 10 % noise (2000 samples, the constraint always applied) the standard errors come from
/// the sandwich covariance with the constraint's rows in its Hessian, and cover the truth on
/// a flat vehicle and a 60-degree cap (measured at these seeds, 60 trials: reported/actual
/// 0.99 and 0.95, 69 % and 70 % inside one standard error, largest error 3.4 and 3.1).
#[test]
fn constrained_fits_at_ten_percent_noise_report_honest_errors() {
    for (scenario, seed) in [(Scenario::FlatVehicle, 21), (Scenario::Cap(60.0), 22)] {
        let o = study(
            scenario,
            0.1,
            2000,
            60,
            &ml(Field::Value(1.0), FieldConstraint::Always),
            seed,
        );
        assert!(o.refused <= 6, "{scenario:?}: {o:?}");
        check(&o, &format!("{scenario:?} at 10 %"));
    }
}
