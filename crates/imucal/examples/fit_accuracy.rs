//! Prints the ellipsoid fits' Monte Carlo accuracy against the Cramér–Rao bound, per
//! scenario, noise and sample count (see `bench/fit_accuracy.sh`).
//!
//! `cargo run --release -p imucal --example fit_accuracy -- [TRIALS_300 [TRIALS_2000]]`

use imucal::fit::accuracy::{study, study_with_outliers, Cell, Scenario, GAUSSIAN_BEYOND, METHODS};
use imucal::fit::ellipsoid::{FitOptions, Method, Model, Robust};

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    // IMUCAL_ACCURACY_ONLY=hemisphere limits the table to one scenario.
    let only = std::env::var("IMUCAL_ACCURACY_ONLY").ok();
    let trials = |n: usize| match n {
        300 => args.first().copied().unwrap_or(200),
        _ => args.get(1).copied().unwrap_or(60),
    };
    println!(
        "offset/bound and matrix/bound: RMS error over the Cramer-Rao bound; SE/err: reported \
         over actual RMS error (offset, matrix diagonal); in1: share within one reported SE; \
         maxz: largest error in reported SEs; >2, >3: share of errors beyond 2 and 3 reported \
         SEs (Gaussian: {:.2} %, {:.2} %); >4: how many beyond 4; p3, p4: the chance of at \
         least that many beyond 3 and 4 if the errors were Gaussian with the reported SEs \
         (Poisson; a small p is a heavy tail, not chance); p3s: the same at the cell's own \
         RMS error in SEs (a small p3 with a large p3s is a uniform over- or understatement of \
         the SEs, not a tail); R: trials refused (exit 3)",
        100.0 * GAUSSIAN_BEYOND[0],
        100.0 * GAUSSIAN_BEYOND[1]
    );
    println!(
        "{:<10} {:>5} {:>5} {:<8} {:>6} {:>8} {:>8} {:>6} {:>6} {:>5} {:>6} {:>8} {:>6} {:>6} {:>3} {:>5} {:>5} {:>5}",
        "scenario",
        "n",
        "noise",
        "method",
        "R",
        "off/bnd",
        "mat/bnd",
        "SEo",
        "SEm",
        "in1",
        "maxz",
        "gainbias",
        ">2%",
        ">3%",
        ">4",
        "p3",
        "p4",
        "p3s"
    );
    let scenarios = [
        Scenario::Full,
        Scenario::Cap(120.0),
        Scenario::Cap(90.0),
        Scenario::Cap(60.0),
        Scenario::FlatVehicle,
    ];
    for n in [300, 2000] {
        for sc in scenarios {
            if only.as_ref().is_some_and(|o| *o != sc.name()) {
                continue;
            }
            for sigma in [0.005, 0.02, 0.1] {
                for (mi, method) in METHODS.iter().enumerate() {
                    let opts = FitOptions {
                        model: Model::Full,
                        method: *method,
                        bias_correction: std::env::var_os("IMUCAL_ACCURACY_NO_BIAS_CORRECTION")
                            .is_none(),
                        ..FitOptions::default()
                    };
                    let seed = 1000 * n as u64 + (sigma * 1e4) as u64 + mi as u64;
                    let c = study(sc, sigma, n, trials(n), &opts, seed);
                    let name = match method {
                        Method::Course(_) => "course20",
                        m => m.name(),
                    };
                    row(sc, n, sigma, name, &c);
                }
            }
        }
    }
    println!(
        "robust losses (ml, --robust huber|cauchy) with {:.0} % gross outliers (0.2-1 field \
         units, random directions); the bound is the clean samples'",
        100.0 * OUTLIERS
    );
    for (sc, n) in [
        (Scenario::Full, 300),
        (Scenario::Full, 2000),
        (Scenario::Cap(120.0), 2000),
        (Scenario::Cap(90.0), 2000),
    ] {
        if only.as_ref().is_some_and(|o| *o != sc.name()) {
            continue;
        }
        for sigma in [0.005, 0.02] {
            for (ri, robust) in [Robust::Huber, Robust::Cauchy].into_iter().enumerate() {
                let opts = FitOptions {
                    model: Model::Full,
                    method: Method::Ml,
                    robust: Some(robust),
                    ..FitOptions::default()
                };
                let seed = 7_000_000 + 1000 * n as u64 + (sigma * 1e4) as u64 + ri as u64;
                let c = study_with_outliers(sc, (sigma, OUTLIERS), n, trials(n), &opts, seed);
                row(sc, n, sigma, robust.name(), &c);
            }
        }
    }
}

/// The share of gross outliers in the robust losses' table.
const OUTLIERS: f64 = 0.05;

/// One row of the table.
fn row(sc: Scenario, n: usize, sigma: f64, name: &str, c: &Cell) {
    let share = |k: usize| 100.0 * c.beyond[k] as f64 / c.values.max(1) as f64;
    let chance = |k: usize| poisson_tail(c.beyond[k], GAUSSIAN_BEYOND[k] * c.values as f64);
    let own_scale = poisson_tail(
        c.beyond[1],
        erfc(3.0 / (c.z_rms * std::f64::consts::SQRT_2)) * c.values as f64,
    );
    println!(
        "{:<10} {:>5} {:>4.1}% {:<8} {:>6} {:>8.2} {:>8.2} {:>6.2} {:>6.2} {:>5.2} {:>6.1} {:>+8.4} {:>6.2} {:>6.2} {:>3} {:>5.2} {:>5.2} {:>5.2}",
        sc.name(),
        n,
        sigma * 100.0,
        name,
        format!("{}/{}", c.refused, c.trials),
        c.offset_over_bound,
        c.matrix_over_bound,
        c.offset_reported_over_actual,
        c.matrix_reported_over_actual,
        c.inside_one_se,
        c.max_z,
        c.gain_bias,
        share(0),
        share(1),
        c.beyond[2],
        chance(1),
        chance(2),
        own_scale
    );
}

/// `P(K ≥ k)` for `K` Poisson with mean `mean`: the chance of at least `k` values beyond a
/// threshold that each of many independent values passes with a small probability.
fn poisson_tail(k: usize, mean: f64) -> f64 {
    let mut term = (-mean).exp();
    let mut below = 0.0;
    for i in 0..k {
        below += term;
        term *= mean / (i + 1) as f64;
    }
    (1.0 - below).max(0.0)
}

/// The complementary error function, `erfc(x) = 1 − erf(x)` for `x ≥ 0` (Abramowitz and
/// Stegun 7.1.26, absolute error below 1.5e-7; 1 for a NaN argument, as for no values).
fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return 1.0;
    }
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    poly * (-x * x).exp()
}
