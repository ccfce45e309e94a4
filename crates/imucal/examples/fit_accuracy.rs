//! Prints the ellipsoid fits' Monte Carlo accuracy against the Cramér–Rao bound, per
//! scenario, noise and sample count (see `bench/fit_accuracy.sh`).
//!
//! `cargo run --release -p imucal --example fit_accuracy -- [TRIALS_300 [TRIALS_2000]]`

use imucal::fit::accuracy::{study, Scenario, METHODS};
use imucal::fit::ellipsoid::{FitOptions, Method, Model};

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
         maxz: largest error in reported SEs; R: trials refused (exit 3)"
    );
    println!(
        "{:<10} {:>5} {:>5} {:<8} {:>6} {:>8} {:>8} {:>6} {:>6} {:>5} {:>6} {:>8}",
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
        "gainbias"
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
                    println!(
                        "{:<10} {:>5} {:>4.1}% {:<8} {:>6} {:>8.2} {:>8.2} {:>6.2} {:>6.2} {:>5.2} {:>6.1} {:>+8.4}",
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
                        c.gain_bias
                    );
                }
            }
        }
    }
}
