//! `imucal ports`: the serial ports of this machine.

use imucal::serial::ports::list_ports;

use crate::output::Ctx;

/// Arguments of `imucal ports` (none).
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  imucal ports\n  imucal --json ports")]
pub struct Args {}

/// Lists the ports: path, driver, description, stable by-id alias.
pub fn run(_args: Args, ctx: &Ctx) -> anyhow::Result<()> {
    let ports = list_ports();
    ctx.emit(&ports, || {
        if ports.is_empty() {
            return "no serial ports found (is the board plugged in? try `imucal sim device` \
                    to get a simulated one)\n"
                .to_string();
        }
        let mut s = format!("{:<16} {:<12} description\n", "port", "driver");
        for p in &ports {
            s += &format!(
                "{:<16} {:<12} {}",
                p.path.display(),
                p.driver.as_deref().unwrap_or("-"),
                p.description.as_deref().unwrap_or("-")
            );
            if let Some(id) = &p.by_id {
                s += &format!("  ({})", id.display());
            }
            s += "\n";
        }
        s
    })
}
