//! `imucal record`: a device's serial line stream to a CSV log.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::bail;
use imucal::serial::record::{
    parse_duration, record, OutputMode, PortState, RecordOptions, Source, StopReason,
};
use imucal::serial::signal::stop_on_signals;

use crate::output::Ctx;

/// Record a board's serial output (raw counts, one sample per line) to a CSV log.
///
/// Each line is checked: rows of numbers (separated by commas, spaces, tabs or semicolons;
/// CR, LF or CRLF endings) are written as they arrive, with a host time stamp first:
///
///   host_time_s,c1,c2,c3
///   1765670400.123456,-132,40,16371
///
/// `host_time_s` is the host's clock in seconds since the Unix epoch when the line arrived.
/// Text, noise and rows with another number of fields than the first row are counted as bad
/// lines and not written; the first line after the port opens (its start may have been missed)
/// and a line cut off by an unplug are counted as partial. The file is synced to disk at least
/// twice a second and on Ctrl-C / SIGTERM (on Windows also when the console window closes),
/// which end the recording cleanly. The log's lines end with LF on every OS.
///
/// Ports: /dev/ttyACM0, /dev/ttyUSB0 on Linux; /dev/cu.usbmodem... on macOS; COM3 on Windows
/// (`imucal ports` lists them). --from reads a captured file (a PuTTY log) or `-` (a pipe)
/// instead of a port, with the same checks, to its end.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Examples:\n  imucal record --port /dev/ttyACM0 --baud 115200 -o tumble.csv --columns ax,ay,az --duration 2m\n  imucal record --port COM3 -o tumble.csv --columns ax,ay,az --samples 6000\n  imucal record --from putty.log -o tumble.csv --columns ax,ay,az"
)]
pub struct Args {
    /// The serial port: /dev/ttyACM0, /dev/ttyUSB0, /dev/cu.usbmodem1101, COM3 (see
    /// `imucal ports`).
    #[arg(long, value_name = "PORT", required_unless_present = "from")]
    pub port: Option<PathBuf>,

    /// Read captured lines from FILE (or `-`, standard input) instead of a port.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["port", "reconnect"])]
    pub from: Option<PathBuf>,

    /// Line speed in bits per second (the firmware's Serial.begin value).
    #[arg(long, value_name = "B", default_value_t = 115200)]
    pub baud: u32,

    /// The CSV log to write (refused if it exists, unless --force or --append).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,

    /// Names of the device's fields, comma-separated (default c1,c2,...): ax,ay,az.
    #[arg(long, value_name = "NAMES")]
    pub columns: Option<String>,

    /// Stop after this long: seconds (90, 2.5) or 10s, 5m, 1h.
    #[arg(long, value_name = "TIME")]
    pub duration: Option<String>,

    /// Stop after this many samples (rows).
    #[arg(long, value_name = "N")]
    pub samples: Option<u64>,

    /// When the device goes away (unplugged), wait for it to come back and go on in the same file.
    #[arg(long)]
    pub reconnect: bool,

    /// Overwrite the output if it exists.
    #[arg(long, conflicts_with = "append")]
    pub force: bool,

    /// Add to the output if it exists (its header must match).
    #[arg(long)]
    pub append: bool,
}

/// Refuses arguments that would record nothing or into the wrong place: a zero --samples or
/// --duration, an output that is the port itself or the --from file (by any spelling, with
/// --force or --append too), or an output that is not a regular file (the log is synced to
/// disk as it grows, which a device, FIFO or standard output cannot do).
fn check(args: &Args, duration: Option<std::time::Duration>) -> anyhow::Result<()> {
    let refuse = |m: String| Err(imucal::Error::Input(m).into());
    if args.samples == Some(0) {
        return refuse("--samples 0 would record nothing; give at least 1".into());
    }
    if duration.is_some_and(|d| d.is_zero()) {
        return refuse(format!(
            "--duration {} would record nothing; give a positive time such as 10s",
            args.duration.as_deref().unwrap_or("0")
        ));
    }
    if args
        .port
        .as_deref()
        .is_some_and(|port| imucal::io::same_file(&args.output, port))
    {
        return refuse(format!(
            "-o {} is the port itself; give a file name for the log, e.g. -o tumble.csv",
            args.output.display()
        ));
    }
    if imucal::io::is_stdio(&args.output) {
        return refuse(
            "-o - is standard output; record writes a regular file (synced as it grows): give a file name (./- for one named -)".into(),
        );
    }
    let from: Vec<&std::path::Path> = args.from.as_deref().into_iter().collect();
    imucal::io::check_outputs(&[("-o", &args.output)], &from)?;
    if let Ok(m) = std::fs::metadata(&args.output) {
        if let Some(kind) = imucal::io::not_a_file(&m) {
            return refuse(format!(
                "-o {} is {kind}; record writes a regular file (synced as it grows): give a file name",
                args.output.display()
            ));
        }
    }
    Ok(())
}

/// Records until a limit, Ctrl-C / SIGTERM, or the device's disappearance.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<()> {
    let duration = args.duration.as_deref().map(parse_duration).transpose()?;
    check(&args, duration)?;
    let columns = match &args.columns {
        Some(c) => {
            let names: Vec<String> = c.split(',').map(|s| s.trim().to_string()).collect();
            if names.iter().any(|n| {
                n.is_empty()
                    || n.contains(|c: char| c.is_whitespace() || c.is_control() || c == '"')
            }) {
                bail!(imucal::Error::Input(format!(
                    "--columns {c:?}: names must be non-empty and without spaces, control characters or quotes, e.g. ax,ay,az"
                )));
            }
            Some(names)
        }
        None => None,
    };
    let source = match (args.port, args.from) {
        (_, Some(file)) => Source::Stream(file),
        (Some(path), None) => Source::Port {
            path,
            baud: Some(args.baud),
        },
        (None, None) => bail!(imucal::Error::Input(
            "give --port (a serial port) or --from (a file, or - for a pipe)".into()
        )),
    };
    let opts = RecordOptions {
        source,
        output: args.output,
        mode: if args.append {
            OutputMode::Append
        } else if args.force {
            OutputMode::Overwrite
        } else {
            OutputMode::CreateNew
        },
        columns,
        duration,
        samples: args.samples,
        reconnect: args.reconnect,
    };
    let stop = stop_on_signals()?;
    let live = !ctx.quiet && std::io::stderr().is_terminal();
    let mut shown = false;
    let mut status = |s: &imucal::serial::record::Status| {
        if !live {
            return;
        }
        let state = match s.state {
            PortState::Connected => String::new(),
            PortState::Waiting => "  device gone, waiting for it...".into(),
        };
        eprint!(
            "\r\x1b[K{:>8.1} s  {} samples  {:.0} Hz  {} bad  {} partial  {} reconnects{state}",
            s.elapsed_s, s.samples, s.rate_hz, s.bad_lines, s.partial_lines, s.reconnects
        );
        shown = true;
    };
    let summary = record(&opts, stop, &mut status)?;
    if shown {
        eprintln!();
    }
    ctx.emit(&summary, || {
        format!(
            "{}: {} samples in {:.1} s ({:.1} Hz), {} bad lines, {} partial lines, {} reconnects; \
             stopped by {}\n",
            summary.output.display(),
            summary.samples,
            summary.duration_s,
            summary.rate_hz,
            summary.bad_lines,
            summary.partial_lines,
            summary.reconnects,
            match summary.stopped_by {
                StopReason::Samples => "--samples",
                StopReason::Duration => "--duration",
                StopReason::Signal => "a signal (Ctrl-C / SIGTERM)",
                StopReason::Disconnected => "the device going away",
                StopReason::EndOfInput => "the end of the input",
            }
        )
    })?;
    if summary.stopped_by == StopReason::Signal {
        // The log is complete and synced and the summary printed: end as the signal would
        // have (exit status 130 for Ctrl-C, 143 for SIGTERM, as the README says).
        imucal::serial::signal::end_by_received_signal();
    }
    if summary.stopped_by == StopReason::Disconnected {
        bail!(imucal::Error::io(
            opts.source.path(),
            std::io::Error::new(
                std::io::ErrorKind::NotConnected,
                format!(
                    "the device went away; the {} samples received are in {} \
                     (give --reconnect to wait for it and go on)",
                    summary.samples,
                    opts.output.display()
                )
            )
        ));
    }
    Ok(())
}
