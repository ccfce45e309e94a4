//! The maximum-likelihood ellipsoid fit against simulations with known truth: its errors over
//! the Cramér–Rao bound and the honesty of its standard errors, from a full sphere down to a
//! flat vehicle, and the refusal where the data does not determine the calibration.
//!
//! Every tolerance adds the Monte Carlo uncertainty of the figure tested (two standard
//! deviations) to the goal: an RMS over `k` squared Gaussian errors has a relative standard
//! deviation of `1/√(2k)`, a share `p` over `k` values one of `√(p(1 − p)/k)`.

use imucal::fit::accuracy::{study, study_with_outliers, Cell, Scenario, GAUSSIAN_BEYOND};
use imucal::fit::ellipsoid::{FitOptions, Method, Model, Robust};

fn ml() -> FitOptions {
    FitOptions {
        model: Model::Full,
        method: Method::Ml,
        ..FitOptions::default()
    }
}

/// Checks the goals on a cell none of whose trials was refused: errors within `goal` times the
/// bound, standard errors within 20 % of the actual RMS errors, 60–76 % of the truths inside
/// one standard error, none beyond 4.
fn check(c: &Cell, goal: f64, what: &str) {
    let rms_noise = check_errors(c, what);
    assert!(c.offset_over_bound < goal + rms_noise, "{what}: {c:?}");
    assert!(c.matrix_over_bound < goal + rms_noise, "{what}: {c:?}");
    assert!(c.max_z < 4.0, "{what}: {c:?}");
}

/// Checks the standard errors of a cell none of whose trials was refused: within 20 % of the
/// actual RMS errors, 60–76 % of the truths inside one; returns the RMS ratio's tolerance.
fn check_errors(c: &Cell, what: &str) -> f64 {
    assert_eq!(c.refused, 0, "{what}: {c:?}");
    let k = 3.0 * c.trials as f64;
    let rms_noise = 2.0 / (2.0 * k).sqrt();
    for r in [c.offset_reported_over_actual, c.matrix_reported_over_actual] {
        assert!((r - 1.0).abs() < 0.2 + rms_noise, "{what}: {c:?}");
    }
    let share = 2.0 * (0.68f64 * 0.32 / (2.0 * k)).sqrt();
    assert!(
        (0.60 - share..=0.76 + share).contains(&c.inside_one_se),
        "{what}: {c:?}"
    );
    rms_noise
}

#[test]
fn hemisphere_at_two_percent_noise_reaches_the_bound() {
    let c = study(Scenario::Cap(90.0), 0.02, 300, 60, &ml(), 1);
    check(&c, 1.1, "hemisphere 2 %");
}

#[test]
fn partial_coverage_and_flat_vehicle_reach_the_bound() {
    let c = study(Scenario::Cap(120.0), 0.02, 300, 40, &ml(), 2);
    check(&c, 1.1, "cap120 2 %");
    let c = study(Scenario::FlatVehicle, 0.005, 300, 40, &ml(), 3);
    check(&c, 1.1, "flat 0.5 %");
}

#[test]
fn ten_percent_noise_stays_within_one_and_a_half_bounds() {
    let c = study(Scenario::Full, 0.1, 300, 40, &ml(), 4);
    check(&c, 1.5, "full 10 %");
}

#[test]
fn undetermined_data_is_refused() {
    // A 60-degree cap at 10 % noise: the bound itself is over 10 % of the field.
    let c = study(Scenario::Cap(60.0), 0.1, 300, 10, &ml(), 5);
    assert_eq!(c.refused, c.trials, "{c:?}");
}

/// At 10 % noise the noise inflates the fitted ellipsoid, so the matrix's gains come out low by
/// about σ² = 1 %; the bias correction removes it (the mean over 12 trials of 2000 samples has
/// a standard error of about 0.06 %).
#[test]
fn bias_correction_removes_the_gain_bias() {
    let plain = FitOptions {
        bias_correction: false,
        ..ml()
    };
    let without = study(Scenario::Full, 0.1, 2000, 12, &plain, 6);
    let with = study(Scenario::Full, 0.1, 2000, 12, &ml(), 6);
    assert!((-0.013..-0.007).contains(&without.gain_bias), "{without:?}");
    assert!(with.gain_bias.abs() < 0.002, "{with:?}");
    assert!(
        with.matrix_over_bound < without.matrix_over_bound,
        "{with:?} {without:?}"
    );
}

/// A hemisphere of 2000 samples at 10 % noise, where the information understates the errors
/// (each foot point moves with its sample's tangential noise): the sandwich covariance keeps
/// the reported standard errors honest. 200 trials, 600 values of each kind: the RMS
/// ratio's Monte Carlo standard deviation is about 0.03, the share's 0.013. Measured at this
/// seed: reported/actual 0.99 (offset) and 0.95 (matrix diagonal), 69 % inside one standard
/// error, the largest error 4.01 standard errors, none refused (the table's seed,
/// `fit_accuracy 200 200`: 0.96, 0.94, 68 %, 3.6, none refused; judged by the fit's own
/// standard errors, which grow as its centre errs away from the hemisphere, a quarter of the
/// trials were refused and the rest carried a gain bias of +1.3 %; with the parametric
/// bootstrap the sandwich replaced 0.78, 0.75, 62 %, 4.1; with the information alone 0.65,
/// 0.64, 58 %, 4.8 at 100 trials). With errors 1.05 times the reported ones, one of 1200
/// Gaussian values lies beyond 4 standard errors in about one run in six, so the largest is
/// held to 4.5.
#[test]
fn hemisphere_at_ten_percent_noise_reports_honest_errors() {
    let c = study(Scenario::Cap(90.0), 0.1, 2000, 200, &ml(), 7);
    println!("{c:?}");
    assert!(c.refused < c.trials / 10, "{c:?}");
    for r in [c.offset_reported_over_actual, c.matrix_reported_over_actual] {
        assert!((0.8..=1.2).contains(&r), "{c:?}");
    }
    assert!((0.55..=0.80).contains(&c.inside_one_se), "{c:?}");
    assert!(c.max_z < 4.5, "{c:?}");
}

/// The robust losses' standard errors are the M-estimator's sandwich covariance: on a full
/// sphere of 300 samples at 0.5 % noise with 5 % gross outliers (0.2–1 field units, 40–200
/// times the noise), Huber's and Cauchy's reported errors are within 20 % of the actual RMS
/// errors and 60–76 % of the truths lie inside one of them (each widened by two Monte Carlo
/// standard deviations for 180 values of each kind), and the errors beyond 3 standard errors
/// are no more than chance allows (a Gaussian gives 0.27 % of 360 values, about 1; more than
/// 3 has a chance of 1.7 % for honest errors). The IRLS information the fits reported before
/// gave 2.6 (Huber) and 2.0 (Cauchy) times the actual offset errors here, 99 % and 92 % inside
/// one standard error (100 trials of another seed; the sandwich 1.01 and 1.05 there); at this
/// seed the sandwich gives 0.98/0.98 and 0.98/1.11, 66 % and 71 %.
#[test]
fn robust_losses_report_honest_errors_through_gross_outliers() {
    let trials = 60;
    for (robust, seed) in [(Robust::Huber, 8), (Robust::Cauchy, 9)] {
        let opts = FitOptions {
            robust: Some(robust),
            ..ml()
        };
        let c = study_with_outliers(Scenario::Full, (0.005, 0.05), 300, trials, &opts, seed);
        let what = robust.name();
        println!("{what}: {c:?}");
        check_errors(&c, what);
        let expected = GAUSSIAN_BEYOND[1] * c.values as f64;
        assert!(c.beyond[1] as f64 <= 1.0 + 3.0 * expected, "{what}: {c:?}");
    }
}

/// A 60-degree cap of 2000 samples at 2 % noise, where the offset along z has a standard error
/// of about 3.8 % of the field, just below the 4 % limit. The fit's own standard error grows
/// as its centre errs away from the cap (from 3.0 % at +2.4 to 5.0 % at −3.4 of the bound's
/// standard errors, at the table's seed); judged by it, 21 of 200 trials were refused, the
/// ones that erred that way, and the others' errors came out at 0.8 of their standard errors
/// (reported over actual 1.22/1.21, errors 0.79 of the bound). Judged at the algebraic sphere
/// fit, which does not move with that error, every trial of the cell is fitted and the
/// standard errors match the errors (`fit_accuracy 200 200`: 1.00/1.01, 68 % inside one, the
/// errors 0.98 of the bound). 60 trials: 180 values of each kind, tolerances as [`check`].
#[test]
fn a_coverage_near_the_limit_is_judged_without_selecting_the_errors() {
    let c = study(Scenario::Cap(60.0), 0.02, 2000, 60, &ml(), 10);
    println!("{c:?}");
    check(&c, 1.1, "cap60 2000 2 %");
}
