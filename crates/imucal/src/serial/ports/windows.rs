//! Windows: the COM ports SetupAPI knows, then those only the registry's SERIALCOMM map
//! names.
//!
//! Three device sets are read, each for the devices present: the "Ports (COM & LPT)" class,
//! the "Modem" class (a modem's port is a COM port too) and every device with the COM port
//! device interface (drivers that put their ports in a class of their own). A device's port
//! name is the `PortName` value of its hardware key; devices Windows reports with a problem
//! (disabled, driver failed) and parallel ports are left out. The USB ids and serial number
//! come from the device instance id ([`windows_ids`](super::windows_ids)), the description
//! from the manufacturer and the friendly name, the driver from the device's service. Last,
//! `HKLM\HARDWARE\DEVICEMAP\SERIALCOMM` lists every port a serial driver made, including those
//! of drivers without Plug and Play; its ports not yet listed are added by name.

use std::ptr;

use windows_sys::core::GUID;
use windows_sys::Win32::Devices::DeviceAndDriverInstallation::{
    CM_Get_DevNode_Status, CM_Get_Device_IDW, CM_Get_Parent, SetupDiDestroyDeviceInfoList,
    SetupDiEnumDeviceInfo, SetupDiGetClassDevsW, SetupDiGetDeviceInstanceIdW,
    SetupDiGetDeviceRegistryPropertyW, SetupDiOpenDevRegKey, CR_SUCCESS, DICS_FLAG_GLOBAL,
    DIGCF_DEVICEINTERFACE, DIGCF_PRESENT, DIREG_DEV, DN_HAS_PROBLEM, GUID_DEVCLASS_MODEM,
    GUID_DEVCLASS_PORTS, HDEVINFO, SETUP_DI_REGISTRY_PROPERTY, SPDRP_FRIENDLYNAME, SPDRP_MFG,
    SPDRP_SERVICE, SP_DEVINFO_DATA,
};
use windows_sys::Win32::Foundation::{ERROR_MORE_DATA, ERROR_SUCCESS, INVALID_HANDLE_VALUE};
use windows_sys::Win32::System::Ioctl::GUID_DEVINTERFACE_COMPORT;
use windows_sys::Win32::System::Registry::{
    RegCloseKey, RegEnumValueW, RegOpenKeyExW, RegQueryValueExW, HKEY, HKEY_LOCAL_MACHINE,
    KEY_READ, REG_SZ,
};

use super::info::PortInfo;
use super::windows_ids::{
    from_wide, is_serial_port_name, manufacturer, registry_text, usb_ids, wide, without_port,
};

/// UTF-16 units for a name, a registry string or a device property: device instance ids
/// are at most 200 (`MAX_DEVICE_ID_LEN`), port and friendly names far shorter. A longer
/// value is left out, not cut.
const TEXT_UNITS: usize = 512;

/// At most this many devices per set and values in SERIALCOMM are read (bounded time).
const MAX_ENTRIES: u32 = 4096;

pub(super) fn list() -> Vec<PortInfo> {
    let mut ports: Vec<PortInfo> = Vec::new();
    let sets = [
        (&GUID_DEVCLASS_PORTS, DIGCF_PRESENT),
        (&GUID_DEVCLASS_MODEM, DIGCF_PRESENT),
        (
            &GUID_DEVINTERFACE_COMPORT,
            DIGCF_PRESENT | DIGCF_DEVICEINTERFACE,
        ),
    ];
    for (guid, flags) in sets {
        let Some(set) = DeviceSet::open(guid, flags) else {
            continue;
        };
        for device in set.devices() {
            if let Some(port) = device.port() {
                if !listed(&ports, &port.path.to_string_lossy()) {
                    ports.push(port);
                }
            }
        }
    }
    for name in serialcomm_ports() {
        if !listed(&ports, &name) {
            ports.push(PortInfo::bare(name.into()));
        }
    }
    ports
}

fn listed(ports: &[PortInfo], name: &str) -> bool {
    ports
        .iter()
        .any(|p| p.path.to_string_lossy().eq_ignore_ascii_case(name))
}

/// A SetupAPI device information set, destroyed on drop.
struct DeviceSet(HDEVINFO);

impl DeviceSet {
    fn open(guid: &GUID, flags: u32) -> Option<DeviceSet> {
        // SAFETY: guid points to a GUID; no enumerator filter and no window are given.
        let set = unsafe { SetupDiGetClassDevsW(guid, ptr::null(), ptr::null_mut(), flags) };
        (set != INVALID_HANDLE_VALUE as HDEVINFO).then_some(DeviceSet(set))
    }

    fn devices(&self) -> impl Iterator<Item = Device<'_>> {
        (0..MAX_ENTRIES).map_while(move |index| {
            let mut data = SP_DEVINFO_DATA {
                cbSize: size_of::<SP_DEVINFO_DATA>() as u32,
                ..Default::default()
            };
            // SAFETY: the set is open; data is an SP_DEVINFO_DATA with its size set. The call
            // fails (ERROR_NO_MORE_ITEMS) past the last device.
            let found = unsafe { SetupDiEnumDeviceInfo(self.0, index, &mut data) } != 0;
            found.then_some(Device { set: self, data })
        })
    }
}

impl Drop for DeviceSet {
    fn drop(&mut self) {
        // SAFETY: the set came from SetupDiGetClassDevsW and is destroyed once.
        unsafe { SetupDiDestroyDeviceInfoList(self.0) };
    }
}

/// One device of a set.
struct Device<'a> {
    set: &'a DeviceSet,
    data: SP_DEVINFO_DATA,
}

impl Device<'_> {
    /// The device as a port, or `None` if it has no serial port name or Windows reports a
    /// problem with it.
    fn port(&self) -> Option<PortInfo> {
        if self.has_problem() {
            return None;
        }
        let name = self.port_name().filter(|n| is_serial_port_name(n))?;
        let mut port = PortInfo::bare(name.clone().into());
        port.driver = self.property(SPDRP_SERVICE);
        let friendly = self.property(SPDRP_FRIENDLYNAME);
        let product = friendly.as_deref().map(|f| without_port(f, &name));
        let usb = self
            .instance_id()
            .and_then(|id| usb_ids(&id, self.parent_instance_id().as_deref()));
        match usb {
            Some(usb) => {
                let mfg = self.property(SPDRP_MFG);
                port.describe(mfg.as_deref().map(manufacturer), product);
                port.vendor_id = Some(usb.vendor_id);
                port.product_id = Some(usb.product_id);
                port.serial_number = usb.serial_number;
            }
            None => port.describe(None, product),
        }
        Some(port)
    }

    fn has_problem(&self) -> bool {
        let (mut status, mut problem) = (0u32, 0u32);
        // SAFETY: both outputs are valid u32s; DevInst came from SetupDiEnumDeviceInfo.
        let r = unsafe { CM_Get_DevNode_Status(&mut status, &mut problem, self.data.DevInst, 0) };
        r == CR_SUCCESS && status & DN_HAS_PROBLEM != 0
    }

    /// The `PortName` value of the device's hardware key (`COM3`).
    fn port_name(&self) -> Option<String> {
        // SAFETY: set and data are valid; the key is only read and is closed by Key's drop.
        let key = unsafe {
            SetupDiOpenDevRegKey(
                self.set.0,
                &self.data,
                DICS_FLAG_GLOBAL,
                0,
                DIREG_DEV,
                KEY_READ,
            )
        };
        if std::ptr::eq(key, INVALID_HANDLE_VALUE) || key.is_null() {
            return None;
        }
        let key = Key(key);
        let value = wide("PortName");
        let mut buf = [0u16; TEXT_UNITS];
        let mut bytes = (buf.len() * 2) as u32;
        let mut kind = 0u32;
        // SAFETY: the key is open, value is NUL-terminated, buf holds `bytes` bytes.
        let r = unsafe {
            RegQueryValueExW(
                key.0,
                value.as_ptr(),
                ptr::null(),
                &mut kind,
                buf.as_mut_ptr().cast(),
                &mut bytes,
            )
        };
        (r == ERROR_SUCCESS && kind == REG_SZ)
            .then(|| registry_text(&buf, bytes))
            .flatten()
    }

    /// A string property (`SPDRP_*`) of the device.
    fn property(&self, property: SETUP_DI_REGISTRY_PROPERTY) -> Option<String> {
        let mut buf = [0u16; TEXT_UNITS];
        let bytes = (buf.len() * 2) as u32;
        let mut kind = 0u32;
        // SAFETY: set and data are valid; buf holds the byte count given. The call fails
        // when the value and its NUL do not fit, so a success is NUL-terminated.
        let ok = unsafe {
            SetupDiGetDeviceRegistryPropertyW(
                self.set.0,
                &self.data,
                property,
                &mut kind,
                buf.as_mut_ptr().cast(),
                bytes,
                ptr::null_mut(),
            )
        } != 0;
        (ok && kind == REG_SZ)
            .then(|| registry_text(&buf, bytes))
            .flatten()
    }

    /// The device instance id (`USB\VID_2341&PID_0043\85736323838351F0A0A1`).
    fn instance_id(&self) -> Option<String> {
        let mut buf = [0u16; TEXT_UNITS];
        // SAFETY: set and data are valid; buf holds the number of units given.
        let ok = unsafe {
            SetupDiGetDeviceInstanceIdW(
                self.set.0,
                &self.data,
                buf.as_mut_ptr(),
                buf.len() as u32,
                ptr::null_mut(),
            )
        } != 0;
        ok.then(|| from_wide(&buf)).filter(|s| !s.is_empty())
    }

    /// The instance id of the device's parent: the USB device of an interface, or of a bus
    /// driver's port.
    fn parent_instance_id(&self) -> Option<String> {
        let mut parent = 0u32;
        // SAFETY: parent is a valid output; DevInst came from SetupDiEnumDeviceInfo.
        if unsafe { CM_Get_Parent(&mut parent, self.data.DevInst, 0) } != CR_SUCCESS {
            return None;
        }
        let mut buf = [0u16; TEXT_UNITS];
        // SAFETY: buf holds the number of units given, one left for the NUL.
        let r = unsafe { CM_Get_Device_IDW(parent, buf.as_mut_ptr(), buf.len() as u32 - 1, 0) };
        (r == CR_SUCCESS)
            .then(|| from_wide(&buf))
            .filter(|s| !s.is_empty())
    }
}

/// An open registry key, closed on drop.
struct Key(HKEY);

impl Drop for Key {
    fn drop(&mut self) {
        // SAFETY: the key was opened by us and is closed once.
        unsafe { RegCloseKey(self.0) };
    }
}

/// The port names under `HKLM\HARDWARE\DEVICEMAP\SERIALCOMM` (value data, e.g. `COM1`).
fn serialcomm_ports() -> Vec<String> {
    let path = wide(r"HARDWARE\DEVICEMAP\SERIALCOMM");
    let mut key: HKEY = ptr::null_mut();
    // SAFETY: path is NUL-terminated; key receives the opened key.
    if unsafe { RegOpenKeyExW(HKEY_LOCAL_MACHINE, path.as_ptr(), 0, KEY_READ, &mut key) }
        != ERROR_SUCCESS
    {
        return Vec::new();
    }
    let key = Key(key);
    let mut names = Vec::new();
    for index in 0..MAX_ENTRIES {
        let mut value_name = [0u16; TEXT_UNITS];
        let mut value_units = value_name.len() as u32;
        let mut data = [0u16; TEXT_UNITS];
        let mut bytes = (data.len() * 2) as u32;
        let mut kind = 0u32;
        // SAFETY: the key is open; each buffer's size is given in the unit the call expects
        // (characters for the name, bytes for the data).
        let r = unsafe {
            RegEnumValueW(
                key.0,
                index,
                value_name.as_mut_ptr(),
                &mut value_units,
                ptr::null(),
                &mut kind,
                data.as_mut_ptr().cast(),
                &mut bytes,
            )
        };
        match r {
            ERROR_SUCCESS if kind == REG_SZ => names.extend(registry_text(&data, bytes)),
            // Not a string, or a name or value too long for a port: the next value.
            ERROR_SUCCESS | ERROR_MORE_DATA => {}
            // ERROR_NO_MORE_ITEMS past the last value, or a failure.
            _ => break,
        }
    }
    names
}
