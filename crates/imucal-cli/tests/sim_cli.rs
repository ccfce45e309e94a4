//! `imucal sim` and `imucal compare` as a user runs them: same seed, same bytes across
//! processes; no silent overwrite; compare reads truth and calibration files on either side.

use crate::common::{imucal_in as imucal, Dir};

#[test]
fn same_seed_same_bytes_across_runs() {
    let d = Dir::new("sim-cli-det");
    for (csv, truth) in [("a.csv", "a.json"), ("b.csv", "b.json")] {
        let o = imucal(
            &[
                "sim",
                "tumble",
                "-n",
                "300",
                "--seed",
                "5",
                "--motion",
                "hand",
                "--outliers",
                "0.05",
                "-o",
                csv,
                "--truth",
                truth,
            ],
            &d.0,
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let read = |f: &str| std::fs::read(d.path(f)).unwrap();
    assert_eq!(read("a.csv"), read("b.csv"));
    assert_eq!(read("a.json"), read("b.json"));
    for (sub, extra) in [
        ("gyro", &["--duration", "5"][..]),
        ("turns", &["--axis", "x"][..]),
    ] {
        for f in ["g1.csv", "g2.csv"] {
            let mut args = vec!["sim", sub, "--seed", "9", "-o", f, "--force"];
            args.extend_from_slice(extra);
            assert!(imucal(&args, &d.0).status.success());
        }
        assert_eq!(read("g1.csv"), read("g2.csv"));
    }
    // An existing file is not overwritten without --force (exit code 2, file unchanged).
    let o = imucal(
        &["sim", "tumble", "-n", "10", "--seed", "6", "-o", "a.csv"],
        &d.0,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(read("a.csv"), read("b.csv"));
}

#[test]
fn compare_truth_with_itself_and_a_perturbed_calibration() {
    let d = Dir::new("sim-cli-cmp");
    assert!(imucal(
        &[
            "sim",
            "tumble",
            "-n",
            "50",
            "-o",
            "t.csv",
            "--truth",
            "truth.json"
        ],
        &d.0
    )
    .status
    .success());
    let o = imucal(
        &[
            "--json",
            "compare",
            "truth.json",
            "truth.json",
            "--sensor",
            "mag",
        ],
        &d.0,
    );
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in ["offset_error", "matrix_error", "max_angle_error_deg"] {
        assert!(v[k].as_f64().unwrap().abs() < 1e-6, "{k}: {v}");
    }
    // A plain calibration file on the other side: the truth's accel entry with its offset
    // moved by 0.01 g along x gives offset_error 0.01.
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("truth.json")).unwrap()).unwrap();
    let mut cal = truth["accel"].clone();
    let x = cal["offset"][0].as_f64().unwrap();
    cal["offset"][0] = serde_json::json!(x + 0.01);
    std::fs::write(d.path("cal.json"), serde_json::to_string(&cal).unwrap()).unwrap();
    let o = imucal(
        &[
            "--json",
            "compare",
            "cal.json",
            "truth.json",
            "--sensor",
            "accel",
        ],
        &d.0,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        (v["offset_error"].as_f64().unwrap() - 0.01).abs() < 1e-12,
        "{v}"
    );
    // Without --sensor a two-sensor truth file is ambiguous: a clear error, exit code 2.
    let o = imucal(&["compare", "truth.json", "cal.json"], &d.0);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--sensor"));
    // Six-position writes its twelve files and truth.
    let o = imucal(
        &["sim", "six-position", "-o", "six", "--samples", "20"],
        &d.0,
    );
    assert!(o.status.success());
    assert_eq!(std::fs::read_dir(d.path("six")).unwrap().count(), 13);
}
