#!/usr/bin/env bash
# Smoke test of the Windows build under Wine: the lab, a CRLF log through inspect / fit /
# record --from, allan, Windows paths (drive letter, backslashes, \\?\), what `sim device` says
# on Windows, `ports` over devices made with SetupAPI and values added to SERIALCOMM, and,
# when a Linux imucal is given, `record --port COMn` from a COM port that Wine maps onto the
# pty of a Linux `imucal sim device`.
#
#   scripts/wine-smoke.sh target/x86_64-pc-windows-gnu/debug/imucal.exe [target/debug/imucal]
#
# Needs wine and x86_64-w64-mingw32-gcc (Debian's `wine` and `gcc-mingw-w64-x86-64`). Uses
# its own Wine prefix under a temporary directory,
# so nothing of the user's ~/.wine is touched. Exits non-zero on the first failed check.
set -euo pipefail

exe=$(realpath "$1")
linux_imucal=${2:+$(realpath "$2")}
work=$(mktemp -d "${TMPDIR:-/tmp}/imucal-wine.XXXXXX")
export WINEPREFIX="$work/prefix" WINEDEBUG=-all
trap 'wineserver -k 2>/dev/null || true; rm -rf "$work"' EXIT
cd "$work"

# Wine's Z: drive is the Unix root; give Windows paths with backslashes.
win() { printf 'Z:%s' "${1//\//\\}"; }
imucal() { wine "$exe" "$@"; }
check() { if ! grep -q -- "$1" "$2"; then echo "FAIL: '$1' not in $2:"; cat "$2"; exit 1; fi; }

echo "-- wineboot (a fresh prefix)"
# One wine server for the whole run, its output (an object dump on SIGINT) kept out of the log.
mkdir -p "$WINEPREFIX"
wineserver -p >/dev/null 2>&1
wineboot --init >/dev/null 2>&1 || true
# Rust's standard library gets its random numbers from ProcessPrng in bcryptprimitives.dll
# (Windows 10 and later); Wine before 9.0 has no such DLL, so the program would not load.
# Give such a Wine a one-function DLL that forwards to RtlGenRandom (advapi32), which it has.
sys32="$WINEPREFIX/drive_c/windows/system32"
if [ ! -e "$sys32/bcryptprimitives.dll" ]; then
    echo "-- this Wine has no bcryptprimitives.dll: adding ProcessPrng over RtlGenRandom"
    cat > prng.c <<'C'
#include <windows.h>
BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);
__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG n = len > 0x10000000 ? 0x10000000 : (ULONG)len;
        if (!SystemFunction036(data, n)) return FALSE;
        data += n;
        len -= n;
    }
    return TRUE;
}
C
    x86_64-w64-mingw32-gcc -shared -O2 -o "$sys32/bcryptprimitives.dll" prng.c -ladvapi32
fi

echo "-- imucal lab --out $(win "$work/lab")"
imucal lab --out "$(win "$work/lab")" | tee lab.txt
check "^checks: .* pass" lab.txt
test -s lab/report.html && test -s lab/summary.json

echo "-- a CRLF log: sim tumble, then LF -> CRLF"
imucal sim tumble -n 2000 --seed 3 -o tumble.csv --truth truth.json
sed 's/$/\r/' tumble.csv > tumble_crlf.csv
head -c 60 tumble_crlf.csv | od -c | head -3

echo "-- imucal inspect $(win "$work/tumble_crlf.csv")"
imucal inspect "$(win "$work/tumble_crlf.csv")" | tee inspect.txt
check "line endings CRLF" inspect.txt
check "2000 data rows" inspect.txt

echo "-- imucal inspect \\\\?\\$(win "$work/tumble_crlf.csv") (a verbatim path)"
imucal --json inspect "\\\\?\\$(win "$work/tumble_crlf.csv")" > inspect_verbatim.json
check "2000" inspect_verbatim.json

echo "-- imucal fit (accelerometer, CRLF log) -o $(win "$work/out/accel.json")"
mkdir -p out
imucal fit "$(win "$work/tumble_crlf.csv")" --columns ax,ay,az --sensor accel --profile mpu9250 \
    -o "$(win "$work/out/accel.json")" | tee fit.txt
test -s out/accel.json
if grep -q $'\r' out/accel.json; then echo "FAIL: CR in the calibration file"; exit 1; fi

echo "-- imucal live --from the CRLF log --fast, all its samples: the calibration imucal fit writes"
imucal --json live --from "$(win "$work/tumble_crlf.csv")" --rate 100 --fast --columns mx,my,mz \
    --until samples:2000 -o "$(win "$work/out/live.json")" > live.json
cat live.json
check '"samples": 2000' live.json
test -s out/live.json
imucal fit "$(win "$work/tumble_crlf.csv")" --columns mx,my,mz --sensor mag \
    -o "$(win "$work/out/mag.json")" > /dev/null
grep -v '"input"\|"command"\|"created"' out/live.json > live_body.json
grep -v '"input"\|"command"\|"created"' out/mag.json > fit_body.json
if ! cmp -s live_body.json fit_body.json; then echo "FAIL: live and fit differ"; diff live_body.json fit_body.json; exit 1; fi

echo "-- imucal allan (a simulated still gyro)"
imucal sim gyro --duration 600 --rate 50 --seed 2 -o gyro.csv --truth gyro_truth.json
imucal allan gyro.csv --columns gx,gy,gz --time-column t_s | tee allan.txt
check "random walk N" allan.txt

echo "-- imucal record --from a CRLF capture"
printf 'PuTTY log\r\n-132, 40, 16371\r\n-130, 38, 16380\r\n12, 7\r\n-128, 41, 16377\r\n' > capture.log
imucal --json record --from "$(win "$work/capture.log")" -o rec.csv --columns ax,ay,az > rec.json
cat rec.json
check '"samples": 3' rec.json
check '"bad_lines": 2' rec.json

echo "-- imucal sim device (not on Windows: exit 2 and the alternatives)"
set +e
imucal sim device --rate 100 2> device.txt
code=$?
set -e
cat device.txt
test "$code" = 2
check "not available on Windows" device.txt
check "com0com" device.txt

echo "-- imucal record --port /dev/ttyACM0 (a Linux name on Windows)"
set +e
imucal record --port /dev/ttyACM0 -o never.csv 2> badport.txt
code=$?
set -e
cat badport.txt
test "$code" = 1
check "COM1" badport.txt
test ! -e never.csv

echo "-- imucal ports --json"
imucal --json ports | tee ports.json
check "^\[" ports.json

# Port listing through SetupAPI and the registry: devices of the Ports class (one also with
# the COM port interface), a device of another class with only the interface, one with
# neither, a parallel port, then two SERIALCOMM values (a string and a number).
echo "-- imucal ports: devices made in this prefix with SetupAPI, and SERIALCOMM values"
cat > mkports.c <<'C'
#include <windows.h>
#include <setupapi.h>
#include <initguid.h>
#include <devguid.h>
#include <stdio.h>
DEFINE_GUID(COMPORT_INTERFACE, 0x86e0d1e0, 0x8089, 0x11d0, 0x9c, 0xe4, 0x08, 0x00, 0x3e, 0x30, 0x1f, 0x73);
DEFINE_GUID(OTHER_CLASS, 0xdf799e12, 0x3c56, 0x421b, 0xb2, 0x98, 0xb6, 0xd3, 0x64, 0x2b, 0xc8, 0x78);
static BOOL text(HDEVINFO set, SP_DEVINFO_DATA *d, DWORD prop, const WCHAR *s) {
    return SetupDiSetDeviceRegistryPropertyW(set, d, prop, (const BYTE *)s, (lstrlenW(s) + 1) * 2);
}
static BOOL add(const GUID *cls, BOOL iface, const WCHAR *id, const WCHAR *friendly,
                const WCHAR *mfg, const WCHAR *port) {
    HDEVINFO set = SetupDiCreateDeviceInfoList(cls, NULL);
    SP_DEVINFO_DATA d = { sizeof d };
    SP_DEVICE_INTERFACE_DATA i = { sizeof i };
    HKEY key;
    BOOL ok = SetupDiCreateDeviceInfoW(set, id, cls, NULL, NULL, 0, &d)
        && text(set, &d, SPDRP_FRIENDLYNAME, friendly) && text(set, &d, SPDRP_MFG, mfg)
        && text(set, &d, SPDRP_SERVICE, L"usbser")
        && SetupDiRegisterDeviceInfo(set, &d, 0, NULL, NULL, NULL)
        && (!iface || SetupDiCreateDeviceInterfaceW(set, &d, &COMPORT_INTERFACE, NULL, 0, &i));
    if (ok) {
        key = SetupDiCreateDevRegKeyW(set, &d, DICS_FLAG_GLOBAL, 0, DIREG_DEV, NULL, NULL);
        ok = key != INVALID_HANDLE_VALUE && RegSetValueExW(key, L"PortName", 0, REG_SZ,
            (const BYTE *)port, (lstrlenW(port) + 1) * 2) == ERROR_SUCCESS;
        if (key != INVALID_HANDLE_VALUE) RegCloseKey(key);
    }
    if (!ok) printf("%ls: error %lu\n", id, GetLastError());
    SetupDiDestroyDeviceInfoList(set);
    return ok;
}
int wmain(void) {
    const GUID *ports = &GUID_DEVCLASS_PORTS;
    BOOL ok = add(ports, TRUE, L"USB\\VID_2341&PID_0043\\85736323838351F0A0A1",
                  L"Arduino Uno (COM9)", L"Arduino LLC", L"COM9")
        & add(ports, FALSE, L"FTDIBUS\\VID_0403+PID_6001+A702TB52A\\0000",
              L"USB Serial Port (COM12)", L"FTDI5.inf,%ftdi%;FTDI", L"COM12")
        & add(ports, FALSE, L"USB\\VID_1A86&PID_7523\\5&2B1C9C6A&0&2",
              L"USB-SERIAL CH340 (COM10)", L"wch.cn", L"COM10")
        & add(ports, FALSE, L"ACPI\\PNP0400\\1", L"Printer Port (LPT1)", L"(Standard)", L"LPT1")
        & add(&OTHER_CLASS, TRUE, L"ROOT\\VIRTUALPORT\\0000", L"Virtual port (CNCA0)", L"V", L"CNCA0")
        & add(&OTHER_CLASS, FALSE, L"ROOT\\NOTAPORT\\0000", L"Not a port (COM20)", L"V", L"COM20");
    return ok ? 0 : 1;
}
C
x86_64-w64-mingw32-gcc -municode -O1 -o mkports.exe mkports.c -lsetupapi -ladvapi32
wine mkports.exe
serialcomm='HKLM\HARDWARE\DEVICEMAP\SERIALCOMM'
wine reg add "$serialcomm" /v '\Device\Test7' /t REG_SZ /d COM7 /f >/dev/null 2>&1
wine reg add "$serialcomm" /v '\Device\Number' /t REG_DWORD /d 5 /f >/dev/null 2>&1
imucal ports | tee ports.txt
check '^COM9 *usbser *2341:0043 Arduino LLC Arduino Uno \[serial 85736323838351F0A0A1\]$' ports.txt
check '^COM12 *usbser *0403:6001 FTDI USB Serial Port \[serial A702TB52A\]$' ports.txt
check '^COM10 *usbser *1a86:7523 wch.cn USB-SERIAL CH340$' ports.txt
check '^CNCA0 *usbser *- *Virtual port$' ports.txt
check '^COM7 *- *- *-$' ports.txt
test "$(grep -c '^COM9 ' ports.txt)" = 1
if grep -q 'LPT1\|COM20' ports.txt; then echo "FAIL: a parallel or unlisted port"; exit 1; fi

if [ -n "$linux_imucal" ]; then
    echo "-- record --port COM33 under Wine from a Linux sim device (COM33 -> its pty)"
    "$linux_imucal" sim device --rate 200 --counter --samples 400 --partial-first > device.out &
    dev=$!
    for _ in $(seq 50); do [ -s device.out ] && break; sleep 0.1; done
    pty=$(head -1 device.out)
    ln -sf "$pty" "$WINEPREFIX/dosdevices/com33"
    imucal --json record --port COM33 --baud 115200 -o com.csv --columns n,ax,ay,az \
        --samples 300 > com.json
    wait "$dev" || true
    cat com.json
    check '"samples": 300' com.json
    check '"stopped_by": "samples"' com.json
    # Every row is the device's next sample: the counter runs without a gap.
    awk -F, 'NR == 2 { n = $2 } NR > 2 { if ($2 != n + 1) { print "gap at " NR; exit 1 } n = $2 }' com.csv

    echo "-- Ctrl-C on Windows: record --port COM34 with no limit, then SIGINT (Wine: CTRL_C_EVENT)"
    "$linux_imucal" sim device --rate 200 --counter --duration 30 > device2.out &
    dev=$!
    for _ in $(seq 50); do [ -s device2.out ] && break; sleep 0.1; done
    ln -sf "$(head -1 device2.out)" "$WINEPREFIX/dosdevices/com34"
    wine "$exe" --json record --port COM34 -o ctrlc.csv --columns n,ax,ay,az > ctrlc.json &
    rec=$!
    for _ in $(seq 100); do [ "$(wc -l 2>/dev/null < ctrlc.csv || echo 0)" -gt 100 ] && break; sleep 0.1; done
    kill -INT "$rec"
    status=0
    wait "$rec" || status=$?
    # A console program that Ctrl-C ends exits with STATUS_CONTROL_C_EXIT (0xC000013A); Wine
    # reports its low byte.
    if [ "$status" != 58 ]; then echo "FAIL: record stopped by Ctrl-C exited $status, not 0xC000013A"; exit 1; fi
    kill "$dev" 2>/dev/null || true
    cat ctrlc.json
    check '"stopped_by": "signal"' ctrlc.json
    # A valid log: a header and complete rows only, ending with a line ending.
    awk -F, 'NF != 5 { print "incomplete row " NR; exit 1 }' ctrlc.csv
    test "$(tail -c 1 ctrlc.csv | od -An -c | tr -d ' ')" = '\n'
fi

echo "wine smoke test: all checks passed"
