//! Where the parallel reader's merged rows go: appended to the store, copied into room sized
//! up front for the rest of the input (outside the merge lock), or handed to a consumer and
//! not kept.
//!
//! The in-order merge (`merge.rs`) calls [`Sink::place`] for each block's kept rows, in file
//! order; the entry points in `mod.rs` choose the sink and finish the store afterwards.

use super::parse::Parsed;
use crate::error::{Error, Result};
use crate::io::store::{Room, Store};

/// Where merged rows go.
pub(super) enum Sink<'a, 's> {
    /// Appended to the store (and time), under the merge lock.
    Grow {
        store: &'a mut Store<'s>,
        time: Option<&'a mut Vec<f64>>,
    },
    /// Room for the rest of the input, taken block by block and filled outside the lock, so
    /// that both threads copy (and fault in fresh pages) at once. Rows beyond the room (more
    /// rows than expected, or a file that grew while being read) go to `over`.
    Room {
        room: Room<'a>,
        time: Option<&'a mut [f64]>,
        over: Vec<f64>,
        over_rows: usize,
        over_time: Vec<f64>,
    },
    /// Handed to a consumer run after run, in file order (under the merge lock), and not
    /// kept: memory stays at the block buffers whatever the input's size.
    Each {
        /// Called with the rows' values (row after row) and their times.
        f: &'a mut Consumer<'s>,
        /// Whether a time column is read.
        timed: bool,
        /// Times from the row index (`--rate`, when no time column is read).
        rate_hz: Option<f64>,
        /// The rate-derived times of one run.
        times: Vec<f64>,
    },
}

/// A consumer of kept rows: their selected values, row after row, and their times (`None`
/// when neither a time column nor a rate is given).
pub(super) type Consumer<'s> = dyn FnMut(&[f64], Option<&[f64]>) + Send + 's;

/// Room for one block's rows, and for their times.
pub(super) type Slots<'a> = (Room<'a>, Option<&'a mut [f64]>);

/// The memory to hold more rows could not be had.
pub(super) struct NoMemory;

/// The error when the memory to hold `rows` rows of `per_row` values (and their times) could
/// not be had; `size` is the input's size in bytes when known.
pub(super) fn out_of_memory(name: &str, rows: usize, per_row: usize, size: Option<u64>) -> Error {
    let mib = (rows as f64 * per_row as f64 * 8.0 / f64::from(1 << 20)).ceil();
    let input = size.map_or(String::new(), |s| format!(", for an input of {s} bytes"));
    Error::io(
        name,
        std::io::Error::new(
            std::io::ErrorKind::OutOfMemory,
            format!(
                "out of memory: no room for the values of {rows} rows of {per_row} ({mib} \
                 MiB{input})"
            ),
        ),
    )
}

impl<'a> Sink<'a, '_> {
    /// Stores rows `from..` of `p` (`first` is the index among kept rows of row `from`):
    /// appends them, hands them to the consumer, or hands back the room to copy them into.
    /// An error when the memory to append them cannot be had.
    pub(super) fn place(
        &mut self,
        p: &Parsed,
        from: usize,
        first: usize,
    ) -> Result<Option<Slots<'a>>, NoMemory> {
        let n = p.rows - from;
        match self {
            Sink::Each {
                f,
                timed,
                rate_hz,
                times,
            } => {
                if n > 0 {
                    let t = match rate_hz {
                        _ if *timed => Some(&p.time[from..]),
                        Some(hz) => {
                            times.clear();
                            times.extend((first..first + n).map(|i| i as f64 / *hz));
                            Some(&times[..])
                        }
                        None => None,
                    };
                    f(p.values_from(from), t);
                }
                Ok(None)
            }
            Sink::Grow { store, time } => {
                store.try_reserve(n).ok_or(NoMemory)?;
                store.extend(p.values_from(from));
                if let Some(t) = time {
                    t.try_reserve(n).map_err(|_| NoMemory)?;
                    t.extend_from_slice(&p.time[from..]);
                }
                Ok(None)
            }
            Sink::Room {
                room,
                time,
                over,
                over_rows,
                over_time,
            } => {
                if room.rows() < n || *over_rows > 0 {
                    let values = p.values_from(from);
                    over.try_reserve(values.len()).map_err(|_| NoMemory)?;
                    over.extend_from_slice(values);
                    *over_rows += n;
                    if time.is_some() {
                        over_time.try_reserve(n).map_err(|_| NoMemory)?;
                        over_time.extend_from_slice(&p.time[from..]);
                    }
                    return Ok(None);
                }
                let t = time.as_mut().map(|t| {
                    let (mine, rest) = std::mem::take(t).split_at_mut(n);
                    *t = rest;
                    mine
                });
                Ok(Some((room.take(n), t)))
            }
        }
    }
}
