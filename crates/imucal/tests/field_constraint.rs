//! The known field as a constraint on the ellipsoid's size, against simulations with known
//! truth: a partial coverage the samples alone leave undetermined (refused) is fitted once
//! the field is known, with standard errors that cover the truth; a wrong field biases it.
//!
//! The truth is the simulator's matrix scaled to `det M = 1` (a sensor whose nominal
//! sensitivity is right on average: the raw samples are in the output's unit), so the field
//! `F = 1` is the raw ellipsoid's equal-volume radius, which is what the constraint assumes;
//! where a study draws the sensor's mean gain off nominal, the raw samples are scaled by it and
//! the constraint's target is off by as much, which the target's tolerance must cover.

use imucal::core::mat3::{self, Mat3, Vec3};
use imucal::fit::accuracy::{simulate, Scenario, TRUE_MATRIX, TRUE_OFFSET};
use imucal::fit::ellipsoid::{
    fit, EllipsoidFit, Field, FieldConstraint, FitOptions, Method, Model, TargetTolerance,
};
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
    /// Independent values per fitted trial (6; 1 where a per-trial gain draw drives all six).
    independent_per_trial: usize,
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
    study_with_gains(scenario, sigma, n, trials, opts, seed, 0.0)
}

/// [`study`] with the sensor's geometric-mean gain drawn per trial as `e^δ` times nominal,
/// `δ ~ N(0, gain_sd²)` (from its own generator, so the noise is [`study`]'s): the raw samples
/// are scaled by it, the true matrix divided and the true offset multiplied.
fn study_with_gains(
    scenario: Scenario,
    sigma: f64,
    n: usize,
    trials: usize,
    opts: &FitOptions,
    seed: u64,
    gain_sd: f64,
) -> Outcome {
    let (m0, b0, c) = truth();
    let mut rng = SimRng::new(seed);
    let mut gains = SimRng::new(seed ^ 0x9e37_79b9);
    let mut o = Outcome {
        trials,
        independent_per_trial: if gain_sd > 0.0 { 1 } else { 6 },
        ..Outcome::default()
    };
    let (mut inside, mut count, mut s2, mut a2, mut fitted) = (0usize, 0usize, 0.0, 0.0, 0usize);
    for _ in 0..trials {
        let (raw, _) = simulate(scenario, sigma, n, &mut rng);
        let k = if gain_sd > 0.0 {
            (gain_sd * gains.gaussian()).exp()
        } else {
            1.0
        };
        let m = m0.map(|r| r.map(|v| v / k));
        let b = mat3::scale(b0, k);
        let raw: Vec<Vec3> = raw.iter().map(|x| mat3::scale(*x, c * k)).collect();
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

/// [`ml`] with the target's tolerance: `gain` relative, the field exact.
fn ml_tolerant(field: Field, constraint: FieldConstraint, gain: f64) -> FitOptions {
    FitOptions {
        target_tolerance: TargetTolerance { gain, field: 0.0 },
        ..ml(field, constraint)
    }
}

/// The goals of issue #14 on a cell (60–76 % inside one standard error, none beyond 4,
/// reported errors within 20 % of the actual ones), each widened by two Monte Carlo standard
/// deviations for the cell's independent values: the goals it misses, in words.
fn missed(o: &Outcome) -> Vec<&'static str> {
    let k = (o.independent_per_trial * (o.trials - o.refused)) as f64;
    let share = 2.0 * (0.68f64 * 0.32 / k).sqrt();
    let rms_noise = 2.0 / (2.0 * k).sqrt();
    let mut missed = Vec::new();
    if !(0.60 - share..=0.76 + share).contains(&o.inside_one_se) {
        missed.push("60-76 % inside one standard error");
    }
    if o.max_z >= 4.0 {
        missed.push("none beyond 4 standard errors");
    }
    if (o.reported_over_actual - 1.0).abs() >= 0.2 + rms_noise {
        missed.push("reported errors within 20 % of the actual ones");
    }
    missed
}

fn check(o: &Outcome, what: &str) {
    let missed = missed(o);
    assert!(missed.is_empty(), "{what}: missed {missed:?}: {o:?}");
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

/// A sensor whose mean gain is off nominal by `e^δ`, `δ ~ N(0, (1 %)²)` per trial, on a flat
/// vehicle and a 60-degree cap (2 % noise, 300 samples, the constraint when needed): with the
/// gain tolerance of 1 % the standard errors cover the truth (the goals hold, judged on the 60
/// trials as independent values, since one draw moves all six); with the target taken as exact
/// (tolerance 0, the old standard errors) they are too small and miss them.
#[test]
fn a_mean_gain_off_nominal_is_covered_by_the_gain_tolerance() {
    let sd = 0.01;
    for (scenario, seed) in [(Scenario::FlatVehicle, 31), (Scenario::Cap(60.0), 32)] {
        let what = scenario.name();
        let run = |tolerance: f64| {
            study_with_gains(
                scenario,
                0.02,
                300,
                60,
                &ml_tolerant(Field::Value(1.0), FieldConstraint::WhenNeeded, tolerance),
                seed,
                sd,
            )
        };
        let with = run(sd);
        println!("{what}, gain off by 1 %, tolerance 1 %: {with:?}");
        assert_eq!(
            (with.refused, with.constrained),
            (0, 60),
            "{what}: {with:?}"
        );
        check(&with, &what);
        let exact = run(0.0);
        println!("{what}, gain off by 1 %, tolerance 0: {exact:?}");
        // Short of the goals beyond their Monte Carlo widening, and of the 20 % literally.
        assert!(exact.reported_over_actual < 0.8, "{what}: {exact:?}");
        let missed = missed(&exact);
        assert!(
            missed.contains(&"60-76 % inside one standard error")
                && missed.contains(&"none beyond 4 standard errors"),
            "{what}: {exact:?}"
        );
    }
}

/// The target's share of a constrained fit's variance against refits with the field moved
/// (flat vehicle, 2 % noise, the bias correction on): each offset's and each diagonal entry's
/// standard error with a tolerance `σ_t` is `√(se₀² + (σ_t·∂x/∂ln F)²)`, `se₀` that of the
/// target taken as exact and the derivative from fits at `F = e^{±0.01}` (the matrix compared
/// as `M/F·1`, since the field also scales `M`).
#[test]
fn the_targets_share_of_the_variance_matches_refits_with_the_field_moved() {
    let (_, _, c) = truth();
    let mut rng = SimRng::new(14);
    let (raw, _) = simulate(Scenario::FlatVehicle, 0.02, 300, &mut rng);
    let raw: Vec<Vec3> = raw.iter().map(|x| mat3::scale(*x, c)).collect();
    let at = |field: f64, tolerance: f64| -> EllipsoidFit {
        let opts = ml_tolerant(Field::Value(field), FieldConstraint::Always, tolerance);
        fit(&raw, &opts).expect("constrained fit")
    };
    let sigma_t = 0.02;
    let exact = at(1.0, 0.0);
    let tolerant = at(1.0, sigma_t);
    assert_eq!(tolerant.offset, exact.offset);
    assert!((tolerant.target_tolerance - sigma_t).abs() < 1e-15);
    let h = 0.01f64;
    let (up, down) = (at(h.exp(), 0.0), at((-h).exp(), 0.0));
    let mut largest_share: f64 = 0.0;
    for k in 0..3 {
        let d_offset = (up.offset[k] - down.offset[k]) / (2.0 * h);
        let d_gain = (up.matrix[k][k] / up.field - down.matrix[k][k] / down.field) / (2.0 * h);
        for (what, se0, se, d) in [
            (
                "offset",
                exact.offset_std[k],
                tolerant.offset_std[k],
                d_offset,
            ),
            (
                "gain",
                exact.matrix_std[k][k],
                tolerant.matrix_std[k][k],
                d_gain,
            ),
        ] {
            let expected = se0.hypot(sigma_t * d);
            largest_share = largest_share.max(sigma_t * d.abs() / se0);
            assert!(
                (se - expected).abs() < 0.02 * expected,
                "{what} {k}: {se} vs {expected} (exact {se0}, derivative {d})"
            );
        }
    }
    // The target's share dominates somewhere, so the comparison means something.
    assert!(largest_share > 3.0, "{largest_share}");
}
