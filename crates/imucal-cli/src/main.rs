//! `imucal`: calibrate MEMS accelerometers, gyroscopes and magnetometers from raw logs.
//!
//! This binary only parses arguments, calls the `imucal` library and prints. Results go to
//! stdout (as JSON with `--json`), progress and warnings to stderr.
//!
//! Exit codes: 0 success; 1 operating-system failure (a file cannot be written, a port
//! vanished); 2 bad usage or unreadable / invalid input; 3 the data cannot support the
//! requested analysis (too few samples, one-sided coverage, not still...).

mod args;
mod cmd;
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
///   imucal lab                                the whole lab on simulated data
#[derive(Debug, Parser)]
#[command(name = "imucal", version, about, long_about, verbatim_doc_comment)]
#[command(
    after_help = "Exit codes: 0 ok, 1 OS error, 2 bad usage or input, 3 data cannot support the analysis."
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
    Gyro(Box<cmd::gyro::Args>),
    Allan(Box<cmd::allan::Args>),
    /// Simulated raw logs with known truth (tumble, six-position, gyro, turns) and a simulated device.
    Sim(cmd::sim::Args),
    Record(cmd::record::Args),
    Lab(cmd::lab::Args),
    Report(cmd::report::Args),
    /// List the serial ports (path, driver, description) that `record --port` accepts.
    Ports(cmd::ports::Args),
    /// List the sensor profiles (LSB per unit, range, noise) that --profile accepts.
    Profiles(cmd::profiles::Args),
}

fn main() {
    let cli = Cli::parse();
    let ctx = output::Ctx {
        json: cli.json,
        quiet: cli.quiet,
    };
    let result = match cli.command {
        Command::Inspect(a) => cmd::inspect::run(a, &ctx),
        Command::Ellipse(a) => cmd::ellipse::run(a, &ctx),
        Command::Naive(a) => cmd::naive::run(a, &ctx),
        Command::Fit(a) => cmd::fit::run(*a, &ctx),
        Command::Apply(a) => cmd::apply::run(a, &ctx),
        Command::Compare(a) => cmd::compare::run(a, &ctx),
        Command::Gyro(a) => cmd::gyro::run(*a, &ctx),
        Command::Allan(a) => cmd::allan::run(*a, &ctx),
        Command::Sim(a) => cmd::sim::run(a, &ctx),
        Command::Record(a) => cmd::record::run(a, &ctx),
        Command::Lab(a) => cmd::lab::run(a, &ctx),
        Command::Report(a) => cmd::report::run(a, &ctx),
        Command::Ports(a) => cmd::ports::run(a, &ctx),
        Command::Profiles(a) => cmd::profiles::run(a, &ctx),
    };
    if let Err(err) = result {
        std::process::exit(output::report_error(&err));
    }
}
