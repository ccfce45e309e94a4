//! `imucal sim multipos` and `imucal multipos` as a user runs them: a simulated session
//! calibrated back to its truth, the Xsens logs against imu_tk's results, and the refusals.

use crate::common::{imucal_in as imucal, Dir};
use std::path::Path;

use serde_json::Value;

fn sim(dir: &Path, poses: &str) {
    let o = imucal(
        &[
            "sim",
            "multipos",
            "--poses",
            poses,
            "--init-still",
            "10",
            "--seed",
            "4",
            "-o",
            "s.csv",
            "--truth",
            "t.json",
        ],
        dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The columns of the simulated session's logs, and `--init-still` (its value follows).
const COLUMNS: [&str; 7] = [
    "--acc-columns",
    "ax,ay,az",
    "--gyro-columns",
    "gx,gy,gz",
    "--time-column",
    "t_s",
    "--init-still",
];

/// `imucal multipos` on the one log `s.csv` holding both sensors.
fn one_log() -> Vec<&'static str> {
    [&["multipos", "s.csv"][..], &COLUMNS].concat()
}

/// A simulated session comes back to its truth within a few standard errors, and the
/// calibration files hold T, K, b and the matrix T K.
#[test]
fn simulated_session_recovers_its_truth() {
    let d = Dir::new("mp-cli-truth");
    sim(&d.0, "30");
    let mut args = one_log();
    args.extend(["10", "-o", "cal", "--plot", "mp.svg", "--json"]);
    let o = imucal(&args, &d.0);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    let truth: Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("t.json")).unwrap()).unwrap();
    let p = &truth["parameters"];
    let num = |v: &Value| v.as_f64().unwrap();
    for i in 0..3 {
        let (k, se) = (
            num(&r["accel"]["scale_k"][i]),
            num(&r["accel"]["scale_k_se"][i]),
        );
        let kt = num(&p["accel_tkb_g"]["k"][i]);
        assert!(
            (k - kt).abs() < 5.0 * se,
            "accel k {i}: {k} vs {kt} (se {se})"
        );
        // The gyro in deg/s; the truth's K is in rad/s per LSB.
        let (k, se) = (
            num(&r["gyro"]["scale_k"][i]),
            num(&r["gyro"]["scale_k_se"][i]),
        );
        let kt = num(&p["gyro_tkb_rad_s"]["k"][i]).to_degrees();
        assert!(
            (k - kt).abs() < 5.0 * se,
            "gyro k {i}: {k} vs {kt} (se {se})"
        );
    }
    let cal: Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("cal/gyro.json")).unwrap()).unwrap();
    assert_eq!(cal["output_unit"], "deg/s");
    let (t, k, m) = (
        &cal["quality"]["misalignment_T"],
        &cal["quality"]["scale_K"],
        &cal["matrix"],
    );
    for i in 0..3 {
        for j in 0..3 {
            let tk = num(&t[i][j]) * num(&k[j]);
            assert!((tk - num(&m[i][j])).abs() < 1e-15, "matrix is T K");
        }
    }
    assert!(std::fs::read_to_string(d.path("mp.svg"))
        .unwrap()
        .contains("<svg"));
}

/// The Xsens MTi logs: the command's T, K, b agree with imu_tk's (K within 0.1 %, T within
/// 2e-3, b within 5 LSB; imu_tk's numbers from PROVENANCE.tsv).
#[test]
fn xsens_logs_match_imu_tk() {
    let (Some(acc), Some(gyro)) = (
        imucal_testdata::shared_file("multiposition/xsens_acc.txt"),
        imucal_testdata::shared_file("multiposition/xsens_gyro.txt"),
    ) else {
        return;
    };
    let d = Dir::new("mp-cli-xsens");
    let o = imucal(
        &[
            "--json",
            "multipos",
            acc.to_str().unwrap(),
            gyro.to_str().unwrap(),
            "--time-column",
            "1",
            "--columns",
            "2,3,4",
            "--init-still",
            "50",
            "--si",
            "--gravity",
            "9.81744",
        ],
        &d.0,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    let num = |v: &Value| v.as_f64().unwrap();
    let acc_k = [0.00241278, 0.00242712, 0.00241168];
    let gyro_k = [0.000209295, 0.000209899, 0.000209483];
    let gyro_t01_t12 = [0.00593634, -0.0535569];
    for i in 0..3 {
        assert!((num(&r["accel"]["scale_k"][i]) / acc_k[i] - 1.0).abs() < 1e-3);
        assert!((num(&r["gyro"]["scale_k"][i]) / gyro_k[i] - 1.0).abs() < 1e-3);
    }
    assert!((num(&r["gyro"]["misalignment_t"][0][1]) - gyro_t01_t12[0]).abs() < 2e-3);
    assert!((num(&r["gyro"]["misalignment_t"][1][2]) - gyro_t01_t12[1]).abs() < 2e-3);
    assert!((num(&r["gyro"]["bias_lsb"][0]) - 32777.1).abs() < 5.0);
}

fn refused(o: &std::process::Output, words: &[&str]) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{e}");
    for w in words {
        assert!(e.contains(w), "{w:?} not in: {e}");
    }
}

/// Six poses: the accelerometer fit refuses, saying how many orientations it needs.
#[test]
fn too_few_poses_are_refused() {
    let d = Dir::new("mp-cli-few");
    sim(&d.0, "6");
    let mut args = one_log();
    args.push("10");
    refused(&imucal(&args, &d.0), &["6 still poses", "at least 9"]);
}

/// No still interval as long as asked for: refused with what to record.
#[test]
fn no_still_interval_is_refused() {
    let d = Dir::new("mp-cli-nostill");
    sim(&d.0, "12");
    let mut args = one_log();
    args.extend(["10", "--min-still", "60"]);
    refused(&imucal(&args, &d.0), &["no still interval of 60 s"]);
}

/// A gyroscope log that never turns while the accelerometer does: refused.
#[test]
fn no_rotation_between_poses_is_refused() {
    let d = Dir::new("mp-cli-nomotion");
    sim(&d.0, "12");
    let csv = std::fs::read_to_string(d.path("s.csv")).unwrap();
    let mut flat = String::from("t_s,gx,gy,gz\n");
    for (i, line) in csv.lines().skip(1).enumerate() {
        let t = line.split(',').next().unwrap();
        flat += &format!("{t},{},{},{}\n", 10 + (i % 3) as i32, -5, 3);
    }
    std::fs::write(d.path("flat.csv"), flat).unwrap();
    let o = imucal(
        &[&["multipos", "s.csv", "flat.csv"][..], &COLUMNS, &["10"]].concat(),
        &d.0,
    );
    refused(&o, &["shows no rotation between the still poses"]);
}

/// Runs `multipos` on `file` in `dir` (the simulated columns), `--json` when asked.
fn run_multipos(dir: &Path, file: &str, json: bool, extra: &[&str]) -> (String, String) {
    let mut args = vec!["multipos", file];
    args.extend(COLUMNS);
    args.push("10");
    args.extend(extra);
    if json {
        args.insert(0, "--json");
    }
    let o = imucal(&args, dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Ten poses for the accelerometer's nine parameters: a warning that its standard errors
/// rest on one degree of freedom (exit 0); 24 poses: none.
#[test]
fn barely_more_poses_than_parameters_are_warned_of() {
    let d = Dir::new("mp-dof");
    sim(&d.0, "10");
    let (_, err) = run_multipos(&d.0, "s.csv", false, &[]);
    assert!(
        err.contains(
            "warning: the accelerometer's standard errors rest on 1 degree of freedom (10 still \
             poses for its 9 parameters)"
        ),
        "{err}"
    );
    let d = Dir::new("mp-dof-24");
    sim(&d.0, "24");
    let (_, err) = run_multipos(&d.0, "s.csv", false, &[]);
    assert!(!err.contains("degree"), "{err}");
}

/// Fast turns clip the simulated gyro at its ±250 deg/s: a warning counts the clipped samples
/// inside turns, by the profile's full scale and by runs of equal extreme values alike.
#[test]
fn clipped_gyro_samples_inside_turns_are_warned_of() {
    let d = Dir::new("mp-clip");
    let o = imucal(
        &[
            "sim",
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
        &d.0,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for extra in [&["--profile", "mpu9250"][..], &[]] {
        let (out, err) = run_multipos(&d.0, "fast.csv", true, extra);
        assert!(
            err.contains(
                "reached the gyroscope's full scale (clipped) and were integrated as if true"
            ),
            "{err}"
        );
        let r: Value = serde_json::from_str(&out).unwrap();
        assert!(r["fit"]["saturated_samples"].as_u64().unwrap() > 0, "{out}");
        assert_eq!(r["warnings"].as_array().unwrap().len(), 1, "{out}");
    }
    sim(&d.0, "20");
    let (_, err) = run_multipos(&d.0, "s.csv", false, &["--profile", "mpu9250"]);
    assert!(!err.contains("clipped"), "{err}");
}

/// The same session converted to g and deg/s before it is logged: the offsets print in
/// those units with their standard errors (not `0.00` in LSB), the JSON and the calibration
/// files name the input unit.
#[test]
fn offsets_of_physical_unit_inputs_print_in_those_units() {
    let d = Dir::new("mp-units");
    sim(&d.0, "24");
    let raw = std::fs::read_to_string(d.0.join("s.csv")).unwrap();
    let mut lines = raw.lines();
    let mut text = format!("{}\n", lines.next().unwrap());
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        text += &format!(
            "{},{:.6},{:.6},{:.6},{:.5},{:.5},{:.5}\n",
            v[0],
            v[1] / 16384.0,
            v[2] / 16384.0,
            v[3] / 16384.0,
            v[4] / 131.0,
            v[5] / 131.0,
            v[6] / 131.0
        );
    }
    std::fs::write(d.0.join("phys.csv"), text).unwrap();
    let (out, _) = run_multipos(&d.0, "phys.csv", false, &["-o", "cal"]);
    assert!(
        out.contains("b (g):") && out.contains("b (deg/s):"),
        "{out}"
    );
    assert!(!out.contains("LSB"), "{out}");
    assert!(!out.contains("± 0.00\n"), "{out}");
    let (json, _) = run_multipos(&d.0, "phys.csv", true, &[]);
    let r: Value = serde_json::from_str(&json).unwrap();
    assert_eq!(r["accel"]["input_unit"], "g");
    assert_eq!(r["gyro"]["input_unit"], "deg/s");
    assert!(r["accel"]["bias_lsb_se"][0].as_f64().unwrap() > 0.0);
    let cal: Value =
        serde_json::from_str(&std::fs::read_to_string(d.0.join("cal/accel.json")).unwrap())
            .unwrap();
    assert!(cal.to_string().contains("\"input_unit\":\"g\""), "{cal}");
    // Raw counts stay LSB.
    let (json, _) = run_multipos(&d.0, "s.csv", true, &[]);
    let r: Value = serde_json::from_str(&json).unwrap();
    assert_eq!(r["accel"]["input_unit"], "LSB");
}
