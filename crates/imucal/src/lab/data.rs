//! The lab on real logs described by a manifest (`DIR/lab.toml`, see [`super::manifest`]).
//!
//! Steps the manifest leaves out are skipped and said so. A step described wrongly (an
//! unknown key, a bad value, a bad `[defaults]`) fails with a message naming the table and
//! the key; a step whose files are missing or unreadable, or whose data cannot support it,
//! fails with a message naming the step and the file; the other steps still run.
//!
//! Paths are relative to DIR. A file outside DIR (an absolute path, or one through `..`) is
//! read, listed in the summary and the report, and its contents are never quoted there: a
//! read error on it says only where it failed (the full message, which may quote the line,
//! goes to [`Lab::terminal_notes`] for the user's terminal).

use std::path::{Component, Path, PathBuf};

use crate::core::SensorKind;
use crate::fit::ellipse::EllipseMethod;
use crate::io::{read_path, read_path_vec3s, ReadOptions, ReadReport, Table, Vec3Log};
use crate::lab::manifest::{Field, InputOptions, Manifest, TurnFiles};
use crate::lab::steps::{self, TurnLog};
use crate::lab::{beside, output, Failure, Lab};
use crate::profile::Profile;
use crate::{Error, Result};

/// Reads the manifest's files; those outside the data directory are listed in the reading
/// lab's summary (`files_outside_dir`), in the order they are first read.
struct Reader<'a> {
    m: &'a Manifest,
    root: Option<PathBuf>,
}

impl Reader<'_> {
    /// Whether `path` (resolved) lies outside the data directory.
    fn is_outside(&self, path: &Path) -> bool {
        match (&self.root, path.canonicalize()) {
            (Some(root), Ok(p)) => !p.starts_with(root),
            // Not there (the read will fail): judge by the words of the path.
            _ => path.strip_prefix(&self.m.dir).map_or(true, |rel| {
                rel.components().any(|c| c == Component::ParentDir)
            }),
        }
    }

    /// Reads `file` into a table of its selected columns.
    fn read(
        &self,
        lab: &mut Lab,
        file: &Path,
        input: &InputOptions,
        kind: Option<SensorKind>,
    ) -> Result<Table> {
        self.read_with(lab, file, input, kind, read_path, |t| {
            (t.source.as_str(), &t.report)
        })
    }

    /// Reads three selected columns of `file` straight into 3-vectors.
    fn read3(
        &self,
        lab: &mut Lab,
        file: &Path,
        input: &InputOptions,
        kind: Option<SensorKind>,
    ) -> Result<Vec3Log> {
        self.read_with(lab, file, input, kind, read_path_vec3s, |t| {
            (t.source.as_str(), &t.report)
        })
    }

    /// Reads `file` with `load`; `parts` gives the result's source name and report.
    fn read_with<T>(
        &self,
        lab: &mut Lab,
        file: &Path,
        input: &InputOptions,
        kind: Option<SensorKind>,
        load: fn(&Path, &ReadOptions) -> Result<T>,
        parts: fn(&T) -> (&str, &ReadReport),
    ) -> Result<T> {
        let path = self.m.resolve(file);
        let outside = self.is_outside(&path);
        if outside {
            let shown = path.display().to_string();
            let list = &mut lab.summary.files_outside_dir;
            if !list.contains(&shown) {
                list.push(shown);
            }
        }
        let opts = input.or(&self.m.defaults).read_options(kind)?;
        // A FIFO would block the lab until some writer came; a device may never end.
        if let Some(what) = std::fs::metadata(&path)
            .ok()
            .filter(|m| !m.is_dir())
            .as_ref()
            .and_then(crate::io::not_a_file)
        {
            return Err(Error::Input(format!(
                "{}: is {what}, not a log file; the lab reads the logs its manifest names as regular files",
                path.display()
            )));
        }
        match load(&path, &opts) {
            Ok(t) => {
                let (source, r) = parts(&t);
                if let Some(what) = routine_only(r) {
                    if !what.is_empty() {
                        lab.routine(format!("{source}: {}", what.join(", ")));
                    }
                } else if let Some(w) = r.warning(source) {
                    lab.terminal_info.extend(r.note(source));
                    if outside {
                        lab.terminal_notes.push(w);
                        let zeros = if r.zeros_dropped {
                            r.leading_zero_rows
                        } else {
                            0
                        };
                        let mut what = Vec::new();
                        if r.skipped > 0 {
                            what.push(format!("skipped {}", crate::io::lines_not_data(r.skipped)));
                        }
                        if zeros > 0 {
                            what.push(format!(
                                "dropped {}",
                                crate::io::counted(zeros, "leading all-zero row")
                            ));
                        }
                        lab.warn(&format!(
                            "{}: {} (which lines is on the terminal only: the file is outside the data directory)",
                            path.display(),
                            what.join(" and ")
                        ));
                    } else {
                        lab.warn(&w);
                    }
                }
                Ok(t)
            }
            Err(Error::Read(e)) if outside => {
                lab.terminal_notes.push(e.to_string());
                let at = e.line.map(|l| format!(" at line {l}")).unwrap_or_default();
                Err(Error::Input(format!(
                    "{}: not readable as a log{at} (the details are on the terminal only: the file is outside the data directory)",
                    path.display()
                )))
            }
            Err(e) => Err(e),
        }
    }
}

/// What a read passed over, in words, when all of it is routine: lines before the first
/// row of data (a PuTTY or Tera Term banner, a title), the file's last line (cut short when
/// the logger stopped), comment lines, leading all-zero rows dropped (the sensor not ready).
/// `None` when a skipped line lies among the data, or when there were too many to list: that
/// can change a result, and stays a warning.
fn routine_only(r: &ReadReport) -> Option<Vec<String>> {
    let header = usize::from(r.header_line.is_some());
    let top = r.skipped + r.comment_lines + header;
    let listed = r.skipped_lines.len() == r.skipped;
    let routine = r
        .skipped_lines
        .iter()
        .all(|l| l.line <= top || l.line >= r.lines);
    if !(listed && routine) {
        return None;
    }
    let mut what = Vec::new();
    if r.skipped > 0 {
        let first = &r.skipped_lines[0];
        what.push(format!(
            "{} before or after the data (first: line {}: {})",
            crate::io::counted(r.skipped, "line"),
            first.line,
            first.reason
        ));
    }
    if r.comment_lines > 0 {
        what.push(crate::io::counted(r.comment_lines, "comment line"));
    }
    if r.zeros_dropped && r.leading_zero_rows > 0 {
        what.push(format!(
            "{} dropped (sensor not ready)",
            crate::io::counted(r.leading_zero_rows, "leading all-zero row")
        ));
    }
    Some(what)
}

/// The samples and times of `t`, taken out of it (its name and report stay).
fn rate_and_time(t: &mut Vec3Log) -> Result<(Vec<[f64; 3]>, Vec<f64>)> {
    let time = t.time_s.take().ok_or_else(|| {
        Error::Input(format!(
            "{}: no time stamps; give `rate` (Hz) or `time_column` in the manifest",
            t.source
        ))
    })?;
    Ok((std::mem::take(&mut t.samples), time))
}

/// The 3-vectors and times of a table of three columns.
fn table_rate_and_time(t: &Table) -> Result<(Vec<[f64; 3]>, Vec<f64>)> {
    let v = t.vec3s()?;
    let time = t.time_s.clone().ok_or_else(|| {
        Error::Input(format!(
            "{}: no time stamps; give `rate` (Hz) or `time_column` in the manifest",
            t.source
        ))
    })?;
    Ok((v, time))
}

fn rate_and_time_of(t: &Table) -> Result<Vec<f64>> {
    t.time_s.clone().ok_or_else(|| {
        Error::Input(format!(
            "{}: no time stamps; give `rate` (Hz) or `time_column` in the manifest",
            t.source
        ))
    })
}

/// The profile an input names (its own, else `[defaults]`'s).
fn profile_of(m: &Manifest, input: &InputOptions) -> Option<&'static Profile> {
    input
        .or(&m.defaults)
        .profile
        .as_deref()
        .and_then(Profile::find)
}

/// What every step of a manifest run reads: the manifest, its files, and the words for a
/// step it leaves out or describes wrongly.
struct Steps<'a> {
    m: &'a Manifest,
    rd: Reader<'a>,
    manifest_path: PathBuf,
}

impl Steps<'_> {
    /// Records `step` as skipped: the manifest leaves it out.
    fn absent(&self, lab: &mut Lab, step: &str) {
        lab.status(
            step,
            "skipped",
            &format!("[{step}] is not in {}", self.manifest_path.display()),
        )
    }

    /// Whether the manifest describes `step` wrongly (it failed as such already).
    fn described(&self, step: &str) -> bool {
        self.m.problems.iter().any(|p| p.step == step)
    }

    /// A bad `[defaults]` fails every step it would feed: fails `step` and says so.
    fn defaults_bad(&self, lab: &mut Lab, step: &str) -> bool {
        match &self.m.defaults_problem {
            Some(msg) => {
                lab.fail(
                    step,
                    Failure::Manifest,
                    &format!("step {step} not run: every step inherits [defaults], which is wrong: {msg}"),
                );
                true
            }
            None => false,
        }
    }
}

/// Runs the steps `dir/lab.toml` describes; `progress(step)` is called, on the calling
/// thread, as its steps start.
///
/// Errors: only a missing or unparsable manifest (a missing one says to run
/// `imucal lab --init DIR`); everything else is a step's status.
pub fn run(dir: &Path, progress: &mut dyn FnMut(&str)) -> Result<Lab> {
    run_on(dir, output::cores(), progress)
}

/// [`run`] on up to `threads` threads, scheduled as the built-in lab's
/// ([`super::builtin::run`]): the gyro, Allan and multi-position steps on the calling thread,
/// the ellipse, six-position and tumble steps on a second one (with `threads` below 2, all
/// on the calling thread). The lab is the same for any number: each thread records into
/// parts of its own, appended in the steps' order.
pub fn run_on(dir: &Path, threads: usize, progress: &mut dyn FnMut(&str)) -> Result<Lab> {
    let m = Manifest::load(dir)?;
    let cx = Steps {
        m: &m,
        rd: Reader {
            m: &m,
            root: dir.canonicalize().ok(),
        },
        manifest_path: dir.join(crate::lab::manifest::MANIFEST_NAME),
    };
    let mut lab = Lab::new(&dir.display().to_string());
    for p in &m.problems {
        lab.fail(&p.step, Failure::Manifest, &p.message);
    }
    progress("ellipse");
    let ([planar, tumbles], [gyro, allan, multi]) = beside(
        threads,
        || {
            let mut gyro = Lab::part();
            gyro_steps(&cx, &mut gyro, progress);
            let mut allan = Lab::part();
            progress("allan");
            allan_step(&cx, &mut allan);
            let mut multi = Lab::part();
            multipos_step(&cx, &mut multi, progress);
            [gyro, allan, multi]
        },
        || {
            let mut planar = Lab::part();
            ellipse_step(&cx, &mut planar);
            six_position_steps(&cx, &mut planar);
            let mut tumbles = Lab::part();
            tumble_steps(&cx, &mut tumbles);
            [planar, tumbles]
        },
    );
    for part in [planar, gyro, tumbles, allan, multi] {
        lab.append(part);
    }
    let outside = &lab.summary.files_outside_dir;
    if !outside.is_empty() {
        let text = format!(
            "The manifest named {} file(s) outside {}, which were read: {}.",
            outside.len(),
            dir.display(),
            outside.join(", ")
        );
        lab.report.section("Files outside the data directory");
        lab.report.paragraph(&text);
    }
    lab.finish();
    Ok(lab)
}

/// The 2-D ellipse step.
fn ellipse_step(cx: &Steps, lab: &mut Lab) {
    match &cx.m.ellipse {
        Some(_) if cx.defaults_bad(lab, "ellipse") => {}
        Some(e) => lab.run_step("ellipse", |lab| {
            let mut input = e.input.clone();
            // The ellipse is in its file's own units unless the step says otherwise.
            if input.scale.is_none() && input.profile.is_none() {
                input.scale = Some(1.0);
            }
            let arrays = format!("{},{}", e.x, e.y);
            if e.file.extension().is_some_and(|x| x == "m") {
                input.array = Some(arrays);
            } else {
                input.columns = Some(arrays);
            }
            let t = cx.rd.read(lab, &e.file, &input, None)?;
            if t.columns.len() != 2 {
                return Err(Error::Input(format!(
                    "{}: expected 2 columns (x, y), found {}",
                    t.source,
                    t.columns.len()
                )));
            }
            let pts: Vec<[f64; 2]> = t.columns[0]
                .iter()
                .zip(&t.columns[1])
                .map(|(x, y)| [*x, *y])
                .collect();
            let r = e.radius.or_else(|| t.report.scalar("R")).unwrap_or(1.0);
            let method: EllipseMethod = e.method();
            steps::ellipse(lab, &pts, r, "input units", method)?;
            Ok(())
        }),
        None if !cx.described("ellipse") => cx.absent(lab, "ellipse"),
        None => {}
    }
}

/// The six-position accelerometer and magnetometer steps.
fn six_position_steps(cx: &Steps, lab: &mut Lab) {
    for (kind, s) in [
        (SensorKind::Accel, &cx.m.six_position.accel),
        (SensorKind::Mag, &cx.m.six_position.mag),
    ] {
        let step = format!("six_position.{}", kind.name());
        let Some(s) = s else {
            if !cx.described("six_position") && !cx.described(&step) {
                cx.absent(lab, &step);
            }
            continue;
        };
        if cx.defaults_bad(lab, &step) {
            continue;
        }
        lab.run_step(&step, |lab| {
            let names = [
                &s.x_plus, &s.x_minus, &s.y_plus, &s.y_minus, &s.z_plus, &s.z_minus,
            ];
            let mut vals: Vec<Vec<f64>> = Vec::new();
            for (i, n) in names.iter().enumerate() {
                let axis = i / 2;
                let t = match &s.file {
                    Some(f) => {
                        let mut input = s.input.clone();
                        input.array = Some((*n).clone());
                        cx.rd.read(lab, f, &input, Some(kind))?
                    }
                    None => cx
                        .rd
                        .read(lab, Path::new(n.as_str()), &s.input, Some(kind))?,
                };
                let col = if t.columns.len() == 1 { 0 } else { axis };
                let c = t.columns.get(col).ok_or_else(|| {
                    Error::Input(format!(
                        "{}: no column {} for axis {}",
                        t.source,
                        col + 1,
                        ["x", "y", "z"][axis]
                    ))
                })?;
                vals.push(c.clone());
            }
            let input = s.input.or(&cx.m.defaults);
            let opts = input.read_options(Some(kind))?;
            // The datasheet's noise of one reading, when the profile gives the input units
            // (as `imucal naive six-position` takes it: a profile without a `scale`).
            let noise = match (&input.scale, profile_of(cx.m, &s.input)) {
                (None, Some(p)) => crate::fit::naive_still::datasheet_noise(p, kind, input.rate),
                _ => None,
            };
            // A magnetometer's reference is the local field: `field`, else the mean of the
            // six half-ranges (never 1, which would read µT as g).
            let field = match (s.field, kind) {
                (Some(f), _) => Some(f),
                (None, SensorKind::Accel) => Some(1.0),
                (None, _) => None,
            };
            steps::six_position(
                lab,
                kind,
                [&vals[0], &vals[2], &vals[4]],
                [&vals[1], &vals[3], &vals[5]],
                field,
                opts.scale,
                noise,
            )?;
            Ok(())
        });
    }
}

/// The gyro bias, drift and turn steps (the last two use the first's bias).
fn gyro_steps(cx: &Steps, lab: &mut Lab, progress: &mut dyn FnMut(&str)) {
    progress("gyro_bias");
    let mut bias = None;
    match &cx.m.gyro_bias {
        Some(_) if cx.defaults_bad(lab, "gyro_bias") => {}
        Some(s) => lab.run_step("gyro_bias", |lab| {
            let mut t = cx
                .rd
                .read3(lab, &s.file, &s.input, Some(SensorKind::Gyro))?;
            let (v, time) = rate_and_time(&mut t)?;
            let profile = profile_of(cx.m, &s.input);
            bias = Some(steps::gyro_bias(lab, &t.source, &v, &time, profile)?.bias);
            Ok(())
        }),
        None if !cx.described("gyro_bias") => cx.absent(lab, "gyro_bias"),
        None => {}
    }
    let bias_or_warn = |lab: &mut Lab| {
        bias.unwrap_or_else(|| {
            lab.warn("no gyro bias (step gyro_bias did not run), so the bias is taken as zero");
            [0.0; 3]
        })
    };

    progress("gyro_drift");
    match &cx.m.gyro_drift {
        Some(_) if cx.defaults_bad(lab, "gyro_drift") => {}
        Some(s) => lab.run_step("gyro_drift", |lab| {
            let b = bias_or_warn(lab);
            let mut t = cx
                .rd
                .read3(lab, &s.file, &s.input, Some(SensorKind::Gyro))?;
            let (v, time) = rate_and_time(&mut t)?;
            steps::gyro_drift(lab, &t.source, &v, &time, b)?;
            Ok(())
        }),
        None if !cx.described("gyro_drift") => cx.absent(lab, "gyro_drift"),
        None => {}
    }

    progress("gyro_turns");
    match &cx.m.gyro_turns {
        Some(_) if cx.defaults_bad(lab, "gyro_turns") => {}
        Some(s) => lab.run_step("gyro_turns", |lab| {
            let b = match &s.bias_from {
                Some(f) => {
                    let mut t = cx.rd.read3(lab, f, &s.input, Some(SensorKind::Gyro))?;
                    let (v, time) = rate_and_time(&mut t)?;
                    let est = crate::gyro::estimate_bias(&t.source, &v, Some(&time))?;
                    lab.value3("gyro.turns.bias", est.bias);
                    est.bias
                }
                None => bias_or_warn(lab),
            };
            let mut data = Vec::new();
            for (axis, f) in [&s.x, &s.y, &s.z].into_iter().enumerate() {
                let files: Vec<(&Path, f64)> = match f {
                    None => continue,
                    Some(TurnFiles::One(p)) => vec![(p.as_path(), s.angle)],
                    Some(TurnFiles::Pair([p, q])) => {
                        vec![(p.as_path(), s.angle.abs()), (q.as_path(), -s.angle.abs())]
                    }
                };
                let mut logs = Vec::new();
                for (p, a) in files {
                    let mut t = cx.rd.read3(lab, p, &s.input, Some(SensorKind::Gyro))?;
                    let (v, time) = rate_and_time(&mut t)?;
                    logs.push((t.source.clone(), v, time, a));
                }
                data.push((axis, logs));
            }
            if data.is_empty() {
                return Err(Error::Input(
                    "[gyro_turns]: no axis (x, y, z) is given".into(),
                ));
            }
            let turn_logs: Vec<TurnLog> = data
                .iter()
                .map(|(axis, logs)| TurnLog {
                    axis: *axis,
                    logs: logs
                        .iter()
                        .map(|(s, v, t, a)| (s.clone(), v.as_slice(), t.as_slice(), *a))
                        .collect(),
                })
                .collect();
            steps::gyro_turns(lab, &turn_logs, b, s.angle.abs())?;
            Ok(())
        }),
        None if !cx.described("gyro_turns") => cx.absent(lab, "gyro_turns"),
        None => {}
    }
}

/// The accelerometer and magnetometer tumble steps.
fn tumble_steps(cx: &Steps, lab: &mut Lab) {
    for (kind, s) in [
        (SensorKind::Accel, &cx.m.tumble.accel),
        (SensorKind::Mag, &cx.m.tumble.mag),
    ] {
        let step = format!("tumble.{}", kind.name());
        let Some(s) = s else {
            if !cx.described("tumble") && !cx.described(&step) {
                cx.absent(lab, &step);
            }
            continue;
        };
        if cx.defaults_bad(lab, &step) {
            continue;
        }
        lab.run_step(&step, |lab| {
            let v = cx.rd.read3(lab, &s.file, &s.input, Some(kind))?.samples;
            let opts = s.input.or(&cx.m.defaults).read_options(Some(kind))?;
            let field = match s.field {
                Some(Field::Value(f)) => Some(f),
                Some(Field::Auto) => None,
                None if kind == SensorKind::Accel => Some(1.0),
                None => None,
            };
            let prefix = if kind == SensorKind::Accel {
                "tumble"
            } else {
                "tumble_mag"
            };
            // Full scale of a profile's raw counts: the largest count of its sample width.
            let saturation = profile_of(cx.m, &s.input)
                .map(|p| f64::from((1u32 << (p.bits - 1)) - 1) * opts.scale.abs());
            steps::tumble(lab, prefix, kind, &v, field, opts.scale, saturation)?;
            Ok(())
        });
    }
}

/// The Allan deviation step.
fn allan_step(cx: &Steps, lab: &mut Lab) {
    match &cx.m.allan {
        Some(_) if cx.defaults_bad(lab, "allan") => {}
        Some(s) => lab.run_step("allan", |lab| {
            let mut t = cx
                .rd
                .read3(lab, &s.file, &s.input, Some(SensorKind::Gyro))?;
            let (v, time) = rate_and_time(&mut t)?;
            let n = time.len();
            if n < 3 {
                return Err(Error::Degenerate(format!(
                    "{}: too short for an Allan deviation",
                    t.source
                )));
            }
            let rate_hz = (n - 1) as f64 / (time[n - 1] - time[0]);
            steps::allan(lab, &v, rate_hz, profile_of(cx.m, &s.input))?;
            Ok(())
        }),
        None if !cx.described("allan") => cx.absent(lab, "allan"),
        None => {}
    }
}

/// The multi-position step (optional: no status when the manifest leaves it out).
fn multipos_step(cx: &Steps, lab: &mut Lab, progress: &mut dyn FnMut(&str)) {
    if let Some(s) =
        cx.m.multipos
            .as_ref()
            .filter(|_| !cx.defaults_bad(lab, "multipos"))
    {
        progress("multipos");
        lab.run_step("multipos", |lab| {
            let three = |lab: &mut Lab, file: &Path, cols: &Option<String>| -> Result<Table> {
                let mut input = s.input.clone();
                input.scale = Some(1.0);
                input.profile = None;
                input.keep_zeros = Some(true);
                if cols.is_some() {
                    input.columns = cols.clone();
                }
                cx.rd.read(lab, file, &input, None)
            };
            let (acc, acc_t, gyro, gyro_t) = match &s.gyro {
                Some(g) => {
                    let (a, at) = table_rate_and_time(&three(lab, &s.acc, &s.acc_columns)?)?;
                    let (w, wt) = table_rate_and_time(&three(lab, g, &s.gyro_columns)?)?;
                    (a, at, w, wt)
                }
                None => {
                    let both = match (&s.acc_columns, &s.gyro_columns) {
                        (Some(a), Some(g)) => Some(format!("{a},{g}")),
                        _ => {
                            return Err(Error::Input(
                                "[multipos] with one log needs acc_columns and gyro_columns".into(),
                            ))
                        }
                    };
                    let t = three(lab, &s.acc, &both)?;
                    if t.columns.len() != 6 {
                        return Err(Error::Input(format!(
                            "{}: acc_columns and gyro_columns must name 3 columns each",
                            t.source
                        )));
                    }
                    let time = rate_and_time_of(&t)?;
                    let c = &t.columns;
                    let pick = |o: usize| -> Vec<[f64; 3]> {
                        (0..t.rows())
                            .map(|i| [c[o][i], c[o + 1][i], c[o + 2][i]])
                            .collect()
                    };
                    (pick(0), time.clone(), pick(3), time)
                }
            };
            crate::gyro::check_time_stamps("multipos accelerometer", &acc_t)?;
            crate::gyro::check_time_stamps("multipos gyroscope", &gyro_t)?;
            // The gyroscope's full scale in raw counts, from the profile (as `imucal multipos
            // --profile`): clipped samples inside turns are a warning.
            let opts = crate::multipos::Options {
                init_still_s: s.init_still.unwrap_or(30.0),
                gravity: s.gravity.unwrap_or(1.0),
                gyro_full_scale: profile_of(cx.m, &s.input)
                    .map(|p| f64::from((1u32 << (p.bits - 1)) - 1)),
                ..crate::multipos::Options::default()
            };
            let logs = crate::multipos::Logs {
                acc: &acc,
                acc_t: &acc_t,
                gyro: &gyro,
                gyro_t: &gyro_t,
            };
            let r = crate::multipos::calibrate(&logs, &opts)?;
            steps::multipos(lab, &r, &acc, &acc_t, s.gravity)
        });
    }
}
