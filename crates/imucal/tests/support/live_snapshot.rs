//! A page snapshot of a live magnetometer tumble (the shared schema of `imucal live` and
//! the browser view), made from the tumble simulator: the board was never turned so that
//! its field points below `z = min_z`, so the regions wholly below are empty. Shared with
//! the `live_page` example, which serves it for the screenshot.

use imucal::sim::tumble;
use imucal::sphere;

/// The most points of each cloud in a page snapshot's `view`.
pub const VIEW_POINTS: usize = 2000;

/// A simulated session's snapshot and the regions it leaves empty (computed here with
/// [`sphere::region`], independently of the page).
pub struct LiveSnapshot {
    /// The page snapshot (the JSON the page receives).
    pub json: serde_json::Value,
    /// The regions without a sample, ascending.
    pub empty: Vec<usize>,
    /// The number of samples kept.
    pub samples: usize,
}

/// Simulates `n` tumble samples (seed `seed`), keeps those whose true field direction has
/// `z ≥ min_z`, and builds the page snapshot at `t_s` seconds.
pub fn live_snapshot(n: usize, seed: u64, min_z: f64, t_s: f64) -> LiveSnapshot {
    let sim = tumble::generate(&tumble::Config::new(n, seed)).expect("simulated tumble");
    let keep: Vec<usize> = (0..sim.mag_true.len())
        .filter(|&i| {
            let h = sim.mag_true[i];
            h[2] / (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt() >= min_z
        })
        .collect();
    let mut counts = vec![0u64; sphere::REGIONS];
    for &i in &keep {
        counts[sphere::region(sim.mag_true[i])] += 1;
    }
    let empty: Vec<usize> = (0..sphere::REGIONS).filter(|&k| counts[k] == 0).collect();
    let gaps_percent = 100.0 * empty.len() as f64 / sphere::REGIONS as f64;
    // MotionCal's gaps: an empty region counts 1, a region with one sample 0.2.
    let mc_gaps: f64 = counts
        .iter()
        .map(|&c| match c {
            0 => 1.0,
            1 => 0.2,
            _ => 0.0,
        })
        .sum();
    let step = keep.len().div_ceil(VIEW_POINTS).max(1);
    let raw: Vec<[f64; 3]> = keep.iter().step_by(step).map(|&i| sim.mag_raw[i]).collect();
    let calibrated: Vec<[f64; 3]> = keep
        .iter()
        .step_by(step)
        .map(|&i| sim.mag_true[i])
        .collect();
    let met = gaps_percent < 15.0;
    let json = serde_json::json!({
        "t_s": t_s,
        "mode": "tumble",
        "sensor": "mag",
        "unit": "uT",
        "state": "collecting",
        "samples": keep.len(),
        "bad_lines": 2,
        "saturated": 0,
        "gaps_percent": gaps_percent,
        "regions": counts,
        "motioncal": {
            "gaps_percent": mc_gaps,
            "variance_percent": 1.8,
            "wobble_percent": 6.2,
            "fit_error_percent": 3.1,
            "send_cal": false
        },
        "fit": {
            "residual_percent": 0.84,
            "max_relative_std": 0.031,
            "determinacy": "determined along x and y; z weakly (no samples with the field along -z)",
            "offset": [12.5, -30.25, 41.0],
            "matrix": [[1.0123, 0.0042, -0.0011], [0.0042, 0.9871, 0.0023], [-0.0011, 0.0023, 1.0034]]
        },
        "criteria": [
            {"name": "gaps", "value": gaps_percent, "limit": 15.0, "met": met},
            {"name": "residual_percent", "value": 0.84, "limit": 2.0, "met": true},
            {"name": "max_relative_std", "value": null, "limit": 0.05, "met": false}
        ],
        "missing": "-z",
        "advice": "turn the board so that its -z side faces the field: rotate about x or y",
        "poses": null,
        "view": {"raw": raw, "calibrated": calibrated}
    });
    LiveSnapshot {
        json,
        empty,
        samples: keep.len(),
    }
}
