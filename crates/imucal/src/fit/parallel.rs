//! Splitting a pass over the samples across the machine's cores.

use crate::threads::{spawn_or_run, Task};

/// Samples per thread below which a pass stays on one thread (starting a thread costs about
/// as much as a pass over this many samples).
const PARALLEL_MIN: usize = 100_000;

/// Threads a pass over `n` samples uses: one per core, at least [`PARALLEL_MIN`] samples each.
fn threads_for(n: usize) -> usize {
    if n < 2 * PARALLEL_MIN {
        return 1;
    }
    std::thread::available_parallelism().map_or(1, |t| t.get().min(n / PARALLEL_MIN))
}

/// Splits `items` into one contiguous part per thread, runs `f` on each part and combines what
/// they return with `add`, in part order (so the result depends only on the thread count).
pub(crate) fn par_sum<I: Sync, T: Send>(
    items: &[I],
    f: impl Fn(&[I]) -> T + Sync,
    add: impl Fn(T, T) -> T,
) -> T {
    par_ranges(items.len(), |r| f(&items[r]), add)
}

/// [`par_sum`] over the indices `0..n`: `f` gets one contiguous range per thread.
pub(crate) fn par_ranges<T: Send>(
    n: usize,
    f: impl Fn(std::ops::Range<usize>) -> T + Sync,
    add: impl Fn(T, T) -> T,
) -> T {
    let t = threads_for(n);
    if t == 1 {
        return f(0..n);
    }
    let chunk = n.div_ceil(t);
    // The first part on this thread, the others on new ones.
    std::thread::scope(|s| {
        let f = &f;
        let handles: Vec<_> = (chunk..n)
            .step_by(chunk)
            .map(|start| spawn_or_run(s, move || f(start..(start + chunk).min(n))))
            .collect();
        let mine = f(0..chunk.min(n));
        handles.into_iter().map(Task::join).fold(mine, add)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_every_item_once_in_order() {
        let v: Vec<u64> = (0..1_000_003).collect();
        let total = par_sum(&v, |c| c.iter().sum::<u64>(), |a, b| a + b);
        assert_eq!(total, 1_000_003 * 1_000_002 / 2);
        // Concatenating the parts gives back the input: nothing lost, nothing reordered.
        let joined = par_sum(
            &v,
            |c| c.to_vec(),
            |mut a, b| {
                a.extend(b);
                a
            },
        );
        assert_eq!(joined, v);
        assert_eq!(par_sum(&v[..10], |c| c.len(), |a, b| a + b), 10);
    }
}
