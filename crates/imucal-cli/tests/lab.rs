//! `imucal lab` end to end: the built-in run writes every artefact and recovers the
//! simulator's truth; a manifest over the MPU-9250 logs runs every step that data supports;
//! missing files, a typo'd key and unreadable data skip only their step, with a message
//! naming the step and the file.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::Value;

use crate::common::{imucal, p, Dir};

fn summary(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn num(s: &Value, name: &str) -> f64 {
    s["values"][name]
        .as_f64()
        .unwrap_or_else(|| panic!("summary.json has no number {name}"))
}

fn status<'a>(s: &'a Value, step: &str) -> (&'a str, &'a str) {
    let st = s["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["step"] == step)
        .unwrap_or_else(|| panic!("no step {step} in {}", s["steps"]));
    (
        st["status"].as_str().unwrap(),
        st["message"].as_str().unwrap(),
    )
}

fn assert_png(path: &Path) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        b.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is not a PNG",
        path.display()
    );
    assert!(b.len() > 5000, "{} is nearly empty", path.display());
}

fn assert_svg(path: &Path) {
    let t = std::fs::read_to_string(path).unwrap();
    assert!(
        t.contains("<svg") && t.trim_end().ends_with("</svg>"),
        "{}",
        path.display()
    );
}

#[test]
fn builtin_lab_writes_every_artefact_and_recovers_the_truth() {
    let d = Dir::new("builtin");
    let out = d.0.join("out");
    let start = Instant::now();
    let o = imucal(&["lab", "--out", p(&out)]);
    let took = start.elapsed().as_secs_f64();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    eprintln!("imucal lab (built-in, dev profile) took {took:.2} s");
    assert!(took < 20.0, "the built-in lab took {took:.1} s");
    for stem in [
        "ellipse",
        "naive_accel",
        "naive_mag",
        "gyro_drift",
        "gyro_turns",
        "tumble_accel",
        "tumble_mag",
        "real_accel",
        "real_mag",
        "allan",
    ] {
        assert_png(&out.join(format!("{stem}.png")));
        assert_svg(&out.join(format!("{stem}.svg")));
    }
    for cal in [
        "naive_accel",
        "naive_mag",
        "tumble_accel_naive",
        "tumble_accel_ls",
        "tumble_mag_naive",
        "tumble_mag_ls",
        "real_accel_ls",
        "real_mag_ls",
    ] {
        let t = std::fs::read_to_string(out.join(format!("{cal}.cal.json"))).unwrap();
        let v: Value = serde_json::from_str(&t).unwrap();
        assert!(v["matrix"].is_array() && v["offset"].is_array(), "{cal}");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for h in [
        "2-D ellipse",
        "Six-position accel",
        "Six-position mag",
        "Gyro bias",
        "Gyro drift",
        "Gyro turns",
        "Tumble: accel",
        "Tumble: mag",
        "Simulated real tumble (hand-held motion): accel",
        "Allan deviation",
        "Truth checks",
    ] {
        assert!(html.contains(h), "report.html lacks the section {h}");
    }
    assert!(html.contains("<svg") && !html.contains("<script") && !html.contains("http"));
    let s = summary(&out);
    assert_eq!(s["passed"], true, "{}", s["checks"]);
    // Independent of the lab's own checks: the recovered figures against the constants the
    // simulation was given.
    let truth_bias = [0.8, -1.2, 0.45];
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let b = num(&s, &format!("gyro.bias.{ax}"));
        assert!((b - truth_bias[k]).abs() < 0.03, "gyro.bias.{ax} = {b}");
        let sf = num(&s, &format!("gyro.turns.{ax}.scale_factor"));
        assert!((0.96..=1.04).contains(&sf), "scale factor {ax} = {sf}");
    }
    assert!((num(&s, "ellipse.a") - 32.0).abs() < 0.2);
    assert!((num(&s, "ellipse.b") - 21.0).abs() < 0.2);
    assert!(num(&s, "tumble.ls.compare.max_angle_error_deg") < 1.5);
    assert!(num(&s, "tumble.ls.compare.rms_norm_error") < 0.01);
    assert!(
        num(&s, "tumble.ls.compare.rms_norm_error")
            < num(&s, "tumble.naive.compare.rms_norm_error")
    );
    assert!(
        num(&s, "tumble.ls.norm_after.rel_std") < num(&s, "tumble.naive.norm_after.rel_std"),
        "least squares should spread the norm less than min/max"
    );
    assert!(
        num(&s, "tumble.ls.norm_after.rms_error") < num(&s, "tumble.naive.norm_after.rms_error")
    );
    let arw = num(&s, "allan.noise.arw.x");
    assert!((arw - 0.015).abs() < 0.15 * 0.015, "arw {arw}");
    // Rerunning into the lab's own output is allowed; a foreign non-empty directory is not.
    assert!(imucal(&["lab", "--quiet", "--out", p(&out)])
        .status
        .success());
    let foreign = d.0.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("thesis.tex"), "mine").unwrap();
    let o = imucal(&["lab", "--out", p(&foreign)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(
        std::fs::read_to_string(foreign.join("thesis.tex")).unwrap(),
        "mine"
    );
}

fn mpu(name: &str) -> Option<PathBuf> {
    imucal_testdata::shared_file(&format!("lab/xingyuzhou_2020_MPU9250/{name}"))
}

#[test]
#[cfg_attr(
    imucal_shared_absent,
    ignore = "needs the shared data (IMUCAL_SHARED_DATA)"
)]
fn manifest_over_the_mpu9250_logs_runs_every_step_it_supports() {
    let (Some(bias), Some(hour), Some(x), Some(y), Some(z), Some(acc), Some(mag), Some(ell)) = (
        mpu("GYRO_DATA.csv"),
        mpu("GYRO_1HR.csv"),
        mpu("part6_gyroX90.csv"),
        mpu("part6_gyroY90.csv"),
        mpu("part6_gyroZ90.csv"),
        mpu("part8_tumble_accel_3min.csv"),
        mpu("part8_tumble_mag_2min.csv"),
        imucal_testdata::shared_file("lab/EllipseXYData.m"),
    ) else {
        return;
    };
    let d = Dir::new("mpu");
    let data = d.0.join("data");
    std::fs::create_dir_all(&data).unwrap();
    let manifest = format!(
        "[defaults]\nprofile = \"mpu9250\"\nrate = 50\n\
         [ellipse]\nfile = {ell:?}\nx = \"Xmeas\"\ny = \"Ymeas\"\n\
         [gyro_bias]\nfile = {bias:?}\n[gyro_drift]\nfile = {hour:?}\n\
         [gyro_turns]\nangle = 90\nx = {x:?}\ny = {y:?}\nz = {z:?}\n\
         [tumble.accel]\nfile = {acc:?}\n[tumble.mag]\nfile = {mag:?}\nfield = \"auto\"\n\
         [allan]\nfile = {hour:?}\n"
    );
    std::fs::write(data.join("lab.toml"), manifest).unwrap();
    let out = d.0.join("out");
    let o = imucal(&["lab", "--data", p(&data), "--out", p(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    for step in [
        "ellipse",
        "gyro_bias",
        "gyro_drift",
        "gyro_turns",
        "tumble.accel",
        "tumble.mag",
        "allan",
    ] {
        assert_eq!(status(&s, step).0, "ran", "{step}: {}", status(&s, step).1);
    }
    assert_eq!(status(&s, "six_position.accel").0, "skipped");
    // The hour's drift is the integral of what the 10 s bias missed: its rate per hour is
    // the difference of the two logs' means, computed here independently.
    let mean = |f: &Path, k: usize| {
        let t = std::fs::read_to_string(f).unwrap();
        let v: Vec<f64> = t
            .lines()
            .filter_map(|l| l.split(',').nth(k)?.trim().parse().ok())
            .collect();
        v.iter().sum::<f64>() / v.len() as f64 / 131.0
    };
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let expect = (mean(&hour, k) - mean(&bias, k)) * 3600.0;
        let got = num(&s, &format!("gyro.drift.final_angle.{ax}"));
        assert!(
            (got - expect).abs() < 0.01 * expect.abs() + 0.5,
            "{ax}: {got} vs {expect}"
        );
        let b = num(&s, &format!("gyro.bias.{ax}"));
        assert!((b - mean(&bias, k)).abs() < 1e-9);
    }
    assert!(num(&s, "tumble_mag.ls.norm_after.std") < num(&s, "tumble_mag.ls.norm_before.std"));
    // Saturated accel rows (a count at the 16-bit limit), counted here from the raw text.
    let saturated = std::fs::read_to_string(&acc)
        .unwrap()
        .lines()
        .filter(|l| {
            let v: Vec<f64> = l.split(',').filter_map(|x| x.trim().parse().ok()).collect();
            v.len() == 3 && v.iter().any(|x| x.abs() >= 32767.0)
        })
        .count();
    assert!(saturated > 0);
    assert_eq!(num(&s, "tumble.saturated_dropped"), saturated as f64);
    assert!(
        num(&s, "tumble.ls.norm_after.rms_error") < num(&s, "tumble.naive.norm_after.rms_error")
    );
    assert!(num(&s, "ellipse.norm_after.std") < num(&s, "ellipse.norm_before.std"));
    for f in [
        "report.html",
        "gyro_drift.png",
        "allan.svg",
        "tumble_mag.png",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn bad_steps_are_skipped_with_the_step_and_file_named() {
    let d = Dir::new("bad");
    let data = d.0.join("data");
    std::fs::create_dir_all(&data).unwrap();
    // A still log written here: a bias of (131, -262, 0) LSB = (1, -2, 0) deg/s plus a
    // zero-mean pattern.
    let mut still = String::new();
    for i in 0..600 {
        let w = [1, -1, 2, -2][i % 4];
        still += &format!("{},{},{}\n", 131 + w, -262 - w, w);
    }
    std::fs::write(data.join("still.csv"), still).unwrap();
    std::fs::write(data.join("garbage.csv"), "hello\nworld\n").unwrap();
    std::fs::write(
        data.join("lab.toml"),
        "[defaults]\nprofile = \"mpu9250\"\nrate = 50\n\
         [gyro_bias]\nfile = \"still.csv\"\n\
         [gyro_drift]\nfiel = \"still.csv\"\n\
         [allan]\nfile = \"missing.csv\"\n\
         [tumble.accel]\nfile = \"garbage.csv\"\n",
    )
    .unwrap();
    let out = d.0.join("out");
    let o = imucal(&["lab", "--data", p(&data), "--out", p(&out)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let s = summary(&out);
    assert_eq!(status(&s, "gyro_bias").0, "ran");
    assert!((num(&s, "gyro.bias.x") - 1.0).abs() < 1e-9);
    assert!((num(&s, "gyro.bias.y") + 2.0).abs() < 1e-9);
    let (st, msg) = status(&s, "gyro_drift");
    assert_eq!(st, "skipped");
    assert!(
        msg.contains("[gyro_drift]")
            && msg.contains("lab.toml")
            && msg.contains("unknown key `fiel` (did you mean `file`?)"),
        "{msg}"
    );
    let (st, msg) = status(&s, "allan");
    assert_eq!(st, "failed");
    assert!(
        msg.contains("allan") && msg.contains("missing.csv"),
        "{msg}"
    );
    let (st, msg) = status(&s, "tumble.accel");
    assert_eq!(st, "failed");
    assert!(
        msg.contains("tumble.accel") && msg.contains("garbage.csv"),
        "{msg}"
    );
    for m in ["[gyro_drift]", "missing.csv", "garbage.csv"] {
        assert!(err.contains(m), "stderr lacks {m}: {err}");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("missing.csv") && html.contains("garbage.csv"));
    assert!(html.contains("gyro_drift: skipped") && html.contains("allan: failed"));
}
