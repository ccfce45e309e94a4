//! Scoped threads that may not start: a process limit (`ulimit -u`), a pids cgroup in a
//! container or an address-space limit can refuse a new thread. The work then runs on the
//! calling thread, with the same result, instead of the process panicking.

use std::sync::{Arc, Mutex, PoisonError};
use std::thread::{Builder, Scope, ScopedJoinHandle};

/// Work started by [`spawn_or_run`]: on a thread of its own, or already done here.
pub(crate) enum Task<'scope, T> {
    /// Running on its thread.
    Thread(ScopedJoinHandle<'scope, Option<T>>),
    /// Done on the calling thread (no thread could be started).
    Done(T),
}

impl<T> Task<'_, T> {
    /// The work's result, once its thread is done; a panic in the work goes on here.
    pub(crate) fn join(self) -> T {
        match self {
            Task::Thread(h) => h
                .join()
                .unwrap_or_else(|p| std::panic::resume_unwind(p))
                .expect("a started thread runs its work"),
            Task::Done(t) => t,
        }
    }
}

/// Runs `f` on a new thread of `s`, or, when no thread can be started, here and now (so
/// that work shared out by a counter is then all done here, and a part of a split is done
/// in turn). A task not joined is joined at the end of the scope, as a scoped thread is.
pub(crate) fn spawn_or_run<'scope, T, F>(s: &'scope Scope<'scope, '_>, f: F) -> Task<'scope, T>
where
    F: FnOnce() -> T + Send + 'scope,
    T: Send + 'scope,
{
    // The work stays reachable from here: a failed spawn drops the thread's closure unrun.
    let cell = Arc::new(Mutex::new(Some(f)));
    let theirs = Arc::clone(&cell);
    let take = |c: &Mutex<Option<F>>| c.lock().unwrap_or_else(PoisonError::into_inner).take();
    match Builder::new().spawn_scoped(s, move || take(&theirs).map(|f| f())) {
        Ok(h) => Task::Thread(h),
        Err(_) => Task::Done(take(&cell).expect("an unstarted thread leaves its work")()),
    }
}
