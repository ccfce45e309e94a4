//! Serves the browser view of a simulated live magnetometer session (a tumble that never
//! pointed the field along −z) for a number of seconds, publishing five snapshots a second;
//! prints the page's URL first. `scripts/live-screenshot.sh` photographs it.
//!
//! ```text
//! cargo run -p imucal --example live_page -- 30
//! ```

#[path = "../tests/support/live_snapshot.rs"]
mod live_snapshot;

use std::io::Write;
use std::time::{Duration, Instant};

use imucal::serve::{ServeOptions, Server};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seconds: f64 = match std::env::args().nth(1) {
        Some(s) => s
            .parse()
            .map_err(|_| format!("{s}: expected seconds to serve"))?,
        None => 30.0,
    };
    let server = Server::start(&ServeOptions {
        addr: "127.0.0.1:0".into(),
        allow_remote: false,
    })?;
    println!("{}", server.url());
    std::io::stdout().flush()?;
    let start = Instant::now();
    let mut snap = live_snapshot::live_snapshot(4000, 7, -0.55, 0.0);
    eprintln!(
        "{} samples, {} regions empty: {:?}",
        snap.samples,
        snap.empty.len(),
        snap.empty
    );
    while start.elapsed().as_secs_f64() < seconds {
        snap.json["t_s"] = serde_json::json!(38.2 + start.elapsed().as_secs_f64());
        server.publish(&snap.json);
        if let Some(r) = server.take_request() {
            eprintln!("the page asked: {r:?}");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    server.shutdown();
    Ok(())
}
