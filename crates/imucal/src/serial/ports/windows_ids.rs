//! The Windows backend's text work that needs no Windows to state or test: device instance
//! ids read for a USB device's vendor and product ids and serial number, UTF-16 strings from
//! SetupAPI and the registry, and the friendly and manufacturer names made fit to print.
//!
//! A device instance id is `enumerator\device\instance`:
//!
//! * `USB\VID_2341&PID_0043\85736323838351F0A0A1`: a USB device (an Arduino Uno); the
//!   instance part is its serial number;
//! * `USB\VID_1A86&PID_7523\5&2B1C9C6A&0&2`: a device without a serial number (a CH340): the
//!   Plug and Play manager made the instance part up, and such made-up parts contain `&`;
//! * `USB\VID_1D50&PID_6018&MI_02\6&A694CA9&0&0002`: interface 2 of a composite device; the
//!   serial number is in the id of its parent, the device (`USB\VID_1D50&PID_6018\85A12F01`);
//! * `FTDIBUS\VID_0403+PID_6001+A702TB52A\0000`: FTDI's bus driver puts the serial number
//!   after the product id and numbers the ports in the instance part;
//! * `ACPI\PNP0501\1`: a UART on the mainboard, no USB ids.

use super::info::hex_id;

/// What instance ids tell of a USB serial device.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct UsbIds {
    /// The vendor id, four lower-case hex digits (`2341`).
    pub vendor_id: String,
    /// The product id, four lower-case hex digits (`0043`).
    pub product_id: String,
    /// The serial number, when the device has one.
    pub serial_number: Option<String>,
}

/// One instance id taken apart.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Parsed<'a> {
    vendor_id: u16,
    product_id: u16,
    /// `MI_xx`: one interface of a composite device.
    interface: Option<u16>,
    serial_number: Option<&'a str>,
}

/// The USB ids of the device with instance id `own`; `parent` is the instance id of its
/// parent device, where a composite device's interface (or a bus driver's port) finds the
/// serial number. `None` for a device that is not USB.
pub(super) fn usb_ids(own: &str, parent: Option<&str>) -> Option<UsbIds> {
    let me = parse(own)?;
    let serial = me.serial_number.or_else(|| {
        let p = parse(parent?)?;
        (p.vendor_id == me.vendor_id && p.product_id == me.product_id && p.interface.is_none())
            .then_some(p.serial_number)
            .flatten()
    });
    Some(UsbIds {
        vendor_id: hex_id(me.vendor_id),
        product_id: hex_id(me.product_id),
        serial_number: serial.map(str::to_string),
    })
}

fn parse(id: &str) -> Option<Parsed<'_>> {
    let mut parts = id.splitn(3, '\\');
    let enumerator = parts.next()?;
    let device = parts.next()?;
    let instance = parts.next();
    let (mut vendor, mut product, mut interface, mut token_serial) = (None, None, None, None);
    for token in device.split(['&', '+']) {
        if let Some(v) = strip_prefix_ignore_case(token, "VID_") {
            vendor = Some(hex(v, 4)?);
        } else if let Some(p) = strip_prefix_ignore_case(token, "PID_") {
            product = Some(hex(p, 4)?);
        } else if let Some(i) = strip_prefix_ignore_case(token, "MI_") {
            interface = Some(hex(i, 2)?);
        } else if strip_prefix_ignore_case(token, "REV_").is_none()
            && vendor.is_some()
            && product.is_some()
            && !token.is_empty()
        {
            // FTDIBUS\VID_0403+PID_6001+A702TB52A: the serial number follows the ids.
            token_serial = Some(token);
        }
    }
    let serial_number = token_serial.or_else(|| {
        // Only a USB device's own instance part is its serial number: an interface's is made
        // up, and other bus drivers number their ports there.
        let s = instance?;
        (interface.is_none() && enumerator.eq_ignore_ascii_case("USB") && is_serial_number(s))
            .then_some(s)
    });
    Some(Parsed {
        vendor_id: vendor?,
        product_id: product?,
        interface,
        serial_number,
    })
}

/// Whether an instance part is a device's serial number rather than one the Plug and Play
/// manager made up (those contain `&`).
fn is_serial_number(s: &str) -> bool {
    !s.is_empty() && !s.contains(['&', '\\'])
}

fn strip_prefix_ignore_case<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    let head = s.get(..prefix.len())?;
    head.eq_ignore_ascii_case(prefix)
        .then(|| &s[prefix.len()..])
}

/// A number written in exactly `digits` hex digits (`2341` for an id, `02` for an
/// interface).
fn hex(s: &str, digits: usize) -> Option<u16> {
    (s.len() == digits && digits <= 4 && s.bytes().all(|b| b.is_ascii_hexdigit()))
        .then(|| u16::from_str_radix(s, 16).ok())
        .flatten()
}

/// `s` as UTF-16 with a terminating NUL, for the `W` functions.
pub(super) fn wide(s: &str) -> Vec<u16> {
    s.encode_utf16().chain([0]).collect()
}

/// The text in a UTF-16 buffer up to its first NUL (or its end), unpaired surrogates
/// replaced by U+FFFD.
pub(super) fn from_wide(buf: &[u16]) -> String {
    let end = buf.iter().position(|&c| c == 0).unwrap_or(buf.len());
    String::from_utf16_lossy(&buf[..end])
}

/// A string value as the registry or SetupAPI returned it: `bytes` bytes (the terminating
/// NUL counted or not) written into `buf`. `None` when the length cannot be right (odd, or
/// longer than the buffer) or the text is blank.
pub(super) fn registry_text(buf: &[u16], bytes: u32) -> Option<String> {
    let bytes = usize::try_from(bytes).ok()?;
    if bytes % 2 != 0 || bytes / 2 > buf.len() {
        return None;
    }
    let text = from_wide(&buf[..bytes / 2]);
    let text = text.trim();
    (!text.is_empty()).then(|| text.to_string())
}

/// A friendly name without the port name it ends with, which is printed beside it anyway:
/// `USB Serial Device (COM3)` gives `USB Serial Device`.
pub(super) fn without_port<'a>(friendly: &'a str, port: &str) -> &'a str {
    friendly
        .trim_end()
        .strip_suffix(')')
        .and_then(|s| {
            let (name, inside) = s.rsplit_once('(')?;
            inside.eq_ignore_ascii_case(port).then_some(name.trim_end())
        })
        .unwrap_or(friendly.trim())
}

/// The manufacturer name without the INF file reference SetupAPI may leave in front:
/// `FTDI5.inf,%ftdi%;FTDI` gives `FTDI`.
pub(super) fn manufacturer(mfg: &str) -> &str {
    mfg.rsplit(';').next().unwrap_or(mfg).trim()
}

/// Whether a device's `PortName` is a serial port (`COM3`, or a name a driver chose), not a
/// parallel port (`LPT1`), which the "Ports" class also holds.
pub(super) fn is_serial_port_name(name: &str) -> bool {
    !name.is_empty() && strip_prefix_ignore_case(name, "LPT").is_none()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ids(vendor: &str, product: &str, serial: Option<&str>) -> Option<UsbIds> {
        Some(UsbIds {
            vendor_id: vendor.into(),
            product_id: product.into(),
            serial_number: serial.map(str::to_string),
        })
    }

    #[test]
    fn a_usb_device_id_gives_its_ids_and_serial_number() {
        assert_eq!(
            usb_ids(r"USB\VID_2341&PID_0043\85736323838351F0A0A1", None),
            ids("2341", "0043", Some("85736323838351F0A0A1"))
        );
        assert_eq!(
            usb_ids(r"USB\VID_F055&PID_9802\385435603432", None),
            ids("f055", "9802", Some("385435603432"))
        );
        // Serial numbers with punctuation (ESP32-S3: its MAC address).
        assert_eq!(
            usb_ids(r"USB\VID_303A&PID_1001\B4:3A:45:B0:08:24", None),
            ids("303a", "1001", Some("B4:3A:45:B0:08:24"))
        );
        // Lower-case ids are read the same.
        assert_eq!(
            usb_ids(r"usb\vid_10c4&pid_ea60\0001", None),
            ids("10c4", "ea60", Some("0001"))
        );
    }

    #[test]
    fn a_made_up_instance_part_is_no_serial_number() {
        assert_eq!(
            usb_ids(r"USB\VID_1A86&PID_7523\5&2B1C9C6A&0&2", None),
            ids("1a86", "7523", None)
        );
        // Nor does its parent (a hub port) lend one.
        assert_eq!(
            usb_ids(
                r"USB\VID_1A86&PID_7523\5&2B1C9C6A&0&2",
                Some(r"USB\ROOT_HUB30\4&1D1F1D5&0&0")
            ),
            ids("1a86", "7523", None)
        );
    }

    #[test]
    fn an_interface_takes_the_serial_number_of_its_device() {
        let parent = r"USB\VID_1D50&PID_6018\85A12F01";
        for own in [
            r"USB\VID_1D50&PID_6018&MI_00\6&A694CA9&0&0000",
            r"USB\VID_1D50&PID_6018&MI_02\6&A694CA9&0&0002",
        ] {
            assert_eq!(
                usb_ids(own, Some(parent)),
                ids("1d50", "6018", Some("85A12F01"))
            );
            assert_eq!(usb_ids(own, None), ids("1d50", "6018", None));
        }
        // A parent that is another device lends nothing.
        assert_eq!(
            usb_ids(
                r"USB\VID_1D50&PID_6018&MI_02\6&A694CA9&0&0002",
                Some(r"USB\VID_0424&PID_2514\5&1B5B2B7&0&3")
            ),
            ids("1d50", "6018", None)
        );
        // An interface's own instance part is never its serial number, even without `&`.
        assert_eq!(
            usb_ids(r"USB\VID_2E8A&PID_000A&MI_00\0000", None),
            ids("2e8a", "000a", None)
        );
    }

    #[test]
    fn ftdi_bus_ids_carry_the_serial_number_after_the_product() {
        assert_eq!(
            usb_ids(
                r"FTDIBUS\VID_0403+PID_6001+A702TB52A\0000",
                Some(r"USB\VID_0403&PID_6001\A702TB52A")
            ),
            ids("0403", "6001", Some("A702TB52A"))
        );
        // Its port number is not a serial number; without the token the parent has it.
        assert_eq!(
            usb_ids(
                r"FTDIBUS\VID_0403+PID_6010\0000",
                Some(r"USB\VID_0403&PID_6010\FT4ZPGKB")
            ),
            ids("0403", "6010", Some("FT4ZPGKB"))
        );
        assert_eq!(
            usb_ids(r"FTDIBUS\VID_0403+PID_6010\0000", None),
            ids("0403", "6010", None)
        );
    }

    #[test]
    fn ids_that_are_not_usb_give_nothing() {
        for id in [
            r"ACPI\PNP0501\1",
            r"BTHENUM\{00001101-0000-1000-8000-00805F9B34FB}_LOCALMFG&0002\7&2A3B&0&0",
            r"ROOT\PORTS\0000",
            r"USB\VID_1234",
            r"USB\PID_1234",
            r"USB\VID_12&PID_5678\X",
            r"USB\VID_12345&PID_5678\X",
            r"USB\VID_12G4&PID_5678\X",
            r"USB\VID_1234&PID_5678&MI_1\X",
            "",
            r"\\",
            "USB",
        ] {
            assert_eq!(usb_ids(id, None), None, "{id}");
        }
        // Revision tokens (hardware ids carry them) are not serial numbers.
        assert_eq!(
            usb_ids(r"USB\VID_2341&PID_0043&REV_0001", None),
            ids("2341", "0043", None)
        );
    }

    #[test]
    fn utf16_text_round_trips_and_stops_at_the_nul() {
        let w = wide("COM3 – µ");
        assert_eq!(*w.last().unwrap(), 0);
        assert_eq!(from_wide(&w), "COM3 – µ");
        let mut buf = [0u16; 16];
        buf[..4].copy_from_slice(&wide("COM")[..4]);
        buf[5] = u16::from(b'X');
        assert_eq!(from_wide(&buf), "COM");
        assert_eq!(from_wide(&wide("ab")[..2]), "ab", "no NUL: up to the end");
        // An unpaired surrogate does not fail the whole name.
        assert_eq!(from_wide(&[0x41, 0xD800, 0x42]), "A\u{FFFD}B");
    }

    #[test]
    fn registry_strings_are_checked_against_their_length() {
        let mut buf = [0u16; 8];
        buf[..5].copy_from_slice(&wide("COM7"));
        assert_eq!(
            registry_text(&buf, 10).as_deref(),
            Some("COM7"),
            "NUL counted"
        );
        assert_eq!(
            registry_text(&buf, 8).as_deref(),
            Some("COM7"),
            "NUL not counted"
        );
        assert_eq!(registry_text(&buf, 4).as_deref(), Some("CO"));
        assert_eq!(registry_text(&buf, 9), None, "odd byte count");
        assert_eq!(registry_text(&buf, 18), None, "beyond the buffer");
        assert_eq!(registry_text(&buf, 0), None);
        assert_eq!(registry_text(&wide("  "), 6), None, "blank");
    }

    #[test]
    fn friendly_names_lose_their_port_and_manufacturers_their_inf() {
        assert_eq!(
            without_port("USB Serial Device (COM3)", "COM3"),
            "USB Serial Device"
        );
        assert_eq!(without_port("Arduino Uno (COM12) ", "com12"), "Arduino Uno");
        // Another port's name, or brackets that are part of the name, stay.
        assert_eq!(
            without_port("USB Serial Device (COM3)", "COM4"),
            "USB Serial Device (COM3)"
        );
        assert_eq!(
            without_port("Silicon Labs CP210x (UART Bridge)", "COM5"),
            "Silicon Labs CP210x (UART Bridge)"
        );
        assert_eq!(without_port("COM3", "COM3"), "COM3");
        assert_eq!(manufacturer("FTDI5.inf,%ftdi%;FTDI"), "FTDI");
        assert_eq!(manufacturer("Microsoft"), "Microsoft");
        assert_eq!(manufacturer("wch.cn "), "wch.cn");
    }

    #[test]
    fn parallel_ports_are_not_serial_ports() {
        assert!(is_serial_port_name("COM3"));
        assert!(is_serial_port_name("CNCA0"));
        assert!(!is_serial_port_name("LPT1"));
        assert!(!is_serial_port_name("lpt2"));
        assert!(!is_serial_port_name(""));
    }
}
