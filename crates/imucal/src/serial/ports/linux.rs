//! Linux (and other Unix systems with a sysfs), without libudev: every `/sys/class/tty/*`
//! entry with a `device` link (a real device behind it), except the UARTs the kernel
//! registers for absent hardware (`type` 0). The driver is the name of the `device/driver`
//! link; the USB ids (`idVendor`, `idProduct`), `manufacturer`, `product` and `serial` come
//! from the USB device above the interface; stable `/dev/serial/by-id` names are matched by
//! target. Then any `/dev/ttyUSB*` / `/dev/ttyACM*` not already listed.

use std::path::{Path, PathBuf};

use super::info::PortInfo;

pub(super) fn list() -> Vec<PortInfo> {
    let mut ports = from_sysfs(Path::new("/sys/class/tty"), Path::new("/dev"));
    for prefix in ["ttyUSB", "ttyACM"] {
        for p in dev_glob(prefix) {
            if !ports.iter().any(|q| q.path == p) {
                ports.push(PortInfo::bare(p));
            }
        }
    }
    let by_id = by_id_links(Path::new("/dev/serial/by-id"));
    for port in &mut ports {
        let canon = std::fs::canonicalize(&port.path).unwrap_or_else(|_| port.path.clone());
        port.by_id = by_id
            .iter()
            .find(|(_, target)| *target == canon)
            .map(|(link, _)| link.clone());
    }
    ports
}

fn dev_glob(prefix: &str) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir("/dev") else {
        return Vec::new();
    };
    rd.flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .map(|e| e.path())
        .collect()
}

fn read_trim(p: &Path) -> Option<String> {
    let s = std::fs::read_to_string(p).ok()?;
    let s = s.trim();
    (!s.is_empty()).then(|| s.to_string())
}

/// Ports described by a sysfs `class/tty` directory; device nodes are named under `dev`.
fn from_sysfs(class: &Path, dev: &Path) -> Vec<PortInfo> {
    let Ok(rd) = std::fs::read_dir(class) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for entry in rd.flatten() {
        let dir = entry.path();
        let device = dir.join("device");
        let Ok(device_real) = std::fs::canonicalize(&device) else {
            continue;
        };
        if read_trim(&dir.join("type")).as_deref() == Some("0") {
            continue;
        }
        let driver = std::fs::read_link(device.join("driver"))
            .ok()
            .and_then(|l| l.file_name().map(|n| n.to_string_lossy().into_owned()));
        let mut port = PortInfo::bare(dev.join(entry.file_name()));
        port.driver = driver;
        // The USB device is the nearest directory above the interface with a vendor id.
        if let Some(usb) = device_real
            .ancestors()
            .take(4)
            .find(|d| d.join("idVendor").is_file())
        {
            port.describe(
                read_trim(&usb.join("manufacturer")).as_deref(),
                read_trim(&usb.join("product")).as_deref(),
            );
            port.vendor_id = read_trim(&usb.join("idVendor"));
            port.product_id = read_trim(&usb.join("idProduct"));
            port.serial_number = read_trim(&usb.join("serial"));
        }
        out.push(port);
    }
    out
}

fn by_id_links(dir: &Path) -> Vec<(PathBuf, PathBuf)> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    rd.flatten()
        .filter_map(|e| {
            let target = std::fs::canonicalize(e.path()).ok()?;
            Some((e.path(), target))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fake sysfs: a USB CDC port with strings, a UART without hardware (type 0), a
    /// virtual console (no device link).
    #[test]
    fn reads_a_fake_sysfs() {
        let root = std::env::temp_dir().join(format!("imucal-sysfs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let usb = root.join("devices/usb1/1-1");
        let intf = usb.join("1-1:1.0");
        let drivers = root.join("bus/usb/drivers/cdc_acm");
        std::fs::create_dir_all(&intf).unwrap();
        std::fs::create_dir_all(&drivers).unwrap();
        std::fs::write(usb.join("manufacturer"), "Arduino LLC\n").unwrap();
        std::fs::write(usb.join("product"), "Nano 33 IoT\n").unwrap();
        std::fs::write(usb.join("idVendor"), "2341\n").unwrap();
        std::fs::write(usb.join("idProduct"), "8057\n").unwrap();
        std::fs::write(usb.join("serial"), "A1B2C3\n").unwrap();
        std::os::unix::fs::symlink(&drivers, intf.join("driver")).unwrap();
        let uart = root.join("devices/platform/serial8250");
        std::fs::create_dir_all(&uart).unwrap();
        let class = root.join("class/tty");
        for name in ["ttyACM0", "ttyS3", "tty1"] {
            std::fs::create_dir_all(class.join(name)).unwrap();
        }
        std::os::unix::fs::symlink(&intf, class.join("ttyACM0/device")).unwrap();
        std::os::unix::fs::symlink(&uart, class.join("ttyS3/device")).unwrap();
        std::fs::write(class.join("ttyS3/type"), "0\n").unwrap();

        let ports = from_sysfs(&class, Path::new("/dev"));
        std::fs::remove_dir_all(&root).unwrap();
        assert_eq!(
            ports,
            [PortInfo {
                path: PathBuf::from("/dev/ttyACM0"),
                driver: Some("cdc_acm".into()),
                description: Some("Arduino LLC Nano 33 IoT".into()),
                vendor_id: Some("2341".into()),
                product_id: Some("8057".into()),
                serial_number: Some("A1B2C3".into()),
                by_id: None,
            }]
        );
    }

    #[test]
    fn by_id_links_resolve_to_their_device() {
        let root = std::env::temp_dir().join(format!("imucal-byid-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(root.join("by-id")).unwrap();
        std::fs::write(root.join("ttyACM7"), b"").unwrap();
        let link = root.join("by-id/usb-Arduino_Nano_33_IoT_1234-if00");
        std::os::unix::fs::symlink("../ttyACM7", &link).unwrap();
        let links = by_id_links(&root.join("by-id"));
        let target = std::fs::canonicalize(root.join("ttyACM7")).unwrap();
        std::fs::remove_dir_all(&root).unwrap();
        assert_eq!(links, [(link, target)]);
    }
}
