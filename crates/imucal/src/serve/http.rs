//! HTTP/1.1, the little the browser view needs: a request head read within bounds (size and
//! time), and a response written whole. Every response closes its connection.

use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

/// The largest request head (request line and headers), bytes; a longer one is answered 431.
pub(crate) const MAX_HEAD_BYTES: usize = 8 * 1024;

/// The time a client has to send its request head, s (then the connection is closed).
const HEAD_TIMEOUT: Duration = Duration::from_secs(10);

/// How often a thread waiting for a client looks at the stop flag.
pub(crate) const POLL: Duration = Duration::from_millis(100);

/// A request's method, target and the headers the server looks at.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Head {
    /// `GET`, `POST`, ... (case-sensitive, as HTTP says).
    pub method: String,
    /// The target's path (`/events`), before any `?`.
    pub path: String,
    /// The target's query (`token=…`), after the `?`; empty without one.
    pub query: String,
    /// The `Host` header, if any.
    pub host: Option<String>,
    /// The `Content-Length` header, bytes, if any.
    pub content_length: Option<u64>,
    /// Whether a `Transfer-Encoding` header came (a body of unknown length).
    pub chunked: bool,
    /// Bytes of the body read with the head.
    pub body_start: Vec<u8>,
}

/// Why no request head could be read.
#[derive(Debug)]
pub(crate) enum HeadError {
    /// The head is longer than [`MAX_HEAD_BYTES`] (answer 431).
    TooLarge,
    /// The request line or a header is malformed (answer 400).
    Malformed,
    /// The client closed, timed out, or the server is stopping (answer nothing).
    Gone,
}

/// Reads a request head from `stream` (at most [`MAX_HEAD_BYTES`], within
/// [`HEAD_TIMEOUT`]), giving up when `stopping()` turns true.
pub(crate) fn read_head(
    stream: &mut TcpStream,
    stopping: &dyn Fn() -> bool,
) -> Result<Head, HeadError> {
    stream
        .set_read_timeout(Some(POLL))
        .map_err(|_| HeadError::Gone)?;
    let deadline = Instant::now() + HEAD_TIMEOUT;
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 1024];
    loop {
        if let Some(end) = head_end(&buf) {
            let body_start = buf.split_off(end);
            return parse_head(&buf).map(|h| Head { body_start, ..h });
        }
        if buf.len() > MAX_HEAD_BYTES {
            return Err(HeadError::TooLarge);
        }
        if stopping() || Instant::now() > deadline {
            return Err(HeadError::Gone);
        }
        match stream.read(&mut chunk) {
            Ok(0) => return Err(HeadError::Gone),
            Ok(n) => buf.extend_from_slice(&chunk[..n]),
            Err(e) if is_timeout(&e) => {}
            Err(_) => return Err(HeadError::Gone),
        }
    }
}

/// Whether a read or write error is a timeout (`WouldBlock` on Unix, `TimedOut` on Windows).
pub(crate) fn is_timeout(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
    )
}

/// The index just after the blank line that ends the head (`\r\n\r\n`, or `\n\n`), if it
/// came within [`MAX_HEAD_BYTES`].
fn head_end(buf: &[u8]) -> Option<usize> {
    let window = &buf[..buf.len().min(MAX_HEAD_BYTES)];
    let crlf = window
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .map(|i| i + 4);
    let lf = window.windows(2).position(|w| w == b"\n\n").map(|i| i + 2);
    match (crlf, lf) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// Parses the request line and headers of a complete head.
fn parse_head(raw: &[u8]) -> Result<Head, HeadError> {
    let text = std::str::from_utf8(raw).map_err(|_| HeadError::Malformed)?;
    let mut lines = text.lines();
    let request_line = lines.next().ok_or(HeadError::Malformed)?;
    let mut parts = request_line.split(' ');
    let (Some(method), Some(target), Some(version), None) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return Err(HeadError::Malformed);
    };
    if !version.starts_with("HTTP/1.") || !target.starts_with('/') || method.is_empty() {
        return Err(HeadError::Malformed);
    }
    let (path, query) = target.split_once('?').unwrap_or((target, ""));
    let mut head = Head {
        method: method.to_string(),
        path: path.to_string(),
        query: query.to_string(),
        host: None,
        content_length: None,
        chunked: false,
        body_start: Vec::new(),
    };
    for line in lines.take_while(|l| !l.is_empty()) {
        let (name, value) = line.split_once(':').ok_or(HeadError::Malformed)?;
        let value = value.trim();
        if name.eq_ignore_ascii_case("host") {
            if head.host.is_some() {
                return Err(HeadError::Malformed);
            }
            head.host = Some(value.to_string());
        } else if name.eq_ignore_ascii_case("content-length") {
            head.content_length = Some(value.parse().map_err(|_| HeadError::Malformed)?);
        } else if name.eq_ignore_ascii_case("transfer-encoding") {
            head.chunked = true;
        }
    }
    Ok(head)
}

/// The value of `name` in a query string (`a=1&token=…`), as sent (not percent-decoded).
pub(crate) fn query_value<'a>(query: &'a str, name: &str) -> Option<&'a str> {
    query
        .split('&')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == name)
        .map(|(_, v)| v)
}

/// A response's status line text for the codes the server sends.
fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        400 => "Bad Request",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        413 => "Content Too Large",
        431 => "Request Header Fields Too Large",
        503 => "Service Unavailable",
        _ => "Error",
    }
}

/// The headers every response carries: no caching, no sniffing, no framing by other sites,
/// no referrer (the token is in the URL), and only this server's own scripts and styles.
const COMMON_HEADERS: &str = "Cache-Control: no-store\r\n\
    X-Content-Type-Options: nosniff\r\n\
    X-Frame-Options: DENY\r\n\
    Referrer-Policy: no-referrer\r\n\
    Content-Security-Policy: default-src 'none'; script-src 'self'; style-src 'self'; \
    connect-src 'self'; img-src 'self' data:; frame-ancestors 'none'\r\n";

/// The head of a response (status line and headers, blank line included); `extra` holds
/// further header lines, each ending in `\r\n`.
pub(crate) fn response_head(
    status: u16,
    content_type: &str,
    length: Option<usize>,
    extra: &str,
) -> String {
    let length = length.map_or(String::new(), |n| format!("Content-Length: {n}\r\n"));
    format!(
        "HTTP/1.1 {status} {}\r\nContent-Type: {content_type}\r\n{length}{COMMON_HEADERS}\
         {extra}Connection: close\r\n\r\n",
        reason(status)
    )
}

/// Writes a whole response and flushes it.
pub(crate) fn respond(
    stream: &mut TcpStream,
    status: u16,
    content_type: &str,
    extra: &str,
    body: &[u8],
) -> io::Result<()> {
    let head = response_head(status, content_type, Some(body.len()), extra);
    stream.write_all(head.as_bytes())?;
    stream.write_all(body)?;
    stream.flush()
}

/// A small HTML page for an error status: its code, its reason and `why` (plain words).
pub(crate) fn error_page(status: u16, why: &str) -> String {
    let r = reason(status);
    format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>{status} {r}</title></head>\n<body><h1>{status} {r}</h1>\n<p>{why}</p></body></html>\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_head_is_split_into_method_path_query_and_headers() {
        let raw = b"GET /events?x=1&token=ab12 HTTP/1.1\r\nhost: 127.0.0.1:80\r\n\
                    Content-Length: 3\r\n\r\n";
        let h = parse_head(raw).unwrap();
        assert_eq!(h.method, "GET");
        assert_eq!(h.path, "/events");
        assert_eq!(query_value(&h.query, "token"), Some("ab12"));
        assert_eq!(query_value(&h.query, "tok"), None);
        assert_eq!(h.host.as_deref(), Some("127.0.0.1:80"));
        assert_eq!(h.content_length, Some(3));
        assert!(!h.chunked);
    }

    #[test]
    fn malformed_heads_are_refused() {
        for raw in [
            &b"GET\r\n\r\n"[..],
            b"GET http://x/ HTTP/1.1\r\n\r\n",
            b"GET / HTTP/1.1 extra\r\n\r\n",
            b"GET / SPDY/3\r\n\r\n",
            b"GET / HTTP/1.1\r\nno colon here\r\n\r\n",
            b"GET / HTTP/1.1\r\nHost: a\r\nHost: b\r\n\r\n",
            b"GET / HTTP/1.1\r\nHost: \xff\r\n\r\n",
            b"POST /stop HTTP/1.1\r\nContent-Length: ten\r\n\r\n",
        ] {
            assert!(
                matches!(parse_head(raw), Err(HeadError::Malformed)),
                "{:?}",
                String::from_utf8_lossy(raw)
            );
        }
    }

    #[test]
    fn the_head_ends_at_the_first_blank_line_within_the_cap() {
        assert_eq!(head_end(b"GET / HTTP/1.1\r\n\r\nbody"), Some(18));
        assert_eq!(head_end(b"GET / HTTP/1.1\n\nbody"), Some(16));
        assert_eq!(head_end(b"GET / HTTP/1.1\r\nHost: x\r\n"), None);
        let mut long = vec![b'a'; MAX_HEAD_BYTES];
        long.extend_from_slice(b"\r\n\r\n");
        assert_eq!(head_end(&long), None);
    }
}
