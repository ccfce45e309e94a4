#!/usr/bin/env bash
# Makes docs/images/live-terminal.txt: the terminal view of `imucal live` (80 x 24, plain
# text) six seconds into a simulated magnetometer session (a tumble of 1500 samples at
# 100 Hz within 120 degrees of one direction, replayed with --fast), rendered from that
# update's --events line by the view's own renderer (an ignored unit test).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build -q -p imucal-cli
bin="${CARGO_TARGET_DIR:-target}/debug/imucal"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$bin" sim tumble -n 1500 --cap 120 --seed 3 -o "$out/t.csv" >/dev/null
"$bin" live --from "$out/t.csv" --rate 100 --fast --columns mx,my,mz --profile icm20948 \
    --until samples:1500 --events "$out/ev.jsonl" --quiet >/dev/null
sed -n 60p "$out/ev.jsonl" >"$out/event.json"
mkdir -p docs/images
IMUCAL_TERMINAL_SHOT_EVENT="$out/event.json" \
    IMUCAL_TERMINAL_SHOT_OUT="$PWD/docs/images/live-terminal.txt" \
    cargo test -q -p imucal-cli --bin imucal write_the_terminal_shot -- --ignored >/dev/null
echo "wrote docs/images/live-terminal.txt"
