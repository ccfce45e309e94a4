//! Magneto's result, as Magneto 1.x prints it: the combined bias vector `B` and the
//! correction matrix `Ainv` "using Hm" (the norm the corrected samples should have), applied
//! as `Hcalc = Ainv · (H − B)` with `H` the samples Magneto was given (raw counts, in the
//! lab's use).
//!
//! imucal writes `B = b / s` (LSB), `Ainv = s M` and `Hm = F`, in the layout Magneto prints
//! (so that scripts which read Magneto's console log read ours), with every digit of the
//! numbers instead of Magneto's two and five decimals. Reading takes Magneto's whole console
//! log (the sample echo and rejection lines are skipped).

use std::fmt::Write as _;

use super::foreign::{Foreign, ImportOptions, Input};
use super::format::Format;
use super::target::{describe, num, raw_input};
use crate::calfile::CalibrationFile;
use crate::core::SensorKind;
use crate::error::{Error, Result};

/// The printout for `cal`.
pub fn write(cal: &CalibrationFile, kind: SensorKind) -> Result<String> {
    let a = raw_input(cal, kind, None)?;
    let mut s = String::new();
    let _ = writeln!(s, "imucal, in Magneto's layout: {}", describe(cal));
    let _ = writeln!(
        s,
        "Units: H in LSB, Hcalc in {}",
        cal.output_unit.replace(['\n', '\r'], " ")
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "Combined bias vector B:");
    let _ = writeln!(
        s,
        "  {}  {}  {}",
        num(a.offset[0]),
        num(a.offset[1]),
        num(a.offset[2])
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "Correction matrix Ainv, using Hm= {}:", num(cal.field));
    for r in a.matrix {
        let _ = writeln!(s, "  {}  {}  {}", num(r[0]), num(r[1]), num(r[2]));
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "Where Hcalc = Ainv*(H-B)");
    Ok(s)
}

/// The three numbers of a line, or an error naming it.
fn three(line: Option<(usize, &str)>, what: &str) -> Result<[f64; 3]> {
    let (n, l) = line
        .ok_or_else(|| Error::Input(format!("Magneto output ends before the numbers of {what}")))?;
    let v: Vec<f64> = l
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| {
            Error::Input(format!(
                "Magneto output line {}: expected three numbers of {what}, got {:?}",
                n + 1,
                l.trim()
            ))
        })?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|x| x.is_finite()) => Ok([*x, *y, *z]),
        _ => Err(Error::Input(format!(
            "Magneto output line {}: expected three numbers of {what}, got {:?}",
            n + 1,
            l.trim()
        ))),
    }
}

/// Reads `B`, `Ainv` and `Hm` from Magneto's output.
pub fn read(text: &str, opts: &ImportOptions) -> Result<Foreign> {
    let lines: Vec<(usize, &str)> = text.lines().enumerate().collect();
    let find = |key: &str| lines.iter().position(|(_, l)| l.contains(key));
    let nonblank_after = |at: usize| {
        lines[at + 1..]
            .iter()
            .copied()
            .filter(|(_, l)| !l.trim().is_empty())
    };
    let bi = find("Combined bias vector B").ok_or_else(|| {
        Error::Input("not Magneto output: no \"Combined bias vector B:\" line".into())
    })?;
    let b = three(nonblank_after(bi).next(), "the bias vector B")?;
    let ai = find("Correction matrix Ainv").ok_or_else(|| {
        Error::Input("Magneto output has no \"Correction matrix Ainv\" line".into())
    })?;
    let hm_text = lines[ai]
        .1
        .split("Hm=")
        .nth(1)
        .map(|r| r.trim().trim_end_matches(':').trim());
    let field = match hm_text {
        Some(t) => Some(t.parse::<f64>().map_err(|_| {
            Error::Input(format!(
                "Magneto output line {}: Hm {t:?} is not a number",
                ai + 1
            ))
        })?),
        None => None,
    };
    let mut rows = nonblank_after(ai);
    let m = [
        three(rows.next(), "Ainv row 1")?,
        three(rows.next(), "Ainv row 2")?,
        three(rows.next(), "Ainv row 3")?,
    ];
    let units = lines
        .iter()
        .find_map(|(_, l)| l.strip_prefix("Units: H in "))
        .and_then(|r| r.split_once(", Hcalc in "))
        .map(|(h, c)| (h.trim().to_string(), c.trim().to_string()));
    let input = match (&opts.input_unit, &units) {
        (Some(u), _) => Input::Unit(u.clone()),
        (None, Some((h, _))) if h != "LSB" => Input::Unit(h.clone()),
        _ => Input::Raw,
    };
    let output_unit = units
        .map(|(_, c)| c)
        .or_else(|| opts.output_unit.clone())
        .unwrap_or_else(|| "field units".into());
    Ok(Foreign {
        format: Format::Magneto,
        sensor: opts.sensor.unwrap_or(SensorKind::Mag),
        matrix: m,
        offset: b,
        input,
        output_unit,
        field,
        description: "Magneto B, Ainv".into(),
    })
}
