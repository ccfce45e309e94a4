#!/usr/bin/env bash
# Smoke test of the Windows build under Wine: the lab, a CRLF log through inspect / fit /
# record --from, allan, Windows paths (drive letter, backslashes, \\?\), what `sim device` and
# `ports` say on Windows, and, when a Linux imucal is given, `record --port COMn` from a COM
# port that Wine maps onto the pty of a Linux `imucal sim device`.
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
    wait "$rec"
    kill "$dev" 2>/dev/null || true
    cat ctrlc.json
    check '"stopped_by": "signal"' ctrlc.json
    # A valid log: a header and complete rows only, ending with a line ending.
    awk -F, 'NF != 5 { print "incomplete row " NR; exit 1 }' ctrlc.csv
    test "$(tail -c 1 ctrlc.csv | od -An -c | tr -d ' ')" = '\n'
fi

echo "wine smoke test: all checks passed"
