//! `inspect`: what the reader understood of a log, and a guess of what the data is.
//!
//! One streaming pass computes per-column min, max, mean and `N − 1` standard deviation
//! ([`crate::stats::Running`]), spots a time column (strictly increasing values) and, for each
//! group of three data columns, the mean and spread of the Euclidean norm `|v| = √(x²+y²+z²)`.
//! The norm identifies the sensor: gravity is 1 g (16384 LSB at ±2 g for the InvenSense parts,
//! 1000 for the BNO055's 1 mg/LSB), the Earth's field 25–65 µT (≈170–430 LSB at 0.15 µT/LSB,
//! 400–1040 at the BNO055's 16 LSB/µT). MATLAB scripts are described array by array.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use serde::Serialize;

use super::decode::Decoded;
use super::matlab::{is_array_start, parse_matlab};
use super::parallel::BLOCK as PARALLEL_BLOCK;
use super::pick::triples;
use super::reader::{open_path, stream_runs};
use super::stream::{Mode, RowReader};
use super::table::{
    ArrayInfo, ReadError, ReadOptions, RecordKind, Scalar, SkippedColumn, SkippedLine, SKIPPED_KEPT,
};
use crate::error::Result;
use crate::profile::PROFILES;
use crate::stats::Running;

/// Statistics of one column.
#[derive(Debug, Clone, Serialize)]
pub struct ColumnStats {
    /// Column name.
    pub name: String,
    /// Values in the column.
    pub count: u64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (`N − 1`).
    pub std: f64,
}

/// A column that looks like time stamps.
#[derive(Debug, Clone, Serialize)]
pub struct TimeGuess {
    /// The file's 1-based field (as `--time-column` takes it); 0 for a time given by
    /// `--time-column` or `--rate`.
    pub column: usize,
    /// Its name.
    pub name: String,
    /// Last minus first value, in the column's unit.
    pub span: f64,
    /// Rows per unit of the column: `(n − 1) / span`.
    pub rows_per_unit: f64,
    /// What that means, e.g. `100.0 Hz if the column is in seconds`.
    pub hint: String,
}

/// The norm of three columns taken as a vector.
#[derive(Debug, Clone, Serialize)]
pub struct GroupGuess {
    /// The three columns.
    pub columns: Vec<String>,
    /// Mean of `|v|`.
    pub norm_mean: f64,
    /// `N − 1` standard deviation of `|v|`.
    pub norm_std: f64,
    /// Largest per-axis standard deviation divided by the mean norm.
    pub axis_spread: f64,
    /// `still`, `rotating` (orientation changes, norm steady) or `varying`.
    pub motion: String,
    /// Candidate interpretations, most likely first, each with its reasons.
    pub guesses: Vec<String>,
    /// The same, with the sensor each names and the score that ranks it.
    pub ranked: Vec<Guess>,
}

/// One interpretation of a column triple.
#[derive(Debug, Clone, Serialize)]
pub struct Guess {
    /// `accelerometer`, `gyroscope`, `magnetometer` or `unknown`.
    pub sensor: String,
    /// The sum of the clues' weights; higher is more likely.
    pub score: f64,
    /// What it is and why, e.g. `gyroscope at 131 LSB/(deg/s): ...; named like a gyroscope`.
    pub text: String,
}

/// Everything `imucal inspect` prints.
#[derive(Debug, Clone, Serialize)]
pub struct Inspection {
    /// The input's name.
    pub source: String,
    /// `delimited`, `labelled` or `matlab`.
    pub format: String,
    /// Detected separator.
    pub separator: String,
    /// `LF`, `CRLF`, `CR`, `mixed` or `none`.
    pub line_endings: String,
    /// Whether the file began with a byte-order mark.
    pub bom: bool,
    /// `UTF-8`, `UTF-16LE` or `UTF-16BE` (decoded).
    pub encoding: String,
    /// Fields per row in the file (0 for MATLAB scripts).
    pub fields: usize,
    /// The file's 1-based field of each described column (as `--columns` counts).
    pub column_fields: Vec<usize>,
    /// Columns that are not data (blank or text in every row), left out.
    pub skipped_columns: Vec<SkippedColumn>,
    /// Lines in the file.
    pub lines: usize,
    /// Line of the header row, if any.
    pub header_line: Option<usize>,
    /// Data rows read (for MATLAB files, the longest array's samples).
    pub rows: usize,
    /// Number of columns described.
    pub columns: usize,
    /// Names of the columns described.
    pub column_names: Vec<String>,
    /// The unit the header gives each column described, empty when none (`ns` for
    /// `timestamp [ns]`).
    pub column_units: Vec<String>,
    /// The record kinds of a log that holds several (`Gyro`, `Mag`; `$VNYMR`, `$VNINS`),
    /// each with its lines in the whole file and its columns; empty otherwise. Without
    /// `--record` nothing else is described: one kind is inspected at a time.
    pub records: Vec<RecordKind>,
    /// The record kind described (`--record`).
    pub record: Option<String>,
    /// Whether the lines are NMEA sentences whose checksums were checked.
    pub checksums: bool,
    /// Lines skipped, total (comment lines apart).
    pub skipped: usize,
    /// The first skipped lines, with line number and reason.
    pub skipped_lines: Vec<SkippedLine>,
    /// Comment lines (`#`, `%`), passed over and counted.
    pub comment_lines: usize,
    /// Leading all-zero rows (dropped unless `keep_zeros`).
    pub leading_zero_rows: usize,
    /// Whether they were dropped.
    pub zeros_dropped: bool,
    /// Per-column statistics, in column order.
    pub stats: Vec<ColumnStats>,
    /// A column that looks like time.
    pub time: Option<TimeGuess>,
    /// Norms of column triples and what they suggest.
    pub groups: Vec<GroupGuess>,
    /// MATLAB arrays.
    pub arrays: Vec<ArrayInfo>,
    /// MATLAB scalars.
    pub scalars: Vec<Scalar>,
    /// Plain-language summary lines (the groups' guesses are in `groups`).
    pub notes: Vec<String>,
}

fn within(x: f64, center: f64, tol: f64) -> bool {
    (x - center).abs() <= tol * center
}

/// Candidate meanings of a steady vector norm `m` (raw units as logged), best first.
pub fn norm_guesses(m: f64) -> Vec<String> {
    norm_candidates(m).into_iter().map(|g| g.text).collect()
}

/// The sensors and scales a steady norm `m` fits: an accelerometer's 1 g (2 points: the
/// scales are exact), a magnetometer's Earth field of 20–70 µT (1.5 points: a wide range).
fn norm_candidates(m: f64) -> Vec<Guess> {
    let mut g = Vec::new();
    let mut push = |sensor: &str, score: f64, text: String| {
        g.push(Guess {
            sensor: sensor.into(),
            score,
            text,
        })
    };
    let acc = "accelerometer";
    if within(m, 16384.0, 0.15) {
        push(acc, 2.0, format!(
            "accelerometer at 16384 LSB/g (MPU-9250 / ICM-20948 at ±2 g): |a| ≈ {:.3} g; use --profile mpu9250",
            m / 16384.0
        ));
    }
    if within(m, 8192.0, 0.15) {
        push(
            acc,
            2.0,
            format!(
                "accelerometer at 8192 LSB/g (±4 g range): |a| ≈ {:.3} g",
                m / 8192.0
            ),
        );
    }
    if within(m, 1000.0, 0.15) {
        push(
            acc,
            2.0,
            format!(
                "accelerometer in mg (BNO055 raw, 1 mg/LSB): |a| ≈ {:.3} g; use --profile bno055",
                m / 1000.0
            ),
        );
    }
    if within(m, 1.0, 0.15) {
        push(
            acc,
            2.0,
            format!("accelerometer in g (already calibrated): |a| ≈ {m:.3} g"),
        );
    }
    if within(m, 9.81, 0.15) {
        push(
            acc,
            2.0,
            format!("accelerometer in m/s²: |a| ≈ {m:.2} m/s²"),
        );
    }
    let earth = |ut: f64| (20.0..=70.0).contains(&ut);
    let mag = "magnetometer";
    if earth(m * 0.15) {
        push(
            mag,
            1.5,
            format!(
            "magnetometer at 0.15 µT/LSB (AK8963 / AK09916): |B| ≈ {:.1} µT; use --profile mpu9250",
            m * 0.15
        ),
        );
    }
    if earth(m / 16.0) {
        push(
            mag,
            1.5,
            format!(
                "magnetometer at 16 LSB/µT (BNO055 raw): |B| ≈ {:.1} µT; use --profile bno055",
                m / 16.0
            ),
        );
    }
    if earth(m) {
        push(mag, 1.5, format!("magnetometer in µT: |B| ≈ {m:.1} µT"));
    }
    if earth(m * 100.0) {
        push(
            mag,
            1.5,
            format!(
                "magnetometer in gauss: |B| ≈ {:.3} G ({:.1} µT)",
                m,
                m * 100.0
            ),
        );
    }
    if earth(m / 1000.0) {
        push(
            mag,
            1.5,
            format!("magnetometer in nT: |B| ≈ {:.1} µT", m / 1000.0),
        );
    }
    g
}

/// The noise bandwidth assumed when comparing a still log's scatter with a profile's noise
/// density (Hz): about half the 50 Hz the lab logs at.
const NOISE_BANDWIDTH_HZ: f64 = 25.0;

/// Per-axis noise (in raw counts) of each profile's `sensor` at [`NOISE_BANDWIDTH_HZ`].
fn expected_noise(sensor: &str) -> Vec<(&'static str, f64)> {
    let bw = NOISE_BANDWIDTH_HZ.sqrt();
    PROFILES
        .iter()
        .filter_map(|p| {
            let counts = match sensor {
                "gyroscope" => p.gyro_noise_dps_per_rthz * bw * p.gyro_lsb_per_dps,
                "accelerometer" => p.accel_noise_ug_per_rthz * 1e-6 * bw * p.accel_lsb_per_g,
                "magnetometer" => p.mag_noise_ut / p.mag_ut_per_lsb?,
                _ => return None,
            };
            (counts > 0.0).then_some((p.name, counts))
        })
        .collect()
}

/// The noise clue for `sensor`: how close the axes' scatter `noise` (in the log's units,
/// `scale` per count) is to the nearest profile's, from +1 (equal) down to −1 (a factor of
/// e² or more apart), and its reason.
fn noise_clue(sensor: &str, noise: f64, scale: f64) -> Option<(f64, String)> {
    let (profile, want) = expected_noise(sensor)
        .into_iter()
        .map(|(p, c)| (p, c * scale.abs()))
        .min_by(|a, b| {
            (noise / a.1)
                .ln()
                .abs()
                .total_cmp(&(noise / b.1).ln().abs())
        })?;
    let w = (1.0 - (noise / want).ln().abs()).clamp(-1.0, 1.0);
    Some((
        w,
        format!(
            "axis noise {noise:.3} against {want:.3} for a {profile} {sensor} at {NOISE_BANDWIDTH_HZ} Hz bandwidth"
        ),
    ))
}

/// `a gyroscope`, `an accelerometer`, `an icm20948 magnetometer`.
fn with_article(what: &str) -> String {
    let vowel = what.starts_with(['a', 'e', 'i', 'o', 'u']);
    format!("{} {what}", if vowel { "an" } else { "a" })
}

/// Which sensor a name suggests: `acc`, `gyr`, `mag`, or a one-letter prefix before the axis
/// (`ax`, `gy`, `mz`).
fn named_sensor(name: &str) -> Option<&'static str> {
    let l = name.to_ascii_lowercase();
    let short = |c: char| l.len() <= 3 && l.starts_with(c) && l.ends_with(['x', 'y', 'z']);
    if l.contains("gyr") || short('g') {
        Some("gyroscope")
    } else if l.contains("acc") || short('a') {
        Some("accelerometer")
    } else if l.contains("mag") || l.contains("gauss") || short('m') {
        Some("magnetometer")
    } else {
        None
    }
}

/// Rows buffered (column by column) before their statistics are taken: one division per
/// block instead of per value ([`Running::push_block`]), and loops the compiler vectorises.
const BLOCK: usize = 512;

/// Most values in a block: a wide log (more than 2048 columns) takes fewer rows a block, so
/// the buffers stay at a few megabytes whatever the width.
const BLOCK_VALUES: usize = 1 << 20;

struct Acc {
    run: Running,
    seen: bool,
    prev: f64,
    increasing: bool,
    first: f64,
    last: f64,
    /// Sum of squared differences of successive values, and their number.
    diff_sq: f64,
    diffs: u64,
}

impl Acc {
    fn new() -> Acc {
        Acc {
            run: Running::new(),
            seen: false,
            prev: f64::NEG_INFINITY,
            increasing: true,
            first: f64::NAN,
            last: f64::NAN,
            diff_sq: 0.0,
            diffs: 0,
        }
    }

    /// How white the column's scatter is: the standard deviation of successive differences
    /// over `√2 σ` (about 1 for independent noise, near 0 for smooth motion).
    fn whiteness(&self) -> f64 {
        if self.diffs == 0 {
            return 0.0;
        }
        (self.diff_sq / self.diffs as f64).sqrt() / (std::f64::consts::SQRT_2 * self.run.std())
    }

    /// Adds the next values of the column, in order.
    fn push_block(&mut self, xs: &[f64]) {
        Acc::push_rows(std::slice::from_mut(self), xs, &mut Vec::new());
    }

    /// Adds a block of rows (`accs.len()` values each, one row after the other; `accs[k]`
    /// takes column `k`), with the results of adding each column's values in order
    /// ([`Running::push_rows`]); `scratch` is reused between calls.
    fn push_rows(accs: &mut [Acc], rows: &[f64], scratch: &mut Vec<f64>) {
        let width = accs.len();
        if width == 0 || rows.len() < width {
            return;
        }
        let n = rows.len() / width;
        let rows = &rows[..n * width];
        // The sums of squared successive differences within the block (as `Iterator::sum`
        // adds them: in order, from -0.0).
        let mut inside = vec![-0.0; width];
        macro_rules! fixed {
            ($($w:literal)*) => {
                match width {
                    $($w => diffs_fixed::<$w>(rows, &mut inside),)*
                    _ => {
                        let rows = rows.chunks_exact(width);
                        for (a, b) in rows.clone().zip(rows.skip(1)) {
                            for ((s, x), y) in inside.iter_mut().zip(a).zip(b) {
                                let d = *y - *x;
                                *s += d * d;
                            }
                        }
                    }
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12);
        for (k, (acc, d)) in accs.iter_mut().zip(inside).enumerate() {
            let column = rows[k..].iter().step_by(width);
            acc.push_order(rows[k], rows[(n - 1) * width + k], column, n, d);
        }
        let mut runs: Vec<Running> = accs.iter().map(|a| a.run).collect();
        Running::push_rows(&mut runs, rows, scratch);
        for (acc, run) in accs.iter_mut().zip(runs) {
            acc.run = run;
        }
    }

    /// The order-dependent part of adding the `n` (at least 1) values of `xs`, from `head`
    /// to `tail`: first and last values, whether still increasing, the successive
    /// differences (`inside`: the sum of those within `xs`).
    fn push_order<'a>(
        &mut self,
        head: f64,
        tail: f64,
        xs: impl Iterator<Item = &'a f64>,
        n: usize,
        inside: f64,
    ) {
        if !self.seen {
            self.seen = true;
            self.first = head;
        } else {
            self.diff_sq += (head - self.prev) * (head - self.prev);
            self.diffs += 1;
        }
        self.diff_sq += inside;
        self.diffs += n as u64 - 1;
        if self.increasing {
            let mut before = head;
            self.increasing = head > self.prev
                && xs.skip(1).all(|&x| {
                    let up = x > before;
                    before = x;
                    up
                });
        }
        self.prev = tail;
        self.last = tail;
    }

    fn stats(&self, name: &str) -> ColumnStats {
        ColumnStats {
            name: name.to_string(),
            count: self.run.count(),
            min: self.run.min(),
            max: self.run.max(),
            mean: self.run.mean(),
            std: self.run.std(),
        }
    }
}

/// The sums of squared successive differences within each column of rows of `W` values,
/// added into `out` (which starts at -0.0, as `Iterator::sum` does) in row order.
#[inline]
fn diffs_fixed<const W: usize>(rows: &[f64], out: &mut [f64]) {
    let (rows, _) = rows.as_chunks::<W>();
    let mut sum = [-0.0; W];
    for (a, b) in rows.iter().zip(&rows[1..]) {
        for k in 0..W {
            let d = b[k] - a[k];
            sum[k] += d * d;
        }
    }
    out.copy_from_slice(&sum);
}

/// Inspects a log at `path` (`-` for standard input) in one streaming pass.
pub fn inspect_path(path: &Path, opts: &ReadOptions) -> Result<Inspection> {
    let (name, reader) = open_path(path)?;
    inspect_reader(&name, reader, opts)
}

/// Inspects a log from any reader; `name` is used in messages.
pub fn inspect_reader<R: Read>(name: &str, reader: R, opts: &ReadOptions) -> Result<Inspection> {
    let decoded = Decoded::new(reader);
    let encoding = decoded.encoding().describe();
    let mut buf = BufReader::with_capacity(256 * 1024, decoded);
    let head = buf.fill_buf().map_err(|e| crate::Error::io(name, e))?;
    let matlab_unselected = opts.arrays.is_none()
        && opts.columns.is_none()
        && head
            .split(|&b| b == b'\n' || b == b'\r')
            .any(is_array_start);
    if matlab_unselected {
        return inspect_matlab(name, buf, opts, encoding);
    }
    let rr = RowReader::open(name, buf, opts, Mode::List)?;
    let names = rr.names().to_vec();
    let fields = rr.fields();
    let units = rr.units();
    let mut acc: Vec<Acc> = names.iter().map(|_| Acc::new()).collect();
    let mut time = Acc::new();
    // Candidate x,y,z triples: by name (`Accel_x`, `Accel_y`, `Accel_z` wherever they sit),
    // else consecutive columns from column 1 or from column 2 (after a time column).
    let by_name = name_triples(&names);
    let positional = |offset: usize| -> Vec<[usize; 3]> {
        (0..names.len().saturating_sub(offset) / 3)
            .map(|g| [offset + 3 * g, offset + 3 * g + 1, offset + 3 * g + 2])
            .collect()
    };
    let candidates: Vec<[usize; 3]> = if by_name.is_empty() {
        positional(0)
            .into_iter()
            .chain(positional(1))
            .chain(positional(2))
            .collect()
    } else {
        by_name.clone()
    };
    let mut norms: Vec<Running> = vec![Running::new(); candidates.len()];
    let mut subset = Subset::new(candidates.len());
    let width = names.len();
    let block_rows = (BLOCK_VALUES / width.max(1)).clamp(1, BLOCK);
    let chunk = block_rows * width;
    // A block's rows (row after row) when a run ends inside it, its times, their norms.
    let mut pending: Vec<f64> = Vec::with_capacity(chunk);
    let mut time_block: Vec<f64> = Vec::with_capacity(block_rows);
    let mut norm_rows: Vec<f64> = Vec::with_capacity(block_rows * candidates.len());
    let mut scratch = Vec::new();
    let mut flush = |rows: &[f64], time_block: &mut Vec<f64>| {
        Acc::push_rows(&mut acc, rows, &mut scratch);
        time.push_block(time_block);
        let k = candidates.len();
        norm_rows.clear();
        if k > 0 {
            // Sized once and filled in place: the per-row loop stays a tight loop.
            norm_rows.resize(rows.len() / width.max(1) * k, 0.0);
            for (row, out) in rows
                .chunks_exact(width.max(1))
                .zip(norm_rows.chunks_exact_mut(k))
            {
                for (o, c) in out.iter_mut().zip(&candidates) {
                    let (x, y, z) = (row[c[0]], row[c[1]], row[c[2]]);
                    *o = (x * x + y * y + z * z).sqrt();
                }
            }
        }
        subset.push_rows(rows, width, &candidates);
        Running::push_rows(&mut norms, &norm_rows, &mut scratch);
        time_block.clear();
    };
    // Runs of rows in file order, taken in blocks of `block_rows` rows whatever the runs'
    // lengths (in place when a block lies within a run), so the statistics are those of a
    // row-by-row pass.
    let report = stream_runs(rr, PARALLEL_BLOCK, |mut values, times| {
        let mut times = times.unwrap_or(&[]);
        while !values.is_empty() {
            let take = (chunk - pending.len()).min(values.len());
            let rows = take / width.max(1);
            let (now, later) = times.split_at(rows.min(times.len()));
            time_block.extend_from_slice(now);
            times = later;
            if pending.is_empty() && take == chunk {
                flush(&values[..take], &mut time_block);
            } else {
                pending.extend_from_slice(&values[..take]);
                if pending.len() == chunk {
                    flush(&pending, &mut time_block);
                    pending.clear();
                }
            }
            values = &values[take..];
        }
    })?;
    flush(&pending, &mut time_block);
    let stats: Vec<ColumnStats> = acc.iter().zip(&names).map(|(a, n)| a.stats(n)).collect();
    let rows = report.data_rows;
    let mut notes: Vec<String> = Vec::new();
    // A time column: the one given, else the first strictly increasing column.
    let time_guess = if time.run.count() > 1 {
        Some(time_of(0, "time (--time-column / --rate)", "", &time, true))
    } else {
        let named = |n: &str| {
            let l = n.to_ascii_lowercase();
            l.contains("time") || l.contains("stamp") || l == "t"
        };
        let pick = acc
            .iter()
            .enumerate()
            .filter(|(i, a)| (a.increasing || named(&names[*i])) && a.run.count() > 2)
            .max_by_key(|(i, _)| (named(&names[*i]), std::cmp::Reverse(*i)));
        // The header's unit says the time's unit (`timestamp(ms)`, `timestamp [ns]`); the
        // name shown is the one `--time-column` takes (`timestamp`).
        pick.map(|(i, a)| time_of(fields[i], &names[i], &units[i], a, false))
    };
    let is_time = |i: usize| time_guess.as_ref().is_some_and(|t| t.column == fields[i]);
    let reference: Vec<bool> = stats.iter().map(reference_field).collect();
    for (c, _) in stats.iter().zip(&reference).filter(|(_, r)| **r) {
        notes.push(format!(
            "column {} is constant at {}: a reference field in nT (a geomagnetic model's total \
             intensity, e.g. WMM or IGRF, {:.1} µT), not sensor data",
            c.name,
            c.min,
            c.min.abs() / 1000.0
        ));
    }
    let is_data = |c: usize| !is_time(c) && !reference[c];
    let data_idx: Vec<usize> = (0..names.len()).filter(|&i| is_data(i)).collect();
    let mut groups = Vec::new();
    // Positional triples start after the leading columns that are not data (time, a
    // reference field).
    let lead = (0..names.len().min(2)).take_while(|&c| !is_data(c)).count();
    let spheres = subset.spheres();
    for ((cols, n), sphere) in candidates.iter().zip(&norms).zip(spheres) {
        if !cols.iter().all(|&c| is_data(c)) {
            continue;
        }
        if by_name.is_empty() && cols[0] % 3 != lead {
            continue;
        }
        let mut g = group_guess(
            cols.iter().map(|&c| names[c].clone()).collect(),
            n,
            &cols.map(|c| (acc[c].run.mean(), acc[c].run.std(), acc[c].whiteness())),
            opts.scale,
            sphere,
        );
        if cols
            .iter()
            .all(|&c| acc[c].run.min() >= 0.0 && (20_000.0..45_000.0).contains(&acc[c].run.mean()))
        {
            let text = "unsigned counts centred near 32768 (offset binary, e.g. Xsens raw): the norm means little before the offset is removed".to_string();
            let top = g.ranked.first().map_or(0.0, |r| r.score);
            g.guesses.insert(0, text.clone());
            g.ranked.insert(
                0,
                Guess {
                    sensor: "unknown".into(),
                    score: top + 1.0,
                    text,
                },
            );
        }
        groups.push(g);
    }
    file_clue(&mut groups, name);
    if groups.is_empty() && data_idx.len() >= 3 {
        notes.push(format!(
            "{} data columns: not grouped as x,y,z; choose three with --columns to see their norm",
            data_idx.len()
        ));
    }
    if data_idx.len() == 2 {
        notes.push("two data columns: planar (x, y) data, e.g. for a 2-D ellipse fit".into());
    }
    if data_idx.len() == 1 {
        notes.push("one data column: a single axis".into());
    }
    let saturated: Vec<&str> = stats
        .iter()
        .filter(|c| {
            // Signed 16-bit counts that touch a limit; offset-binary (0..65535) data is not.
            let (lo, hi) = (-32768.0 * opts.scale.abs(), 32767.0 * opts.scale.abs());
            c.min >= lo && c.max <= hi && (c.min == lo || c.max == hi)
        })
        .map(|c| c.name.as_str())
        .collect();
    if !saturated.is_empty() {
        notes.push(format!(
            "{} reach the 16-bit limit (±32767 counts): the sensor saturated; those samples distort a fit",
            saturated.join(", ")
        ));
    }
    if let Some(t) = &time_guess {
        notes.push(format!(
            "column {} ({}) looks like time: {}",
            t.column, t.name, t.hint
        ));
    }
    if report.record.is_none() && !report.records.is_empty() {
        // Several kinds and none chosen: list them, describe none.
        return Ok(Inspection {
            source: name.to_string(),
            format: report.format.clone(),
            separator: report.separator.clone(),
            line_endings: report.line_endings.clone(),
            bom: report.bom,
            encoding: encoding.into(),
            fields: 0,
            column_fields: Vec::new(),
            skipped_columns: Vec::new(),
            lines: report.lines,
            header_line: None,
            rows: 0,
            columns: 0,
            column_names: Vec::new(),
            column_units: Vec::new(),
            records: report.records.clone(),
            record: None,
            checksums: report.checksums,
            skipped: 0,
            skipped_lines: Vec::new(),
            comment_lines: report.comment_lines,
            leading_zero_rows: 0,
            zeros_dropped: false,
            stats: Vec::new(),
            time: None,
            groups: Vec::new(),
            arrays: Vec::new(),
            scalars: Vec::new(),
            notes: vec![format!(
                "{} kinds of record, each line starting with its label: inspect (or read) one \
                 kind at a time with --record LABEL",
                report.records.len()
            )],
        });
    }
    Ok(Inspection {
        source: name.to_string(),
        format: report.format.clone(),
        separator: report.separator.clone(),
        line_endings: report.line_endings.clone(),
        bom: report.bom,
        encoding: encoding.into(),
        fields: report.fields,
        column_fields: fields,
        skipped_columns: report.skipped_columns.clone(),
        lines: report.lines,
        header_line: report.header_line,
        rows,
        columns: names.len(),
        column_names: names,
        column_units: units,
        records: report.records.clone(),
        record: report.record.clone(),
        checksums: report.checksums,
        skipped: report.skipped,
        skipped_lines: report.skipped_lines.clone(),
        comment_lines: report.comment_lines,
        leading_zero_rows: report.leading_zero_rows,
        zeros_dropped: report.zeros_dropped,
        stats,
        time: time_guess,
        groups,
        arrays: report.arrays.clone(),
        scalars: report.scalars.clone(),
        notes,
    })
}

/// Column triples named like `Accel_x`, `Accel_y`, `Accel_z` or `mx`, `my`, `mz`
/// (the same prefix and a final x, y, z, in any case), as indices `[x, y, z]`: the triples
/// the reader picks a sensor's columns from ([`super::pick::triples`]), among all columns.
fn name_triples(names: &[String]) -> Vec<[usize; 3]> {
    let all: Vec<usize> = (0..names.len()).collect();
    triples(names, &all).into_iter().map(|t| t.at).collect()
}

/// The time guess of column `column` named `name`, whose header gives it `unit` (empty for
/// none: then the name's own marks, `_ms`, `(us)`, say the unit).
fn time_of(column: usize, name: &str, unit: &str, a: &Acc, given: bool) -> TimeGuess {
    let n = a.run.count();
    let span = a.last - a.first;
    let rate = (n as f64 - 1.0) / span;
    let plausible = |hz: f64| (0.5..=20_000.0).contains(&hz);
    let hint = if given {
        format!("{:.3} s over {n} rows: {:.3} Hz", span, rate)
    } else if !a.increasing {
        format!("named like time but not strictly increasing; {rate:.4} rows per unit on average")
    } else {
        let mut h = format!("strictly increasing, {rate:.4} rows per unit");
        // The unit that gives a plausible rate; a column named in a unit is taken at its word.
        let lower = if unit.is_empty() {
            name.to_ascii_lowercase()
        } else {
            format!("{name}({unit})").to_ascii_lowercase()
        };
        let units: [(&str, f64, &str, &[&str]); 4] = [
            ("seconds", 1.0, "", &["(s)", "_s", "sec"]),
            (
                "milliseconds",
                1e-3,
                " --time-scale 0.001",
                &["(ms)", "_ms", "milli"],
            ),
            (
                "microseconds",
                1e-6,
                " --time-scale 1e-6",
                &["(us)", "_us", "µs", "micro"],
            ),
            (
                "nanoseconds",
                1e-9,
                " --time-scale 1e-9",
                &["(ns)", "_ns", "nano"],
            ),
        ];
        for (unit, per, flag, marks) in units {
            let hz = rate / per;
            let named = marks.iter().any(|m| lower.contains(m));
            let usual = plausible(hz) && (per == 1.0 || hz <= 2000.0 || named);
            if usual || named {
                h += &format!("; {hz:.2} Hz if in {unit} (--time-column {column}{flag})");
            }
        }
        h
    };
    TimeGuess {
        column,
        name: name.to_string(),
        span,
        rows_per_unit: rate,
        hint,
    }
}

/// `x` to four significant digits.
fn short(x: f64) -> String {
    let mag = if x == 0.0 || !x.is_finite() {
        0
    } else {
        x.abs().log10().floor() as i32
    };
    format!("{x:.*}", (3 - mag).clamp(0, 12) as usize)
}

/// Adds the clue that `what` (the columns, the file) is named like `sensor` to its guess, or
/// a guess of its own.
fn add_clue(ranked: &mut Vec<Guess>, sensor: &str, weight: f64, what: &str) {
    let why = format!("{what} named like {}", with_article(sensor));
    match ranked.iter_mut().find(|g| g.sensor == sensor) {
        Some(g) => {
            g.score += weight;
            g.text += &format!("; {why}");
        }
        None => ranked.push(Guess {
            sensor: sensor.into(),
            score: weight,
            text: why,
        }),
    }
}

/// The file name's clue (`mag_raw.csv`, `GYRO_DATA.csv`: a name that names one sensor, not
/// `AccelMag.csv`), given to the groups it names: those whose columns are named like that
/// sensor, else the one group whose columns name no sensor when no other group is named like
/// it; with several unnamed groups the name cannot say which it means, and counts for none.
fn file_clue(groups: &mut [GroupGuess], source: &str) {
    let file = Path::new(source)
        .file_name()
        .map(|f| f.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let keys = ["gyr", "acc", "mag"]
        .iter()
        .filter(|k| file.contains(*k))
        .count();
    let Some(sensor) = named_sensor(&file).filter(|_| keys == 1) else {
        return;
    };
    let named: Vec<Option<&str>> = groups
        .iter()
        .map(|g| g.columns.first().and_then(|c| named_sensor(c)))
        .collect();
    let same: Vec<usize> = (0..groups.len())
        .filter(|&i| named[i] == Some(sensor))
        .collect();
    let unnamed: Vec<usize> = (0..groups.len()).filter(|&i| named[i].is_none()).collect();
    let targets = match (same.is_empty(), unnamed.len()) {
        (false, _) => same,
        (true, 1) => unnamed,
        _ => Vec::new(),
    };
    for i in targets {
        let g = &mut groups[i];
        add_clue(&mut g.ranked, sensor, 2.0, "file");
        g.ranked.sort_by(|a, b| b.score.total_cmp(&a.score));
        g.guesses = g.ranked.iter().map(|r| r.text.clone()).collect();
    }
}

/// Whether a column is a reference field in nT, not sensor data: constant over its rows
/// (a sensor's axis scatters), not a whole number (raw counts are), and between 20,000 and
/// 70,000 (the Earth's field in nT, as a geomagnetic model such as WMM or IGRF gives it).
fn reference_field(c: &ColumnStats) -> bool {
    c.count >= 2
        && c.min == c.max
        && c.min.fract() != 0.0
        && (20_000.0..=70_000.0).contains(&c.min.abs())
}

/// Rows kept of each candidate triple for its sphere: an evenly spaced subset of at most
/// [`SUBSET_ROWS`] rows (every row, then every second, fourth, ... as the log grows), for
/// at most [`SUBSET_TRIPLES`] triples.
struct Subset {
    rows: Vec<Vec<[f64; 3]>>,
    seen: u64,
    stride: u64,
}

/// Most rows [`Subset`] keeps per triple.
const SUBSET_ROWS: usize = 4096;
/// Most triples [`Subset`] keeps rows of (a wider log gets no spheres).
const SUBSET_TRIPLES: usize = 64;

impl Subset {
    fn new(triples: usize) -> Subset {
        Subset {
            rows: if triples <= SUBSET_TRIPLES {
                vec![Vec::new(); triples]
            } else {
                Vec::new()
            },
            seen: 0,
            stride: 1,
        }
    }

    /// Offers the next rows of the log (`width` values each, row after row), visiting only
    /// the rows the stride keeps.
    fn push_rows(&mut self, rows: &[f64], width: usize, candidates: &[[usize; 3]]) {
        let n = rows.len() / width.max(1);
        if self.rows.is_empty() || width == 0 {
            self.seen += n as u64;
            return;
        }
        let mut r = 0;
        while r < n {
            let rem = self.seen % self.stride;
            if rem != 0 {
                let skip = usize::try_from(self.stride - rem).map_or(n - r, |k| k.min(n - r));
                r += skip;
                self.seen += skip as u64;
                continue;
            }
            let row = &rows[r * width..(r + 1) * width];
            for (kept, c) in self.rows.iter_mut().zip(candidates) {
                kept.push([row[c[0]], row[c[1]], row[c[2]]]);
            }
            if self.rows[0].len() == SUBSET_ROWS {
                for kept in &mut self.rows {
                    let mut i = 0;
                    kept.retain(|_| {
                        i += 1;
                        i % 2 == 1
                    });
                }
                self.stride *= 2;
            }
            self.seen += 1;
            r += 1;
        }
    }

    /// Each triple's sphere (`None` for all when the log was too wide).
    fn spheres(&self) -> impl Iterator<Item = Option<Sphere>> + '_ {
        (0..).map(|k| self.rows.get(k).and_then(|v| Sphere::fit(v)))
    }
}

/// The sphere a triple's samples lie on: the algebraic least-squares sphere.
#[derive(Debug, Clone, Copy)]
struct Sphere {
    /// Radius, the log's units.
    radius: f64,
    /// Distance of its centre from zero (the offset), the log's units.
    centre: f64,
    /// RMS of `|x − c| − r`, the log's units.
    rms: f64,
}

impl Sphere {
    /// Fits `|x − c|² = r²` by linear least squares on `2(x − x̄)·c' + d = |x − x̄|²`;
    /// `None` for fewer than 10 samples or a singular system.
    fn fit(v: &[[f64; 3]]) -> Option<Sphere> {
        if v.len() < 10 {
            return None;
        }
        let n = v.len() as f64;
        let mean: [f64; 3] = [0, 1, 2].map(|k| v.iter().map(|x| x[k]).sum::<f64>() / n);
        let mut ata = nalgebra::Matrix4::<f64>::zeros();
        let mut atb = nalgebra::Vector4::<f64>::zeros();
        for x in v {
            let d = [0, 1, 2].map(|k| x[k] - mean[k]);
            let row = nalgebra::Vector4::new(2.0 * d[0], 2.0 * d[1], 2.0 * d[2], 1.0);
            ata += row * row.transpose();
            atb += row * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        }
        let t = ata.lu().solve(&atb)?;
        let c = [t[0], t[1], t[2]];
        let r2 = t[3] + c.iter().map(|c| c * c).sum::<f64>();
        if !(r2.is_finite() && r2 > 0.0) {
            return None;
        }
        let radius = r2.sqrt();
        let centre = [0, 1, 2].map(|k| mean[k] + c[k]);
        let rms = (v
            .iter()
            .map(|x| {
                let d = (0..3).map(|k| (x[k] - centre[k]).powi(2)).sum::<f64>();
                (d.sqrt() - radius).powi(2)
            })
            .sum::<f64>()
            / n)
            .sqrt();
        Some(Sphere {
            radius,
            centre: centre.iter().map(|c| c * c).sum::<f64>().sqrt(),
            rms,
        })
    }

    /// Whether the samples turn over this sphere: spread over it (an axis scatters by a
    /// fifth of the radius or more, `axis_std_max`) and within 10 % of its radius of it, or
    /// within 35 % (a real magnetometer's ellipsoid, soft iron) when every axis changes
    /// smoothly (`smooth`: successive differences under half the white-noise figure). A
    /// still blob of noise is white, and a sphere of its own size fits it to about 42 %.
    fn turning(&self, axis_std_max: f64, smooth: bool) -> bool {
        axis_std_max >= 0.2 * self.radius
            && (self.rms <= 0.1 * self.radius || (smooth && self.rms <= 0.35 * self.radius))
    }
}

/// What a column triple looks like, from every clue: the norm against each sensor's scale,
/// whether the axes are zero-mean noise (a still gyroscope), the still scatter against each
/// profile's noise, a plausible gyro bias, and the column and file names. Guesses are ranked
/// by the sum of their clues' weights, each with its reasons.
fn group_guess(
    columns: Vec<String>,
    n: &Running,
    axes: &[(f64, f64, f64)],
    scale: f64,
    sphere: Option<Sphere>,
) -> GroupGuess {
    let m = n.mean();
    let axis_std_max = axes.iter().map(|a| a.1).fold(0.0, f64::max);
    let noise = axes.iter().map(|a| a.1).sum::<f64>() / axes.len().max(1) as f64;
    let spread = axis_std_max / m;
    let rel = n.std() / m;
    // Samples on a sphere about any centre turn: an offset (hard iron) that keeps the norm
    // large and steady does not make them still; still is judged on the axes otherwise.
    let smooth = axes.iter().all(|a| a.2 < 0.5);
    let on_sphere = sphere.filter(|s| s.turning(axis_std_max, smooth));
    let motion = if on_sphere.is_some() {
        "rotating"
    } else if spread < 0.05 {
        "still"
    } else if rel < 0.25 && spread > 0.2 {
        "rotating"
    } else {
        "varying"
    };
    // Uncalibrated magnetometers (hard-iron offsets) and tumbles with hand motion have
    // unsteady norms: the scale table is read at the radius of the sphere the samples lie
    // on, or at the norm up to a 40% spread of it.
    let mut ranked = match on_sphere {
        Some(s) => {
            let mut c = norm_candidates(s.radius);
            if s.centre > 0.2 * s.radius {
                for g in &mut c {
                    g.text += &format!(
                        "; the samples lie on a sphere of radius {} about a centre {} from \
                         zero (an offset: hard iron, or a null shift)",
                        short(s.radius),
                        short(s.centre)
                    );
                }
            }
            c
        }
        None if rel < 0.4 => norm_candidates(m),
        None => Vec::new(),
    };
    // Zero-mean axes whose scatter is white noise (a tumbling sensor's axes are zero-mean
    // too, but they change smoothly from sample to sample).
    let zero_mean = motion != "rotating"
        && rel >= 0.25
        && axes
            .iter()
            .all(|&(mean, std, white)| mean.abs() <= 3.0 * std && white >= 0.5);
    // A still gyroscope's bias is a few deg/s: above 50 deg/s even at the most sensitive
    // usual scale (131 LSB/(deg/s)) the steady values are something else.
    let plausible_bias = m * scale.abs() / 131.0 <= 50.0;
    if zero_mean || (motion == "still" && plausible_bias) {
        let mut text = if zero_mean && motion != "still" {
            "a still gyroscope: every axis is zero-mean noise around a small bias (a still accelerometer or magnetometer reads gravity or the field)".to_string()
        } else {
            format!(
                "a still gyroscope whose bias is {m:.0} counts ({:.2} deg/s at 131 LSB/(deg/s), {:.2} at 16)",
                m / 131.0,
                m / 16.0
            )
        };
        let mut score = if zero_mean { 2.5 } else { 1.0 };
        if (m * scale.abs() / 131.0) < 10.0 || (m * scale.abs() / 16.0) < 10.0 {
            score += 0.5;
            text += "; a bias under 10 deg/s is usual";
        }
        ranked.push(Guess {
            sensor: "gyroscope".into(),
            score,
            text,
        });
    }
    if motion == "still" {
        for g in &mut ranked {
            if let Some((w, why)) = noise_clue(&g.sensor, noise, scale) {
                g.score += w;
                g.text += &format!("; {why}");
            }
        }
    }
    if rel >= 0.15 && on_sphere.is_none() {
        ranked.push(Guess {
            sensor: "unknown".into(),
            score: 0.5,
            text: format!(
                "the norm is not steady (std {:.0}% of the mean): a gyroscope (counts; 131 LSB/(deg/s) for MPU-9250, 16 for BNO055), a magnetometer with a large offset, or an accelerometer under motion",
                100.0 * rel
            ),
        });
    }
    if let Some(sensor) = columns.first().and_then(|c| named_sensor(c)) {
        add_clue(&mut ranked, sensor, 3.0, "columns");
    }
    ranked.sort_by(|a, b| b.score.total_cmp(&a.score));
    GroupGuess {
        columns,
        norm_mean: m,
        norm_std: n.std(),
        axis_spread: spread,
        motion: motion.into(),
        guesses: ranked.iter().map(|g| g.text.clone()).collect(),
        ranked,
    }
}

fn inspect_matlab<R: Read>(
    name: &str,
    mut r: R,
    opts: &ReadOptions,
    encoding: &str,
) -> Result<Inspection> {
    let mut text = Vec::new();
    r.read_to_end(&mut text)
        .map_err(|e| crate::Error::io(name, e))?;
    let m = parse_matlab(name, &text)?;
    if m.arrays.is_empty() {
        return Err(ReadError::new(
            name,
            None,
            "no numeric arrays (name = [ ... ];) in this MATLAB file",
        )
        .into());
    }
    if opts.strict {
        if let Some(s) = m.skipped.first() {
            return Err(ReadError::new(name, Some(s.line), s.reason.clone()).into());
        }
    }
    let mut stats = Vec::new();
    let mut groups = Vec::new();
    let mut notes = Vec::new();
    for a in &m.arrays {
        let cols = a.columns();
        let names = a.column_names();
        let mut accs: Vec<Acc> = Vec::new();
        for (c, n) in cols.iter().zip(&names) {
            let mut acc = Acc::new();
            let scaled: Vec<f64> = c.iter().map(|v| v * opts.scale).collect();
            acc.push_block(&scaled);
            stats.push(acc.stats(n));
            accs.push(acc);
        }
        if cols.len() == 3 {
            let mut norm = Running::new();
            for i in 0..a.samples() {
                let v: Vec<f64> = cols.iter().map(|c| c[i] * opts.scale).collect();
                norm.push((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
            }
            let axes: Vec<(f64, f64, f64)> = accs
                .iter()
                .map(|a| (a.run.mean(), a.run.std(), a.whiteness()))
                .collect();
            let v: Vec<[f64; 3]> = (0..a.samples())
                .map(|i| [0, 1, 2].map(|k| cols[k][i] * opts.scale))
                .collect();
            groups.push(group_guess(
                names.clone(),
                &norm,
                &axes,
                opts.scale,
                Sphere::fit(&v),
            ));
        }
        notes.push(format!(
            "array {} (line {}): {} x {}",
            a.name, a.line, a.rows, a.cols
        ));
    }
    file_clue(&mut groups, name);
    let one_axis: Vec<&ColumnStats> = stats.iter().filter(|s| s.count > 1).collect();
    let still = one_axis
        .iter()
        .filter(|s| s.std < 0.05 * s.mean.abs())
        .count();
    if still > 0 && groups.is_empty() {
        notes.push(format!(
            "{} of {} arrays are steady (std < 5% of |mean|): separate still recordings, e.g. six-position data; read one with --array NAME",
            still,
            one_axis.len()
        ));
    }
    let rows = m.arrays.iter().map(|a| a.samples()).max().unwrap_or(0);
    Ok(Inspection {
        source: name.to_string(),
        format: "matlab".into(),
        separator: "matlab".into(),
        line_endings: if text.contains(&b'\r') {
            "CRLF or CR"
        } else {
            "LF"
        }
        .into(),
        bom: text.starts_with(&[0xef, 0xbb, 0xbf]),
        encoding: encoding.into(),
        fields: 0,
        column_fields: (1..=stats.len()).collect(),
        skipped_columns: Vec::new(),
        lines: m.lines,
        header_line: None,
        rows,
        columns: stats.len(),
        column_names: stats.iter().map(|s| s.name.clone()).collect(),
        column_units: vec![String::new(); stats.len()],
        records: Vec::new(),
        record: None,
        checksums: false,
        skipped: m.skipped.len(),
        skipped_lines: m.skipped.iter().take(SKIPPED_KEPT).cloned().collect(),
        comment_lines: 0,
        leading_zero_rows: 0,
        zeros_dropped: false,
        stats,
        time: None,
        groups,
        arrays: m.arrays.iter().map(|a| a.info()).collect(),
        scalars: m.scalars.clone(),
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guesses_sensor_from_norm() {
        // A synthetic tumble: unit vectors in many directions times 16384 counts, with a
        // millisecond-free seconds time column at 50 Hz.
        let mut text = String::from("t,ax,ay,az\n");
        for i in 0..500 {
            let th = i as f64 * 0.37;
            let ph = i as f64 * 0.11;
            let (x, y, z) = (th.cos() * ph.sin(), th.sin() * ph.sin(), ph.cos());
            text += &format!(
                "{},{:.0},{:.0},{:.0}\n",
                i as f64 * 0.02,
                16384.0 * x,
                16384.0 * y,
                16384.0 * z
            );
        }
        let r = inspect_reader("t.csv", text.as_bytes(), &ReadOptions::default()).unwrap();
        assert_eq!(r.rows, 500);
        let t = r.time.as_ref().unwrap();
        assert_eq!(t.column, 1);
        assert!((t.rows_per_unit - 50.0).abs() < 1e-9, "{t:?}");
        assert_eq!(r.groups.len(), 1, "ax,ay,az after the time column");
        let g = &r.groups[0];
        assert_eq!(g.columns, ["ax", "ay", "az"]);
        assert_eq!(g.motion, "rotating");
        assert!((g.norm_mean - 16384.0).abs() < 1.0, "{g:?}");
        assert!(g.guesses[0].contains("16384 LSB/g"), "{g:?}");
        assert_eq!(r.stats[1].name, "ax");
        let opts = ReadOptions {
            time_column: Some(super::super::ColumnSel::Index(1)),
            ..ReadOptions::default()
        };
        let r = inspect_reader("t.csv", text.as_bytes(), &opts).unwrap();
        assert_eq!(r.stats[0].name, "ax");
        assert_eq!(r.groups[0].motion, "rotating");
        assert!((r.time.unwrap().rows_per_unit - 50.0).abs() < 1e-9);
    }

    #[test]
    fn triples_by_name() {
        let names: Vec<String> = [
            "timestamp(ms)",
            "Mag_z",
            "Accel_x",
            "Accel_y",
            "Accel_z",
            "Mag_x",
            "Mag_y",
        ]
        .map(String::from)
        .into();
        assert_eq!(name_triples(&names), [[2, 3, 4], [5, 6, 1]]);
        let names: Vec<String> = ["c1", "c2", "c3"].map(String::from).into();
        assert!(name_triples(&names).is_empty());
    }

    #[test]
    fn norm_table() {
        assert!(norm_guesses(16400.0)[0].contains("16384"));
        assert!(norm_guesses(1003.0)[0].contains("mg"));
        assert!(norm_guesses(320.0)[0].contains("0.15"));
        assert!(norm_guesses(45000.0)[0].contains("nT"));
        assert!(norm_guesses(3.0).is_empty());
    }

    /// A slow tumble of `n` rows: `f(direction)` per row, written with `header` and an index
    /// time column first when `time`.
    fn tumble_text(header: &str, n: usize, f: impl Fn([f64; 3]) -> String) -> String {
        let mut text = format!("{header}\n");
        for i in 0..n {
            let (th, ph) = (i as f64 * 0.013, 0.3 + i as f64 * 0.0011);
            text += &f([th.cos() * ph.sin(), th.sin() * ph.sin(), ph.cos()]);
            text += "\n";
        }
        text
    }

    fn inspect_text(name: &str, text: &str) -> Inspection {
        inspect_reader(name, text.as_bytes(), &ReadOptions::default()).unwrap()
    }

    /// A time column whose header gives its unit (`timestamp(ms)`, `t [ns]`) is named as
    /// `--time-column` takes it (`timestamp`, `t`), and its unit still picks the rate.
    #[test]
    fn the_time_hint_names_the_column_as_time_column_takes_it() {
        for (header, name, unit) in [
            ("timestamp(ms),x,y,z", "timestamp", "milliseconds"),
            ("t [ns],x,y,z", "t", "nanoseconds"),
            ("time_ms,x,y,z", "time_ms", "milliseconds"),
        ] {
            let per = if unit == "nanoseconds" { 2e7 } else { 20.0 };
            let mut text = format!("{header}\n");
            for i in 0..3000 {
                text += &format!("{},{},{},{}\n", i as f64 * per, i % 7, 3 - i % 5, i % 3);
            }
            let ins = inspect_text("t.csv", &text);
            let t = ins.time.expect("a time guess");
            assert_eq!((t.column, t.name.as_str()), (1, name), "{header}");
            assert!(
                t.hint.contains(&format!("50.00 Hz if in {unit}")),
                "{header}: {}",
                t.hint
            );
        }
    }

    #[test]
    fn a_gauss_magnetometer_is_a_magnetometer() {
        let text = tumble_text("x,y,z", 3000, |d| {
            format!(
                "{:.4},{:.4},{:.4}",
                0.48 * d[0] + 0.05,
                0.48 * d[1] - 0.03,
                0.48 * d[2] + 0.02
            )
        });
        let g = &inspect_text("log.csv", &text).groups[0];
        assert_eq!(g.ranked[0].sensor, "magnetometer", "{:?}", g.ranked);
        assert!(g.guesses[0].contains("gauss"), "{:?}", g.guesses);
        assert!(!g.guesses.iter().any(|t| t.contains("accelerometer in g")));
        // An accelerometer in g beside it is still one.
        let text = tumble_text("x,y,z", 3000, |d| {
            format!("{:.4},{:.4},{:.4}", d[0] + 0.01, d[1], d[2])
        });
        let g = &inspect_text("log.csv", &text).groups[0];
        assert!(
            g.guesses[0].contains("accelerometer in g"),
            "{:?}",
            g.guesses
        );
    }

    #[test]
    fn a_constant_reference_column_is_a_field_in_nanotesla_not_a_still_gyroscope() {
        for (header, row) in [
            ("t,mx,my,mz,F", "{t},{x},{y},{z},48123.4"),
            ("F,a,b,c", "48123.4,{x},{y},{z}"),
            ("t,F,a,b,c", "{t},48123.4,{x},{y},{z}"),
        ] {
            let text = tumble_text(header, 3000, |d| {
                row.replace("{t}", "0")
                    .replace("{x}", &format!("{:.3}", 45.0 * d[0] + 8.0))
                    .replace("{y}", &format!("{:.3}", 45.0 * d[1]))
                    .replace("{z}", &format!("{:.3}", 45.0 * d[2]))
            });
            let i = inspect_text("log.csv", &text);
            assert!(
                i.notes.iter().any(|n| n.contains("column F is constant at 48123.4: a reference field in nT")),
                "{header}: {:?}",
                i.notes
            );
            assert!(
                !i.groups
                    .iter()
                    .any(|g| g.columns.contains(&"F".to_string())),
                "{header}"
            );
            assert!(
                !i.groups
                    .iter()
                    .flat_map(|g| &g.guesses)
                    .any(|t| t.contains("still gyroscope")),
                "{header}: {:?}",
                i.groups
            );
            assert_eq!(i.groups.len(), 1, "{header}: {:?}", i.groups);
            assert!(
                i.groups[0].guesses[0].contains("magnetometer in µT"),
                "{header}: {:?}",
                i.groups[0]
            );
        }
    }

    #[test]
    fn microtesla_with_a_large_offset_is_judged_by_its_sphere_and_turns() {
        // 45 µT about a hard-iron offset of (600, -400, 300) µT: the norm is about 780 and
        // steady to 3 % (a BNO055's 16 LSB/µT would call it 49 µT), the axes turn.
        let text = tumble_text("c1,c2,c3", 3000, |d| {
            format!(
                "{:.3},{:.3},{:.3}",
                45.0 * d[0] + 600.0,
                45.0 * d[1] - 400.0,
                45.0 * d[2] + 300.0
            )
        });
        let g = &inspect_text("log.csv", &text).groups[0];
        assert_eq!(g.motion, "rotating", "{g:?}");
        assert!(
            g.guesses[0].starts_with("magnetometer in µT: |B| ≈ 45.0 µT"),
            "{:?}",
            g.guesses
        );
        assert!(
            g.guesses[0].contains("about a centre 781.0 from zero"),
            "{:?}",
            g.guesses
        );
        assert!(
            !g.guesses.iter().any(|t| t.contains("BNO055")),
            "{:?}",
            g.guesses
        );
        // A still sensor with the same offset stays still.
        let mut still = String::from("c1,c2,c3\n");
        let mut r = 7u64;
        for _ in 0..3000 {
            let mut e = || {
                r = r
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((r >> 33) % 100) as f64 / 100.0 - 0.5
            };
            still += &format!(
                "{:.3},{:.3},{:.3}\n",
                620.0 + e(),
                -380.0 + e(),
                310.0 + e()
            );
        }
        assert_eq!(inspect_text("log.csv", &still).groups[0].motion, "still");
    }

    #[test]
    fn a_file_name_clue_applies_to_the_columns_it_names() {
        let six = |header: &str| {
            tumble_text(header, 3000, |d| {
                format!(
                    "{:.0},{:.0},{:.0},{:.1},{:.1},{:.1}",
                    16384.0 * d[0],
                    16384.0 * d[1],
                    16384.0 * d[2],
                    45.0 * d[2],
                    45.0 * d[0],
                    45.0 * d[1]
                )
            })
        };
        let file = "file named like a magnetometer";
        let i = inspect_text("mag_raw.csv", &six("ax,ay,az,mx,my,mz"));
        let [acc, mag] = [&i.groups[0], &i.groups[1]];
        assert_eq!(acc.ranked[0].sensor, "accelerometer", "{:?}", acc.ranked);
        assert!(
            !acc.guesses.iter().any(|t| t.contains(file)),
            "{:?}",
            acc.guesses
        );
        assert!(mag.guesses[0].contains(file), "{:?}", mag.guesses);
        // Two unnamed groups: the name cannot say which it means.
        let i = inspect_text("mag_raw.csv", &six("c1,c2,c3,c4,c5,c6"));
        assert_eq!(i.groups.len(), 2);
        assert!(!i
            .groups
            .iter()
            .flat_map(|g| &g.guesses)
            .any(|t| t.contains(file)));
        // One unnamed group: it is the one the name means.
        let text = tumble_text("c1,c2,c3", 3000, |d| {
            format!("{:.1},{:.1},{:.1}", 45.0 * d[0], 45.0 * d[1], 45.0 * d[2])
        });
        let g = &inspect_text("mag_raw.csv", &text).groups[0];
        assert!(g.guesses[0].contains(file), "{:?}", g.guesses);
    }
}
