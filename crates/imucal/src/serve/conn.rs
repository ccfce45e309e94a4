//! One connection: its request head read within bounds, the Host and token checks, and the
//! answer (the page, an asset, the event stream, or a button's request). The accept loop
//! that hands connections to threads, at most [`MAX_CONNECTIONS`] at a time, is here too.

use std::io::{self, Read, Write};
use std::net::{IpAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::assets;
use super::http::{self, HeadError};
use super::hub::{Hub, PageRequest};
use super::token;

/// Connections served at once; one more is answered 503 and closed.
pub(crate) const MAX_CONNECTIONS: usize = 32;

/// The largest body a `POST /stop` or `/save` may carry, bytes (the page sends none).
const MAX_BODY_BYTES: u64 = 1024;

/// An event stream whose client takes longer than this to accept one snapshot is closed
/// (the page reconnects and gets the newest).
const STREAM_WRITE_TIMEOUT: Duration = Duration::from_secs(10);

/// An idle event stream gets a comment line this often, so that a client that went away is
/// noticed.
const KEEP_ALIVE: Duration = Duration::from_secs(15);

/// What every connection is checked against.
pub(crate) struct Site {
    /// The token every request must carry (`?token=`).
    pub token: String,
    /// Whether other machines may connect (then any `Host` is accepted).
    pub allow_remote: bool,
}

/// Accepts connections until the hub stops, each served on its own thread.
pub(crate) fn accept_loop(listener: TcpListener, hub: Arc<Hub>, site: Arc<Site>) {
    while !hub.stopping() {
        match listener.accept() {
            Ok((stream, _)) => hand_over(stream, &hub, &site),
            Err(e) if http::is_timeout(&e) => std::thread::sleep(http::POLL / 4),
            // Out of file descriptors and the like: wait for connections to end.
            Err(_) => std::thread::sleep(http::POLL),
        }
    }
}

/// Serves `stream` on a new thread, or answers 503 when [`MAX_CONNECTIONS`] are open.
fn hand_over(mut stream: TcpStream, hub: &Arc<Hub>, site: &Arc<Site>) {
    if stream.set_nonblocking(false).is_err() {
        return;
    }
    if hub.open_connections() >= MAX_CONNECTIONS {
        let _ = stream.set_write_timeout(Some(http::POLL));
        let page = http::error_page(503, "Too many connections are open; try again.");
        let _ = http::respond(
            &mut stream,
            503,
            "text/html; charset=utf-8",
            "",
            page.as_bytes(),
        );
        return;
    }
    let Ok(clone) = stream.try_clone() else {
        return;
    };
    let id = hub.open(clone);
    let (thread_hub, thread_site) = (Arc::clone(hub), Arc::clone(site));
    let spawned = std::thread::Builder::new()
        .name("imucal-serve-conn".into())
        .spawn(move || {
            serve(&mut stream, &thread_hub, &thread_site);
            thread_hub.close(id);
        });
    match spawned {
        Ok(t) => hub.keep_thread(t),
        Err(_) => hub.close(id),
    }
}

/// Reads one request from `stream` and answers it (I/O errors end the connection).
fn serve(stream: &mut TcpStream, hub: &Hub, site: &Site) {
    let _ = stream.set_write_timeout(Some(STREAM_WRITE_TIMEOUT));
    let head = match http::read_head(stream, &|| hub.stopping()) {
        Ok(head) => head,
        Err(HeadError::TooLarge) => {
            let why = format!(
                "The request head is larger than {} bytes.",
                http::MAX_HEAD_BYTES
            );
            let _ = error(stream, 431, &why);
            return;
        }
        Err(HeadError::Malformed) => {
            let _ = error(
                stream,
                400,
                "The request is not HTTP/1.1 that this server reads.",
            );
            return;
        }
        Err(HeadError::Gone) => return,
    };
    let _ = answer(stream, hub, site, head);
}

/// Writes a small HTML page for an error `status`.
fn error(stream: &mut TcpStream, status: u16, why: &str) -> io::Result<()> {
    let extra = if status == 405 {
        "Allow: GET, POST\r\n"
    } else {
        ""
    };
    let page = http::error_page(status, why);
    http::respond(
        stream,
        status,
        "text/html; charset=utf-8",
        extra,
        page.as_bytes(),
    )
}

/// Whether the `Host` header names this machine's loopback interface (`localhost`, an
/// address in 127.0.0.0/8, `[::1]`), with or without a port: a page of another site that
/// a DNS rebinding points at 127.0.0.1 sends its own name and is refused.
pub(crate) fn is_loopback_host(host: &str) -> bool {
    let name = match host.strip_prefix('[') {
        Some(rest) => match rest.split_once(']') {
            Some((inside, port))
                if port.is_empty() || port.strip_prefix(':').is_some_and(is_port) =>
            {
                inside
            }
            _ => return false,
        },
        None => match host.rsplit_once(':') {
            Some((name, port)) if is_port(port) => name,
            Some(_) => return false,
            None => host,
        },
    };
    name.eq_ignore_ascii_case("localhost")
        || name.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

/// Whether `s` is a port number.
fn is_port(s: &str) -> bool {
    s.parse::<u16>().is_ok()
}

/// Answers a request whose head was read.
fn answer(stream: &mut TcpStream, hub: &Hub, site: &Site, head: http::Head) -> io::Result<()> {
    let Some(host) = head.host.as_deref() else {
        return error(stream, 400, "An HTTP/1.1 request needs a Host header.");
    };
    if !site.allow_remote && !is_loopback_host(host) {
        return error(
            stream,
            403,
            "This server answers only to this machine's loopback names (localhost, \
             127.0.0.1, [::1]).",
        );
    }
    let given = http::query_value(&head.query, "token").unwrap_or("");
    if !token::matches(given, &site.token) {
        return error(
            stream,
            403,
            "This page needs the address that imucal printed, with its token (?token=...).",
        );
    }
    let asset = |body: &[u8], kind: &str, s: &mut TcpStream| http::respond(s, 200, kind, "", body);
    match (head.method.as_str(), head.path.as_str()) {
        ("GET", "/") => {
            let newest = hub.newer_than(0, Duration::ZERO).map(|(_, json)| json);
            let page = assets::page(&site.token, newest.as_deref());
            asset(page.as_bytes(), assets::HTML, stream)
        }
        ("GET", "/app.js") => asset(assets::APP_JS.as_bytes(), assets::JS, stream),
        ("GET", "/style.css") => asset(assets::STYLE_CSS.as_bytes(), assets::CSS, stream),
        ("GET", "/regions.json") => asset(assets::regions_json().as_bytes(), assets::JSON, stream),
        ("GET", "/events") => event_stream(stream, hub),
        ("POST", "/stop") => button(stream, hub, &head, PageRequest::Stop),
        ("POST", "/save") => button(stream, hub, &head, PageRequest::Save),
        (_, path) if assets::PATHS.contains(&path) => {
            error(stream, 405, "This path does not take that method.")
        }
        _ => error(stream, 404, "There is no such page here."),
    }
}

/// `POST /stop` or `/save`: the body (at most [`MAX_BODY_BYTES`], ignored) is read, the
/// request queued for the session.
fn button(
    stream: &mut TcpStream,
    hub: &Hub,
    head: &http::Head,
    request: PageRequest,
) -> io::Result<()> {
    let length = head.content_length.unwrap_or(0);
    if head.chunked || length > MAX_BODY_BYTES {
        let why = format!("A request of the page carries at most {MAX_BODY_BYTES} bytes.");
        return error(stream, 413, &why);
    }
    let mut left = length.saturating_sub(head.body_start.len() as u64);
    let deadline = Instant::now() + STREAM_WRITE_TIMEOUT;
    let mut sink = [0u8; MAX_BODY_BYTES as usize];
    while left > 0 && Instant::now() < deadline && !hub.stopping() {
        match stream.read(&mut sink[..left as usize]) {
            Ok(0) => return Ok(()),
            Ok(n) => left -= n as u64,
            Err(e) if http::is_timeout(&e) => {}
            Err(e) => return Err(e),
        }
    }
    if left > 0 {
        return Ok(());
    }
    hub.request(request);
    let name = match request {
        PageRequest::Stop => "stop",
        PageRequest::Save => "save",
    };
    let body = format!("{{\"request\":\"{name}\"}}\n");
    http::respond(stream, 200, assets::JSON, "", body.as_bytes())
}

/// `GET /events`: server-sent events, one `data:` line of JSON per snapshot, the newest at
/// once and then each new one; a client slower than the snapshots gets only the newest.
fn event_stream(stream: &mut TcpStream, hub: &Hub) -> io::Result<()> {
    let _ = stream.set_nodelay(true);
    let head = http::response_head(200, "text/event-stream", None, "");
    stream.write_all(head.as_bytes())?;
    stream.write_all(b"retry: 1000\n\n")?;
    stream.flush()?;
    let mut seen = 0;
    let mut last_write = Instant::now();
    while !hub.stopping() {
        match hub.newer_than(seen, http::POLL) {
            Some((generation, json)) => {
                let mut event = String::with_capacity(json.len() + 8);
                event.push_str("data: ");
                event.push_str(&json);
                event.push_str("\n\n");
                stream.write_all(event.as_bytes())?;
                stream.flush()?;
                seen = generation;
                last_write = Instant::now();
            }
            None if last_write.elapsed() > KEEP_ALIVE => {
                stream.write_all(b": keep-alive\n\n")?;
                stream.flush()?;
                last_write = Instant::now();
            }
            None => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_names_are_loopback_hosts() {
        for h in [
            "localhost",
            "LOCALHOST:8080",
            "127.0.0.1",
            "127.0.0.1:43210",
            "127.1.2.3:1",
            "[::1]",
            "[::1]:8080",
        ] {
            assert!(is_loopback_host(h), "{h}");
        }
        for h in [
            "",
            "evil.example",
            "evil.example:80",
            "localhost.evil.example",
            "192.168.1.2:80",
            "0.0.0.0:80",
            "[::2]:80",
            "[::1]x",
            "[::1]8080",
            "127.0.0.1:port",
            "127.0.0.1:99999",
            "127.0.0.1:",
        ] {
            assert!(!is_loopback_host(h), "{h}");
        }
    }
}
