//! macOS and Windows: the ports the OS enumerates (IOKit; SetupAPI and the registry), through
//! the `serialport` crate, with the USB ids and strings it reports.

use std::path::PathBuf;

use serialport::{SerialPortInfo, SerialPortType};

use super::PortInfo;

pub(super) fn list() -> Vec<PortInfo> {
    let found = serialport::available_ports().unwrap_or_default();
    let names: Vec<String> = found.iter().map(|p| p.port_name.clone()).collect();
    found
        .into_iter()
        .filter(|p| !is_tty_twin(&p.port_name, &names))
        .map(port_info)
        .collect()
}

/// macOS lists every port twice, as `/dev/tty.X` (blocks until carrier) and `/dev/cu.X`
/// (the one to record from): the `tty` twin of a listed `cu` port is left out.
fn is_tty_twin(name: &str, names: &[String]) -> bool {
    name.strip_prefix("/dev/tty.")
        .is_some_and(|rest| names.iter().any(|n| *n == format!("/dev/cu.{rest}")))
}

fn port_info(p: SerialPortInfo) -> PortInfo {
    let mut info = PortInfo::bare(PathBuf::from(p.port_name));
    if let SerialPortType::UsbPort(usb) = p.port_type {
        let words: Vec<String> = [usb.manufacturer, usb.product]
            .into_iter()
            .flatten()
            .filter(|s| !s.trim().is_empty())
            .collect();
        info.description = (!words.is_empty()).then(|| words.join(" "));
        info.vendor_id = Some(hex_id(usb.vid));
        info.product_id = Some(hex_id(usb.pid));
        info.serial_number = usb.serial_number.filter(|s| !s.trim().is_empty());
    }
    info
}

/// A USB id as four lower-case hex digits, as `lsusb` and sysfs print them.
fn hex_id(id: u16) -> String {
    format!("{id:04x}")
}
