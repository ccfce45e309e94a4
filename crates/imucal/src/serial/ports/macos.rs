//! macOS: the serial ports IOKit has, called directly (IOKit and CoreFoundation frameworks).
//!
//! Every `IOSerialBSDClient` service (the object a serial driver publishes for each port it
//! makes) names its two device nodes in `IOCalloutDevice` (`/dev/cu.usbmodem1101`) and
//! `IODialinDevice` (`/dev/tty.usbmodem1101`); the `tty` twin of a listed `cu` node is left
//! out ([`without_tty_twins`]). For a USB port, the service's ancestors in the IOService plane
//! lead to the USB device (`IOUSBHostDevice`, or `IOUSBDevice` on older systems), which has
//! `idVendor`, `idProduct` and the strings `USB Serial Number`, `USB Vendor Name` and `USB
//! Product Name` (newer systems also use `kUSBSerialNumberString`, `kUSBVendorString` and
//! `kUSBProductString`).
//!
//! The declarations follow IOKitLib.h and CoreFoundation's CFBase.h, CFString.h and
//! CFNumber.h (64-bit: `CFIndex` is `long`, `mach_port_t` is `unsigned int`, `Boolean` is
//! `unsigned char`). Every object this module gets from a `Create` or `Copy` function, or as
//! an IOKit object, is released by a guard's drop.

use std::ffi::{c_char, c_int, c_void, CStr};

use super::info::PortInfo;
use super::macos_names::{c_text, usb_id, without_tty_twins};

type CFTypeRef = *const c_void;
type CFStringRef = *const c_void;
type CFAllocatorRef = *const c_void;
type CFMutableDictionaryRef = *mut c_void;
type CFIndex = isize;
type CFTypeID = usize;
type CFStringEncoding = u32;
type CFNumberType = CFIndex;
type Boolean = u8;
type MachPort = u32;
type IoObject = MachPort;
type KernReturn = c_int;
type IoOptionBits = u32;
/// `boolean_t`: `int` on arm64, `unsigned int` on x86_64; either is a 32-bit value, 0 or 1.
#[cfg(target_arch = "aarch64")]
type BooleanT = c_int;
#[cfg(not(target_arch = "aarch64"))]
type BooleanT = std::ffi::c_uint;

const KERN_SUCCESS: KernReturn = 0;
/// `kIOMainPortDefault` (`kIOMasterPortDefault` before macOS 12) is `MACH_PORT_NULL`.
const MAIN_PORT_DEFAULT: MachPort = 0;
const K_CF_STRING_ENCODING_UTF8: CFStringEncoding = 0x0800_0100;
const K_CF_NUMBER_SINT64_TYPE: CFNumberType = 4;

/// How far above a serial service the USB device may be (it is 2 or 3 levels up).
const MAX_DEPTH: usize = 16;
/// At most this many serial services are read (bounded time).
const MAX_SERVICES: usize = 4096;
/// Longest property string read, in bytes.
const MAX_TEXT: CFIndex = 4096;

#[link(name = "CoreFoundation", kind = "framework")]
extern "C" {
    fn CFRelease(cf: CFTypeRef);
    fn CFGetTypeID(cf: CFTypeRef) -> CFTypeID;
    fn CFStringGetTypeID() -> CFTypeID;
    fn CFNumberGetTypeID() -> CFTypeID;
    fn CFStringCreateWithCString(
        alloc: CFAllocatorRef,
        c_str: *const c_char,
        encoding: CFStringEncoding,
    ) -> CFStringRef;
    fn CFStringGetLength(the_string: CFStringRef) -> CFIndex;
    fn CFStringGetMaximumSizeForEncoding(length: CFIndex, encoding: CFStringEncoding) -> CFIndex;
    fn CFStringGetCString(
        the_string: CFStringRef,
        buffer: *mut c_char,
        buffer_size: CFIndex,
        encoding: CFStringEncoding,
    ) -> Boolean;
    fn CFNumberGetValue(
        number: CFTypeRef,
        the_type: CFNumberType,
        value_ptr: *mut c_void,
    ) -> Boolean;
}

#[link(name = "IOKit", kind = "framework")]
extern "C" {
    fn IOServiceMatching(name: *const c_char) -> CFMutableDictionaryRef;
    fn IOServiceGetMatchingServices(
        main_port: MachPort,
        matching: CFMutableDictionaryRef,
        existing: *mut IoObject,
    ) -> KernReturn;
    fn IOIteratorNext(iterator: IoObject) -> IoObject;
    fn IOObjectRelease(object: IoObject) -> KernReturn;
    fn IOObjectConformsTo(object: IoObject, class_name: *const c_char) -> BooleanT;
    fn IORegistryEntryGetParentEntry(
        entry: IoObject,
        plane: *const c_char,
        parent: *mut IoObject,
    ) -> KernReturn;
    fn IORegistryEntryCreateCFProperty(
        entry: IoObject,
        key: CFStringRef,
        allocator: CFAllocatorRef,
        options: IoOptionBits,
    ) -> CFTypeRef;
}

/// An IOKit object we hold a reference to, released on drop.
struct Io(IoObject);

impl Drop for Io {
    fn drop(&mut self) {
        if self.0 != 0 {
            // SAFETY: we hold one reference to the object and give it back once.
            unsafe { IOObjectRelease(self.0) };
        }
    }
}

/// A CoreFoundation object we own (from a `Create` function), released on drop.
struct Cf(CFTypeRef);

impl Drop for Cf {
    fn drop(&mut self) {
        // SAFETY: a Cf is only made from a non-null owned reference, released once.
        unsafe { CFRelease(self.0) };
    }
}

impl Cf {
    fn owned(r: CFTypeRef) -> Option<Cf> {
        (!r.is_null()).then_some(Cf(r))
    }
}

/// One port as IOKit describes it.
struct Found {
    callout: Option<String>,
    dialin: Option<String>,
    usb: Option<Usb>,
}

#[derive(Clone)]
struct Usb {
    vendor_id: Option<String>,
    product_id: Option<String>,
    serial_number: Option<String>,
    vendor: Option<String>,
    product: Option<String>,
}

pub(super) fn list() -> Vec<PortInfo> {
    let found = services();
    let names: Vec<String> = found
        .iter()
        .flat_map(|f| [f.callout.clone(), f.dialin.clone()])
        .flatten()
        .collect();
    without_tty_twins(&names)
        .into_iter()
        .map(|name| {
            let usb = found
                .iter()
                .find(|f| f.callout.as_deref() == Some(name) || f.dialin.as_deref() == Some(name))
                .and_then(|f| f.usb.clone());
            port_info(name, usb)
        })
        .collect()
}

fn port_info(name: &str, usb: Option<Usb>) -> PortInfo {
    let mut info = PortInfo::bare(name.into());
    if let Some(usb) = usb {
        info.describe(usb.vendor.as_deref(), usb.product.as_deref());
        info.vendor_id = usb.vendor_id;
        info.product_id = usb.product_id;
        info.serial_number = usb.serial_number;
    }
    info
}

/// Every serial service's device nodes and USB device.
fn services() -> Vec<Found> {
    let mut iterator: IoObject = 0;
    // SAFETY: the class name is a NUL-terminated C string; the dictionary returned (or
    // null) is consumed by IOServiceGetMatchingServices, which takes one reference.
    let r = unsafe {
        let matching = IOServiceMatching(c"IOSerialBSDClient".as_ptr());
        if matching.is_null() {
            return Vec::new();
        }
        IOServiceGetMatchingServices(MAIN_PORT_DEFAULT, matching, &mut iterator)
    };
    if r != KERN_SUCCESS {
        return Vec::new();
    }
    let iterator = Io(iterator);
    let mut out = Vec::new();
    while out.len() < MAX_SERVICES {
        // SAFETY: the iterator is valid; it returns 0 after the last object, and each
        // object it returns carries a reference that Io releases.
        let service = Io(unsafe { IOIteratorNext(iterator.0) });
        if service.0 == 0 {
            break;
        }
        out.push(Found {
            callout: string_property(&service, c"IOCalloutDevice"),
            dialin: string_property(&service, c"IODialinDevice"),
            usb: usb_device(&service).map(|d| Usb {
                vendor_id: number_property(&d, c"idVendor").and_then(usb_id),
                product_id: number_property(&d, c"idProduct").and_then(usb_id),
                serial_number: first_string(&d, [c"USB Serial Number", c"kUSBSerialNumberString"]),
                vendor: first_string(&d, [c"USB Vendor Name", c"kUSBVendorString"]),
                product: first_string(&d, [c"USB Product Name", c"kUSBProductString"]),
            }),
        });
    }
    out
}

/// The USB device above a serial service, if it is on USB.
fn usb_device(service: &Io) -> Option<Io> {
    let mut current: Option<Io> = None;
    for _ in 0..MAX_DEPTH {
        let entry = current.as_ref().unwrap_or(service).0;
        let mut parent: IoObject = 0;
        // SAFETY: entry is a valid registry entry and the plane name a C string; on success
        // parent carries a reference, which Io releases.
        let r = unsafe { IORegistryEntryGetParentEntry(entry, c"IOService".as_ptr(), &mut parent) };
        if r != KERN_SUCCESS || parent == 0 {
            return None;
        }
        let parent = Io(parent);
        // SAFETY: parent is a valid object, the class names C strings.
        let is_usb_device = unsafe {
            IOObjectConformsTo(parent.0, c"IOUSBHostDevice".as_ptr()) != 0
                || IOObjectConformsTo(parent.0, c"IOUSBDevice".as_ptr()) != 0
        };
        if is_usb_device {
            return Some(parent);
        }
        current = Some(parent);
    }
    None
}

/// A property of `entry`, owned by the caller.
fn property(entry: &Io, key: &CStr) -> Option<Cf> {
    // SAFETY: key is a C string in UTF-8; the CFString made from it is released by Cf.
    let key = Cf::owned(unsafe {
        CFStringCreateWithCString(std::ptr::null(), key.as_ptr(), K_CF_STRING_ENCODING_UTF8)
    })?;
    // SAFETY: entry is valid and key a CFString; the null allocator is the default one; the
    // value returned is ours to release (Cf).
    Cf::owned(unsafe { IORegistryEntryCreateCFProperty(entry.0, key.0, std::ptr::null(), 0) })
}

fn string_property(entry: &Io, key: &CStr) -> Option<String> {
    let value = property(entry, key)?;
    // SAFETY: value is a valid CF object.
    if unsafe { CFGetTypeID(value.0) != CFStringGetTypeID() } {
        return None;
    }
    // SAFETY: value is a CFString.
    let units = unsafe { CFStringGetLength(value.0) };
    // SAFETY: a pure computation on the length.
    let size = unsafe { CFStringGetMaximumSizeForEncoding(units, K_CF_STRING_ENCODING_UTF8) };
    if !(0..MAX_TEXT).contains(&size) {
        return None;
    }
    let size = size + 1;
    let mut buf = vec![0u8; size as usize];
    // SAFETY: buf holds `size` bytes, room for the UTF-8 text and its NUL.
    let ok = unsafe {
        CFStringGetCString(
            value.0,
            buf.as_mut_ptr().cast(),
            size,
            K_CF_STRING_ENCODING_UTF8,
        )
    } != 0;
    ok.then(|| c_text(&buf)).flatten()
}

fn first_string<const N: usize>(entry: &Io, keys: [&CStr; N]) -> Option<String> {
    keys.into_iter().find_map(|k| string_property(entry, k))
}

fn number_property(entry: &Io, key: &CStr) -> Option<i64> {
    let value = property(entry, key)?;
    // SAFETY: value is a valid CF object.
    if unsafe { CFGetTypeID(value.0) != CFNumberGetTypeID() } {
        return None;
    }
    let mut n: i64 = 0;
    // SAFETY: value is a CFNumber; n is an i64, the type asked for.
    let exact = unsafe {
        CFNumberGetValue(
            value.0,
            K_CF_NUMBER_SINT64_TYPE,
            std::ptr::from_mut(&mut n).cast(),
        )
    } != 0;
    exact.then_some(n)
}
