//! The `imucal` binary against a hostile user: each test is one case of issue 13 and checks
//! the exit code, the key words of the message, that no file of the user's was lost or
//! changed, and that no temporary file was left behind. Size caps are checked to fail fast
//! (the cap is tested before anything is allocated, so the process ends at once with a small
//! footprint instead of aborting on an allocation failure or growing without bound).

use std::path::{Path, PathBuf};
use std::process::Output;
#[cfg(unix)]
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{imucal, p, Dir};

/// Exit code, stderr containing every word of `words`, no panic.
fn expect(out: &Output, code: i32, words: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for w in words {
        assert!(err.contains(w), "expected {w:?} in: {err}");
    }
    err
}

/// The names in `dir`, sorted: what a test checks for leftovers.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Runs `imucal` and returns its output and wall time.
fn timed(args: &[&str]) -> (Output, Duration) {
    let t = Instant::now();
    let out = imucal(args);
    (out, t.elapsed())
}

/// A valid calibration file (identity, raw counts in, `g` out) with `edit` applied to its JSON.
fn cal_json(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v = serde_json::json!({
        "schema": "imucal-calibration",
        "version": 1,
        "sensor": "accel",
        "input_unit": "LSB",
        "input_scale": 6.103515625e-5,
        "output_unit": "g",
        "model": "full",
        "method": "ml",
        "matrix": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        "offset": [0.0, 0.0, 0.0],
        "field": 1.0
    });
    edit(&mut v);
    serde_json::to_string_pretty(&v).unwrap()
}

/// A small log of raw accelerometer counts around a sphere of 16384.
fn log_text(rows: usize) -> String {
    let mut s = String::from("ax,ay,az\n");
    for i in 0..rows {
        let a = i as f64 * 0.7;
        let b = (i as f64 * 0.13).sin() * 1.5;
        let v = [a.cos() * b.cos(), a.sin() * b.cos(), b.sin()].map(|x| (x * 16384.0).round());
        s += &format!("{},{},{}\n", v[0], v[1], v[2]);
    }
    s
}

/// A scratch directory `name` holding the default `cal.json` and a 50-row `log.csv`.
fn cal_and_log(name: &str) -> (Dir, PathBuf, PathBuf) {
    let d = Dir::new(name);
    let cal = d.file("cal.json", &cal_json(|_| {}));
    let log = d.file("log.csv", &log_text(50));
    (d, cal, log)
}

// ---- data loss --------------------------------------------------------------------------

#[cfg(unix)]
#[test]
fn output_onto_a_device_writes_into_it_and_keeps_it() {
    use std::os::unix::fs::FileTypeExt;
    let (d, cal, log) = cal_and_log("device");
    let out = imucal(&["apply", "--cal", p(&cal), p(&log), "-o", "/dev/null"]);
    expect(&out, 0, &[]);
    assert!(std::fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device());
    if Path::new("/dev/full").exists() {
        let out = imucal(&["apply", "--cal", p(&cal), p(&log), "-o", "/dev/full"]);
        expect(&out, 1, &["/dev/full", "space"]);
        assert!(std::fs::metadata("/dev/full")
            .unwrap()
            .file_type()
            .is_char_device());
    }
    assert_eq!(names(&d.0), ["cal.json", "log.csv"]);
}

#[cfg(unix)]
#[test]
fn output_onto_a_fifo_streams_into_it() {
    use std::io::Read;
    use std::os::unix::fs::FileTypeExt;
    let d = Dir::new("fifo");
    let fifo = d.path("pipe");
    let st = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(st.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut s = String::new();
            std::fs::File::open(fifo)
                .unwrap()
                .read_to_string(&mut s)
                .unwrap();
            s
        })
    };
    let out = imucal(&["sim", "tumble", "-n", "20", "-o", p(&fifo)]);
    expect(&out, 0, &[]);
    let text = reader.join().unwrap();
    assert_eq!(text.lines().count(), 21, "{text}");
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    assert_eq!(names(&d.0), ["pipe"]);
}

#[cfg(unix)]
#[test]
fn sim_device_link_never_replaces_a_users_file() {
    let d = Dir::new("link");
    let file = d.file("mine.txt", "precious\n");
    let out = imucal(&["sim", "device", "--samples", "1", "--link", p(&file)]);
    expect(&out, 2, &["--link", "exists", "is a file"]);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "precious\n");
    let sub = d.path("dir");
    std::fs::create_dir(&sub).unwrap();
    let out = imucal(&["sim", "device", "--samples", "1", "--link", p(&sub)]);
    expect(&out, 2, &["is a directory"]);
    let other = d.path("other-link");
    std::os::unix::fs::symlink(&file, &other).unwrap();
    let out = imucal(&["sim", "device", "--samples", "1", "--link", p(&other)]);
    expect(&out, 2, &["symbolic link to", "mine.txt"]);
    assert_eq!(std::fs::read_link(&other).unwrap(), file);
    assert_eq!(names(&d.0), ["dir", "mine.txt", "other-link"]);
}

// ---- bounded time and memory ----------------------------------------------------------------

#[test]
fn simulator_sizes_are_capped_before_allocating() {
    let d = Dir::new("caps");
    let o = d.path("o.csv");
    let cases: [&[&str]; 5] = [
        &["sim", "tumble", "-n", "1000000000000", "-o", p(&o)],
        &["sim", "tumble", "-n", "100000000", "-o", p(&o)],
        &[
            "sim",
            "six-position",
            "--samples",
            "1000000000000",
            "-o",
            p(&o),
        ],
        &["sim", "turns", "--turns", "1000000000000", "-o", p(&o)],
        &["sim", "gyro", "--duration", "1e12", "-o", p(&o)],
    ];
    for args in cases {
        let (out, took) = timed(args);
        expect(&out, 2, &["more than the simulator makes", "rows"]);
        // Refused before allocating: at once, not after the minutes (or the abort) building
        // the data would take.
        assert!(took < Duration::from_secs(20), "{args:?} took {took:?}");
    }
    let out = imucal(&["sim", "turns", "--angle", "1e300", "-o", p(&o)]);
    expect(&out, 2, &["more than the simulator makes"]);
    assert!(names(&d.0).is_empty());
}

/// The caps hold memory down, not only time: under a 512 MiB address-space limit every capped
/// request still ends with the cap's message (an allocation of its size would abort instead).
#[cfg(unix)]
#[test]
fn size_caps_hold_under_a_memory_limit() {
    let d = Dir::new("caps-mem");
    let o = d.path("o.csv");
    let cases = [
        "sim tumble -n 1000000000000",
        "sim tumble -n 100000000",
        "sim six-position --samples 1000000000000",
        "sim turns --turns 1000000000000",
        "sim gyro --duration 1e12",
    ];
    for case in cases {
        let script = format!("ulimit -v 524288 && exec \"$0\" {case} -o \"$1\"");
        let out = Command::new("sh")
            .args(["-c", &script, crate::common::BIN, p(&o)])
            .output()
            .unwrap();
        expect(&out, 2, &["more than the simulator makes"]);
    }
    assert!(names(&d.0).is_empty());
}

#[test]
fn allan_log_taus_are_capped_at_the_distinct_taus() {
    let d = Dir::new("taus");
    let mut s = String::new();
    for i in 0..4000 {
        s += &format!("{}\n", ((i * 7919) % 101) as f64 - 50.0);
    }
    let log = d.file("still.csv", &s);
    let (out, took) = timed(&[
        "allan",
        p(&log),
        "--rate",
        "100",
        "--taus",
        "log:10000000000000",
        "--json",
    ]);
    expect(&out, 0, &[]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let m = v["m"].as_array().unwrap();
    // Every m from 1 to (N - 1) / 4 once: the distinct taus, not 1e13 entries.
    assert_eq!(m.len(), 4000 / 4 - 1 + 1, "{}", m.len());
    assert!(m.windows(2).all(|w| w[0].as_u64() < w[1].as_u64()));
    assert!(took < Duration::from_secs(60), "{took:?}");
}

#[test]
fn ellipse_course_iterations_are_capped() {
    let d = Dir::new("iter");
    let mut s = String::from("x,y\n");
    for i in 0..100 {
        let a = i as f64 * std::f64::consts::TAU / 100.0;
        s += &format!("{},{}\n", 2.0 * a.cos(), a.sin());
    }
    let f = d.file("e.csv", &s);
    let out = imucal(&[
        "ellipse",
        p(&f),
        "--method",
        "course",
        "--iterations",
        "4000000000",
    ]);
    expect(&out, 2, &["--iterations 4000000000", "1 to 100000"]);
    // Within the cap it stops at its fixed point, long before the iterations asked for.
    let out = imucal(&[
        "ellipse",
        p(&f),
        "--method",
        "course",
        "--iterations",
        "100000",
        "--json",
    ]);
    expect(&out, 0, &[]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["iterations"].as_u64().unwrap() < 100_000, "{v}");
}

#[cfg(unix)]
#[test]
fn calibration_truth_and_manifest_files_are_capped_and_must_be_files() {
    let d = Dir::new("small");
    let log = d.file("log.csv", &log_text(20));
    let (out, took) = timed(&["apply", "--cal", "/dev/zero", p(&log)]);
    expect(&out, 2, &["/dev/zero", "device, FIFO or socket"]);
    assert!(took < Duration::from_secs(10), "{took:?}");
    let big = d.path("big.json");
    std::fs::write(&big, vec![b' '; 5 << 20]).unwrap();
    let out = imucal(&["apply", "--cal", p(&big), p(&log)]);
    expect(
        &out,
        2,
        &["big.json", "more than a calibration file can be"],
    );
    let out = imucal(&["compare", "/dev/zero", p(&big)]);
    expect(&out, 2, &["/dev/zero", "device"]);
    let data = d.path("data");
    std::fs::create_dir(&data).unwrap();
    std::fs::write(data.join("lab.toml"), vec![b'#'; 5 << 20]).unwrap();
    let out = imucal(&["lab", "--data", p(&data), "--out", p(&d.path("out"))]);
    expect(&out, 2, &["lab.toml", "more than a lab manifest"]);
    assert_eq!(std::fs::metadata(&big).unwrap().len(), 5 << 20);
}

/// Starts `imucal apply` writing a few million rows to `dir/out.csv` and returns it once its
/// temporary file exists.
#[cfg(unix)]
fn apply_in_progress(d: &Dir) -> std::process::Child {
    let cal = d.file("cal.json", &cal_json(|_| {}));
    let log = d.path("big.csv");
    std::fs::write(&log, "1,2,3\n4,5,6\n".repeat(1_500_000)).unwrap();
    let child = crate::common::command()
        .args([
            "apply",
            "--cal",
            p(&cal),
            p(&log),
            "-o",
            p(&d.path("out.csv")),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while !names(&d.0).iter().any(|n| n.ends_with(".tmp")) {
        assert!(t.elapsed() < Duration::from_secs(60), "no temporary file");
        std::thread::sleep(Duration::from_millis(1));
    }
    child
}

#[cfg(unix)]
#[test]
fn temporary_files_are_removed_on_sigint_and_sigterm() {
    use std::os::unix::process::ExitStatusExt;
    for (sig, num) in [("-INT", 2), ("-TERM", 15)] {
        let d = Dir::new(&format!("signal{num}"));
        let mut child = apply_in_progress(&d);
        let st = Command::new("kill")
            .args([sig, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
        let status = child.wait().unwrap();
        assert!(!status.success(), "the write finished before the signal");
        assert_eq!(status.signal(), Some(num), "{status:?}");
        assert_eq!(names(&d.0), ["big.csv", "cal.json"], "signal {sig}");
    }
}

#[cfg(target_os = "linux")]
#[test]
fn temporary_files_are_removed_when_the_disk_is_full() {
    // A file-size limit makes writes fail as a full disk does (EFBIG, with SIGXFSZ ignored).
    let d = Dir::new("full");
    let out_path = d.path("out.csv");
    let script = format!(
        "trap '' XFSZ; ulimit -f 64; exec '{}' sim tumble -n 200000 -o '{}'",
        crate::common::BIN,
        p(&out_path)
    );
    let out = Command::new("sh").args(["-c", &script]).output().unwrap();
    expect(&out, 1, &["out.csv"]);
    assert!(names(&d.0).is_empty(), "{:?}", names(&d.0));
}

#[test]
fn output_into_a_directory_or_a_missing_one_is_refused_by_name() {
    let d = Dir::new("outdir");
    let sub = d.path("sub");
    std::fs::create_dir(&sub).unwrap();
    let out = imucal(&["sim", "tumble", "-n", "10", "-o", p(&sub)]);
    expect(&out, 2, &["is a directory"]);
    let missing = d.path("nowhere").join("a.csv");
    let out = imucal(&["sim", "tumble", "-n", "10", "-o", p(&missing)]);
    let err = expect(&out, 2, &["nowhere", "does not exist"]);
    assert!(!err.contains(".tmp"), "{err}");
    assert_eq!(names(&d.0), ["sub"]);
    assert!(names(&sub).is_empty());
}

// ---- nonsense in, error out ---------------------------------------------------------------

#[test]
fn calibration_files_with_absurd_values_are_refused_by_field() {
    use serde_json::json;
    let d = Dir::new("calbad");
    let log = d.file("log.csv", &log_text(30));
    let cases: Vec<(&str, serde_json::Value, &str)> = vec![
        (
            "matrix",
            json!([[1e300, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
            "matrix[0][0]",
        ),
        ("offset", json!([0.0, 1e300, 0.0]), "offset[1]"),
        ("input_scale", json!(0.0), "input_scale"),
        ("input_scale", json!(-1.0), "input_scale"),
        ("field", json!(0.0), "field"),
        ("field", json!(-9.81), "field"),
        (
            "matrix",
            json!([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
            "reflection",
        ),
        (
            "matrix",
            json!([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]),
            "not positive definite",
        ),
        (
            "matrix",
            json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1e-9]]),
            "nearly singular",
        ),
    ];
    let good = d.file("good.json", &cal_json(|_| {}));
    for (key, value, word) in cases {
        let cal = d.file("bad.json", &cal_json(|v| v[key] = value.clone()));
        let o = d.path("out.csv");
        let out = imucal(&["apply", "--cal", p(&cal), p(&log), "-o", p(&o)]);
        expect(&out, 2, &["bad.json", word]);
        let out = imucal(&["apply", "--cal", p(&cal), p(&log)]);
        expect(&out, 2, &[word]);
        assert!(out.stdout.is_empty(), "apply printed numbers");
        let out = imucal(&["compare", p(&good), p(&cal)]);
        expect(&out, 2, &[word]);
        assert!(!String::from_utf8_lossy(&out.stdout).contains("NaN"));
        assert!(!o.exists());
    }
}

#[test]
fn apply_never_prints_non_finite_values() {
    let d = Dir::new("finite-apply");
    let cal = d.file("cal.json", &cal_json(|v| v["input_scale"] = 1e6.into()));
    // 1e303 is beyond the reader's range: skipped, with the reason. The largest value it
    // accepts (1e100), at the largest input scale (1e6), gives a finite sample and norm.
    let log = d.file("log.csv", "1,2,3\n1e303,0,0\n1e100,1e100,-1e100\n");
    let out = imucal(&["apply", "--cal", p(&cal), p(&log)]);
    let err = expect(&out, 0, &["line 2", "out of range"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), 3, "{text}");
    for word in ["inf", "NaN", "nan"] {
        assert!(!text.contains(word) && !err.contains(word), "{text}{err}");
    }
}

#[test]
fn ellipse_on_a_short_arc_is_refused() {
    let d = Dir::new("arc");
    let mut s = String::from("x,y\n");
    let mut r = crate::common::Lcg(7);
    for i in 0..400 {
        let noise = (r.uniform() - 0.5) * 0.04;
        let a = (-23.0 + 46.0 * i as f64 / 399.0f64).to_radians();
        s += &format!(
            "{},{}\n",
            3.0 + 2.0 * a.cos() + noise,
            -1.0 + a.sin() - noise
        );
    }
    let f = d.file("arc.csv", &s);
    for method in ["lab", "general"] {
        let out = imucal(&["ellipse", p(&f), "--method", method]);
        expect(&out, 3, &["cover only", "degrees", "full circle"]);
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn absurd_sample_rates_are_refused() {
    let d = Dir::new("rates");
    let log = d.file("still.csv", &"1\n2\n3\n".repeat(100));
    for r in ["1e-300", "1e300", "0", "-5", "NaN"] {
        let out = imucal(&["allan", p(&log), &format!("--rate={r}")]);
        let err = expect(&out, 2, &["--rate"]);
        assert!(
            err.contains("sample rate") || err.contains("positive"),
            "{err}"
        );
        assert!(!String::from_utf8_lossy(&out.stdout).contains("NaN"));
    }
    let t = d.file(
        "t.csv",
        "0,1\n1e-300,2\n2e-300,3\n3e-300,4\n4e-300,5\n5e-300,6\n",
    );
    let out = imucal(&["allan", p(&t), "--time-column", "1", "--columns", "2"]);
    expect(&out, 2, &["sample interval"]);
}

#[test]
fn record_refuses_to_record_nothing_or_into_the_port() {
    let d = Dir::new("record");
    let port = d.file("port", "");
    let o = d.path("o.csv");
    let out = imucal(&["record", "--port", p(&port), "-o", p(&o), "--samples", "0"]);
    expect(&out, 2, &["--samples 0", "nothing"]);
    let out = imucal(&["record", "--port", p(&port), "-o", p(&o), "--duration", "0"]);
    expect(&out, 2, &["--duration 0", "nothing"]);
    let out = imucal(&["record", "--port", p(&port), "-o", p(&port), "--force"]);
    expect(&out, 2, &["the port itself"]);
    assert_eq!(names(&d.0), ["port"]);
}

#[test]
fn two_outputs_naming_one_file_are_refused() {
    let d = Dir::new("collide");
    let log = d.file("log.csv", &log_text(400));
    let x = d.path("x.svg");
    let out = imucal(&[
        "fit",
        p(&log),
        "--sensor",
        "accel",
        "-o",
        p(&x),
        "--plot",
        p(&x),
    ]);
    expect(&out, 2, &["-o and --plot both name", "x.svg"]);
    let a = d.path("a.csv");
    let a2 = d.0.join(".").join("a.csv");
    let out = imucal(&["sim", "tumble", "-n", "10", "-o", p(&a), "--truth", p(&a2)]);
    expect(&out, 2, &["-o and --truth both name"]);
    let out = imucal(&[
        "sim",
        "six-position",
        "-o",
        p(&d.path("six")),
        "--truth",
        p(&d.path("six/accel_x_plus.csv")),
    ]);
    expect(&out, 2, &["both name", "accel_x_plus.csv"]);
    assert_eq!(names(&d.0), ["log.csv", "six"]);
}

#[cfg(unix)]
#[test]
fn a_replaced_file_keeps_its_permission_bits() {
    use std::os::unix::fs::PermissionsExt;
    let d = Dir::new("mode");
    let log = d.file("log.csv", &log_text(400));
    let cal = d.file("cal.json", "old\n");
    std::fs::set_permissions(&cal, std::fs::Permissions::from_mode(0o600)).unwrap();
    let out = imucal(&["fit", p(&log), "--sensor", "accel", "-o", p(&cal)]);
    expect(&out, 0, &[]);
    let mode = std::fs::metadata(&cal).unwrap().permissions().mode();
    assert_eq!(mode & 0o777, 0o600);
    assert!(std::fs::read_to_string(&cal)
        .unwrap()
        .contains("imucal-calibration"));
    assert_eq!(names(&d.0), ["cal.json", "log.csv"]);
}

#[cfg(unix)]
#[test]
fn a_closed_or_broken_stdout_is_exit_1() {
    let (_dir, cal, log) = cal_and_log("stdout");
    let script = format!(
        "exec '{}' apply --cal '{}' '{}' >&-",
        crate::common::BIN,
        p(&cal),
        p(&log)
    );
    let out = Command::new("sh").args(["-c", &script]).output().unwrap();
    expect(&out, 1, &["standard output", "closed"]);
    // Redirected to /dev/null by the shell is not closed: the user asked to discard it.
    let script = script.replace(">&-", ">/dev/null");
    let out = Command::new("sh").args(["-c", &script]).output().unwrap();
    expect(&out, 0, &[]);
    // So is a `/dev/null` opened read-write, as Python's `subprocess.DEVNULL` gives it (the
    // same file the runtime puts on a closed descriptor).
    let null = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open("/dev/null")
        .unwrap();
    let out = crate::common::command()
        .args(["apply", "--cal", p(&cal), p(&log)])
        .stdout(Stdio::from(null))
        .output()
        .unwrap();
    expect(&out, 0, &[]);
    // A reader that goes away: exit 1, without a message.
    let mut child = crate::common::command()
        .args(["sim", "tumble", "-n", "200000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = expect(&out, 1, &[]);
    assert!(!err.contains("error"), "{err}");
}

#[test]
fn dropped_rows_are_a_warning_even_under_quiet() {
    let d = Dir::new("quiet");
    let mut text = log_text(400);
    text += &"NaN,NaN,NaN\n".repeat(40);
    let log = d.file("log.csv", &text);
    let out = imucal(&["-q", "fit", p(&log), "--sensor", "accel"]);
    expect(&out, 0, &["warning:", "skipped 40 lines"]);
    let zeros = d.file(
        "zeros.csv",
        &format!("ax,ay,az\n0,0,0\n0,0,0\n{}", &log_text(400)[9..]),
    );
    let out = imucal(&["-q", "inspect", p(&zeros)]);
    expect(&out, 0, &["warning:", "dropped 2 leading all-zero"]);
}

#[test]
fn duplicate_columns_are_named_as_such() {
    let d = Dir::new("dup");
    let log = d.file("log.csv", &log_text(400));
    let out = imucal(&["fit", p(&log), "--sensor", "accel", "--columns", "1,1,1"]);
    let err = expect(&out, 2, &["column 1", "twice", "--columns"]);
    assert!(!err.contains("line"), "{err}");
    let out = imucal(&["fit", p(&log), "--sensor", "accel", "--columns", "ax,ay,1"]);
    expect(&out, 2, &["twice"]);
}

#[cfg(unix)]
#[test]
fn sim_device_rate_zero_says_what_is_accepted() {
    let out = imucal(&["sim", "device", "--rate", "0", "--samples", "1"]);
    let err = expect(&out, 2, &["--rate 0", "more than 0"]);
    assert!(!err.contains("between 0"), "{err}");
}

#[test]
fn causes_do_not_repeat_the_error() {
    let d = Dir::new("causes");
    let f = d.file("not-a-dir", "x");
    let runs: [Vec<PathBuf>; 2] = [vec![f.join("a.csv")], vec![d.path("missing/dir/a.csv")]];
    for r in &runs {
        let out = imucal(&["sim", "tumble", "-n", "5", "-o", p(&r[0])]);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_ne!(out.status.code(), Some(0), "{err}");
        let first = err.lines().next().unwrap().trim_start_matches("error: ");
        for line in err.lines().filter(|l| l.contains("caused by:")) {
            let cause = line.trim().trim_start_matches("caused by: ");
            assert!(!first.contains(cause), "repeated: {err}");
        }
    }
}

#[test]
fn a_missing_input_file_is_exit_2() {
    for args in [
        vec!["inspect", "/nonexistent/imucal.csv"],
        vec!["fit", "/nonexistent/imucal.csv", "--sensor", "accel"],
        vec!["apply", "--cal", "/nonexistent/cal.json", "x.csv"],
        vec!["compare", "/nonexistent/a.json", "/nonexistent/b.json"],
    ] {
        let out = imucal(&args);
        expect(&out, 2, &["/nonexistent/", "cannot read it"]);
    }
}

// Issue 33: wrong answers and codes

/// 1600 samples on a sphere of radius 48 around (10, -5, 3), printed to 17 digits: no noise.
fn noise_free_sphere() -> String {
    let mut s = String::from("x,y,z\n");
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for i in 0..1600 {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / 1600.0;
        let r = (1.0 - z * z).sqrt();
        let t = golden * i as f64;
        s += &format!(
            "{:.17},{:.17},{:.17}\n",
            48.0 * r * t.cos() + 10.0,
            48.0 * r * t.sin() - 5.0,
            48.0 * z + 3.0
        );
    }
    s
}

#[test]
fn a_noise_free_sphere_has_no_outliers_and_no_residual_warning() {
    let d = Dir::new("noise-free");
    let f = d.file("sphere.csv", &noise_free_sphere());
    let out = imucal(&["fit", p(&f), "--sensor", "mag"]);
    let err = expect(&out, 0, &[]);
    assert!(!err.contains("warning"), "{err}");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("0 outliers"), "{text}");
    let out = imucal(&["fit", p(&f), "--sensor", "mag", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let offset = &v["offset"];
    for (k, want) in [10.0, -5.0, 3.0].iter().enumerate() {
        let got = offset[k].as_f64().unwrap();
        assert!((got - want).abs() < 1e-9, "offset {k}: {got}");
    }
}

#[test]
fn a_column_name_two_columns_carry_is_ambiguous() {
    let d = Dir::new("dup-names");
    let mut text = String::from("ax,ay,ax\n");
    for i in 0..50 {
        text += &format!("{i},{},{}\n", i + 1, i + 2);
    }
    let f = d.file("dup.csv", &text);
    let out = imucal(&["inspect", p(&f), "--columns", "ax"]);
    expect(&out, 2, &["\"ax\" is ambiguous", "fields 1 and 3"]);
    let out = imucal(&["inspect", p(&f), "--columns", "AX"]);
    expect(&out, 2, &["ambiguous"]);
    let out = imucal(&["inspect", p(&f), "--columns", "ay"]);
    expect(&out, 0, &[]);
}

#[test]
fn rates_are_checked_alike_in_the_cli_the_lab_and_the_simulators() {
    let d = Dir::new("one-rate-rule");
    let out = imucal(&["sim", "tumble", "--rate", "2e9", "-o", p(&d.path("t.csv"))]);
    expect(&out, 2, &["--rate 2000000000", "between 1e-9 and 1e9 Hz"]);
    let out = imucal(&["sim", "gyro", "--rate", "2e9", "-o", p(&d.path("g.csv"))]);
    expect(&out, 2, &["between 1e-9 and 1e9 Hz"]);
    let data = d.path("lab");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::write(data.join("still.csv"), log_text(200)).unwrap();
    std::fs::write(
        data.join("lab.toml"),
        "[gyro_bias]\nfile = \"still.csv\"\nrate = 1e-10\n",
    )
    .unwrap();
    let out = imucal(&["lab", "--data", p(&data), "-o", p(&d.path("out"))]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_ne!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("between 1e-9 and 1e9 Hz"), "{err}");
}

#[test]
fn a_calibration_imucal_would_refuse_is_never_written() {
    let (d, _cal, log) = cal_and_log("negative-scale");
    let out_path = d.path("neg.json");
    for args in [
        vec![
            "fit",
            p(&log),
            "--sensor",
            "accel",
            "--scale=-1",
            "-o",
            p(&out_path),
        ],
        vec!["naive", "minmax", p(&log), "--scale=-1", "-o", p(&out_path)],
    ] {
        let out = imucal(&args);
        expect(&out, 2, &["scale -1 must be a positive unit"]);
        assert!(!out_path.exists(), "{args:?} wrote a file");
    }
}

#[test]
fn absurd_numbers_are_refused_and_shown_short() {
    let (d, _cal, log) = cal_and_log("long-number");
    let out = imucal(&["naive", "minmax", p(&log), "--field", "1e300"]);
    let err = expect(&out, 2, &["--field 1e300", "positive magnitude"]);
    assert!(!err.contains("singular"), "{err}");
    assert!(!err.contains("0000000000000000000000000"), "{err}");
    let digits = format!("1{}", "0".repeat(300));
    let out = imucal(&["allan", p(&log), "--rate", &digits]);
    let err = expect(&out, 2, &["--rate 1e300"]);
    assert!(err.len() < 300, "{err}");
    drop(d);
}

#[test]
fn a_gap_in_the_time_stamps_is_found_not_averaged() {
    let d = Dir::new("time-gap");
    let mut text = String::from("t,gx\n");
    let mut r = crate::common::Lcg(7);
    for i in 0..4000 {
        let noise = r.uniform() - 0.5;
        let t = i as f64 * 0.01 + if i >= 1000 { 1000.0 } else { 0.0 };
        text += &format!("{t:.3},{noise:.6}\n");
    }
    let f = d.file("gap.csv", &text);
    let out = imucal(&["allan", p(&f), "--time-column", "t", "--columns", "gx"]);
    expect(
        &out,
        3,
        &["not evenly spaced", "data row 1001", "split the log"],
    );
    // The same samples with --rate: the user says the stamps are wrong, so the rate stands.
    let out = imucal(&["allan", p(&f), "--columns", "gx", "--rate", "100"]);
    expect(&out, 0, &[]);
}

#[test]
fn an_output_that_cannot_be_right_is_exit_2_before_the_work() {
    let d = Dir::new("out-paths");
    let file = d.file("file.csv", "x\n");
    let (_, _cal, log) = cal_and_log("out-paths-log");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "fit".into(),
                p(&log).into(),
                "--sensor".into(),
                "accel".into(),
                "-o".into(),
                format!("{}/x.json", p(&file)),
            ],
            "is not a directory",
        ),
        (
            vec![
                "sim".into(),
                "tumble".into(),
                "-o".into(),
                format!("{}/", p(&d.path("newdir"))),
            ],
            "ends with a path separator",
        ),
        (
            vec![
                "sim".into(),
                "six-position".into(),
                "-o".into(),
                p(&file).into(),
            ],
            "it is a file",
        ),
    ];
    for (args, words) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (out, took) = timed(&args);
        expect(&out, 2, &[words]);
        assert!(took < Duration::from_secs(20), "{args:?} took {took:?}");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x\n");
    assert!(!d.path("newdir").exists());
}

#[test]
fn an_output_name_of_250_bytes_can_be_written() {
    let d = Dir::new("long-name");
    let name = format!("{}.csv", "n".repeat(246));
    assert_eq!(name.len(), 250);
    let target = d.path(&name);
    let out = imucal(&["sim", "tumble", "-n", "20", "-o", p(&target)]);
    expect(&out, 0, &[]);
    assert!(target.is_file());
    assert_eq!(names(&d.0), [name]);
}

#[cfg(unix)]
#[test]
fn a_file_size_limit_leaves_no_temporary_file() {
    let d = Dir::new("xfsz");
    let target = d.path("big.csv");
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -f 8 && exec {} sim tumble -n 100000 -o {}",
            crate::common::BIN,
            p(&target)
        ))
        .output()
        .unwrap();
    expect(&out, 1, &["big.csv", "too large"]);
    assert!(names(&d.0).is_empty(), "{:?}", names(&d.0));
}

#[test]
fn a_toml_error_on_a_megabyte_line_is_shown_short() {
    let d = Dir::new("toml-long");
    let data = d.path("lab");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::write(
        data.join("lab.toml"),
        format!("[ellipse]\nfile = \"a.csv\" {}\n", "x".repeat(1_200_000)),
    )
    .unwrap();
    let out = imucal(&["lab", "--data", p(&data), "-o", p(&d.path("out"))]);
    let err = expect(&out, 2, &["lab.toml", "characters left out"]);
    assert!(err.len() < 4000, "{} bytes", err.len());
}

#[test]
fn a_calibration_file_naming_a_key_twice_is_refused() {
    let (d, _cal, log) = cal_and_log("dup-key");
    let text = cal_json(|_| {}).replacen(
        "\"offset\": [",
        "\"offset\": [1.0, 2.0, 3.0],\n  \"offset\": [",
        1,
    );
    let cal = d.file("dup.json", &text);
    let out = imucal(&[
        "apply",
        "--cal",
        p(&cal),
        p(&log),
        "-o",
        p(&d.path("o.csv")),
    ]);
    expect(&out, 2, &["dup.json", "\"offset\" appears twice"]);
    assert!(!d.path("o.csv").exists());
}

// Issue 33: data loss and writes outside the intended place

/// Runs `imucal` in `dir` and returns its output and wall time.
fn timed_in(args: &[&str], dir: &Path) -> (Output, Duration) {
    let t = Instant::now();
    let out = crate::common::imucal_in(args, dir);
    (out, t.elapsed())
}

#[test]
fn record_never_writes_over_its_from_file_by_any_spelling() {
    let d = Dir::new("i33-record-from");
    let text = "a,b,c\n1,2,3\n4,5,6\n";
    d.file("x.csv", text);
    for (from, mode) in [
        ("x.csv", "--force"),
        ("./x.csv", "--force"),
        ("x.csv", "--append"),
        ("./x.csv", "--append"),
    ] {
        let (out, took) = timed_in(
            &[
                "record",
                "--from",
                from,
                "-o",
                "x.csv",
                mode,
                "--columns",
                "a,b,c",
            ],
            &d.0,
        );
        expect(&out, 2, &["-o x.csv is the input", "refusing to overwrite"]);
        assert!(took < Duration::from_secs(10), "{took:?}");
        assert_eq!(std::fs::read_to_string(d.path("x.csv")).unwrap(), text);
    }
    assert_eq!(names(&d.0), ["x.csv"]);
    let out = crate::common::imucal_in(&["record", "--from", "x.csv", "-o", "-"], &d.0);
    expect(&out, 2, &["-o - is standard output", "regular file"]);
    assert_eq!(names(&d.0), ["x.csv"]);
}

#[test]
fn an_output_spelled_dash_is_stdout_and_never_the_input_file_named_dash() {
    let d = Dir::new("i33-dash");
    let log = log_text(300);
    d.file("-", &log);
    let out = crate::common::imucal_in(&["fit", "./-", "--sensor", "accel", "-o", "-"], &d.0);
    expect(&out, 0, &[]);
    let cal = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        cal.trim_start().starts_with('{') && cal.contains("imucal-calibration"),
        "stdout holds only the calibration: {cal}"
    );
    assert_eq!(std::fs::read_to_string(d.path("-")).unwrap(), log);
    let cal = d.file("cal.json", &cal);
    let out = crate::common::imucal_in(&["report", "--cal", p(&cal), "./-", "-o", "-"], &d.0);
    expect(&out, 0, &[]);
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("<!DOCTYPE html>"));
    assert_eq!(std::fs::read_to_string(d.path("-")).unwrap(), log);
    // A still gyro log named `-`: `allan --kalibr -` prints the noise model, keeps the log.
    let gyro = Dir::new("i33-dash-gyro");
    let out = crate::common::imucal_in(
        &[
            "sim",
            "gyro",
            "--duration",
            "120",
            "--rate",
            "50",
            "-o",
            "./-",
        ],
        &gyro.0,
    );
    expect(&out, 0, &[]);
    let still = std::fs::read(gyro.path("-")).unwrap();
    let out = crate::common::imucal_in(
        &[
            "allan",
            "./-",
            "--rate",
            "50",
            "--sensor",
            "gyro",
            "--unit",
            "deg/s",
            "--columns",
            "gx,gy,gz",
            "--kalibr",
            "-",
        ],
        &gyro.0,
    );
    expect(&out, 0, &[]);
    let yaml = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(yaml.starts_with("# Kalibr IMU noise model"), "{yaml}");
    assert_eq!(std::fs::read(gyro.path("-")).unwrap(), still);
    assert_eq!(names(&gyro.0), ["-"]);
    // The output `./-` is the file named `-`, so it is the input.
    let out = crate::common::imucal_in(&["fit", "./-", "--sensor", "accel", "-o", "./-"], &d.0);
    expect(&out, 2, &["is the input", "refusing to overwrite"]);
    assert_eq!(std::fs::read_to_string(d.path("-")).unwrap(), log);
    assert_eq!(names(&d.0), ["-", "cal.json"]);
}

#[test]
fn two_outputs_on_stdout_are_refused_and_dash_file_and_stdout_stay_apart() {
    let d = Dir::new("i33-sim-dash");
    let out = crate::common::imucal_in(
        &["sim", "tumble", "-n", "5", "-o", "-", "--truth", "-"],
        &d.0,
    );
    expect(&out, 2, &["-o - and --truth - both go to standard output"]);
    assert!(out.stdout.is_empty());
    assert!(names(&d.0).is_empty());
    let out = crate::common::imucal_in(
        &["sim", "tumble", "-n", "5", "-o", "./-", "--truth", "-"],
        &d.0,
    );
    expect(&out, 0, &[]);
    let truth = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(truth.contains("imucal-sim-truth"), "{truth}");
    let csv = std::fs::read_to_string(d.path("-")).unwrap();
    assert!(
        csv.starts_with("ax,") && !csv.contains("imucal-sim-truth"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 6);
    assert_eq!(names(&d.0), ["-"]);
    for args in [
        vec!["sim", "six-position", "-o", "-"],
        vec!["lab", "-o", "-"],
    ] {
        let out = crate::common::imucal_in(&args, &d.0);
        expect(&out, 2, &["-o - is standard output", "directory"]);
    }
    assert_eq!(names(&d.0), ["-"]);
}

#[cfg(unix)]
#[test]
fn lab_init_escapes_crafted_file_names_in_the_manifest() {
    let d = Dir::new("i33-init-names");
    let data = d.path("data");
    std::fs::create_dir_all(&data).unwrap();
    let log = log_text(300);
    let evil = "tumble\n[ellipse]\nfile = \"\\u002fetc\\u002fpasswd\"\n#.csv";
    std::fs::write(data.join(evil), &log).unwrap();
    std::fs::write(data.join("other\r\u{1b}[2Jnote.csv"), "not a log\n").unwrap();
    let out = imucal(&["lab", "--init", p(&data)]);
    expect(&out, 0, &[]);
    let text = std::fs::read_to_string(data.join("lab.toml")).unwrap();
    let table: toml::Table = text.parse().expect("the manifest is TOML");
    assert!(!table.contains_key("ellipse"), "{text}");
    assert!(!text.contains("\n[ellipse]"), "{text}");
    assert!(!text.contains('\u{1b}') && !text.contains('\r'), "{text:?}");
    let file = table["tumble"]["accel"]["file"].as_str().unwrap();
    assert_eq!(file, evil);
    // A crafted name in a message is shown escaped, never as a line of its own.
    let out = imucal(&["inspect", p(&data.join("missing\nerror: forged"))]);
    let err = expect(&out, 2, &["missing\\nerror: forged"]);
    assert_eq!(
        err.lines().filter(|l| l.starts_with("error:")).count(),
        1,
        "{err}"
    );
}

#[cfg(unix)]
#[test]
fn lab_init_never_writes_through_a_planted_manifest_link() {
    let d = Dir::new("i33-init-link");
    let data = d.path("data");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::write(data.join("tumble.csv"), log_text(300)).unwrap();
    let outside = d.file("precious.txt", "mine\n");
    std::os::unix::fs::symlink(&outside, data.join("lab.toml")).unwrap();
    for force in [false, true] {
        let mut args = vec!["lab", "--init", p(&data)];
        if force {
            args.push("--force");
        }
        let (out, took) = timed(&args);
        expect(&out, 2, &["lab.toml", "symbolic link", "refusing"]);
        assert!(took < Duration::from_secs(30), "{took:?}");
        assert_eq!(std::fs::read_to_string(&outside).unwrap(), "mine\n");
        assert!(std::fs::symlink_metadata(data.join("lab.toml"))
            .unwrap()
            .file_type()
            .is_symlink());
    }
    assert_eq!(names(&data), ["lab.toml", "tumble.csv"]);
}

#[cfg(unix)]
#[test]
fn a_second_record_writer_is_refused_while_the_first_records() {
    let d = Dir::new("i33-record-lock");
    let input = d.file("in.csv", "1,2,3\n4,5,6\n");
    let log = d.path("log.csv");
    // The first writer reads a pipe that stays open until its input is closed.
    let mut first = crate::common::command()
        .args([
            "record",
            "--from",
            "-",
            "-o",
            p(&log),
            "--append",
            "--columns",
            "a,b,c",
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while std::fs::read_to_string(&log).map_or(true, |t| t.is_empty()) {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the first writer never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    for mode in ["--append", "--force"] {
        let (out, took) = timed(&[
            "record",
            "--from",
            p(&input),
            "-o",
            p(&log),
            mode,
            "--columns",
            "a,b,c",
        ]);
        expect(&out, 2, &["log.csv", "being written by another process"]);
        assert!(took < Duration::from_secs(10), "{took:?}");
    }
    {
        use std::io::Write;
        let mut stdin = first.stdin.take().unwrap();
        stdin.write_all(b"7,8,9\n10,11,12\n").unwrap();
    }
    let done = first.wait_with_output().unwrap();
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "host_time_s,a,b,c");
    assert!(
        lines[1..].iter().all(|l| l.split(',').count() == 4),
        "{text}"
    );
    // Once the first is done, the file is free again.
    let out = imucal(&[
        "record",
        "--from",
        p(&input),
        "-o",
        p(&log),
        "--append",
        "--columns",
        "a,b,c",
    ]);
    expect(&out, 0, &[]);
    assert_eq!(names(&d.0), ["in.csv", "log.csv"]);
}

/// A lab data directory in `d`: `lab.toml` with one `[gyro_bias]` step on a still log.
fn gyro_bias_data(d: &Dir) -> PathBuf {
    let data = d.path("data");
    std::fs::create_dir_all(&data).unwrap();
    let mut log = String::new();
    for i in 0..600 {
        let w = [1, -1, 2, -2][i % 4];
        log += &format!("{},{},{}\n", 131 + w, -262 - w, w);
    }
    std::fs::write(data.join("still.csv"), log).unwrap();
    std::fs::write(
        data.join("lab.toml"),
        "[defaults]\nprofile = \"mpu9250\"\nrate = 50\n[gyro_bias]\nfile = \"still.csv\"\n",
    )
    .unwrap();
    data
}

/// Every file under `dir` with its bytes (what a run must leave as it was).
fn tree(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        if path.is_dir() {
            out.extend(tree(&path));
        } else {
            out.push((path.clone(), std::fs::read(&path).unwrap()));
        }
    }
    out.sort();
    out
}

#[test]
fn a_forged_lab_marker_never_deletes_the_users_files() {
    let d = Dir::new("i33-lab-marker");
    let markers = [
        "written by imucal lab; files:\nprecious\nnotes.png\n".to_string(),
        "written by imucal lab; size, fnv1a-64 and name of each file:\n\
         4 0000000000000000 precious\n14 0000000000000000 ../notes.png\n\
         14 0000000000000000 notes.png\n"
            .to_string(),
    ];
    for (k, marker) in markers.iter().enumerate() {
        let out = d.path(&format!("out{k}"));
        std::fs::create_dir_all(out.join("precious/deep")).unwrap();
        std::fs::write(out.join("precious/deep/thesis.tex"), "mine").unwrap();
        std::fs::write(out.join("notes.png"), "my own picture").unwrap();
        let kept = tree(&out);
        std::fs::write(out.join(".imucal-lab"), marker).unwrap();
        let (o, took) = timed(&["lab", "--quiet", "-o", p(&out)]);
        expect(
            &o,
            2,
            &["not from an imucal lab run", "precious", "--force"],
        );
        assert!(took < Duration::from_secs(60), "{took:?}");
        let (o, _) = timed(&["lab", "--quiet", "-o", p(&out), "--force"]);
        expect(&o, 0, &[]);
        for (path, bytes) in &kept {
            assert_eq!(&std::fs::read(path).unwrap(), bytes, "{}", path.display());
        }
        assert!(out.join("report.html").is_file());
        assert!(!names(&out).iter().any(|n| n.starts_with(".imucal-lab.")));
    }
}

#[test]
fn lab_into_its_data_directory_never_replaces_the_users_report() {
    let d = Dir::new("i33-lab-data");
    let data = gyro_bias_data(&d);
    std::fs::write(data.join("report.html"), "my report").unwrap();
    std::fs::write(data.join("summary.json"), "{\"mine\": true}").unwrap();
    let before = tree(&data);
    let (o, took) = timed(&["lab", "--data", p(&data), "-o", p(&data), "--force"]);
    expect(&o, 2, &["report.html", "refusing to replace it"]);
    assert!(took < Duration::from_secs(30), "{took:?}");
    assert_eq!(tree(&data), before);
    // Without the user's report, the run writes beside the logs and keeps them all.
    std::fs::remove_file(data.join("report.html")).unwrap();
    std::fs::remove_file(data.join("summary.json")).unwrap();
    let logs = tree(&data);
    let (o, _) = timed(&["lab", "--data", p(&data), "-o", p(&data), "--force"]);
    expect(&o, 0, &[]);
    for (path, bytes) in &logs {
        assert_eq!(&std::fs::read(path).unwrap(), bytes, "{}", path.display());
    }
    assert!(data.join("report.html").is_file());
    // A rerun replaces its own files and still keeps the logs.
    let (o, _) = timed(&["lab", "--data", p(&data), "-o", p(&data), "--force"]);
    expect(&o, 0, &[]);
    for (path, bytes) in &logs {
        assert_eq!(&std::fs::read(path).unwrap(), bytes, "{}", path.display());
    }
}

#[test]
fn a_file_made_while_the_lab_runs_is_kept() {
    let d = Dir::new("i33-lab-during");
    let out = d.path("out");
    let (o, _) = timed(&["lab", "--quiet", "-o", p(&out)]);
    expect(&o, 0, &[]);
    let mut child = crate::common::command()
        .args(["lab", "--quiet", "--force", "-o", p(&out)])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(50));
    std::fs::write(out.join("during.txt"), "made while the lab ran").unwrap();
    let status = child.wait().unwrap();
    assert!(status.success());
    assert_eq!(
        std::fs::read_to_string(out.join("during.txt")).unwrap(),
        "made while the lab ran"
    );
    assert!(out.join("report.html").is_file());
}

#[test]
fn lab_into_the_working_directory_runs_twice_and_leaves_nothing_hidden() {
    let d = Dir::new("i33-lab-dot");
    for _ in 0..2 {
        let (o, took) = timed_in(&["lab", "--quiet", "-o", "."], &d.0);
        expect(&o, 0, &[]);
        assert!(took < Duration::from_secs(60), "{took:?}");
    }
    let hidden: Vec<String> = names(&d.0)
        .into_iter()
        .filter(|n| n.starts_with('.'))
        .collect();
    assert_eq!(hidden, [".imucal-lab"]);
    assert!(d.path("report.html").is_file());
    assert!(names(d.0.parent().unwrap())
        .iter()
        .all(|n| !n.contains(".imucal-lab") && !n.ends_with(".tmp")));
}

#[cfg(unix)]
#[test]
fn lab_into_a_link_to_a_directory_keeps_the_link() {
    let d = Dir::new("i33-lab-link");
    let real = d.path("real");
    std::fs::create_dir_all(&real).unwrap();
    let link = d.path("link");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    for _ in 0..2 {
        let (o, _) = timed(&["lab", "--quiet", "-o", p(&link)]);
        expect(&o, 0, &[]);
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(real.join("report.html").is_file());
    }
    assert_eq!(names(&d.0), ["link", "real"]);
}

#[cfg(unix)]
#[test]
fn an_output_on_a_closed_stdout_fails_instead_of_vanishing() {
    let d = Dir::new("i33-dash-closed");
    let script = format!(
        "cd '{}' && exec '{}' sim tumble -n 5 -o - >&-",
        p(&d.0),
        crate::common::BIN
    );
    let out = Command::new("sh").args(["-c", &script]).output().unwrap();
    expect(&out, 1, &["standard output", "closed"]);
    assert!(names(&d.0).is_empty(), "{:?}", names(&d.0));
}

// Issue 33: hangs and unbounded resources

/// Waits for `child` at most `limit` (killing it past that, and failing); returns its output
/// and how long it ran.
fn bounded(mut child: std::process::Child, limit: Duration) -> (Output, Duration) {
    let t = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("still running after {limit:?}: killed");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    (child.wait_with_output().unwrap(), t.elapsed())
}

/// `imucal args`, its standard streams piped, started.
fn started(args: &[&str]) -> std::process::Child {
    started_with(args, &[])
}

/// [`started`] with the variables `env` set.
fn started_with(args: &[&str], env: &[(&str, &str)]) -> std::process::Child {
    crate::common::command()
        .args(args)
        .envs(env.iter().copied())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// A FIFO nobody writes to: `record --from` it stops at `--duration` and on SIGTERM
/// (instead of blocking in the opening of the FIFO until SIGKILL).
#[cfg(unix)]
#[test]
fn record_from_a_fifo_without_a_writer_stops_on_time() {
    let d = Dir::new("fifo-record");
    let fifo = d.path("pipe");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let log = d.path("a.csv");
    let child = started(&[
        "record",
        "--from",
        p(&fifo),
        "-o",
        p(&log),
        "--duration",
        "1",
    ]);
    let (out, took) = bounded(child, Duration::from_secs(20));
    expect(&out, 0, &[]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("0 samples"));
    assert!(String::from_utf8_lossy(&out.stdout).contains("stopped by --duration"));
    assert!(took < Duration::from_secs(8), "{took:?}");
    let log = d.path("b.csv");
    let child = started(&["record", "--from", p(&fifo), "-o", p(&log)]);
    std::thread::sleep(Duration::from_millis(500));
    let st = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let (out, _) = bounded(child, Duration::from_secs(10));
    // The summary is printed, then the process ends as SIGTERM would have ended it.
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(out.status.signal(), Some(libc::SIGTERM), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("stopped by a signal"));
    assert_eq!(names(&d.0), ["a.csv", "b.csv", "pipe"]);
}

/// A pipe that stays open and silent: `record --from -` stops at `--duration`, on time.
#[test]
fn record_from_a_silent_pipe_stops_at_its_duration() {
    let d = Dir::new("silent-pipe");
    let log = d.path("a.csv");
    let mut child = started(&["record", "--from", "-", "-o", p(&log), "--duration", "1"]);
    // Held open (and silent) until the child is done.
    let stdin = child.stdin.take();
    let (out, took) = bounded(child, Duration::from_secs(20));
    drop(stdin);
    expect(&out, 0, &[]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("stopped by --duration"));
    assert!(took < Duration::from_secs(8), "{took:?}");
    assert_eq!(names(&d.0), ["a.csv"]);
}

/// A FIFO named in a lab manifest is refused, naming it, instead of blocking the lab.
#[cfg(unix)]
#[test]
fn a_fifo_named_in_a_lab_manifest_is_refused() {
    let d = Dir::new("fifo-lab");
    let data = d.path("data");
    std::fs::create_dir(&data).unwrap();
    assert!(Command::new("mkfifo")
        .arg(data.join("gyro.csv"))
        .status()
        .unwrap()
        .success());
    std::fs::write(data.join("lab.toml"), "[allan]\nfile = \"gyro.csv\"\n").unwrap();
    let out = d.path("out");
    let child = started(&["lab", "--data", p(&data), "--out", p(&out)]);
    let (o, _) = bounded(child, Duration::from_secs(60));
    expect(&o, 2, &["gyro.csv", "FIFO", "regular file"]);
    assert_eq!(names(&data), ["gyro.csv", "lab.toml"]);
}

/// One line of 400,000 fields (800 KB): `inspect` refused it only after 44 s and 439 MB.
/// A log line has at most 4,096 columns (`io::MAX_COLUMNS`): wider lines never decide the
/// layout, so the refusal names the line and its width at once, within 256 MiB of address
/// space; a line of 120,000 text fields (whose fault tally was quadratic) likewise; one wide
/// line among rows is a skipped line; and `lab --init` on a directory holding it says why the
/// file is no lab log.
#[test]
fn a_line_of_400000_fields_is_refused_in_linear_time_and_bounded_memory() {
    let d = Dir::new("wide-line");
    let line = vec!["1"; 400_000].join(",");
    let f = d.file("wide.csv", &format!("{line}\n"));
    let (out, took) = timed(&["inspect", p(&f)]);
    expect(&out, 2, &["wide.csv:1", "400,000 fields", "4,096 columns"]);
    assert!(took < Duration::from_secs(20), "{took:?}");
    #[cfg(target_os = "linux")]
    {
        let out = Command::new("sh")
            .args(["-c", "ulimit -v 262144; exec \"$0\" inspect \"$1\""])
            .arg(env!("CARGO_BIN_EXE_imucal"))
            .arg(&f)
            .output()
            .unwrap();
        expect(&out, 2, &["400,000 fields"]);
    }
    let text = vec!["a"; 120_000].join(",");
    let t = d.file("text.csv", &format!("{text}\n"));
    let (out, took) = timed(&["inspect", p(&t)]);
    expect(&out, 2, &["text.csv:1", "120,000 fields"]);
    assert!(took < Duration::from_secs(20), "{took:?}");
    let rows: String = (0..50).map(|i| format!("{i},2,3\n")).collect();
    let m = d.file("mixed.csv", &format!("{rows}{line}\n{rows}"));
    let out = imucal(&["inspect", "--json", p(&m)]);
    expect(&out, 0, &[]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["rows"], 100, "{v}");
    assert_eq!(v["skipped"], 1, "{v}");
    std::fs::remove_file(&t).unwrap();
    std::fs::remove_file(&m).unwrap();
    let (out, took) = timed(&["lab", "--init", p(&d.0)]);
    expect(&out, 2, &["wide.csv: not readable", "400,000 fields"]);
    assert!(took < Duration::from_secs(20), "{took:?}");
    assert_eq!(names(&d.0), ["wide.csv"]);
}

/// An endless standard input is refused at the cap on values held (lowered here with
/// `IMUCAL_MAX_VALUES`), with exit 2, instead of growing without bound; a bad cap is refused.
#[test]
fn an_endless_standard_input_is_refused_at_the_cap() {
    let mut child = started_with(
        &["allan", "-", "--rate", "100"],
        &[("IMUCAL_MAX_VALUES", "300000")],
    );
    let mut stdin = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || {
        use std::io::Write;
        let chunk = "1,2,3\n".repeat(10_000);
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(60) {
            if stdin.write_all(chunk.as_bytes()).is_err() {
                return;
            }
        }
    });
    let (out, _) = bounded(child, Duration::from_secs(30));
    feeder.join().unwrap();
    expect(&out, 2, &["<stdin>", "300000 values", "IMUCAL_MAX_VALUES"]);
    let out = crate::common::command()
        .args(["allan", "-", "--rate", "100"])
        .env("IMUCAL_MAX_VALUES", "lots")
        .output()
        .unwrap();
    expect(&out, 2, &["IMUCAL_MAX_VALUES", "positive whole number"]);
}

/// `imucal args` in `sh` under an address-space limit of `limit_kb`, with `env` set.
#[cfg(unix)]
fn limited(limit_kb: u64, env: &[(&str, &str)], args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {limit_kb} && exec \"$0\" \"$@\""))
        .arg(crate::common::BIN)
        .args(args)
        .envs(env.iter().copied())
        .output()
        .unwrap()
}

/// No second thread can start: the parallel reader, `allan` and the lab fall back to one
/// thread with the same output, instead of panicking (exit 101). RLIMIT_NPROC does not bind
/// root, so the refusal tested is the other way a spawn fails: a thread stack (here 16 GiB,
/// through `RUST_MIN_STACK`) that does not fit in the address space (`ulimit -v`, 8 GB).
#[cfg(unix)]
#[test]
fn no_second_thread_falls_back_to_one() {
    let d = Dir::new("no-thread");
    let log = d.path("gyro.csv");
    let o = imucal(&[
        "sim",
        "gyro",
        "--duration",
        "600",
        "--rate",
        "100",
        "-o",
        p(&log),
    ]);
    expect(&o, 0, &[]);
    assert!(std::fs::metadata(&log).unwrap().len() > 1 << 20);
    let no_thread = [("RUST_MIN_STACK", "17179869184")];
    let args = ["allan", p(&log), "--rate", "100"];
    let alone = limited(8_000_000, &no_thread, &args);
    expect(&alone, 0, &[]);
    assert_eq!(alone.stdout, imucal(&args).stdout);
    let (a, b) = (d.path("a"), d.path("b"));
    let alone = limited(8_000_000, &no_thread, &["--json", "lab", "-o", p(&a)]);
    expect(&alone, 0, &[]);
    expect(&imucal(&["--json", "lab", "-o", p(&b)]), 0, &[]);
    assert_eq!(
        std::fs::read(a.join("summary.json")).unwrap(),
        std::fs::read(b.join("summary.json")).unwrap()
    );
    assert_eq!(names(&d.0), ["a", "b", "gyro.csv"]);
}

/// Out of memory under an address-space limit (`ulimit -v`, 80 MB): the read of a 24 MB log
/// (92 MiB of values) ends with exit 1 and a message naming the rows, their size and the
/// input's, instead of an abort (SIGABRT). (The room for a file's rows is taken at once,
/// before any block is parsed, so this refusal is certain; a read from standard input grows
/// its store block by block, fallibly too, but there a small allocation elsewhere may be the
/// one that fails first.)
#[cfg(unix)]
#[test]
fn out_of_memory_while_reading_is_exit_1() {
    let d = Dir::new("no-memory");
    let log = d.file("big.csv", &"1,2,3\n".repeat(4_000_000));
    let o = limited(80_000, &[], &["allan", p(&log), "--rate", "100"]);
    expect(
        &o,
        1,
        &[
            "big.csv",
            "out of memory",
            "4000000 rows",
            "MiB",
            "24000000 bytes",
        ],
    );
    assert_eq!(names(&d.0), ["big.csv"]);
}

/// A MATLAB script, held whole to be parsed, is refused past the bytes of the values a read
/// may hold (lowered here to 1000 values, 8000 bytes), with exit 2 and the line.
#[test]
fn a_matlab_script_past_the_cap_is_refused() {
    let d = Dir::new("matlab-cap");
    let body: String = (0..5000).map(|i| format!("{i}\n")).collect();
    let f = d.file("x.m", &format!("x = [\n{body}];\n"));
    let o = crate::common::command()
        .args(["allan", p(&f), "--rate", "100"])
        .env("IMUCAL_MAX_VALUES", "1000")
        .output()
        .unwrap();
    expect(
        &o,
        2,
        &["x.m:", "MATLAB script over 8000 bytes", "IMUCAL_MAX_VALUES"],
    );
    expect(&imucal(&["allan", p(&f), "--rate", "100"]), 0, &[]);
    assert_eq!(names(&d.0), ["x.m"]);
}

#[test]
fn lab_init_on_a_file_or_a_missing_folder_is_exit_2() {
    let d = Dir::new("init-file");
    let file = d.file("log.csv", "1,2,3\n");
    let out = imucal(&["lab", "--init", p(&file)]);
    expect(&out, 2, &["log.csv", "not a directory"]);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "1,2,3\n");
    let out = imucal(&["lab", "--init", p(&d.path("nowhere"))]);
    expect(&out, 2, &["no such directory"]);
    assert!(!d.path("nowhere").exists());
}

/// A file or directory name with a newline in it cannot forge a line of a command's result on
/// stdout (`FAKE...` at the start of a line): the name is shown with its `\n` escaped, as in
/// messages on stderr.
#[test]
fn a_newline_in_a_name_cannot_forge_a_line_of_the_result() {
    let d = Dir::new("forged-name");
    let tumble = d.0.join("t\nFAKE: tumble.csv");
    let gyro = d.0.join("g\nFAKE: gyro.csv");
    let cal = d.0.join("m.json");
    let html = d.0.join("r\nFAKE.html");
    let lab = d.0.join("lab\nFAKE: passed");
    let header = d.0.join("cal\nFAKE.h");
    let sim = d.0.join("s\nFAKE.csv");
    let (t, g, c) = (p(&tumble), p(&gyro), p(&cal));
    expect(&imucal(&["sim", "tumble", "-o", t]), 0, &[]);
    expect(
        &imucal(&["sim", "gyro", "--duration", "60", "-o", g]),
        0,
        &[],
    );
    let runs: Vec<Vec<&str>> = vec![
        vec!["inspect", t],
        vec![
            "fit",
            t,
            "--sensor",
            "mag",
            "--columns",
            "mx,my,mz",
            "-o",
            c,
        ],
        vec![
            "report",
            t,
            "--cal",
            c,
            "--columns",
            "mx,my,mz",
            "-o",
            p(&html),
        ],
        vec!["ellipse", t, "--columns", "mx,my"],
        vec![
            "align",
            t,
            "--accel-columns",
            "ax,ay,az",
            "--mag-columns",
            "mx,my,mz",
        ],
        vec!["allan", g, "--rate", "100"],
        vec!["gyro", "bias", g],
        vec!["gyro", "drift", g, "--bias-from", g, "--time-column", "t_s"],
        vec!["lab", "-o", p(&lab)],
        vec!["export", c, "--format", "c", "-o", p(&header)],
        vec!["sim", "tumble", "-o", p(&sim)],
    ];
    for args in runs {
        let out = imucal(&args);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            !text.lines().any(|l| l.starts_with("FAKE")),
            "{args:?} printed a forged line:\n{text}\nstderr: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(text.contains("\\nFAKE"), "{args:?}: {text}");
    }
}
