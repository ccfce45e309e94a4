//! The public entry points: a whole log into a [`Table`], from a path, bytes or any reader.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use super::parallel::{read_rest, stream_rest, BLOCK};
use super::store::Store;
use super::stream::{Mode, Row, RowReader};
use super::table::{
    check_three, max_rows_held, too_many_values, ReadOptions, ReadReport, Table, Vec3Log,
};
use crate::error::{Error, Result};

/// Opens a path for reading (`-` is standard input); returns the name to use in messages.
pub fn open_path(path: &Path) -> Result<(String, Box<dyn Read>)> {
    if path.as_os_str() == "-" {
        return Ok(("<stdin>".into(), Box::new(std::io::stdin().lock())));
    }
    let file = File::open(path).map_err(|e| Error::unreadable(path, e))?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(Error::Input(format!(
            "{} is a directory, not a log file",
            path.display()
        )));
    }
    Ok((path.display().to_string(), Box::new(file)))
}

/// The input's size in bytes when it is a regular file (`-` is standard input: unknown).
fn file_size(path: &Path) -> Option<u64> {
    if path.as_os_str() == "-" {
        return None;
    }
    std::fs::metadata(path)
        .ok()
        .filter(|m| m.is_file())
        .map(|m| m.len())
}

/// Reads a log from a path (`-` for standard input).
pub fn read_path(path: &Path, opts: &ReadOptions) -> Result<Table> {
    let (name, reader) = open_path(path)?;
    read_with(&name, reader, opts, Some(BLOCK), file_size(path))
}

/// Reads three selected columns of a log from a path (`-` for standard input) as 3-vectors;
/// an error unless exactly three columns are selected. The same rows, values and report as
/// [`read_path`] then [`Table::vec3s`], without the columns in between.
pub fn read_path_vec3s(path: &Path, opts: &ReadOptions) -> Result<Vec3Log> {
    let (name, reader) = open_path(path)?;
    read_vec3s_with(&name, reader, opts, Some(BLOCK), file_size(path))
}

/// Reads a log held in memory; `name` is used in messages.
pub fn read_bytes(name: &str, bytes: &[u8], opts: &ReadOptions) -> Result<Table> {
    read_with(name, bytes, opts, Some(BLOCK), Some(bytes.len() as u64))
}

/// Reads a whole log from any reader into columns; `name` is used in messages.
///
/// The layout sample is read row by row; the rest of a delimited log is parsed in blocks of
/// whole lines on two threads (the private `parallel` module), with exactly the result of reading it
/// row by row.
pub fn read_from<R: Read>(name: &str, reader: R, opts: &ReadOptions) -> Result<Table> {
    read_with(name, reader, opts, Some(BLOCK), None)
}

/// [`read_from`] with blocks of `block` bytes after the sample, or row by row (`None`);
/// `size` is the input's size in bytes if known (it sizes the columns; any size is correct).
pub(super) fn read_with<R: Read>(
    name: &str,
    reader: R,
    opts: &ReadOptions,
    block: Option<usize>,
    size: Option<u64>,
) -> Result<Table> {
    let rr = RowReader::new(name, reader, opts)?;
    let names = rr.names().to_vec();
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let (time_s, report) = read_into(rr, &mut Store::Columns(&mut columns), opts, block, size)?;
    Ok(Table {
        source: name.to_string(),
        names,
        columns,
        time_s,
        report,
    })
}

/// [`read_with`] into 3-vectors.
pub(super) fn read_vec3s_with<R: Read>(
    name: &str,
    reader: R,
    opts: &ReadOptions,
    block: Option<usize>,
    size: Option<u64>,
) -> Result<Vec3Log> {
    let rr = RowReader::open(name, reader, opts, Mode::Three)?;
    let names = rr.names().to_vec();
    check_three(name, &names)?;
    let mut samples = Vec::new();
    let (time_s, report) = read_into(rr, &mut Store::Rows(&mut samples), opts, block, size)?;
    Ok(Vec3Log {
        source: name.to_string(),
        names,
        samples,
        time_s,
        report,
    })
}

/// Reads every row of `rr` into `store`; returns the times (when asked for) and the report.
fn read_into<R: Read>(
    mut rr: RowReader<R>,
    store: &mut Store,
    opts: &ReadOptions,
    block: Option<usize>,
    size: Option<u64>,
) -> Result<(Option<Vec<f64>>, ReadReport)> {
    let mut time: Vec<f64> = Vec::new();
    let timed = opts.time_column.is_some() || opts.rate_hz.is_some();
    let per_row = store.width() + usize::from(timed);
    let max_rows = max_rows_held(per_row);
    let name = rr.source_name().to_string();
    let mut push = |store: &mut Store, row: Row| -> Result<()> {
        if store.rows() >= max_rows {
            return Err(too_many_values(&name, row.line, max_rows, per_row));
        }
        store.push(row.values);
        if let Some(t) = row.time_s {
            time.push(t);
        }
        Ok(())
    };
    while block.is_none() || rr.sample_pending() {
        match rr.next_row()? {
            Some(row) => push(store, row)?,
            None => break,
        }
    }
    let report = match block {
        None => rr.finish()?,
        Some(block_size) => match rr.into_handoff() {
            Ok(h) => read_rest(h, store, &mut time, block_size, size, (max_rows, per_row))?,
            Err(mut rest) => {
                while let Some(row) = rest.next_row()? {
                    push(store, row)?;
                }
                rest.finish()?
            }
        },
    };
    Ok((timed.then_some(time), report))
}

/// Hands the kept rows of `rr`'s input to `f` in file order, a run of rows at a time: their
/// selected values row after row, and their times (`None` without a time column or a rate).
/// The rest of a delimited log after the layout sample is parsed in blocks of `block` bytes
/// on two threads, exactly as [`read_with`] reads it, but nothing is kept: memory stays at a
/// few blocks whatever the input's size. `f` runs on either thread, one call at a time.
pub(super) fn stream_runs<R: Read>(
    mut rr: RowReader<R>,
    block: usize,
    mut f: impl FnMut(&[f64], Option<&[f64]>) + Send,
) -> Result<ReadReport> {
    let mut one = |row: Row| f(row.values, row.time_s.as_ref().map(std::slice::from_ref));
    while rr.sample_pending() {
        match rr.next_row()? {
            Some(row) => one(row),
            None => break,
        }
    }
    match rr.into_handoff() {
        Ok(h) => stream_rest(h, block, &mut f),
        Err(mut rest) => {
            while let Some(row) = rest.next_row()? {
                one(row);
            }
            rest.finish()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::ColumnSel;

    fn read(text: &str, opts: &ReadOptions) -> Result<Table> {
        read_bytes("t.csv", text.as_bytes(), opts)
    }

    #[test]
    fn reads_header_and_rows() {
        let t = read("ax,ay,az\n1,2,3\n4,5,6\n", &ReadOptions::default()).unwrap();
        assert_eq!(t.names, ["ax", "ay", "az"]);
        assert_eq!(t.rows(), 2);
        assert_eq!(t.columns[2], [3.0, 6.0]);
        assert_eq!(t.report.header_line, Some(1));
        assert_eq!(t.report.skipped, 0);
    }

    #[test]
    fn messy_terminal_log() {
        let text = "\u{feff}=~=~=~= PuTTY log 2021.05.14 10:00:00 =~=~=~=\r\nstarting...\r\n\r\n0,0,0\r\n0,0,0\r\n1,2,3\r\n4,5\r\n7,8,9\r\n10,11,1";
        let t = read(text, &ReadOptions::default()).unwrap();
        assert_eq!(t.rows(), 3);
        assert_eq!(t.columns[0], [1.0, 7.0, 10.0]);
        let r = &t.report;
        assert!(r.bom);
        assert_eq!(r.line_endings, "CRLF");
        assert_eq!(r.lines, 9);
        assert_eq!((r.leading_zero_rows, r.zeros_dropped), (2, true));
        assert_eq!(r.skipped, 3);
        assert_eq!(
            r.skipped_lines.iter().map(|s| s.line).collect::<Vec<_>>(),
            [1, 2, 7]
        );
        assert!(
            r.skipped_lines[2].reason.contains("2 values"),
            "{:?}",
            r.skipped_lines
        );
        let w = r.warning("t.csv").unwrap();
        assert!(
            w.contains("skipped 3 lines") && w.contains("2 leading"),
            "{w}"
        );
        let keep = ReadOptions {
            keep_zeros: true,
            ..ReadOptions::default()
        };
        assert_eq!(read(text, &keep).unwrap().rows(), 5);
        let strict = ReadOptions {
            strict: true,
            ..ReadOptions::default()
        };
        let e = read(text, &strict).unwrap_err().to_string();
        assert!(e.starts_with("t.csv:1: "), "{e}");
    }

    #[test]
    fn selection_time_and_scale() {
        let text = "t,ax,ay,az\n0.00,1,2,3\n0.01,4,5,6\n0.02,7,8,9\n";
        let opts = ReadOptions {
            columns: Some(ColumnSel::parse_list("az,2").unwrap()),
            time_column: Some(ColumnSel::Name("T".into())),
            time_scale: 1000.0,
            scale: 0.5,
            ..ReadOptions::default()
        };
        let t = read(text, &opts).unwrap();
        assert_eq!(t.names, ["az", "ax"]);
        assert_eq!(t.columns, [vec![1.5, 3.0, 4.5], vec![0.5, 2.0, 3.5]]);
        assert_eq!(t.time_s.unwrap(), [0.0, 10.0, 20.0]);
        let all = read(
            text,
            &ReadOptions {
                time_column: Some(ColumnSel::Index(1)),
                ..ReadOptions::default()
            },
        )
        .unwrap();
        assert_eq!(all.names, ["ax", "ay", "az"]);
        let rate = read(
            "1\n2\n3\n",
            &ReadOptions {
                rate_hz: Some(50.0),
                ..ReadOptions::default()
            },
        )
        .unwrap();
        assert_eq!(rate.time_s.unwrap(), [0.0, 0.02, 0.04]);
        for bad in ["5", "mx"] {
            let e = read(
                text,
                &ReadOptions {
                    columns: Some(ColumnSel::parse_list(bad).unwrap()),
                    ..ReadOptions::default()
                },
            )
            .unwrap_err();
            assert_eq!(e.exit_code(), 2, "{e}");
        }
    }

    #[test]
    fn matlab_arrays_by_name() {
        let text = "close all;\nclear all;\nR = 1;\nXmeas = [0.5\n 1.5\n -2];\nYmeas = [1 2 3];\nZ = [1;2];\n";
        let by_array = ReadOptions {
            arrays: Some(vec!["Xmeas".into(), "Ymeas".into()]),
            ..ReadOptions::default()
        };
        let t = read_bytes("e.m", text.as_bytes(), &by_array).unwrap();
        assert_eq!(t.names, ["Xmeas", "Ymeas"]);
        assert_eq!(t.columns, [vec![0.5, 1.5, -2.0], vec![1.0, 2.0, 3.0]]);
        assert_eq!(t.report.format, "matlab");
        assert_eq!(t.report.scalar("R"), Some(1.0));
        assert_eq!(t.report.arrays.len(), 3);
        let by_column = ReadOptions {
            columns: Some(ColumnSel::parse_list("Ymeas").unwrap()),
            ..ReadOptions::default()
        };
        let t = read_bytes("e.m", text.as_bytes(), &by_column).unwrap();
        assert_eq!(t.columns, [vec![1.0, 2.0, 3.0]]);
        let e = read_bytes("e.m", text.as_bytes(), &ReadOptions::default()).unwrap_err();
        assert!(e.to_string().contains("--array"), "{e}");
    }
}
