#!/usr/bin/env python3
"""imucal allan against pandas + allantools on the same 1e7-sample rate file, end to end.

Usage: python3 bench/allan_vs_allantools.py [--samples 10000000] [--runs 5] [--data DIR]
           [--imucal target/release/imucal [--imucal OTHER]]
Needs: pip install numpy pandas allantools; a release build (cargo build --release -p imucal-cli).

The peer does what a Python user would: `pandas.read_csv` of the text file, then
`allantools.oadev` on the column (timed inside its process: interpreter start and imports
are left out, which favours the peer). imucal is timed as a whole process (`imucal allan FILE
--rate 100 --taus GRID --json`: reading the text, computing, printing). For octave taus and
log:100, runs in alternation (--runs times each, the median reported), and prints both tools'
end-to-end and compute times (allantools: the oadev call; imucal: its own "computed ... in
X s" note), the ratios, the peak resident memory of each process, the versions, the machine's
load, and the largest relative difference of the deviations (must be <= 1e-9). Given
--imucal twice (two builds), each round runs both, then the peer, so that the builds are
compared in the same minutes; their CPU time (user + system, all threads) is printed too.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
IMUCAL = os.path.join(ROOT, "target", "release", "imucal")
RATE_HZ = 100.0

PEAK = r"""
import resource, subprocess, sys, time
t = time.perf_counter()
p = subprocess.run(sys.argv[1:], capture_output=True, text=True)
wall = time.perf_counter() - t
sys.stdout.write(p.stdout)
sys.stderr.write(p.stderr)
ru = resource.getrusage(resource.RUSAGE_CHILDREN)
sys.stderr.write("PEAK_KB %d WALL %.6f RC %d CPU %.6f\n" % (ru.ru_maxrss, wall, p.returncode, ru.ru_utime + ru.ru_stime))
"""

ALLANTOOLS = r"""
import resource, sys, time, json
import numpy as np, pandas as pd, allantools
taus = np.array(json.loads(sys.argv[2]))
t = time.perf_counter()
y = pd.read_csv(sys.argv[1], header=None, engine="c")[0].to_numpy()
t_read = time.perf_counter() - t
tau, dev, err, n = allantools.oadev(y, rate=float(sys.argv[3]), data_type="freq", taus=taus)
total = time.perf_counter() - t
print(json.dumps({"tau": list(map(float, tau)), "dev": list(map(float, dev)), "seconds": total,
                  "read": t_read, "compute": total - t_read,
                  "peak_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def run_peak(cmd):
    p = subprocess.run([sys.executable, "-c", PEAK] + cmd, capture_output=True, text=True)
    tail = [l for l in p.stderr.splitlines() if l.startswith("PEAK_KB")][-1].split()
    if int(tail[5]) != 0:
        sys.exit("command failed: %s\n%s" % (" ".join(cmd), p.stderr))
    return p.stdout, p.stderr, int(tail[1]), float(tail[3]), float(tail[7])


def note_seconds(stderr, word):
    for line in stderr.splitlines():
        if line.startswith("note: " + word):
            return float(line.rsplit(" in ", 1)[1].split()[0])
    return float("nan")


def load():
    return open("/proc/loadavg").read().split()[0] if os.path.exists("/proc/loadavg") else "?"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--keep", action="store_true", help="keep the generated file")
    ap.add_argument("--data", help="directory to keep (and reuse) the generated file in")
    ap.add_argument("--imucal", action="append",
                    help="binary to time (default target/release/imucal); give it twice to compare two builds")
    a = ap.parse_args()
    binaries = a.imucal or [IMUCAL]
    for b in binaries:
        if not os.path.exists(b):
            sys.exit("%s is missing: build first (cargo build --release -p imucal-cli)" % b)
    import allantools
    import pandas

    version = subprocess.run([binaries[0], "--version"], capture_output=True, text=True).stdout
    print("imucal %s; pandas %s, allantools %s, numpy %s, Python %s; %d CPUs; load average %s"
          % (version.split()[-1], pandas.__version__, getattr(allantools, "__version__", "?"),
             np.__version__, sys.version.split()[0], os.cpu_count(), load()))
    tmp = a.data or tempfile.mkdtemp(prefix="imucal_allan_bench_")
    os.makedirs(tmp, exist_ok=True)
    csv = os.path.join(tmp, "rate_%d.txt" % a.samples)
    t = time.perf_counter()
    if not os.path.exists(csv):
        rng = np.random.default_rng(20261213)
        # Gyro-like rate: white noise 0.01 deg/s/sqrt(Hz) at 100 Hz plus a rate random walk.
        y = 0.1 * rng.standard_normal(a.samples) + np.cumsum(1e-5 * rng.standard_normal(a.samples))
        np.savetxt(csv, y, fmt="%.17g")
    print("file: %s (%d samples, %.0f MB text) ready in %.1f s"
          % (csv, a.samples, os.path.getsize(csv) / 1e6, time.perf_counter() - t))
    with open(csv, "rb") as f:
        while f.read(1 << 24):
            pass
    med = statistics.median
    ok = True
    for grid, goal in (("octave", 10.0), ("log:100", 10.0)):
        runs = {b: {"wall": [], "cpu": [], "comp": [], "peak": []} for b in binaries}
        refs = []
        for _ in range(a.runs):
            for b in binaries:
                out, err, peak_kb, wall, cpu = run_peak(
                    [b, "allan", csv, "--rate", str(RATE_HZ), "--taus", grid, "--json"])
                r = json.loads(out)
                runs[b]["wall"].append(wall)
                runs[b]["cpu"].append(cpu)
                runs[b]["comp"].append(note_seconds(err, "computed"))
                runs[b]["peak"].append(peak_kb)
                runs[b]["result"] = r
            ref = subprocess.run([sys.executable, "-c", ALLANTOOLS, csv, json.dumps(r["tau"]),
                                  str(RATE_HZ)], capture_output=True, text=True, check=True)
            refs.append(json.loads(ref.stdout))
        last = refs[-1]
        ref_total = med(x["seconds"] for x in refs)
        ref_read = med(x["read"] for x in refs)
        ref_comp = med(x["compute"] for x in refs)
        print("\n%s: %d taus, median of %d alternating runs" % (grid, len(r["tau"]), a.runs))
        print("  pandas + allantools %8.3f s end to end [%.3f-%.3f] (read_csv %.3f s, oadev %.3f s), peak RSS %5.0f MB"
              % (ref_total, min(x["seconds"] for x in refs), max(x["seconds"] for x in refs),
                 ref_read, ref_comp, max(x["peak_kb"] for x in refs) / 1024))
        for b in binaries:
            o = runs[b]
            ours = dict(zip(o["result"]["tau"], o["result"]["dev"][0]))
            rel = max(abs(ours[t] - d) / d for t, d in zip(last["tau"], last["dev"]) if t in ours)
            matched = sum(1 for t in last["tau"] if t in ours)
            wall, comp = med(o["wall"]), med(o["comp"])
            name = "imucal allan" if len(binaries) == 1 else b
            print("  %-19s %8.3f s end to end [%.3f-%.3f], CPU %.3f s (compute %.3f s), peak RSS %5.0f MB"
                  % (name, wall, min(o["wall"]), max(o["wall"]), med(o["cpu"]), comp,
                     max(o["peak"]) / 1024))
            print("    speed-up end to end %8.1fx (goal %.0fx); compute alone %.1fx"
                  % (ref_total / wall, goal, ref_comp / comp))
            print("    max relative difference of the deviations %.2e over %d taus (must be <= 1e-9)"
                  % (rel, matched))
            ok &= rel <= 1e-9
    print("\nload average %s at the end" % load())
    if not (a.keep or a.data):
        os.remove(csv)
        os.rmdir(tmp)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
