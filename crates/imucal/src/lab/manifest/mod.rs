//! The lab manifest, `DIR/lab.toml`: which real logs feed which step of the lab.
//!
//! Every step is optional; a step that is absent is skipped and said so. Each table is parsed
//! on its own (each sensor of `[six_position]` and `[tumble]` too), so a typo in one table (an
//! unknown key, a wrong type or value) fails that table's steps with a message naming the
//! table, the key and what was expected, and the other steps still run. A bad `[defaults]`
//! fails every step, since each inherits it.
//!
//! ```toml
//! # Options every input inherits unless it sets its own.
//! [defaults]
//! profile = "mpu9250"   # or scale = 0.0076336
//! rate = 50             # Hz, for logs without a time column
//!
//! [ellipse]             # 2-D ellipse fit
//! file = "EllipseXYData.m"
//! x = "Xmeas"           # MATLAB array or column name/index
//! y = "Ymeas"
//! radius = 1.0          # optional: else the file's R, else 1
//! method = "lab"        # lab (axis-aligned, default), general (rotated) or course
//! iterations = 20       # course method only
//!
//! [six_position.accel]  # naive six-position calibration (also [six_position.mag])
//! file = "AccelerometerXYZData.m"   # optional: then the positions name arrays in it
//! x_plus = "xpos"
//! x_minus = "xneg"
//! y_plus = "ypos"
//! y_minus = "yneg"
//! z_plus = "zAccelUp"
//! z_minus = "zAccelDwn"
//! profile = "bno055"
//!
//! [gyro_bias]           # bias from a still period
//! file = "GYRO_DATA.csv"
//!
//! [gyro_drift]          # the hour-long still log; its bias comes from [gyro_bias]
//! file = "GYRO_1HR.csv"
//!
//! [gyro_turns]          # scale factor from turns; each axis a file or [plus, minus] files
//! angle = 90            # degrees turned (negative: a log that turns only the other way)
//! x = "part6_gyroX90.csv"
//! y = ["turn_y_plus.csv", "turn_y_minus.csv"]
//! bias_from = "part6_rawgyro.csv"   # optional: a still log for these turns' bias, else
//!                                   # [gyro_bias]'s
//!
//! [tumble.accel]        # ellipsoid calibration of tumble logs (also [tumble.mag])
//! file = "part8_tumble_accel_3min.csv"
//! columns = "1,2,3"
//! field = 1.0           # g; for mag the local field in µT, or "auto"
//!
//! [allan]               # Allan deviation of a long still gyro log
//! file = "GYRO_1HR.csv"
//! ```
//!
//! Input options, accepted in `[defaults]` and in every step: `columns` (`"2,3,4"` or
//! `"gx,gy,gz"`), `array`, `scale`, `profile`, `rate` (Hz), `time_column`, `time_scale`
//! (seconds per unit), `keep_zeros`, `record` (the record kind read from a log that prints one
//! line per sensor, `--record`). Paths are relative to the manifest's directory; a path
//! that leads outside it (absolute, or through `..`) is read too, and listed in the report.
//!
//! The manifest's parts, each below the one before: this file (the [`Manifest`], read and
//! parsed), `check.rs` (each table checked on its own: unknown keys, bad values, "did you
//! mean"), `schema.rs` (the steps and their keys, [`STEPS`]), `input.rs` ([`InputOptions`],
//! how to read one input) and `paths.rs` (a manifest's paths resolved against its directory).

mod check;
mod input;
mod paths;
mod schema;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

pub use check::StepProblem;
pub use input::InputOptions;
pub use schema::{
    EllipseMethodName, EllipseStep, Field, FileStep, MultiposStep, SixPositionStep,
    SixPositionSteps, TumbleStep, TumbleSteps, TurnFiles, TurnsStep, STEPS,
};

use check::{closest, sensors, step};

/// The name of the manifest file inside a data directory.
pub const MANIFEST_NAME: &str = "lab.toml";

/// A parsed manifest: the steps it describes, and the ones it got wrong.
#[derive(Debug, Clone, Default)]
pub struct Manifest {
    /// The directory the paths are relative to.
    pub dir: PathBuf,
    /// `[defaults]`.
    pub defaults: InputOptions,
    /// `[ellipse]`.
    pub ellipse: Option<EllipseStep>,
    /// `[six_position]`.
    pub six_position: SixPositionSteps,
    /// `[gyro_bias]`.
    pub gyro_bias: Option<FileStep>,
    /// `[gyro_drift]`.
    pub gyro_drift: Option<FileStep>,
    /// `[gyro_turns]`.
    pub gyro_turns: Option<TurnsStep>,
    /// `[tumble]`.
    pub tumble: TumbleSteps,
    /// `[allan]`.
    pub allan: Option<FileStep>,
    /// `[multipos]`.
    pub multipos: Option<MultiposStep>,
    /// Tables that were named but could not be parsed (unknown keys, wrong values), and
    /// unknown tables: each fails its steps.
    pub problems: Vec<StepProblem>,
    /// What is wrong with `[defaults]`, if anything: then every step fails.
    pub defaults_problem: Option<String>,
}

impl Manifest {
    /// Reads `dir/lab.toml`. A missing or unparsable file is an error; a bad step is not (it
    /// is listed in [`Manifest::problems`] and left out).
    pub fn load(dir: &Path) -> Result<Manifest> {
        let path = dir.join(MANIFEST_NAME);
        if !dir.is_dir() {
            return Err(Error::Input(format!(
                "--data {}: not a directory holding the lab's logs and {MANIFEST_NAME}",
                dir.display()
            )));
        }
        if !path.exists() {
            return Err(Error::Input(format!(
                "{}: no manifest; run `imucal lab --init {}` to write one guessed from the logs in the directory, then check it",
                path.display(),
                dir.display()
            )));
        }
        let text = crate::io::read_small_file(&path, "lab manifest")?;
        Manifest::parse(dir, &path, &text)
    }

    /// Parses a manifest's text; `path` is used in messages.
    pub fn parse(dir: &Path, path: &Path, text: &str) -> Result<Manifest> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let hint = if text.contains('\\') {
                "\n(a Windows path in double quotes needs every backslash doubled; write it in \
                 single quotes, 'logs\\tumble.csv', or with forward slashes, \"logs/tumble.csv\")"
            } else {
                ""
            };
            Error::Input(format!("{}: not valid TOML: {e}{hint}", path.display()))
        })?;
        let mut m = Manifest {
            dir: dir.to_path_buf(),
            ..Manifest::default()
        };
        for key in table.keys() {
            if key != "defaults" && !STEPS.contains(&key.as_str()) {
                let hint = closest(key, STEPS)
                    .map(|s| format!(" (did you mean [{s}]?)"))
                    .unwrap_or_default();
                m.problems.push(StepProblem {
                    step: key.clone(),
                    message: format!(
                        "{}: unknown step [{key}]{hint}; steps are {}",
                        path.display(),
                        STEPS.join(", ")
                    ),
                });
            }
        }
        let take = |name: &str| -> Option<toml::Value> { table.get(name).cloned() };
        let mut defaults_problems = Vec::new();
        if let Some(d) = step(path, "defaults", take("defaults"), &mut defaults_problems) {
            m.defaults = d;
        }
        if !defaults_problems.is_empty() {
            let text: Vec<String> = defaults_problems.into_iter().map(|p| p.message).collect();
            m.defaults_problem = Some(text.join("; "));
        }
        m.ellipse = step(path, "ellipse", take("ellipse"), &mut m.problems);
        let (accel, mag) = sensors(path, "six_position", take("six_position"), &mut m.problems);
        m.six_position = SixPositionSteps { accel, mag };
        m.gyro_bias = step(path, "gyro_bias", take("gyro_bias"), &mut m.problems);
        m.gyro_drift = step(path, "gyro_drift", take("gyro_drift"), &mut m.problems);
        m.gyro_turns = step(path, "gyro_turns", take("gyro_turns"), &mut m.problems);
        let (accel, mag) = sensors(path, "tumble", take("tumble"), &mut m.problems);
        m.tumble = TumbleSteps { accel, mag };
        m.allan = step(path, "allan", take("allan"), &mut m.problems);
        m.multipos = step(path, "multipos", take("multipos"), &mut m.problems);
        Ok(m)
    }

    /// A path from the manifest, resolved against its directory. Off Windows, a relative
    /// path written with backslashes (a manifest from Windows, `logs\tumble.csv`) that does
    /// not exist as written is read with slashes.
    pub fn resolve(&self, file: &Path) -> PathBuf {
        paths::resolve(&self.dir, file)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::SensorKind;

    fn parse(text: &str) -> Manifest {
        Manifest::parse(Path::new("/d"), Path::new("/d/lab.toml"), text).unwrap()
    }

    #[test]
    fn full_manifest() {
        let m = parse(
            r#"
            [defaults]
            profile = "mpu9250"
            rate = 50
            [ellipse]
            file = "EllipseXYData.m"
            x = "Xmeas"
            y = "Ymeas"
            [gyro_bias]
            file = "GYRO_DATA.csv"
            [gyro_turns]
            angle = 90
            x = "x.csv"
            y = ["yp.csv", "ym.csv"]
            [tumble.accel]
            file = "a.csv"
            columns = "1,2,3"
            [tumble.mag]
            file = "m.csv"
            field = "auto"
            "#,
        );
        assert!(m.problems.is_empty(), "{:?}", m.problems);
        assert_eq!(m.defaults.rate, Some(50.0));
        assert_eq!(m.ellipse.unwrap().x, "Xmeas");
        let turns = m.gyro_turns.unwrap();
        assert_eq!(turns.x, Some(TurnFiles::One("x.csv".into())));
        assert_eq!(
            turns.y,
            Some(TurnFiles::Pair(["yp.csv".into(), "ym.csv".into()]))
        );
        assert_eq!(m.tumble.mag.unwrap().field, Some(Field::Auto));
        let bias = m.gyro_bias.unwrap();
        let opts = bias
            .input
            .or(&m.defaults)
            .read_options(Some(SensorKind::Gyro))
            .unwrap();
        assert_eq!(opts.scale, 1.0 / 131.0);
        assert_eq!(opts.rate_hz, Some(50.0));
        assert_eq!(m.dir.join("GYRO_DATA.csv"), Path::new("/d/GYRO_DATA.csv"));
        // A step's own scale replaces the default profile instead of clashing with it.
        let own = InputOptions {
            scale: Some(0.5),
            ..InputOptions::default()
        };
        let merged = own
            .or(&m.defaults)
            .read_options(Some(SensorKind::Gyro))
            .unwrap();
        assert_eq!(merged.scale, 0.5);
    }

    #[test]
    fn typo_skips_only_that_step() {
        let m = parse(
            r#"
            [gyro_bias]
            file = "still.csv"
            [gyro_drift]
            fiel = "hour.csv"
            [gyro_drfit]
            file = "x.csv"
            "#,
        );
        assert!(m.gyro_bias.is_some());
        assert!(m.gyro_drift.is_none());
        let msgs: Vec<&str> = m.problems.iter().map(|p| p.message.as_str()).collect();
        assert_eq!(m.problems.len(), 2, "{msgs:?}");
        let drift = m.problems.iter().find(|p| p.step == "gyro_drift").unwrap();
        assert!(
            drift
                .message
                .contains("unknown key `fiel` (did you mean `file`?)"),
            "{}",
            drift.message
        );
        let unknown = m.problems.iter().find(|p| p.step == "gyro_drfit").unwrap();
        assert!(
            unknown.message.contains("did you mean [gyro_drift]"),
            "{}",
            unknown.message
        );
    }

    #[test]
    fn typo_in_a_sensor_table_names_the_sensor() {
        let m = parse(
            r#"
            [tumble.accel]
            file = "a.csv"
            colums = "1,2,3"
            [tumble.mag]
            file = "m.csv"
            "#,
        );
        assert_eq!(m.problems.len(), 1, "{:?}", m.problems);
        let p = &m.problems[0];
        assert_eq!(p.step, "tumble.accel");
        assert!(m.tumble.accel.is_none());
        assert_eq!(m.tumble.mag.unwrap().file, Path::new("m.csv"));
        assert!(
            p.message.contains("[tumble.accel]") && p.message.contains("did you mean `columns`"),
            "{}",
            p.message
        );
    }

    #[test]
    fn a_bad_value_names_its_table_key_and_what_it_must_be_and_fails_only_its_sensor() {
        let m = parse(
            r#"
            [tumble.accel]
            file = "a.csv"
            [tumble.mag]
            file = "m.csv"
            field = "atuo"
            "#,
        );
        assert_eq!(m.problems.len(), 1, "{:?}", m.problems);
        let p = &m.problems[0];
        assert_eq!(p.step, "tumble.mag");
        assert!(
            p.message.contains("[tumble.mag]")
                && p.message.contains("`field`")
                && p.message.contains("\"auto\"")
                && p.message.contains("positive number")
                && !p.message.contains("untagged"),
            "{}",
            p.message
        );
        assert_eq!(m.tumble.accel.unwrap().file, Path::new("a.csv"));
        assert!(m.tumble.mag.is_none());
        // A wrong type in an input option names the key too.
        let m = parse("[gyro_bias]\nfile = \"s.csv\"\nrate = \"fast\"\n");
        let msg = &m.problems[0].message;
        assert!(
            msg.contains("[gyro_bias]") && msg.contains("`rate`"),
            "{msg}"
        );
        // A turn axis that is neither a file nor a pair says what it must be.
        let m = parse("[gyro_turns]\nangle = 90\nx = [\"a.csv\"]\n");
        let msg = &m.problems[0].message;
        assert!(
            msg.contains("`x`") && msg.contains("[plus, minus] pair"),
            "{msg}"
        );
    }

    #[test]
    fn a_bad_defaults_table_is_recorded_for_every_step() {
        let m = parse(
            r#"
            [defaults]
            profle = "mpu9250"
            [gyro_bias]
            file = "s.csv"
            "#,
        );
        let msg = m.defaults_problem.expect("a defaults problem");
        assert!(
            msg.contains("`profle`") && msg.contains("did you mean `profile`"),
            "{msg}"
        );
        assert!(m.problems.is_empty());
        assert!(m.gyro_bias.is_some());
    }

    #[test]
    fn turns_take_a_negative_angle_and_their_own_bias_and_the_ellipse_its_method() {
        let m = parse(
            r#"
            [gyro_turns]
            angle = -90
            z = "z.csv"
            bias_from = "still.csv"
            [ellipse]
            file = "e.csv"
            x = "1"
            y = "2"
            method = "general"
            "#,
        );
        assert!(m.problems.is_empty(), "{:?}", m.problems);
        let t = m.gyro_turns.unwrap();
        assert_eq!(t.angle, -90.0);
        assert_eq!(t.bias_from, Some(PathBuf::from("still.csv")));
        let e = m.ellipse.unwrap();
        assert_eq!(e.method(), crate::fit::ellipse::EllipseMethod::General);
        let m = parse("[ellipse]\nfile = \"e.csv\"\nx = \"1\"\ny = \"2\"\n");
        assert_eq!(
            m.ellipse.unwrap().method(),
            crate::fit::ellipse::EllipseMethod::Lab
        );
        let m = parse("[ellipse]\nfile = \"e.csv\"\nx = \"1\"\ny = \"2\"\nmethod = \"best\"\n");
        let msg = &m.problems[0].message;
        assert!(msg.contains("`method`") && msg.contains("general"), "{msg}");
    }

    #[test]
    fn not_toml_is_an_error() {
        assert!(Manifest::parse(Path::new("."), Path::new("lab.toml"), "[[[").is_err());
    }

    /// A Windows path in a double-quoted TOML string is an invalid escape; the message says
    /// how to write it. Single quotes and forward slashes both parse.
    #[test]
    fn windows_paths_in_toml() {
        let e = Manifest::parse(
            Path::new("."),
            Path::new("lab.toml"),
            "[allan]\nfile = \"C:\\Users\\me\\gyro.csv\"\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("single quotes") && e.contains("lab.toml"), "{e}");
        for file in ["'C:\\Users\\me\\gyro.csv'", "\"C:/Users/me/gyro.csv\""] {
            let m = parse(&format!("[allan]\nfile = {file}\n"));
            assert!(m.allan.is_some(), "{file}");
        }
    }
}
