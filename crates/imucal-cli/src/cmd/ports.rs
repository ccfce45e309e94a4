//! `imucal ports`: the serial ports of this machine.

use imucal::serial::ports::list_ports;

use crate::output::Ctx;

/// What `imucal ports` says when there is none, with what to try.
const NONE_FOUND: &str = if cfg!(windows) {
    "no serial ports found (is the board plugged in, and its driver installed? the Device \
     Manager lists COM ports under \"Ports (COM & LPT)\")\n"
} else {
    "no serial ports found (is the board plugged in? try `imucal sim device` to get a \
     simulated one)\n"
};

/// Arguments of `imucal ports` (none).
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  imucal ports\n  imucal --json ports")]
pub struct Args {}

/// Lists the ports: name, driver, USB vendor:product, description, stable by-id alias.
pub fn run(_args: Args, ctx: &Ctx) -> anyhow::Result<()> {
    let ports = list_ports();
    ctx.emit(&ports, || {
        if ports.is_empty() {
            return NONE_FOUND.to_string();
        }
        let mut s = format!(
            "{:<16} {:<12} {:<9} description\n",
            "port", "driver", "usb id"
        );
        for p in &ports {
            s += &format!(
                "{:<16} {:<12} {:<9} {}",
                p.path.display(),
                p.driver.as_deref().unwrap_or("-"),
                p.usb_id().as_deref().unwrap_or("-"),
                p.description.as_deref().unwrap_or("-")
            );
            if let Some(sn) = &p.serial_number {
                s += &format!(" [serial {sn}]");
            }
            if let Some(id) = &p.by_id {
                s += &format!("  ({})", id.display());
            }
            s += "\n";
        }
        s
    })
}
