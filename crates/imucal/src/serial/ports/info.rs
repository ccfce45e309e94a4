//! What the port list's front (`ports/mod.rs`, [`list_ports`](super::list_ports)) and its
//! backends (`linux.rs`, `macos.rs`, `windows.rs`, and the OS-free `macos_names.rs` and
//! `windows_ids.rs`) share: the [`PortInfo`] of one port, and how a USB id is written.

use std::path::PathBuf;

use serde::Serialize;

/// One serial port.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct PortInfo {
    /// The name to pass to `--port`: `/dev/ttyACM0`, `/dev/cu.usbmodem1101`, `COM3`.
    pub path: PathBuf,
    /// The driver, when known: the kernel driver on Linux (`cdc_acm`, `ftdi_sio`, `cp210x`),
    /// the driver service on Windows (`usbser`, `FTSER2K`, `silabser`).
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
    pub(super) fn bare(path: PathBuf) -> PortInfo {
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

    /// Sets the description from the manufacturer and product strings (either may be
    /// missing or blank): `Arduino LLC` and `Nano 33 IoT` give `Arduino LLC Nano 33 IoT`.
    pub(super) fn describe(&mut self, manufacturer: Option<&str>, product: Option<&str>) {
        let words: Vec<&str> = [manufacturer, product]
            .into_iter()
            .flatten()
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect();
        self.description = (!words.is_empty()).then(|| words.join(" "));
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

/// A USB id as four lower-case hex digits, as `lsusb` and sysfs print them.
#[cfg(any(target_os = "macos", windows, test))]
pub(super) fn hex_id(id: u16) -> String {
    format!("{id:04x}")
}
