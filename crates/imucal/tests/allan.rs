//! Allan-family deviations against published references (Stable32's tables for PHASE.DAT,
//! NIST SP 1065's NBS14 set), simulated gyro noise with known parameters, and bad input.

use imucal::allan::{analyse, InputKind, Kind, Options, RateUnit, TauGrid};
use imucal::Error;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn no_progress() {}

/// Rows `(tau, n, alpha, sigma-as-printed)` of a Stable32 statistics table.
fn stable32_table(path: &std::path::Path) -> Vec<(f64, usize, i32, String)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
                f[3].parse().unwrap(),
                f[5].to_string(),
            )
        })
        .collect()
}

fn numbers(path: &std::path::Path) -> Vec<f64> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter_map(|l| l.trim().parse::<f64>().ok())
        .collect()
}

/// Stable32 prints 5 significant digits: `2.9223e-01`.
fn stable32_fmt(v: f64) -> String {
    let s = format!("{v:.4e}");
    let (mant, exp) = s.split_once('e').unwrap();
    let e: i32 = exp.parse().unwrap();
    format!("{mant}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
}

fn check_stable32(kind: Kind, table: &str) {
    let (Some(data), Some(tab)) = (
        imucal_testdata::shared_file("allan/PHASE.DAT"),
        imucal_testdata::shared_file(table),
    ) else {
        return;
    };
    let x = numbers(&data);
    assert_eq!(x.len(), 1001);
    let rows = stable32_table(&tab);
    let mut opts = Options::new(1.0);
    opts.kind = kind;
    opts.input = InputKind::Phase;
    opts.grid = TauGrid::List(rows.iter().map(|r| r.0).collect());
    let r = analyse(vec![x], &opts, &no_progress).unwrap();
    let (mut acf_taus, mut b1_taus, mut b1_match) = (0, 0, 0);
    for (i, (tau, n, alpha, sigma)) in rows.iter().enumerate() {
        assert_eq!(r.tau[i], *tau);
        assert_eq!(r.n[i], *n, "{table}: terms at tau {tau}");
        assert_eq!(
            stable32_fmt(r.axes[0].dev[i]),
            *sigma,
            "{table} at tau {tau}"
        );
        // Stable32 identifies the noise by lag-1 autocorrelation when the decimated record has
        // at least 30 points; there imucal must agree exactly.
        if 1001usize.div_ceil(r.m[i]) >= 30 {
            acf_taus += 1;
            assert_eq!(
                r.axes[0].alpha[i],
                Some(*alpha),
                "{table}: noise type at tau {tau}"
            );
        } else {
            b1_taus += 1;
            b1_match += usize::from(r.axes[0].alpha[i] == Some(*alpha));
        }
    }
    eprintln!(
        "{table}: {} taus match to 5 digits; noise type agrees at {acf_taus}/{acf_taus} \
         lag-1 ACF taus and {b1_match}/{b1_taus} B1 taus",
        rows.len()
    );
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn stable32_phase_dat_oadev() {
    check_stable32(Kind::Oadev, "allan/PHASE_stable32_oadev.txt");
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn stable32_phase_dat_adev() {
    check_stable32(Kind::Adev, "allan/PHASE_stable32_adev.txt");
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn nbs14_all_published_values() {
    let Some(path) = imucal_testdata::shared_file("allan/nbs14_10point.csv") else {
        return;
    };
    let text = std::fs::read_to_string(path).unwrap();
    let freq: Vec<f64> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.split(',').nth(2).and_then(|v| v.trim().parse().ok()))
        .collect();
    assert_eq!(freq.len(), 9);
    // Parse the published values from the header comment itself.
    let line = text
        .lines()
        .find(|l| l.contains("Published deviations"))
        .unwrap();
    let list = line.split_once(':').unwrap().1;
    let mut checked = 0;
    for item in list.split(';') {
        let mut it = item.split_whitespace();
        let name = it.next().unwrap().to_lowercase();
        let vals: Vec<f64> = it
            .next()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        let kind = Kind::parse(&name).unwrap();
        let mut opts = Options::new(1.0);
        opts.kind = kind;
        opts.grid = TauGrid::List(vec![1.0, 2.0]);
        let r = analyse(vec![freq.clone()], &opts, &no_progress).unwrap();
        for (i, want) in vals.iter().enumerate() {
            let got = r.axes[0].dev[i];
            assert!(
                (got - want).abs() <= 1e-6 * want,
                "{name} tau={}: {got} vs {want}",
                i + 1
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 14);
}

/// White rate noise of density `n` (u/sqrt(Hz)), flicker of one-sided PSD `h_m1/f` (sum of
/// first-order Gauss-Markov processes with time constants 2^k s), and rate random walk `k`
/// (u/s/sqrt(Hz)), sampled at `fs` Hz.
fn simulate(samples: usize, fs: f64, n: f64, h_m1: f64, k: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let dt = 1.0 / fs;
    let mut g = || -> f64 { StandardNormal.sample(&mut rng) };
    // Each Gauss-Markov process has variance q; with time constants spaced by a ratio 2 the
    // bank's PSD is q/(ln 2 · f).
    let q = h_m1 * std::f64::consts::LN_2;
    let taus: Vec<f64> = (0..18).map(|i| 2f64.powi(i)).collect();
    let mut gm = vec![0.0f64; taus.len()];
    let mut walk = 0.0;
    let mut out = Vec::with_capacity(samples);
    for _ in 0..samples {
        let mut flick = 0.0;
        for (s, &tc) in gm.iter_mut().zip(&taus) {
            let a = (-dt / tc).exp();
            *s = a * *s + (q * (1.0 - a * a)).sqrt() * g();
            flick += *s;
        }
        walk += k * dt.sqrt() * g();
        out.push(n * fs.sqrt() * g() + if h_m1 > 0.0 { flick } else { 0.0 } + walk);
    }
    out
}

/// Relative 3-sigma tolerance of a deviation with `edf` degrees of freedom (σ̂/σ has relative
/// standard deviation about 1/√(2·edf)).
fn tol(edf: f64) -> f64 {
    3.0 / (2.0 * edf).sqrt()
}

#[test]
fn simulated_white_and_rate_random_walk_recovered() {
    let (fs, n, k) = (10.0, 0.01, 1e-4);
    let y = simulate(400_000, fs, n, 0.0, k, 7);
    let mut opts = Options::new(1.0 / fs);
    opts.grid = TauGrid::Log(60);
    opts.unit = RateUnit::DegPerS;
    let r = analyse(vec![y], &opts, &no_progress).unwrap();
    let ax = &r.axes[0];
    let noise = ax.noise.as_ref().unwrap();
    let edf_at = |tau: f64| {
        let i = r
            .tau
            .iter()
            .position(|t| *t >= tau)
            .unwrap_or(r.tau.len() - 1);
        ax.edf[i].unwrap()
    };
    let arw = noise.arw.as_ref().unwrap();
    let rel = (arw.value - n).abs() / n;
    // The fit averages many points; the tolerance of its shortest-tau point is conservative.
    assert!(
        rel < tol(edf_at(arw.line.unwrap().tau_max)),
        "N {} vs {n}",
        arw.value
    );
    assert_eq!(arw.unit, "deg/s/sqrt(Hz)");
    assert!((arw.value_alt.unwrap() - 60.0 * arw.value).abs() < 1e-12);
    let rrw = noise.rrw.as_ref().unwrap();
    let l = rrw.line.unwrap();
    let rel = (rrw.value - k).abs() / k;
    assert!(
        rel < tol(edf_at(l.tau_min)),
        "K {} vs {k} over {l:?}",
        rrw.value
    );
    assert_eq!(rrw.estimate, imucal::allan::noise::Estimate::Fit);
    // Intervals bracket the truth at the white-noise taus: σ(τ) = N/√τ.
    for (i, tau) in r.tau.iter().enumerate().take(10) {
        let truth = n / tau.sqrt();
        assert!(ax.ci_low[i].unwrap() < truth * 1.01 && ax.ci_high[i].unwrap() > truth * 0.99);
        assert_eq!(ax.alpha[i], Some(0), "white FM at tau {tau}");
    }
}

#[test]
fn simulated_bias_instability_recovered() {
    // Flicker floor: σ² = 2 ln 2 · h₋₁, so B = √(2 ln 2 · h₋₁)/0.664.
    let (fs, n, h) = (10.0, 0.002, 1e-7);
    let y = simulate(300_000, fs, n, h, 0.0, 11);
    let mut opts = Options::new(1.0 / fs);
    opts.unit = RateUnit::DegPerS;
    let r = analyse(vec![y], &opts, &no_progress).unwrap();
    let ax = &r.axes[0];
    let b = ax
        .noise
        .as_ref()
        .unwrap()
        .bias_instability
        .as_ref()
        .unwrap();
    let floor = (2.0 * std::f64::consts::LN_2 * h).sqrt();
    let truth = floor / (2.0 * std::f64::consts::LN_2 / std::f64::consts::PI).sqrt();
    let i = r.tau.iter().position(|t| *t == b.read_at_tau).unwrap();
    let rel = (b.value - truth).abs() / truth;
    assert!(
        rel < tol(ax.edf[i].unwrap()),
        "B {} vs {truth} at tau {}",
        b.value,
        b.read_at_tau
    );
    assert_eq!(b.unit_alt.as_deref(), Some("deg/h"));
    let arw = ax.noise.as_ref().unwrap().arw.as_ref().unwrap();
    assert!((arw.value - n).abs() / n < 0.05, "N {} vs {n}", arw.value);
}

#[test]
fn edf_matches_monte_carlo() {
    // The spread of 400 independent OADEV estimates of white FM and random-walk FM gives
    // edf = 2·E[s²]²/Var[s²], independent of the model.
    for (alpha, m) in [(0, 4usize), (-2, 4)] {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n_rate = 300;
        let mut vars = Vec::new();
        let mut edf_model = 0.0;
        for _ in 0..400 {
            let mut acc = 0.0;
            let y: Vec<f64> = (0..n_rate)
                .map(|_| {
                    let w: f64 = StandardNormal.sample(&mut rng);
                    if alpha == 0 {
                        w
                    } else {
                        acc += w;
                        acc
                    }
                })
                .collect();
            let mut opts = Options::new(1.0);
            opts.grid = TauGrid::List(vec![m as f64]);
            opts.threads = 1;
            let r = analyse(vec![y], &opts, &no_progress).unwrap();
            vars.push(r.axes[0].dev[0].powi(2));
            edf_model = imucal::allan::edf::edf(Kind::Oadev, alpha, n_rate + 1, m, r.n[0]).unwrap();
        }
        let mean = vars.iter().sum::<f64>() / vars.len() as f64;
        let var = vars.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (vars.len() - 1) as f64;
        let edf_mc = 2.0 * mean * mean / var;
        // 400 trials: the Monte Carlo edf itself is uncertain by about 10%.
        assert!(
            (edf_mc - edf_model).abs() < 0.25 * edf_model,
            "alpha {alpha}: Monte Carlo edf {edf_mc} vs model {edf_model}"
        );
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let y = vec![0.1; 3];
    let opts = Options::new(1.0);
    let e = analyse(vec![y.clone()], &opts, &no_progress).unwrap_err();
    assert!(matches!(e, Error::Degenerate(_)), "{e}");
    assert!(e.to_string().contains("too short"), "{e}");

    let mut opts = Options::new(0.01);
    opts.grid = TauGrid::List(vec![100.0]);
    let e = analyse(vec![vec![0.0; 1000]], &opts, &no_progress).unwrap_err();
    assert!(matches!(e, Error::Degenerate(_)), "{e}");
    assert!(e.to_string().contains("tau = 100 s"), "{e}");

    for tau0 in [0.0, f64::INFINITY, -1.0, f64::NAN] {
        let e = analyse(vec![vec![0.0; 100]], &Options::new(tau0), &no_progress).unwrap_err();
        assert!(matches!(e, Error::Input(_)), "{e}");
        assert!(e.to_string().contains("--rate"), "{e}");
    }
    let mut y = vec![0.0; 100];
    y[41] = f64::NAN;
    let e = analyse(vec![y], &Options::new(1.0), &no_progress).unwrap_err();
    assert!(e.to_string().contains("sample 42"), "{e}");
    // The check runs on the workers' parts of a long log: a value in any part is found, and
    // the first one is named, whatever the number of workers.
    for threads in [1, 2, 3] {
        for bad in [[5, 299_999], [150_001, 299_999], [299_999, 299_999]] {
            let mut y = vec![0.5; 300_000];
            y[bad[1]] = f64::INFINITY;
            y[bad[0]] = f64::NEG_INFINITY;
            let mut opts = Options::new(1.0);
            opts.threads = threads;
            let e = analyse(vec![y], &opts, &no_progress).unwrap_err();
            let want = format!("sample {}: -inf", bad[0] + 1);
            assert!(
                e.to_string().contains(&want),
                "{threads} threads, {bad:?}: {e}"
            );
        }
    }
}

/// The lab's one-hour still log (MPU-9250, 50 Hz, raw counts) is still: neither the motion
/// nor the trend test of `allan::still` fires on any axis (its jumps of 1 s means stay within
/// 3.4 to 4.4 robust spreads, measured with numpy).
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn the_lab_hour_log_is_judged_still() {
    let Some(path) = imucal_testdata::shared_file("lab/xingyuzhou_2020_MPU9250/GYRO_1HR.csv")
    else {
        return;
    };
    let t = imucal::io::read_path(&path, &imucal::io::ReadOptions::default()).unwrap();
    assert_eq!(t.rows(), 180_001);
    for (c, axis) in t.columns.iter().zip(["x", "y", "z"]) {
        let w = imucal::allan::still::check_still(c, 0.02, axis, "LSB");
        assert!(w.is_empty(), "{axis}: {w:?}");
    }
}
