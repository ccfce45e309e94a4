#!/bin/sh
# The 1e6-sample ellipsoid fit end to end, side by side with an older build (issue 14's speed
# goal: `--method ml` within 3x of the radial fit of the build it was filed against, 4ded17d,
# whose `--method ml` was the radial fit).
#
#   bench/fit_speed.sh OLD_BINARY [NEW_BINARY [FILE [RUNS [OLD_METHOD]]]]
#
# NEW_BINARY defaults to target/release/imucal, FILE to /tmp/t1e6.csv (written with
# `NEW_BINARY sim tumble -n 1000000 --seed 7` when absent), RUNS to 9, OLD_METHOD (the old
# build's name of its radial fit) to ml. Runs old radial, new radial and new ml one after the
# other RUNS times (alternating, so that a change of the machine's load hits all three), each
# `BINARY --json fit FILE --sensor accel --columns ax,ay,az --method M --model full --field
# auto` under /usr/bin/time, and prints the median wall and user CPU seconds of each, the load
# average before and after, and the largest difference of the offsets between the builds'
# radial fits and between the new radial and ml fits.
#
# Build the old binary in its own worktree:
#   git worktree add /tmp/old4ded17d 4ded17d
#   (cd /tmp/old4ded17d && CARGO_TARGET_DIR=/tmp/old4ded17d/target cargo build --release -p imucal-cli)
#   bench/fit_speed.sh /tmp/old4ded17d/target/release/imucal
set -e
cd "$(dirname "$0")/.."
old=${1:?usage: bench/fit_speed.sh OLD_BINARY [NEW_BINARY [FILE [RUNS [OLD_METHOD]]]]}
new=${2:-target/release/imucal}
file=${3:-/tmp/t1e6.csv}
runs=${4:-9}
old_method=${5:-ml}
[ -x "$old" ] || { echo "no executable $old" >&2; exit 2; }
[ -x "$new" ] || { echo "no executable $new (cargo build --release -p imucal-cli)" >&2; exit 2; }
if [ ! -f "$file" ]; then
    "$new" sim tumble -q -n 1000000 --seed 7 -o "$file"
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
fit() { # label binary method
    /usr/bin/time -f "%e %U" -a -o "$out/$1.time" "$2" --json fit "$file" --sensor accel \
        --columns ax,ay,az --method "$3" --model full --field auto >"$out/$1.json"
}
i=0
while [ "$i" -lt "$runs" ]; do
    fit old_radial "$old" "$old_method"
    fit new_radial "$new" radial
    fit new_ml "$new" ml
    i=$((i + 1))
done
echo "load after:  $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$out" "$runs" <<'EOF'
import json, statistics, sys
out, runs = sys.argv[1], int(sys.argv[2])
print(f"median of {runs} runs, wall / user CPU seconds:")
walls = {}
for label in ["old_radial", "new_radial", "new_ml"]:
    rows = [l.split() for l in open(f"{out}/{label}.time") if l.strip()]
    wall = statistics.median(float(r[0]) for r in rows)
    user = statistics.median(float(r[1]) for r in rows)
    walls[label] = wall
    print(f"  {label:<11} {wall:.3f} s / {user:.3f} s")
print(f"new ml / old radial, wall: {walls['new_ml'] / walls['old_radial']:.2f}x")
res = {l: json.load(open(f"{out}/{l}.json")) for l in walls}
def off(a, b):
    return max(abs(x - y) for x, y in zip(res[a]["offset"], res[b]["offset"]))
print(f"offsets: old vs new radial differ by at most {off('old_radial', 'new_radial'):.3g} LSB; "
      f"new radial vs ml by {off('new_radial', 'new_ml'):.3g} LSB "
      f"(ml's standard errors {', '.join(f'{v:.3g}' for v in res['new_ml']['offset_std'])} LSB)")
EOF
