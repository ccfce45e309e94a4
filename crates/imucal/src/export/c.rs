//! C headers for `float` firmware (`c`), and the same for Arduino sketches (`arduino`), plus
//! the reader of C initialisers that the C and Fusion imports share.
//!
//! The header holds imucal's model unchanged, in `float`:
//!
//! ```text
//! calibrated = IMUCAL_<S>_MATRIX · (IMUCAL_<S>_INPUT_SCALE · raw − IMUCAL_<S>_OFFSET)
//! ```
//!
//! (`<S>` is `ACCEL`, `GYRO` or `MAG`), with a `static inline` function that applies it:
//! `imucal_<s>_apply(const float raw[3], float out[3])` for C, and
//! `imucal_<s>_apply(const int16_t raw[3], float out[3])` for Arduino, whose sensors give
//! 16-bit counts. The numbers are written with all the digits of the `f64` value; the
//! compiler rounds them to the nearest `float`.

use std::fmt::Write as _;

use super::foreign::{Foreign, ImportOptions, Input};
use super::format::Format;
use super::target::{describe, one_line};
use crate::calfile::CalibrationFile;
use crate::core::SensorKind;
use crate::error::{Error, Result};

/// Which header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flavour {
    /// C99, `float` raw input.
    C,
    /// Arduino (C++), `int16_t` raw input and a sketch example.
    Arduino,
}

/// The upper-case stem of the names: `ACCEL`, `GYRO`, `MAG`.
pub fn stem(kind: SensorKind) -> String {
    kind.name().to_ascii_uppercase()
}

/// A C `float` literal holding every digit of `x`.
pub fn float_literal(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'E']) {
        format!("{s}f")
    } else {
        format!("{s}.0f")
    }
}

/// The header text.
pub fn header(cal: &CalibrationFile, kind: SensorKind, flavour: Flavour) -> String {
    let up = stem(kind);
    let low = kind.name();
    let unit = one_line(&cal.output_unit).replace('"', "'");
    let guard = match flavour {
        Flavour::C => format!("IMUCAL_{up}_H"),
        Flavour::Arduino => format!("IMUCAL_{up}_ARDUINO_H"),
    };
    let mut s = String::new();
    let _ = writeln!(s, "/* {}", describe(cal));
    let _ = writeln!(s, " *");
    let _ = writeln!(
        s,
        " *   calibrated = IMUCAL_{up}_MATRIX * (IMUCAL_{up}_INPUT_SCALE * raw - IMUCAL_{up}_OFFSET)"
    );
    let _ = writeln!(s, " *");
    let _ = writeln!(
        s,
        " * raw: the sensor's three counts (LSB), in the order x, y, z the calibration was fitted on."
    );
    let _ = writeln!(
        s,
        " * INPUT_SCALE: {unit} per LSB; OFFSET: {unit}; calibrated: {unit}, of norm close to IMUCAL_{up}_FIELD."
    );
    match flavour {
        Flavour::C => {
            let _ = writeln!(
                s,
                " * Apply: float v[3]; imucal_{low}_apply(raw, v);  (raw: float[3])"
            );
        }
        Flavour::Arduino => {
            let _ = writeln!(s, " * In a sketch:");
            let _ = writeln!(s, " *   #include \"imucal_{low}.h\"");
            let _ = writeln!(
                s,
                " *   int16_t raw[3] = {{x, y, z}};  // counts read from the sensor"
            );
            let _ = writeln!(s, " *   float v[3];");
            let _ = writeln!(s, " *   imucal_{low}_apply(raw, v);");
            let _ = writeln!(
                s,
                " *   Serial.print(v[0], 6); Serial.print(','); Serial.print(v[1], 6); Serial.print(','); Serial.println(v[2], 6);"
            );
            let _ = writeln!(
                s,
                " * On AVR boards the 13 floats (52 bytes) live in RAM; float and double are both 32-bit there."
            );
        }
    }
    let _ = writeln!(s, " */");
    let _ = writeln!(s, "#ifndef {guard}");
    let _ = writeln!(s, "#define {guard}");
    if flavour == Flavour::Arduino {
        let _ = writeln!(s, "\n#include <stdint.h>");
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "#define IMUCAL_{up}_UNIT \"{unit}\"");
    let _ = writeln!(
        s,
        "static const float IMUCAL_{up}_INPUT_SCALE = {};",
        float_literal(cal.input_scale)
    );
    let v = |x: [f64; 3]| {
        format!(
            "{{{}, {}, {}}}",
            float_literal(x[0]),
            float_literal(x[1]),
            float_literal(x[2])
        )
    };
    let _ = writeln!(
        s,
        "static const float IMUCAL_{up}_OFFSET[3] = {};",
        v(cal.offset)
    );
    let _ = writeln!(s, "static const float IMUCAL_{up}_MATRIX[3][3] = {{");
    for row in cal.matrix {
        let _ = writeln!(s, "    {},", v(row));
    }
    let _ = writeln!(s, "}};");
    let _ = writeln!(
        s,
        "static const float IMUCAL_{up}_FIELD = {};",
        float_literal(cal.field)
    );
    let raw_type = match flavour {
        Flavour::C => "float",
        Flavour::Arduino => "int16_t",
    };
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "static inline void imucal_{low}_apply(const {raw_type} raw[3], float out[3])"
    );
    let _ = writeln!(s, "{{");
    let _ = writeln!(s, "    float d[3];");
    let _ = writeln!(s, "    int i;");
    let _ = writeln!(s, "    for (i = 0; i < 3; i++) {{");
    let _ = writeln!(
        s,
        "        d[i] = IMUCAL_{up}_INPUT_SCALE * (float)raw[i] - IMUCAL_{up}_OFFSET[i];"
    );
    let _ = writeln!(s, "    }}");
    let _ = writeln!(s, "    for (i = 0; i < 3; i++) {{");
    let _ = writeln!(
        s,
        "        out[i] = IMUCAL_{up}_MATRIX[i][0] * d[0] + IMUCAL_{up}_MATRIX[i][1] * d[1]"
    );
    let _ = writeln!(s, "               + IMUCAL_{up}_MATRIX[i][2] * d[2];");
    let _ = writeln!(s, "    }}");
    let _ = writeln!(s, "}}");
    let _ = writeln!(s);
    let _ = writeln!(s, "#endif /* {guard} */");
    s
}

/// A C initialiser found in a source text: `NAME = value;` or `NAME[..] = { ... };`.
#[derive(Debug, Clone, PartialEq)]
pub struct Initialiser {
    /// The variable's name.
    pub name: String,
    /// Its numbers in source order (row-major for matrices).
    pub values: Vec<f64>,
    /// The 1-based line of the `=`.
    pub line: usize,
}

/// Every numeric initialiser of a C text (comments removed; `#` lines skipped; `f`/`F`
/// suffixes accepted). An initialiser with something other than numbers is skipped.
pub fn initialisers(text: &str) -> Vec<Initialiser> {
    let code = strip_comments(text);
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let mut line = 1;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\n' => line += 1,
            b'#' if at_line_start(bytes, i) => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'=' if bytes.get(i + 1) != Some(&b'=') => {
                let end = code[i..].find(';').map_or(code.len(), |e| i + e);
                if let (Some(name), Some(values)) =
                    (name_before(&code[..i]), numbers(&code[i + 1..end]))
                {
                    out.push(Initialiser { name, values, line });
                }
                line += code[i..end].matches('\n').count();
                i = end;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// The value of a `#define NAME "text"` line.
pub fn define_string(text: &str, name: &str) -> Option<String> {
    text.lines().find_map(|l| {
        let rest = l.trim().strip_prefix("#define")?.trim_start();
        let rest = rest.strip_prefix(name)?.trim();
        Some(rest.strip_prefix('"')?.strip_suffix('"')?.to_string())
    })
}

fn at_line_start(b: &[u8], i: usize) -> bool {
    b[..i]
        .iter()
        .rev()
        .take_while(|&&c| c != b'\n')
        .all(|c| c.is_ascii_whitespace())
}

fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("/*") {
            let end = r.find("*/").map_or(r.len(), |e| e + 2);
            // Keep the line count.
            out.extend(r[..end.min(r.len())].chars().filter(|&c| c == '\n'));
            rest = &r[end.min(r.len())..];
        } else if let Some(r) = rest.strip_prefix("//") {
            let end = r.find('\n').unwrap_or(r.len());
            rest = &r[end..];
        } else {
            let c = rest.chars().next().expect("not empty");
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

/// The identifier before `=`, skipping `[n]` dimensions.
fn name_before(s: &str) -> Option<String> {
    let mut t = s.trim_end();
    while let Some(stripped) = t.strip_suffix(']') {
        t = stripped[..stripped.rfind('[')?].trim_end();
    }
    let start = t
        .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .map_or(0, |p| p + 1);
    let name = &t[start..];
    (!name.is_empty() && !name.starts_with(|c: char| c.is_ascii_digit())).then(|| name.into())
}

fn numbers(s: &str) -> Option<Vec<f64>> {
    let v: Option<Vec<f64>> = s
        .split(|c: char| c == '{' || c == '}' || c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| {
            t.trim_end_matches(['f', 'F'])
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
        })
        .collect();
    v.filter(|v| !v.is_empty())
}

/// Reads an imucal C or Arduino header back.
pub fn read(text: &str, opts: &ImportOptions) -> Result<Foreign> {
    let all = initialisers(text);
    let present: Vec<SensorKind> = [SensorKind::Mag, SensorKind::Accel, SensorKind::Gyro]
        .into_iter()
        .filter(|&k| {
            let n = format!("IMUCAL_{}_MATRIX", stem(k));
            all.iter().any(|i| i.name == n)
        })
        .collect();
    let kind = super::foreign::pick_sensor(opts.sensor, &present, "C header")?;
    let up = stem(kind);
    let get = |suffix: &str, len: usize| -> Result<Vec<f64>> {
        let name = format!("IMUCAL_{up}_{suffix}");
        let init = all.iter().find(|i| i.name == name).ok_or_else(|| {
            Error::Input(format!("the C header has no numeric initialiser {name}"))
        })?;
        if init.values.len() != len {
            return Err(Error::Input(format!(
                "line {}: {name} has {} numbers, expected {len}",
                init.line,
                init.values.len()
            )));
        }
        Ok(init.values.clone())
    };
    let s = get("INPUT_SCALE", 1)?[0];
    let b = get("OFFSET", 3)?;
    let m = get("MATRIX", 9)?;
    let field = get("FIELD", 1)?[0];
    if s == 0.0 {
        return Err(Error::Input(format!("IMUCAL_{up}_INPUT_SCALE is 0")));
    }
    let unit = define_string(text, &format!("IMUCAL_{up}_UNIT"))
        .or_else(|| opts.output_unit.clone())
        .unwrap_or_else(|| "field units".into());
    Ok(Foreign {
        format: Format::C,
        sensor: kind,
        matrix: std::array::from_fn(|i| std::array::from_fn(|j| m[3 * i + j] * s)),
        offset: [b[0] / s, b[1] / s, b[2] / s],
        input: Input::Raw,
        output_unit: unit,
        field: Some(field),
        description: format!("imucal C header (IMUCAL_{up}_*)"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_initialisers() {
        let t = "/* a = {9}; */\n#define X 3\nstatic const float A[3][3] = {\n {1.0f, 2, -3e-2F},\n {4,5,6},{7,8,9}};\n\
                 // b = 7;\nconst FusionVector b = {0.5f, 1.0f, 2.0f}; int c = foo(1);\n";
        let v = initialisers(t);
        assert_eq!(v.len(), 2, "{v:?}");
        assert_eq!(v[0].name, "A");
        assert_eq!(v[0].values[2], -0.03);
        assert_eq!(v[0].line, 3);
        assert_eq!(v[1].name, "b");
        assert_eq!(v[1].values, vec![0.5, 1.0, 2.0]);
        assert_eq!(float_literal(47.0), "47.0f");
        assert_eq!(float_literal(1e-5), "1e-5f");
    }
}
