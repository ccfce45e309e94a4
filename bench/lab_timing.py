#!/usr/bin/env python3
"""Times the built-in `imucal lab` (simulated data, the README's main command) end to end.

Runs `imucal -q lab -o DIR` (release build) --runs times into fresh temporary directories and
prints the median wall time with its range, the CPU time (user + system, both threads), the
machine's load before and after, and checks that every run passed and wrote the same
summary.json (the lab is deterministic: same seeds, same numbers). Goal: under 0.5 s wall.
With --realtime (Linux, root) every run is started under `chrt -f 10`: first-in-first-out
real-time priority, so other processes' load (builds on a shared machine) does not count;
a stand-in for a quiet machine, printed as such. With --breakdown, one more run (not timed with the others) with `--timings` prints where its
wall time went: each step, each figure file's rendering, the writing. Given --imucal twice
(or more), the binaries take turns run by run (the machine's speed drifts between hours, so
only alternating runs compare) and each gets its own median.

Usage: python3 bench/lab_timing.py [--runs 7] [--realtime] [--breakdown] [--imucal target/release/imucal [--imucal OTHER]]
"""

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def load():
    return open("/proc/loadavg").read().split()[0] if os.path.exists("/proc/loadavg") else "?"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--realtime", action="store_true",
                    help="run under chrt -f 10 (real-time priority: the machine's load does not count)")
    ap.add_argument("--breakdown", action="store_true",
                    help="print one more run's per-step times (imucal lab --timings)")
    ap.add_argument("--imucal", action="append",
                    help="binary to time (default target/release/imucal); give it twice to alternate two")
    a = ap.parse_args()
    binaries = a.imucal or [os.path.join(ROOT, "target", "release", "imucal")]
    prefix = ["chrt", "-f", "10"] if a.realtime else []
    for b in binaries:
        version = subprocess.run([b, "--version"], capture_output=True, text=True).stdout
        print(f"imucal {version.split()[-1]} ({b}); {os.cpu_count()} CPUs; "
              f"load average {load()} at the start"
              + ("; runs at real-time priority (chrt -f 10): the load does not count" if a.realtime else ""))
    walls = {b: [] for b in binaries}
    cpus = {b: [] for b in binaries}
    summaries = {b: set() for b in binaries}
    breakdowns = {}
    tmp = tempfile.mkdtemp(prefix="imucal_lab_bench_")
    try:
        for i in range(a.runs):
            for k, b in enumerate(binaries):
                out = os.path.join(tmp, f"run{i}_{k}")
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                t = time.perf_counter()
                p = subprocess.run(prefix + [b, "-q", "lab", "-o", out],
                                   capture_output=True, text=True)
                walls[b].append(time.perf_counter() - t)
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                cpus[b].append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
                if p.returncode != 0:
                    sys.exit(f"{b} lab failed (exit {p.returncode}): {p.stderr}")
                with open(os.path.join(out, "summary.json")) as f:
                    summaries[b].add(f.read())
                shutil.rmtree(out)
        if a.breakdown:
            for k, b in enumerate(binaries):
                out = os.path.join(tmp, f"breakdown{k}")
                p = subprocess.run(prefix + [b, "-q", "lab", "--timings", "-o", out],
                                   capture_output=True, text=True)
                if p.returncode != 0:
                    sys.exit(f"{b} lab --timings failed (exit {p.returncode}): {p.stderr}")
                breakdowns[b] = p.stderr
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    med = statistics.median
    for b in binaries:
        w, c = walls[b], cpus[b]
        print(f"imucal lab ({b}): {med(w):.3f} s wall [{min(w):.3f}-{max(w):.3f}], "
              f"{med(c):.3f} s CPU (user + system), median of {a.runs} runs (goal < 0.5 s wall)")
    same = all(len(v) == 1 for v in summaries.values())
    print(f"every run passed; summary.json identical across runs: {same}"
          + ("" if len(binaries) == 1 else
             f"; and across binaries: {len(set().union(*summaries.values())) == 1}")
          + f"; load average {load()} at the end")
    for b, text in breakdowns.items():
        print(f"one more run of {b} with --timings (load average {load()}):")
        print(text, end="")
    sys.exit(0 if same else 1)


if __name__ == "__main__":
    main()
