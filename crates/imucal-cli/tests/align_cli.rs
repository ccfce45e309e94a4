//! `imucal sim tumble --mag-axes --mag-misalignment` and `imucal align` as a user runs them:
//! the simulated mounting recovered from the CSV, the JSON file, and the refusals.

use crate::common::{imucal_in as imucal, Dir};

use serde_json::Value;

const COLUMNS: [&str; 4] = ["--accel-columns", "ax,ay,az", "--mag-columns", "mx,my,mz"];

fn run(dir: &Dir, args: &[&str]) -> (i32, String, String) {
    let o = imucal(args, &dir.0);
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The ICM-20948's data-sheet axes and a 2.7° turn, simulated and recovered with the truth
/// calibrations: the axes, the rotation within 0.3° and 4 standard errors, the JSON file.
#[test]
fn simulated_mounting_is_recovered() {
    let d = Dir::new("align-cli-truth");
    let (code, _, err) = run(
        &d,
        &[
            "sim",
            "tumble",
            "-n",
            "3000",
            "--seed",
            "5",
            "--mag-axes",
            "datasheet",
            "--mag-misalignment",
            "0.03,-0.02,0.03",
            "-o",
            "t.csv",
            "--truth",
            "truth.json",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let truth: Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("truth.json")).unwrap()).unwrap();
    assert_eq!(truth["parameters"]["mag_axes"], "+x,-y,-z");
    let mut args = vec!["align", "t.csv"];
    args.extend(COLUMNS);
    args.extend([
        "--accel-cal",
        "truth.json",
        "--mag-cal",
        "truth.json",
        "--profile",
        "icm20948",
        "-o",
        "align.json",
        "--json",
    ]);
    let (code, out, err) = run(&d, &args);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning:"), "{err}");
    let a: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(a["axes"], "+x,-y,-z");
    assert_eq!(a["axes_match_expected"], true);
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(d.path("align.json")).unwrap()).unwrap();
    assert_eq!(file["schema"], "imucal-alignment");
    assert_eq!(file["rotation"], a["rotation"]);
    let r = &truth["parameters"]["mag_to_accel_rotation"];
    let m = |v: &Value, i: usize, j: usize| v[i][j].as_f64().unwrap();
    // The error rotation E = R_est · R_trueᵀ; its off-diagonal antisymmetric part is the
    // rotation vector to first order.
    let e =
        |i: usize, j: usize| -> f64 { (0..3).map(|k| m(&a["rotation"], i, k) * m(r, j, k)).sum() };
    let w = [
        (e(2, 1) - e(1, 2)) / 2.0,
        (e(0, 2) - e(2, 0)) / 2.0,
        (e(1, 0) - e(0, 1)) / 2.0,
    ];
    let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt().to_degrees();
    assert!(norm < 0.3, "{w:?}");
    for (k, wk) in w.iter().enumerate() {
        let se = a["rotation_std_deg"][k].as_f64().unwrap();
        assert!(
            wk.to_degrees().abs() < 4.0 * se,
            "axis {k}: {wk} rad vs {se} deg"
        );
    }
    let expected = (0.03f64 * 0.03 + 0.02 * 0.02 + 0.03 * 0.03)
        .sqrt()
        .to_degrees();
    assert!((a["residual_angle_deg"].as_f64().unwrap() - expected).abs() < 0.3);

    // Without calibration files, each sensor is fitted from its columns and said so.
    let mut args = vec!["align", "t.csv"];
    args.extend(COLUMNS);
    let (code, out, err) = run(&d, &args);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("accel calibrated by the default ellipsoid fit"),
        "{err}"
    );
    assert!(
        out.contains("axes: accel (x, y, z) = mag (+x,-y,-z)"),
        "{out}"
    );
    assert!(out.contains("dip: "), "{out}");
}

/// Wrong options, mismatched logs and undetermined rotations are refused with their codes.
#[test]
fn refusals() {
    let d = Dir::new("align-cli-refuse");
    let rows: String = (0..40)
        .map(|k| {
            let a = k as f64 * 0.15;
            // Turned only about the vertical: gravity always along z.
            format!("0,0,1,{:.6},{:.6},-0.9\n", 0.4 * a.cos(), 0.4 * a.sin())
        })
        .collect();
    d.file("yaw.csv", &rows);
    d.file("short.csv", "1,0,0\n0,1,0\n");
    let base = [
        "align",
        "yaw.csv",
        "--accel-columns",
        "1,2,3",
        "--mag-columns",
        "4,5,6",
    ];
    let cal = "--accel-cal";
    let (code, _, err) = run(&d, &[&base[..], &["--columns", "1,2,3"]].concat());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--accel-columns and --mag-columns"), "{err}");
    let (code, _, err) = run(
        &d,
        &[
            "align",
            "yaw.csv",
            "--accel-columns",
            "1,2",
            "--mag-columns",
            "4,5,6",
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("expected three columns"), "{err}");
    let (code, _, err) = run(
        &d,
        &[
            "align",
            "yaw.csv",
            "--accel-columns",
            "1,2,3",
            "--mag-columns",
            "1,2,3",
            "--mag-file",
            "short.csv",
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("one row per row"), "{err}");
    let (code, _, err) = run(&d, &[&base[..], &[cal, "missing.json"]].concat());
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = run(&d, &[&base[..], &["--max-accel-deviation", "2"]].concat());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("fraction"), "{err}");
    let (code, _, err) = run(&d, &[&base[..], &["-o", "yaw.csv"]].concat());
    assert_eq!(code, 2, "{err}");
    // Calibrated already (unit vectors): give them as their own calibration is not possible,
    // so the fit runs and is refused for the one-direction accelerometer, exit 3.
    let (code, _, err) = run(&d, &base);
    assert_eq!(code, 3, "{err}");
}
