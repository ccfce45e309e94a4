//! `imucal live`'s still modes on logs replayed with `--from`: `gyro-bias` writes what
//! `imucal gyro bias --json` gives for the samples it took (byte for byte), stops by itself
//! once the standard error is below `--max-bias-se`, finds the simulator's bias, and
//! refuses a moving board (exit 3).

use std::path::PathBuf;

use serde_json::Value;

use crate::common::{imucal, p, Dir};

/// A simulated still gyro log (`t_s,gx,gy,gz`, raw counts of an MPU-9250) and its truth.
fn still_gyro(dir: &Dir, seconds: u32, bias: &str) -> (PathBuf, PathBuf) {
    let (log, truth) = (dir.path("g.csv"), dir.path("truth.json"));
    let o = imucal(&[
        "sim",
        "gyro",
        "--duration",
        &seconds.to_string(),
        "--rate",
        "100",
        "--bias",
        bias,
        "--profile",
        "mpu9250",
        "-o",
        p(&log),
        "--truth",
        p(&truth),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (log, truth)
}

const GYRO: [&str; 6] = [
    "--columns",
    "gx,gy,gz",
    "--time-column",
    "t_s",
    "--profile",
    "mpu9250",
];

/// Every sample taken (`--until samples:N`, N the log's rows): -o is the JSON `imucal gyro
/// bias --json` prints for the same log, byte for byte.
#[test]
fn gyro_bias_writes_gyro_bias_json() {
    let dir = Dir::new("live-gyro-same");
    let (log, _) = still_gyro(&dir, 20, "0.5,-1,2");
    let out = dir.path("b.json");
    let o = imucal(
        &[
            &["live", "--mode", "gyro-bias", "--from", p(&log), "--fast"][..],
            &GYRO,
            &["--until", "samples:2000", "-o", p(&out)],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = imucal(&[&["--json", "gyro", "bias", p(&log)][..], &GYRO].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        String::from_utf8(o.stdout).unwrap()
    );
}

/// `--until good`: the session ends by itself as soon as the largest standard error is at
/// most the limit, with the samples `(σ / limit)²` predicts; the bias it found is the
/// simulator's within four standard errors; the events show the error falling.
#[test]
fn gyro_bias_stops_at_the_limit_and_finds_the_truth() {
    let dir = Dir::new("live-gyro-good");
    let (log, truth) = still_gyro(&dir, 60, "0.5,-1,2");
    let (out, ev) = (dir.path("b.json"), dir.path("ev.jsonl"));
    let o = imucal(
        &[
            &["--json", "live", "--mode", "gyro-bias", "--from", p(&log)][..],
            &["--fast", "--max-bias-se", "0.005", "--events", p(&ev)],
            &GYRO,
            &["-o", p(&out)],
        ]
        .concat(),
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["state"], "good");
    let b: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let n = b["samples"].as_f64().unwrap();
    assert!(
        n < 6000.0,
        "{n} samples: it should stop before the log ends"
    );
    let se: Vec<f64> = (0..3)
        .map(|k| b["std_error"][k].as_f64().unwrap())
        .collect();
    let std: Vec<f64> = (0..3).map(|k| b["std"][k].as_f64().unwrap()).collect();
    assert!(se.iter().all(|s| *s <= 0.005), "{se:?}");
    // It stops at the first update past the limit: about (σ_max / 0.005)² samples, within
    // one update (0.2 s = 20 samples) and the drift of σ.
    let predicted = (std.iter().copied().fold(0.0, f64::max) / 0.005).powi(2);
    assert!(
        (n - predicted).abs() < 0.1 * predicted + 40.0,
        "{n} vs {predicted}"
    );
    let t: Value = serde_json::from_slice(&std::fs::read(&truth).unwrap()).unwrap();
    for k in 0..3 {
        let want = t["parameters"]["bias_dps"][k].as_f64().unwrap();
        let got = b["bias"][k].as_f64().unwrap();
        assert!(
            (got - want).abs() < 4.0 * se[k],
            "axis {k}: {got} vs {want}"
        );
    }
    let events: Vec<Value> = std::fs::read_to_string(&ev)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(events.iter().all(|e| e["mode"] == "gyro-bias"));
    let errors: Vec<f64> = events
        .iter()
        .filter_map(|e| e["gyro_bias"]["std_error"][0].as_f64())
        .collect();
    assert!(
        errors.len() > 5 && errors.last() < errors.first(),
        "{errors:?}"
    );
    assert_eq!(events.last().unwrap()["state"], "good");
}

/// A board turned half-way through: the rate wanders, the advice says to hold it still,
/// the session never gets good and exits 3; the bias JSON says `still: false` and gives
/// no `--bias` line.
#[test]
fn gyro_bias_refuses_a_moving_board() {
    let dir = Dir::new("live-gyro-moving");
    let log = dir.path("moving.csv");
    let mut text = String::from("t_s,gx,gy,gz\n");
    for i in 0..3000u32 {
        let t = f64::from(i) * 0.01;
        // Deterministic noise of ±2 counts and a 30 deg/s (3930 counts) turn from 10 s to 20 s.
        let noise = |k: u32| f64::from((i.wrapping_mul(2654435761).wrapping_add(k * 97)) % 5) - 2.0;
        let turn = if (1000..2000).contains(&i) {
            3930.0 * (f64::from(i - 1000) / 1000.0 * std::f64::consts::PI).sin()
        } else {
            0.0
        };
        text += &format!(
            "{t:.2},{},{},{}\n",
            65.0 + noise(0),
            -131.0 + noise(1),
            262.0 + noise(2) + turn.round()
        );
    }
    std::fs::write(&log, text).unwrap();
    let out = dir.path("b.json");
    let o = imucal(
        &[
            &["--json", "live", "--mode", "gyro-bias", "--from", p(&log)][..],
            &["--fast", "--max-bias-se", "0.0001"],
            &GYRO,
            &["-o", p(&out)],
        ]
        .concat(),
    );
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["good"], false);
    let advice = summary["advice"].as_str().unwrap();
    assert!(advice.starts_with("hold the board still"), "{advice}");
    let b: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(b["still"]["still"], false);
    assert!(b["bias_option"].is_null());
}

/// A limit that is no positive number is refused before any work (exit 2).
#[test]
fn gyro_bias_refuses_a_bad_limit() {
    let dir = Dir::new("live-gyro-limit");
    let (log, _) = still_gyro(&dir, 2, "0,0,0");
    for bad in ["0", "-1", "nan"] {
        let limit = format!("--max-bias-se={bad}");
        let o = imucal(
            &[
                &["live", "--mode", "gyro-bias", "--from", p(&log), "--fast"][..],
                &GYRO,
                &[&limit],
            ]
            .concat(),
        );
        assert_eq!(o.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--max-bias-se"), "{err}");
    }
}
