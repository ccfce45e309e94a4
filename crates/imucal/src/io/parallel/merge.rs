//! The in-order merge of the parallel reader: parsed blocks are accounted for strictly in file
//! order, which applies everything that depends on what came before (absolute line numbers,
//! the leading all-zero rows, the global list of skipped lines, the first error, the row
//! bound).
//!
//! A block parsed before its turn is parked in [`Turns`] and merged by whichever thread hands
//! in the block before it. The blocks come from the per-block parse (`parse.rs`), their rows
//! go to a sink (`sink.rs`), and the threads that hand them in are run by `schedule.rs`.

use std::sync::{Condvar, Mutex};

use super::parse::{Parsed, Stop};
use super::sink::{out_of_memory, NoMemory, Sink};
use crate::error::{Error, Result};
use crate::io::lines::{Endings, LineError};
use crate::io::stream::{line_error, strict_error};
use crate::io::table::{too_many_values, ReadReport, SkippedLine, SKIPPED_KEPT};

/// The in-order bookkeeping of parsed blocks: line numbers, endings, skipped lines, errors,
/// the leading all-zero rows, the row count.
pub(super) struct Merge {
    pub(super) name: String,
    pub(super) report: ReadReport,
    pub(super) at_start: bool,
    pub(super) keep_zeros: bool,
    pub(super) line: usize,
    pub(super) endings: Endings,
    /// The most rows the read may hold, and the values of each (`None` when nothing is
    /// held: a stream).
    pub(super) held: Option<(usize, usize)>,
}

impl Merge {
    /// Accounts for block `p`; returns the first of its rows to keep (rows before it are
    /// leading zeros to drop), or the error the block ends the read with.
    pub(super) fn account(&mut self, p: &Parsed) -> Result<usize> {
        let room = SKIPPED_KEPT - self.report.skipped_lines.len();
        self.report
            .skipped_lines
            .extend(p.kept.iter().take(room).map(|s| SkippedLine {
                line: self.line + s.line,
                ..s.clone()
            }));
        self.report.skipped += p.skipped;
        self.report.comment_lines += p.comments;
        if self.report.late.watch {
            self.report.late.merge(&p.late, self.line);
        }
        for (k, n) in self.report.records.iter_mut().zip(&p.records) {
            k.lines += n;
        }
        match &p.stop {
            Some((l, Stop::TooLong)) => {
                return Err(line_error(
                    &self.name,
                    LineError::TooLong {
                        line: self.line + l,
                    },
                ))
            }
            Some((l, Stop::Strict(reason))) => {
                return Err(strict_error(&self.name, self.line + l, reason))
            }
            None => {}
        }
        self.line += p.lines;
        self.endings.lf += p.endings.lf;
        self.endings.crlf += p.endings.crlf;
        self.endings.cr += p.endings.cr;
        let rows = p.rows;
        let mut from = 0;
        if self.at_start {
            let zeros = (0..rows)
                .take_while(|&r| p.row(r).iter().all(|v| *v == 0.0))
                .count();
            self.report.leading_zero_rows += zeros;
            self.at_start = zeros == rows;
            if !self.keep_zeros && zeros > 0 {
                self.report.zeros_dropped = true;
                from = zeros;
            }
        }
        if let Some((max, per_row)) = self.held {
            if self.report.data_rows + (rows - from) > max {
                return Err(too_many_values(&self.name, self.line, max, per_row));
            }
        }
        self.report.data_rows += rows - from;
        Ok(from)
    }
}

/// The merge, shared by the threads: blocks are merged strictly in file order (`next` is the
/// sequence number of the block whose turn it is); the first error stops the read. A block
/// parsed before its turn is parked here, and merged by whichever thread hands in the block
/// before it, so no thread waits for the other's block.
pub(super) struct Turns<'a, 's> {
    pub(super) merge: Merge,
    pub(super) sink: Sink<'a, 's>,
    pub(super) next: usize,
    pub(super) error: Option<Error>,
    /// Blocks handed in before their turn, with their sequence numbers (at most a few).
    pub(super) parked: Vec<(usize, Result<Parsed>)>,
    /// Merged blocks' buffers, for reuse.
    pub(super) spare: Vec<Parsed>,
}

pub(super) type Shared<'a, 's> = (Mutex<Turns<'a, 's>>, Condvar);

/// Hands in block `seq` (or the error in its place): merges it if its turn has come, then
/// every parked block whose turn follows; else parks it. Returns whether the read goes on.
pub(super) fn hand_in(turns: &Shared, seq: usize, block: Result<Parsed>) -> bool {
    let (lock, cv) = turns;
    let mut t = lock.lock().unwrap_or_else(|e| e.into_inner());
    if t.error.is_some() {
        return false;
    }
    t.parked.push((seq, block));
    while let Some(i) = t.parked.iter().position(|(s, _)| *s == t.next) {
        let (_, block) = t.parked.swap_remove(i);
        t.next += 1;
        let (p, from) = match block.and_then(|p| t.merge.account(&p).map(|from| (p, from))) {
            Ok(placed) => placed,
            Err(e) => {
                t.error = Some(e);
                t.parked.clear();
                cv.notify_all();
                return false;
            }
        };
        let first = t.merge.report.data_rows - (p.rows - from);
        let placed = match t.sink.place(&p, from, first) {
            Ok(placed) => placed,
            Err(NoMemory) => {
                let per_row = t.merge.held.map_or(p.width(), |(_, w)| w);
                t.error = Some(out_of_memory(
                    &t.merge.name,
                    t.merge.report.data_rows,
                    per_row,
                    None,
                ));
                t.parked.clear();
                cv.notify_all();
                return false;
            }
        };
        if let Some((room, time)) = placed {
            // The copy is made outside the lock, while the other thread merges or parses.
            drop(t);
            room.fill(p.values_from(from));
            if let Some(dst) = time {
                dst.copy_from_slice(&p.time[from..]);
            }
            t = lock.lock().unwrap_or_else(|e| e.into_inner());
        }
        t.spare.push(p);
        cv.notify_all();
    }
    t.error.is_none()
}

/// A parsed-block buffer for the next block, from the spares when there is one. With
/// `wait`, first waits while [`MAX_PARKED`] blocks are parked (their earlier block is being
/// parsed by the other thread), so that memory stays bounded; `None` when the read has
/// stopped.
pub(super) fn next_buffer(turns: &Shared, wait: bool) -> Option<Parsed> {
    let (lock, cv) = turns;
    let mut t = lock.lock().unwrap_or_else(|e| e.into_inner());
    while wait && t.parked.len() >= MAX_PARKED && t.error.is_none() {
        t = cv.wait(t).unwrap_or_else(|e| e.into_inner());
    }
    if t.error.is_some() {
        return None;
    }
    Some(t.spare.pop().unwrap_or_default())
}

/// Blocks that may wait parked for the block before them.
const MAX_PARKED: usize = 6;
