#!/usr/bin/env python3
"""imucal inspect against pandas.read_csv on the same integer CSV, side by side in one run.

Writes (once, into bench/data/) a 1e7 x 9 integer CSV (about 554 MB: nine signed 16-bit
counts a row, the shape of a 9-DoF IMU log), a 1e6 x 9 one (a tenth: flat memory) and a
1e7 x 3 one (about 170 MB: the shape `fit`, `apply`, `report`, `gyro` read). Then, with the
page cache warm, runs in alternation (--runs times each, the median reported), each as a
child process with its peak resident memory:

  imucal: `imucal inspect --json FILE` (release build, both cores): every row parsed, per
          column min, max, mean and N-1 standard deviation, the norms of column triples, the
          time-column test, in constant memory;
  pandas: `pandas.read_csv(FILE, header=None)` (C engine), then min, max, mean and std of
          every column.

Checks that both agree (row count; every column's min, max, mean and std within 1e-9
relative) and prints the versions, the machine's load, the times, the ratio, imucal's peak
memory on the small and the large file, and imucal's end-to-end read rate (MB/s) on the
1e7 x 3 file.

Usage: python3 bench/reader_vs_pandas.py [--rows 10000000] [--runs 5]
       [--imucal target/release/imucal]
Needs: numpy, pandas (`pip install numpy pandas`); `cargo build --release -p imucal-cli`.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "bench", "data")


def generate(path, rows, width, seed):
    """Writes `rows` rows of `width` signed 16-bit integers (uniform), unless present.

    Eight distinct blocks of 100000 random rows are written in turn (formatting 550 MB of
    text in Python would take longer than the benchmark); parsers do not cache, so the
    repetition flatters neither side.
    """
    import numpy as np

    if os.path.exists(path):
        return
    os.makedirs(os.path.dirname(path), exist_ok=True)
    rng = np.random.default_rng(seed)
    per = min(rows, 100_000)
    blocks = []
    for _ in range(8):
        r = rng.integers(-32768, 32768, size=(per, width)).tolist()
        blocks.append(("\n".join(",".join(map(str, x)) for x in r) + "\n").encode())
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        for i in range(rows // per):
            f.write(blocks[i % len(blocks)])
    os.replace(tmp, path)


def run(cmd):
    """Runs cmd; returns (wall seconds, peak RSS in MiB, stdout)."""
    t0 = time.perf_counter()
    p = subprocess.run(
        ["/usr/bin/time", "-f", "maxrss_kib=%M"] + cmd, capture_output=True, text=True
    )
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed: {p.stderr}")
    rss = [l for l in p.stderr.splitlines() if l.startswith("maxrss_kib=")][-1]
    return wall, int(rss.split("=")[1]) / 1024.0, p.stdout


PANDAS = """
import json, sys, pandas as pd
df = pd.read_csv(sys.argv[1], header=None, engine="c")
print(json.dumps({"rows": len(df), "stats": [
    [float(df[c].min()), float(df[c].max()), float(df[c].mean()), float(df[c].std())]
    for c in df.columns]}))
"""


def warm(path):
    with open(path, "rb") as f:
        while f.read(1 << 24):
            pass


def load():
    return open("/proc/loadavg").read().split()[0] if os.path.exists("/proc/loadavg") else "?"


def agree(im, pd_out):
    """Largest relative difference of the per-column statistics."""
    worst = 0.0
    for s, (lo, hi, mean, std) in zip(im["stats"], pd_out["stats"]):
        for a, b in ((s["min"], lo), (s["max"], hi), (s["mean"], mean), (s["std"], std)):
            worst = max(worst, abs(a - b) / max(abs(b), 1e-300))
    return worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=10_000_000)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--imucal", default=os.path.join(ROOT, "target", "release", "imucal"))
    ap.add_argument("--generate-only", action="store_true", help="write the data files and stop")
    a = ap.parse_args()
    big = os.path.join(DATA, f"imu9_{a.rows}.csv")
    small = os.path.join(DATA, f"imu9_{a.rows // 10}.csv")
    three = os.path.join(DATA, f"imu3_{a.rows}.csv")
    generate(big, a.rows, 9, seed=1)
    generate(small, a.rows // 10, 9, seed=2)
    generate(three, a.rows, 3, seed=3)
    if a.generate_only:
        return
    import pandas

    version = subprocess.run([a.imucal, "--version"], capture_output=True, text=True).stdout
    print(f"imucal {version.split()[-1]} ({a.imucal}); pandas {pandas.__version__}, "
          f"numpy {__import__('numpy').__version__}, Python {sys.version.split()[0]}; "
          f"{os.cpu_count()} CPUs; load average {load()} at the start")
    for f in (big, small, three):
        warm(f)
    inspect = [a.imucal, "inspect", "--json", "--quiet"]
    t_im, t_pd, t_three, rss_im, rss_pd = [], [], [], [], []
    for _ in range(a.runs):
        t, r, out = run(inspect + [big])
        t_im.append(t)
        rss_im.append(r)
        t, r, out_pd = run([sys.executable, "-c", PANDAS, big])
        t_pd.append(t)
        rss_pd.append(r)
        t, _, _ = run(inspect + [three])
        t_three.append(t)
    _, rss_small, _ = run(inspect + [small])
    im, ref = json.loads(out), json.loads(out_pd)
    if im["rows"] != ref["rows"]:
        sys.exit(f"row counts differ: imucal {im['rows']}, pandas {ref['rows']}")
    worst = agree(im, ref)
    mb, mb3 = os.path.getsize(big) / 1e6, os.path.getsize(three) / 1e6
    med = statistics.median
    ti, tp, t3 = med(t_im), med(t_pd), med(t_three)
    print(f"file: {big} ({mb:.0f} MB, {im['rows']} rows x 9 columns); median of {a.runs} "
          f"alternating runs (range in brackets); load average {load()} at the end")
    print(f"  imucal inspect : {ti:6.3f} s [{min(t_im):.3f}-{max(t_im):.3f}] "
          f"{mb / ti:7.1f} MB/s  peak RSS {max(rss_im):7.1f} MiB")
    print(f"  pandas read_csv: {tp:6.3f} s [{min(t_pd):.3f}-{max(t_pd):.3f}] "
          f"{mb / tp:7.1f} MB/s  peak RSS {max(rss_pd):7.1f} MiB")
    print(f"  ratio          : imucal is {tp / ti:.2f}x pandas (goal >= 3x)")
    print(f"  agreement      : row counts equal, statistics within {worst:.1e} relative "
          f"(must be <= 1e-9)")
    print(f"  imucal memory  : peak RSS {rss_small:.1f} MiB on {mb / 10:.0f} MB, "
          f"{max(rss_im):.1f} MiB on {mb:.0f} MB (flat = streaming)")
    print(f"1e7 x 3 read: imucal inspect {three} ({mb3:.0f} MB): {t3:.3f} s "
          f"[{min(t_three):.3f}-{max(t_three):.3f}], {mb3 / t3:.0f} MB/s end to end "
          f"(goal >= 400 MB/s)")
    sys.exit(0 if worst <= 1e-9 else 1)


if __name__ == "__main__":
    main()
