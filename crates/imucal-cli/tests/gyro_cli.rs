//! `imucal gyro` end to end: JSON fields, the CSV series, and bad input (clear errors with
//! the right exit codes, warnings for a log that is not still). Fixtures are written by the
//! tests themselves into a temporary directory.

use std::process::Output;

use crate::common::{imucal, p, Dir};

/// A still log of raw counts: a fixed bias plus a deterministic ±1..3 LSB pattern whose mean
/// is zero over each block of 4 rows (so the bias is known exactly).
fn still_counts(rows: usize) -> String {
    let pat = [1.0, -3.0, 3.0, -1.0];
    (0..rows)
        .map(|i| {
            let e = pat[i % 4];
            format!("{},{},{}\n", -376.0 + e, 165.0 - e, 4.0 + pat[(i + 1) % 4])
        })
        .collect()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn bias_json_fields_and_values() {
    let d = Dir::new("bias");
    let f = d.file("still.csv", &("0,0,0\n".to_string() + &still_counts(400)));
    let o = imucal(&[
        "--json",
        "gyro",
        "bias",
        p(&f),
        "--scale",
        "0.5",
        "--rate",
        "50",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["samples"], 400);
    assert_eq!(v["leading_zero_rows_dropped"], 1);
    let b: Vec<f64> = serde_json::from_value(v["bias"].clone()).unwrap();
    for (got, want) in b.iter().zip([-188.0, 82.5, 2.0]) {
        assert!((got - want).abs() < 1e-12, "{b:?}");
    }
    // Pattern values 1, −3, 3, −1 (×0.5): variance 20/4 · 0.25 · N/(N−1).
    let s: Vec<f64> = serde_json::from_value(v["std"].clone()).unwrap();
    let expect = (5.0 * 0.25 * 400.0 / 399.0f64).sqrt();
    assert!((s[0] - expect).abs() < 1e-12, "{s:?}");
    assert_eq!(v["unit"], "deg/s");
}

#[test]
fn a_moving_still_log_warns() {
    let d = Dir::new("moving");
    // 10 s at 50 Hz, the x rate ramps 0 → 20 deg/s: not still.
    let text: String = (0..500)
        .map(|i| format!("{},{},{}\n", i * 5 % 7 + i * 5, 165 + i % 3, 4 - i % 2))
        .collect();
    let f = d.file("moving.csv", &text);
    let o = imucal(&[
        "gyro",
        "bias",
        p(&f),
        "--profile",
        "mpu9250",
        "--rate",
        "50",
    ]);
    assert!(o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("warning") && e.contains("not still") && e.contains("axis x"),
        "{e}"
    );
}

#[test]
fn too_short_a_log_is_exit_3() {
    let d = Dir::new("short");
    let f = d.file("short.csv", "1,2,3\n2,3,4\n");
    let o = imucal(&["gyro", "bias", p(&f)]);
    assert_eq!(o.status.code(), Some(3));
    assert!(stderr(&o).contains("too short"), "{}", stderr(&o));
}

#[test]
fn rate_zero_or_missing_is_a_clear_error() {
    let d = Dir::new("rate");
    let f = d.file("log.csv", &still_counts(100));
    let o = imucal(&["gyro", "drift", p(&f), "--bias", "0,0,0", "--rate", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--rate 0"), "{}", stderr(&o));
    let o = imucal(&["gyro", "drift", p(&f), "--bias", "0,0,0"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("no time base") && e.contains("--rate HZ"), "{e}");
    let o = imucal(&[
        "gyro",
        "scale",
        p(&f),
        "--axis",
        "x",
        "--angle",
        "90",
        "--bias",
        "0,0,0",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn bad_time_stamps_say_where() {
    let d = Dir::new("stamps");
    let back = d.file(
        "back.csv",
        "t,x,y,z\n0,1,2,3\n20,1,2,3\n40,1,2,3\n30,1,2,3\n",
    );
    let o = imucal(&[
        "gyro",
        "drift",
        p(&back),
        "--bias",
        "0,0,0",
        "--time-column",
        "t",
        "--time-scale",
        "0.001",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("backwards") && e.contains("row 4") && e.contains("back.csv"),
        "{e}"
    );
    let dup = d.file(
        "dup.csv",
        "t,x,y,z\n0,1,2,3\n20,1,2,3\n20,1,2,3\n30,1,2,3\n",
    );
    let o = imucal(&[
        "gyro",
        "drift",
        p(&dup),
        "--bias",
        "0,0,0",
        "--time-column",
        "t",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("duplicated") && e.contains("row 3"), "{e}");
}

#[test]
fn drift_json_and_series_csv() {
    let d = Dir::new("drift");
    // Constant 1 deg/s on x above the bias for 4 s at 2 Hz (9 rows): angle 4 deg, 3600 deg/h.
    let text: String = (0..9).map(|_| "11,20,30\n").collect();
    let f = d.file("log.csv", &text);
    let out = d.0.join("series.csv");
    let o = imucal(&[
        "--json",
        "gyro",
        "drift",
        p(&f),
        "--scale",
        "1",
        "--rate",
        "2",
        "--bias",
        "10,20,30",
        "-o",
        p(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["duration_s"], 4.0);
    assert_eq!(v["final_angle"][0], 4.0);
    assert_eq!(v["max_abs_angle"][0], 4.0);
    assert!((v["drift_rate"][0].as_f64().unwrap() - 3600.0).abs() < 1e-9);
    let csv = std::fs::read_to_string(&out).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time_s,rate_x_dps,rate_y_dps,rate_z_dps,angle_x_deg,angle_y_deg,angle_z_deg"
    );
    assert_eq!(lines.last().unwrap(), "4,1,0,0,4,0,0");
    // -o onto the input is refused.
    let o = imucal(&[
        "gyro",
        "drift",
        p(&f),
        "--rate",
        "2",
        "--bias",
        "0,0,0",
        "-o",
        p(&f),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&f).unwrap(), text);
}

/// A turn about z through `angle` deg with a piecewise-linear rate (trapezoid-exact) at
/// 10 Hz, read by a gyro with `gain`, counts of 1 deg/s, bias (5, −3, 2).
fn turn_log(angle: f64, gain: f64, back: bool) -> String {
    let w = |t: f64| -> f64 {
        let up = |t0: f64| {
            if t > t0 && t < t0 + 2.0 {
                angle / 1.0 * (1.0 - (t - t0 - 1.0).abs())
            } else {
                0.0
            }
        };
        up(1.0) - if back { up(4.0) } else { 0.0 }
    };
    (0..=70)
        .map(|i| {
            let t = i as f64 / 10.0;
            format!("5,-3,{}\n", 2.0 + gain * w(t))
        })
        .collect()
}

/// `imucal gyro scale FILES --axis AXIS` on logs of [`turn_log`] (turns of 180 deg at 10 Hz on
/// the bias 5, -3, 2 LSB), then `more`.
fn turn_scale(files: &[&str], axis: &str, more: &[&str]) -> Output {
    let turn = [
        "--axis", axis, "--angle", "180", "--rate", "10", "--bias", "5,-3,2",
    ];
    imucal(&[&["gyro", "scale"][..], files, &turn, more].concat())
}

#[test]
fn scale_single_and_pair() {
    let d = Dir::new("scale");
    let plus = d.file("plus.csv", &turn_log(180.0, 1.05, true));
    let minus = d.file("minus.csv", &turn_log(-180.0, 0.95, false));
    let o = turn_scale(&[p(&plus)], "z", &["--scale", "1", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["axis"], "z");
    assert!(
        (v["peak_angle"].as_f64().unwrap() - 189.0).abs() < 1e-9,
        "{v}"
    );
    assert!((v["scale_factor"].as_f64().unwrap() - 1.0 / 1.05).abs() < 1e-12);
    let o = turn_scale(&[p(&plus), p(&minus)], "z", &["--scale", "1", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let sp = v["scale_factor_plus"].as_f64().unwrap();
    let sm = v["scale_factor_minus"].as_f64().unwrap();
    assert!((sp - 1.0 / 1.05).abs() < 1e-12 && (sm - 1.0 / 0.95).abs() < 1e-12);
    assert!((v["scale_factor"].as_f64().unwrap() - 0.5 * (sp + sm)).abs() < 1e-15);
    assert_eq!(v["minus"]["kind"], "one-way");
}

#[test]
fn a_turn_that_never_peaks_is_exit_3() {
    let d = Dir::new("nopeak");
    let full = turn_log(180.0, 1.0, false);
    // Keep rows up to t = 1.9 s: still accelerating... rather, still turning.
    let cut: String = full.lines().take(20).map(|l| format!("{l}\n")).collect();
    let f = d.file("cut.csv", &cut);
    let o = turn_scale(&[p(&f)], "z", &[]);
    assert_eq!(o.status.code(), Some(3));
    assert!(
        stderr(&o).contains("never reached its peak"),
        "{}",
        stderr(&o)
    );
    let o = turn_scale(&[p(&f)], "x", &[]);
    assert_eq!(o.status.code(), Some(3));
    assert!(stderr(&o).contains("no turn"), "{}", stderr(&o));
}

#[test]
fn unscaled_float_values_are_input_units_not_lsb() {
    let d = Dir::new("units");
    let rows: String = (0..400)
        .map(|i| format!("{:.4},0.0200,-0.0100\n", 0.03 + 0.001 * (i % 4) as f64))
        .collect();
    let f = d.file("dps.csv", &rows);
    let o = imucal(&["gyro", "bias", p(&f)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("bias (input units)") && !out.contains("LSB"),
        "{out}"
    );
    assert!(stderr(&o).contains("input's units"), "{}", stderr(&o));
    // Whole counts are still LSB.
    let f = d.file("counts.csv", &still_counts(400));
    let o = imucal(&["gyro", "bias", p(&f)]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("bias (LSB)"));
}

/// The first column of [`still_counts`] alone: one axis with the bias −376 LSB.
fn one_axis_still(rows: usize) -> String {
    still_counts(rows)
        .lines()
        .map(|l| format!("{}\n", l.split(',').next().unwrap()))
        .collect()
}

#[test]
fn one_axis_bias_names_its_one_column() {
    let d = Dir::new("one-bias");
    let f = d.file("gyro_y.txt", &one_axis_still(400));
    let o = imucal(&["--json", "gyro", "bias", p(&f), "--scale", "0.5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["axes"], serde_json::json!(["c1"]));
    assert_eq!(v["bias"].as_array().unwrap().len(), 1);
    assert!(
        (v["bias"][0].as_f64().unwrap() + 188.0).abs() < 1e-12,
        "{v}"
    );
    assert_eq!(v["still"]["wander_ratio"].as_array().unwrap().len(), 1);
    assert_eq!(v["bias_option"], "--bias -188.000000");
    let o = imucal(&["gyro", "bias", p(&f), "--scale", "0.5"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("one axis, column c1"), "{out}");
    assert!(out.lines().any(|l| l == "--bias -188.000000"), "{out}");
    assert!(
        !out.lines()
            .any(|l| l.starts_with("x ") || l.starts_with("y ")),
        "{out}"
    );
}

#[test]
fn one_axis_drift_takes_one_bias_number() {
    let d = Dir::new("one-drift");
    // 1 deg/s above the bias 10 for 4 s at 2 Hz: 4 deg, 3600 deg/h.
    let f = d.file("z.txt", &"11\n".repeat(9));
    let out = d.path("series.csv");
    let args = |bias: &'static str| {
        let mut a = vec!["--json", "gyro", "drift", p(&f), "--scale", "1"];
        a.extend(["--rate", "2", "--bias", bias]);
        a
    };
    let o = imucal(&[&args("10")[..], &["-o", p(&out)]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["final_angle"], serde_json::json!([4.0]));
    assert!((v["drift_rate"][0].as_f64().unwrap() - 3600.0).abs() < 1e-9);
    let csv = std::fs::read_to_string(&out).unwrap();
    assert_eq!(csv.lines().next(), Some("time_s,rate_c1_dps,angle_c1_deg"));
    assert_eq!(csv.lines().last(), Some("4,1,4"));
    let o = imucal(&args("10,0,0"));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("one finite number"), "{}", stderr(&o));
    // A still log of three axes cannot give the bias of one unnamed axis.
    let still = d.file("still.csv", &still_counts(100));
    let o = imucal(&[
        "gyro",
        "drift",
        p(&f),
        "--rate",
        "2",
        "--bias-from",
        p(&still),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("has 3 axes but the log has 1"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn one_axis_turn_gives_the_scale_of_its_axis() {
    let d = Dir::new("one-turn");
    // The z column of turn_log alone: the turn's rate with bias 2.
    let z: String = turn_log(180.0, 1.05, true)
        .lines()
        .map(|l| format!("{}\n", l.rsplit(',').next().unwrap()))
        .collect();
    let f = d.file("xing.txt", &z);
    let scale = |bias: &[&str]| {
        let a = ["gyro", "scale", p(&f), "--axis", "z", "--angle", "180"];
        imucal(&[&a[..], &["--rate", "10", "--scale", "1", "--json"], bias].concat())
    };
    let o = scale(&["--bias", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["axis"], "z");
    assert!((v["scale_factor"].as_f64().unwrap() - 1.0 / 1.05).abs() < 1e-12);
    assert_eq!(v["max_abs_angle"].as_array().unwrap().len(), 1);
    // A three-axis still log gives the turn its --axis component (bias 2 on z).
    let still = d.file("still.csv", &"5,-3,2\n".repeat(50));
    let o = scale(&["--bias-from", p(&still)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((v["scale_factor"].as_f64().unwrap() - 1.0 / 1.05).abs() < 1e-12);
    assert!(stderr(&o).contains("the z component"), "{}", stderr(&o));
}

#[test]
fn two_columns_are_neither_three_axes_nor_one() {
    let d = Dir::new("two-cols");
    let f = d.file("two.csv", &"1,2\n".repeat(50));
    let o = imucal(&["gyro", "bias", p(&f)]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("two.csv") && e.contains("three (x, y, z) or one"),
        "{e}"
    );
}

/// A log judged not still prints no `--bias` line to paste, and says why; `--json` has no
/// `bias_option` and `still.still` false.
#[test]
fn a_log_that_is_not_still_gives_no_bias_line() {
    let d = Dir::new("no-bias-line");
    // 10 s at 50 Hz with a 90 deg turn about y between 4 and 6 s (counts of 1/131 deg/s).
    let text: String = (0..500)
        .map(|i| {
            let t = i as f64 / 50.0;
            let w = if (4.0..6.0).contains(&t) {
                45.0 * (1.0 - (std::f64::consts::PI * (t - 4.0)).cos())
            } else {
                0.0
            };
            format!(
                "{},{},{}\n",
                -376 + i % 3,
                165 + (131.0 * w).round() as i64,
                4 - i % 2
            )
        })
        .collect();
    let f = d.file("turned.csv", &text);
    let args = [
        "gyro",
        "bias",
        p(&f),
        "--profile",
        "mpu9250",
        "--rate",
        "50",
    ];
    let o = imucal(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!out.lines().any(|l| l.starts_with("--bias")), "{out}");
    assert!(
        out.contains("no --bias line: the log is not still") && out.contains("record the board"),
        "{out}"
    );
    let o = imucal(&[&["--json"][..], &args].concat());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["still"]["still"], false);
    assert!(v["bias_option"].is_null(), "{v}");
    // A still log gets its line.
    let f = d.file("still.csv", &still_counts(400));
    let o = imucal(&["gyro", "bias", p(&f)]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.lines().any(|l| l.starts_with("--bias -376")), "{out}");
}
