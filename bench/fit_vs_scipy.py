#!/usr/bin/env python3
"""imucal fit vs numpy/scipy, end to end, on the same generated tumble file.

Generates a tumble log (raw counts, CSV, seeded), then times
  1. `imucal fit FILE --sensor accel --method ml --model full --field auto --json`
  2. the same fit in Python: read the CSV (pandas if installed, else numpy.loadtxt), the
     Li & Griffiths algebraic fit as the start, then scipy.optimize.least_squares on the radial
     residual |A (x - b)| - 1 with the analytic Jacobian (symmetric A, 9 parameters),
and prints both wall times, the ratio and the largest differences between the two results.

Usage: bench/fit_vs_scipy.py [--n SAMPLES] [--imucal PATH] [--keep FILE] [--repeat K]
Needs: numpy, scipy (pip install numpy scipy); a release build of imucal
(cargo build --release -p imucal-cli).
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
from scipy.optimize import least_squares


def generate(path, n, seed=1):
    rng = np.random.default_rng(seed)
    g = rng.standard_normal((n, 3))
    u = g / np.linalg.norm(g, axis=1)[:, None]
    m = np.array([[1.03, 0.02, -0.015], [0.02, 0.96, 0.01], [-0.015, 0.01, 1.01]])
    b = np.array([300.0, -120.0, 450.0])
    raw = (16000.0 * u) @ np.linalg.inv(m).T + b + rng.normal(0.0, 40.0, (n, 3))
    np.savetxt(path, np.round(raw), fmt="%d", delimiter=",")


def read_csv(path):
    try:
        import pandas as pd

        return pd.read_csv(path, header=None).to_numpy(dtype=float), "pandas.read_csv"
    except ImportError:
        return np.loadtxt(path, delimiter=","), "numpy.loadtxt"


def li_griffiths(x):
    o = x.mean(axis=0)
    s = np.sqrt(((x - o) ** 2).sum(axis=1).mean())
    u = (x - o) / s
    X, Y, Z = u.T
    d = np.array([X * X, Y * Y, Z * Z, 2 * Y * Z, 2 * X * Z, 2 * X * Y, 2 * X, 2 * Y, 2 * Z, np.ones_like(X)])
    S = d @ d.T
    s11, s12, s22 = S[:6, :6], S[:6, 6:], S[6:, 6:]
    c = np.zeros((6, 6))
    c[:3, :3] = 1.0
    np.fill_diagonal(c[:3, :3], -1.0)
    c[3:, 3:] = -4.0 * np.eye(3)
    t = s11 - s12 @ np.linalg.solve(s22, s12.T)
    w, v = np.linalg.eig(np.linalg.solve(c, t))
    v1 = v[:, np.argmax(w.real)].real
    v2 = -np.linalg.solve(s22, s12.T @ v1)
    a, bb, cc, f, g, h = v1
    q = np.array([[a, h, g], [h, bb, f], [g, f, cc]])
    lin = v2[:3]
    e = v2[3]
    if np.trace(q) < 0:
        q, lin, e = -q, -lin, -e
    centre = -np.linalg.solve(q, lin)
    k2 = centre @ q @ centre - e
    evals, evecs = np.linalg.eigh(q / k2)
    a_u = evecs @ np.diag(np.sqrt(evals)) @ evecs.T
    return a_u, centre, o, s


def scipy_fit(x):
    a_u, b_u, o, s = li_griffiths(x)
    u = (x - o) / s

    def unpack(t):
        a = np.array([[t[0], t[5], t[4]], [t[5], t[1], t[3]], [t[4], t[3], t[2]]])
        return a, t[6:]

    def res(t):
        a, b = unpack(t)
        return np.linalg.norm((u - b) @ a.T, axis=1) - 1.0

    def jac(t):
        a, b = unpack(t)
        d = u - b
        y = d @ a.T
        w = y / np.linalg.norm(y, axis=1)[:, None]
        j = np.empty((len(u), 9))
        j[:, 0:3] = w * d
        j[:, 3] = w[:, 1] * d[:, 2] + w[:, 2] * d[:, 1]
        j[:, 4] = w[:, 0] * d[:, 2] + w[:, 2] * d[:, 0]
        j[:, 5] = w[:, 0] * d[:, 1] + w[:, 1] * d[:, 0]
        j[:, 6:] = -(w @ a.T)
        return j

    t0 = np.array([a_u[0, 0], a_u[1, 1], a_u[2, 2], a_u[1, 2], a_u[0, 2], a_u[0, 1], *b_u])
    sol = least_squares(res, t0, jac=jac, method="lm", xtol=1e-12, ftol=1e-12)
    a, b = unpack(sol.x)
    a_x = a / s
    field = np.linalg.det(a_x) ** (-1.0 / 3.0)
    return a_x * field, o + s * b, field


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1_000_000, help="samples (default 1e6)")
    ap.add_argument("--imucal", default=os.path.join(os.path.dirname(__file__), "..", "target", "release", "imucal"))
    ap.add_argument("--keep", help="write the generated log here and keep it")
    ap.add_argument("--repeat", type=int, default=5, help="imucal runs (scipy runs half as many; default 5)")
    args = ap.parse_args()
    if not os.path.exists(args.imucal):
        sys.exit(f"{args.imucal} not found: cargo build --release -p imucal-cli")
    tmp = None
    path = args.keep
    if path is None:
        tmp = tempfile.NamedTemporaryFile(suffix=".csv", delete=False)
        path = tmp.name
        tmp.close()
    generate(path, args.n)
    cmd = [args.imucal, "--json", "fit", path, "--sensor", "accel", "--method", "ml", "--model", "full", "--field", "auto"]
    try:
        # Each side runs several times on the same file; the median is reported (one run of
        # either can be slowed by whatever else the machine is doing).
        imucal_times = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            out = subprocess.run(cmd, check=True, capture_output=True)
            imucal_times.append(time.perf_counter() - t)
        r = json.loads(out.stdout)
        scipy_times, read_times = [], []
        for _ in range(max(1, args.repeat // 2)):
            t = time.perf_counter()
            x, reader = read_csv(path)
            read_times.append(time.perf_counter() - t)
            m, b, field = scipy_fit(x)
            scipy_times.append(time.perf_counter() - t)
    finally:
        if tmp is not None:
            os.unlink(path)
    t_imucal = statistics.median(imucal_times)
    t_scipy = statistics.median(scipy_times)
    t_read = statistics.median(read_times)

    print(f"samples            {args.n}")
    print(f"imucal fit (ml)    {t_imucal:8.3f} s   (median of {len(imucal_times)} runs; all: {', '.join(f'{v:.3f}' for v in imucal_times)})")
    print(f"numpy/scipy        {t_scipy:8.3f} s   (median of {len(scipy_times)} runs; {reader} + least_squares(method='lm', analytic jac))")
    print(f"  of which reading {t_read:8.3f} s, fitting {t_scipy - t_read:.3f} s (compare the criterion ml benchmark for imucal's in-memory fit)")
    print(f"ratio              {t_scipy / t_imucal:8.1f}x  (end to end)")
    print(f"max |offset diff|  {np.max(np.abs(np.array(r['offset']) - b)):.3e} LSB")
    print(f"max |matrix diff|  {np.max(np.abs(np.array(r['matrix']) - m)):.3e}")
    print(f"field              imucal {r['field']:.4f}  scipy {field:.4f} LSB")


if __name__ == "__main__":
    main()
