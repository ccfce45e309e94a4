//! The browser view's server (`imucal::serve`) spoken to over raw TCP: the token and Host
//! checks, the routes, the page's buttons, the event stream, and its bounds (head size,
//! connections, slow clients, shutdown).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use imucal::serve::{PageRequest, ServeOptions, Server};

/// A server on a loopback port the system picks.
fn server() -> Server {
    Server::start(&ServeOptions {
        addr: "127.0.0.1:0".into(),
        allow_remote: false,
    })
    .unwrap()
}

/// The `HOST:PORT` and the token of a server's URL.
fn addr_and_token(s: &Server) -> (String, String) {
    let rest = s.url().strip_prefix("http://").unwrap();
    let (addr, query) = rest.split_once("/?token=").unwrap();
    (addr.to_string(), query.to_string())
}

/// A connection to `addr` that gives up reading after 5 s.
fn connect(addr: &str) -> TcpStream {
    let c = TcpStream::connect(addr).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    c
}

/// Sends `request` as it is and reads the whole answer: its status code and body.
fn exchange(addr: &str, request: &str) -> (u16, String) {
    let mut c = connect(addr);
    c.write_all(request.as_bytes()).unwrap();
    let mut answer = Vec::new();
    let _ = c.read_to_end(&mut answer);
    let answer = String::from_utf8_lossy(&answer).into_owned();
    let status = answer
        .strip_prefix("HTTP/1.1 ")
        .and_then(|r| r.get(..3))
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no status line in {answer:?}"));
    let body = answer
        .split_once("\r\n\r\n")
        .map_or("", |(_, b)| b)
        .to_string();
    (status, body)
}

/// `METHOD target` with a loopback Host header.
fn request(addr: &str, method: &str, target: &str) -> (u16, String) {
    exchange(
        addr,
        &format!("{method} {target} HTTP/1.1\r\nHost: {addr}\r\nContent-Length: 0\r\n\r\n"),
    )
}

#[test]
fn every_request_needs_the_token() {
    let s = server();
    let (addr, token) = addr_and_token(&s);
    assert_eq!(token.len(), 32);
    let wrong = format!(
        "{}{}",
        &token[..31],
        if token.ends_with('0') { '1' } else { '0' }
    );
    for path in [
        "/",
        "/app.js",
        "/style.css",
        "/regions.json",
        "/events",
        "/nothing",
    ] {
        let (status, body) = request(&addr, "GET", path);
        assert_eq!(status, 403, "{path} without a token: {body}");
        assert!(
            body.contains("403 Forbidden") && body.contains("token"),
            "{body}"
        );
        assert_eq!(request(&addr, "GET", &format!("{path}?token=")).0, 403);
        assert_eq!(
            request(&addr, "GET", &format!("{path}?token={wrong}")).0,
            403
        );
        assert_eq!(
            request(&addr, "GET", &format!("{path}?token={token}0")).0,
            403
        );
    }
    assert_eq!(request(&addr, "POST", "/stop").0, 403);
    assert_eq!(
        request(&addr, "POST", &format!("/stop?token={wrong}")).0,
        403
    );
    assert_eq!(s.take_request(), None, "a refused stop reached the session");

    let (status, page) = request(&addr, "GET", &format!("/?token={token}"));
    assert_eq!(status, 200);
    assert!(page.contains(&format!("app.js?token={token}")), "{page}");
    for path in ["/app.js", "/style.css", "/regions.json"] {
        assert_eq!(
            request(&addr, "GET", &format!("{path}?x=1&token={token}")).0,
            200
        );
    }
    let (_, regions) = request(&addr, "GET", &format!("/regions.json?token={token}"));
    let regions: serde_json::Value = serde_json::from_str(&regions).unwrap();
    assert_eq!(regions.as_array().unwrap().len(), imucal::sphere::REGIONS);
    assert_eq!(regions[0]["z"][1], 1.0);

    assert_eq!(
        request(&addr, "GET", &format!("/nothing?token={token}")).0,
        404
    );
    assert_eq!(
        request(&addr, "GET", &format!("/stop?token={token}")).0,
        405
    );
    assert_eq!(request(&addr, "DELETE", &format!("/?token={token}")).0, 405);
    assert_eq!(
        request(&addr, "POST", &format!("/regions.json?token={token}")).0,
        405
    );
    s.shutdown();
}

#[test]
fn a_host_that_is_not_loopback_is_refused() {
    let s = server();
    let (addr, token) = addr_and_token(&s);
    for host in ["evil.example", "evil.example:80", "192.168.0.7"] {
        let req = format!("GET /?token={token} HTTP/1.1\r\nHost: {host}\r\n\r\n");
        assert_eq!(exchange(&addr, &req).0, 403, "{host}");
    }
    let req = format!("GET /?token={token} HTTP/1.1\r\n\r\n");
    assert_eq!(exchange(&addr, &req).0, 400, "no Host header");
    for host in ["localhost", &addr, "[::1]:1"] {
        let req = format!("GET /?token={token} HTTP/1.1\r\nHost: {host}\r\n\r\n");
        assert_eq!(exchange(&addr, &req).0, 200, "{host}");
    }
}

#[test]
fn an_address_that_is_not_loopback_needs_allow_remote() {
    for addr in ["0.0.0.0:0", "[::]:0"] {
        let opts = ServeOptions {
            addr: addr.into(),
            allow_remote: false,
        };
        let err = Server::start(&opts)
            .err()
            .expect("served on every interface");
        assert_eq!(err.exit_code(), 2, "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains(addr)
                && msg.contains("not a loopback address")
                && msg.contains("--allow-remote"),
            "{msg}"
        );
    }
    for addr in [
        "127.0.0.1",
        "no-such-host.invalid:80",
        "127.0.0.1:99999",
        "",
    ] {
        let opts = ServeOptions {
            addr: addr.into(),
            allow_remote: true,
        };
        let err = Server::start(&opts)
            .err()
            .expect("a bad address was served");
        assert_eq!(err.exit_code(), 2, "{addr}: {err}");
        assert!(err.to_string().contains("HOST:PORT"), "{err}");
    }
    // Allowed, it listens everywhere and names the loopback address for this machine's
    // browser; any Host is accepted.
    let s = Server::start(&ServeOptions {
        addr: "0.0.0.0:0".into(),
        allow_remote: true,
    })
    .unwrap();
    assert!(s.url().starts_with("http://127.0.0.1:"), "{}", s.url());
    let (addr, token) = addr_and_token(&s);
    let req = format!("GET /?token={token} HTTP/1.1\r\nHost: calibration-pc.lan:8080\r\n\r\n");
    assert_eq!(exchange(&addr, &req).0, 200);
    assert_eq!(
        request(&addr, "GET", "/").0,
        403,
        "the token is still needed"
    );
}

#[test]
fn the_page_buttons_become_requests_of_the_session() {
    let s = server();
    let (addr, token) = addr_and_token(&s);
    assert_eq!(s.take_request(), None);
    let (status, body) = request(&addr, "POST", &format!("/stop?token={token}"));
    assert_eq!((status, body.trim()), (200, r#"{"request":"stop"}"#));
    assert_eq!(s.take_request(), Some(PageRequest::Stop));
    assert_eq!(s.take_request(), None);
    // A small body is read and ignored; requests come out in order.
    let req = format!(
        "POST /save?token={token} HTTP/1.1\r\nHost: {addr}\r\nContent-Length: 2\r\n\r\n{{}}"
    );
    assert_eq!(exchange(&addr, &req).0, 200);
    assert_eq!(
        request(&addr, "POST", &format!("/stop?token={token}")).0,
        200
    );
    assert_eq!(s.take_request(), Some(PageRequest::Save));
    assert_eq!(s.take_request(), Some(PageRequest::Stop));
    assert_eq!(s.take_request(), None);
    // A body too large to be a button's is refused, and not taken as a request.
    let req = format!(
        "POST /stop?token={token} HTTP/1.1\r\nHost: {addr}\r\nContent-Length: 5000\r\n\r\n"
    );
    assert_eq!(exchange(&addr, &req).0, 413);
    let req = format!(
        "POST /stop?token={token} HTTP/1.1\r\nHost: {addr}\r\nTransfer-Encoding: chunked\r\n\r\n"
    );
    assert_eq!(exchange(&addr, &req).0, 413);
    assert_eq!(s.take_request(), None);
}

/// Opens `/events` and reads past the response head; the reader then yields the stream.
fn open_events(addr: &str, token: &str) -> BufReader<TcpStream> {
    let mut c = connect(addr);
    write!(
        c,
        "GET /events?token={token} HTTP/1.1\r\nHost: {addr}\r\n\r\n"
    )
    .unwrap();
    let mut r = BufReader::new(c);
    let mut line = String::new();
    r.read_line(&mut line).unwrap();
    assert_eq!(line.trim_end(), "HTTP/1.1 200 OK");
    let mut content_type = String::new();
    loop {
        line.clear();
        r.read_line(&mut line).unwrap();
        if line.trim_end().is_empty() {
            break;
        }
        if let Some(v) = line.to_ascii_lowercase().strip_prefix("content-type:") {
            content_type = v.trim().to_string();
        }
    }
    assert_eq!(content_type, "text/event-stream");
    r
}

/// The next `data:` line of an event stream, parsed.
fn next_event(r: &mut BufReader<TcpStream>) -> serde_json::Value {
    let mut line = String::new();
    loop {
        line.clear();
        assert!(r.read_line(&mut line).unwrap() > 0, "the stream ended");
        if let Some(data) = line.strip_prefix("data: ") {
            return serde_json::from_str(data.trim_end()).unwrap();
        }
    }
}

#[test]
fn the_event_stream_sends_the_newest_snapshot_then_each_new_one() {
    let s = server();
    let (addr, token) = addr_and_token(&s);
    let first = serde_json::json!({"t_s": 1.5, "samples": 150, "advice": "line\nbreak"});
    s.publish(&serde_json::json!({"t_s": 1.0}));
    s.publish(&first);
    let mut r = open_events(&addr, &token);
    assert_eq!(next_event(&mut r), first, "the newest on connect");
    let mut other = open_events(&addr, &token);
    assert_eq!(next_event(&mut other), first);
    for k in 0..5 {
        let snap = serde_json::json!({"t_s": 2.0 + k as f64, "samples": 200 + k});
        s.publish(&snap);
        assert_eq!(next_event(&mut r), snap);
    }
    let t = Instant::now();
    s.shutdown();
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    // The stream ends with the server.
    let mut rest = String::new();
    let _ = r.read_to_string(&mut rest);
    assert!(!rest.contains("data: "), "{rest}");
}

#[test]
fn an_oversize_or_malformed_request_is_refused() {
    let s = server();
    let (addr, token) = addr_and_token(&s);
    let big = "a".repeat(9 * 1024);
    let req = format!("GET /?token={token} HTTP/1.1\r\nHost: {addr}\r\nX-Big: {big}\r\n\r\n");
    let (status, body) = exchange(&addr, &req);
    assert_eq!(status, 431, "{body}");
    // A head that never ends is cut at the cap too, without waiting for its end.
    let mut c = connect(&addr);
    c.write_all(format!("GET /?token={token} HTTP/1.1\r\nX: {big}").as_bytes())
        .unwrap();
    let mut answer = String::new();
    let _ = c.read_to_string(&mut answer);
    assert!(answer.starts_with("HTTP/1.1 431 "), "{answer}");
    assert_eq!(exchange(&addr, "NONSENSE\r\n\r\n").0, 400);
    // The server still serves.
    assert_eq!(request(&addr, "GET", &format!("/?token={token}")).0, 200);
}

#[test]
fn a_slow_client_does_not_block_publish_and_shutdown_is_bounded() {
    let s = server();
    let (addr, token) = addr_and_token(&s);
    // A client that opens the stream and never reads, and one that never sends its head.
    let mut stalled = connect(&addr);
    write!(
        stalled,
        "GET /events?token={token} HTTP/1.1\r\nHost: {addr}\r\n\r\n"
    )
    .unwrap();
    let _idle = connect(&addr);
    // 200 snapshots of 200 kB each: 40 MB, far beyond what the socket buffers hold.
    let points: Vec<[f64; 3]> = (0..2000).map(|i| [i as f64 * 0.123456789; 3]).collect();
    let mut snap = serde_json::json!({"view": {"raw": points, "calibrated": points}});
    let mut slowest = Duration::ZERO;
    let t = Instant::now();
    for k in 0..200 {
        snap["t_s"] = serde_json::json!(k as f64 * 0.2);
        let t1 = Instant::now();
        s.publish(&snap);
        slowest = slowest.max(t1.elapsed());
    }
    let all = t.elapsed();
    assert!(
        slowest < Duration::from_millis(200),
        "slowest publish {slowest:?}"
    );
    assert!(all < Duration::from_secs(5), "200 publishes took {all:?}");
    // A reader that comes now gets the newest at once.
    let mut r = open_events(&addr, &token);
    assert_eq!(next_event(&mut r)["t_s"], serde_json::json!(199.0 * 0.2));
    let t = Instant::now();
    s.shutdown();
    assert!(
        t.elapsed() < Duration::from_secs(2),
        "shutdown took {:?}",
        t.elapsed()
    );
}

#[test]
fn connections_beyond_the_cap_are_answered_503() {
    let s = server();
    let (addr, token) = addr_and_token(&s);
    // Idle connections that send nothing hold their slots.
    let held: Vec<TcpStream> = (0..32).map(|_| connect(&addr)).collect();
    let deadline = Instant::now() + Duration::from_secs(5);
    let status = loop {
        let status = request(&addr, "GET", &format!("/?token={token}")).0;
        if status == 503 || Instant::now() > deadline {
            break status;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(status, 503);
    drop(held);
    let deadline = Instant::now() + Duration::from_secs(5);
    let status = loop {
        let status = request(&addr, "GET", &format!("/?token={token}")).0;
        if status == 200 || Instant::now() > deadline {
            break status;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(status, 200, "the slots came back");
    let t = Instant::now();
    s.shutdown();
    assert!(
        t.elapsed() < Duration::from_secs(2),
        "shutdown took {:?}",
        t.elapsed()
    );
}
