#!/usr/bin/env python3
"""Times the built-in `imucal lab` (simulated data, the README's main command) end to end.

Runs `imucal -q lab -o DIR` (release build) --runs times into fresh temporary directories and
prints the median wall time with its range, the CPU time (user + system, both threads), the
machine's load before and after, and checks that every run passed and wrote the same
summary.json (the lab is deterministic: same seeds, same numbers). Goal: under 0.5 s wall.

Usage: python3 bench/lab_timing.py [--runs 7] [--imucal target/release/imucal]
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
    ap.add_argument("--imucal", default=os.path.join(ROOT, "target", "release", "imucal"))
    a = ap.parse_args()
    version = subprocess.run([a.imucal, "--version"], capture_output=True, text=True).stdout
    print(f"imucal {version.split()[-1]} ({a.imucal}); {os.cpu_count()} CPUs; "
          f"load average {load()} at the start")
    walls, cpus, summaries = [], [], set()
    tmp = tempfile.mkdtemp(prefix="imucal_lab_bench_")
    try:
        for i in range(a.runs):
            out = os.path.join(tmp, f"run{i}")
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            p = subprocess.run([a.imucal, "-q", "lab", "-o", out], capture_output=True, text=True)
            walls.append(time.perf_counter() - t)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
            if p.returncode != 0:
                sys.exit(f"imucal lab failed (exit {p.returncode}): {p.stderr}")
            with open(os.path.join(out, "summary.json")) as f:
                summaries.add(f.read())
            shutil.rmtree(out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    med = statistics.median
    print(f"imucal lab: {med(walls):.3f} s wall [{min(walls):.3f}-{max(walls):.3f}], "
          f"{med(cpus):.3f} s CPU (user + system), median of {a.runs} runs (goal < 0.5 s wall)")
    print(f"every run passed; summary.json identical across runs: {len(summaries) == 1}; "
          f"load average {load()} at the end")
    sys.exit(0 if len(summaries) == 1 else 1)


if __name__ == "__main__":
    main()
