//! The browser view of a live session (`imucal live --serve ADDR`): a small HTTP/1.1
//! server on the standard library that serves one page, its assets (all inside the binary:
//! it works offline) and a stream of server-sent events carrying each snapshot the session
//! publishes.
//!
//! The server is the session's window, not a remote control:
//!
//! - it listens on a loopback address unless [`ServeOptions::allow_remote`] says otherwise;
//! - every request must carry the random token of [`Server::url`] (`?token=`, 128 bits from
//!   the operating system), else it is answered 403; a `Host` header other than a loopback
//!   name (`localhost`, `127.0.0.1`, `[::1]`) is refused too unless remote access is
//!   allowed (a page of another site reached through DNS rebinding carries its own name);
//! - it answers `GET /` (the page), `/app.js`, `/style.css`, `/regions.json` (the
//!   [`crate::sphere`] regions: `[{"z": [low, high], "lon_deg": [from, to]}, ...]`),
//!   `/events` (the event stream) and `POST /stop`, `/save` (the page's buttons, which
//!   [`Server::take_request`] hands to the session); other paths are 404, other methods
//!   405. Nothing it serves writes a file or runs a command;
//! - it is bounded: request heads of at most 8 KiB (then 431), 10 s to send one, 32
//!   connections at once (then 503), each on its own thread; an event stream that cannot
//!   keep up skips to the newest snapshot, and [`Server::publish`] never waits for a client.
//!
//! # Example
//!
//! ```
//! use imucal::serve::{ServeOptions, Server};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let opts = ServeOptions { addr: "127.0.0.1:0".into(), allow_remote: false };
//! let server = Server::start(&opts)?;
//! assert!(server.url().starts_with("http://127.0.0.1:"));
//! server.publish(&serde_json::json!({"t_s": 0.2, "samples": 20, "state": "collecting"}));
//! assert_eq!(server.take_request(), None);
//! server.shutdown();
//! # Ok(())
//! # }
//! ```

mod assets;
mod browser;
mod conn;
mod http;
mod hub;
mod token;

use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, TcpListener, ToSocketAddrs};
use std::sync::Arc;
use std::thread::JoinHandle;

use crate::error::{Error, Result};

pub use browser::open_browser;
pub use hub::PageRequest;

/// Where the browser view listens.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServeOptions {
    /// `HOST:PORT` to listen on, e.g. `127.0.0.1:0` (port 0: one the system picks, which
    /// [`Server::url`] then names), `localhost:8080` or `[::1]:8080`.
    pub addr: String,
    /// Whether `addr` may be other than loopback (`0.0.0.0:8080`: reachable from other
    /// machines, with any `Host` header). The token is then the page's only guard and HTTP
    /// is not encrypted, so the caller should warn when it sets this.
    pub allow_remote: bool,
}

/// A running browser view: the listening thread and one thread per open connection, until
/// [`Server::shutdown`] (or drop).
pub struct Server {
    hub: Arc<hub::Hub>,
    url: String,
    accept: Option<JoinHandle<()>>,
}

impl Server {
    /// Binds `opts.addr` and starts serving. Errors: an address that does not parse or
    /// resolve, or one that is not loopback without `allow_remote` ([`Error::Input`], exit
    /// code 2); one that cannot be bound (in use, not this machine's) or no random token
    /// from the operating system ([`Error::Io`], exit code 1).
    pub fn start(opts: &ServeOptions) -> Result<Server> {
        let shown = format!("--serve {}", opts.addr);
        let addrs: Vec<SocketAddr> = opts
            .addr
            .to_socket_addrs()
            .map_err(|e| {
                Error::Input(format!(
                    "{shown}: not an address to listen on ({e}); expected HOST:PORT, \
                     e.g. 127.0.0.1:0"
                ))
            })?
            .collect();
        if addrs.is_empty() {
            return Err(Error::Input(format!(
                "{shown}: the name has no address; expected HOST:PORT, e.g. 127.0.0.1:0"
            )));
        }
        if !opts.allow_remote {
            if let Some(a) = addrs.iter().find(|a| !a.ip().is_loopback()) {
                return Err(Error::Input(format!(
                    "{shown}: {} is not a loopback address, so other machines could open \
                     the page; serve on 127.0.0.1:PORT, or add --allow-remote to mean it",
                    a.ip()
                )));
            }
        }
        let token =
            token::new_token().map_err(|e| Error::io("the operating system's random source", e))?;
        let listener = TcpListener::bind(&addrs[..]).map_err(|e| Error::io(&shown, e))?;
        let local = listener.local_addr().map_err(|e| Error::io(&shown, e))?;
        listener
            .set_nonblocking(true)
            .map_err(|e| Error::io(&shown, e))?;
        let url = format!("http://{}/?token={token}", browsable(local));
        let hub = Arc::new(hub::Hub::default());
        let site = Arc::new(conn::Site {
            token,
            allow_remote: opts.allow_remote,
        });
        let thread_hub = Arc::clone(&hub);
        let accept = std::thread::Builder::new()
            .name("imucal-serve".into())
            .spawn(move || conn::accept_loop(listener, thread_hub, site))
            .map_err(|e| Error::io(&shown, e))?;
        Ok(Server {
            hub,
            url,
            accept: Some(accept),
        })
    }

    /// The page's address with its token: `http://127.0.0.1:PORT/?token=<32 hex digits>`
    /// (a server listening on every interface, `0.0.0.0` or `[::]`, names the loopback
    /// address, which a browser on this machine can open).
    pub fn url(&self) -> &str {
        &self.url
    }

    /// Sends `snapshot` (the page snapshot of the live session: its update and the `view`
    /// of raw and calibrated points) to every open event stream, as one line of JSON, and
    /// keeps it for streams that open later. Never blocks on a client: each stream sends the
    /// newest snapshot when it can, skipping those it was too slow for.
    pub fn publish(&self, snapshot: &serde_json::Value) {
        self.hub.publish(snapshot.to_string());
    }

    /// The oldest request of the page's buttons not yet taken (`POST /stop`, `/save`).
    pub fn take_request(&self) -> Option<PageRequest> {
        self.hub.take_request()
    }

    /// Stops serving: no new connection, every open one closed, every thread joined. Takes
    /// at most about 0.2 s (the threads look at the stop flag every 0.1 s, and a thread
    /// blocked writing to a slow client is released by closing its connection).
    pub fn shutdown(self) {
        drop(self);
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.hub.stop();
        if let Some(t) = self.accept.take() {
            let _ = t.join();
        }
        self.hub.join_connections();
    }
}

/// The address a local browser opens for a server bound to `a`: the loopback address in
/// place of an unspecified one.
fn browsable(a: SocketAddr) -> SocketAddr {
    match a.ip() {
        IpAddr::V4(ip) if ip.is_unspecified() => (Ipv4Addr::LOCALHOST, a.port()).into(),
        IpAddr::V6(ip) if ip.is_unspecified() => (Ipv6Addr::LOCALHOST, a.port()).into(),
        _ => a,
    }
}
