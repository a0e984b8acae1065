#!/usr/bin/env python3
"""The whole gain schedule of §8.7 in SciPy, for the ratio against
`cargo bench -p flexarm-control --bench controllers -- gain_schedule_thesis_grid`.

The arm's linearisations at the 21 x 32 grid points (shoulder -30..90 deg, elbow
-90..90 deg, 0.1 rad steps, static equilibrium with gravity and damping) come from
`flexarm linearize --json`, so SciPy is timed on exactly the matrices ours designs on,
but WITHOUT the linearisation itself (ours includes it). Per point, as ours does: the
exact discrete equivalent of the continuous cost with its cross term (Van Loan's
block exponential, Appendix B.2.1), zero-order-hold A_d, B_d from the same exponential,
`solve_discrete_are` with the cross term, and the gain. One process, then two (both
cores), one BLAS thread each. It also checks one point's gain against `flexarm lqr`.

    python3 crates/flexarm-control/benches/schedule_scipy.py [--flexarm target/release/flexarm]
"""
import argparse
import json
import math
import os
import subprocess
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg as sla  # noqa: E402
from multiprocessing import Pool  # noqa: E402

STATE_WEIGHTS = [90, 10, 10, 4, 0.5, 8, 0.5, 400, 600, 100, 60, 100, 100, 100]  # eq 8.8
INPUT_WEIGHTS = [6.0, 3.0, 1.5]  # eq 8.9
TS = 1e-3


def grid(lower_deg, upper_deg, step_rad=0.1):
    lo, hi = math.radians(lower_deg), math.radians(upper_deg)
    points = int(math.floor((hi - lo) / step_rad + 1e-9)) + 1
    return [math.degrees(lo + i * step_rad) for i in range(points)]


def linearise(flexarm, shoulder_deg, elbow_deg):
    out = subprocess.run(
        [flexarm, "linearize", "--at", f"0,{shoulder_deg:.12f},{elbow_deg:.12f}", "--json"],
        check=True, capture_output=True, text=True).stdout
    d = json.loads(out)
    return np.array(d["a"]), np.array(d["b"])


def design(ab):
    a, b = ab
    n, m = b.shape
    q, r = np.diag(STATE_WEIGHTS), np.diag(INPUT_WEIGHTS)
    f = np.zeros((n + m, n + m))
    f[:n, :n], f[:n, n:] = a, b
    w = np.zeros((n + m, n + m))
    w[:n, :n], w[n:, n:] = q, r
    big = np.zeros((2 * (n + m), 2 * (n + m)))
    big[: n + m, : n + m], big[: n + m, n + m:], big[n + m:, n + m:] = -f.T, w, f
    e = sla.expm(big * TS)
    phi = e[n + m:, n + m:]
    cost = phi.T @ e[: n + m, n + m:]
    cost = 0.5 * (cost + cost.T)
    qd, nd, rd = cost[:n, :n], cost[:n, n:], cost[n:, n:]
    ad, bd = phi[:n, :n], phi[:n, n:]
    x = sla.solve_discrete_are(ad, bd, qd, rd, s=nd)
    return np.linalg.solve(rd + bd.T @ x @ bd, bd.T @ x @ ad + nd.T)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--flexarm", default="target/release/flexarm")
    args = p.parse_args()
    points = [(s, e) for s in grid(-30, 90) for e in grid(-90, 90)]
    print(f"linearising {len(points)} configurations with {args.flexarm} ...")
    systems = [linearise(args.flexarm, s, e) for s, e in points]

    k = design(systems[100])
    s, e = points[100]
    ours = json.loads(subprocess.run(
        [args.flexarm, "lqr", "--at", f"0,{s:.12f},{e:.12f}", "--ts", str(TS), "--json"],
        check=True, capture_output=True, text=True).stdout)["gain"]
    gap = np.linalg.norm(k - np.array(ours)) / np.linalg.norm(k)
    print(f"check at shoulder {s:.1f} deg, elbow {e:.1f} deg: |K_scipy - K_flexarm| / |K| = {gap:.1e}")

    for label, workers in [("one process", 1), ("two processes", 2)]:
        times = []
        for _ in range(3):
            start = time.perf_counter()
            if workers == 1:
                for ab in systems:
                    design(ab)
            else:
                with Pool(workers) as pool:
                    pool.map(design, systems, chunksize=16)
            times.append(time.perf_counter() - start)
        print(f"SciPy {scipy.__version__}, whole schedule, {label}: median {sorted(times)[1]:.3f} s "
              f"(of {', '.join(f'{t:.3f}' for t in times)})")


if __name__ == "__main__":
    main()
