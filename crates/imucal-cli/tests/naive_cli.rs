//! `imucal naive` judging what it was given: six positions that are not still (warned of, or
//! refused with exit 3), the x, y and z columns of one tumble given as `--x --y --z` (refused,
//! naming `imucal fit`), and a min/max calibration that spreads the norm (warned of). The
//! logs are simulated here (known truth) or by `imucal sim`.

use std::path::Path;

use crate::common::{imucal, imucal_text, p, six_position, Dir, Lcg};

const AXES: [&str; 6] = [
    "x_plus", "x_minus", "y_plus", "y_minus", "z_plus", "z_minus",
];

/// One column of `n` readings: `level` plus noise `sigma`, and `moving` of them (the first)
/// with `motion` more on top.
fn column(rng: &mut Lcg, n: usize, level: f64, sigma: f64, moving: usize, motion: f64) -> String {
    (0..n)
        .map(|i| {
            let m = if i < moving {
                motion * rng.gauss()
            } else {
                0.0
            };
            format!("{:.6}\n", level + sigma * rng.gauss() + m)
        })
        .collect()
}

/// Six one-column position files in `d`, in units of `1/per_g` g (noise 1.15 mg); position
/// `moved` (0..6) has `moving` of its 500 samples moved by 0.15 g.
fn positions(d: &Dir, moved: usize, moving: usize, per_g: f64) -> Vec<String> {
    let mut rng = Lcg(7);
    AXES.iter()
        .enumerate()
        .map(|(i, name)| {
            let level = if i % 2 == 0 { per_g } else { -per_g };
            let m = if i == moved { moving } else { 0 };
            let text = column(&mut rng, 500, level, 0.00115 * per_g, m, 0.15 * per_g);
            p(&d.file(&format!("{name}_{per_g}.txt"), &text)).to_string()
        })
        .collect()
}

fn run_six(files: &[String], more: &[&str]) -> (i32, String, String) {
    let f: [&str; 6] = std::array::from_fn(|i| files[i].as_str());
    imucal_text(&[&six_position(f)[..], more].concat())
}

#[test]
fn simulated_still_positions_pass_without_warnings() {
    let d = Dir::new("six-still");
    let dir = d.path("six");
    let o = imucal(&["sim", "six-position", "-o", p(&dir), "--seed", "5"]);
    assert!(o.status.success());
    let files: Vec<String> = AXES
        .iter()
        .map(|a| p(&dir.join(format!("accel_{a}.csv"))).to_string())
        .collect();
    // With the profile and the rate, against the datasheet; without, against each other.
    let base = [
        "--columns",
        "ax,ay,az",
        "--profile",
        "icm20948",
        "--sensor",
        "accel",
    ];
    for more in [&base[..], &[&base[..], &["--rate", "50"]].concat()] {
        let (code, out, err) = run_six(&files, more);
        assert_eq!(code, 0, "{err}");
        assert!(!err.contains("warning"), "{err}");
        assert!(out.contains("naive six-position calibration"), "{out}");
    }
}

#[test]
fn a_position_that_moved_is_warned_of() {
    let d = Dir::new("six-moved");
    // In g against the other positions; in MPU-9250 counts against its datasheet (1.5 mg at
    // 50 Hz).
    let datasheet = [
        "--json",
        "--profile",
        "mpu9250",
        "--sensor",
        "accel",
        "--rate",
        "50",
    ];
    for (per_g, more) in [(1.0, &["--json"][..]), (16384.0, &datasheet[..])] {
        let files = positions(&d, 3, 150, per_g);
        let (code, out, err) = run_six(&files, more);
        assert_eq!(code, 0, "{err}");
        assert!(
            err.contains("warning: position y− is not still") && err.contains("record y− again"),
            "{err}"
        );
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let w = v["warnings"].as_array().unwrap();
        assert_eq!(w.len(), 1, "{v}");
        assert!(w[0].as_str().unwrap().contains("y−"));
    }
}

#[test]
fn a_moving_position_is_refused_with_exit_3() {
    let d = Dir::new("six-moving");
    let files = positions(&d, 4, 500, 1.0);
    let (code, _, err) = run_six(&files, &[]);
    assert_eq!(code, 3, "{err}");
    assert!(
        err.contains("position z+ is not still") && err.contains("imucal fit"),
        "{err}"
    );
}

/// The x, y and z columns of a simulated tumble, each saved as its own file (the course's
/// `accelx.txt`, `accely.txt`, `accelz.txt`), are refused: exit 3, a message that says what the
/// files look like and what `imucal fit` would do. Six-position files of the same sensor
/// (each axis up, then down, in one file per axis) pass.
#[test]
fn a_tumble_split_into_three_files_is_refused() {
    let d = Dir::new("six-split");
    let tumble = d.path("tumble.csv");
    let o = imucal(&[
        "sim",
        "tumble",
        "-n",
        "3000",
        "--seed",
        "2",
        "-o",
        p(&tumble),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&tumble).unwrap();
    let mut cols = [String::new(), String::new(), String::new()];
    for line in text.lines().skip(1) {
        for (k, v) in line.split(',').take(3).enumerate() {
            cols[k] += &format!("{v}\n");
        }
    }
    let names = ["accelx.txt", "accely.txt", "accelz.txt"];
    let paths: Vec<String> = (0..3)
        .map(|k| p(&d.file(names[k], &cols[k])).to_string())
        .collect();
    let args = [
        "naive",
        "six-position",
        "--x",
        &paths[0],
        "--y",
        &paths[1],
        "--z",
        &paths[2],
    ];
    let (code, _, err) =
        imucal_text(&[&args[..], &["--profile", "icm20948", "--sensor", "accel"]].concat());
    assert_eq!(code, 3, "{err}");
    for w in [
        "accelx.txt, accely.txt and accelz.txt look like the x, y and z columns of one tumble",
        "not six still positions",
        "norm is",
        "paste -d, accelx.txt accely.txt accelz.txt > tumble.csv",
        "imucal fit tumble.csv",
    ] {
        assert!(err.contains(w), "{w}: {err}");
    }
    // One file per axis holding that axis's two still positions is what --x --y --z expects.
    let still = positions(&d, 9, 0, 1.0);
    let both: Vec<String> = (0..3)
        .map(|k| {
            let t = std::fs::read_to_string(&still[2 * k]).unwrap()
                + &std::fs::read_to_string(&still[2 * k + 1]).unwrap();
            p(&d.file(&format!("axis{k}.txt"), &t)).to_string()
        })
        .collect();
    let (code, _, err) = imucal_text(&[
        "naive",
        "six-position",
        "--x",
        &both[0],
        "--y",
        &both[1],
        "--z",
        &both[2],
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning"), "{err}");
}

/// A tumble log of a sensor on the unit sphere (1 g, noise 2 mg) with one spike of 3 g on x:
/// min/max takes the spike as the x maximum, and the calibrated norm spreads more than the raw
/// one: a warning. Without the spike, min/max narrows the norm and says nothing.
#[test]
fn minmax_warns_when_it_spreads_the_norm() {
    let d = Dir::new("minmax-worse");
    let mut rng = Lcg(11);
    let rows: Vec<[f64; 3]> = (0..3000)
        .map(|_| {
            let g = [rng.gauss(), rng.gauss(), rng.gauss()];
            let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            // A distortion of a few %: scale 1.05, 0.97, 1.02 and offsets 0.03, -0.02, 0.01.
            [
                1.05 * g[0] / n + 0.03,
                0.97 * g[1] / n - 0.02,
                1.02 * g[2] / n + 0.01,
            ]
            .map(|v| v + 0.002 * rng.gauss())
        })
        .collect();
    let write = |name: &str, spike: bool| {
        let text: String = rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let x = if spike && i == 1000 { 3.0 } else { r[0] };
                format!("{x:.6},{:.6},{:.6}\n", r[1], r[2])
            })
            .collect();
        d.file(name, &text)
    };
    let run = |f: &Path| imucal_text(&["--json", "naive", "minmax", p(f)]);
    let (code, out, err) = run(&write("clean.csv", false));
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rel = |k: &str| v[k]["std"].as_f64().unwrap() / v[k]["mean"].as_f64().unwrap();
    assert!(rel("norm_after") < rel("norm_before"), "{v}");
    let (code, out, err) = run(&write("spike.csv", true));
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("makes the norm spread worse") && err.contains("imucal fit"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rel = |k: &str| v[k]["std"].as_f64().unwrap() / v[k]["mean"].as_f64().unwrap();
    assert!(rel("norm_after") > 1.1 * rel("norm_before"), "{v}");
    assert!(
        v["warnings"][0].as_str().unwrap().contains("spread worse"),
        "{v}"
    );
}

/// A tumble whose extremes are clipped at the sensor's full scale (the simulated tumble at
/// 2.2 times its counts, clipped to ±32767, as a ±2 g part at 16384 LSB per g records a
/// tumble with a 2.2x gain): `naive minmax` refuses it with exit 3, naming the axes and the
/// limit, with the profile and by the raw 16-bit counts alike; unclipped, it runs.
#[test]
fn a_min_max_of_saturated_extremes_is_refused() {
    let d = Dir::new("naive-sat");
    let o = imucal(&[
        "sim",
        "tumble",
        "-n",
        "3000",
        "--seed",
        "7",
        "-o",
        p(&d.path("t.csv")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let raw = std::fs::read_to_string(d.path("t.csv")).unwrap();
    let mut text = String::from("ax,ay,az\n");
    for line in raw.lines().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .take(3)
            .map(|x| x.parse().unwrap())
            .collect();
        let c = v
            .iter()
            .map(|x| (2.2 * x).round().clamp(-32767.0, 32767.0).to_string());
        text += &format!("{}\n", c.collect::<Vec<_>>().join(","));
    }
    let f = d.file("clipped.csv", &text);
    for unit in [&["--profile", "mpu9250"][..], &["--scale", "1"]] {
        let mut args = vec!["naive", "minmax", p(&f), "--sensor", "accel"];
        args.extend_from_slice(unit);
        let (code, _, err) = imucal_text(&args);
        assert_eq!(code, 3, "{unit:?}: {err}");
        assert!(
            err.contains("samples are saturated (a component at the full-scale limit")
                && err.contains("the min/max calibration takes each axis's extremes")
                && err.contains("x (")
                && err.contains("imucal fit --drop-saturated"),
            "{unit:?}: {err}"
        );
    }
    let (code, _, err) = imucal_text(&[
        "naive",
        "minmax",
        p(&d.path("t.csv")),
        "--columns",
        "1,2,3",
        "--profile",
        "mpu9250",
        "--sensor",
        "accel",
    ]);
    assert_eq!(code, 0, "{err}");
}
