//! What a lab log's file name (or a MATLAB array's name) says: the sensor, the axis, the
//! sign of a six-position log, a duration, a turn angle, a part number.
//!
//! A name is cut into tokens at `_`, `-`, spaces and dots, at changes of case (`magZNeg` →
//! `mag`, `Z`, `Neg`) and at digit/letter boundaries (`gyro10secs` → `gyro`, `10`, `secs`);
//! `+` and `-` are tokens of their own where they are signs (`+x`, `o-`, `_-180`). A word
//! that is not known but is made of known words is split into them (`xup` → `x`, `up`;
//! `Zaccel` → `z`, `accel`; `tumblea` → `tumble`, `a`). Everything is case-insensitive.
//!
//! The words read, each family with its spellings:
//! * sensors: `a`, `acc`, `accel`, `accelerometer` ...; `m`, `mag`, `magnetometer` ...;
//!   `g`, `gyr`, `gyro`, `gyroscope` ...;
//! * axes: `x`, `y`, `z` (and `xyz`, all three: not one axis);
//! * signs: `pos`/`neg`, `plus`/`minus`, `up`/`down`, `max`/`min`, `o+`/`o-`, `+x`/`-x`;
//! * durations: a number with a unit glued or next to it (`10sec`, `1hour`, `10m`, `3min`,
//!   `2Min`, `1HR`, `10s`); `min` after a number is minutes, else the minus sign;
//! * part numbers: a number after `part`, `lab`, `trial` ... (`part4` is part 4, never an
//!   angle or a duration);
//! * angles: another number, signed, of 10 to 3600 (`gyro_X_180`, `gyro_X_-180`, `Z90`);
//! * `tumble`; still-log words (`bias`, `still`, `static`, `hour` without a number ...).

/// A sensor a name names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Sensor {
    /// Accelerometer.
    Accel,
    /// Magnetometer.
    Mag,
    /// Gyroscope.
    Gyro,
}

impl Sensor {
    /// The manifest's word for it (`accel`, `mag`, `gyro`).
    pub fn word(self) -> &'static str {
        match self {
            Sensor::Accel => "accel",
            Sensor::Mag => "mag",
            Sensor::Gyro => "gyro",
        }
    }
}

/// What a name says.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NameInfo {
    /// The sensors named, in order, without repeats.
    pub sensors: Vec<Sensor>,
    /// The one axis named (0 = x), when exactly one is.
    pub axis: Option<usize>,
    /// Whether `xyz` (all three axes) is named.
    pub xyz: bool,
    /// +1 or −1 when a sign word is named (`pos`, `down`, `o-`, `-x` ...).
    pub sign: Option<i8>,
    /// A stated duration in seconds, and the words it was read from (`10 sec`).
    pub duration: Option<(f64, String)>,
    /// A turn angle in degrees (signed).
    pub angle: Option<f64>,
    /// The part number (`part4` → `part4`), lowercase with its word.
    pub part: Option<String>,
    /// Whether `tumble` is named.
    pub tumble: bool,
    /// Whether a still-log word is named (`bias`, `still`, `static`, `rest`).
    pub still: bool,
    /// Whether a long-log word without a number is named (`hour`, `drift`, `allan`, `long`).
    pub long: bool,
    /// The first word of the name, lowercase (a session's prefix: `gyro`, `part6`).
    pub prefix: String,
}

impl NameInfo {
    /// The one sensor named, if exactly one is.
    pub fn sensor(&self) -> Option<Sensor> {
        match self.sensors.as_slice() {
            [s] => Some(*s),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Word(String),
    Num(f64, String),
    Plus,
    Minus,
}

/// A token, and whether it follows the one before it with no separator between.
#[derive(Debug, Clone, PartialEq)]
struct T {
    tok: Tok,
    glued: bool,
}

#[derive(Clone, Copy, PartialEq)]
enum Class {
    Lower,
    Upper,
    Digit,
    Other,
}

fn class(c: char) -> Class {
    if c.is_ascii_digit() {
        Class::Digit
    } else if c.is_lowercase() {
        Class::Lower
    } else if c.is_uppercase() {
        Class::Upper
    } else if c.is_alphabetic() {
        Class::Lower
    } else {
        Class::Other
    }
}

/// The tokens of `name`, words lowercase.
fn lex(name: &str) -> Vec<T> {
    let chars: Vec<char> = name.chars().collect();
    let mut out = Vec::new();
    let mut glued = false;
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        match class(c) {
            Class::Other => {
                if c == '+' || c == '-' {
                    let tok = if c == '+' { Tok::Plus } else { Tok::Minus };
                    out.push(T { tok, glued });
                    glued = true;
                } else {
                    glued = false;
                }
                i += 1;
            }
            Class::Digit => {
                let start = i;
                while i < chars.len()
                    && (chars[i].is_ascii_digit()
                        || (chars[i] == '.'
                            && chars.get(i + 1).is_some_and(char::is_ascii_digit)
                            && i > start))
                {
                    i += 1;
                }
                let text: String = chars[start..i].iter().collect();
                let v = text.parse::<f64>().unwrap_or(f64::NAN);
                out.push(T {
                    tok: Tok::Num(v, text),
                    glued,
                });
                glued = true;
            }
            Class::Lower | Class::Upper => {
                let start = i;
                i += 1;
                while i < chars.len() {
                    let (prev, cur) = (class(chars[i - 1]), class(chars[i]));
                    let next = chars.get(i + 1).map(|c| class(*c));
                    let cut = match (prev, cur) {
                        (Class::Lower, Class::Upper) => true,
                        // `XYZData`: the last capital starts the next word.
                        (Class::Upper, Class::Upper) => next == Some(Class::Lower),
                        (_, Class::Digit | Class::Other) => true,
                        _ => false,
                    };
                    if cut {
                        break;
                    }
                    i += 1;
                }
                let word: String = chars[start..i].iter().collect::<String>().to_lowercase();
                out.push(T {
                    tok: Tok::Word(word),
                    glued,
                });
                glued = true;
            }
        }
    }
    out
}

const ACCEL: &[&str] = &[
    "a",
    "acc",
    "accl",
    "accel",
    "accels",
    "acceleration",
    "accelerometer",
    "accelero",
    "xl",
];
const MAG: &[&str] = &[
    "m",
    "mag",
    "mags",
    "magn",
    "magnet",
    "magneto",
    "magnetometer",
    "compass",
];
const GYRO: &[&str] = &["g", "gyr", "gyro", "gyros", "gyroscope"];
const PLUS: &[&str] = &["pos", "positive", "plus", "up", "max", "top"];
const MINUS: &[&str] = &[
    "neg", "negative", "minus", "down", "dwn", "dn", "min", "bottom", "bot",
];
const UNITS: &[(&str, f64)] = &[
    ("s", 1.0),
    ("sec", 1.0),
    ("secs", 1.0),
    ("second", 1.0),
    ("seconds", 1.0),
    ("m", 60.0),
    ("min", 60.0),
    ("mins", 60.0),
    ("minute", 60.0),
    ("minutes", 60.0),
    ("h", 3600.0),
    ("hr", 3600.0),
    ("hrs", 3600.0),
    ("hour", 3600.0),
    ("hours", 3600.0),
];
const INDEX: &[&str] = &[
    "part", "pt", "lab", "trial", "test", "run", "take", "exp", "no", "num", "set", "session", "v",
    "ver", "step", "q", "p",
];
const STILL: &[&str] = &["bias", "still", "static", "stationary", "rest", "idle"];
const LONG: &[&str] = &["hour", "hr", "hours", "drift", "allan", "long"];
const TUMBLE: &[&str] = &["tumble", "tumbling", "tumbles"];
/// Words a glued word may be split into (single-letter sensor words only after `tumble`).
const PIECES: &[&str] = &[
    "x",
    "y",
    "z",
    "xyz",
    "acc",
    "accl",
    "accel",
    "accelerometer",
    "mag",
    "magn",
    "magnetometer",
    "gyr",
    "gyro",
    "gyroscope",
    "pos",
    "neg",
    "plus",
    "minus",
    "up",
    "down",
    "dwn",
    "max",
    "min",
    "tumble",
    "raw",
    "data",
    "reading",
    "bias",
    "still",
    "hour",
    "hr",
    "sec",
    "secs",
];

/// `word` cut into the fewest [`PIECES`] (a known whole word is not cut).
fn split_word(word: &str) -> Vec<String> {
    let known = |w: &str| {
        ACCEL.contains(&w)
            || MAG.contains(&w)
            || GYRO.contains(&w)
            || PLUS.contains(&w)
            || MINUS.contains(&w)
            || INDEX.contains(&w)
            || STILL.contains(&w)
            || LONG.contains(&w)
            || TUMBLE.contains(&w)
            || UNITS.iter().any(|(u, _)| *u == w)
            || matches!(w, "x" | "y" | "z" | "xyz" | "o")
    };
    if known(word) || !word.is_ascii() {
        return vec![word.to_string()];
    }
    if let Some(rest) = word.strip_prefix("tumble") {
        if ACCEL.contains(&rest) || MAG.contains(&rest) || GYRO.contains(&rest) {
            return vec!["tumble".into(), rest.into()];
        }
    }
    // Fewest pieces covering word[..i], and the last piece's start.
    let n = word.len();
    let mut best: Vec<Option<(usize, usize)>> = vec![None; n + 1];
    best[0] = Some((0, 0));
    for end in 1..=n {
        for p in PIECES {
            if end >= p.len() && &word[end - p.len()..end] == *p {
                if let Some((k, _)) = best[end - p.len()] {
                    if best[end].is_none_or(|(b, _)| k + 1 < b) {
                        best[end] = Some((k + 1, end - p.len()));
                    }
                }
            }
        }
    }
    if best[n].is_none() {
        return vec![word.to_string()];
    }
    let mut pieces = Vec::new();
    let mut end = n;
    while end > 0 {
        let (_, start) = best[end].unwrap_or((0, 0));
        pieces.push(word[start..end].to_string());
        end = start;
    }
    pieces.reverse();
    pieces
}

/// What `stem` (a file name without its extension, or an array name) says.
pub fn read(stem: &str) -> NameInfo {
    let mut toks = Vec::new();
    for t in lex(stem) {
        match &t.tok {
            Tok::Word(w) => {
                for (k, p) in split_word(w).into_iter().enumerate() {
                    toks.push(T {
                        tok: Tok::Word(p),
                        glued: t.glued || k > 0,
                    });
                }
            }
            _ => toks.push(t),
        }
    }
    let mut info = NameInfo::default();
    let mut axes: Vec<usize> = Vec::new();
    let word = |i: usize| match toks.get(i).map(|t| &t.tok) {
        Some(Tok::Word(w)) => Some(w.as_str()),
        _ => None,
    };
    let mut used = vec![false; toks.len()];
    let mut i = 0;
    while i < toks.len() {
        if used[i] {
            i += 1;
            continue;
        }
        match &toks[i].tok {
            Tok::Num(v, text) => {
                let v = *v;
                let after_index = i > 0 && word(i - 1).is_some_and(|w| INDEX.contains(&w));
                let negative = i > 0 && toks[i - 1].tok == Tok::Minus && toks[i].glued;
                let unit = word(i + 1).and_then(|w| {
                    let (u, f) = UNITS.iter().find(|(u, _)| *u == w)?;
                    // One-letter units only glued to the number (`10s`, `10m`).
                    (toks[i + 1].glued || u.len() > 1).then_some((*u, *f))
                });
                if after_index {
                    let w = word(i - 1).unwrap_or_default();
                    if info.part.is_none() && matches!(w, "part" | "pt" | "p") {
                        info.part = Some(format!("part{text}"));
                    }
                } else if let (Some((u, f)), false) = (unit, negative) {
                    if info.duration.is_none() && v > 0.0 {
                        info.duration = Some((v * f, format!("{text} {u}")));
                    }
                    used[i + 1] = true;
                } else {
                    let a = if negative { -v } else { v };
                    let deg = word(i + 1).is_some_and(|w| w.starts_with("deg"));
                    if info.angle.is_none() && ((10.0..=3600.0).contains(&v) || deg) {
                        info.angle = Some(a);
                    }
                }
            }
            Tok::Plus | Tok::Minus => {
                let s = if toks[i].tok == Tok::Plus { 1 } else { -1 };
                let next_axis =
                    word(i + 1).is_some_and(|w| matches!(w, "x" | "y" | "z")) && toks[i + 1].glued;
                let after_o_or_axis = i > 0
                    && toks[i].glued
                    && word(i - 1).is_some_and(|w| matches!(w, "o" | "x" | "y" | "z"));
                let end = i + 1 == toks.len() || !toks[i + 1].glued;
                if next_axis || (after_o_or_axis && end) {
                    info.sign = Some(s);
                }
            }
            Tok::Word(w) => {
                let w = w.as_str();
                let after_num = i > 0 && toks[i].glued && matches!(toks[i - 1].tok, Tok::Num(..));
                let sensor = if ACCEL.contains(&w) {
                    Some(Sensor::Accel)
                } else if MAG.contains(&w) && !(w == "m" && after_num) {
                    Some(Sensor::Mag)
                } else if GYRO.contains(&w) {
                    Some(Sensor::Gyro)
                } else {
                    None
                };
                if let Some(s) = sensor {
                    if !info.sensors.contains(&s) {
                        info.sensors.push(s);
                    }
                } else if let Some(k) = ["x", "y", "z"].iter().position(|a| *a == w) {
                    if !axes.contains(&k) {
                        axes.push(k);
                    }
                } else if w == "xyz" {
                    info.xyz = true;
                } else if PLUS.contains(&w) {
                    info.sign = Some(1);
                } else if MINUS.contains(&w) {
                    info.sign = Some(-1);
                } else if TUMBLE.contains(&w) {
                    info.tumble = true;
                } else if STILL.contains(&w) {
                    info.still = true;
                } else if LONG.contains(&w) {
                    info.long = true;
                }
            }
        }
        i += 1;
    }
    if axes.len() == 1 {
        info.axis = Some(axes[0]);
    } else if axes.len() == 3 {
        info.xyz = true;
    }
    info.prefix = match (toks.first().map(|t| &t.tok), toks.get(1)) {
        (
            Some(Tok::Word(w)),
            Some(T {
                tok: Tok::Num(_, n),
                glued: true,
            }),
        ) if INDEX.contains(&w.as_str()) => format!("{w}{n}"),
        (Some(Tok::Word(w)), _) => w.clone(),
        (Some(Tok::Num(_, n)), _) => n.clone(),
        _ => String::new(),
    };
    info
}

#[cfg(test)]
mod tests {
    use super::*;

    fn six(stem: &str) -> (Option<Sensor>, Option<usize>, Option<i8>) {
        let n = read(stem);
        (n.sensor(), n.axis, n.sign)
    }

    #[test]
    fn six_position_families() {
        use Sensor::*;
        let cases: &[(&str, Option<Sensor>, usize, i8)] = &[
            ("part4_a_X_o+", Some(Accel), 0, 1),
            ("part4_a_Y_o-", Some(Accel), 1, -1),
            ("part4_m_Z_o+", Some(Mag), 2, 1),
            ("ACC_reading_posX", Some(Accel), 0, 1),
            ("ACC_reading_negZ", Some(Accel), 2, -1),
            ("MAG_reading_maxY", Some(Mag), 1, 1),
            ("MAG_reading_minY", Some(Mag), 1, -1),
            ("X_accel_up", Some(Accel), 0, 1),
            ("X_Accel_Down", Some(Accel), 0, -1),
            ("Zaccel_up", Some(Accel), 2, 1),
            ("Zaccel_down", Some(Accel), 2, -1),
            ("xup", None, 0, 1),
            ("ydown", None, 1, -1),
            ("+x", None, 0, 1),
            ("-z", None, 2, -1),
            ("accel_xpos", Some(Accel), 0, 1),
            ("accel_yneg", Some(Accel), 1, -1),
            ("xneg", None, 0, -1),
            ("zAccelUp", Some(Accel), 2, 1),
            ("zAccelDwn", Some(Accel), 2, -1),
            ("magZNeg", Some(Mag), 2, -1),
            ("magXPos", Some(Mag), 0, 1),
            ("mag_x-", Some(Mag), 0, -1),
            ("Accel Y Plus", Some(Accel), 1, 1),
        ];
        for (stem, s, axis, sign) in cases {
            assert_eq!(six(stem), (*s, Some(*axis), Some(*sign)), "{stem}");
        }
        // A part number is neither an axis, an angle nor a duration.
        let n = read("part4_a_X_o+");
        assert_eq!(n.part.as_deref(), Some("part4"));
        assert_eq!((n.angle, n.duration.clone()), (None, None));
    }

    #[test]
    fn gyro_families() {
        let d = |s: &str| read(s).duration.map(|d| d.0);
        assert_eq!(d("gyro_10sec"), Some(10.0));
        assert_eq!(d("GYR_reading_10s"), Some(10.0));
        assert_eq!(d("gyro10secs"), Some(10.0));
        assert_eq!(d("gyro_1hour"), Some(3600.0));
        assert_eq!(d("GYRO_1HR"), Some(3600.0));
        assert_eq!(d("GYR_reading_10m"), Some(600.0));
        assert_eq!(d("part8_tumble_accel_3min"), Some(180.0));
        assert_eq!(d("Lab4_AccelMagTumble2Min"), Some(120.0));
        assert_eq!(d("gyro_2.5min"), Some(150.0));
        assert_eq!(d("part4_m_X_o+"), None);
        for s in ["gyro_10sec", "GYR_reading_10s", "gyro_1hour", "GYRO_1HR"] {
            assert_eq!(read(s).sensor(), Some(Sensor::Gyro), "{s}");
        }
        let h = read("gyro_XYZ_hour");
        assert!(h.xyz && h.long && h.axis.is_none() && h.duration.is_none());
        let t = read("gyro_X_180");
        assert_eq!(
            (t.sensor(), t.axis, t.angle),
            (Some(Sensor::Gyro), Some(0), Some(180.0))
        );
        let t = read("gyro_X_-180");
        assert_eq!((t.axis, t.angle), (Some(0), Some(-180.0)));
        let t = read("part6_gyroY90");
        assert_eq!(
            (t.axis, t.angle, t.part.as_deref()),
            (Some(1), Some(90.0), Some("part6"))
        );
        assert_eq!(read("Z-360").angle, Some(-360.0));
        assert_eq!(read("turn_y_plus").axis, Some(1));
        assert_eq!(read("Lab4_Part5_GyroData").axis, None);
        assert_eq!(read("Lab4_Part5_BIAS").part.as_deref(), Some("part5"));
        assert!(read("Lab4_Part5_BIAS").still);
    }

    #[test]
    fn tumble_families() {
        for (stem, s) in [
            ("tumble_ACC", Sensor::Accel),
            ("tumble_MAG", Sensor::Mag),
            ("tumblea", Sensor::Accel),
            ("tumblem", Sensor::Mag),
            ("AccelTumbleData", Sensor::Accel),
        ] {
            let n = read(stem);
            assert!(n.tumble, "{stem}");
            assert_eq!(n.sensor(), Some(s), "{stem}");
        }
        let both = read("Lab4_AccelMagTumble3min");
        assert_eq!(both.sensors, vec![Sensor::Accel, Sensor::Mag]);
        assert!(read("tumble").tumble && read("tumble").sensors.is_empty());
        // Not split into letters: words that are not made of known words stay whole.
        assert_eq!(split_word("rotational"), vec!["rotational"]);
        assert_eq!(split_word("maxx"), vec!["max", "x"]);
        assert_eq!(split_word("mag"), vec!["mag"]);
    }
}
