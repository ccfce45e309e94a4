//! Listing the serial ports of this machine, with what the OS knows of each: one
//! [`PortInfo`] list over a backend per operating system.
//!
//! * Linux ([`linux`](self) backend, no libudev): sysfs `class/tty` entries with a device
//!   behind them, their driver, and the USB vendor/product ids and strings found above the
//!   device; stable `/dev/serial/by-id` names matched by target;
//! * macOS ([`macos`](self) backend, IOKit and CoreFoundation called directly): the
//!   `IOSerialBSDClient` services' device nodes (`/dev/cu.*`; the `/dev/tty.*` twin of a `cu`
//!   port is left out), with the USB device's ids, serial number and vendor and product
//!   strings;
//! * Windows ([`windows`](self) backend, SetupAPI and the registry): the COM ports of the
//!   "Ports" and "Modem" device classes and of the COM port device interface, with the USB
//!   vendor/product ids and serial number read from the device instance id (the parent's for
//!   one function of a composite device), the friendly name, manufacturer and driver service;
//!   then any port of the registry's `HARDWARE\DEVICEMAP\SERIALCOMM` map not already listed.
//!
//! What can be stated without the OS (reading instance ids, UTF-16 text, the `cu`/`tty` twin
//! rule) lives in plain functions that are tested on every platform.

mod info;
#[cfg(not(any(target_os = "macos", windows)))]
mod linux;
#[cfg(target_os = "macos")]
mod macos;
#[cfg(any(target_os = "macos", test))]
mod macos_names;
#[cfg(windows)]
mod windows;
#[cfg(any(windows, test))]
mod windows_ids;

#[cfg(not(any(target_os = "macos", windows)))]
use linux as backend;
#[cfg(target_os = "macos")]
use macos as backend;
#[cfg(windows)]
use windows as backend;

pub use info::PortInfo;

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
    use super::info::hex_id;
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

    #[test]
    fn descriptions_join_what_is_there() {
        let mut p = PortInfo::bare("COM3".into());
        p.describe(Some("Arduino LLC"), Some(" Nano 33 IoT\n"));
        assert_eq!(p.description.as_deref(), Some("Arduino LLC Nano 33 IoT"));
        p.describe(Some("  "), Some("USB Serial Device"));
        assert_eq!(p.description.as_deref(), Some("USB Serial Device"));
        p.describe(None, Some(""));
        assert_eq!(p.description, None);
    }

    #[test]
    fn hex_ids_have_four_lower_case_digits() {
        assert_eq!(hex_id(0x2341), "2341");
        assert_eq!(hex_id(0xF055), "f055");
        assert_eq!(hex_id(0x3), "0003");
    }
}
