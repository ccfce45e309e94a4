#!/usr/bin/env bash
# Makes docs/images/live-browser.png: the browser view of a simulated live magnetometer
# session (the `live_page` example of crates/imucal: a tumble that never pointed the field
# along -z, published five times a second), photographed by headless Chromium (Debian's
# `chromium` package).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v chromium >/dev/null || { echo "chromium is required (Debian: apt-get install chromium)"; exit 1; }
cargo build -q -p imucal --example live_page
out=$(mktemp -d)
"${CARGO_TARGET_DIR:-target}/debug/examples/live_page" 60 >"$out/url" 2>"$out/log" &
server=$!
trap 'kill "$server" 2>/dev/null || true; rm -rf "$out"' EXIT
for _ in $(seq 100); do [ -s "$out/url" ] && break; sleep 0.1; done
[ -s "$out/url" ] || { echo "the example did not start:"; cat "$out/log"; exit 1; }
chromium --headless --no-sandbox --disable-gpu --no-first-run --hide-scrollbars \
    --user-data-dir="$out/profile" --window-size=1200,820 --timeout=5000 \
    --screenshot="$out/live.png" "$(head -1 "$out/url")" 2>/dev/null
mkdir -p docs/images
cp "$out/live.png" docs/images/live-browser.png
echo "wrote docs/images/live-browser.png ($(wc -c <docs/images/live-browser.png) bytes)"
