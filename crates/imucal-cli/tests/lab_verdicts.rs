//! The lab gives the commands' verdicts in the commands' words: on folders the tests write
//! (or `imucal sim` makes), each verdict of `fit`, `naive`, `allan` and `multipos` appears in
//! the lab's summary.json and report.html; `record` reads one kind of a multi-record log in the
//! lab (and `--record` in `imucal multipos`), and `lab --init` writes it.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{imucal, imucal_in, lab_step_status as status, p, Dir, Lcg};

/// A scratch directory with an empty `data` directory in it.
fn data_dir(name: &str) -> (Dir, PathBuf) {
    let d = Dir::new(name);
    let data = d.0.join("data");
    std::fs::create_dir_all(&data).unwrap();
    (d, data)
}

/// Runs the lab on `data` (its `lab.toml`) into `DIR/out`; returns the exit code, the summary
/// and the report's HTML.
fn run_lab(d: &Dir, data: &Path) -> (Option<i32>, Value, String) {
    let out = d.0.join("out");
    let o = imucal(&["lab", "--data", p(data), "-o", p(&out)]);
    let s: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("summary.json"))
            .unwrap_or_else(|_| panic!("{}", String::from_utf8_lossy(&o.stderr))),
    )
    .unwrap();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    (o.status.code(), s, html)
}

/// The summary's warning that starts with `step: ` and holds `words`; panics listing them all.
fn warning<'a>(s: &'a Value, step: &str, words: &str) -> &'a str {
    let all = s["warnings"].as_array().unwrap();
    all.iter()
        .filter_map(Value::as_str)
        .find(|w| w.starts_with(&format!("{step}: ")) && w.contains(words))
        .unwrap_or_else(|| panic!("no {step} warning with {words:?} in {all:?}"))
}

/// The report shows `text` (HTML-escaped as the report writes it).
fn in_report(html: &str, text: &str) -> bool {
    let escaped = text
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;");
    html.contains(text) || html.contains(&escaped)
}

/// Runs `imucal sim ARGS` in `dir`.
fn sim(dir: &Path, args: &[&str]) {
    let mut all = vec!["sim"];
    all.extend_from_slice(args);
    let o = imucal_in(&all, dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Values normalised before they were logged (unit vectors in g, 3000 directions): the
/// tumble step says they look already calibrated, as `imucal fit` does.
#[test]
fn already_calibrated_values_are_said_so_by_the_lab() {
    let (d, data) = data_dir("lv-cal");
    let mut rng = Lcg(11);
    let mut text = String::from("ax,ay,az\n");
    for _ in 0..3000 {
        let v = [rng.gauss(), rng.gauss(), rng.gauss()];
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let w = v.map(|x| x / n + 0.002 * rng.gauss());
        text += &format!("{:.5},{:.5},{:.5}\n", w[0], w[1], w[2]);
    }
    std::fs::write(data.join("tumble.csv"), text).unwrap();
    std::fs::write(
        data.join("lab.toml"),
        "[tumble.accel]\nfile = \"tumble.csv\"\nscale = 1\nfield = 1.0\n",
    )
    .unwrap();
    let (_, s, html) = run_lab(&d, &data);
    assert_eq!(status(&s, "tumble.accel").0, "ran");
    let w = warning(&s, "tumble.accel", "these values look already calibrated");
    assert!(w.contains("apply no calibration"), "{w}");
    assert!(in_report(&html, w.trim_start_matches("tumble.accel: ")));
}

/// A tumble whose x maximum is one spike: the min/max calibration spreads the norm more than
/// the raw data did, and the lab says so in `imucal naive minmax`'s words.
#[test]
fn a_min_max_calibration_that_spreads_the_norm_is_warned_of_by_the_lab() {
    let (d, data) = data_dir("lv-minmax");
    sim(
        &data,
        &["tumble", "-n", "3000", "--seed", "7", "-o", "tumble.csv"],
    );
    let mut text = std::fs::read_to_string(data.join("tumble.csv")).unwrap();
    text += "30000,0,0,0,0,0\n";
    std::fs::write(data.join("tumble.csv"), text).unwrap();
    std::fs::write(
        data.join("lab.toml"),
        "[defaults]\nprofile = \"mpu9250\"\n[tumble.accel]\nfile = \"tumble.csv\"\ncolumns = \"ax,ay,az\"\n",
    )
    .unwrap();
    let (_, s, html) = run_lab(&d, &data);
    assert_eq!(status(&s, "tumble.accel").0, "ran");
    let w = warning(
        &s,
        "tumble.accel",
        "the min/max calibration makes the norm spread worse",
    );
    assert!(in_report(&html, w.trim_start_matches("tumble.accel: ")));
}

/// A "still" gyro log whose x rate ramps by 3 deg/s over ten minutes (warm-up): the Allan
/// step says it is not still, naming the axis and the test, as `imucal allan` does.
#[test]
fn a_trending_allan_log_is_warned_of_by_the_lab() {
    let (d, data) = data_dir("lv-allan");
    let mut rng = Lcg(5);
    let n = 30_000;
    let mut text = String::new();
    for i in 0..n {
        let ramp = 393.0 * i as f64 / n as f64;
        let v = [
            131.0 + ramp + 20.0 * rng.gauss(),
            -262.0 + 20.0 * rng.gauss(),
            20.0 * rng.gauss(),
        ];
        text += &format!("{:.0},{:.0},{:.0}\n", v[0], v[1], v[2]);
    }
    std::fs::write(data.join("hour.csv"), text).unwrap();
    std::fs::write(
        data.join("lab.toml"),
        "[defaults]\nprofile = \"mpu9250\"\nrate = 50\n[allan]\nfile = \"hour.csv\"\n",
    )
    .unwrap();
    let (_, s, html) = run_lab(&d, &data);
    assert_eq!(status(&s, "allan").0, "ran");
    let w = warning(&s, "allan", "axis x: not still: the rate changes by");
    assert!(w.contains("warm-up or temperature drift"), "{w}");
    assert!(in_report(&html, w.trim_start_matches("allan: ")));
    assert!(
        !s["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("axis y: not still")),
        "{}",
        s["warnings"]
    );
}

/// `[multipos]` gives `imucal multipos`'s verdicts: ten poses for nine parameters leave one
/// degree of freedom; fast turns clip the gyro at the profile's full scale.
#[test]
fn the_multipos_verdicts_reach_the_labs_summary() {
    let (d, data) = data_dir("lv-multipos");
    sim(
        &data,
        &[
            "multipos",
            "--poses",
            "10",
            "--init-still",
            "10",
            "--seed",
            "4",
            "-o",
            "few.csv",
        ],
    );
    sim(
        &data,
        &[
            "multipos",
            "--poses",
            "20",
            "--init-still",
            "10",
            "--seed",
            "3",
            "--move-min",
            "0.25",
            "--move-max",
            "0.3",
            "-o",
            "fast.csv",
        ],
    );
    let step = |file: &str| {
        format!(
            "[defaults]\nprofile = \"mpu9250\"\n[multipos]\nacc = \"{file}\"\nacc_columns = \"ax,ay,az\"\ngyro_columns = \"gx,gy,gz\"\ntime_column = \"t_s\"\ninit_still = 10\n"
        )
    };
    std::fs::write(data.join("lab.toml"), step("few.csv")).unwrap();
    let (_, s, html) = run_lab(&d, &data);
    assert_eq!(
        status(&s, "multipos").0,
        "ran",
        "{}",
        status(&s, "multipos").1
    );
    let w = warning(
        &s,
        "multipos",
        "the accelerometer's standard errors rest on 1 degree of freedom",
    );
    assert!(in_report(&html, w.trim_start_matches("multipos: ")));
    std::fs::write(data.join("lab.toml"), step("fast.csv")).unwrap();
    let (_, s, _) = run_lab(&d, &data);
    assert_eq!(
        status(&s, "multipos").0,
        "ran",
        "{}",
        status(&s, "multipos").1
    );
    warning(
        &s,
        "multipos",
        "reached the gyroscope's full scale (clipped) and were integrated as if true",
    );
}

/// Six positions of 200 readings at ±1 g (16384 LSB, noise 20 LSB); `moving` is the position
/// (0 = x+ ... 5 = z−) whose sensor is turned during the log.
fn six_files(data: &Path, moving: usize) -> [String; 6] {
    let mut rng = Lcg(9);
    let names = ["xp", "xm", "yp", "ym", "zp", "zm"].map(|n| format!("{n}.csv"));
    for (k, name) in names.iter().enumerate() {
        let mut text = String::new();
        for i in 0..200 {
            let mut v = [0.0f64; 3];
            v[k / 2] = if k % 2 == 0 { 16384.0 } else { -16384.0 };
            if k == moving && i % 2 == 1 {
                v[k / 2] *= 0.7;
                v[(k / 2 + 1) % 3] = 11000.0;
            }
            let v = v.map(|x| x + 20.0 * rng.gauss());
            text += &format!("{:.0},{:.0},{:.0}\n", v[0], v[1], v[2]);
        }
        std::fs::write(data.join(name), text).unwrap();
    }
    names
}

/// A position recorded while the sensor moved is refused by the six-position step (exit 3)
/// in `imucal naive six-position`'s words; the other sensor's step still runs.
#[test]
fn a_moving_six_position_log_fails_its_step_in_the_commands_words() {
    let (d, data) = data_dir("lv-six");
    let f = six_files(&data, 2);
    let table = format!(
        "[defaults]\nprofile = \"mpu9250\"\nrate = 50\n[six_position.accel]\nx_plus = \"{}\"\nx_minus = \"{}\"\ny_plus = \"{}\"\ny_minus = \"{}\"\nz_plus = \"{}\"\nz_minus = \"{}\"\n",
        f[0], f[1], f[2], f[3], f[4], f[5]
    );
    std::fs::write(data.join("lab.toml"), &table).unwrap();
    let (code, s, html) = run_lab(&d, &data);
    assert_eq!(code, Some(3));
    let (st, msg) = status(&s, "six_position.accel");
    assert_eq!(st, "failed");
    assert!(
        msg.contains("position y+ is not still: its readings scatter by")
            && msg.contains("calibrate a log of a moving sensor (a tumble) with imucal fit"),
        "{msg}"
    );
    assert!(in_report(&html, "position y+ is not still"));
    // The same positions held still: the step runs.
    let f = six_files(&data, 9);
    assert_eq!(f.len(), 6);
    let (code, s, _) = run_lab(&d, &data);
    assert_eq!(status(&s, "six_position.accel").0, "ran");
    assert_eq!(code, Some(0), "{}", s["warnings"]);
}

/// An Arduino sketch's output, one line per sensor per sample (`Gyro: x= ...`, `Accel:
/// x= ...`, `time : ...`): the gyro of (1, −2, 0) deg/s at 131 LSB per deg/s.
fn arduino(samples: usize) -> String {
    let mut text = String::from("IMU test sketch\n");
    for i in 0..samples {
        let w = [1i64, -1, 2, -2][i % 4];
        text += &format!("time : {}\n", 30709 + 20 * i);
        text += &format!("Gyro:\tx= {} |\ty= {} |\tz= {} |\n", 131 + w, -262 - w, w);
        text += &format!("Accel:\tx= {} |\ty= {} |\tz= {} |\n", 10 + w, -5, 16384 - w);
    }
    text
}

/// `record` in the manifest reads one kind of a multi-record log; without it the step fails
/// naming the kinds and the key's option; `lab --init` writes it for the gyro's still log.
#[test]
fn record_reads_one_kind_in_the_lab_and_init_writes_it() {
    let (d, data) = data_dir("lv-record");
    std::fs::write(data.join("gyro_10sec.txt"), arduino(3000)).unwrap();
    let defaults = "[defaults]\nprofile = \"mpu9250\"\nrate = 50\n";
    std::fs::write(
        data.join("lab.toml"),
        format!("{defaults}[gyro_bias]\nfile = \"gyro_10sec.txt\"\n"),
    )
    .unwrap();
    let (code, s, _) = run_lab(&d, &data);
    assert_eq!(code, Some(2));
    let (st, msg) = status(&s, "gyro_bias");
    assert_eq!(st, "failed");
    assert!(
        msg.contains("lines of 3 kinds of record") && msg.contains("--record LABEL"),
        "{msg}"
    );
    std::fs::write(
        data.join("lab.toml"),
        format!("{defaults}[gyro_bias]\nfile = \"gyro_10sec.txt\"\nrecord = \"Gyro\"\n"),
    )
    .unwrap();
    let (code, s, _) = run_lab(&d, &data);
    assert_eq!(
        status(&s, "gyro_bias").0,
        "ran",
        "{}",
        status(&s, "gyro_bias").1
    );
    assert_eq!(code, Some(0));
    let bias: Vec<f64> = ["x", "y", "z"]
        .iter()
        .map(|a| s["values"][format!("gyro.bias.{a}")].as_f64().unwrap())
        .collect();
    for (b, want) in bias.iter().zip([1.0, -2.0, 0.0]) {
        assert!((b - want).abs() < 1e-9, "{bias:?}");
    }
    // A record kind the log does not hold fails the step with the kinds it does.
    std::fs::write(
        data.join("lab.toml"),
        format!("{defaults}[gyro_bias]\nfile = \"gyro_10sec.txt\"\nrecord = \"Mag\"\n"),
    )
    .unwrap();
    let (_, s, _) = run_lab(&d, &data);
    let (st, msg) = status(&s, "gyro_bias");
    assert!(
        st == "failed" && msg.contains("no record kind \"Mag\""),
        "{msg}"
    );
    // --init writes the key, with the kinds, and its manifest runs.
    std::fs::remove_file(data.join("lab.toml")).unwrap();
    let o = imucal(&["lab", "--init", p(&data)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let toml = std::fs::read_to_string(data.join("lab.toml")).unwrap();
    assert!(
        toml.contains(
            "[gyro_bias]\nfile = \"gyro_10sec.txt\"\nrecord = \"Gyro\"   # the file holds 3 kinds of record (time, Gyro, Accel); this step reads Gyro\n"
        ),
        "{toml}"
    );
    let (_, s, _) = run_lab(&d, &data);
    assert_eq!(
        status(&s, "gyro_bias").0,
        "ran",
        "{}",
        status(&s, "gyro_bias").1
    );
}

/// `imucal multipos --record LABEL` reads one kind of a log that prints other lines too; the
/// log without it is refused (exit 2) naming the kinds and the option.
#[test]
fn multipos_reads_one_record_kind() {
    let d = Dir::new("lv-mp-record");
    sim(
        &d.0,
        &[
            "multipos",
            "--poses",
            "24",
            "--init-still",
            "10",
            "--seed",
            "4",
            "-o",
            "s.csv",
        ],
    );
    let raw = std::fs::read_to_string(d.0.join("s.csv")).unwrap();
    let mut text = String::new();
    for (i, line) in raw.lines().skip(1).enumerate() {
        let v: Vec<&str> = line.split(',').collect();
        text += &format!(
            "IMU: t= {} | ax= {} | ay= {} | az= {} | gx= {} | gy= {} | gz= {} |\n",
            v[0], v[1], v[2], v[3], v[4], v[5], v[6]
        );
        if i % 10 == 0 {
            text += &format!("Temp: t= {} | c= 25.{} |\n", v[0], i % 7);
        }
    }
    std::fs::write(d.0.join("s.txt"), text).unwrap();
    let args = |record: bool| {
        let mut a = vec![
            "multipos",
            "s.txt",
            "--acc-columns",
            "ax,ay,az",
            "--gyro-columns",
            "gx,gy,gz",
            "--time-column",
            "t",
            "--init-still",
            "10",
            "--json",
        ];
        if record {
            a.extend(["--record", "IMU"]);
        }
        a
    };
    let o = imucal_in(&args(false), &d.0);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("lines of 2 kinds of record")
            && err.contains("IMU (")
            && err.contains("Temp (")
            && err.contains("--record LABEL"),
        "{err}"
    );
    let o = imucal_in(&args(true), &d.0);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    // The same numbers as the session's CSV gives.
    let o = imucal_in(
        &[
            "multipos",
            "s.csv",
            "--acc-columns",
            "ax,ay,az",
            "--gyro-columns",
            "gx,gy,gz",
            "--time-column",
            "t_s",
            "--init-still",
            "10",
            "--json",
        ],
        &d.0,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        r["fit"]["poses"].as_array().unwrap().len() >= 20,
        "{}",
        r["fit"]
    );
    for part in ["poses", "accel", "gyro"] {
        assert_eq!(r["fit"][part], csv["fit"][part], "{part}");
    }
}
