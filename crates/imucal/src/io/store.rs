//! Where the reader puts the values of the rows it keeps: one vector per selected column
//! ([`Table`](super::Table)), or, for three selected columns, one 3-vector per row
//! ([`Vec3Log`](super::Vec3Log)), so that a fit gets its samples without a copy.

use crate::core::mat3::Vec3;

/// The reader's destination for kept rows (of as many values as columns, or of three).
pub(super) enum Store<'a> {
    /// One vector per selected column.
    Columns(&'a mut [Vec<f64>]),
    /// One 3-vector per row (exactly three selected columns).
    Rows(&'a mut Vec<Vec3>),
}

impl Store<'_> {
    /// Values per row.
    pub(super) fn width(&self) -> usize {
        match self {
            Store::Columns(c) => c.len(),
            Store::Rows(_) => 3,
        }
    }

    /// Rows stored so far.
    pub(super) fn rows(&self) -> usize {
        match self {
            Store::Columns(c) => c.first().map_or(0, Vec::len),
            Store::Rows(r) => r.len(),
        }
    }

    /// Appends one row.
    pub(super) fn push(&mut self, values: &[f64]) {
        match self {
            Store::Columns(cols) => {
                for (c, v) in cols.iter_mut().zip(values) {
                    c.push(*v);
                }
            }
            Store::Rows(rows) => rows.push([values[0], values[1], values[2]]),
        }
    }

    /// Appends the rows of `values`, row after row.
    pub(super) fn extend(&mut self, values: &[f64]) {
        match self {
            Store::Columns(cols) => {
                let w = cols.len();
                for (k, c) in cols.iter_mut().enumerate() {
                    c.extend(values.iter().skip(k).step_by(w));
                }
            }
            Store::Rows(rows) => {
                let (whole, _) = values.as_chunks::<3>();
                rows.extend_from_slice(whole);
            }
        }
    }

    /// Grows the store by `extra` rows of zeros that the system gives as untouched zero pages
    /// (only the rows then written become resident), the rows so far copied in front.
    /// `None` (the store as it was) when the memory cannot be had.
    pub(super) fn make_room(&mut self, extra: usize) -> Option<()> {
        match self {
            Store::Columns(cols) => {
                for c in cols.iter_mut() {
                    *c = with_room(c, extra)?;
                }
            }
            Store::Rows(rows) => **rows = with_room(rows, extra)?,
        }
        Some(())
    }

    /// Reserves room for `rows` more rows; `None` when the memory cannot be had.
    pub(super) fn try_reserve(&mut self, rows: usize) -> Option<()> {
        match self {
            Store::Columns(cols) => {
                for c in cols.iter_mut() {
                    c.try_reserve(rows).ok()?;
                }
            }
            Store::Rows(r) => r.try_reserve(rows).ok()?,
        }
        Some(())
    }

    /// The rows from `start` on, to be filled in place.
    pub(super) fn room(&mut self, start: usize) -> Room<'_> {
        match self {
            Store::Columns(cols) => {
                Room::Columns(cols.iter_mut().map(|c| &mut c[start..]).collect())
            }
            Store::Rows(rows) => Room::Rows(&mut rows[start..]),
        }
    }

    /// Keeps the first `rows` rows, then appends `over` (row after row) and gives back the
    /// memory beyond the end.
    pub(super) fn finish_room(&mut self, rows: usize, over: &[f64]) {
        match self {
            Store::Columns(cols) => cols.iter_mut().for_each(|c| c.truncate(rows)),
            Store::Rows(r) => r.truncate(rows),
        }
        self.extend(over);
        match self {
            Store::Columns(cols) => cols.iter_mut().for_each(Vec::shrink_to_fit),
            Store::Rows(r) => r.shrink_to_fit(),
        }
    }
}

/// `v` with room for `extra` more zeros, which the system gives as untouched zero pages (so
/// only what is then written becomes resident), huge ones for a large store
/// ([`prefer_huge_pages`]); the values of `v` are copied in front. `None` when the memory
/// cannot be had (an address-space limit), instead of the process aborting.
pub(super) fn with_room<T: Zeros>(v: &[T], extra: usize) -> Option<Vec<T>> {
    let len = v.len().checked_add(extra)?;
    let layout = std::alloc::Layout::array::<T>(len).ok()?;
    let mut out = if layout.size() == 0 {
        Vec::new()
    } else {
        // SAFETY: the layout's size is not zero.
        let ptr = unsafe { std::alloc::alloc_zeroed(layout) }.cast::<T>();
        if ptr.is_null() {
            return None;
        }
        // SAFETY: `ptr` comes from the global allocator with the layout of `len` values of
        // `T`, all of whose bytes are zero, which is a value of `T` ([`Zeros`]).
        unsafe { Vec::from_raw_parts(ptr, len, len) }
    };
    prefer_huge_pages(&mut out);
    out[..v.len()].copy_from_slice(v);
    Some(out)
}

/// Values whose bytes all zero are a value (0.0): what [`with_room`] hands out untouched.
pub(super) trait Zeros: Copy {}

impl Zeros for f64 {}

impl Zeros for Vec3 {}

/// Asks Linux to back the memory of `v` (when it is at least 4 MiB) with transparent huge
/// pages, a hint the kernel may ignore: the first write to each 2 MiB then costs one page
/// fault instead of 512 (in a VM a fault costs a few microseconds, so a 24 MB store filled by
/// the reader saves about ten milliseconds of CPU).
///
/// Not under Miri, which cannot call `madvise` (the hint changes no byte of `v`).
fn prefer_huge_pages<T>(v: &mut [T]) {
    #[cfg(all(target_os = "linux", not(miri)))]
    {
        const PAGE: usize = 4096;
        let bytes = std::mem::size_of_val(v);
        if bytes < 4 << 20 {
            return;
        }
        let start = v.as_mut_ptr() as usize;
        let first = start.next_multiple_of(PAGE);
        let len = (start + bytes - first) / PAGE * PAGE;
        // SAFETY: the page range lies inside `v`'s allocation; MADV_HUGEPAGE changes how its
        // pages are backed, never their contents, and its failure leaves them as they were.
        unsafe { libc::madvise(first as *mut libc::c_void, len, libc::MADV_HUGEPAGE) };
    }
    #[cfg(not(all(target_os = "linux", not(miri))))]
    let _ = v;
}

/// Rows of a [`Store`] to be filled in place.
pub(super) enum Room<'a> {
    /// Per column.
    Columns(Vec<&'a mut [f64]>),
    /// Per row.
    Rows(&'a mut [Vec3]),
}

impl<'a> Room<'a> {
    /// Rows left.
    pub(super) fn rows(&self) -> usize {
        match self {
            Room::Columns(c) => c.first().map_or(usize::MAX, |c| c.len()),
            Room::Rows(r) => r.len(),
        }
    }

    /// Takes the first `n` rows (at most [`Room::rows`]) off the front.
    pub(super) fn take(&mut self, n: usize) -> Room<'a> {
        match self {
            Room::Columns(cols) => Room::Columns(
                cols.iter_mut()
                    .map(|c| {
                        let (mine, rest) = std::mem::take(c).split_at_mut(n);
                        *c = rest;
                        mine
                    })
                    .collect(),
            ),
            Room::Rows(rows) => {
                let (mine, rest) = std::mem::take(rows).split_at_mut(n);
                *rows = rest;
                Room::Rows(mine)
            }
        }
    }

    /// Fills the rows with `values`, row after row (as many rows as there are here).
    pub(super) fn fill(self, values: &[f64]) {
        match self {
            Room::Columns(mut cols) => {
                let w = cols.len();
                if let [c] = &mut cols[..] {
                    let n = c.len().min(values.len());
                    c[..n].copy_from_slice(&values[..n]);
                    return;
                }
                for (k, c) in cols.into_iter().enumerate() {
                    for (dst, row) in c.iter_mut().zip(values.chunks_exact(w)) {
                        *dst = row[k];
                    }
                }
            }
            Room::Rows(rows) => rows.as_flattened_mut().copy_from_slice(values),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both layouts hold the same rows through every operation.
    #[test]
    fn columns_and_rows_hold_the_same_rows() {
        let mut cols = vec![Vec::new(); 3];
        let mut rows = Vec::new();
        let values: Vec<f64> = (0..30).map(f64::from).collect();
        for a in [&mut Store::Columns(&mut cols), &mut Store::Rows(&mut rows)] {
            a.push(&values[..3]);
            a.extend(&values[3..9]);
            a.make_room(5).unwrap();
            assert_eq!(a.rows(), 8);
            {
                let mut room = a.room(3);
                assert_eq!(room.rows(), 5);
                room.take(2).fill(&values[9..15]);
                room.take(1).fill(&values[15..18]);
            }
            a.finish_room(6, &values[18..24]);
            assert_eq!(a.rows(), 8);
        }
        let want: Vec<Vec3> = values[..24].chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        assert_eq!(rows, want);
        for (k, c) in cols.iter().enumerate() {
            assert_eq!(*c, want.iter().map(|r| r[k]).collect::<Vec<_>>());
        }
    }

    /// A large room (on huge pages where Linux gives them) holds the rows in front and zeros.
    #[test]
    fn a_large_room_is_zeros_after_the_rows() {
        let rows = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
        // A mebibyte of rows; under Miri a kibibyte (the same code, fewer zeros to check).
        let more = if cfg!(miri) { 1 << 10 } else { 1 << 20 };
        let room = with_room(&rows, more).unwrap();
        assert_eq!(room.len(), 2 + more);
        assert_eq!(room[..2], rows);
        assert!(room[2..].iter().all(|r| *r == [0.0; 3]));
    }
}
