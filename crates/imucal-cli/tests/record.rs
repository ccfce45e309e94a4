//! `imucal record` against `imucal sim device`: every complete sample the device sent is in
//! the log, in order, once; faults are counted; stops and unplugs keep what was received.
//!
//! The device numbers its samples (`--counter`) and starts every pty with the tail of a line
//! (`--partial-first`), so the recorder's rule "the first line after opening may be cut" costs
//! no complete sample and the counts must match exactly.
//!
//! Unix only: `sim device` needs a pseudo-terminal (`tests/platform.rs` holds what runs
//! everywhere).
#![cfg(unix)]

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

use crate::common::{Dir, BIN};

struct Device {
    child: Child,
    path: PathBuf,
    stdout: BufReader<ChildStdout>,
}

fn device(args: &[&str]) -> Device {
    let mut child = Command::new(BIN)
        .args(["--json", "sim", "device"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    stdout.read_line(&mut first).unwrap();
    let path = PathBuf::from(first.trim());
    assert!(
        path.exists(),
        "first line of sim device is not a pty path: {first:?}"
    );
    Device {
        child,
        path,
        stdout,
    }
}

fn wait(child: &mut Child, limit: Duration) -> ExitStatus {
    let t = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            panic!("process did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn terminate(child: &Child) {
    let ok = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -TERM failed");
}

/// Waits for the device to end and returns its JSON summary (after any further pty lines).
fn device_summary(mut d: Device, limit: Duration) -> Value {
    let status = wait(&mut d.child, limit);
    assert!(status.success(), "sim device failed: {status}");
    let mut rest = String::new();
    d.stdout.read_to_string(&mut rest).unwrap();
    let json = &rest[rest.find('{').expect("no summary from sim device")..];
    serde_json::from_str(json).unwrap()
}

struct Recording {
    child: Child,
}

fn record(args: &[&str]) -> Recording {
    let child = Command::new(BIN)
        .args(["--json", "record"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    Recording { child }
}

/// `imucal record --port PORT -o LOG` and the further arguments `more`.
fn record_from(port: &str, log: &Path, more: &[&str]) -> Recording {
    record(&[&["--port", port, "-o", log.to_str().unwrap()][..], more].concat())
}

fn finish(mut r: Recording, limit: Duration) -> (ExitStatus, Value, String) {
    let status = wait(&mut r.child, limit);
    let mut out = String::new();
    r.child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    let mut err = String::new();
    r.child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let v = serde_json::from_str(&out).unwrap_or(Value::Null);
    (status, v, err)
}

/// The log's header, its rows, and the host times; checks every row is complete.
fn read_log(path: &Path) -> (Vec<String>, Vec<Vec<i64>>, Vec<f64>) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "log does not end with a complete row");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    assert_eq!(header[0], "host_time_s");
    let mut rows = Vec::new();
    let mut times = Vec::new();
    for (i, l) in lines.enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(
            f.len(),
            header.len(),
            "row {} is not complete: {l:?}",
            i + 1
        );
        let t: f64 = f[0].parse().unwrap();
        if let Some(&prev) = times.last() {
            assert!(t >= prev, "host time goes backwards at row {}", i + 1);
        }
        times.push(t);
        rows.push(f[1..].iter().map(|x| x.parse().unwrap()).collect());
    }
    (header, rows, times)
}

fn assert_counter_from_zero(rows: &[Vec<i64>], n: usize) {
    assert_eq!(rows.len(), n, "rows in the log");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], i as i64, "sample counter jumps at row {}", i + 1);
    }
}

fn u(v: &Value, k: &str) -> u64 {
    v[k].as_u64().unwrap_or_else(|| panic!("no {k} in {v}"))
}

#[test]
fn thirty_seconds_at_1khz_lose_no_sample() {
    let dir = Dir::new("rec-1khz");
    let log = dir.path("log.csv");
    let dev = device(&[
        "--rate",
        "1000",
        "--counter",
        "--partial-first",
        "--samples",
        "30000",
    ]);
    let rec = record_from(
        dev.path.to_str().unwrap(),
        &log,
        &["--columns", "seq,ax,ay,az", "--samples", "30000"],
    );
    let (status, summary, err) = finish(rec, Duration::from_secs(90));
    assert!(status.success(), "record failed: {err}");
    let sent = device_summary(dev, Duration::from_secs(30));
    assert_eq!(u(&sent, "samples_sent"), 30000);
    assert_eq!(u(&summary, "samples"), 30000);
    assert_eq!(u(&summary, "bad_lines"), 0);
    assert_eq!(
        u(&summary, "partial_lines"),
        1,
        "the device's leading fragment"
    );
    let (header, rows, times) = read_log(&log);
    assert_eq!(header, ["host_time_s", "seq", "ax", "ay", "az"]);
    assert_counter_from_zero(&rows, 30000);
    // The device paces 1 kHz on absolute deadlines: 30000 samples take 30 s of host time.
    let span = times[times.len() - 1] - times[0];
    assert!(
        (29.0..31.0).contains(&span),
        "30000 samples at 1 kHz took {span} s"
    );
    for r in &rows {
        let g = ((r[1] * r[1] + r[2] * r[2] + r[3] * r[3]) as f64).sqrt();
        assert!((g - 16384.0).abs() < 100.0, "not 1 g: {r:?}");
    }
}

#[test]
fn garbage_cr_only_and_pause_are_counted_not_written() {
    let dir = Dir::new("rec-garbage");
    let log = dir.path("log.csv");
    let dev = device(&[
        "--rate",
        "1000",
        "--format",
        "9",
        "--counter",
        "--partial-first",
        "--garbage",
        "0.05",
        "--cr-only",
        "--pause",
        "0.4@0.5",
        "--samples",
        "2000",
        "--seed",
        "11",
    ]);
    let rec = record_from(dev.path.to_str().unwrap(), &log, &["--samples", "2000"]);
    let (status, summary, err) = finish(rec, Duration::from_secs(30));
    assert!(status.success(), "record failed: {err}");
    let sent = device_summary(dev, Duration::from_secs(30));
    let garbage = u(&sent, "garbage_lines");
    assert!(garbage > 50, "too little garbage to test: {garbage}");
    assert_eq!(u(&summary, "bad_lines"), garbage);
    assert_eq!(u(&summary, "partial_lines"), u(&sent, "partial_lines"));
    let (header, rows, times) = read_log(&log);
    assert_eq!(header.len(), 11, "host time, counter, nine fields");
    assert_counter_from_zero(&rows, 2000);
    let gap = times.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(
        gap > 0.3,
        "the 0.4 s pause is not in the host times ({gap} s)"
    );
    // The project's own reader takes the log as it is, strictly, time column and all.
    let opts = imucal::io::ReadOptions {
        time_column: Some(imucal::io::ColumnSel::Name("host_time_s".into())),
        strict: true,
        ..Default::default()
    };
    let table = imucal::io::read_path(&log, &opts).unwrap();
    assert_eq!(table.rows(), 2000);
    assert_eq!(table.names.len(), 10);
    assert_eq!(table.names[0], "c1");
    assert_eq!(table.columns[0][1999], 1999.0);
    assert_eq!(table.time_s.as_deref().unwrap()[0], times[0]);
}

#[test]
fn sigterm_leaves_a_valid_log_of_everything_received() {
    let dir = Dir::new("rec-sigterm");
    let log = dir.path("log.csv");
    let dev = device(&["--rate", "1000", "--counter", "--partial-first"]);
    let mut rec = record_from(dev.path.to_str().unwrap(), &log, &[]);
    std::thread::sleep(Duration::from_millis(1500));
    terminate(&rec.child);
    let status = wait(&mut rec.child, Duration::from_secs(10));
    let (_, summary, err) = finish(rec, Duration::from_secs(1));
    // It ends as SIGTERM would have ended it (a shell's 143), after the log and the summary.
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(
        status.signal(),
        Some(libc::SIGTERM),
        "record did not end as SIGTERM once done: {status:?} {err}"
    );
    assert_eq!(summary["stopped_by"], "signal");
    let n = u(&summary, "samples") as usize;
    assert!(n > 500, "only {n} samples in 1.5 s at 1 kHz");
    let (_, rows, _) = read_log(&log);
    assert_counter_from_zero(&rows, n);
    terminate(&dev.child);
    let sent = device_summary(dev, Duration::from_secs(10));
    assert!(u(&sent, "samples_sent") as usize >= n);
}

#[test]
fn reconnect_goes_on_in_the_same_file_after_an_unplug() {
    let dir = Dir::new("rec-reconnect");
    let log = dir.path("log.csv");
    let link = dir.path("imu");
    let dev = device(&[
        "--rate",
        "500",
        "--counter",
        "--partial-first",
        "--vanish",
        "1:1",
        "--samples",
        "1500",
        "--link",
        link.to_str().unwrap(),
    ]);
    let rec = record_from(
        link.to_str().unwrap(),
        &log,
        &["--reconnect", "--samples", "1500"],
    );
    let (status, summary, err) = finish(rec, Duration::from_secs(30));
    assert!(status.success(), "record failed: {err}");
    let sent = device_summary(dev, Duration::from_secs(30));
    let ptys = sent["ptys"].as_array().unwrap();
    assert_eq!(ptys.len(), 2);
    assert_eq!(u(&summary, "reconnects"), 1);
    assert_eq!(u(&summary, "partial_lines"), 2, "one fragment per pty");
    let (_, rows, times) = read_log(&log);
    // Samples before and after the unplug, none lost: the counter runs 0..1500 unbroken.
    assert_counter_from_zero(&rows, 1500);
    let gap = times.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(gap > 0.8, "no unplug gap in the host times ({gap} s)");
}

#[test]
fn an_unplug_without_reconnect_keeps_the_log_and_exits_1() {
    let dir = Dir::new("rec-unplug");
    let log = dir.path("log.csv");
    let link = dir.path("imu");
    let mut dev = device(&[
        "--rate",
        "200",
        "--counter",
        "--partial-first",
        "--vanish",
        "0.5:10",
        "--link",
        link.to_str().unwrap(),
    ]);
    let rec = record_from(link.to_str().unwrap(), &log, &[]);
    let (status, summary, err) = finish(rec, Duration::from_secs(20));
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("--reconnect"), "{err}");
    assert_eq!(summary["stopped_by"], "disconnected");
    let n = u(&summary, "samples") as usize;
    assert!(n > 50);
    let (_, rows, _) = read_log(&log);
    assert_counter_from_zero(&rows, n);
    terminate(&dev.child);
    wait(&mut dev.child, Duration::from_secs(10));
}

#[test]
fn an_existing_log_is_not_overwritten_and_append_checks_columns() {
    let dir = Dir::new("rec-exists");
    let log = dir.path("log.csv");
    std::fs::write(&log, "host_time_s,ax,ay,az\n1.0,1,2,3\n").unwrap();
    let mut dev = device(&["--rate", "200"]);
    let port = dev.path.to_str().unwrap().to_string();
    let (status, _, err) = finish(
        record_from(&port, &log, &["--samples", "5"]),
        Duration::from_secs(20),
    );
    assert_eq!(status.code(), Some(2));
    assert!(err.contains("exists") && err.contains("--force"), "{err}");
    let (status, _, err) = finish(
        record_from(&port, &log, &["--append", "--columns", "mx,my,mz"]),
        Duration::from_secs(20),
    );
    assert_eq!(status.code(), Some(2));
    assert!(err.contains("ax,ay,az"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&log).unwrap(),
        "host_time_s,ax,ay,az\n1.0,1,2,3\n"
    );
    let (status, summary, err) = finish(
        record_from(&port, &log, &["--append", "--samples", "5"]),
        Duration::from_secs(20),
    );
    assert!(status.success(), "{err}");
    assert_eq!(u(&summary, "samples"), 5);
    let (header, rows, _) = read_log(&log);
    assert_eq!(header, ["host_time_s", "ax", "ay", "az"]);
    assert_eq!(rows.len(), 6);
    terminate(&dev.child);
    wait(&mut dev.child, Duration::from_secs(10));
}
