//! What the server's threads share: the newest snapshot (coalesced: a slow event stream
//! skips to the newest), the page's requests, the open connections and the stop flag. The
//! bottom of `serve/`: it uses nothing above it.

use std::collections::{HashMap, VecDeque};
use std::net::{Shutdown, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

/// A request the page's buttons make of the session.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PageRequest {
    /// The page's Stop button (`POST /stop`): end the session as the user's stop does.
    Stop,
    /// The page's Save button (`POST /save`): write the calibration as it stands.
    Save,
}

/// Requests waiting for [`Hub::take_request`] beyond this many are dropped (a page that
/// keeps pressing a button while the session does not look).
const MAX_PENDING_REQUESTS: usize = 16;

/// The newest snapshot as its JSON text, and how many have been published (0: none yet).
#[derive(Default)]
struct Latest {
    generation: u64,
    json: Option<Arc<str>>,
}

/// The open connections (a clone of each stream, to cut it at shutdown) and the threads
/// that serve them.
#[derive(Default)]
struct Connections {
    next_id: u64,
    open: HashMap<u64, TcpStream>,
    threads: Vec<JoinHandle<()>>,
}

/// The state every thread of one server shares.
#[derive(Default)]
pub(crate) struct Hub {
    stopping: AtomicBool,
    latest: Mutex<Latest>,
    published: Condvar,
    requests: Mutex<VecDeque<PageRequest>>,
    connections: Mutex<Connections>,
}

/// A mutex's contents even when a thread panicked while holding it (the data here stay
/// consistent at every step).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Hub {
    /// Whether [`Hub::stop`] was called.
    pub(crate) fn stopping(&self) -> bool {
        self.stopping.load(Ordering::Acquire)
    }

    /// Replaces the newest snapshot and wakes every event stream; no I/O, never blocks on a
    /// client.
    pub(crate) fn publish(&self, json: String) {
        let mut latest = lock(&self.latest);
        latest.generation += 1;
        latest.json = Some(Arc::from(json));
        drop(latest);
        self.published.notify_all();
    }

    /// The newest snapshot if it is newer than generation `seen`, waiting up to `wait` for
    /// one; `None` after the wait, or at once when stopping.
    pub(crate) fn newer_than(&self, seen: u64, wait: Duration) -> Option<(u64, Arc<str>)> {
        let mut latest = lock(&self.latest);
        if latest.generation == seen && !self.stopping() {
            latest = self
                .published
                .wait_timeout(latest, wait)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
        if self.stopping() || latest.generation == seen {
            return None;
        }
        latest.json.clone().map(|j| (latest.generation, j))
    }

    /// Queues a request of the page (dropped beyond [`MAX_PENDING_REQUESTS`]).
    pub(crate) fn request(&self, r: PageRequest) {
        let mut q = lock(&self.requests);
        if q.len() < MAX_PENDING_REQUESTS {
            q.push_back(r);
        }
    }

    /// The oldest request of the page not yet taken.
    pub(crate) fn take_request(&self) -> Option<PageRequest> {
        lock(&self.requests).pop_front()
    }

    /// The number of connections being served.
    pub(crate) fn open_connections(&self) -> usize {
        lock(&self.connections).open.len()
    }

    /// Registers a connection (a clone of its stream, to cut at shutdown); its id for
    /// [`Hub::close`].
    pub(crate) fn open(&self, stream: TcpStream) -> u64 {
        let mut c = lock(&self.connections);
        c.next_id += 1;
        let id = c.next_id;
        c.open.insert(id, stream);
        id
    }

    /// Keeps the thread serving a connection, to join at shutdown (dropping those that
    /// have ended).
    pub(crate) fn keep_thread(&self, t: JoinHandle<()>) {
        let mut c = lock(&self.connections);
        c.threads.retain(|t| !t.is_finished());
        c.threads.push(t);
    }

    /// Forgets connection `id` (it is done).
    pub(crate) fn close(&self, id: u64) {
        lock(&self.connections).open.remove(&id);
    }

    /// Sets the stop flag and wakes every event stream.
    pub(crate) fn stop(&self) {
        self.stopping.store(true, Ordering::Release);
        drop(lock(&self.latest));
        self.published.notify_all();
    }

    /// Cuts every open connection (a thread blocked writing to a slow client returns at
    /// once) and joins the threads that served them. Called after [`Hub::stop`], once no
    /// connection is accepted any more.
    pub(crate) fn join_connections(&self) {
        let threads = {
            let mut c = lock(&self.connections);
            for s in c.open.values() {
                let _ = s.shutdown(Shutdown::Both);
            }
            std::mem::take(&mut c.threads)
        };
        for t in threads {
            let _ = t.join();
        }
    }
}
