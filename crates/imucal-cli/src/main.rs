//! `imucal`: calibrate MEMS accelerometers, gyroscopes and magnetometers from raw logs.
//!
//! This binary only parses arguments, calls the `imucal` library and prints. Results go to
//! stdout (as JSON with `--json`), progress and warnings to stderr.
//!
//! Exit codes: 0 success; 1 the operating system failed during the run (an output cannot be
//! written, the disk is full, standard output is closed, a port vanished); 2 bad usage, or an
//! input that cannot be used (missing, unreadable, invalid values, a refused output path);
//! 3 the data cannot support the requested analysis (too few samples, one-sided coverage, not
//! still...). A signal (Ctrl-C) ends the process as that signal, after removing the temporary
//! files of unfinished outputs.

mod args;
mod cmd;
mod live_view;
mod output;

use clap::{Parser, Subcommand};

/// Calibrate MEMS IMUs (accelerometer, gyroscope, magnetometer) from raw logs, and prove it.
///
/// Typical lab workflow:
///   imucal inspect tumble.csv                 what is in this log?
///   imucal fit tumble.csv --profile mpu9250 --sensor accel -o accel.json
///   imucal apply --cal accel.json tumble.csv -o calibrated.csv
///   imucal gyro bias still.csv --profile mpu9250
///   imucal allan still_1h.csv --rate 50 --profile mpu9250
///   imucal export accel.json --format ardupilot -o accel.param
///   imucal lab                                the whole lab on simulated data
#[derive(Debug, Parser)]
#[command(name = "imucal", version, about, long_about, verbatim_doc_comment)]
#[command(
    after_help = "Exit codes: 0 ok, 1 OS error while running (write failed, disk full, device gone), 2 bad usage or unusable input, 3 data cannot support the analysis."
)]
struct Cli {
    /// Print results as one JSON object on stdout (for scripts).
    #[arg(long, global = true)]
    json: bool,

    /// No progress bars or notes on stderr (warnings and errors still print).
    #[arg(long, short, global = true)]
    quiet: bool,

    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Inspect(cmd::inspect::Args),
    Ellipse(cmd::ellipse::Args),
    Naive(cmd::naive::Args),
    Fit(Box<cmd::fit::Args>),
    Apply(cmd::apply::Args),
    Compare(cmd::compare::Args),
    Export(cmd::export::Args),
    Gyro(Box<cmd::gyro::Args>),
    Allan(Box<cmd::allan::Args>),
    /// Multi-position calibration of accelerometer and gyroscope together (imu_tk's method):
    /// still poses and hand-held turns between them, from one session.
    Multipos(Box<cmd::multipos::Args>),
    Align(Box<cmd::align::Args>),
    /// Simulated raw logs with known truth (tumble, six-position, gyro, turns, multipos) and a simulated device.
    Sim(cmd::sim::Args),
    Record(cmd::record::Args),
    Live(Box<cmd::live::Args>),
    Lab(cmd::lab::Args),
    Report(cmd::report::Args),
    /// List the serial ports (path, driver, description) that `record --port` accepts.
    Ports(cmd::ports::Args),
    /// List the sensor profiles (LSB per unit, range, noise) that --profile accepts.
    Profiles(cmd::profiles::Args),
}

fn main() {
    // Without it an interrupted run would only leave a hidden temporary file beside its
    // output; failing to install it (no pipe left) changes nothing else.
    let _ = imucal::io::remove_temp_files_on_signals();
    let cli = Cli::parse();
    let ctx = output::Ctx {
        json: cli.json,
        quiet: cli.quiet,
        stdout_closed: output::stdout_was_closed(),
    };
    // A malformed SOURCE_DATE_EPOCH is refused before any work rather than replaced by the
    // clock in the files written.
    if ctx.stdout_closed {
        imucal::io::note_stdout_closed();
    }
    if let Err(err) = imucal::calfile::source_date_epoch() {
        std::process::exit(output::report_error(&err.into()));
    }
    if let Err(err) = imucal::io::max_values_from_env() {
        std::process::exit(output::report_error(&err.into()));
    }
    let result = match cli.command {
        Command::Inspect(a) => cmd::inspect::run(a, &ctx),
        Command::Ellipse(a) => cmd::ellipse::run(a, &ctx),
        Command::Naive(a) => cmd::naive::run(a, &ctx),
        Command::Fit(a) => cmd::fit::run(*a, &ctx),
        Command::Apply(a) => cmd::apply::run(a, &ctx),
        Command::Compare(a) => cmd::compare::run(a, &ctx),
        Command::Export(a) => cmd::export::run(a, &ctx),
        Command::Gyro(a) => cmd::gyro::run(*a, &ctx),
        Command::Allan(a) => cmd::allan::run(*a, &ctx),
        Command::Multipos(a) => cmd::multipos::run(*a, &ctx),
        Command::Align(a) => cmd::align::run(*a, &ctx),
        Command::Sim(a) => cmd::sim::run(a, &ctx),
        Command::Record(a) => cmd::record::run(a, &ctx),
        Command::Live(a) => cmd::live::run(*a, &ctx),
        Command::Lab(a) => cmd::lab::run(a, &ctx),
        Command::Report(a) => cmd::report::run(a, &ctx),
        Command::Ports(a) => cmd::ports::run(a, &ctx),
        Command::Profiles(a) => cmd::profiles::run(a, &ctx),
    };
    if let Err(err) = result {
        std::process::exit(output::report_error(&err));
    }
}
