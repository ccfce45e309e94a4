//! `imucal allan` end to end: JSON fields, Kalibr file, exit codes and messages.

use std::path::PathBuf;

use crate::common::{imucal_text as imucal, Dir, Lcg};

/// Three gyro axes (deg/s): a deterministic pseudo-random white noise, 20 000 samples, in
/// the calling test's own scratch directory (tests run in parallel).
fn gyro_file(dir: &Dir) -> PathBuf {
    let path = dir.path("gyro.csv");
    let mut s = String::from("gx,gy,gz\n");
    let mut r = Lcg(12345);
    // A uniform in [-0.5, 0.5): white noise of variance 1/12.
    let mut next = || r.uniform() - 0.5;
    for _ in 0..20_000 {
        s += &format!("{},{},{}\n", 0.1 * next(), 0.2 * next(), 0.1 * next());
    }
    std::fs::write(&path, s).unwrap();
    path
}

#[test]
fn json_fields_and_kalibr() {
    let dir = Dir::new("json");
    let f = gyro_file(&dir);
    let yaml = dir.path("imu.yaml");
    let (code, out, err) = imucal(&[
        "allan",
        f.to_str().unwrap(),
        "--rate",
        "100",
        "--sensor",
        "gyro",
        "--kalibr",
        yaml.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["kind"], "oadev");
    let tau = v["tau"].as_array().unwrap();
    assert_eq!(tau[0].as_f64(), Some(0.01));
    assert_eq!(v["dev"].as_array().unwrap().len(), 3);
    assert_eq!(v["n"][0].as_u64(), Some(19_999));
    for key in ["ci_low", "ci_high"] {
        assert_eq!(v[key][1].as_array().unwrap().len(), tau.len(), "{key}");
    }
    // Uniform white noise of std a/√12 at 100 Hz: N = a/√12 / √100 deg/s/√Hz.
    let arw = &v["noise"][1]["arw"];
    assert_eq!(arw["unit"], "deg/s/sqrt(Hz)");
    let want = 0.2 / 12f64.sqrt() / 10.0;
    let got = arw["value"].as_f64().unwrap();
    assert!((got - want).abs() < 0.05 * want, "{got} vs {want}");
    let text = std::fs::read_to_string(&yaml).unwrap();
    for field in [
        "gyroscope_noise_density:",
        "gyroscope_random_walk:",
        "update_rate: 100",
    ] {
        assert!(text.contains(field), "{field} missing in\n{text}");
    }
    // Largest axis, in rad/s/sqrt(Hz).
    let nd: f64 = text
        .lines()
        .find(|l| l.starts_with("gyroscope_noise_density"))
        .and_then(|l| l.split_whitespace().nth(1))
        .unwrap()
        .parse()
        .unwrap();
    assert!((nd - got.to_radians()).abs() < 1e-3 * nd, "{nd}");
}

#[test]
fn errors_have_exit_codes_and_say_what_to_do() {
    let dir = Dir::new("errors");
    let f = gyro_file(&dir);
    let f = f.to_str().unwrap();
    let (code, _, err) = imucal(&["allan", f]);
    assert_eq!(code, 2);
    assert!(err.contains("--rate"), "{err}");
    let (code, _, err) = imucal(&["allan", f, "--rate", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("--rate 0"), "{err}");
    let (code, _, err) = imucal(&["allan", f, "--rate", "100", "--taus", "1000"]);
    assert_eq!(code, 3, "{err}");
    assert!(
        err.contains("too short") && err.contains("tau = 1000 s"),
        "{err}"
    );
    let (code, _, err) = imucal(&["allan", f, "--rate", "100", "--kind", "fast"]);
    assert_eq!(code, 2);
    assert!(err.contains("oadev"), "{err}");
    let short = dir.file("short.csv", "1\n2\n3\n");
    let (code, _, err) = imucal(&["allan", short.to_str().unwrap(), "--rate", "1"]);
    assert_eq!(code, 3);
    assert!(err.contains("too short"), "{err}");
}

/// Comment lines are passed over with a note (nothing is lost); lines that are not data stay
/// warnings; the other commands that read a log say the same.
#[test]
fn comment_lines_are_a_note_and_junk_lines_a_warning() {
    // Stable32's PHASE.DAT opens with two `#` lines: a note, no warning.
    if let Some(phase) = imucal_testdata::shared_file("allan/PHASE.DAT") {
        let phase = phase.to_str().unwrap();
        let (code, _, err) = imucal(&["allan", phase, "--input", "phase", "--rate", "1"]);
        assert_eq!(code, 0, "{err}");
        assert!(
            err.contains(&format!("note: {phase}: 2 comment lines skipped\n")),
            "{err}"
        );
        assert!(!err.contains("warning"), "{err}");
        let (_, _, quiet) = imucal(&["allan", phase, "--input", "phase", "--rate", "1", "-q"]);
        assert!(!quiet.contains("comment"), "{quiet}");
    }
    let dir = Dir::new("comments");
    let mut text = String::from("# logged at 100 Hz\n% still, on the bench\n");
    for i in 0..400 {
        if i == 200 {
            text += "  # moved the cable\nsensor reset\n";
        }
        text += &format!("{},{},{}\n", i % 7, (i * 3) % 11, (i * 5) % 13);
    }
    let f = dir.file("log.csv", &text);
    let f = f.to_str().unwrap();
    let note = format!("note: {f}: 3 comment lines skipped\n");
    let warning = format!("warning: {f}: skipped 1 line that is not data (first: line 204: ");
    for args in [
        &["allan", f, "--rate", "100"][..],
        &["gyro", "bias", f, "--rate", "100"],
        &["naive", "minmax", f],
    ] {
        let (code, _, err) = imucal(args);
        assert_eq!(code, 0, "{args:?}: {err}");
        assert!(err.contains(&note), "{args:?}: {err}");
        assert!(err.contains(&warning), "{args:?}: {err}");
        assert_eq!(err.matches("warning").count(), 1, "{args:?}: {err}");
    }
    let (code, out, _) = imucal(&["inspect", f, "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (v["comment_lines"].as_u64(), v["skipped"].as_u64()),
        (Some(3), Some(1))
    );
}

/// `imucal allan` judges a rate log still first: an hour of `sim gyro` (its bias instability
/// and rate random walk) passes without a warning; the same log with a turn in it, or with
/// the rate ramping, is warned of, naming the axis and the test (`warnings` in `--json`).
#[test]
fn a_log_that_is_not_still_is_warned_of() {
    let dir = Dir::new("allan-still");
    let log = dir.path("still.csv");
    let p = |f: &PathBuf| f.to_str().unwrap().to_string();
    let (code, _, err) = imucal(&[
        "sim",
        "gyro",
        "--duration",
        "3600",
        "--rate",
        "50",
        "--seed",
        "8",
        "-o",
        &p(&log),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&log).unwrap();
    let allan = |f: &PathBuf| {
        imucal(&[
            "--json",
            "allan",
            &p(f),
            "--time-column",
            "t_s",
            "--columns",
            "gx,gy,gz",
            "--profile",
            "icm20948",
            "--sensor",
            "gyro",
            "--taus",
            "decade",
        ])
    };
    let (code, out, err) = allan(&log);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["warnings"], serde_json::json!([]));
    // A turn of about 90 deg about y (60 deg/s for 1.5 s, counts of 1/131 deg/s) at 1000 s,
    // and, in another copy, the x rate ramping by 0.2 deg/s over the hour.
    let edit = |name: &str, f: &dyn Fn(f64, &mut [f64])| {
        let mut s = String::new();
        for (i, line) in text.lines().enumerate() {
            if i == 0 {
                s += line;
            } else {
                let mut v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
                f(v[0], &mut v[1..]);
                s += &v
                    .iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join(",");
            }
            s.push('\n');
        }
        let path = dir.path(name);
        std::fs::write(&path, s).unwrap();
        path
    };
    let turned = edit("turned.csv", &|t, g| {
        if (1000.0..1001.5).contains(&t) {
            g[1] += (60.0 * 131.0f64).round();
        }
    });
    let (code, out, err) = allan(&turned);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning:")
            && err.contains("axis gy: not still")
            && err.contains("mean rate jumps"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["warnings"].as_array().unwrap().len(), 1, "{v}");
    let ramped = edit("ramped.csv", &|t, g| {
        g[0] += (0.2 * 131.0 * t / 3600.0).round()
    });
    let (code, _, err) = allan(&ramped);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("axis gx: not still") && err.contains("straight line"),
        "{err}"
    );
}
