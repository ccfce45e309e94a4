//! Listing the serial ports of this machine, with what the OS knows of each: one
//! [`PortInfo`] list over a backend per operating system.
//!
//! * Linux ([`linux`](self) backend, no libudev): sysfs `class/tty` entries with a device
//!   behind them, their driver, and the USB vendor/product ids and strings found above the
//!   device; stable `/dev/serial/by-id` names matched by target;
//! * macOS: the IOKit serial services (`/dev/cu.*`; the `/dev/tty.*` twin of a `cu` port is
//!   left out), with USB ids and strings, through the `serialport` crate;
//! * Windows: the COM ports of the SetupAPI "Ports" class and the registry's SERIALCOMM map,
//!   with USB ids and strings, through the `serialport` crate.

use std::path::PathBuf;

use serde::Serialize;

#[cfg(any(target_os = "macos", windows))]
mod enumerated;
#[cfg(not(any(target_os = "macos", windows)))]
mod linux;

#[cfg(any(target_os = "macos", windows))]
use enumerated as backend;
#[cfg(not(any(target_os = "macos", windows)))]
use linux as backend;

/// One serial port.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct PortInfo {
    /// The name to pass to `--port`: `/dev/ttyACM0`, `/dev/cu.usbmodem1101`, `COM3`.
    pub path: PathBuf,
    /// The kernel driver, e.g. `cdc_acm`, `ftdi_sio`, `cp210x`, when known (Linux).
    pub driver: Option<String>,
    /// Manufacturer and product as the device reports them, when known.
    pub description: Option<String>,
    /// USB vendor id, four lower-case hex digits as `lsusb` prints them (`2341`), for a USB
    /// device.
    pub vendor_id: Option<String>,
    /// USB product id, four lower-case hex digits (`8057`), for a USB device.
    pub product_id: Option<String>,
    /// The USB serial number string, when the device has one.
    pub serial_number: Option<String>,
    /// A stable alias under `/dev/serial/by-id`, when there is one (Linux).
    pub by_id: Option<PathBuf>,
}

impl PortInfo {
    /// A port of which nothing but the name is known.
    fn bare(path: PathBuf) -> PortInfo {
        PortInfo {
            path,
            driver: None,
            description: None,
            vendor_id: None,
            product_id: None,
            serial_number: None,
            by_id: None,
        }
    }

    /// `vendor:product` (`2341:8057`) for a USB device.
    pub fn usb_id(&self) -> Option<String> {
        Some(format!(
            "{}:{}",
            self.vendor_id.as_deref()?,
            self.product_id.as_deref()?
        ))
    }
}

/// The serial ports found, sorted by name (`COM10` after `COM9`).
pub fn list_ports() -> Vec<PortInfo> {
    let mut ports = backend::list();
    ports.sort_by_cached_key(|p| natural_key(&p.path.to_string_lossy()));
    ports
}

/// Sorts names with their digit runs as numbers: `ttyUSB2` before `ttyUSB10`.
fn natural_key(name: &str) -> Vec<(String, u64)> {
    let mut key = Vec::new();
    let mut rest = name;
    while !rest.is_empty() {
        let text_end = rest
            .find(|c: char| c.is_ascii_digit())
            .unwrap_or(rest.len());
        let (text, tail) = rest.split_at(text_end);
        let num_end = tail
            .find(|c: char| !c.is_ascii_digit())
            .unwrap_or(tail.len());
        let (num, tail) = tail.split_at(num_end);
        key.push((text.to_string(), num.parse().unwrap_or(0)));
        rest = tail;
    }
    key
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_sort_with_their_numbers() {
        let mut names = ["COM10", "COM9", "COM1", "/dev/ttyUSB10", "/dev/ttyUSB2"];
        names.sort_by_cached_key(|n| natural_key(n));
        assert_eq!(
            names,
            ["/dev/ttyUSB2", "/dev/ttyUSB10", "COM1", "COM9", "COM10"]
        );
    }

    #[test]
    fn usb_ids_print_as_lsusb_does() {
        let mut p = PortInfo::bare("COM3".into());
        assert_eq!(p.usb_id(), None);
        p.vendor_id = Some("2341".into());
        p.product_id = Some("805a".into());
        assert_eq!(p.usb_id().as_deref(), Some("2341:805a"));
        let json = serde_json::to_value(&p).unwrap();
        assert_eq!(json["vendor_id"], "2341");
        assert_eq!(json["path"], "COM3");
    }
}
