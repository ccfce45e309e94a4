//! `imucal live`: guided calibration while the sensor streams (see `docs/live.md`).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Result};
use imucal::core::SensorKind;
use imucal::fit::ellipsoid::{
    EllipsoidFit, Field, FieldConstraint, FitOptions, Method, Model, Saturation, TargetTolerance,
};
use imucal::gyro::{BiasEstimate, Stillness};
use imucal::live::gyro_bias::DEFAULT_MAX_BIAS_SE;
use imucal::live::{
    Control, Feed, Hooks, Pace, PortFeed, Replay, Request, RowPick, Session, SessionOptions,
    Snapshot, State, Until,
};
use imucal::profile::Profile;
use imucal::serial::record::{parse_duration, OutputMode, RecordOptions, Source};
use imucal::serve::{PageRequest, ServeOptions, Server};
use serde::Serialize;

use crate::args::{command_line, InputArgs, OutputArg};
use crate::cmd::fit::SensorArg;
use crate::output::Ctx;

/// Calibrate while the sensor streams: turn it and watch the sphere of directions fill up.
///
/// Reads a device (--port, as `imucal record` does) or a log (--from, replayed at its own
/// pace by its time column or --rate, or --fast), refits in the background as samples
/// arrive (the method of `imucal fit`), shows the empty regions, MotionCal's four figures
/// and in words which side of the sensor still has to face the field. With --until good
/// (the default) it ends by itself once the gaps, the determinacy and the residual meet the
/// thresholds `imucal fit` judges by; then it fits every sample as `imucal fit` does and
/// writes -o. Exit status 0 when good, 3 when it ended before good (Ctrl-C, the end of the
/// input, --timeout; the calibration is still written when determined, with a warning).
///
/// In a terminal: a full-screen view (q or Ctrl-C stops, s saves the calibration so far).
/// Otherwise one status line a second on stderr; --events writes every update as JSON.
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Examples:\n  imucal live --port /dev/ttyACM0 --columns 7,8,9 --profile icm20948 -o mag.json\n  imucal live --from tumble.csv --rate 100 --fast --sensor accel --profile mpu9250"
)]
pub struct Args {
    /// The serial port: /dev/ttyACM0, COM3 (see `imucal ports`).
    #[arg(long, value_name = "PORT", required_unless_present = "from")]
    pub port: Option<PathBuf>,

    /// Replay a captured log (or `-`, standard input, read to its end first) instead of a port.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["port", "reconnect", "baud", "save_raw"])]
    pub from: Option<PathBuf>,

    /// Replay --from as fast as it goes (the log's own time still paces the refits).
    #[arg(long, requires = "from")]
    pub fast: bool,

    /// Line speed in bits per second (--port).
    #[arg(long, value_name = "B")]
    pub baud: Option<u32>,

    /// When the device goes away, wait for it to come back and go on (--port).
    #[arg(long)]
    pub reconnect: bool,

    /// Keep every raw line the port gave in this CSV (as `imucal record -o` writes it,
    /// synced as it grows; refused if it exists, unless --force).
    #[arg(long, value_name = "FILE")]
    pub save_raw: Option<PathBuf>,

    /// Overwrite an existing --save-raw or --events file.
    #[arg(long)]
    pub force: bool,

    /// The sensor turned: mag (default) or accel (tumble mode).
    #[arg(long, value_enum, default_value_t = SensorArg::Mag)]
    pub sensor: SensorArg,

    /// What the session calibrates: tumble (turn the sensor through every direction) or
    /// gyro-bias (hold the board still until the gyro's bias is known to --max-bias-se).
    #[arg(long, value_enum, default_value_t = ModeArg::Tumble)]
    pub mode: ModeArg,

    /// gyro-bias: the limit of the bias's largest per-axis standard error, in the rate unit
    /// (deg/s with --profile or --scale, else the input's).
    #[arg(long, value_name = "DEG_S", default_value_t = DEFAULT_MAX_BIAS_SE)]
    pub max_bias_se: f64,

    /// When to end by itself: `good` (every criterion met) or `samples:N`.
    #[arg(long, value_name = "good|samples:N", default_value = "good")]
    pub until: String,

    /// End after this long if not ended before: seconds or 10s, 5m (session time).
    #[arg(long, value_name = "TIME")]
    pub timeout: Option<String>,

    /// Magnitude of a calibrated sample, as `imucal fit --field`: a number or `auto`
    /// (default: 1 for an accelerometer with --profile or --scale, else auto).
    #[arg(long, value_name = "F|auto")]
    pub field: Option<String>,

    /// Full-scale limit in raw counts, as `imucal fit --saturation`.
    #[arg(long, value_name = "LSB")]
    pub saturation: Option<f64>,

    /// Write every update as one JSON object per line to FILE (`-`: standard output).
    #[arg(long, value_name = "FILE")]
    pub events: Option<PathBuf>,

    /// Show the session in a browser too, served at ADDR (`127.0.0.1:0`: a free port): the
    /// samples in 3-D, the coverage sphere, the numbers and the advice, with Stop and Save
    /// buttons. Loopback only unless --allow-remote; the printed URL carries a token.
    #[arg(long, value_name = "ADDR")]
    pub serve: Option<String>,

    /// With --serve: accept other machines (the token is then the page's only guard).
    #[arg(long, requires = "serve")]
    pub allow_remote: bool,

    /// With --serve: print the page's URL but do not open a browser.
    #[arg(long, requires = "serve")]
    pub no_browser: bool,

    #[command(flatten)]
    pub input: InputArgs,

    #[command(flatten)]
    pub out: OutputArg,
}

/// `--mode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// Turn the sensor through every direction (the sphere; --sensor mag|accel).
    Tumble,
    /// A still gyro until its bias's standard error is at most --max-bias-se.
    GyroBias,
}

/// Where the samples come from.
enum Input {
    /// A log, replayed.
    Replay(Replay),
    /// A device, recorded as it streams.
    Port(PortFeed),
}

/// The summary printed at the end.
#[derive(Serialize)]
struct Summary {
    state: State,
    good: bool,
    samples: u64,
    bad_lines: u64,
    saturated: u64,
    gaps_percent: f64,
    missing: Option<String>,
    advice: String,
    /// The final fit's figures, when it is determined.
    fit: Option<FinalFit>,
    output: Option<String>,
    raw: Option<String>,
}

#[derive(Serialize)]
struct FinalFit {
    samples: usize,
    residual_rms: f64,
    relative_std: f64,
    offset: [f64; 3],
    matrix: [[f64; 3]; 3],
    field: f64,
}

fn parse_until(s: &str) -> Result<Until> {
    let t = s.trim();
    if t == "good" {
        return Ok(Until::Good);
    }
    if let Some(n) = t.strip_prefix("samples:") {
        if let Ok(n) = n.trim().parse::<u64>() {
            if n > 0 {
                return Ok(Until::Samples(n));
            }
        }
    }
    bail!(imucal::Error::Input(format!(
        "--until {s:?}: expected `good` or `samples:N` with N at least 1"
    )))
}

/// `imucal fit`'s options with its defaults (full model, ml, the field constraint when
/// needed), for --field and --saturation as `imucal fit` reads them.
fn fit_options(args: &Args, kind: SensorKind, converted: bool, scale: f64) -> Result<FitOptions> {
    let (field, saturation) = crate::cmd::fit::field_and_saturation(
        args.field.as_deref(),
        args.saturation,
        args.input.profile.as_deref(),
        kind,
        converted,
        scale,
    )?;
    let profile = args.input.profile.as_deref().and_then(Profile::find);
    Ok(FitOptions {
        field_constraint: if converted {
            FieldConstraint::WhenNeeded
        } else {
            FieldConstraint::Never
        },
        target_tolerance: TargetTolerance::expected(kind, profile),
        model: Model::Full,
        method: Method::Ml,
        field,
        reject_sigma: None,
        prefilter_norm_sigma: None,
        saturation,
        drop_saturated: false,
        robust: None,
        bias_correction: true,
    })
}

/// The 0-based field numbers of --columns for a port (whose lines carry no header).
fn port_columns(list: Option<&str>) -> Result<[usize; 3]> {
    let Some(list) = list else {
        return Ok([0, 1, 2]);
    };
    let refuse = || {
        imucal::Error::Input(format!(
            "--columns {list:?}: with --port give three field numbers (1-based, the device's \
             lines have no header), e.g. 7,8,9"
        ))
    };
    let v: Vec<usize> = list
        .split(',')
        .map(|s| s.trim().parse::<usize>().ok().filter(|n| *n >= 1))
        .collect::<Option<_>>()
        .ok_or_else(refuse)?;
    let v: [usize; 3] = v.try_into().map_err(|_| refuse())?;
    Ok(v.map(|n| n - 1))
}

/// Where the updates go: the events file, the status line or the terminal view.
struct Out<'a> {
    ctx: &'a Ctx,
    events: Option<Box<dyn Write>>,
    events_name: String,
    status_at: Option<Instant>,
    signal: &'static std::sync::atomic::AtomicBool,
    save: &'a dyn Fn(&Session) -> Result<()>,
    /// The browser view (--serve).
    server: Option<Server>,
    /// The full-screen terminal view (stdout and stderr terminals).
    view: Option<crate::live_view::View>,
}

impl Hooks for Out<'_> {
    fn poll(&mut self, control: &Control) {
        if self.signal.load(std::sync::atomic::Ordering::SeqCst) {
            control.request(Request::Stop);
        }
        if let Some(server) = &self.server {
            while let Some(r) = server.take_request() {
                control.request(match r {
                    PageRequest::Stop => Request::Stop,
                    PageRequest::Save => Request::Save,
                });
            }
        }
        if let Some(v) = self.view.as_mut() {
            v.keys(control);
        }
    }

    fn update(&mut self, session: &Session, s: &Snapshot) -> imucal::Result<()> {
        if let Some(server) = &self.server {
            server.publish(&imucal::live::page_snapshot(session, s)?);
        }
        if let Some(w) = self.events.as_mut() {
            let line = serde_json::to_string(s)
                .map_err(|e| imucal::Error::Input(format!("cannot render an update: {e}")))?;
            writeln!(w, "{line}")
                .and_then(|()| w.flush())
                .map_err(|e| imucal::Error::io(&self.events_name, e))?;
        }
        if let Some(v) = self.view.as_mut() {
            v.draw(s)
                .map_err(|e| imucal::Error::io("the terminal", e))?;
        } else if !self.ctx.quiet
            && self
                .status_at
                .is_none_or(|t| t.elapsed().as_secs_f64() >= 1.0)
        {
            self.status_at = Some(Instant::now());
            eprintln!("{}", status_line(s));
        }
        Ok(())
    }

    fn save(&mut self, session: &Session) -> imucal::Result<()> {
        (self.save)(session).map_err(|e| imucal::Error::Degenerate(e.to_string()))
    }
}

/// One status line: time, samples, gaps, the fit, the criteria met and the advice.
fn status_line(s: &Snapshot) -> String {
    let fit = match &s.fit {
        Some(f) => format!("residual {:.2} %", f.residual_percent),
        None => "no fit yet".into(),
    };
    let met: Vec<String> = s
        .criteria
        .iter()
        .map(|c| format!("{} {}", c.name, if c.met { "met" } else { "not met" }))
        .collect();
    format!(
        "{:>7.1} s  {} samples  gaps {:.0} %  {fit}  [{}]  {}",
        s.t_s,
        s.samples,
        s.gaps_percent,
        met.join(", "),
        s.advice
    )
}

/// Runs `imucal live`.
pub fn run(args: Args, ctx: &Ctx) -> Result<()> {
    let gyro_mode = args.mode == ModeArg::GyroBias;
    let kind = match (gyro_mode, args.sensor) {
        (true, _) => SensorKind::Gyro,
        (false, SensorArg::Accel) => SensorKind::Accel,
        (false, SensorArg::Mag) => SensorKind::Mag,
    };
    if !(args.max_bias_se.is_finite() && args.max_bias_se > 0.0) {
        bail!(imucal::Error::Input(format!(
            "--max-bias-se {}: expected a positive number (the rate unit: deg/s with \
             --profile or --scale)",
            args.max_bias_se
        )));
    }
    let until = parse_until(&args.until)?;
    let timeout_s = args
        .timeout
        .as_deref()
        .map(parse_duration)
        .transpose()?
        .map(|d| d.as_secs_f64());
    let input_path: &Path = match (&args.port, &args.from) {
        (_, Some(f)) => f,
        (Some(p), None) => p,
        (None, None) => Path::new(""),
    };
    let mut outputs: Vec<(&str, &Path)> = Vec::new();
    if let Some(o) = &args.out.output {
        outputs.push(("-o", o));
    }
    if let Some(e) = &args.events {
        outputs.push(("--events", e));
        // A stream written as the session goes (a FIFO or a terminal is fine), but a file of
        // the user's is not replaced unasked.
        if !args.force && std::fs::metadata(e).is_ok_and(|m| m.is_file()) {
            bail!(imucal::Error::Input(format!(
                "--events {} exists; pass --force to replace it",
                e.display()
            )));
        }
    }
    if let Some(r) = &args.save_raw {
        outputs.push(("--save-raw", r));
        if imucal::io::is_stdio(r) {
            bail!(imucal::Error::Input(
                "--save-raw - is standard output; the raw log is a regular file (synced as it \
                 grows): give a file name"
                    .into()
            ));
        }
    }
    imucal::io::check_outputs(&outputs, &[input_path])?;
    let read = args.input.read_options(Some(kind))?;
    let scale = read.scale;
    let converted = args.input.scale.is_some() || args.input.profile.is_some();
    let fit = fit_options(&args, kind, converted, scale)?;
    let input_unit = if converted {
        Profile::unit(kind).to_string()
    } else {
        "LSB".to_string()
    };
    let mut replay_times = None;
    let output_unit = match fit.field {
        Field::Auto => input_unit.clone(),
        Field::Value(_) if converted => Profile::unit(kind).to_string(),
        Field::Value(_) => "field units".to_string(),
    };
    let saturation = match fit.saturation {
        Saturation::Limit(l) => Some(l),
        Saturation::Raw16 { scale } => Some(32767.0 * scale.abs()),
        Saturation::Unknown => None,
    };
    let mut input = match (&args.from, &args.port) {
        (Some(file), _) => {
            let table = imucal::io::read_path_vec3s(file, &read)?;
            ctx.read_report(&table.source, &table.report);
            let Some(time_s) = table.time_s else {
                bail!(imucal::Error::Input(format!(
                    "{}: no time stamps to replay by: give --time-column COL or --rate HZ",
                    table.source
                )));
            };
            if gyro_mode {
                replay_times = Some(time_s.clone());
            }
            let pace = if args.fast {
                Pace::Fast
            } else {
                Pace::RealTime
            };
            Input::Replay(Replay::new(table.samples, time_s, pace)?)
        }
        (None, Some(port)) => {
            let opts = RecordOptions {
                source: Source::Port {
                    path: port.clone(),
                    baud: args.baud,
                },
                output: args.save_raw.clone().unwrap_or_default(),
                mode: if args.force {
                    OutputMode::Overwrite
                } else {
                    OutputMode::CreateNew
                },
                columns: None,
                duration: None,
                samples: None,
                reconnect: args.reconnect,
            };
            let pick = RowPick {
                columns: port_columns(args.input.columns.as_deref())?,
                scale,
            };
            Input::Port(PortFeed::start(opts, args.save_raw.is_some(), pick)?)
        }
        (None, None) => bail!(imucal::Error::Input(
            "give --port (a serial port) or --from (a log, or - for a pipe)".into()
        )),
    };
    let session_opts = SessionOptions {
        sensor: kind,
        unit: output_unit.clone(),
        fit,
        saturation,
        background: !args.fast,
        until,
        timeout_s,
    };
    let server = match &args.serve {
        Some(addr) => Some(serve(addr, &args, ctx)?),
        None => None,
    };
    let mut session = if gyro_mode {
        Session::gyro_bias(session_opts, args.max_bias_se)
    } else {
        Session::new(session_opts)
    };
    let source = input_path.display().to_string();
    let gyro = GyroOut {
        args: &args,
        ctx,
        file: &source,
        unit: &input_unit,
        time_s: replay_times.as_deref(),
    };
    let control = Control::new();
    let events: Option<Box<dyn Write>> = match &args.events {
        None => None,
        Some(p) if imucal::io::is_stdio(p) => Some(Box::new(std::io::stdout())),
        Some(p) => Some(Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).map_err(|e| imucal::Error::io(p, e))?,
        ))),
    };
    let write_cal = |fit: &EllipsoidFit, path: &Path| -> Result<()> {
        let mut file = fit.calibration_file(kind, scale, &output_unit)?;
        file.provenance.input = Some(input_path.display().to_string());
        file.provenance.command = command_line();
        file.write(path)?;
        Ok(())
    };
    let save = |session: &Session| -> Result<()> {
        let Some(path) = &args.out.output else {
            return Ok(());
        };
        if gyro_mode {
            return gyro.save(session, path, "bias so far").map(|_| ());
        }
        match session.final_fit() {
            Ok(f) => {
                write_cal(&f, path)?;
                ctx.wrote("calibration so far", path);
            }
            Err(e) => ctx.warn(&format!("nothing saved: {e}")),
        }
        Ok(())
    };
    let events_to_stdout = args.events.as_deref().is_some_and(imucal::io::is_stdio);
    let mut out = Out {
        ctx,
        events,
        events_name: args
            .events
            .as_ref()
            .map_or_else(String::new, |p| p.display().to_string()),
        status_at: None,
        signal: imucal::serial::signal::stop_on_signals()?,
        save: &save,
        server,
        view: (crate::live_view::wanted() && !ctx.json && !ctx.quiet && !events_to_stdout)
            .then(crate::live_view::View::enter)
            .transpose()?,
    };
    let feed: &mut dyn Feed = match &mut input {
        Input::Replay(r) => r,
        Input::Port(p) => p,
    };
    let last = imucal::live::run(&mut session, feed, &control, &mut out);
    drop(out);
    let raw = match input {
        Input::Port(p) => Some(p.finish()?),
        Input::Replay(_) => None,
    };
    let last = last?;
    if gyro_mode {
        return gyro.finish(&session, &last, raw);
    }
    finish(&args, ctx, &session, &last, raw, &write_cal)
}

/// Starts the browser view at `addr`, prints its URL on stderr (always: it holds the token)
/// and opens it unless --no-browser.
fn serve(addr: &str, args: &Args, ctx: &Ctx) -> Result<Server> {
    let server = Server::start(&ServeOptions {
        addr: addr.to_string(),
        allow_remote: args.allow_remote,
    })?;
    if args.allow_remote {
        ctx.warn(
            "--allow-remote: other machines can open the page; its token is its only guard \
             and HTTP is not encrypted",
        );
    }
    eprintln!("the session's page: {}", server.url());
    if !args.no_browser {
        if let Err(e) = imucal::serve::open_browser(server.url()) {
            ctx.warn(&format!(
                "could not open a browser ({e}); open the page's address above by hand"
            ));
        }
    }
    Ok(server)
}

/// The end of a gyro-bias session: the bias of the samples taken, as `imucal gyro bias
/// --json` gives it.
struct GyroOut<'a> {
    args: &'a Args,
    ctx: &'a Ctx,
    /// The input, as `gyro bias` names its file.
    file: &'a str,
    /// The rate unit: deg/s after --profile / --scale, else LSB.
    unit: &'a str,
    /// The replayed log's time stamps (from its first row): the trend and the duration
    /// are then `gyro bias`'s; a port gives none (the trend is fitted against the index).
    time_s: Option<&'a [f64]>,
}

/// The JSON `imucal gyro bias --json` gives.
type BiasJson<'a> = crate::cmd::gyro::BiasOut<'a, 3>;

impl GyroOut<'_> {
    /// The bias and the still judgement of every sample taken, as `gyro bias` makes them
    /// (the datasheet noise test with --profile and a time base).
    fn estimate(&self, session: &Session) -> imucal::Result<(BiasEstimate, Stillness)> {
        let samples = session.samples();
        let time_s = self.time_s.map(|t| &t[..samples.len().min(t.len())]);
        let est = imucal::gyro::estimate_bias(self.file, samples, time_s)?;
        let expected = crate::cmd::gyro::expected_noise(&self.args.input, &est);
        let verdict = imucal::gyro::check_still(&est, expected);
        Ok((est, verdict))
    }

    fn json(&self, est: &BiasEstimate, verdict: &Stillness, axes: &[String]) -> Result<String> {
        let out = BiasJson {
            file: self.file,
            unit: self.unit,
            axes,
            bias: est.bias,
            std: est.std,
            samples: est.samples,
            std_error: est.std_error,
            duration_s: est.duration_s,
            trend_change: est.trend_change,
            leading_zero_rows_dropped: 0,
            still: verdict,
            bias_option: crate::cmd::gyro::bias_option(est, verdict),
        };
        Ok(serde_json::to_string_pretty(&out)? + "\n")
    }

    /// Writes the bias of the samples so far to `path` (atomically); the estimate, or
    /// `None` (with a warning) when there are too few samples.
    fn save(
        &self,
        session: &Session,
        path: &Path,
        what: &str,
    ) -> Result<Option<(BiasEstimate, Stillness)>> {
        match self.estimate(session) {
            Ok((est, verdict)) => {
                let json = self.json(&est, &verdict, &AXES.map(String::from))?;
                imucal::io::write_atomic(path, json.as_bytes())?;
                self.ctx.wrote(what, path);
                Ok(Some((est, verdict)))
            }
            Err(e) => {
                self.ctx.warn(&format!("no bias written: {e}"));
                Ok(None)
            }
        }
    }

    fn finish(
        &self,
        session: &Session,
        last: &Snapshot,
        raw: Option<imucal::serial::record::RecordSummary>,
    ) -> Result<()> {
        let good = last.criteria.iter().all(|c| c.met);
        let estimate = match &self.args.out.output {
            Some(path) => self.save(session, path, "bias")?,
            None => self.estimate(session).ok(),
        };
        if let Some((_, verdict)) = &estimate {
            for w in &verdict.warnings {
                self.ctx.warn(&format!("{}: {w}", self.file));
            }
        }
        if let (Some(r), Some(path)) = (&raw, &self.args.save_raw) {
            self.ctx.wrote(&format!("{} raw lines", r.samples), path);
        }
        let axes = AXES.map(String::from);
        let summary = GyroSummary {
            state: last.state,
            good,
            samples: last.samples,
            bad_lines: last.bad_lines,
            saturated: last.saturated,
            advice: last.advice.clone(),
            bias: estimate
                .as_ref()
                .map(|(e, v)| self.json(e, v, &axes))
                .transpose()?
                .map(|j| serde_json::from_str(&j))
                .transpose()?,
            output: self
                .args
                .out
                .output
                .as_ref()
                .filter(|_| estimate.is_some())
                .map(|p| p.display().to_string()),
            raw: self.args.save_raw.as_ref().map(|p| p.display().to_string()),
        };
        self.ctx.emit(&summary, || {
            gyro_text(&summary, estimate.as_ref(), self.unit)
        })?;
        if !good {
            bail!(imucal::Error::Degenerate(format!(
                "the session ended before good ({}): {}",
                state_words(last.state),
                last.advice
            )));
        }
        Ok(())
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// The summary a gyro-bias session prints at the end.
#[derive(Serialize)]
struct GyroSummary {
    state: State,
    good: bool,
    samples: u64,
    bad_lines: u64,
    saturated: u64,
    advice: String,
    /// `imucal gyro bias --json`'s object for the samples taken.
    bias: Option<serde_json::Value>,
    output: Option<String>,
    raw: Option<String>,
}

fn gyro_text(s: &GyroSummary, est: Option<&(BiasEstimate, Stillness)>, unit: &str) -> String {
    let mut t = format!(
        "{} samples ({} bad lines, {} saturated): {}\n",
        s.samples,
        s.bad_lines,
        s.saturated,
        if s.good { "good" } else { "not good" }
    );
    if let Some((e, v)) = est {
        t += &format!(
            "bias {:.6} {:.6} {:.6} {unit}, standard error {:.6} {:.6} {:.6} {unit}, still: {}\n",
            e.bias[0],
            e.bias[1],
            e.bias[2],
            e.std_error[0],
            e.std_error[1],
            e.std_error[2],
            if v.still { "yes" } else { "no" }
        );
    }
    t += &format!("{}\n", s.advice);
    t
}

fn finish(
    args: &Args,
    ctx: &Ctx,
    session: &Session,
    last: &Snapshot,
    raw: Option<imucal::serial::record::RecordSummary>,
    write_cal: &dyn Fn(&EllipsoidFit, &Path) -> Result<()>,
) -> Result<()> {
    let good = last.criteria.iter().all(|c| c.met);
    let fit = session.final_fit();
    let mut written = None;
    match &fit {
        Ok(f) => {
            if let Some(path) = &args.out.output {
                write_cal(f, path)?;
                ctx.wrote("calibration", path);
                written = Some(path.display().to_string());
                if !good {
                    ctx.warn(&format!(
                        "the session ended before good ({}): the calibration written to {} is \
                         determined but its coverage or residual is not as `imucal fit` \
                         wants it; {}",
                        state_words(last.state),
                        path.display(),
                        last.advice
                    ));
                }
            }
            for w in f.warnings(false) {
                ctx.warn(&w.to_string());
            }
        }
        Err(e) => ctx.warn(&format!("no calibration written: {e}")),
    }
    if let (Some(r), Some(path)) = (&raw, &args.save_raw) {
        ctx.wrote(&format!("{} raw lines", r.samples), path);
    }
    let summary = Summary {
        state: last.state,
        good,
        samples: last.samples,
        bad_lines: last.bad_lines,
        saturated: last.saturated,
        gaps_percent: last.gaps_percent,
        missing: last.missing.clone(),
        advice: last.advice.clone(),
        fit: fit.as_ref().ok().map(|f| FinalFit {
            samples: f.samples,
            residual_rms: f.residual_rms,
            relative_std: f.relative_std,
            offset: f.offset,
            matrix: f.matrix,
            field: f.field,
        }),
        output: written,
        raw: args.save_raw.as_ref().map(|p| p.display().to_string()),
    };
    ctx.emit(&summary, || text(&summary))?;
    if !good {
        bail!(imucal::Error::Degenerate(format!(
            "the session ended before good ({}): {}",
            state_words(last.state),
            last.advice
        )));
    }
    Ok(())
}

fn state_words(s: State) -> &'static str {
    match s {
        State::Collecting => "collecting",
        State::Good => "good",
        State::Stopped => "stopped",
        State::Timeout => "--timeout passed",
        State::Samples => "--until samples:N reached",
    }
}

fn text(s: &Summary) -> String {
    let mut t = format!(
        "{} samples ({} bad lines, {} saturated), gaps {:.0} %: {}\n",
        s.samples,
        s.bad_lines,
        s.saturated,
        s.gaps_percent,
        if s.good { "good" } else { "not good" }
    );
    if let Some(f) = &s.fit {
        t += &format!(
            "final fit on {} samples: residual rms {:.6}, largest relative standard error {:.2} %\n",
            f.samples,
            f.residual_rms,
            100.0 * f.relative_std
        );
    }
    t += &format!("{}\n", s.advice);
    t
}
