//! `imucal fit` end to end: the course reference through the CLI, the JSON fields, the
//! calibration file, and the exit code of degenerate data.

use crate::common::command as imucal;

/// `imucal fit LOG` of the simulator's accelerometer columns.
/// Fails the test with the command's stderr unless it succeeded.
fn succeeded(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn accel_fit(log: &std::path::Path) -> [&str; 6] {
    let p = crate::common::p(log);
    ["fit", p, "--sensor", "accel", "--columns", "ax,ay,az"]
}

/// Simulates a tumble of `n` samples into `log` (`imucal sim tumble`, extra options such as
/// `--cap 30` before), panicking with the command's error when it fails.
fn simulated_tumble(log: &std::path::Path, extra: &[&str], n: &str) {
    let sim = crate::common::imucal(
        &[
            &["sim", "tumble"][..],
            extra,
            &["-n", n, "-q", "-o", crate::common::p(log)],
        ]
        .concat(),
    );
    succeeded(&sim);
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
    let dir = crate::common::Dir::new("fit-cli");
    let cal = dir.path("accel.json");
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
    succeeded(&out);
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
}

#[test]
fn planar_data_exits_3_with_advice() {
    let dir = crate::common::Dir::new("fit-planar");
    let log = dir.path("planar.csv");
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
    succeeded(&out);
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
    succeeded(&out);
    let f: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("naive.json")).unwrap()).unwrap();
    assert_eq!(f["output_unit"], "\u{b5}T");
}

/// A tumble that kept the sensor within 30 degrees of level: refused with `--field auto`
/// (exit 3), fitted with the known 1 g once the raw counts are in g (`--profile`), the note
/// and the JSON saying the field constrained the scale; `--field-constraint never` refuses.
#[test]
fn a_known_field_fits_a_cap_the_samples_alone_leave_undetermined() {
    let dir = crate::common::Dir::new("fit-constraint");
    let log = dir.path("cap.csv");
    simulated_tumble(&log, &["--cap", "30"], "1000");
    let base = accel_fit(&log);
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
    assert!(err.contains("the known field 1 g constrained it"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&known.stdout).unwrap();
    assert_eq!(v["field_constrained"], true);
    assert!(v["determinacy_relative_std"].as_f64().unwrap() < 0.04);
    assert_eq!(v["determinacy_limit"], 0.04);
    // The fit's own largest relative error carries the target's tolerance (the z offset's
    // 1.6 × 0.56 %), which the determinacy figure leaves out.
    let own = v["fit_relative_std"].as_f64().unwrap();
    assert!(
        own > v["determinacy_relative_std"].as_f64().unwrap() && own > 0.008,
        "{v}"
    );
    // The profile's accelerometer tolerance (ICM-20948: 0.5 %) and gravity's (0.25 %) are in
    // the standard errors; the flags replace them, and 0 and 0 give the target taken as exact.
    assert!(err.contains("0.56 % (1 sigma)"), "{err}");
    assert_eq!(v["target_tolerance"]["gain"], 0.005);
    assert_eq!(v["target_tolerance"]["field"], 0.0025);
    let tolerances = |gain: &str, field: &str| {
        let out = crate::common::imucal(
            &[
                &["--json"],
                &base[..],
                &["--profile", "icm20948"],
                &["--gain-tolerance", gain, "--field-tolerance", field],
            ]
            .concat(),
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let z_std = |v: &serde_json::Value| v["offset_std"][2].as_f64().unwrap();
    let (exact, wide) = (tolerances("0", "0"), tolerances("2", "0"));
    assert_eq!(wide["target_tolerance"]["relative"], 0.02);
    assert_eq!(exact["offset"], wide["offset"]);
    assert!(z_std(&exact) < z_std(&v) && z_std(&v) < z_std(&wide));
    assert!(z_std(&wide) > 10.0 * z_std(&exact), "{exact} {wide}");
    // Standard errors that only the tolerance makes larger than the refusal limit are said to
    // come from it.
    let prior = "at which the samples alone are refused";
    assert!(!err.contains(prior), "{err}");
    let loose = crate::common::imucal(
        &[
            &base[..],
            &["--profile", "icm20948", "--gain-tolerance", "5"],
        ]
        .concat(),
    );
    let loose_err = String::from_utf8_lossy(&loose.stderr);
    assert!(loose.status.success(), "{loose_err}");
    assert!(loose_err.contains(prior), "{loose_err}");
    let bad = crate::common::imucal(
        &[
            &base[..],
            &["--profile", "icm20948", "--gain-tolerance", "150"],
        ]
        .concat(),
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--gain-tolerance 150"));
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

/// A field given with `--field` has no standard error: the text says `(given)` and the JSON
/// `field_given`; a fitted one (`--field auto`) is printed with its standard error.
#[test]
fn a_given_field_is_printed_as_given_and_a_fitted_one_with_its_error() {
    let dir = crate::common::Dir::new("fit-field-given");
    let log = dir.path("tumble.csv");
    simulated_tumble(&log, &[], "1000");
    let base = accel_fit(&log);
    let given = crate::common::imucal(&[&base[..], &["--field", "1"]].concat());
    let text = String::from_utf8_lossy(&given.stdout);
    succeeded(&given);
    assert!(text.contains("; field 1 (given);"), "{text}");
    assert!(!text.contains("+/- 0.00e0"), "{text}");
    let fitted = crate::common::imucal(&[&["--json"], &base[..], &["--field", "auto"]].concat());
    succeeded(&fitted);
    let v: serde_json::Value = serde_json::from_slice(&fitted.stdout).unwrap();
    assert_eq!(v["field_given"], false);
    assert!(v["field_std"].as_f64().unwrap() > 0.0);
    let auto = crate::common::imucal(&[&base[..], &["--field", "auto"]].concat());
    let text = String::from_utf8_lossy(&auto.stdout);
    let field = v["field"].as_f64().unwrap();
    assert!(
        text.contains(&format!("; field {} +/- ", imucal::report::sig(field, 6))),
        "{text}"
    );
    let json = crate::common::imucal(&[&["--json"], &base[..], &["--field", "1"]].concat());
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v["field_given"], true);
    assert_eq!(v["field_std"], 0.0);
}

/// A simulated hand tumble with the gyro logged (MPU-9250 counts): 120 still poses of 20
/// samples (noise 2 mg, rate noise 0.1 deg/s about a bias) joined by turns of 10 samples at
/// 40 deg/s that add 0.15 g of motion to the accelerometer. The gyro gate drops the turns:
/// the fit recovers the true offset and gains within 4 standard errors, with a residual near
/// the noise; without it the residual is the motion's.
#[test]
fn the_gyro_gate_recovers_the_truth_of_a_hand_tumble() {
    use imucal::core::mat3;
    use imucal::sim::rng::SimRng;
    let m: [[f64; 3]; 3] = [[1.03, 0.01, 0.0], [0.01, 0.98, -0.01], [0.0, -0.01, 1.01]];
    let b = [0.05, -0.03, 0.02];
    let bias = [-2.9, 1.3, 0.03];
    let inv = mat3::inverse(&m).unwrap();
    let mut rng = SimRng::new(21);
    let mut csv = String::from("ax,ay,az,gx,gy,gz\n");
    let mut row = |a: [f64; 3], w: [f64; 3], rng: &mut SimRng| {
        let raw = mat3::add(mat3::mul_vec(&inv, a), b);
        let e = rng.gaussian3();
        let g = rng.gaussian3();
        csv += &format!(
            "{:.0},{:.0},{:.0},{:.0},{:.0},{:.0}\n",
            (raw[0] + 0.002 * e[0]) * 16384.0,
            (raw[1] + 0.002 * e[1]) * 16384.0,
            (raw[2] + 0.002 * e[2]) * 16384.0,
            (bias[0] + w[0] + 0.1 * g[0]) * 131.0,
            (bias[1] + w[1] + 0.1 * g[1]) * 131.0,
            (bias[2] + w[2] + 0.1 * g[2]) * 131.0,
        );
    };
    for _ in 0..120 {
        let d = rng.gaussian3();
        let u = mat3::scale(d, 1.0 / mat3::norm(d));
        for _ in 0..20 {
            row(u, [0.0; 3], &mut rng);
        }
        let axis = rng.gaussian3();
        let w = mat3::scale(axis, 40.0 / mat3::norm(axis));
        for _ in 0..10 {
            let jerk = rng.gaussian3();
            row(mat3::add(u, mat3::scale(jerk, 0.15)), w, &mut rng);
        }
    }
    let dir = crate::common::Dir::new("fit-gyro-gate");
    let log = dir.file("hand.csv", &csv);
    let base = [
        "--json",
        "fit",
        crate::common::p(&log),
        "--sensor",
        "accel",
        "--profile",
        "mpu9250",
        "--columns",
        "ax,ay,az",
    ];
    let run = |extra: &[&str]| {
        let out = crate::common::imucal(&[&base[..], extra].concat());
        succeeded(&out);
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let plain = run(&[]);
    let gated = run(&["--gyro-columns", "gx,gy,gz"]);
    let f = |v: &serde_json::Value, k: &str, i: usize| v[k][i].as_f64().unwrap();
    for (what, v) in [("plain", &plain), ("gated", &gated)] {
        println!(
            "{what}: distance rms {} g, offset {} +/- {}, matrix {}",
            v["distance_rms"], v["offset"], v["offset_std"], v["matrix"]
        );
    }
    assert_eq!(gated["rejected_motion"], 120 * 10 + 119 * 4 + 2, "{gated}");
    let noise = gated["distance_rms"].as_f64().unwrap();
    assert!(noise < 0.0025, "{gated}");
    assert!(
        plain["distance_rms"].as_f64().unwrap() > 10.0 * noise,
        "{plain}"
    );
    for k in 0..3 {
        let (off, sd) = (f(&gated, "offset", k), f(&gated, "offset_std", k));
        assert!((off - b[k]).abs() < 4.0 * sd, "offset {k}: {off} +/- {sd}");
        let (g, gsd) = (
            gated["matrix"][k][k].as_f64().unwrap(),
            gated["matrix_std"][k][k].as_f64().unwrap(),
        );
        assert!((g - m[k][k]).abs() < 4.0 * gsd, "gain {k}: {g} +/- {gsd}");
    }
    // The plain fit's offset is further from the truth than the gated one's.
    let err = |v: &serde_json::Value| {
        (0..3)
            .map(|k| (f(v, "offset", k) - b[k]).powi(2))
            .sum::<f64>()
    };
    assert!(err(&plain) > err(&gated), "{plain} {gated}");
    // Without a unit for the gyro the gate refuses.
    let no_unit = crate::common::imucal(&[
        "fit",
        crate::common::p(&log),
        "--sensor",
        "accel",
        "--scale",
        "0.000061",
        "--columns",
        "ax,ay,az",
        "--gyro-columns",
        "gx,gy,gz",
    ]);
    assert_eq!(no_unit.status.code(), Some(2));
}

/// `imucal report` draws the coverage map of the calibrated samples: a hemisphere tumble
/// (the sensor's z axis never pointed down) has about half of the 100 regions empty, and
/// the report's figure says how many.
#[test]
fn the_report_figure_draws_the_coverage_of_a_hemisphere() {
    let dir = crate::common::Dir::new("report-coverage");
    let (log, cal, html) = (
        dir.path("hemi.csv"),
        dir.path("hemi.cal.json"),
        dir.path("hemi.html"),
    );
    let p = crate::common::p;
    let ok = |out: std::process::Output| {
        succeeded(&out);
    };
    simulated_tumble(&log, &["--cap", "90"], "3000");
    ok(crate::common::imucal(&[
        "fit",
        p(&log),
        "--sensor",
        "accel",
        "--profile",
        "icm20948",
        "--columns",
        "ax,ay,az",
        "-q",
        "-o",
        p(&cal),
    ]));
    ok(crate::common::imucal(&[
        "report",
        "--cal",
        p(&cal),
        p(&log),
        "--columns",
        "ax,ay,az",
        "-o",
        p(&html),
    ]));
    let text = std::fs::read_to_string(&html).unwrap();
    let at = text
        .find("Coverage: ")
        .expect("the figure has the coverage map")
        + "Coverage: ".len();
    let empty: usize = text[at..].split(' ').next().unwrap().parse().unwrap();
    assert!((40..=55).contains(&empty), "{empty} empty regions");
    assert!(text[at..].starts_with(&format!("{empty} of 100 equal-area regions empty")));
}

/// A tumble fitted, its calibration applied, and the calibrated values fitted again: the
/// second fit says the values look already calibrated (exit 0, a warning, the JSON field),
/// the first does not.
#[test]
fn calibrated_values_fitted_again_look_already_calibrated() {
    let dir = crate::common::Dir::new("fit-already-calibrated");
    let (log, cal, applied) = (dir.path("t.csv"), dir.path("cal.json"), dir.path("g.csv"));
    simulated_tumble(&log, &[], "3000");
    let p = crate::common::p;
    let raw = crate::common::imucal(&[
        "--json",
        "fit",
        p(&log),
        "--sensor",
        "accel",
        "--columns",
        "ax,ay,az",
        "--profile",
        "mpu9250",
        "-o",
        p(&cal),
    ]);
    succeeded(&raw);
    assert!(!String::from_utf8_lossy(&raw.stderr).contains("already calibrated"));
    let json: serde_json::Value = serde_json::from_slice(&raw.stdout).unwrap();
    assert!(json["already_calibrated"].is_null(), "{json}");
    let apply = crate::common::imucal(&[
        "apply",
        p(&log),
        "--cal",
        p(&cal),
        "--columns",
        "ax,ay,az",
        "-o",
        p(&applied),
    ]);
    succeeded(&apply);
    let again = crate::common::imucal(&[
        "--json",
        "fit",
        p(&applied),
        "--sensor",
        "accel",
        "--columns",
        "1,2,3",
        "--scale",
        "1",
    ]);
    succeeded(&again);
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(
        err.contains("warning: these values look already calibrated")
            && err.contains("log its raw values"),
        "{err}"
    );
    let json: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(json["already_calibrated"]["reference"], 1.0, "{json}");
}

/// A file of 30 averaged still poses (one row each, in g) within 70 deg of +z: `fit`
/// judges them as poses ("30 poses cover ..."), not as a tumble with 70 % gaps; spread
/// over the sphere, the same 30 poses draw no coverage warning.
#[test]
fn pose_mean_files_are_judged_by_the_spread_of_their_directions() {
    let dir = crate::common::Dir::new("fit-poses");
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let write = |name: &str, cap_deg: f64| {
        let low = cap_deg.to_radians().cos();
        let mut text = String::from("ax,ay,az\n");
        for i in 0..30 {
            let z = 1.0 - (1.0 - low) * (i as f64 + 0.5) / 30.0;
            let (r, a) = ((1.0 - z * z).sqrt(), golden * i as f64);
            // A raw accelerometer: offset and gains, a little noise from the pose's index.
            let e = 1e-4 * ((i * 7919 % 13) as f64 - 6.0);
            text += &format!(
                "{:.6},{:.6},{:.6}\n",
                1.02 * r * a.cos() + 0.03 + e,
                0.98 * r * a.sin() - 0.02 - e,
                z + 0.01 + e
            );
        }
        dir.file(name, &text)
    };
    let one_side = write("hemi.csv", 70.0);
    let fit = |path: &std::path::Path| {
        crate::common::imucal(&[
            "fit",
            crate::common::p(path),
            "--sensor",
            "accel",
            "--scale",
            "1",
            "--model",
            "diag",
        ])
    };
    let out = fit(&one_side);
    succeeded(&out);
    let (err, text) = (
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout),
    );
    assert!(
        err.contains("warning: 30 poses cover the directions within")
            && err.contains("deg of the sensor's +z axis: no pose had the field within")
            && err.contains("add poses with that side facing the field"),
        "{err}"
    );
    assert!(!err.contains("% gaps"), "{err}");
    assert!(text.contains("coverage: 30 still poses"), "{text}");
    let spread = write("sphere.csv", 180.0);
    let out = fit(&spread);
    succeeded(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains("poses cover") && !err.contains("% gaps"),
        "{err}"
    );
}
