//! `imucal lab` end to end: the built-in run writes every artefact and recovers the
//! simulator's truth; every number of its report is the summary's figure of the same name; a
//! manifest over the MPU-9250 logs (written by hand, or guessed by `--init`) runs every step
//! that data supports; a bad table, a missing file and unreadable data fail only their steps,
//! with a message naming the step and the file, and the exit status and `passed` say so.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::Value;

use crate::common::{imucal, lab_step_status as status, p, Dir};

fn summary(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn num(s: &Value, name: &str) -> f64 {
    s["values"][name]
        .as_f64()
        .unwrap_or_else(|| panic!("summary.json has no number {name}"))
}

/// Every one of `steps` ran, by the summary `s` (else its message).
fn assert_ran(s: &Value, steps: &[&str]) {
    for step in steps {
        assert_eq!(status(s, step).0, "ran", "{step}: {}", status(s, step).1);
    }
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
    let (d, data) = data_dir("mpu");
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
    assert_ran(
        &s,
        &[
            "ellipse",
            "gyro_bias",
            "gyro_drift",
            "gyro_turns",
            "tumble.accel",
            "tumble.mag",
            "allan",
        ],
    );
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
    let (d, data) = data_dir("bad");
    // A still log written here: a bias of (131, -262, 0) LSB = (1, -2, 0) deg/s plus a
    // zero-mean pattern.
    let mut still = String::new();
    for i in 0..600 {
        let w = [1, -1, 2, -2][i % 4];
        still += &format!("{},{},{}\n", 131 + w, -262 - w, w);
    }
    std::fs::write(data.join("still.csv"), still).unwrap();
    std::fs::write(data.join("garbage.csv"), "hello\nworld\n").unwrap();
    manifest(
        &data,
        "\
         [gyro_bias]\nfile = \"still.csv\"\n\
         [gyro_drift]\nfiel = \"still.csv\"\n\
         [allan]\nfile = \"missing.csv\"\n\
         [tumble.accel]\nfile = \"garbage.csv\"\n",
    );
    let out = d.0.join("out");
    let o = imucal(&["lab", "--data", p(&data), "--out", p(&out)]);
    let err = String::from_utf8_lossy(&o.stderr);
    // A misspelt key and unreadable files: exit 2, and the summary says which steps failed.
    assert_eq!(o.status.code(), Some(2), "{err}");
    let s = summary(&out);
    assert_eq!(s["passed"], false);
    let failed: Vec<&str> = s["failed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(
        failed,
        ["gyro_drift", "tumble.accel", "allan"],
        "{}",
        s["failed"]
    );
    assert_eq!(status(&s, "gyro_bias").0, "ran");
    assert_eq!(status(&s, "ellipse").0, "skipped");
    assert!((num(&s, "gyro.bias.x") - 1.0).abs() < 1e-9);
    assert!((num(&s, "gyro.bias.y") + 2.0).abs() < 1e-9);
    let (st, msg) = status(&s, "gyro_drift");
    assert_eq!(st, "failed");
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
    assert!(html.contains("gyro_drift: failed") && html.contains("allan: failed"));
}

/// Runs `imucal lab` with `args`; returns (exit code, stdout, stderr).
fn lab(args: &[&str]) -> (Option<i32>, String, String) {
    let mut all = vec!["lab"];
    all.extend_from_slice(args);
    let o = imucal(&all);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The summary figure a report span names: `values` by dotted name (with `[i][j]` indexing
/// an array figure), or `checks[k].field`. `None` for JSON null (a NaN).
fn summary_number(s: &Value, name: &str) -> Option<f64> {
    if let Some(rest) = name.strip_prefix("checks[") {
        let (k, field) = rest.split_once("].").unwrap();
        let k: usize = k.parse().unwrap();
        return s["checks"][k][field].as_f64();
    }
    let (base, idx) = name.split_once('[').map_or((name, ""), |(b, i)| (b, i));
    let mut v = s["values"]
        .get(base)
        .unwrap_or_else(|| panic!("the report names {name}, which summary.json lacks"));
    for i in idx.split('[').filter(|i| !i.is_empty()) {
        let i: usize = i.trim_end_matches(']').parse().unwrap();
        v = &v[i];
    }
    v.as_f64()
}

fn unescape(t: &str) -> String {
    t.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&amp;", "&")
}

/// Every `<span class="v" data-name=NAME>TEXT</span>` of a report.
fn named_numbers(html: &str) -> Vec<(String, String)> {
    html.split("<span class=\"v\" data-name=\"")
        .skip(1)
        .map(|piece| {
            let (name, rest) = piece.split_once("\">").unwrap();
            let text = rest.split_once("</span>").unwrap().0;
            (unescape(name), unescape(text))
        })
        .collect()
}

/// The report's numbers are the summary's: every named number equals the figure of that name
/// to the printed precision; no table cell holds a number that is not named; every verdict
/// sentence of the summary is in the report.
fn assert_report_matches_summary(html: &str, s: &Value) -> usize {
    let named = named_numbers(html);
    for (name, text) in &named {
        let shown: f64 = text
            .parse()
            .unwrap_or_else(|_| panic!("{name}: {text:?} is not a number"));
        match summary_number(s, name) {
            Some(want) => assert!(
                (shown - want).abs() <= 1e-5 * want.abs() + 1e-300,
                "{name}: the report prints {text}, summary.json has {want}"
            ),
            None => assert!(shown.is_nan(), "{name}: {text} vs null"),
        }
    }
    for cell in html.split("<td>").skip(1) {
        let cell = cell.split_once("</td>").unwrap().0;
        let mut bare = String::new();
        for (i, part) in cell.split("<span").enumerate() {
            bare += if i == 0 {
                part
            } else {
                part.split_once("</span>").map_or("", |x| x.1)
            };
        }
        assert!(
            !bare.chars().any(|c| c.is_ascii_digit()),
            "a table cell prints a number that has no name in summary.json: {cell}"
        );
    }
    let no_tags = {
        let mut out = String::new();
        let mut inside = false;
        for c in html.chars() {
            match c {
                '<' => inside = true,
                '>' => inside = false,
                c if !inside => out.push(c),
                _ => {}
            }
        }
        unescape(&out)
    };
    for v in s["verdicts"].as_array().unwrap() {
        let text = v["text"].as_str().unwrap();
        assert!(
            no_tags.contains(text),
            "the report lacks the verdict {text:?}"
        );
    }
    named.len()
}

#[test]
fn builtin_report_numbers_equal_the_summary_and_the_report_stays_small() {
    let d = Dir::new("agree");
    let out = d.0.join("out");
    let (code, stdout, stderr) = lab(&["--out", p(&out)]);
    assert_eq!(code, Some(0), "{stderr}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let s = summary(&out);
    let n = assert_report_matches_summary(&html, &s);
    assert!(n > 150, "only {n} named numbers in the report");
    // The ellipse's semi-axes are in the field unit, as in summary.json (32, 21 uT).
    let a = named_numbers(&html)
        .into_iter()
        .find(|(k, _)| k == "ellipse.a")
        .unwrap();
    assert!((a.1.parse::<f64>().unwrap() - 32.0).abs() < 0.2, "{a:?}");
    // One verdict per step that ran, each with its threshold.
    let ran = s["steps"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|x| x["status"] == "ran")
        .count();
    let verdicts = s["verdicts"].as_array().unwrap();
    assert_eq!(verdicts.len(), ran);
    for v in verdicts {
        let t = v["text"].as_str().unwrap();
        assert!(t.contains('<') || t.contains(">="), "no threshold in {t:?}");
    }
    // Under 3 MB: dense clouds as PNG, line figures as SVG.
    let size = std::fs::metadata(out.join("report.html")).unwrap().len();
    eprintln!("built-in report.html: {size} bytes");
    assert!(size < 3_000_000, "report.html is {size} bytes");
    assert!(html.matches("data:image/png;base64,").count() >= 4);
    assert!(html.matches("<svg").count() >= 6);
    // Warnings go to stderr only; the text on stdout has none.
    assert!(!stdout.contains("warning"), "{stdout}");
}

#[test]
fn least_squares_against_naive_checks_show_the_difference_and_margin() {
    let d = Dir::new("lsnaive");
    let out = d.0.join("out");
    let (code, _, stderr) = lab(&["--out", p(&out)]);
    assert_eq!(code, Some(0), "{stderr}");
    let s = summary(&out);
    let mut seen = 0;
    for prefix in ["tumble", "tumble_mag", "real", "real_mag"] {
        let c = s["checks"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == format!("{prefix}.ls_minus_naive.norm_after.rms_error"))
            .unwrap_or_else(|| panic!("no least-squares vs naive check for {prefix}"));
        let ls = num(&s, &format!("{prefix}.ls.norm_after.rms_error"));
        let nv = num(&s, &format!("{prefix}.naive.norm_after.rms_error"));
        let value = c["value"].as_f64().unwrap();
        assert!((value - (ls - nv)).abs() < 1e-12, "{c}");
        assert!(value < 0.0, "{c}");
        assert_eq!(c["limit"], 0.0);
        assert!((c["margin"].as_f64().unwrap() - (nv - ls)).abs() < 1e-12);
        assert!(c["truth"].is_null() && c["pass"] == true);
        let detail = c["detail"].as_str().unwrap();
        // The detail prints the figure to six significant digits: its first three decimals agree.
        assert!(detail.contains(&format!("{ls:.6}")[..5]), "{detail}");
        seen += 1;
    }
    assert_eq!(seen, 4);
}

#[test]
fn lab_allan_figure_labels_the_n_b_k_read_points_and_colours_axes() {
    let d = Dir::new("allanfig");
    let out = d.0.join("out");
    let (code, _, stderr) = lab(&["--out", p(&out)]);
    assert_eq!(code, Some(0), "{stderr}");
    let svg = std::fs::read_to_string(out.join("allan.svg")).unwrap();
    for sym in ["N (", "B (", "K ("] {
        assert!(
            svg.contains(&format!(">\n{sym}")),
            "the Allan figure lacks the {sym} label"
        );
    }
    // x red, y green, z blue.
    for c in ["#D62728", "#2CA02C", "#1F77B4"] {
        assert!(svg.to_uppercase().contains(c), "no {c} in allan.svg");
    }
}

/// A still gyro log at 50 Hz: `n` rows of the bias `b` (LSB) plus a zero-mean pattern.
fn still_log(b: [i64; 3], n: usize) -> String {
    let mut t = String::new();
    for i in 0..n {
        let w = [1, -1, 2, -2][i % 4];
        t += &format!("{},{},{}\n", b[0] + w, b[1] - w, b[2] + w);
    }
    t
}

/// A turn about axis `k` at 50 Hz: 1 s still, `secs` s at `rate` LSB, 1 s still, on the
/// bias `b` (LSB).
fn turn_log(b: [i64; 3], k: usize, rate: i64, secs: usize) -> String {
    let mut t = String::new();
    for i in 0..(100 + 50 * secs) {
        let mut v = b;
        if (50..50 + 50 * secs).contains(&i) {
            v[k] += rate;
        }
        t += &format!("{},{},{}\n", v[0], v[1], v[2]);
    }
    t
}

/// A scratch directory `name` with an empty `data` directory in it for a lab's logs.
fn data_dir(name: &str) -> (Dir, PathBuf) {
    let d = Dir::new(name);
    let data = d.0.join("data");
    std::fs::create_dir_all(&data).unwrap();
    (d, data)
}

/// Writes `data/lab.toml`: the MPU-9250 defaults (its profile, 50 Hz), then `steps`.
fn manifest(data: &Path, steps: &str) {
    let text = format!("[defaults]\nprofile = \"mpu9250\"\nrate = 50\n{steps}");
    std::fs::write(data.join("lab.toml"), text).unwrap();
}

/// The still log of (131, -262, 0) LSB = (1, -2, 0) deg/s the manifests' `[gyro_bias]` reads.
const STILL: [i64; 3] = [131, -262, 0];

#[test]
fn exit_status_and_passed_for_good_skipped_and_failing_manifests() {
    let (d, data) = data_dir("exit");
    std::fs::write(data.join("still.csv"), still_log(STILL, 600)).unwrap();
    // Good: every step it names runs; the others are skipped, which is not a failure.
    manifest(&data, "[gyro_bias]\nfile = \"still.csv\"\n");
    let out = d.0.join("out");
    let (code, _, err) = lab(&["--data", p(&data), "--out", p(&out)]);
    assert_eq!(code, Some(0), "{err}");
    let s = summary(&out);
    assert_eq!(s["passed"], true);
    assert_eq!(s["failed"].as_array().unwrap().len(), 0);
    assert_eq!(status(&s, "allan").0, "skipped");
    assert_eq!(status(&s, "tumble.mag").0, "skipped");
    // Data that cannot support a step: a 2-row still log is too short for a bias: exit 3.
    std::fs::write(data.join("short.csv"), "1,2,3\n1,2,3\n").unwrap();
    manifest(
        &data,
        "[gyro_bias]\nfile = \"still.csv\"\n[allan]\nfile = \"short.csv\"\n",
    );
    let (code, _, err) = lab(&["--data", p(&data), "--out", p(&out)]);
    assert_eq!(code, Some(3), "{err}");
    let s = summary(&out);
    assert_eq!(s["passed"], false);
    assert_eq!(s["failed"][0], "allan");
    assert_eq!(status(&s, "gyro_bias").0, "ran");
    assert!(
        err.contains("allan") && err.contains("did not pass"),
        "{err}"
    );
    // A misspelt key in [defaults]: every step fails (its profile would be lost): exit 2.
    std::fs::write(
        data.join("lab.toml"),
        "[defaults]\nprofle = \"mpu9250\"\nrate = 50\n[gyro_bias]\nfile = \"still.csv\"\n",
    )
    .unwrap();
    let (code, _, err) = lab(&["--data", p(&data), "--out", p(&out)]);
    assert_eq!(code, Some(2), "{err}");
    let s = summary(&out);
    let (st, msg) = status(&s, "gyro_bias");
    assert_eq!(st, "failed");
    assert!(
        msg.contains("[defaults]") && msg.contains("`profle`") && msg.contains("`profile`"),
        "{msg}"
    );
    assert!(s["values"].get("gyro.bias.x").is_none());
    // No manifest at all: exit 2, saying to run --init.
    std::fs::remove_file(data.join("lab.toml")).unwrap();
    let (code, _, err) = lab(&["--data", p(&data), "--out", p(&out)]);
    assert_eq!(code, Some(2));
    assert!(err.contains("--init"), "{err}");
}

#[test]
fn a_bad_value_in_one_sensor_table_fails_only_that_sensor() {
    let (d, data) = data_dir("onetable");
    std::fs::write(data.join("still.csv"), still_log(STILL, 600)).unwrap();
    manifest(
        &data,
        "[gyro_bias]\nfile = \"still.csv\"\n\
         [tumble.accel]\nfile = \"missing.csv\"\n[tumble.mag]\nfile = \"m.csv\"\nfield = \"atuo\"\n",
    );
    let out = d.0.join("out");
    let (code, _, err) = lab(&["--data", p(&data), "--out", p(&out)]);
    assert_eq!(code, Some(2), "{err}");
    let s = summary(&out);
    let (st, msg) = status(&s, "tumble.mag");
    assert_eq!(st, "failed");
    assert!(
        msg.contains("[tumble.mag]") && msg.contains("`field`") && msg.contains("\"auto\""),
        "{msg}"
    );
    assert!(!msg.contains("untagged"), "{msg}");
    // tumble.accel is judged on its own: it ran and failed on its own missing file.
    let (st, msg) = status(&s, "tumble.accel");
    assert_eq!(st, "failed");
    assert!(msg.contains("missing.csv"), "{msg}");
    assert_eq!(status(&s, "gyro_bias").0, "ran");
}

#[test]
fn turns_with_a_negative_angle_and_their_own_bias_and_step_warnings_reach_the_summary() {
    let (d, data) = data_dir("turns");
    // The turns' bias (262, 131, -131 LSB) differs from [gyro_bias]'s (0, 0, 0): with the
    // wrong bias the 4 s turns would integrate 8 deg of error per axis.
    let b = [262, 131, -131];
    std::fs::write(data.join("still.csv"), still_log([0, 0, 0], 600)).unwrap();
    std::fs::write(data.join("turn_still.csv"), still_log(b, 600)).unwrap();
    // -90 deg about z: -22.5 deg/s (-2947.5 LSB, written -2948) for 4 s.
    std::fs::write(data.join("turn_z.csv"), turn_log(b, 2, -2948, 4)).unwrap();
    // +90 deg about x read with `angle = -90`... not here: x turns -120 deg, so the
    // factor is 0.75 and the lab warns (more than 10 % from 1).
    std::fs::write(data.join("turn_x.csv"), turn_log(b, 0, -3930, 4)).unwrap();
    manifest(
        &data,
        "[gyro_bias]\nfile = \"still.csv\"\n\
         [gyro_turns]\nangle = -90\nz = \"turn_z.csv\"\nx = \"turn_x.csv\"\nbias_from = \"turn_still.csv\"\n",
    );
    let out = d.0.join("out");
    let (code, stdout, err) = lab(&["--data", p(&data), "--out", p(&out)]);
    assert_eq!(code, Some(0), "{err}");
    let s = summary(&out);
    assert_eq!(
        status(&s, "gyro_turns").0,
        "ran",
        "{}",
        status(&s, "gyro_turns").1
    );
    let expect = |rate_lsb: f64| -90.0 / (rate_lsb / 131.0 * 4.0);
    let z = num(&s, "gyro.turns.z.scale_factor");
    assert!((z - expect(-2948.0)).abs() < 0.005, "z scale factor {z}");
    let x = num(&s, "gyro.turns.x.scale_factor");
    assert!((x - expect(-3930.0)).abs() < 0.005, "x scale factor {x}");
    assert!((num(&s, "gyro.turns.bias.x") - 2.0).abs() < 1e-9);
    // The > 10 % warning: on stderr, in the step's warnings, in summary.json and the report,
    // not on stdout.
    let st = s["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["step"] == "gyro_turns")
        .unwrap();
    let w = st["warnings"].as_array().unwrap();
    assert!(
        w.iter()
            .any(|w| w.as_str().unwrap().contains("more than 10% from 1")),
        "{st}"
    );
    assert!(s["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().starts_with("gyro_turns: axis x")));
    assert!(err.contains("more than 10% from 1"), "{err}");
    assert!(!stdout.contains("more than 10%"), "{stdout}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("more than 10% from 1"));
    assert_report_matches_summary(&html, &s);
}

#[test]
fn ellipse_method_defaults_to_the_ellipse_commands() {
    let (d, data) = data_dir("ellmethod");
    // An axis-aligned ellipse: centre (3, -2), semi-axes 5 and 2.
    let mut pts = String::from("x,y\n");
    for i in 0..360 {
        let t = f64::from(i).to_radians();
        pts += &format!("{},{}\n", 3.0 + 5.0 * t.cos(), -2.0 + 2.0 * t.sin());
    }
    std::fs::write(data.join("e.csv"), pts).unwrap();
    for (method, name) in [("", "lab"), ("method = \"general\"\n", "general")] {
        std::fs::write(
            data.join("lab.toml"),
            format!("[ellipse]\nfile = \"e.csv\"\nx = \"x\"\ny = \"y\"\nradius = 1\n{method}"),
        )
        .unwrap();
        let out = d.0.join(format!("out-{name}"));
        let (code, _, err) = lab(&["--data", p(&data), "--out", p(&out)]);
        assert_eq!(code, Some(0), "{err}");
        let s = summary(&out);
        assert_eq!(s["values"]["ellipse.method"], name);
        assert!((num(&s, "ellipse.x0") - 3.0).abs() < 1e-6);
        assert!((num(&s, "ellipse.y0") + 2.0).abs() < 1e-6);
    }
}

#[test]
fn out_never_keeps_an_earlier_runs_files() {
    let d = Dir::new("swap");
    let out = d.0.join("out");
    let (code, _, err) = lab(&["--quiet", "--out", p(&out)]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.join("tumble_accel.png").is_file());
    // A run with fewer outputs into the same directory: nothing of the first run remains.
    let data = d.0.join("data");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::write(data.join("still.csv"), still_log(STILL, 600)).unwrap();
    manifest(&data, "[gyro_bias]\nfile = \"still.csv\"\n");
    let (code, _, err) = lab(&["--data", p(&data), "--out", p(&out)]);
    assert_eq!(code, Some(0), "{err}");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, [".imucal-lab", "report.html", "summary.json"]);
    // No staging directory is left beside it.
    let left: Vec<_> = std::fs::read_dir(&d.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // A user's file in the output: refused without --force; with it, the user's file stays
    // and the earlier run's files go.
    let (code, _, _) = lab(&["--quiet", "--out", p(&out)]);
    assert_eq!(code, Some(0));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let (code, _, err) = lab(&["--data", p(&data), "--out", p(&out)]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("notes.txt") && err.contains("--force"),
        "{err}"
    );
    assert!(
        out.join("tumble_accel.png").is_file(),
        "a refused run must not touch --out"
    );
    let (code, _, err) = lab(&["--data", p(&data), "--out", p(&out), "--force"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(!out.join("tumble_accel.png").exists());
    assert!(out.join("report.html").is_file());
}

#[test]
fn init_guesses_a_manifest_for_the_mpu9250_logs_whose_run_passes() {
    let Some(first) = mpu("GYRO_DATA.csv") else {
        return;
    };
    let src = first.parent().unwrap();
    let (d, data) = data_dir("init");
    for e in std::fs::read_dir(src).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), data.join(e.file_name())).unwrap();
    }
    let (code, stdout, err) = lab(&["--init", p(&data)]);
    assert_eq!(code, Some(0), "{err}");
    let text = std::fs::read_to_string(data.join("lab.toml")).unwrap();
    assert_eq!(stdout.trim_end(), text.trim_end());
    for want in [
        "profile = \"mpu9250\"",
        "rate = 50   # Hz: 180001 rows in 1 hr (GYRO_1HR.csv's name)",
        "[gyro_bias]\nfile = \"GYRO_DATA.csv\"",
        "[gyro_drift]\nfile = \"GYRO_1HR.csv\"",
        "[allan]\nfile = \"GYRO_1HR.csv\"",
        "x = \"part6_gyroX90.csv\"",
        "z = \"part6_gyroZ90.csv\"",
        "bias_from = \"part6_rawgyro.csv\"",
        "[tumble.accel]\nfile = \"part8_tumble_accel_3min.csv\"",
        "[tumble.mag]\nfile = \"part8_tumble_mag_2min.csv\"",
    ] {
        assert!(text.contains(want), "lab.toml lacks {want:?}:\n{text}");
    }
    // An existing manifest is kept unless --force.
    let (code, _, err) = lab(&["--init", p(&data)]);
    assert_eq!(code, Some(2));
    assert!(err.contains("--force"), "{err}");
    let out = d.0.join("out");
    let (code, _, err) = lab(&["--data", p(&data), "--out", p(&out)]);
    assert_eq!(code, Some(0), "{err}");
    let s = summary(&out);
    assert_eq!(s["passed"], true);
    assert_ran(
        &s,
        &[
            "gyro_bias",
            "gyro_drift",
            "gyro_turns",
            "tumble.accel",
            "tumble.mag",
            "allan",
        ],
    );
    assert!(s["files_outside_dir"].as_array().unwrap().is_empty());
}

#[test]
fn files_outside_the_data_directory_are_listed_and_never_quoted() {
    let (d, data) = data_dir("outside");
    let elsewhere = d.0.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::write(elsewhere.join("still.csv"), still_log(STILL, 600)).unwrap();
    std::fs::write(elsewhere.join("secret.txt"), "root:x:0:0:TOPSECRET\nmore\n").unwrap();
    manifest(
        &data,
        "[gyro_bias]\nfile = \"../elsewhere/still.csv\"\n\
         [allan]\nfile = \"../elsewhere/secret.txt\"\n",
    );
    let out = d.0.join("out");
    let (code, _, err) = lab(&["--data", p(&data), "--out", p(&out)]);
    assert_eq!(code, Some(2), "{err}");
    let s = summary(&out);
    assert_eq!(status(&s, "gyro_bias").0, "ran");
    let listed: Vec<&str> = s["files_outside_dir"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(listed.len(), 2, "{listed:?}");
    assert!(listed.iter().any(|f| f.ends_with("secret.txt")));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let json = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(html.contains("Files outside the data directory") && html.contains("secret.txt"));
    for text in [&html, &json] {
        assert!(
            !text.contains("TOPSECRET"),
            "the report quotes a foreign file"
        );
    }
    let (st, msg) = status(&s, "allan");
    assert_eq!(st, "failed");
    assert!(
        msg.contains("secret.txt") && msg.contains("outside"),
        "{msg}"
    );
}

/// `--timings` lists every step and every figure file with its wall time on stderr, and
/// changes nothing else: the same files, the same summary and text on stdout.
#[test]
fn timings_list_every_step_and_figure_file_on_stderr_only() {
    let d = Dir::new("timings");
    let (plain, timed) = (d.0.join("plain"), d.0.join("timed"));
    let (code, out_plain, err_plain) = lab(&["--out", p(&plain)]);
    assert_eq!(code, Some(0), "{err_plain}");
    let (code, out_timed, err) = lab(&["--timings", "--out", p(&timed)]);
    assert_eq!(code, Some(0), "{err}");
    assert!(!err_plain.contains("timings"), "{err_plain}");
    assert_eq!(
        out_timed.replace(p(&timed), "OUT"),
        out_plain.replace(p(&plain), "OUT")
    );
    assert_eq!(
        std::fs::read(timed.join("summary.json")).unwrap(),
        std::fs::read(plain.join("summary.json")).unwrap()
    );
    let ms = |line: &str| -> f64 {
        let v = line.trim_end().strip_suffix(" ms").expect("a time in ms");
        v.rsplit(' ').next().unwrap().parse().expect("a number")
    };
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines[0], "timings (wall):", "{err}");
    let s = summary(&timed);
    for step in s["steps"].as_array().unwrap() {
        let name = step["step"].as_str().unwrap();
        let line = lines
            .iter()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no line for step {name}: {err}"));
        assert!(ms(line) >= 0.0);
    }
    for ext in ["png", "svg"] {
        for stem in ["ellipse", "tumble_accel", "gyro_drift", "allan"] {
            let f = format!("{stem}.{ext}");
            assert!(
                lines
                    .iter()
                    .any(|l| l.split_whitespace().next() == Some(f.as_str())),
                "no line for {f}: {err}"
            );
        }
    }
    let total = lines.last().unwrap();
    assert!(total.trim_start().starts_with("total"), "{err}");
    let steps = lines
        .iter()
        .find(|l| l.trim_start().starts_with("steps"))
        .unwrap();
    assert!(ms(total) >= ms(steps), "{err}");
}
