//! The macOS backend's rules that need no Mac to state or test: which of a port's two device
//! nodes is listed, and the text and numbers IOKit properties give.

use super::info::hex_id;

/// macOS makes two device nodes for every serial port: `/dev/tty.X` (opening it waits for
/// the carrier signal) and `/dev/cu.X` (the one to record from). Keeps every name but the
/// `tty` twin of a listed `cu` name, in order.
pub(super) fn without_tty_twins(names: &[String]) -> Vec<&str> {
    names
        .iter()
        .map(String::as_str)
        .filter(|name| {
            !name
                .strip_prefix("/dev/tty.")
                .is_some_and(|rest| names.iter().any(|n| *n == format!("/dev/cu.{rest}")))
        })
        .collect()
}

/// The text `CFStringGetCString` wrote into `buf` (UTF-8 up to its NUL), trimmed; `None`
/// when blank.
pub(super) fn c_text(buf: &[u8]) -> Option<String> {
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    let text = String::from_utf8_lossy(&buf[..end]);
    let text = text.trim();
    (!text.is_empty()).then(|| text.to_string())
}

/// A USB id from an `idVendor` / `idProduct` number, `None` outside 0..=0xffff.
pub(super) fn usb_id(n: i64) -> Option<String> {
    u16::try_from(n).ok().map(hex_id)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn the_tty_twin_of_a_cu_port_is_left_out() {
        let all = names(&[
            "/dev/cu.usbmodem1101",
            "/dev/tty.usbmodem1101",
            "/dev/cu.Bluetooth-Incoming-Port",
            "/dev/tty.Bluetooth-Incoming-Port",
            "/dev/tty.only-dialin",
            "/dev/tty.usbserial-A702TB52",
            "/dev/cu.usbserial-A702TB52A",
        ]);
        assert_eq!(
            without_tty_twins(&all),
            [
                "/dev/cu.usbmodem1101",
                "/dev/cu.Bluetooth-Incoming-Port",
                "/dev/tty.only-dialin",
                "/dev/tty.usbserial-A702TB52",
                "/dev/cu.usbserial-A702TB52A",
            ]
        );
        assert!(without_tty_twins(&[]).is_empty());
    }

    #[test]
    fn c_strings_end_at_their_nul() {
        assert_eq!(c_text(b"Arduino LLC\0junk").as_deref(), Some("Arduino LLC"));
        assert_eq!(c_text(b" Uno \0").as_deref(), Some("Uno"));
        assert_eq!(c_text("µC\0".as_bytes()).as_deref(), Some("µC"));
        assert_eq!(c_text(b"no nul").as_deref(), Some("no nul"));
        assert_eq!(c_text(b"\0"), None);
        assert_eq!(c_text(b"  \0"), None);
        assert_eq!(c_text(b""), None);
    }

    #[test]
    fn usb_ids_from_numbers() {
        assert_eq!(usb_id(0x2341).as_deref(), Some("2341"));
        assert_eq!(usb_id(0x0403).as_deref(), Some("0403"));
        assert_eq!(usb_id(0xffff).as_deref(), Some("ffff"));
        assert_eq!(usb_id(0x1_0000), None);
        assert_eq!(usb_id(-1), None);
    }
}
