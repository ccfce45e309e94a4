//! A simulated sensor board on a pseudo-terminal (`imucal sim device`): anyone can try
//! `imucal record` without hardware, and the tests can check exactly which samples arrived.
//!
//! The device opens a pty, sets it raw, reports the slave's path and streams lines in the lab
//! firmware's format, `%d, %d, %d\r\n` (accelerometer counts) or nine columns (accelerometer,
//! gyroscope, magnetometer counts), optionally preceded by a sample counter.
//!
//! **Values.** A seeded random tumble: the board turns at an angular rate `w` (rad/s) drawn
//! uniformly in `[-1, 1]^3` and redrawn every second; its attitude `R` (body to NED) follows
//! `R <- R exp([w dt]x)`. Counts are `round(16384 * R^T g)` with `g = [0, 0, 1]` g plus
//! Gaussian noise of 8 LSB, `round(131 * w_deg_s)` plus 2 LSB noise, and
//! `round(R^T m / 0.15)` with `m = [22.770, 5.329, 41.5102]` µT plus 2 LSB noise, for the
//! ICM-20948 / MPU-9250 at ±2 g, ±250 deg/s. The same seed gives the same values; the counter
//! (`--counter`) makes every sample identifiable.
//!
//! **Pacing.** Sample `k` is due at `t0 + k / rate` (plus the time spent paused or vanished):
//! absolute deadlines, so the rate never drifts. The device wakes once per period, or once per
//! millisecond above 1 kHz, and writes every sample that is due in one write.
//!
//! **Faults.** Garbage lines (text or binary noise, never a row of numbers) before a sample
//! with probability `garbage`; CR-only line endings; a fragment of a line first on every new
//! pty (as when a port is opened while a device is printing); a pause; and a vanish: the pty
//! master is closed (readers see a hang-up / `EIO`), and after a while a new pty appears,
//! under a new name that the `link` symlink follows.

use std::fs::File;
use std::io::Write;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use super::port::set_raw;
use crate::error::{Error, Result};

/// A stretch of the run: starting `at` after the start, lasting `length`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Start, from the start of the run.
    pub at: Duration,
    /// How long.
    pub length: Duration,
}

/// How the simulated device behaves.
#[derive(Debug, Clone)]
pub struct DeviceOptions {
    /// Samples per second.
    pub rate_hz: f64,
    /// Sensor fields per line: 3 (accelerometer) or 9 (accelerometer, gyroscope,
    /// magnetometer).
    pub fields: usize,
    /// Print the sample number (0, 1, 2, ...) as an extra first field.
    pub counter: bool,
    /// Seed of the values and the faults.
    pub seed: u64,
    /// Probability of a garbage line before each sample, in `[0, 1]`.
    pub garbage: f64,
    /// End lines with CR alone instead of CRLF.
    pub cr_only: bool,
    /// Start every new pty with the tail of a line.
    pub partial_first: bool,
    /// Stop sending for a while (the sample clock stops too).
    pub pause: Option<Window>,
    /// Close the pty for a while, then open a new one (the sample clock stops too).
    pub vanish: Option<Window>,
    /// Stop after this many samples.
    pub samples: Option<u64>,
    /// Stop after this long.
    pub duration: Option<Duration>,
    /// Keep a symlink here to the current pty (removed while vanished).
    pub link: Option<PathBuf>,
    /// Give the sensors the fixed errors of [`DISTORTION`] (offsets, gains, soft iron),
    /// whose perfect calibration `imucal sim device --truth` writes.
    pub distorted: bool,
    /// Turn as a hand tumbling the board does, at up to [`HAND_RATE`] rad/s about each axis
    /// (instead of 1 rad/s): the magnetometer's directions cover the sphere in about a
    /// minute.
    pub hand: bool,
    /// A side of the board (a unit vector in its axes) that never faces a field: a turn
    /// that would bring gravity or the magnetic field within [`AVOID_DEG`] of it is turned
    /// back (the angular rate reversed).
    pub avoid: Option<[f64; 3]>,
}

/// The fixed sensor errors of a distorted device ([`DeviceOptions::distorted`]): a sensor
/// reads `A·v + b` (physical units, then counts), `v` the true field in the board's axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distortion {
    /// The accelerometer's `A` (symmetric: gains and cross-axis coupling).
    pub accel_matrix: [[f64; 3]; 3],
    /// The accelerometer's `b`, g.
    pub accel_offset: [f64; 3],
    /// The magnetometer's `A` (soft iron, gains).
    pub mag_matrix: [[f64; 3]; 3],
    /// The magnetometer's `b` (hard iron), µT.
    pub mag_offset: [f64; 3],
}

/// The errors of a distorted device.
pub const DISTORTION: Distortion = Distortion {
    accel_matrix: [
        [1.01, 0.005, 0.0],
        [0.005, 0.99, -0.004],
        [0.0, -0.004, 1.015],
    ],
    accel_offset: [0.02, -0.015, 0.03],
    mag_matrix: [[1.05, 0.03, -0.02], [0.03, 0.97, 0.04], [-0.02, 0.04, 1.02]],
    mag_offset: [12.0, -8.0, 5.0],
};

/// The largest angular rate about each axis of the hand motion ([`DeviceOptions::hand`]),
/// rad/s.
pub const HAND_RATE: f64 = 2.0;

/// How close (degrees) a field comes at most to the side [`DeviceOptions::avoid`] names.
pub const AVOID_DEG: f64 = 60.0;

/// The accelerometer's counts per g (ICM-20948, MPU-9250 at ±2 g).
pub const ACCEL_LSB_PER_G: f64 = 16384.0;
/// The magnetometer's µT per count (AK09916, AK8963).
pub const MAG_UT_PER_LSB: f64 = 0.15;
/// The magnetic field the board turns in (north, east, down), µT.
pub const FIELD_NED_UT: [f64; 3] = [22.770, 5.329, 41.5102];

impl DeviceOptions {
    fn check(&self) -> Result<()> {
        if let Some(link) = &self.link {
            check_link_free(link)?;
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 100_000.0) {
            return Err(Error::Input(format!(
                "--rate {} must be more than 0 and at most 100000 Hz",
                self.rate_hz
            )));
        }
        if self.fields != 3 && self.fields != 9 {
            return Err(Error::Input(format!(
                "--format {} must be 3 or 9 (fields per line)",
                self.fields
            )));
        }
        if !(0.0..=1.0).contains(&self.garbage) {
            return Err(Error::Input(format!(
                "--garbage {} must be a fraction between 0 and 1",
                self.garbage
            )));
        }
        Ok(())
    }
}

/// What the device sent (printed by `imucal sim device` when it ends).
#[derive(Debug, Clone, Serialize)]
pub struct DeviceSummary {
    /// Complete sample lines written to the pty; with `--counter` they are numbered
    /// `0..samples_sent`.
    pub samples_sent: u64,
    /// Garbage lines written.
    pub garbage_lines: u64,
    /// Line fragments written at the start of a pty.
    pub partial_lines: u64,
    /// The ptys opened, in order.
    pub ptys: Vec<PathBuf>,
    /// Seconds the device ran.
    pub duration_s: f64,
}

/// Parses a side of the board for [`DeviceOptions::avoid`]: `+x`, `-x`, ... `-z` (a unit
/// vector in the board's axes).
pub fn parse_side(text: &str) -> Result<[f64; 3]> {
    let t = text.trim();
    let (sign, axis) = match t.split_at_checked(1) {
        Some(("+", a)) => (1.0, a),
        Some(("-", a)) => (-1.0, a),
        _ => (1.0, t),
    };
    let k = ["x", "y", "z"]
        .iter()
        .position(|a| *a == axis)
        .ok_or_else(|| {
            Error::Input(format!(
                "--avoid {text:?}: expected a side of the board: +x, -x, +y, -y, +z or -z"
            ))
        })?;
    let mut v = [0.0; 3];
    v[k] = sign;
    Ok(v)
}

/// Parses `SECONDS@AT` (a pause: `0.5@2` pauses for 0.5 s at 2 s).
pub fn parse_pause(text: &str) -> Result<Window> {
    parse_window(text, '@', true)
        .ok_or_else(|| Error::Input(format!("--pause {text:?}: expected SECONDS@AT, e.g. 0.5@2")))
}

/// Parses `AT:FOR` (a vanish: `2:1` vanishes at 2 s for 1 s).
pub fn parse_vanish(text: &str) -> Result<Window> {
    parse_window(text, ':', false)
        .ok_or_else(|| Error::Input(format!("--vanish {text:?}: expected AT:FOR, e.g. 2:1")))
}

fn parse_window(text: &str, sep: char, length_first: bool) -> Option<Window> {
    let (a, b) = text.split_once(sep)?;
    let secs = |s: &str| -> Option<Duration> {
        let v: f64 = s.trim().parse().ok()?;
        (v.is_finite() && (0.0..1e9).contains(&v)).then(|| Duration::from_secs_f64(v))
    };
    let (a, b) = (secs(a)?, secs(b)?);
    Some(if length_first {
        Window { at: b, length: a }
    } else {
        Window { at: a, length: b }
    })
}

/// The seeded tumble that produces the counts.
struct Tumble {
    rng: ChaCha8Rng,
    r: [[f64; 3]; 3],
    w: [f64; 3],
    dt: f64,
    per_second: u64,
    k: u64,
    distorted: bool,
    avoid: Option<[f64; 3]>,
    /// The largest angular rate about each axis, rad/s.
    turn: f64,
}

/// What changes a tumble from the default one.
#[derive(Debug, Clone, Copy, Default)]
struct TumbleOptions {
    distorted: bool,
    avoid: Option<[f64; 3]>,
    hand: bool,
}

/// `A·v + b`.
fn affine(a: &[[f64; 3]; 3], v: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|j| a[i][j] * v[j]).sum::<f64>() + b[i])
}

const GYRO_LSB_PER_DPS: f64 = 131.0;

impl Tumble {
    fn new(seed: u64, rate_hz: f64, opts: &TumbleOptions) -> Tumble {
        Tumble {
            rng: ChaCha8Rng::seed_from_u64(seed),
            r: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            w: [0.0; 3],
            dt: 1.0 / rate_hz,
            per_second: (rate_hz.round() as u64).max(1),
            k: 0,
            distorted: opts.distorted,
            avoid: opts.avoid,
            turn: if opts.hand { HAND_RATE } else { 1.0 },
        }
    }

    /// The next sample's nine counts: accel, gyro, mag.
    fn next(&mut self) -> [i64; 9] {
        if self.k.is_multiple_of(self.per_second) {
            for w in &mut self.w {
                *w = self.rng.random_range(-1.0..=1.0) * self.turn;
            }
        }
        self.k += 1;
        let next = mat_mul(&self.r, &rodrigues(self.w.map(|w| w * self.dt)));
        match self.avoid {
            Some(side) if refuse(&self.r, &next, side) => {
                self.w = self.w.map(|w| -w);
            }
            _ => self.r = next,
        }
        if self.k.is_multiple_of(1024) {
            orthonormalize(&mut self.r);
        }
        let mut g_body = mat_t_vec(&self.r, [0.0, 0.0, 1.0]);
        let mut m_body = mat_t_vec(&self.r, FIELD_NED_UT);
        if self.distorted {
            let d = DISTORTION;
            g_body = affine(&d.accel_matrix, g_body, d.accel_offset);
            m_body = affine(&d.mag_matrix, m_body, d.mag_offset);
        }
        let noise = |rng: &mut ChaCha8Rng, sd: f64| {
            Normal::new(0.0, sd)
                .map(|n| n.sample(rng))
                .unwrap_or_default()
        };
        let mut out = [0i64; 9];
        for i in 0..3 {
            out[i] = (ACCEL_LSB_PER_G * g_body[i] + noise(&mut self.rng, 8.0)).round() as i64;
            out[3 + i] = (GYRO_LSB_PER_DPS * self.w[i].to_degrees() + noise(&mut self.rng, 2.0))
                .round() as i64;
            out[6 + i] = (m_body[i] / MAG_UT_PER_LSB + noise(&mut self.rng, 2.0)).round() as i64;
        }
        out
    }
}

/// The cosine of the angle between `side` and the nearer of gravity and the magnetic
/// field, in the board's axes at attitude `r`.
fn closeness(r: &[[f64; 3]; 3], side: [f64; 3]) -> f64 {
    [[0.0, 0.0, 1.0], FIELD_NED_UT]
        .iter()
        .map(|f| {
            let v = mat_t_vec(r, *f);
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            (v[0] * side[0] + v[1] * side[1] + v[2] * side[2]) / n
        })
        .fold(-1.0, f64::max)
}

/// Whether the turn from `r` to `next` is refused: it brings a field within [`AVOID_DEG`]
/// of `side`, and nearer to it than before (a start inside that cap turns out of it).
fn refuse(r: &[[f64; 3]; 3], next: &[[f64; 3]; 3], side: [f64; 3]) -> bool {
    let c = closeness(next, side);
    c > AVOID_DEG.to_radians().cos() && c > closeness(r, side)
}

fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn mat_t_vec(a: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|j| (0..3).map(|i| a[i][j] * v[i]).sum())
}

/// `exp([v]x)`: the rotation by `|v|` radians about `v`.
fn rodrigues(v: [f64; 3]) -> [[f64; 3]; 3] {
    let th = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let (s, c) = if th < 1e-12 {
        (1.0, 0.5)
    } else {
        (th.sin() / th, (1.0 - th.cos()) / (th * th))
    };
    let k = [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]];
    let k2 = mat_mul(&k, &k);
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = f64::from(u8::from(i == j)) + s * k[i][j] + c * k2[i][j];
        }
    }
    r
}

/// Gram-Schmidt on the rows, against rounding drift.
fn orthonormalize(r: &mut [[f64; 3]; 3]) {
    let norm = |v: [f64; 3]| {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|x| x / n)
    };
    let x = norm(r[0]);
    let d = x[0] * r[1][0] + x[1] * r[1][1] + x[2] * r[1][2];
    let y = norm([r[1][0] - d * x[0], r[1][1] - d * x[1], r[1][2] - d * x[2]]);
    let z = [
        x[1] * y[2] - x[2] * y[1],
        x[2] * y[0] - x[0] * y[2],
        x[0] * y[1] - x[1] * y[0],
    ];
    *r = [x, y, z];
}

/// An open pseudo-terminal: the master we write, and a slave we hold open so that bytes
/// written before a reader opens it wait in the buffer instead of failing.
struct Pty {
    master: File,
    slave: OwnedFd,
    path: PathBuf,
}

impl Pty {
    fn open() -> Result<Pty> {
        let (mut m, mut s): (RawFd, RawFd) = (-1, -1);
        // SAFETY: m and s are valid out-pointers; name, termios and winsize may be null.
        let rc = unsafe {
            libc::openpty(
                &mut m,
                &mut s,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
            )
        };
        if rc != 0 {
            return Err(Error::io("openpty", std::io::Error::last_os_error()));
        }
        // SAFETY: openpty returned two new descriptors that nothing else owns.
        let (master, slave) = unsafe { (File::from_raw_fd(m), OwnedFd::from_raw_fd(s)) };
        let mut name = [0 as libc::c_char; 256];
        // SAFETY: name is a writable buffer of the given length.
        if unsafe { libc::ttyname_r(slave.as_raw_fd(), name.as_mut_ptr(), name.len()) } != 0 {
            return Err(Error::io("ttyname", std::io::Error::last_os_error()));
        }
        // SAFETY: ttyname_r wrote a NUL-terminated string into name.
        let cstr = unsafe { std::ffi::CStr::from_ptr(name.as_ptr()) };
        let path = PathBuf::from(cstr.to_string_lossy().into_owned());
        set_raw(slave.as_raw_fd(), None, &path)?;
        for fd in [master.as_raw_fd(), slave.as_raw_fd()] {
            // SAFETY: fd is open; F_SETFD / F_SETFL with flags are plain fcntl calls.
            unsafe {
                libc::fcntl(fd, libc::F_SETFD, libc::FD_CLOEXEC);
            }
        }
        // SAFETY: as above.
        unsafe {
            let fl = libc::fcntl(master.as_raw_fd(), libc::F_GETFL);
            libc::fcntl(master.as_raw_fd(), libc::F_SETFL, fl | libc::O_NONBLOCK);
        }
        Ok(Pty {
            master,
            slave,
            path,
        })
    }

    /// Bytes written but not yet read by the slave's readers.
    fn unread(&self) -> usize {
        let mut n: libc::c_int = 0;
        // SAFETY: FIONREAD writes one c_int.
        let rc = unsafe { libc::ioctl(self.slave.as_raw_fd(), libc::FIONREAD, &mut n) };
        if rc == 0 {
            n.max(0) as usize
        } else {
            0
        }
    }

    /// Waits (up to `limit`) until readers have taken everything written.
    fn drain(&self, limit: Duration, stop: &AtomicBool) {
        let end = Instant::now() + limit;
        let mut quiet = 0;
        while Instant::now() < end && !stop.load(Ordering::SeqCst) && quiet < 2 {
            std::thread::sleep(Duration::from_millis(10));
            quiet = if self.unread() == 0 { quiet + 1 } else { 0 };
        }
    }

    /// Writes all of `bytes`, waiting while the buffer is full; returns how many were written
    /// (fewer only if `stop` was raised or `deadline` passed).
    fn write_all(&mut self, bytes: &[u8], stop: &AtomicBool, deadline: Option<Instant>) -> usize {
        let mut done = 0;
        while done < bytes.len() {
            match self.master.write(&bytes[done..]) {
                Ok(n) => done += n,
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    if stop.load(Ordering::SeqCst) || deadline.is_some_and(|d| Instant::now() >= d)
                    {
                        break;
                    }
                    let mut pfd = libc::pollfd {
                        fd: self.master.as_raw_fd(),
                        events: libc::POLLOUT,
                        revents: 0,
                    };
                    // SAFETY: one valid pollfd.
                    unsafe { libc::poll(&mut pfd, 1, 50) };
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(_) => break,
            }
        }
        done
    }
}

/// Refuses a `--link` path that holds anything but a symbolic link to a terminal device (the
/// kind this simulator leaves, dangling once its pty is gone): the link is replaced and
/// finally removed, so a user's file, directory or other link there would be lost.
fn check_link_free(link: &Path) -> Result<()> {
    let Ok(meta) = std::fs::symlink_metadata(link) else {
        return Ok(());
    };
    if meta.file_type().is_symlink() {
        let to = std::fs::read_link(link).map_err(|e| Error::io(link, e))?;
        if to.starts_with("/dev/") {
            return Ok(());
        }
        return Err(Error::Input(format!(
            "--link {} is a symbolic link to {}, not one to a pseudo-terminal that imucal sim \
             device made; remove it or choose another path",
            link.display(),
            to.display()
        )));
    }
    let kind = if meta.is_dir() {
        "a directory"
    } else {
        "a file"
    };
    Err(Error::Input(format!(
        "--link {} exists and is {kind}, which the link would replace; remove it or choose \
         another path",
        link.display()
    )))
}

fn set_link(link: &Path, target: &Path) -> Result<()> {
    let mut tmp = link.as_os_str().to_owned();
    tmp.push(format!(".{}.tmp", std::process::id()));
    let tmp = PathBuf::from(tmp);
    let _ = std::fs::remove_file(&tmp);
    std::os::unix::fs::symlink(target, &tmp).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, link).map_err(|e| Error::io(link, e))
}

fn remove_link(link: &Path) -> Result<()> {
    match std::fs::remove_file(link) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::io(link, e)),
        _ => Ok(()),
    }
}

/// Sleeps for `d`, waking early if `stop` is raised; returns the time actually slept.
fn sleep_for(d: Duration, stop: &AtomicBool) -> Duration {
    let t = Instant::now();
    while t.elapsed() < d && !stop.load(Ordering::SeqCst) {
        std::thread::sleep((d - t.elapsed()).min(Duration::from_millis(20)));
    }
    t.elapsed()
}

/// The stream's text generator: sample lines, garbage, fragments.
struct Lines {
    tumble: Tumble,
    faults: ChaCha8Rng,
    opts: DeviceOptions,
    k: u64,
}

impl Lines {
    fn ending(&self) -> &'static str {
        if self.opts.cr_only {
            "\r"
        } else {
            "\r\n"
        }
    }

    fn sample(&mut self, out: &mut String) {
        let v = self.tumble.next();
        let mut first = true;
        if self.opts.counter {
            out.push_str(&self.k.to_string());
            first = false;
        }
        for x in &v[..self.opts.fields] {
            if !first {
                out.push_str(", ");
            }
            out.push_str(&x.to_string());
            first = false;
        }
        out.push_str(self.ending());
        self.k += 1;
    }

    /// A line that is not a row of numbers: a status message or binary noise.
    fn garbage(&mut self) -> Vec<u8> {
        const MESSAGES: [&str; 3] = ["ICM-20948 ready", "WHO_AM_I=0xEA", "i2c: NACK, retrying"];
        let mut g: Vec<u8> = if self.faults.random_bool(0.5) {
            MESSAGES[self.faults.random_range(0..MESSAGES.len())]
                .as_bytes()
                .to_vec()
        } else {
            let n = self.faults.random_range(1..24);
            let mut b = vec![b'#'];
            b.extend((0..n).map(|_| loop {
                let c: u8 = self.faults.random();
                if !(c.is_ascii_digit() || c == b'\r' || c == b'\n') {
                    break c;
                }
            }));
            b
        };
        g.extend_from_slice(self.ending().as_bytes());
        g
    }

    /// The tail of a line, as seen when a port opens mid-line.
    fn fragment(&mut self) -> Vec<u8> {
        let mut t = String::new();
        let mut other = Tumble::new(
            self.faults.random(),
            self.opts.rate_hz,
            &TumbleOptions::default(),
        );
        let v = other.next();
        for x in &v[..self.opts.fields] {
            t.push_str(&format!("{x}, "));
        }
        t.truncate(t.len() - 2);
        let cut = self.faults.random_range(1..t.len());
        let mut b = t.as_bytes()[cut..].to_vec();
        b.extend_from_slice(self.ending().as_bytes());
        b
    }
}

/// Runs the device until its limit or `stop`. `on_pty` is told the path of every new pty (the
/// CLI prints it). Without a limit it runs until `stop`.
pub fn run_device(
    opts: &DeviceOptions,
    stop: &AtomicBool,
    on_pty: &mut dyn FnMut(&Path) -> Result<()>,
) -> Result<DeviceSummary> {
    opts.check()?;
    let mut lines = Lines {
        tumble: Tumble::new(
            opts.seed,
            opts.rate_hz,
            &TumbleOptions {
                distorted: opts.distorted,
                avoid: opts.avoid,
                hand: opts.hand,
            },
        ),
        faults: ChaCha8Rng::seed_from_u64(opts.seed ^ 0x5eed_fa17),
        opts: opts.clone(),
        k: 0,
    };
    let mut summary = DeviceSummary {
        samples_sent: 0,
        garbage_lines: 0,
        partial_lines: 0,
        ptys: Vec::new(),
        duration_s: 0.0,
    };
    let tick = Duration::from_secs_f64((1.0 / opts.rate_hz).max(1e-3));
    let t0 = Instant::now();
    let end = opts.duration.map(|d| t0 + d);
    let mut offset = Duration::ZERO;
    let mut pause = opts.pause;
    let mut vanish = opts.vanish;
    let mut pty = Some(new_pty(opts, &mut lines, &mut summary, stop, on_pty)?);
    let mut batch = String::new();
    let mut ends: Vec<usize> = Vec::new();
    loop {
        let now = Instant::now();
        let wall = now - t0;
        if stop.load(Ordering::SeqCst)
            || end.is_some_and(|e| now >= e)
            || opts.samples.is_some_and(|n| lines.k >= n)
        {
            break;
        }
        if let Some(w) = pause.filter(|w| wall >= w.at) {
            offset += sleep_for(w.length, stop);
            pause = None;
            continue;
        }
        if let Some(w) = vanish.filter(|w| wall >= w.at) {
            let t = Instant::now();
            if let Some(p) = pty.take() {
                p.drain(Duration::from_secs(2), stop);
            }
            if let Some(link) = &opts.link {
                remove_link(link)?;
            }
            sleep_for(w.length, stop);
            if !stop.load(Ordering::SeqCst) {
                pty = Some(new_pty(opts, &mut lines, &mut summary, stop, on_pty)?);
            }
            offset += t.elapsed();
            vanish = None;
            continue;
        }
        let active = wall.saturating_sub(offset);
        let mut due = (active.as_secs_f64() * opts.rate_hz).floor() as u64 + 1;
        if let Some(n) = opts.samples {
            due = due.min(n);
        }
        batch.clear();
        ends.clear();
        while lines.k < due {
            if opts.garbage > 0.0 && lines.faults.random_bool(opts.garbage) {
                let g = lines.garbage();
                // Garbage may hold bytes that are not UTF-8; keep it out of the String.
                if let Some(p) = pty.as_mut() {
                    let sent = flush_batch(p, &mut batch, &mut ends, &mut summary, stop, end);
                    if !sent {
                        break;
                    }
                    if p.write_all(&g, stop, end) == g.len() {
                        summary.garbage_lines += 1;
                    }
                }
            }
            lines.sample(&mut batch);
            ends.push(batch.len());
        }
        if let Some(p) = pty.as_mut() {
            flush_batch(p, &mut batch, &mut ends, &mut summary, stop, end);
        }
        let next =
            t0 + offset + tick.mul_f64((active.as_secs_f64() / tick.as_secs_f64()).floor() + 1.0);
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        }
    }
    if let Some(p) = pty.take() {
        if !stop.load(Ordering::SeqCst) {
            p.drain(Duration::from_secs(2), stop);
        }
    }
    if let Some(link) = &opts.link {
        remove_link(link)?;
    }
    summary.duration_s = t0.elapsed().as_secs_f64();
    Ok(summary)
}

/// Writes the batch; counts the samples whose line was completely written. Returns whether
/// everything went out.
fn flush_batch(
    p: &mut Pty,
    batch: &mut String,
    ends: &mut Vec<usize>,
    summary: &mut DeviceSummary,
    stop: &AtomicBool,
    deadline: Option<Instant>,
) -> bool {
    let n = p.write_all(batch.as_bytes(), stop, deadline);
    summary.samples_sent += ends.iter().filter(|&&e| e <= n).count() as u64;
    let all = n == batch.len();
    batch.clear();
    ends.clear();
    all
}

fn new_pty(
    opts: &DeviceOptions,
    lines: &mut Lines,
    summary: &mut DeviceSummary,
    stop: &AtomicBool,
    on_pty: &mut dyn FnMut(&Path) -> Result<()>,
) -> Result<Pty> {
    let mut p = Pty::open()?;
    if let Some(link) = &opts.link {
        set_link(link, &p.path)?;
    }
    summary.ptys.push(p.path.clone());
    on_pty(&p.path)?;
    if opts.partial_first {
        let f = lines.fragment();
        if p.write_all(&f, stop, None) == f.len() {
            summary.partial_lines += 1;
        }
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_parse() {
        let p = parse_pause("0.5@2").unwrap();
        assert_eq!((p.at.as_secs_f64(), p.length.as_secs_f64()), (2.0, 0.5));
        let v = parse_vanish("3:1.5").unwrap();
        assert_eq!((v.at.as_secs_f64(), v.length.as_secs_f64()), (3.0, 1.5));
        assert!(parse_pause("2").is_err());
        assert!(parse_vanish("a:1").is_err());
    }

    /// The tumble's counts are physical: |accel| is 1 g = 16384 LSB and |mag| is the field's
    /// 51.5 µT / 0.15 within the noise, whatever the attitude, and the same seed repeats.
    #[test]
    fn tumble_counts_are_physical_and_seeded() {
        let mut a = Tumble::new(7, 1000.0, &TumbleOptions::default());
        let mut b = Tumble::new(7, 1000.0, &TumbleOptions::default());
        let field = FIELD_NED_UT.iter().map(|x| x * x).sum::<f64>().sqrt() / MAG_UT_PER_LSB;
        let mut tilt_seen = 0.0f64;
        for _ in 0..5000 {
            let v = a.next();
            assert_eq!(v, b.next());
            let n = |i: usize| (v[i..i + 3].iter().map(|&x| (x * x) as f64).sum::<f64>()).sqrt();
            assert!((n(0) - ACCEL_LSB_PER_G).abs() < 60.0, "{v:?}");
            assert!((n(6) - field).abs() < 10.0, "{v:?}");
            tilt_seen = tilt_seen.max((v[2] as f64 / ACCEL_LSB_PER_G).acos());
        }
        assert!(
            tilt_seen > 0.5,
            "the board does not tumble: {tilt_seen} rad"
        );
    }

    /// With `avoid` neither gravity nor the magnetic field comes within [`AVOID_DEG`] of
    /// that side (beyond the counts' noise), while a free tumble does.
    #[test]
    fn an_avoided_side_never_faces_a_field() {
        let side = parse_side("-z").unwrap();
        assert_eq!(side, [0.0, 0.0, -1.0]);
        assert!(parse_side("up").is_err());
        let nearest = |avoid| {
            let opts = TumbleOptions {
                avoid,
                hand: true,
                ..TumbleOptions::default()
            };
            let mut t = Tumble::new(3, 100.0, &opts);
            let mut worst = -1.0f64;
            for _ in 0..30_000 {
                let c = t.next();
                for v in [[c[0], c[1], c[2]], [c[6], c[7], c[8]]] {
                    let v = v.map(|x| x as f64);
                    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    worst = worst.max(-v[2] / n);
                }
            }
            worst.acos().to_degrees()
        };
        let kept = nearest(Some(side));
        assert!(
            kept > AVOID_DEG - 2.0,
            "a field came within {kept} deg of -z"
        );
        assert!(nearest(None) < 20.0, "a free tumble faces -z too");
    }
}
