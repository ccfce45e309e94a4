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

/// A tumble that kept the sensor within 30 degrees of level: refused with `--field auto`
/// (exit 3), fitted with the known 1 g once the raw counts are in g (`--profile`), the note
/// and the JSON saying the field constrained the scale; `--field-constraint never` refuses.
#[test]
fn a_known_field_fits_a_cap_the_samples_alone_leave_undetermined() {
    let dir = crate::common::Dir::new("fit-constraint");
    let log = dir.path("cap.csv");
    let sim = crate::common::imucal(&[
        "sim",
        "tumble",
        "--cap",
        "30",
        "-n",
        "1000",
        "-q",
        "-o",
        crate::common::p(&log),
    ]);
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let base = [
        "fit",
        crate::common::p(&log),
        "--sensor",
        "accel",
        "--columns",
        "ax,ay,az",
    ];
    let alone = crate::common::imucal(&[&base[..], &["--field", "auto"]].concat());
    assert_eq!(
        alone.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&alone.stderr)
    );
    let never = crate::common::imucal(
        &[
            &base[..],
            &["--profile", "icm20948", "--field-constraint", "never"],
        ]
        .concat(),
    );
    assert_eq!(never.status.code(), Some(3));
    let known =
        crate::common::imucal(&[&["--json"], &base[..], &["--profile", "icm20948"]].concat());
    let err = String::from_utf8_lossy(&known.stderr);
    assert!(known.status.success(), "{err}");
    assert!(err.contains("the known field 1 constrained it"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&known.stdout).unwrap();
    assert_eq!(v["field_constrained"], true);
    assert!(v["relative_std"].as_f64().unwrap() < 0.04);
    let raw_units = crate::common::imucal(
        &[&base[..], &["--field", "1", "--field-constraint", "always"]].concat(),
    );
    assert_eq!(
        raw_units.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&raw_units.stderr)
    );
}
