//! `imucal fit` end to end: the course reference through the CLI, the JSON fields, the
//! calibration file, and the exit code of degenerate data.

use std::process::Command;

fn imucal() -> Command {
    Command::new(env!("CARGO_BIN_EXE_imucal"))
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn course_reference_through_the_cli() {
    let Some(path) = imucal_testdata::shared_file("lab/course_tumble_sim_1000.csv") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("imucal-fit-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cal = dir.join("accel.json");
    let scale = format!("{}", 1.0 / 16383.5);
    let out = imucal()
        .args(["--json", "fit"])
        .arg(&path)
        .args(["--sensor", "accel", "--columns", "1,2,3", "--scale", &scale])
        .args([
            "--method",
            "course",
            "--iterations",
            "20",
            "--field",
            "1",
            "-o",
        ])
        .arg(&cal)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "model",
        "method",
        "matrix",
        "offset",
        "field",
        "samples",
        "rejected",
        "residual_rms",
        "norm_before",
        "norm_after",
        "offset_std",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["model"], "full");
    assert_eq!(v["method"], "course");
    assert_eq!(v["samples"], 1000);
    let mean = v["norm_after"]["mean"].as_f64().unwrap();
    let std = v["norm_after"]["std"].as_f64().unwrap();
    assert!(
        (mean - 0.997237).abs() < 1e-5 && (std - 0.052515).abs() < 1e-5,
        "{mean} {std}"
    );

    let file = imucal::calfile::CalibrationFile::read(&cal).unwrap();
    assert_eq!(file.method, "course");
    assert_eq!(file.output_unit, "g");
    let c = file.calibration().unwrap();
    // The file applied to the first raw row gives the same vector the fit describes.
    let raw = [-24351.0, -16888.0, -13607.0];
    let v_cal = c.apply(raw);
    let n = imucal::core::mat3::norm(v_cal);
    assert!((0.8..1.2).contains(&n), "{n}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn planar_data_exits_3_with_advice() {
    let dir = std::env::temp_dir().join(format!("imucal-fit-planar-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("planar.csv");
    let rows: String = (0..300)
        .map(|i| {
            let t = i as f64 * 0.05;
            format!(
                "{},{},{}\n",
                (16000.0 * t.cos()).round(),
                (16000.0 * t.sin()).round(),
                5
            )
        })
        .collect();
    std::fs::write(&log, rows).unwrap();
    let out = imucal()
        .arg("fit")
        .arg(&log)
        .args(["--sensor", "accel"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("one plane") && err.contains("about its z axis"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A magnetometer calibration written by an earlier imucal (`"output_unit": "uT"`) still
/// applies, and what is printed and written says µT; `--output-unit uT` is written as µT.
#[test]
fn the_old_microtesla_spelling_is_read_and_written_as_one() {
    let d = crate::common::Dir::new("old-ut");
    let cal = d.file(
        "old.json",
        r#"{"schema": "imucal-calibration", "version": 1, "sensor": "mag",
            "input_unit": "LSB", "input_scale": 0.15, "output_unit": "uT",
            "model": "full", "method": "ml",
            "matrix": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            "offset": [0.0, 0.0, 0.0], "field": 45.0}"#,
    );
    let log = d.file("mag.csv", "mx,my,mz\n300,0,0\n0,300,0\n0,0,300\n");
    let out = imucal()
        .args(["--json", "apply", "--cal"])
        .arg(&cal)
        .arg(&log)
        .arg("-o")
        .arg(d.path("out.csv"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["unit"], "\u{b5}T");
    let header = std::fs::read_to_string(d.path("out.csv")).unwrap();
    assert!(!header.contains("uT"), "{header}");

    let out = imucal()
        .args(["naive", "minmax"])
        .arg(&log)
        .args(["--sensor", "mag", "--scale", "0.15", "--field", "45"])
        .args(["--output-unit", "uT", "-o"])
        .arg(d.path("naive.json"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let f: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("naive.json")).unwrap()).unwrap();
    assert_eq!(f["output_unit"], "\u{b5}T");
}
