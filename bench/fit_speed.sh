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
# auto`, and prints the median wall and user CPU seconds of each (user CPU from the child's
# rusage, to the microsecond), their ratios new ml / old radial, the load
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
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$old" "$new" "$file" "$runs" "$old_method" <<'EOF'
import json, os, statistics, subprocess, sys, time
old, new, file, runs, old_method = sys.argv[1:4] + [int(sys.argv[4]), sys.argv[5]]
fits = [("old_radial", old, old_method), ("new_radial", new, "radial"), ("new_ml", new, "ml")]
times = {label: [] for label, _, _ in fits}
res = {}
for _ in range(runs):
    for label, binary, method in fits:
        # Wall time by the clock, user CPU from the child's rusage (to the microsecond, where
        # /usr/bin/time rounds to 10 ms).
        start = time.perf_counter()
        child = subprocess.Popen([binary, "--json", "fit", file, "--sensor", "accel",
                                  "--columns", "ax,ay,az", "--method", method, "--model",
                                  "full", "--field", "auto"], stdout=subprocess.PIPE)
        stdout = child.stdout.read()
        _, status, usage = os.wait4(child.pid, 0)
        wall = time.perf_counter() - start
        if status != 0:
            sys.exit(f"{label} failed: status {status}")
        times[label].append((wall, usage.ru_utime))
        res[label] = json.loads(stdout)
print(f"load after:  {' '.join(open('/proc/loadavg').read().split()[:3])}")
print(f"median of {runs} runs, wall / user CPU seconds:")
walls, users = {}, {}
for label in times:
    walls[label] = statistics.median(w for w, _ in times[label])
    users[label] = statistics.median(u for _, u in times[label])
    print(f"  {label:<11} {walls[label]:.3f} s / {users[label]:.3f} s")
print(f"new ml / old radial: wall {walls['new_ml'] / walls['old_radial']:.2f}x, "
      f"user CPU {users['new_ml'] / users['old_radial']:.2f}x")
def off(a, b):
    return max(abs(x - y) for x, y in zip(res[a]["offset"], res[b]["offset"]))
print(f"offsets: old vs new radial differ by at most {off('old_radial', 'new_radial'):.3g} LSB; "
      f"new radial vs ml by {off('new_radial', 'new_ml'):.3g} LSB "
      f"(ml's standard errors {', '.join(f'{v:.3g}' for v in res['new_ml']['offset_std'])} LSB)")
EOF
