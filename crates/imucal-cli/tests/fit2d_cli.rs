//! The `ellipse`, `naive` and `apply` commands, run as a user runs them.

use imucal_testdata::shared_file;
use serde_json::Value;

use crate::common::{imucal, matlab_six_positions, p as s, six_position, Dir};

fn json(args: &[&str]) -> Value {
    let mut all = vec!["--json"];
    all.extend_from_slice(args);
    let out = imucal(&all);
    assert!(
        out.status.success(),
        "imucal {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

fn close(x: f64, y: f64, tol: f64, what: &str) {
    assert!((x - y).abs() <= tol, "{what}: got {x}, expected {y}");
}

/// Issue #3's reference numbers, through the reader's MATLAB support and the CLI.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn ellipse_lab_on_the_course_file() {
    let Some(f) = shared_file("lab/EllipseXYData.m") else {
        return;
    };
    let v = json(&["ellipse", s(&f), "--x", "Xmeas", "--y", "Ymeas"]);
    let k: Vec<f64> = v["k"].as_array().unwrap().iter().map(num).collect();
    for (got, want) in k.iter().zip([0.792342, 0.265799, -0.180097, 1.034866]) {
        close(*got, want, 5e-7, "k");
    }
    for (key, want) in [
        ("x0", 0.396171),
        ("y0", -0.338785),
        ("a", 1.105588),
        ("b", 2.144455),
        ("radius", 1.0),
    ] {
        close(num(&v[key]), want, 5e-7, key);
    }
    close(num(&v["norm_after"]["mean"]), 0.998372, 5e-7, "mean");
    close(num(&v["norm_after"]["std"]), 0.057227, 5e-7, "std");
    close(num(&v["norm_before"]["mean"]), 1.704979, 5e-7, "raw mean");

    // --radius overrides the file's R = 1: the corrected radius scales with it.
    let v2 = json(&[
        "ellipse",
        s(&f),
        "--x",
        "Xmeas",
        "--y",
        "Ymeas",
        "--radius",
        "2",
    ]);
    close(num(&v2["norm_after"]["mean"]), 2.0 * 0.998372, 1e-6, "R=2");
    close(num(&v2["x0"]), 0.396171, 5e-7, "x0 R=2");

    // The course method, kstep = 20 (course_reference_outputs.txt).
    let c = json(&[
        "ellipse",
        s(&f),
        "--x",
        "Xmeas",
        "--y",
        "Ymeas",
        "--method",
        "course",
    ]);
    close(num(&c["matrix"][0][0]), 0.8908260607, 1e-9, "A00");
    close(num(&c["matrix"][1][0]), 0.0162799678, 1e-9, "A10");
    close(num(&c["translation"][1]), 0.1524182281, 1e-9, "B1");
    close(num(&c["norm_after"]["std"]), 0.056344, 5e-7, "std");
}

#[test]
fn ellipse_writes_corrected_points_and_refuses_bad_input() {
    let dir = Dir::new("fit2d-ellipse");
    let input = dir.path("pts.csv");
    // An exact ellipse, centre (3, −1), a = 2, b = 0.5 (R = 1).
    let mut text = String::from("u,v\n");
    for i in 0..24 {
        let t = i as f64 * std::f64::consts::PI / 12.0;
        text += &format!("{},{}\n", 3.0 + 2.0 * t.cos(), -1.0 + 0.5 * t.sin());
    }
    std::fs::write(&input, &text).unwrap();
    let out = dir.path("corrected.csv");
    let v = json(&[
        "ellipse",
        s(&input),
        "--x",
        "u",
        "--y",
        "v",
        "--method",
        "general",
        "-o",
        s(&out),
    ]);
    close(num(&v["x0"]), 3.0, 1e-9, "x0");
    close(num(&v["a"]), 2.0, 1e-9, "a");
    close(num(&v["b"]), 0.5, 1e-9, "b");
    let written = std::fs::read_to_string(&out).unwrap();
    let mut lines = written.lines();
    assert_eq!(
        lines.next(),
        Some("u,v,u_corrected,v_corrected,norm_corrected")
    );
    for l in lines {
        let norm: f64 = l.rsplit(',').next().unwrap().parse().unwrap();
        close(norm, 1.0, 1e-9, "corrected norm");
    }
    // Refuses to overwrite the input.
    let o = imucal(&["ellipse", s(&input), "-o", s(&input)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to overwrite"));
    assert_eq!(std::fs::read_to_string(&input).unwrap(), text);
    // Points on a line: exit 3 with the reason.
    let line = dir.path("line.csv");
    std::fs::write(&line, "1,2\n2,4\n3,6\n4,8\n5,10\n6,12\n7,14\n").unwrap();
    let o = imucal(&["ellipse", s(&line)]);
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("line"));
}

/// JakeRevino's six positions as arrays of one .m file (`FILE.m:ARRAY`); expected numbers
/// computed with numpy (see crates/imucal/tests/fit2d_lab.rs), here in g via --scale 0.001.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn six_position_from_matlab_arrays() {
    let Some(f) = shared_file("lab/jakerevino_2022_BNO055/AccelerometerXYZData.m") else {
        return;
    };
    let [xp, xm, yp, ym, zp, zm] = matlab_six_positions(&f);
    let dir = Dir::new("fit2d-six");
    let cal = dir.path("accel.json");
    let v = json(
        &[
            &six_position([&xp, &xm, &yp, &ym, &zp, &zm])[..],
            &["--scale", "0.001", "--sensor", "accel", "-o", s(&cal)],
        ]
        .concat(),
    );
    let want_s = [1.004865, 0.994885, 0.999205];
    let want_o = [-0.020289, 0.008379, -0.011287];
    for i in 0..3 {
        close(num(&v["scale"][i]), want_s[i], 1e-12, "scale");
        close(num(&v["offset"][i]), want_o[i], 1e-12, "offset");
    }
    let file: Value = serde_json::from_str(&std::fs::read_to_string(&cal).unwrap()).unwrap();
    assert_eq!(file["model"], "six-position");
    assert_eq!(file["method"], "naive");
    assert_eq!(file["output_unit"], "g");
    close(num(&file["input_scale"]), 0.001, 0.0, "input_scale");
    close(num(&file["matrix"][1][1]), 1.0 / 0.994885, 1e-12, "M11");
    close(num(&file["matrix"][0][1]), 0.0, 0.0, "M01");

    // A missing position is named.
    let o = imucal(&six_position([&xp, &xm, &yp, &ym, &zp, &zm])[..12]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing --z-minus"));
    // The same position given for + and − of z (not flipped): exit 3.
    let o = imucal(&six_position([&xp, &xm, &yp, &ym, &zp, &xp]));
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not flipped"));
}

/// Kuipman's files hold both positions of one axis each.
#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn six_position_from_files_holding_both_positions() {
    let mut files = Vec::new();
    for ax in ["x", "y", "z"] {
        let Some(f) = shared_file(&format!("lab/kuipman_2022_BNO055/accel{ax}.txt")) else {
            return;
        };
        files.push(f);
    }
    let v = json(&[
        "naive",
        "six-position",
        "--x",
        s(&files[0]),
        "--y",
        s(&files[1]),
        "--z",
        s(&files[2]),
    ]);
    let want_s = [997.9374482409272, 994.1604487467823, 995.5740070665585];
    let want_o = [-20.472215624619025, -57.46910307394592, -15.024732429239862];
    for i in 0..3 {
        close(num(&v["scale"][i]), want_s[i], 1e-9, "scale");
        close(num(&v["offset"][i]), want_o[i], 1e-9, "offset");
    }
}

/// A simulated tumble with known per-axis gain and offset (raw counts): min/max recovers
/// them exactly (the log contains the six axis extremes), and `apply` maps the extremes to
/// ±1 g, written with units in the header.
#[test]
fn minmax_then_apply_round_trip() {
    let dir = Dir::new("fit2d-minmax");
    let gain = [16000.0, 16500.0, 16250.0]; // LSB per g
    let off = [120.0, -340.0, 55.0]; // LSB
    let dirs: Vec<[f64; 3]> = vec![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        [0.6, 0.0, 0.8],
        [0.0, -0.6, 0.8],
    ];
    let mut text = String::from("t_ms,ax,ay,az\n");
    for (i, d) in dirs.iter().enumerate() {
        text += &format!(
            "{},{},{},{}\n",
            20 * i,
            off[0] + gain[0] * d[0],
            off[1] + gain[1] * d[1],
            off[2] + gain[2] * d[2]
        );
    }
    let log = dir.path("tumble.csv");
    std::fs::write(&log, &text).unwrap();
    let cal = dir.path("cal.json");
    let cols = ["--columns", "ax,ay,az"];
    let mut args = vec![
        "naive",
        "minmax",
        s(&log),
        "--sensor",
        "accel",
        "--scale",
        "1",
        "-o",
        s(&cal),
    ];
    args.extend_from_slice(&cols);
    let v = json(&args);
    for i in 0..3 {
        close(num(&v["scale"][i]), gain[i], 1e-9, "scale");
        close(num(&v["offset"][i]), off[i], 1e-9, "offset");
    }
    close(num(&v["norm_after"]["std"]), 0.0, 1e-12, "norm std");

    let out = dir.path("calibrated.csv");
    let mut args = vec![
        "apply",
        "--cal",
        s(&cal),
        s(&log),
        "-o",
        s(&out),
        "--time-column",
        "t_ms",
        "--time-scale",
        "0.001",
    ];
    args.extend_from_slice(&cols);
    let summary = json(&args);
    assert_eq!(summary["rows"], 8);
    close(num(&summary["norm_after"]["mean"]), 1.0, 1e-12, "mean");
    let written = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<&str> = written.lines().collect();
    assert_eq!(rows[0], "time_s,x_g,y_g,z_g,norm_g");
    assert_eq!(rows.len(), 9);
    for (row, d) in rows[1..].iter().zip(&dirs) {
        let v: Vec<f64> = row.split(',').map(|x| x.parse().unwrap()).collect();
        for i in 0..3 {
            close(v[i + 1], d[i], 1e-12, "calibrated");
        }
        close(v[4], 1.0, 1e-12, "norm");
    }
    close(
        rows[2].split(',').next().unwrap().parse().unwrap(),
        0.02,
        1e-15,
        "time",
    );

    // apply never writes over its inputs, and refuses --scale (input_scale is in the file).
    for target in [&log, &cal] {
        let o = imucal(&["apply", "--cal", s(&cal), s(&log), "-o", s(target)]);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to overwrite"));
    }
    assert_eq!(std::fs::read_to_string(&log).unwrap(), text);
    let o = imucal(&[
        "apply",
        "--cal",
        s(&cal),
        s(&log),
        "-o",
        s(&out),
        "--scale",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(2));
    // A calibration file of a newer schema version is refused.
    let newer = dir.path("newer.json");
    let body = std::fs::read_to_string(&cal)
        .unwrap()
        .replace("\"version\": 1", "\"version\": 7");
    std::fs::write(&newer, body).unwrap();
    let o = imucal(&["apply", "--cal", s(&newer), s(&log), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("version 7"));
    // A constant axis cannot give a min/max calibration: exit 3.
    let flat = dir.path("flat.csv");
    std::fs::write(&flat, "1,5,3\n2,5,4\n3,5,1\n").unwrap();
    let o = imucal(&["naive", "minmax", s(&flat)]);
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("axis y"));
}
