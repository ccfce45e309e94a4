//! `imucal inspect`: what imucal understood of a log file.

use std::path::PathBuf;

use imucal::io::inspect::{inspect_path, Inspection};
use imucal::io::{counted, lines_not_data};

use crate::args::InputArgs;
use crate::output::{shown, Ctx};

/// What imucal understood of a log: format, columns, rows, skipped lines, statistics, and a
/// guess of what the data is.
///
/// Shows the detected format and separator, the column names, the number of data rows, the
/// lines skipped (with line numbers and reasons), per-column min / max / mean / std, and a
/// guess of what the data is from the norm of each x,y,z triple (about 16384 -> accelerometer
/// at 16384 LSB/g; about 1000 -> BNO055 accelerometer in mg; 170-430 -> magnetometer at
/// 0.15 µT/LSB) and from a strictly increasing column (time -> sample rate).
#[derive(Debug, clap::Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Example:\n  imucal inspect lab/kuipman_2022_BNO055/tumblea.txt\n  imucal inspect --json magdata.csv | jq .stats\n  imucal inspect AccelerometerXYZData.m --array yneg"
)]
pub struct Args {
    /// The log to inspect (`-` for standard input).
    pub file: PathBuf,

    #[command(flatten)]
    pub input: InputArgs,
}

fn fmt_num(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e12 {
        format!("{x:.0}")
    } else if x.abs() >= 1e5 || (x != 0.0 && x.abs() < 1e-3) {
        format!("{x:.4e}")
    } else {
        format!("{x:.4}")
    }
}

fn text(r: &Inspection) -> String {
    let mut s = format!("file      {}\n", shown(&r.source));
    let sep = if r.format == "matlab" {
        String::new()
    } else {
        format!("separator \"{}\", ", r.separator)
    };
    let utf8 = r.encoding == "UTF-8" || r.encoding.is_empty();
    s += &format!(
        "format    {} ({sep}line endings {}{}{})\n",
        r.format,
        r.line_endings,
        if utf8 {
            String::new()
        } else {
            format!(", {} decoded", r.encoding)
        },
        match (r.bom, utf8) {
            (true, true) => ", UTF-8 BOM",
            (true, false) => ", BOM",
            _ => "",
        }
    );
    if r.checksums {
        s += "checksums NMEA *hh checked (a sentence that fails is a skipped line)\n";
    }
    for k in &r.records {
        s += &format!(
            "record    {}{}: {} ({}: {})\n",
            k.label,
            if r.record.as_ref() == Some(&k.label) {
                " (read)"
            } else {
                ""
            },
            counted(k.lines, "line"),
            counted(k.columns.len(), "column"),
            k.columns.join(", ")
        );
    }
    if r.record.is_none() && !r.records.is_empty() {
        for n in &r.notes {
            let e = r.records.iter().find(|k| k.columns.len() >= 3);
            s += &format!(
                "\n{n}, e.g. --record {}\n",
                e.unwrap_or(&r.records[0]).label
            );
        }
        return s;
    }
    if let Some(h) = r.header_line {
        s += &format!("header    line {h}\n");
    }
    s += &format!("columns   {}: {}\n", r.columns, r.column_names.join(", "));
    if r.column_units.iter().any(|u| !u.is_empty()) {
        s += &format!(
            "units     {}\n",
            r.column_names
                .iter()
                .zip(&r.column_units)
                .filter(|(_, u)| !u.is_empty())
                .map(|(n, u)| format!("{n} [{u}]"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    // Where a skipped column shifts them, both numberings: position among the numeric
    // columns and the file's field (which --columns takes).
    let shifted = r.column_fields.iter().enumerate().any(|(i, &f)| f != i + 1);
    if shifted {
        s += &format!(
            "fields    {} per row; --columns counts the file's fields: {}\n",
            r.fields,
            r.column_names
                .iter()
                .zip(&r.column_fields)
                .enumerate()
                .map(|(i, (n, f))| format!("{n} = column {} = field {f}", i + 1))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    for c in &r.skipped_columns {
        s += &format!(
            "not data  field {}{}: {} in {} of the first {} rows{}; left out, rows kept\n",
            c.field,
            c.name
                .as_ref()
                .map(|n| format!(" ({n})"))
                .unwrap_or_default(),
            c.kind,
            c.rows - c.numeric,
            c.rows,
            if c.sample.is_empty() {
                String::new()
            } else {
                format!(", e.g. {:?}", c.sample)
            }
        );
    }
    s += &format!("rows      {} data rows in {} lines\n", r.rows, r.lines);
    if r.leading_zero_rows > 0 {
        s += &format!(
            "zeros     {} {}\n",
            counted(r.leading_zero_rows, "leading all-zero row"),
            if r.zeros_dropped {
                "dropped (--keep-zeros keeps them)"
            } else {
                "kept"
            }
        );
    }
    if r.comment_lines > 0 {
        s += &format!("comments  {}\n", counted(r.comment_lines, "line"));
    }
    s += &format!("skipped   {}\n", counted(r.skipped, "line"));
    for k in &r.skipped_lines {
        s += &format!("  line {}: {}  | {}\n", k.line, k.reason, k.text);
    }
    if r.skipped > r.skipped_lines.len() {
        s += &format!("  ... and {} more\n", r.skipped - r.skipped_lines.len());
    }
    for sc in &r.scalars {
        s += &format!("scalar    {} = {} (line {})\n", sc.name, sc.value, sc.line);
    }
    let w = r
        .stats
        .iter()
        .map(|c| c.name.len())
        .max()
        .unwrap_or(6)
        .max(6);
    let field = |i: usize| -> String {
        if shifted {
            format!(" {:>5}", r.column_fields.get(i).copied().unwrap_or(0))
        } else {
            String::new()
        }
    };
    s += &format!(
        "\n{:<w$}{} {:>8} {:>12} {:>12} {:>12} {:>12}\n",
        "column",
        if shifted { " field" } else { "" },
        "count",
        "min",
        "max",
        "mean",
        "std"
    );
    for (i, c) in r.stats.iter().enumerate() {
        s += &format!(
            "{:<w$}{} {:>8} {:>12} {:>12} {:>12} {:>12}\n",
            c.name,
            field(i),
            c.count,
            fmt_num(c.min),
            fmt_num(c.max),
            fmt_num(c.mean),
            fmt_num(c.std)
        );
    }
    if !r.notes.is_empty() || !r.groups.is_empty() {
        s += "\nwhat this looks like:\n";
        for n in &r.notes {
            s += &format!("  - {n}\n");
        }
        for g in &r.groups {
            s += &format!(
                "  - {}: |v| = {} ± {} ({}); best first:\n",
                g.columns.join(","),
                fmt_num(g.norm_mean),
                fmt_num(g.norm_std),
                g.motion
            );
            if g.guesses.is_empty() {
                s += "      no known sensor scale matches this norm\n";
            }
            for (k, guess) in g.guesses.iter().enumerate() {
                s += &format!("      {}. {guess}\n", k + 1);
            }
        }
    }
    s
}

/// Inspects the file and prints the result.
pub fn run(args: Args, ctx: &Ctx) -> anyhow::Result<()> {
    let opts = args.input.read_options(None)?;
    let r = inspect_path(&args.file, &opts)?;
    if r.skipped > 0 && ctx.json {
        ctx.warn(&format!(
            "{}: skipped {} (see skipped_lines)",
            r.source,
            lines_not_data(r.skipped)
        ));
    }
    if r.zeros_dropped {
        ctx.warn(&format!(
            "{}: dropped {}; --keep-zeros keeps them",
            r.source,
            counted(r.leading_zero_rows, "leading all-zero row")
        ));
    }
    ctx.emit(&r, || text(&r))
}
