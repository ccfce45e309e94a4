//! The recording loop behind `imucal record`: a device's line stream (or a file's, or a
//! pipe's: [`Source`]) to a CSV log.
//!
//! Every line is checked ([`super::line::classify`]); rows of numbers are written at once to
//! the output as `host_time_s,<fields as printed>` where `host_time_s` is the host's clock
//! (seconds since the Unix epoch, microsecond resolution) when the line's ending was read.
//! Lines end with LF on every OS (the readers take LF, CRLF and CR alike). The file is
//! flushed and synced to disk (`fdatasync`; `FlushFileBuffers` on Windows) at least every
//! [`SYNC_INTERVAL`] and when the loop ends (limit reached, Ctrl-C / SIGTERM or the console
//! closing on Windows, device gone, end of input), so a crash or a power cut loses at most
//! the last half second, and a stop loses nothing.
//!
//! What is not written is counted:
//! * `partial_lines`: the first line after the port is (re)opened, whose start may have been
//!   missed (a device prints continuously; opening the port lands mid-line as often as not,
//!   and a cut line can look like a valid row with a wrong first value), and a line cut off
//!   when the device goes away or the input ends without a line ending;
//! * `bad_lines`: text, binary noise, non-finite fields, over-long runs, and rows whose number
//!   of fields differs from the first row's (the column count locks to the first row, or to
//!   `--columns`, or to the header of a file being appended to).

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use serde::Serialize;

use super::line::{classify, LineKind, LineSplitter, Piece};
use super::port::{ReadEvent, SerialPort};
use crate::error::{Error, Result};

/// Longest time between two syncs of the output to disk.
pub const SYNC_INTERVAL: Duration = Duration::from_millis(500);

/// Name of the host time stamp column (seconds since the Unix epoch).
pub const TIME_COLUMN: &str = "host_time_s";

const POLL: Duration = Duration::from_millis(100);
const REOPEN_POLL: Duration = Duration::from_millis(50);
const STATUS_INTERVAL: Duration = Duration::from_millis(250);

/// What to do when the output file exists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputMode {
    /// Refuse (the default): a log is never overwritten by accident.
    CreateNew,
    /// Truncate and start over (`--force`).
    Overwrite,
    /// Add rows at the end (`--append`); the file's header fixes the columns.
    Append,
}

/// Where the lines come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Source {
    /// A serial port: `/dev/ttyACM0`, `/dev/cu.usbmodem1101`, `COM3`.
    Port {
        /// The port's name.
        path: PathBuf,
        /// Line speed in bits per second; `None` leaves it as it is.
        baud: Option<u32>,
    },
    /// A file of captured lines (a PuTTY or screen log), or `-` for standard input (a pipe
    /// from another program). Read to its end; its first line is taken whole.
    Stream(PathBuf),
}

impl Source {
    /// The port's name or the file's path, for messages.
    pub fn path(&self) -> &Path {
        match self {
            Source::Port { path, .. } | Source::Stream(path) => path,
        }
    }
}

/// What to record and when to stop.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// Where the lines come from.
    pub source: Source,
    /// The CSV log to write.
    pub output: PathBuf,
    /// What to do if `output` exists.
    pub mode: OutputMode,
    /// Names of the device's fields, for the header; default `c1,c2,...`.
    pub columns: Option<Vec<String>>,
    /// Stop after this long.
    pub duration: Option<Duration>,
    /// Stop after this many rows.
    pub samples: Option<u64>,
    /// Wait for a device that goes away and go on in the same file (ports only).
    pub reconnect: bool,
}

/// The device side of the loop, for the live status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PortState {
    /// Reading.
    Connected,
    /// The device went away; waiting for its path to come back (`--reconnect`).
    Waiting,
}

/// A snapshot for the live status line.
#[derive(Debug, Clone, Copy)]
pub struct Status {
    /// Rows written so far.
    pub samples: u64,
    /// Lines counted as bad so far.
    pub bad_lines: u64,
    /// Lines counted as partial so far.
    pub partial_lines: u64,
    /// Rows per second over the last status interval.
    pub rate_hz: f64,
    /// Seconds since recording started.
    pub elapsed_s: f64,
    /// Times the device was reopened.
    pub reconnects: u64,
    /// Reading, or waiting for the device.
    pub state: PortState,
}

/// Why recording ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// `--samples` rows were written.
    Samples,
    /// `--duration` elapsed.
    Duration,
    /// Ctrl-C or SIGTERM.
    Signal,
    /// The device went away and `--reconnect` was not given.
    Disconnected,
    /// The file or pipe given with `--from` ended.
    EndOfInput,
}

/// The result of a recording (the `--json` summary of `imucal record`).
#[derive(Debug, Clone, Serialize)]
pub struct RecordSummary {
    /// The log written.
    pub output: PathBuf,
    /// The columns of the log, `host_time_s` first (empty if no row ever arrived).
    pub columns: Vec<String>,
    /// Rows written by this run.
    pub samples: u64,
    /// Garbage lines and rows with the wrong number of fields (not written).
    pub bad_lines: u64,
    /// Lines whose start or end was not received (not written).
    pub partial_lines: u64,
    /// Seconds from start to end of the recording.
    pub duration_s: f64,
    /// Mean rows per second (`samples / duration_s`).
    pub rate_hz: f64,
    /// Times the device went away and was reopened.
    pub reconnects: u64,
    /// Why the recording ended.
    pub stopped_by: StopReason,
}

/// Parses a duration: plain seconds (`90`, `2.5`) or with a unit: `10s`, `5m`, `1h`, `250ms`.
pub fn parse_duration(text: &str) -> Result<Duration> {
    let t = text.trim();
    let (num, mult) = if let Some(n) = t.strip_suffix("ms") {
        (n, 1e-3)
    } else if let Some(n) = t.strip_suffix('s') {
        (n, 1.0)
    } else if let Some(n) = t.strip_suffix('m') {
        (n, 60.0)
    } else if let Some(n) = t.strip_suffix('h') {
        (n, 3600.0)
    } else {
        (t, 1.0)
    };
    let bad = || {
        Error::Input(format!(
            "duration {text:?} is not a number of seconds (examples: 30, 2.5, 10s, 5m, 1h)"
        ))
    };
    let v: f64 = num.trim().parse().map_err(|_| bad())?;
    let secs = v * mult;
    if !(secs.is_finite() && (0.0..1e9).contains(&secs)) {
        return Err(bad());
    }
    Ok(Duration::from_secs_f64(secs))
}

/// Takes the advisory exclusive lock on the log `file` (at `path`) for as long as it is open,
/// so two recordings never write into one file (their rows would tear each other): a file
/// another process holds is refused ([`Error::Input`]). A file system without locks (some
/// network shares) is written without one.
fn lock_alone(file: File, path: &Path) -> Result<File> {
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::Input(format!(
            "{} is being written by another process (another `imucal record`?); \
             refusing to write into it at the same time: stop that recording or give another -o",
            path.display()
        ))),
        Err(std::fs::TryLockError::Error(e)) if e.kind() == std::io::ErrorKind::Unsupported => {
            Ok(file)
        }
        Err(std::fs::TryLockError::Error(e)) => Err(Error::io(path, e)),
    }
}

struct Log {
    /// `None`: rows are only handed to the caller ([`record_rows`] without `keep`).
    out: Option<BufWriter<File>>,
    path: PathBuf,
    width: Option<usize>,
    names: Option<Vec<String>>,
    last_sync: Instant,
}

impl Log {
    fn open(opts: &RecordOptions) -> Result<Log> {
        let path = &opts.output;
        let io = |e| Error::io(path, e);
        let mut names = opts.columns.clone();
        let mut header_written = false;
        let file = match opts.mode {
            OutputMode::CreateNew => OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)
                .map_err(|e| {
                    if e.kind() == std::io::ErrorKind::AlreadyExists {
                        Error::Input(format!(
                            "{} exists; give --force to overwrite it or --append to add to it",
                            path.display()
                        ))
                    } else {
                        io(e)
                    }
                })
                .and_then(|f| lock_alone(f, path))?,
            OutputMode::Overwrite => {
                // Truncated only once this process holds the lock: never under another writer.
                let f = OpenOptions::new()
                    .write(true)
                    .create(true)
                    .truncate(false)
                    .open(path)
                    .map_err(io)?;
                let f = lock_alone(f, path)?;
                f.set_len(0).map_err(io)?;
                f
            }
            OutputMode::Append => {
                let f = OpenOptions::new()
                    .read(true)
                    .append(true)
                    .create(true)
                    .open(path)
                    .map_err(io)?;
                let mut f = lock_alone(f, path)?;
                let mut first = String::new();
                BufReader::new(&f).read_line(&mut first).map_err(io)?;
                if !first.is_empty() {
                    let existing: Vec<String> =
                        first.trim_end().split(',').map(str::to_string).collect();
                    if existing.first().map(String::as_str) != Some(TIME_COLUMN)
                        || existing.len() < 2
                    {
                        return Err(Error::Input(format!(
                            "{}: cannot append: its first line is not a `{TIME_COLUMN},...` \
                             header written by `imucal record`",
                            path.display()
                        )));
                    }
                    let existing = existing[1..].to_vec();
                    if let Some(n) = &names {
                        if *n != existing {
                            return Err(Error::Input(format!(
                                "{}: cannot append: its columns are {} but --columns gives {}",
                                path.display(),
                                existing.join(","),
                                n.join(",")
                            )));
                        }
                    }
                    names = Some(existing);
                    header_written = true;
                    ensure_final_newline(&mut f, path)?;
                }
                f
            }
        };
        let mut log = Log {
            out: Some(BufWriter::with_capacity(1 << 16, file)),
            path: path.clone(),
            width: names.as_ref().map(Vec::len),
            names: None,
            last_sync: Instant::now(),
        };
        if let Some(n) = names {
            if !header_written {
                log.write_header(&n)?;
            }
            log.names = Some(n);
        }
        log.sync()?;
        Ok(log)
    }

    /// A log that writes nothing: only its width and names are kept.
    fn discard(opts: &RecordOptions) -> Log {
        Log {
            out: None,
            path: opts.output.clone(),
            width: opts.columns.as_ref().map(Vec::len),
            names: opts.columns.clone(),
            last_sync: Instant::now(),
        }
    }

    fn write_header(&mut self, names: &[String]) -> Result<()> {
        let Some(out) = self.out.as_mut() else {
            return Ok(());
        };
        writeln!(out, "{TIME_COLUMN},{}", names.join(",")).map_err(|e| Error::io(&self.path, e))
    }

    /// Writes a row if it has the log's width (locking the width on the first row).
    fn row(&mut self, time: &str, fields: &[&str]) -> Result<bool> {
        match self.width {
            Some(w) if w != fields.len() => return Ok(false),
            Some(_) => {}
            None => {
                let names: Vec<String> = (1..=fields.len()).map(|i| format!("c{i}")).collect();
                self.write_header(&names)?;
                self.width = Some(fields.len());
                self.names = Some(names);
            }
        }
        let Some(out) = self.out.as_mut() else {
            return Ok(true);
        };
        let io = |e| Error::io(&self.path, e);
        out.write_all(time.as_bytes()).map_err(io)?;
        for f in fields {
            out.write_all(b",").map_err(io)?;
            out.write_all(f.as_bytes()).map_err(io)?;
        }
        out.write_all(b"\n").map_err(io)?;
        Ok(true)
    }

    fn sync(&mut self) -> Result<()> {
        if let Some(out) = self.out.as_mut() {
            out.flush().map_err(|e| Error::io(&self.path, e))?;
            out.get_ref()
                .sync_data()
                .map_err(|e| Error::io(&self.path, e))?;
        }
        self.last_sync = Instant::now();
        Ok(())
    }

    fn sync_if_due(&mut self) -> Result<()> {
        if self.last_sync.elapsed() >= SYNC_INTERVAL {
            self.sync()?;
        }
        Ok(())
    }
}

/// A log cut off mid-row (a crash of an earlier run) gets a line ending, so that appended rows
/// do not merge with the cut one (which the reader then skips as a short row).
fn ensure_final_newline(f: &mut File, path: &Path) -> Result<()> {
    let io = |e| Error::io(path, e);
    let len = f.metadata().map_err(io)?.len();
    if len == 0 {
        return Ok(());
    }
    f.seek(SeekFrom::Start(len - 1)).map_err(io)?;
    let mut last = [0u8; 1];
    f.read_exact(&mut last).map_err(io)?;
    if last[0] != b'\n' {
        f.write_all(b"\n").map_err(io)?;
    }
    Ok(())
}

fn host_time() -> String {
    let t = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default();
    format!("{}.{:06}", t.as_secs(), t.subsec_micros())
}

/// The state of one recording, whatever the source.
struct Recorder<'a> {
    opts: &'a RecordOptions,
    log: Log,
    /// Gets the fields of each row as it is written.
    on_row: &'a mut dyn FnMut(&[&str]),
    splitter: LineSplitter,
    /// The next line may have been cut at its start (a port just opened).
    first_line: bool,
    samples: u64,
    bad: u64,
    partial: u64,
    reconnects: u64,
    start: Instant,
    last_status: (Instant, u64),
}

impl<'a> Recorder<'a> {
    fn new(
        opts: &'a RecordOptions,
        first_line: bool,
        keep: bool,
        on_row: &'a mut dyn FnMut(&[&str]),
    ) -> Result<Recorder<'a>> {
        Ok(Recorder {
            opts,
            log: if keep {
                Log::open(opts)?
            } else {
                Log::discard(opts)
            },
            on_row,
            splitter: LineSplitter::new(),
            first_line,
            samples: 0,
            bad: 0,
            partial: 0,
            reconnects: 0,
            start: Instant::now(),
            last_status: (Instant::now(), 0),
        })
    }

    /// Why to stop now, if a limit or a stop request says so. A limit that is reached wins
    /// over a stop request that came with it: the recording is then complete as asked (a
    /// console that closes as the last sample arrives raises the flag too).
    fn limit_reached(&self, stop: &AtomicBool) -> Option<StopReason> {
        if self.opts.samples.is_some_and(|n| self.samples >= n) {
            Some(StopReason::Samples)
        } else if self
            .opts
            .duration
            .is_some_and(|d| self.start.elapsed() >= d)
        {
            Some(StopReason::Duration)
        } else if stop.load(Ordering::SeqCst) {
            Some(StopReason::Signal)
        } else {
            None
        }
    }

    /// Handles one chunk of bytes: splits, classifies, writes and counts.
    fn take(&mut self, bytes: &[u8]) -> Result<()> {
        let time = host_time();
        let mut result = Ok(());
        let Recorder {
            opts,
            log,
            on_row,
            splitter,
            first_line,
            samples,
            bad,
            partial,
            ..
        } = self;
        splitter.feed(bytes, |piece| {
            if result.is_err() || opts.samples.is_some_and(|n| *samples >= n) {
                return;
            }
            let line = match piece {
                Piece::Overlong => {
                    *bad += 1;
                    *first_line = false;
                    return;
                }
                Piece::Line(l) => l,
            };
            let kind = classify(line);
            if kind == LineKind::Blank {
                return;
            }
            if std::mem::take(first_line) {
                *partial += 1;
                return;
            }
            match kind {
                LineKind::Values(fields) => match log.row(&time, &fields) {
                    Ok(true) => {
                        *samples += 1;
                        on_row(&fields);
                    }
                    Ok(false) => *bad += 1,
                    Err(e) => result = Err(e),
                },
                LineKind::Garbage => *bad += 1,
                LineKind::Blank => {}
            }
        });
        result
    }

    /// The input ended (or the device went away): an unfinished line is partial.
    fn cut(&mut self) -> Result<()> {
        if self.splitter.discard_partial() {
            self.partial += 1;
        }
        self.log.sync()
    }

    /// Syncs when due and calls `status` about four times a second.
    fn tick(&mut self, state: PortState, status: &mut dyn FnMut(&Status)) -> Result<()> {
        self.log.sync_if_due()?;
        let (t, n) = self.last_status;
        if t.elapsed() >= STATUS_INTERVAL {
            status(&Status {
                samples: self.samples,
                bad_lines: self.bad,
                partial_lines: self.partial,
                rate_hz: (self.samples - n) as f64 / t.elapsed().as_secs_f64(),
                elapsed_s: self.start.elapsed().as_secs_f64(),
                reconnects: self.reconnects,
                state,
            });
            self.last_status = (Instant::now(), self.samples);
        }
        Ok(())
    }

    /// Syncs the log for good and sums up.
    fn finish(mut self, reason: StopReason) -> Result<RecordSummary> {
        self.log.sync()?;
        if let Some(out) = &self.log.out {
            out.get_ref()
                .sync_all()
                .map_err(|e| Error::io(&self.log.path, e))?;
        }
        let duration_s = self.start.elapsed().as_secs_f64();
        Ok(RecordSummary {
            output: self.opts.output.clone(),
            columns: self
                .log
                .names
                .iter()
                .flat_map(|n| std::iter::once(TIME_COLUMN.to_string()).chain(n.iter().cloned()))
                .collect(),
            samples: self.samples,
            bad_lines: self.bad,
            partial_lines: self.partial,
            duration_s,
            rate_hz: if duration_s > 0.0 {
                self.samples as f64 / duration_s
            } else {
                0.0
            },
            reconnects: self.reconnects,
            stopped_by: reason,
        })
    }
}

/// Records until a limit, a stop request (`stop` set, e.g. by
/// [`super::signal::stop_on_signals`]), the device's disappearance without `reconnect`, or
/// the end of a `--from` file. `status` is called about four times a second.
pub fn record(
    opts: &RecordOptions,
    stop: &AtomicBool,
    status: &mut dyn FnMut(&Status),
) -> Result<RecordSummary> {
    record_rows(opts, true, stop, status, &mut |_| {})
}

/// [`record`], handing the fields of every row written to `on_row` as it is written (`imucal
/// live` follows a recording so). With `keep` false nothing is written to `opts.output`
/// (its mode is not looked at): the rows are only handed over, checked and counted as a
/// recording checks and counts them.
pub fn record_rows(
    opts: &RecordOptions,
    keep: bool,
    stop: &AtomicBool,
    status: &mut dyn FnMut(&Status),
    on_row: &mut dyn FnMut(&[&str]),
) -> Result<RecordSummary> {
    match &opts.source {
        Source::Port { path, baud } => {
            let port = SerialPort::open(path, *baud)?;
            let r = Recorder::new(opts, true, keep, on_row)?;
            record_port(port, r, path, *baud, opts, stop, status)
        }
        Source::Stream(path) => record_stream(path, opts, stop, status, keep, on_row),
    }
}

fn record_port(
    port: SerialPort,
    mut r: Recorder<'_>,
    path: &Path,
    baud: Option<u32>,
    opts: &RecordOptions,
    stop: &AtomicBool,
    status: &mut dyn FnMut(&Status),
) -> Result<RecordSummary> {
    let mut port = Some(port);
    let mut buf = vec![0u8; 1 << 16];
    let reason = loop {
        if let Some(reason) = r.limit_reached(stop) {
            if let (StopReason::Signal, Some(p)) = (reason, port.as_mut()) {
                drain(p, &mut buf, &mut r)?;
            }
            break reason;
        }
        let state = match port.as_mut() {
            Some(p) => {
                match p.read_timeout(&mut buf, POLL)? {
                    ReadEvent::Data(n) => r.take(&buf[..n])?,
                    ReadEvent::Timeout => {}
                    ReadEvent::Closed => {
                        port = None;
                        r.cut()?;
                        if !opts.reconnect {
                            break StopReason::Disconnected;
                        }
                    }
                }
                PortState::Connected
            }
            None => {
                std::thread::sleep(REOPEN_POLL);
                if SerialPort::may_exist(path) {
                    if let Ok(p) = SerialPort::open(path, baud) {
                        port = Some(p);
                        r.first_line = true;
                        r.reconnects += 1;
                    }
                }
                PortState::Waiting
            }
        };
        r.tick(state, status)?;
    };
    r.finish(reason)
}

/// Reads what is already waiting on the port (after a stop request), without waiting.
fn drain(port: &mut SerialPort, buf: &mut [u8], r: &mut Recorder<'_>) -> Result<()> {
    for _ in 0..64 {
        match port.read_timeout(buf, Duration::ZERO)? {
            ReadEvent::Data(n) => r.take(&buf[..n])?,
            ReadEvent::Timeout | ReadEvent::Closed => break,
        }
    }
    Ok(())
}

/// Records a file, or standard input for `-`, to its end ([`StreamInput`]: every wait,
/// opening the input included, ends on time for `--duration` and a stop request).
fn record_stream<'a>(
    path: &Path,
    opts: &RecordOptions,
    stop: &AtomicBool,
    status: &mut dyn FnMut(&Status),
    keep: bool,
    on_row: &'a mut dyn FnMut(&[&str]),
) -> Result<RecordSummary> {
    let start = Instant::now();
    let over =
        || stop.load(Ordering::SeqCst) || opts.duration.is_some_and(|d| start.elapsed() >= d);
    let input = StreamInput::open(path, &over)?;
    let mut r = Recorder::new(opts, false, keep, on_row)?;
    r.start = start;
    let Some(mut input) = input else {
        let reason = r.limit_reached(stop).unwrap_or(StopReason::Signal);
        return r.finish(reason);
    };
    let reason = loop {
        if let Some(reason) = r.limit_reached(stop) {
            if reason == StopReason::Signal {
                while let Chunk::Data(b) = input.next(Duration::ZERO) {
                    r.take(&b)?;
                }
            }
            break reason;
        }
        match input.next(POLL) {
            Chunk::Data(b) => r.take(&b)?,
            Chunk::Timeout => {}
            Chunk::End => {
                r.cut()?;
                break StopReason::EndOfInput;
            }
            Chunk::Failed(e) => return Err(Error::io(path, e)),
        }
        r.tick(PortState::Connected, status)?;
    };
    r.finish(reason)
}

/// What the reading side of a `--from` recording hands over.
enum Chunk {
    /// Bytes read.
    Data(Vec<u8>),
    /// Nothing arrived within the wait.
    Timeout,
    /// The input ended.
    End,
    /// Opening or reading failed.
    Failed(std::io::Error),
}

/// A `--from` file or pipe, read on a thread of its own so that every wait on it (the
/// opening of a FIFO that has no writer yet, a read from a silent pipe) is bounded: the
/// recording loop waits at most [`POLL`] for each chunk, and so sees `--duration` and a stop
/// request on time, on every OS. A reading thread still blocked when the recording ends stays
/// so until its input delivers or the process exits. When no thread can be started (a process
/// limit), the input is read on the calling thread, each read then waiting for the input.
enum StreamInput {
    /// Chunks from the reading thread.
    Thread(Receiver<std::io::Result<Vec<u8>>>),
    /// Read here.
    Here(Box<dyn Read>),
}

/// Bytes a read asks for.
const CHUNK: usize = 1 << 16;

fn open_stream(path: &Path) -> std::io::Result<Box<dyn Read>> {
    Ok(if path.as_os_str() == "-" {
        Box::new(std::io::stdin())
    } else {
        Box::new(File::open(path)?)
    })
}

impl StreamInput {
    /// Starts reading `path` (`-` for standard input): waits until it is open, until
    /// `stop_at` says to give up (`None`: the input was never opened), or for an error.
    fn open(path: &Path, stop_at: &dyn Fn() -> bool) -> Result<Option<StreamInput>> {
        let (tx, rx) = mpsc::sync_channel::<std::io::Result<Vec<u8>>>(4);
        let owned = path.to_path_buf();
        let reader = move || {
            let mut input = match open_stream(&owned) {
                Ok(input) => input,
                Err(e) => return drop(tx.send(Err(e))),
            };
            if tx.send(Ok(Vec::new())).is_err() {
                return;
            }
            let mut buf = vec![0u8; CHUNK];
            loop {
                let chunk = match input.read(&mut buf) {
                    Ok(n) => Ok(buf[..n].to_vec()),
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                    Err(e) => Err(e),
                };
                let last = !matches!(&chunk, Ok(c) if !c.is_empty());
                if tx.send(chunk).is_err() || last {
                    return;
                }
            }
        };
        if std::thread::Builder::new()
            .name("record-input".into())
            .spawn(reader)
            .is_err()
        {
            let input = open_stream(path).map_err(|e| Error::io(path, e))?;
            return Ok(Some(StreamInput::Here(input)));
        }
        loop {
            match rx.recv_timeout(POLL) {
                Ok(Ok(_)) => return Ok(Some(StreamInput::Thread(rx))),
                Ok(Err(e)) => return Err(Error::io(path, e)),
                Err(RecvTimeoutError::Timeout) if stop_at() => return Ok(None),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(Error::io(
                        path,
                        std::io::Error::other("input thread stopped"),
                    ))
                }
            }
        }
    }

    /// The next chunk, waiting at most `wait`; read on the calling thread, as long as the
    /// read takes (nothing is read for a zero `wait`).
    fn next(&mut self, wait: Duration) -> Chunk {
        let got = match self {
            StreamInput::Thread(rx) => match rx.recv_timeout(wait) {
                Ok(got) => got,
                Err(RecvTimeoutError::Timeout) => return Chunk::Timeout,
                Err(RecvTimeoutError::Disconnected) => return Chunk::End,
            },
            StreamInput::Here(_) if wait.is_zero() => return Chunk::Timeout,
            StreamInput::Here(input) => {
                let mut buf = vec![0u8; CHUNK];
                match input.read(&mut buf) {
                    Ok(n) => {
                        buf.truncate(n);
                        Ok(buf)
                    }
                    // A signal: back to the loop, which looks at the stop flag.
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => return Chunk::Timeout,
                    Err(e) => Err(e),
                }
            }
        };
        match got {
            Ok(b) if b.is_empty() => Chunk::End,
            Ok(b) => Chunk::Data(b),
            Err(e) => Chunk::Failed(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations() {
        let d = |s| parse_duration(s).unwrap().as_secs_f64();
        assert_eq!(d("30"), 30.0);
        assert_eq!(d("2.5"), 2.5);
        assert_eq!(d("10s"), 10.0);
        assert_eq!(d("5m"), 300.0);
        assert_eq!(d("1h"), 3600.0);
        assert_eq!(d("250ms"), 0.25);
        for bad in ["", "ten", "-1", "5d", "nan", "1e300h"] {
            let e = parse_duration(bad).unwrap_err().to_string();
            assert!(e.contains("examples"), "{bad}: {e}");
        }
    }

    /// A stop request that comes as the sample limit is reached does not hide that the
    /// recording is complete; before the limit it stops the recording.
    #[test]
    fn a_reached_limit_wins_over_a_stop_request() {
        let dir = std::env::temp_dir().join(format!("imucal-limit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let opts = RecordOptions {
            source: Source::Stream(dir.join("in.txt")),
            output: dir.join("log.csv"),
            mode: OutputMode::Overwrite,
            columns: None,
            duration: None,
            samples: Some(3),
            reconnect: false,
        };
        let mut on_row = |_: &[&str]| {};
        let mut r = Recorder::new(&opts, false, true, &mut on_row).unwrap();
        let stop = AtomicBool::new(false);
        assert_eq!(r.limit_reached(&stop), None);
        stop.store(true, Ordering::SeqCst);
        assert_eq!(r.limit_reached(&stop), Some(StopReason::Signal));
        r.samples = 3;
        assert_eq!(r.limit_reached(&stop), Some(StopReason::Samples));
        stop.store(false, Ordering::SeqCst);
        assert_eq!(r.limit_reached(&stop), Some(StopReason::Samples));
        drop(r);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
