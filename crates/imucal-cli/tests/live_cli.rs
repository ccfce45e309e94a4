//! `imucal live` on logs replayed with `--from`: the final calibration is `imucal fit`'s
//! (byte for byte apart from provenance), the events follow the session, a log that never
//! shows one side of the sensor names that side and ends not good (exit 3), and bad options
//! are refused before any work (exit 2).

use std::path::Path;

use serde_json::Value;

use crate::common::{imucal, p, Dir};

/// A simulated tumble of `n` samples (raw counts, `ax,ay,az,mx,my,mz`) and its truth.
fn tumble(dir: &Dir, n: usize, seed: u64) -> (std::path::PathBuf, std::path::PathBuf) {
    let (log, truth) = (dir.path("t.csv"), dir.path("truth.json"));
    let o = imucal(&[
        "sim",
        "tumble",
        "-n",
        &n.to_string(),
        "--seed",
        &seed.to_string(),
        "-o",
        p(&log),
        "--truth",
        p(&truth),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (log, truth)
}

fn json_without_provenance(path: &Path) -> Value {
    let mut v: Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("provenance");
    v
}

fn events(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Every sample replayed (`--until samples:N`, N the log's rows): the calibration file is
/// the one `imucal fit` writes for the same log, apart from provenance.
#[test]
fn fast_replay_writes_fits_calibration() {
    let dir = Dir::new("live-fast");
    let (log, _) = tumble(&dir, 4000, 5);
    let (live, fit) = (dir.path("live.json"), dir.path("fit.json"));
    let common = ["--columns", "mx,my,mz", "--profile", "icm20948"];
    let o = imucal(
        &[
            &["live", "--from", p(&log), "--fast", "--rate", "100"][..],
            &common,
            &["--until", "samples:4000", "-o", p(&live)],
        ]
        .concat(),
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = imucal(
        &[
            &["fit", p(&log), "--sensor", "mag"][..],
            &common,
            &["-o", p(&fit)],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        json_without_provenance(&live),
        json_without_provenance(&fit)
    );
    // The bytes too: the same keys in the same order, the same numbers.
    let strip = |path: &Path| {
        let text = std::fs::read_to_string(path).unwrap();
        let at = text.find("\"provenance\"").unwrap();
        text[..at].to_string()
    };
    assert_eq!(strip(&live), strip(&fit));
}

/// With `--until good` a full tumble ends by itself before the log does: the gaps fall in
/// the events, the last event is good with every criterion met, and the calibration is
/// within 1 degree of the truth.
#[test]
fn until_good_stops_by_itself_and_matches_the_truth() {
    let dir = Dir::new("live-good");
    let (log, truth) = tumble(&dir, 20000, 8);
    let (cal, ev) = (dir.path("mag.json"), dir.path("ev.jsonl"));
    let o = imucal(&[
        "--json",
        "live",
        "--from",
        p(&log),
        "--fast",
        "--rate",
        "100",
        "--columns",
        "mx,my,mz",
        "--profile",
        "icm20948",
        "--events",
        p(&ev),
        "-o",
        p(&cal),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["state"], "good");
    let n = summary["samples"].as_u64().unwrap();
    assert!(n < 20000, "stopped at {n} samples");
    let ev = events(&ev);
    let gaps: Vec<f64> = ev
        .iter()
        .map(|e| e["gaps_percent"].as_f64().unwrap())
        .collect();
    assert!(gaps[0] > 50.0 && *gaps.last().unwrap() < 10.0, "{gaps:?}");
    let last = ev.last().unwrap();
    assert_eq!(last["state"], "good");
    assert_eq!(last["unit"], "uT");
    assert_eq!(last["regions"].as_array().unwrap().len(), 100);
    for c in last["criteria"].as_array().unwrap() {
        assert_eq!(c["met"], true, "{c}");
    }
    let o = imucal(&["--json", "compare", p(&truth), p(&cal), "--sensor", "mag"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cmp: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(cmp["max_angle_error_deg"].as_f64().unwrap() < 1.0, "{cmp}");
}

/// A log whose magnetometer never pointed its -z side at the field: the advice names -z,
/// the session ends with the input, not good (exit 3), and says so.
#[test]
fn a_missing_side_is_named_and_ends_not_good() {
    let dir = Dir::new("live-missing");
    let (log, _) = tumble(&dir, 8000, 11);
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines = text.lines();
    let mut kept = vec![lines.next().unwrap().to_string()];
    // mz (raw counts) below -150: the -z side faced the field (the truth's offset is small).
    kept.extend(
        lines
            .filter(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap() > -150.0)
            .map(str::to_string),
    );
    let cut = dir.file("cut.csv", &(kept.join("\n") + "\n"));
    let (cal, ev) = (dir.path("mag.json"), dir.path("ev.jsonl"));
    let o = imucal(&[
        "live",
        "--from",
        p(&cut),
        "--fast",
        "--rate",
        "100",
        "--columns",
        "mx,my,mz",
        "--profile",
        "icm20948",
        "--events",
        p(&ev),
        "-o",
        p(&cal),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("ended before good"), "{err}");
    let last = events(&ev).pop().unwrap();
    assert_eq!(last["state"], "stopped");
    assert_eq!(last["missing"], "-z", "{last}");
    let advice = last["advice"].as_str().unwrap();
    assert!(advice.contains("-z side faces the field"), "{advice}");
}

/// Bad options are refused before any work, naming the option.
#[test]
fn bad_options_are_refused() {
    let dir = Dir::new("live-bad");
    let (log, _) = tumble(&dir, 300, 1);
    let kept = dir.file("kept.jsonl", "the user's own lines\n");
    for (args, want) in [
        (vec!["--rate", "100", "--events", p(&kept)], "--force"),
        (vec!["--until", "soon"], "--until"),
        (vec!["--until", "samples:0"], "--until"),
        (vec!["--timeout", "ten"], "duration"),
        (vec![], "--rate"),
    ] {
        let o = imucal(
            &[
                &["live", "--from", p(&log), "--columns", "mx,my,mz"][..],
                &args,
            ]
            .concat(),
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    assert_eq!(
        std::fs::read_to_string(&kept).unwrap(),
        "the user's own lines\n"
    );
    let o = imucal(&[
        "live",
        "--from",
        p(&log),
        "--fast",
        "--rate",
        "100",
        "-o",
        p(&log),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `imucal live --port` against `imucal sim device` on a pseudo-terminal (Unix only).
#[cfg(unix)]
mod pty {
    use std::io::{BufRead, BufReader};
    use std::path::{Path, PathBuf};
    use std::process::{Child, Command, Stdio};
    use std::time::{Duration, Instant};

    use serde_json::Value;

    use super::events;
    use crate::common::{imucal, p, Dir, BIN};

    /// A distorted device with its truth, turned by hand (`--motion hand`), on a pty.
    fn device(dir: &Dir, extra: &[&str]) -> (Child, PathBuf, PathBuf) {
        let truth = dir.path("truth.json");
        let mut child = Command::new(BIN)
            .args([
                "sim",
                "device",
                "--format",
                "9",
                "--motion",
                "hand",
                "--duration",
                "200",
            ])
            .args(["--truth", p(&truth)])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        (child, PathBuf::from(first.trim()), truth)
    }

    fn live(port: &Path, dir: &Dir, more: &[&str]) -> (Option<i32>, Vec<Value>, String) {
        let (ev, cal) = (dir.path("ev.jsonl"), dir.path("mag.json"));
        let mut child = Command::new(BIN)
            .args([
                "live",
                "--port",
                p(port),
                "--sensor",
                "mag",
                "--columns",
                "7,8,9",
            ])
            .args(["--profile", "icm20948", "--events", p(&ev), "-o", p(&cal)])
            .args(["--save-raw", p(&dir.path("raw.csv"))])
            .args(more)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let t = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if t.elapsed() > Duration::from_secs(190) {
                let _ = child.kill();
                panic!("imucal live did not end within 190 s");
            }
            std::thread::sleep(Duration::from_millis(100));
        };
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        (status.code(), events(&ev), err)
    }

    /// `--until good` ends by itself as the gaps fall; the calibration is within 1 degree of
    /// the device's truth, and every sample taken is in the raw log.
    #[test]
    fn a_device_session_stops_when_good_and_matches_the_truth() {
        let dir = Dir::new("live-pty-good");
        let (mut dev, port, truth) = device(&dir, &[]);
        let (code, ev, err) = live(&port, &dir, &["--until", "good"]);
        let _ = dev.kill();
        let _ = dev.wait();
        assert_eq!(code, Some(0), "{err}");
        let gaps: Vec<f64> = ev
            .iter()
            .map(|e| e["gaps_percent"].as_f64().unwrap())
            .collect();
        assert!(gaps[0] > 50.0 && *gaps.last().unwrap() < 10.0, "{gaps:?}");
        assert!(
            gaps.windows(50).any(|w| w[49] < w[0]),
            "the gaps never fell"
        );
        let last = ev.last().unwrap();
        assert_eq!(last["state"], "good");
        let raw = std::fs::read_to_string(dir.path("raw.csv")).unwrap();
        assert!(
            raw.starts_with("host_time_s,c1,"),
            "{}",
            &raw[..40.min(raw.len())]
        );
        assert!(raw.lines().count() > last["samples"].as_u64().unwrap() as usize);
        let cal = dir.path("mag.json");
        let o = imucal(&["--json", "compare", p(&truth), p(&cal), "--sensor", "mag"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let cmp: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(cmp["max_angle_error_deg"].as_f64().unwrap() < 1.0, "{cmp}");
    }

    /// A device whose -z side never faces the field: the advice names -z, and the session
    /// is not good when --timeout passes (exit 3), the raw lines and the determined
    /// calibration still written.
    #[test]
    fn an_avoided_side_is_named_and_times_out_not_good() {
        let dir = Dir::new("live-pty-avoid");
        let (mut dev, port, _) = device(&dir, &["--avoid", "-z"]);
        let (code, ev, err) = live(&port, &dir, &["--timeout", "40"]);
        let _ = dev.kill();
        let _ = dev.wait();
        assert_eq!(code, Some(3), "{err}");
        let last = ev.last().unwrap();
        assert_eq!(last["state"], "timeout");
        assert_eq!(last["missing"], "-z", "{last}");
        let advice = last["advice"].as_str().unwrap();
        assert!(advice.contains("its -z side faces the field"), "{advice}");
        assert!(dir.path("raw.csv").exists());
        assert!(err.contains("ended before good"), "{err}");
    }
}

/// One HTTP/1.1 request to the page's server; the whole answer (status line, head and body)
/// up to `limit` bytes.
fn http(addr: &str, request: &str, limit: usize) -> String {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(std::time::Duration::from_secs(10)))
        .unwrap();
    s.write_all(request.as_bytes()).unwrap();
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    while got.len() < limit {
        match s.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => got.extend_from_slice(&buf[..n]),
        }
    }
    String::from_utf8_lossy(&got).into_owned()
}

/// `--serve`: the URL is printed on stderr; with its token the page (200) and the event
/// stream (the session's updates, the page snapshot with its view) answer, without it 403; the
/// page's Stop button (POST /stop) ends the session as Ctrl-C would (stopped, exit 3), and a
/// remote address is refused without --allow-remote (exit 2) before any work.
#[test]
fn the_browser_view_serves_the_session_and_its_stop_button_ends_it() {
    use std::io::BufRead;
    let d = Dir::new("live-serve");
    let (log, _) = tumble(&d, 6000, 5);
    let cal = d.path("mag.json");
    let mut child = crate::common::command()
        .args([
            "live",
            "--from",
            p(&log),
            "--rate",
            "100",
            "--columns",
            "mx,my,mz",
        ])
        .args([
            "--until",
            "samples:1000000",
            "--timeout",
            "50",
            "-o",
            p(&cal),
        ])
        .args(["--serve", "127.0.0.1:0", "--no-browser", "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(err.read_line(&mut line).unwrap() > 0, "no URL printed");
        if let Some(u) = line.trim().strip_prefix("the session's page: ") {
            break u.to_string();
        }
    };
    let rest = url.strip_prefix("http://").unwrap();
    let (addr, query) = rest.split_once('/').unwrap();
    let host = format!("Host: {addr}\r\nConnection: close\r\n\r\n");
    let page = http(addr, &format!("GET /{query} HTTP/1.1\r\n{host}"), 1 << 22);
    assert!(
        page.starts_with("HTTP/1.1 200"),
        "{}",
        &page[..page.len().min(200)]
    );
    assert!(page.contains("id=\"coverage\""));
    let refused = http(addr, &format!("GET / HTTP/1.1\r\n{host}"), 4096);
    assert!(refused.starts_with("HTTP/1.1 403"), "{refused}");
    let token = query.trim_start_matches("?token=");
    let stream = http(
        addr,
        &format!("GET /events?token={token} HTTP/1.1\r\n{host}"),
        1 << 16,
    );
    let data = stream
        .lines()
        .find_map(|l| l.strip_prefix("data: "))
        .unwrap_or_else(|| panic!("no event in {}", &stream[..stream.len().min(300)]));
    let snap: Value = match serde_json::from_str(data) {
        Ok(v) => v,
        Err(_) => {
            // A snapshot longer than what was read: its start is still the page's object.
            assert!(
                data.starts_with("{\"t_s\":"),
                "{}",
                &data[..data.len().min(200)]
            );
            Value::Null
        }
    };
    if !snap.is_null() {
        assert_eq!(snap["mode"], "tumble");
        assert!(snap["view"]["raw"].as_array().is_some(), "{snap}");
    }
    let stop = format!(
        "POST /stop?token={token} HTTP/1.1\r\n{}",
        host.replace("\r\n\r\n", "\r\nContent-Length: 0\r\n\r\n")
    );
    let answer = http(addr, &stop, 4096);
    assert!(answer.starts_with("HTTP/1.1 2"), "{answer}");
    let start = std::time::Instant::now();
    let status = child.wait().unwrap();
    assert!(start.elapsed() < std::time::Duration::from_secs(20));
    assert_eq!(status.code(), Some(3));
    let mut out = String::new();
    std::io::Read::read_to_string(&mut child.stdout.take().unwrap(), &mut out).unwrap();
    let summary: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(summary["state"], "stopped", "{summary}");
    let o = imucal(&[
        "live",
        "--from",
        p(&log),
        "--fast",
        "--rate",
        "100",
        "--serve",
        "0.0.0.0:0",
        "--no-browser",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--allow-remote"));
}

/// The full-screen view on a pseudo-terminal: `live --from` with standard input, output and
/// error on a pty enters the alternate screen, draws the coverage map at least 5 times a
/// second, stops on `q` (exit 3:
/// stopped before good) and leaves the terminal as it found it.
#[cfg(unix)]
mod terminal_view {
    use std::io::{Read, Write};
    use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
    use std::process::{Command, Stdio};
    use std::sync::{Arc, Mutex};
    use std::time::{Duration, Instant};

    use crate::common::{imucal, p, Dir, BIN};

    /// A pty of 80 x 24: (master, slave).
    fn pty() -> (OwnedFd, OwnedFd) {
        let (mut master, mut slave) = (-1, -1);
        let size = libc::winsize {
            ws_row: 24,
            ws_col: 80,
            ws_xpixel: 0,
            ws_ypixel: 0,
        };
        // SAFETY: openpty writes two descriptors; the name pointer may be null, the termios
        // pointer is null (defaults) and the winsize pointer points to a live value.
        let rc = unsafe {
            libc::openpty(
                &mut master,
                &mut slave,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                &size as *const libc::winsize as *mut libc::winsize,
            )
        };
        assert_eq!(rc, 0, "openpty: {}", std::io::Error::last_os_error());
        // SAFETY: openpty returned two new descriptors that nothing else owns.
        unsafe { (OwnedFd::from_raw_fd(master), OwnedFd::from_raw_fd(slave)) }
    }

    fn local_flags(fd: &OwnedFd) -> libc::tcflag_t {
        // SAFETY: termios is plain data; tcgetattr fills it for a valid descriptor.
        let mut t: libc::termios = unsafe { std::mem::zeroed() };
        assert_eq!(unsafe { libc::tcgetattr(fd.as_raw_fd(), &mut t) }, 0);
        t.c_lflag
    }

    fn seen(screen: &Mutex<Vec<u8>>, want: &str) -> bool {
        let s = screen.lock().unwrap();
        String::from_utf8_lossy(&s).contains(want)
    }

    #[test]
    fn the_view_draws_the_map_stops_on_q_and_restores_the_terminal() {
        let dir = Dir::new("live-terminal-view");
        // Directions within 90 degrees of one: half the sphere stays empty, never good.
        let log = dir.path("half.csv");
        let o = imucal(
            &[
                "sim", "tumble", "-n", "20000", "--cap", "90", "--seed", "11",
            ]
            .into_iter()
            .chain(["-o", p(&log)])
            .collect::<Vec<_>>(),
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (master, slave) = pty();
        let before = local_flags(&slave);
        assert_ne!(before & libc::ICANON, 0);
        let mut child = Command::new(BIN)
            .args(["live", "--from", p(&log), "--rate", "100"])
            .args(["--columns", "mx,my,mz", "--profile", "icm20948"])
            .stdin(Stdio::from(slave.try_clone().unwrap()))
            .stdout(Stdio::from(slave.try_clone().unwrap()))
            .stderr(Stdio::from(slave.try_clone().unwrap()))
            .spawn()
            .unwrap();
        let screen = Arc::new(Mutex::new(Vec::new()));
        let mut reader = std::fs::File::from(master.try_clone().unwrap());
        let sink = Arc::clone(&screen);
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = reader.read(&mut buf) {
                if n == 0 {
                    break;
                }
                sink.lock().unwrap().extend_from_slice(&buf[..n]);
            }
        });
        let t = Instant::now();
        while !(seen(&screen, "\x1b[?1049h") && seen(&screen, "+z ") && seen(&screen, "samples ")) {
            assert!(
                t.elapsed() < Duration::from_secs(60),
                "no view within 60 s:\n{}",
                String::from_utf8_lossy(&screen.lock().unwrap())
            );
            assert!(
                child.try_wait().unwrap().is_none(),
                "imucal live ended before q"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        // At least 5 frames a second (one synchronized update each) while collecting.
        let frames = |screen: &Mutex<Vec<u8>>| {
            String::from_utf8_lossy(&screen.lock().unwrap())
                .matches("\x1b[?2026h")
                .count()
        };
        let (n0, t0) = (frames(&screen), Instant::now());
        std::thread::sleep(Duration::from_secs(2));
        let rate = (frames(&screen) - n0) as f64 / t0.elapsed().as_secs_f64();
        assert!(rate >= 5.0, "{rate:.1} frames a second");
        // Raw mode while the view is up.
        assert_eq!(local_flags(&slave) & (libc::ICANON | libc::ECHO), 0);
        std::fs::File::from(master.try_clone().unwrap())
            .write_all(b"q")
            .unwrap();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if t.elapsed() > Duration::from_secs(90) {
                let _ = child.kill();
                panic!("imucal live did not stop on q");
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        std::thread::sleep(Duration::from_millis(200));
        let text = String::from_utf8_lossy(&screen.lock().unwrap()).into_owned();
        assert_eq!(status.code(), Some(3), "{text}");
        let left = text
            .rfind("\x1b[?1049l")
            .expect("the alternate screen was not left");
        assert!(left > text.rfind("\x1b[?1049h").unwrap());
        assert!(
            text[left..].contains("ended before good (stopped)"),
            "the message after the view: {text}"
        );
        assert!(text.contains("\x1b[?25h"), "the cursor was not shown again");
        // Raw mode off: the terminal's line discipline is as it was.
        assert_eq!(local_flags(&slave), before);
    }
}
