//! Reading the body of a delimited log on two cores, with exactly the sequential result.
//!
//! After [`super::stream::RowReader`] has detected the layout and served its sample, the rest
//! of the input is cut into blocks of whole lines ([`super::blocks`]). The calling thread reads
//! them, queues them for a helper thread a few ahead, and parses the ones that find the queue
//! full; each block becomes a [`parse::Parsed`]: the selected values (× scale, row after row)
//! and time values of its data rows, its line and ending counts, its skipped-line count with
//! the first [`super::table::SKIPPED_KEPT`] of them (block-relative line numbers) and the first
//! line that stops the read (a line over [`super::lines::MAX_LINE`], or a skipped line under
//! `strict`). Blocks are merged in file order, which applies everything that depends on what
//! came before: absolute line numbers, the leading all-zero rows, the global list of skipped
//! lines, the first error, rate-derived times. A block parsed before its turn is parked, and
//! merged by the thread that hands in the block before it; when the input's size is known the
//! [`super::store::Store`] (columns, or 3-vectors) is sized up front for the rows it is
//! expected to hold, so the merging thread then copies the rows into their part of it without
//! holding the lock.
//!
//! A line is classified exactly as the sequential reader does it (the same
//! [`super::stream::classify`]); the common rows are first tried by fused parsers that find the
//! line's end while reading its numbers (a row of plain integers, a row of plain decimals:
//! [`super::fused_row`]; a line of one number: [`super::number::number_line`]) and give the
//! same bits as the row-by-row reader. The header row is always inside the detection sample, so
//! no block holds it.
//!
//! The rooms: `parse.rs` (one block into a [`parse::Parsed`]), `merge.rs` (the in-order merge
//! and the parked blocks), `sink.rs` (where merged rows go), `schedule.rs` (the helper thread
//! and who parses which block); this file holds the entry points ([`read_rest`],
//! [`stream_rest`]) and the sizing of the store.

use std::io::Read;
use std::sync::{Condvar, Mutex};

mod merge;
mod parse;
mod schedule;
mod sink;

use super::blocks::BlockReader;
#[cfg(all(test, target_arch = "x86_64"))]
use super::fused_row::int_row_sse2;
#[cfg(test)]
use super::fused_row::{digits8, float_row, int_row};
#[cfg(all(test, target_arch = "x86_64"))]
use super::lines::find_eol;
#[cfg(test)]
use super::lines::MAX_LINE;
use super::store::{with_room, Store};
use super::stream::{empty_error, Handoff};
use super::table::ReadReport;
use crate::error::Result;
use merge::{Merge, Shared, Turns};
use parse::Ctx;
use schedule::read_blocks;
use sink::{out_of_memory, Consumer, Sink};

/// Bytes per block: large enough that handing blocks between threads costs nothing, small
/// enough that the two block buffers and their parsed values stay a few MiB.
pub(super) const BLOCK: usize = 256 << 10;

/// The most data rows `bytes` bytes of text can hold: a row of `width` values takes at least
/// `2 width - 1` bytes and a line end (but the last).
fn max_rows(bytes: u64, width: usize) -> usize {
    usize::try_from((bytes + 1) / (2 * width as u64)).unwrap_or(usize::MAX)
}

/// Rows to make room for in the rest of the input (`rest` bytes), from the mean length of the
/// `lines` lines (`served` bytes) read so far: a quarter more, and a few thousand rows, for
/// lines that run shorter; never more than [`max_rows`]. Rows beyond the estimate go through
/// the overflow buffer (correct, one more copy), and the room never grows far past what the
/// rows need, so a huge file cannot ask for more memory than its columns will take.
fn expected_rows(rest: u64, served: u64, lines: usize, width: usize) -> usize {
    let bound = max_rows(rest, width);
    if lines == 0 || served == 0 {
        return bound.min(1 << 16);
    }
    let per_line = served as f64 / lines as f64;
    let estimate = (rest as f64 / per_line * 1.25) as usize + 4096;
    estimate.min(bound)
}

/// Reads the rest of the input after `h` into `store` (and `time`: the time column's
/// values, or `row / rate` for every row when a rate is given) in blocks of about `block`
/// bytes; returns the finished report. Uses a second thread when there is more than one block.
/// `size` is the input's total size in bytes when known (a file): the store is then sized
/// for the rows the rest is expected to hold, and both threads fill it at once.
pub(super) fn read_rest<R: Read>(
    h: Handoff<R>,
    store: &mut Store,
    time: &mut Vec<f64>,
    block: usize,
    size: Option<u64>,
    held: (usize, usize),
) -> Result<ReadReport> {
    let timed = h.time_idx.is_some();
    let rate_hz = h.opts.rate_hz;
    let start = store.rows();
    let room = size.map(|s| {
        let rest = s.saturating_sub(h.read) + h.pending.len() as u64;
        let served = h.read.saturating_sub(h.pending.len() as u64);
        expected_rows(rest, served, h.line, h.shape.width).min(held.0.saturating_sub(start))
    });
    if let Some(extra) = room {
        let no_memory = || out_of_memory(&h.name, start + extra, held.1, size);
        store.make_room(extra).ok_or_else(no_memory)?;
        if timed {
            *time = with_room(time, extra).ok_or_else(no_memory)?;
        }
    }
    let (done, over, over_rows, over_time) = {
        let sink = match room {
            None => Sink::Grow {
                store: &mut *store,
                time: timed.then_some(&mut *time),
            },
            Some(_) => Sink::Room {
                room: store.room(start),
                time: timed.then(|| &mut time[start..]),
                over: Vec::new(),
                over_rows: 0,
                over_time: Vec::new(),
            },
        };
        let (done, sink) = run_blocks(h, block, sink, Some(held));
        match sink {
            Sink::Room {
                over,
                over_rows,
                over_time,
                ..
            } => (done, over, over_rows, over_time),
            _ => (done, Vec::new(), 0, Vec::new()),
        }
    };
    let (merge, bom) = done?;
    let filled = merge.report.data_rows;
    if room.is_some() {
        // Rows placed in the room; the rest, if any, are in `over`.
        let placed = start + (filled - start - over_rows);
        store.finish_room(placed, &over);
        if timed {
            time.truncate(placed);
            time.extend_from_slice(&over_time);
            time.shrink_to_fit();
        }
    }
    if let Some(hz) = rate_hz {
        let have = time.len();
        time.extend((have..filled).map(|i| i as f64 / hz));
    }
    finish(merge, bom)
}

/// Parses and merges every block after `h` into `sink`; gives back the sink, and the merge's
/// bookkeeping with whether the input began with a byte-order mark, or the error that
/// stopped the read.
fn run_blocks<'a, 's, R: Read>(
    h: Handoff<R>,
    block: usize,
    sink: Sink<'a, 's>,
    held: Option<(usize, usize)>,
) -> (Result<(Merge, bool)>, Sink<'a, 's>) {
    let cx = Ctx {
        shape: &h.shape,
        picked: &h.picked,
        time_idx: h.time_idx,
        scale: h.opts.scale,
        time_scale: h.opts.time_scale,
        strict: h.opts.strict,
        #[cfg(target_arch = "x86_64")]
        number_lines: super::number_lines::available(),
    };
    let merge = Merge {
        name: h.name.clone(),
        report: h.report,
        at_start: h.at_start,
        keep_zeros: h.opts.keep_zeros,
        line: h.line,
        endings: h.endings,
        held,
    };
    let mut reader = BlockReader::new(h.pending, h.inner, h.eof, block);
    let turns: Shared = (
        Mutex::new(Turns {
            merge,
            sink,
            next: 0,
            error: None,
            parked: Vec::new(),
            spare: Vec::new(),
        }),
        Condvar::new(),
    );
    read_blocks(&cx, &turns, &mut reader);
    let t = turns.0.into_inner().unwrap_or_else(|e| e.into_inner());
    let done = match t.error {
        Some(e) => Err(e),
        None => Ok((t.merge, h.bom)),
    };
    (done, t.sink)
}

/// The finished report of a read; an error when it kept no data row.
fn finish(merge: Merge, bom: bool) -> Result<ReadReport> {
    let mut report = merge.report;
    report.lines = merge.line;
    report.line_endings = merge.endings.describe().into();
    report.bom = bom;
    if let Some(e) = report.late.refusal(&merge.name, report.lines) {
        return Err(e.into());
    }
    if report.data_rows == 0 {
        return Err(empty_error(&merge.name, &report).into());
    }
    Ok(report)
}

/// Reads the rest of the input after `h` as [`read_rest`] does, but hands the kept rows to
/// `f` run after run in file order (their values row after row, and their times: the time
/// column's, or `row / rate` when a rate is given) instead of keeping them, so memory stays
/// at a few blocks of `block` bytes whatever the input's size. `f` runs on either thread,
/// one call at a time.
pub(super) fn stream_rest<R: Read>(
    h: Handoff<R>,
    block: usize,
    f: &mut Consumer<'_>,
) -> Result<ReadReport> {
    let sink = Sink::Each {
        f,
        timed: h.time_idx.is_some(),
        rate_hz: h.opts.rate_hz,
        times: Vec::new(),
    };
    let (merge, bom) = run_blocks(h, block, sink, None).0?;
    finish(merge, bom)
}

#[cfg(test)]
mod tests {
    use super::super::line::parse_simple;
    use super::super::number::number_line;
    use super::super::reader::{read_vec3s_with, read_with};
    use super::*;
    use crate::io::trickle::Trickle;
    use crate::io::{ColumnSel, ReadOptions, Table, Vec3Log};
    use crate::testing::Lcg;

    /// What these tests draw from the shared generator: its high 31 bits.
    trait Draws {
        fn next(&mut self) -> u64;
        fn below(&mut self, n: u64) -> u64;
        fn chance(&mut self, percent: u64) -> bool;
    }

    impl Draws for Lcg {
        fn next(&mut self) -> u64 {
            self.next_u64() >> 33
        }
        fn below(&mut self, n: u64) -> u64 {
            self.next() % n
        }
        fn chance(&mut self, percent: u64) -> bool {
            self.below(100) < percent
        }
    }

    /// A messy log: optional BOM, banners and header, `zeros` leading zero rows, then rows
    /// with `bad` percent of junk (blank lines, text, short and long rows, NaN, quoted and
    /// labelled fields, decimals, NUL bytes, integers too long to be exact) among the rows
    /// from `clean` on, each line ended by LF, CRLF or CR at random.
    ///
    /// `extra` puts a non-data field (a blank spacer or a text tag) at a field position in
    /// every row and the header.
    fn messy(
        g: &mut Lcg,
        width: usize,
        sep: &str,
        zeros: usize,
        rows: (usize, usize),
        bad: u64,
        extra: Option<(usize, &str)>,
    ) -> Vec<u8> {
        let (clean, rows) = rows;
        let mut t = String::new();
        let endings = ["\n", "\r\n", "\r"];
        let ending_mix = g.below(4);
        // A third of the logs hold mostly full-precision decimals (numpy's `%.17g`).
        let decimals = g.chance(33);
        let end = |g: &mut Lcg, t: &mut String| {
            let e = match ending_mix {
                0..=2 => endings[ending_mix as usize],
                _ => endings[g.below(3) as usize],
            };
            t.push_str(e);
        };
        if g.chance(30) {
            t.push('\u{feff}');
        }
        for _ in 0..g.below(3) {
            t.push_str("=~=~= PuTTY log =~=~=");
            end(g, &mut t);
        }
        let with_extra = |mut fields: Vec<String>, text: &str| -> String {
            if let Some((at, _)) = extra {
                fields.insert(at.min(fields.len()), text.to_string());
            }
            fields.join(sep)
        };
        if g.chance(50) {
            let names: Vec<String> = (0..width).map(|i| format!("c{i}x")).collect();
            t.push_str(&with_extra(names, extra.map_or("", |e| e.1.trim())));
            end(g, &mut t);
        }
        let row = |g: &mut Lcg, zero: bool| -> String {
            let fields = (0..width)
                .map(|_| {
                    if zero {
                        return if g.chance(10) { "-0" } else { "0" }.to_string();
                    }
                    let v = g.below(60001) as i64 - 30000;
                    if decimals && g.chance(80) {
                        return format!("{}", v as f64 * 1.37e-7);
                    }
                    match g.below(10) {
                        0 => format!("{v}.{}", g.below(1000)),
                        1 => format!(" {v} "),
                        2 => format!("+{v}"),
                        _ => v.to_string(),
                    }
                })
                .collect::<Vec<_>>();
            with_extra(fields, extra.map_or("", |e| e.1))
        };
        for _ in 0..zeros {
            t.push_str(&row(g, true));
            end(g, &mut t);
        }
        for r in 0..rows {
            if r >= clean && g.chance(bad) {
                let junk = match g.below(14) {
                    11 => {
                        ["# a comment", "% a comment", "  # indented"][g.below(3) as usize].into()
                    }
                    12 => "=~=~=~= PuTTY log 2021.05.17 13:47:03 =~=~=~=,,,".into(),
                    // A bad field in the last column, which a selection may leave out.
                    13 => {
                        let r = row(g, false);
                        match r.rsplit_once(sep) {
                            Some((head, _)) => format!("{head}{sep}x"),
                            None => r,
                        }
                    }
                    0 => String::new(),
                    1 => "   ".into(),
                    2 => "sensor reset!".into(),
                    3 => row(g, false) + sep + "7",
                    4 if width > 1 => (0..width - 1)
                        .map(|i| i.to_string())
                        .collect::<Vec<_>>()
                        .join(sep),
                    5 => row(g, false).replacen('1', "NaN", 1) + sep + "NaN",
                    6 => format!("\"{}\"{sep}", row(g, false)),
                    7 => "1\0\0\u{1}".into(),
                    8 => row(g, true),
                    9 => {
                        let long = format!("{}{}{}", g.next(), g.next(), g.next());
                        let rest = row(g, false);
                        let tail = rest.split_once(sep).map(|x| x.1).filter(|_| width > 1);
                        tail.map_or(long.clone(), |t| format!("{long}{sep}{t}"))
                    }
                    _ => format!("{}{sep}", row(g, false)),
                };
                t.push_str(&junk);
            } else {
                t.push_str(&row(g, false));
            }
            end(g, &mut t);
        }
        if g.chance(40) {
            t.push_str(&row(g, false));
        }
        t.into_bytes()
    }

    /// Everything a read returns, with values as bits, or the error and its exit code.
    fn outcome(r: crate::error::Result<Table>) -> String {
        match r {
            Err(e) => format!("error {} {e}", e.exit_code()),
            Ok(t) => {
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                format!(
                    "{} {:?} {:?} {:?} {:?}",
                    t.source,
                    t.names,
                    t.columns.iter().map(|c| bits(c)).collect::<Vec<_>>(),
                    t.time_s.as_deref().map(bits),
                    t.report
                )
            }
        }
    }

    /// [`outcome`] of a read into 3-vectors, as the table of their three columns.
    fn outcome3(r: crate::error::Result<Vec3Log>) -> String {
        outcome(r.map(|l| {
            Table {
                source: l.source,
                names: l.names,
                columns: (0..3)
                    .map(|k| l.samples.iter().map(|v| v[k]).collect())
                    .collect(),
                time_s: l.time_s,
                report: l.report,
            }
        }))
    }

    /// Options for a log of `width` numeric columns held in the file's fields `fields`.
    fn options(g: &mut Lcg, width: usize, fields: &[usize]) -> ReadOptions {
        let mut o = ReadOptions {
            keep_zeros: g.chance(20),
            strict: g.chance(15),
            scale: [1.0, 0.5, 1.0 / 16384.0][g.below(3) as usize],
            ..ReadOptions::default()
        };
        match g.below(4) {
            0 if width > 1 => {
                o.time_column = Some(ColumnSel::Index(fields[0]));
                o.time_scale = 0.001;
            }
            1 => o.rate_hz = Some(100.0),
            _ => {}
        }
        if width > 2 && g.chance(30) {
            o.columns = Some(vec![
                ColumnSel::Index(fields[width - 1]),
                ColumnSel::Index(fields[1]),
            ]);
        }
        o
    }

    #[test]
    fn blocks_give_exactly_the_row_by_row_result() {
        let mut g = Lcg(2026);
        let seps = [",", ";", "\t", " ", ", "];
        let (mut parallel_reads, mut threes, mut extras, mut skipping) = (0, 0, 0, 0);
        // Under Miri (scripts/miri.sh) one case and one block size: enough to run the
        // threaded merge, the parked blocks and the strict error through its checks.
        let cases = if cfg!(miri) { 1 } else { 160 };
        for case in 0..cases {
            let width = 1 + g.below(4) as usize;
            let sep = seps[g.below(seps.len() as u64) as usize];
            let zeros = match g.below(5) {
                0 => 1000 + g.below(400) as usize,
                1 => g.below(5) as usize,
                _ => 0,
            };
            let rows = if g.chance(5) {
                0
            } else {
                900 + g.below(400) as usize
            };
            let clean = if g.chance(50) {
                1000 + g.below(300) as usize
            } else {
                0
            };
            let bad = [0, 1, 5, 30][g.below(4) as usize];
            // A quarter of the logs carry a spacer or a text column at a random field.
            let extra = match g.below(8) {
                0 if sep != " " => Some((g.below(width as u64 + 1) as usize, " ")),
                1 => Some((g.below(width as u64 + 1) as usize, "imu9")),
                _ => None,
            };
            if extra.is_some() {
                extras += 1;
            }
            let text = messy(&mut g, width, sep, zeros, (clean, rows), bad, extra);
            let fields: Vec<usize> = (1..=width)
                .map(|f| match extra {
                    Some((at, _)) if f > at => f + 1,
                    _ => f,
                })
                .collect();
            let mut opts = options(&mut g, width, &fields);
            let want = outcome(read_with("m.csv", &text[..], &opts, None, None));
            if want.contains("skipped_columns: [SkippedColumn") {
                skipping += 1;
            }
            // Into 3-vectors: the same table when three columns are selected, else the error.
            let want3 = outcome3(read_vec3s_with("m.csv", &text[..], &opts, None, None));
            let three = read_with("m.csv", &text[..], &opts, None, None)
                .is_ok_and(|t| t.columns.len() == 3);
            if three {
                threes += 1;
                assert_eq!(want3, want, "case {case}");
            } else if !want.starts_with("error") {
                assert!(want3.contains("expected 3 columns"), "case {case}: {want3}");
            }
            let blocks: &[usize] = if cfg!(miri) {
                &[1000]
            } else {
                &[1, 2, 3, 5, 8, 13, 40, 100, 1000, 1 << 20]
            };
            for &block in blocks {
                let k = [1, 7, 100, 1 << 16][g.below(4) as usize];
                let src = Trickle::new(&text, k);
                // The size sizes the columns: exact (a file), none (a pipe), too small (a
                // file that grew while read) all give the same table.
                let size = [Some(text.len() as u64), None, Some(text.len() as u64 / 3)]
                    [g.below(3) as usize];
                let got = outcome(read_with("m.csv", src, &opts, Some(block), size));
                assert_eq!(got, want, "case {case} block {block} read size {k}");
                let src = Trickle::new(&text, k);
                let got3 = outcome3(read_vec3s_with("m.csv", src, &opts, Some(block), size));
                assert_eq!(
                    got3, want3,
                    "case {case} block {block} read size {k} (3-vectors)"
                );
                parallel_reads += 1;
            }
            // A read error part way: the same lines are used (a strict error before the
            // failure wins), then the same error.
            opts.strict = g.chance(70);
            for _ in 0..if cfg!(miri) { 1 } else { 4 } {
                let fail_at = g.below(text.len() as u64 + 1) as usize;
                let failing = |k| Trickle::failing(&text, k, fail_at);
                let want = outcome(read_with("m.csv", failing(1 << 16), &opts, None, None));
                let got = outcome(read_with(
                    "m.csv",
                    failing(1 << 16),
                    &opts,
                    Some(64),
                    Some(text.len() as u64),
                ));
                assert_eq!(got, want, "case {case} failing at {fail_at}");
            }
        }
        if cfg!(miri) {
            return;
        }
        assert_eq!(parallel_reads, 1600);
        assert!(extras >= 25, "{extras} logs with a non-data column");
        assert!(
            skipping >= 15,
            "{skipping} of {extras} read with a skipped column"
        );
        assert!(threes >= 10, "{threes} cases of three columns");
    }

    #[test]
    fn a_line_over_a_mebibyte_is_refused_at_its_number() {
        let rows: String = (0..1500).map(|i| format!("{i},{},7\n", i % 13)).collect();
        for (long, tail) in [
            (MAX_LINE + 1, "\n1,2,3\n"),
            (MAX_LINE + 5000, ""),
            (MAX_LINE, "\r\n1,2,3"),
        ] {
            let mut text = rows.clone().into_bytes();
            text.extend(std::iter::repeat_n(b'5', long));
            text.extend_from_slice(tail.as_bytes());
            for strict in [false, true] {
                let opts = ReadOptions {
                    strict,
                    ..ReadOptions::default()
                };
                let want = outcome(read_with("l.csv", &text[..], &opts, None, None));
                if long > MAX_LINE {
                    assert!(
                        want.contains("l.csv:1501: line longer than 1 MiB"),
                        "{want}"
                    );
                }
                for block in [64, 4096, BLOCK] {
                    let size = Some(text.len() as u64);
                    let got = outcome(read_with("l.csv", &text[..], &opts, Some(block), size));
                    assert_eq!(got, want, "line of {long} bytes, block {block}");
                }
            }
        }
    }

    #[test]
    fn the_room_follows_the_lines_seen() {
        // 1e6 lines of ~17 bytes seen, 170 MB left: about 1.25e7 rows, not the bound of 8.5e7.
        let r = expected_rows(170_000_000, 17_000_000, 1_000_000, 1);
        assert!((12_500_000..=12_600_000).contains(&r), "{r}");
        assert_eq!(
            expected_rows(100, 17_000_000, 1_000_000, 3),
            max_rows(100, 3)
        );
        assert_eq!(expected_rows(1 << 40, 0, 0, 1), 1 << 16);
    }

    #[test]
    fn the_row_bound_holds_for_the_densest_rows() {
        // `0,0,0\n` repeated, the last line unterminated: the most rows a text can hold.
        for width in 1..6 {
            let line = vec!["0"; width].join(",");
            for rows in [1, 2, 10, 1000] {
                let text = vec![line.as_str(); rows].join("\n");
                assert_eq!(max_rows(text.len() as u64, width), rows, "{width} {rows}");
                assert_eq!(max_rows(text.len() as u64 + 1, width), rows);
            }
        }
    }

    #[test]
    fn fused_rows_agree_with_the_simple_parser() {
        // Random lines over digits and the bytes next to them in value or in the eight-byte
        // test (`/`, `:`, 0xb0-0xb9, 0x30 + 16, separators, signs, spaces, ends), cut to any
        // length: every line `int_row` accepts, `parse_simple` accepts with the same bits,
        // and digit runs read eight at a time give a byte loop's value.
        let alphabet: &[u8] = b"0123456789000111-+ ,,;./:\t\n\r\xb0\xb5\xb9\x40\x3a\x2f\xff";
        let mut g = Lcg(99);
        let (mut accepted, mut fast, mut slow) = (0, vec![0.0; 3], Vec::new());
        for _ in 0..200_000 {
            let len = g.below(40) as usize;
            let line: Vec<u8> = (0..len)
                .map(|_| {
                    if g.chance(70) {
                        b'0' + g.below(10) as u8
                    } else {
                        alphabet[g.below(alphabet.len() as u64) as usize]
                    }
                })
                .collect();
            for i in 0..line.len().min(3) {
                if let Some((v, d)) = digits8(&line, i) {
                    let run = line[i..].iter().take(8).take_while(|b| b.is_ascii_digit());
                    assert_eq!(d, run.clone().count(), "{line:?}");
                    let want = run.fold(0u64, |m, b| m * 10 + u64::from(b - b'0'));
                    assert_eq!(v, want, "{line:?}");
                }
            }
            for width in 1..4 {
                let raw = &mut fast[..width];
                if let Some(end) = int_row(&line, 0, b',', raw) {
                    accepted += 1;
                    let text = &line[..end];
                    assert!(end == line.len() || matches!(line[end], b'\n' | b'\r'));
                    assert!(parse_simple(text, b',', width, &mut slow), "{line:?}");
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(raw), bits(&slow), "{line:?}");
                }
            }
        }
        assert!(accepted > 10_000, "{accepted}");
    }

    /// A random decimal as logs and numpy spell them: 17 significant digits (`%.17g`),
    /// short decimals, exponents, integers, signs, leading zeros.
    fn decimal(g: &mut Lcg) -> String {
        let v = (g.next() as f64 / (1u64 << 31) as f64 - 0.5) * 10f64.powi(g.below(9) as i32 - 4);
        match g.below(7) {
            0 => format!("{v:.17}"),
            1 => format!("{v:.16e}"),
            2 => format!("{v}"),
            3 => format!("{v:.4}"),
            4 => format!("{:+}", g.below(100_000)),
            5 => format!("{:.7e}", v * 1e30),
            _ => format!("-00{:.3}", v.abs()),
        }
    }

    /// The fused decimal readers: every line `float_row` (and, for one value, `number_line`)
    /// accepts, the row-by-row parser reads with the same bits and the same end (random
    /// rows of decimals with noise bytes over them, cut anywhere); and every clean row of
    /// decimals is accepted, so the fast path is really taken.
    #[test]
    fn fused_decimal_rows_agree_with_the_row_by_row_parser() {
        use super::super::line::{parse_line, Sep};
        let alphabet: &[u8] = b"0123456789-+ ,;.eE/:\t\n\r\xb0\x40\x3a\x2f\x00";
        let mut g = Lcg(1817);
        let (mut accepted, mut clean, mut raw, mut slow) = (0, 0, vec![0.0; 4], Vec::new());
        let mut meant = 0;
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for _ in 0..200_000 {
            let width = 1 + g.below(4) as usize;
            let (sep, sep_kind) = [
                (b',', Sep::Comma),
                (b';', Sep::Semicolon),
                (b'\t', Sep::Tab),
            ][g.below(3) as usize];
            let mut line = Vec::new();
            for k in 0..width {
                if k > 0 {
                    line.push(sep);
                }
                if g.chance(5) {
                    line.push(b' ');
                }
                line.extend_from_slice(decimal(&mut g).as_bytes());
            }
            let noisy = g.chance(40);
            if noisy {
                for _ in 0..1 + g.below(3) {
                    let at = g.below(line.len() as u64) as usize;
                    line[at] = alphabet[g.below(alphabet.len() as u64) as usize];
                }
            }
            let cut = g.chance(20);
            if cut {
                line.truncate(g.below(line.len() as u64 + 1) as usize);
            }
            let whole = line.len();
            line.push([b'\n', b'\r'][g.below(2) as usize]);
            line.extend_from_slice(b"1.5,2\n");
            let fields = &mut raw[..width];
            let got = float_row(&line, 0, sep, fields);
            if !noisy && !cut {
                clean += 1;
                assert_eq!(got, Some(whole), "{:?}", String::from_utf8_lossy(&line));
            }
            if let Some(end) = got {
                accepted += 1;
                let text = &line[..end];
                assert!(matches!(line[end], b'\n' | b'\r'), "{line:?}");
                let simple = parse_simple(text, sep, width, &mut slow);
                if !simple {
                    assert_eq!(parse_line(text, sep_kind, &mut slow, None), Ok(width));
                }
                assert_eq!(bits(fields), bits(&slow), "{line:?}");
            }
            // One value: at the block's start (the scan), and after a line of digits with
            // the 32 bytes the vector reader needs (the previous line's digits must not
            // count).
            let mut after = b"98765432109876543210987654321\n".to_vec();
            let at = after.len();
            after.extend_from_slice(&line);
            after.extend_from_slice(b"12345678901234567890123456789012\n");
            for (buf, i) in [(&line, 0), (&after, at)] {
                if let Some((v, end)) = number_line(buf, i) {
                    let text = &buf[i..end];
                    assert!(matches!(buf[end], b'\n' | b'\r'), "{buf:?}");
                    for sep in [Sep::Comma, Sep::Whitespace] {
                        assert_eq!(parse_line(text, sep, &mut slow, None), Ok(1), "{buf:?}");
                        assert_eq!(bits(&slow), bits(&[v]), "{buf:?}");
                    }
                }
            }
            // The vector reader takes every one-value line it is meant for.
            if !noisy && !cut && width == 1 {
                let text = &line[..whole];
                let digits = text.iter().filter(|b| b.is_ascii_digit()).count();
                let int = text
                    .iter()
                    .take_while(|b| **b != b'.')
                    .filter(|b| b.is_ascii_digit());
                let lead = text
                    .iter()
                    .take_while(|b| matches!(b, b'0' | b'.' | b'-'))
                    .count();
                let plain = text
                    .iter()
                    .all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'-'));
                let sig = digits - text[..lead].iter().filter(|b| **b == b'0').count();
                if plain && int.count() <= 8 && sig <= 19 && whole < 32 {
                    meant += 1;
                    // SAFETY: SSE2 is part of every x86_64 CPU.
                    #[cfg(target_arch = "x86_64")]
                    assert!(
                        unsafe { super::super::number::line_sse2(&after, at) }.is_some(),
                        "{text:?}"
                    );
                }
            }
        }
        assert!(clean > 50_000 && accepted >= clean, "{clean} {accepted}");
        assert!(meant > 10_000, "{meant}");
    }

    /// Rate logs of one number a line (numpy's `%.17g` and `%.18e`, short decimals,
    /// integers, exponents; now and then a noisy, cut, blank or text line; LF, CRLF or CR
    /// ends): read in blocks, with the 64-byte run reader where the CPU has it, they give
    /// exactly the row-by-row table; and most of their lines are taken by that reader.
    #[test]
    fn rate_logs_give_exactly_the_row_by_row_result() {
        let alphabet: &[u8] = b"0123456789-+ ,.eE\t\r\n#x\x00";
        let mut g = Lcg(4242);
        #[cfg(target_arch = "x86_64")]
        let mut taken = 0;
        for case in 0..60 {
            let bad = [0, 1, 10][g.below(3) as usize];
            let ends = [["\n"; 3], ["\r\n"; 3], ["\n", "\r\n", "\r"]][g.below(3) as usize];
            let mut text = Vec::new();
            let mut lines = Vec::new();
            for _ in 0..3000 + g.below(3000) {
                let v = (g.next() as f64 / (1u64 << 32) as f64 - 2e9) * 1e-12;
                let mut line = match g.below(6) {
                    0 => format!("{v:.18e}").into_bytes(),
                    1 => format!("{}", v * 10f64.powi(g.below(30) as i32 - 15)).into_bytes(),
                    _ => decimal(&mut g).into_bytes(),
                };
                if g.chance(bad) {
                    for _ in 0..1 + g.below(2) {
                        let at = g.below(line.len() as u64) as usize;
                        line[at] = alphabet[g.below(alphabet.len() as u64) as usize];
                    }
                }
                if g.chance(bad) {
                    line.truncate(g.below(line.len() as u64 + 1) as usize);
                }
                text.extend_from_slice(&line);
                text.extend_from_slice(ends[g.below(3) as usize].as_bytes());
                lines.push(line);
            }
            let opts = ReadOptions {
                scale: [1.0, 1.0 / 131.0][g.below(2) as usize],
                ..ReadOptions::default()
            };
            let want = outcome(read_with("r.txt", &text[..], &opts, None, None));
            for block in [1000, 1 << 16, 1 << 20] {
                let got = outcome(read_with(
                    "r.txt",
                    Trickle::new(&text, 1 << 16),
                    &opts,
                    Some(block),
                    Some(text.len() as u64),
                ));
                assert_eq!(got, want, "case {case} block {block}");
            }
            #[cfg(target_arch = "x86_64")]
            if super::super::number_lines::available() {
                let (mut pos, mut out) = (64, Vec::new());
                while pos + 64 < text.len() {
                    // SAFETY: `available()` above.
                    let r = unsafe { super::super::number_lines::run(&text, pos, 1.0, &mut out) };
                    taken += r.lines;
                    pos = r.pos + 1 + find_eol(&text[r.pos..]).unwrap_or(0);
                }
            }
        }
        #[cfg(target_arch = "x86_64")]
        if super::super::number_lines::available() {
            assert!(taken > 150_000, "{taken} lines taken by the run reader");
        }
    }

    /// The vector row parser: every line it accepts, `parse_simple` accepts with the same
    /// bits and the same end (random bytes near rows, and rows cut anywhere); and it accepts
    /// every plain row it is meant for (fields of one to eight digits with an optional `-`,
    /// the line within 32 bytes), so the fast path is really taken.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_rows_agree_with_the_simple_parser() {
        let alphabet: &[u8] = b"0123456789-+ ,;./:\t\n\r\xb0\x40\x3a\x2f\x00";
        let mut g = Lcg(7);
        let (mut accepted, mut meant, mut raw, mut slow) = (0, 0, vec![0.0; 9], Vec::new());
        for _ in 0..300_000 {
            let width = 1 + g.below(9) as usize;
            let sep = [b',', b';', b'\t'][g.below(3) as usize];
            // A plain row of `width` integers, then noise over some of its bytes.
            let mut line = Vec::new();
            for k in 0..width {
                if k > 0 {
                    line.push(sep);
                }
                if g.chance(50) {
                    line.push(b'-');
                }
                let most = if g.chance(80) { 5 } else { 10 };
                for _ in 0..1 + g.below(most) {
                    line.push(b'0' + g.below(10) as u8);
                }
            }
            line.push([b'\n', b'\r'][g.below(2) as usize]);
            let plain = line.len() <= 64;
            let noisy = g.chance(40);
            if noisy {
                for _ in 0..1 + g.below(3) {
                    let at = g.below(line.len() as u64) as usize;
                    line[at] = alphabet[g.below(alphabet.len() as u64) as usize];
                }
            }
            // Sometimes fewer than the 72 bytes a line over 32 bytes needs.
            let room = if g.chance(20) { 40 } else { 72 };
            let plain = plain && (line.len() <= 32 || room == 72);
            while line.len() < room + g.below(8) as usize {
                line.push(alphabet[g.below(alphabet.len() as u64) as usize]);
            }
            let fields = &mut raw[..width];
            // SAFETY: SSE2 is part of every x86_64 CPU.
            let got = unsafe { int_row_sse2(&line, 0, sep, fields) };
            if !noisy && plain {
                let digits_ok = line
                    .split(|b| *b == sep || *b == b'\n' || *b == b'\r')
                    .take(width)
                    .all(|f| (1..=8).contains(&f.iter().filter(|b| b.is_ascii_digit()).count()));
                if digits_ok {
                    meant += 1;
                    assert!(got.is_some(), "{line:?}");
                }
            }
            if let Some(end) = got {
                accepted += 1;
                assert!(matches!(line[end], b'\n' | b'\r'), "{line:?}");
                assert!(
                    parse_simple(&line[..end], sep, width, &mut slow),
                    "{line:?}"
                );
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(fields), bits(&slow), "{line:?}");
            }
        }
        assert!(meant > 50_000 && accepted >= meant, "{meant} {accepted}");
        // Edge cases, each padded to the 72 bytes the parser needs for a line over 32.
        let cases: [(&str, usize, Option<&[f64]>); 14] = [
            ("1,-2,3\n", 3, Some(&[1.0, -2.0, 3.0])),
            (
                "-0,00000007,12345678\r\n",
                3,
                Some(&[-0.0, 7.0, 12345678.0]),
            ),
            ("1,2,3\n", 2, None),
            ("1,2\n", 3, None),
            ("1,,3\n", 3, None),
            ("1,-,3\n", 3, None),
            (",1,2\n", 3, None),
            ("1,2,\n", 3, None),
            ("1,123456789\n", 2, None),
            ("1, 2\n", 2, None),
            (
                "11111111,22222222,33333333,4444\n",
                4,
                Some(&[11111111.0, 22222222.0, 33333333.0, 4444.0]),
            ),
            (
                "11111111,22222222,33333333,44444\n",
                4,
                Some(&[11111111.0, 22222222.0, 33333333.0, 44444.0]),
            ),
            (
                "-1111111,22222222,33333333,44444444,55555555,66666666,7777777\n",
                7,
                Some(&[
                    -1111111.0, 22222222.0, 33333333.0, 44444444.0, 55555555.0, 66666666.0,
                    7777777.0,
                ]),
            ),
            (
                "-1111111,22222222,33333333,44444444,55555555,66666666,77777777,88888888\n",
                8,
                None,
            ),
        ];
        for (text, width, want) in cases {
            let mut line = text.as_bytes().to_vec();
            line.resize(80, b'0');
            let fields = &mut raw[..width];
            // SAFETY: SSE2 is part of every x86_64 CPU.
            let got = unsafe { int_row_sse2(&line, 0, b',', fields) };
            let end = text.find(['\n', '\r']).unwrap();
            match want {
                Some(v) => {
                    assert_eq!(got, Some(end), "{text:?}");
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(fields), bits(v), "{text:?}");
                }
                None => assert_eq!(got, None, "{text:?}"),
            }
        }
    }
}
