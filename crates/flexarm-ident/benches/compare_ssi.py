#!/usr/bin/env python3
"""SSI-cov parity with a textbook NumPy implementation on the same time series, and its time.

    pip install numpy scipy   # pyOMA2 was not installable from this machine's index
    python3 crates/flexarm-ident/benches/compare_ssi.py [--duration-s S] [--seeds A:B] [--keep DIR] [--flexarm BINARY] [--skip-cargo]

Not in CI (`--flexarm target/release/flexarm` uses a built binary instead of `cargo run
--release`; `--skip-cargo` only times the reference). For each seed it writes the virtual random test of flexarm's sample modal model
(`flexarm identify synthetic`: 1 kHz, 40 dB; 5, 12, 31 Hz, damping 2, 1.5, 1 %) and hands the
one test.csv, force column dropped, to

- flexarm: `identify modal --method ssi --band 2:40` (its defaults: decimation 5 to 200 Hz,
  40 block rows, even orders 2-40, the poles stable at the 8 even orders below the highest);
- `ssi_cov` below: Peeters & De Roeck (1999) as written in the textbooks (Brincker &
  Ventura, Introduction to Operational Modal Analysis, 2015, §9.4): scipy.signal.decimate
  (its order-8 Chebyshev I, zero phase), unbiased correlations R_i = Y[i:]ᵀ Y[:N−i]/(N − i),
  the block Toeplitz matrix of lags 1..2p−1, its SVD, A = O_↑⁺ O_↓ and C per order, the
  same stability marks (1 % on frequency, 5 % on damping against the order below) and the
  same pick (the highest order's poles stable at the 8 orders below it);

and prints per mode the frequencies, damping ratios and MACs of both against the truth,
with each program's time. Then, as the peer of `cargo bench -p flexarm-ident --bench ssi`,
the reference's median time on 60 s × 8 channels at 1 kHz (the bench's size and settings).

Here, 1200 s, seeds 1-4: on each mode the two land within a small part of the statistical
spread of each other (5 Hz damping −2.87/−2.99 %, +4.98/+5.50 %, −2.98/−4.50 %; frequencies
within 0.02 % of each other; MACs 0.99999-1), both at the 1/√(ζωT) scatter about the truth
(3.6, 2.7, 2.1 % on damping at 1200 s); which marginal pole passes the stability marks differs
(flexarm did not find the 12 Hz mode stable for seeds 1-2, nor 5 Hz for seed 3; NumPy not 12 Hz
for seed 4). The reference's time on the bench's size: 1.2 s median (flexarm: 40 ms).
"""

import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time
import timeit

import numpy
from scipy import signal

TRUTH = [(5.0, 0.02, [0.5, 0.9, 1.3]), (12.0, 0.015, [0.8, 0.4, -0.9]), (31.0, 0.01, [0.6, -0.7, 0.3])]
BAND, Q, P, ORDERS, CONSECUTIVE = (2.0, 40.0), 5, 40, (2, 40), 8


FLEXARM = ["cargo", "run", "-q", "--release", "-p", "flexarm-cli", "--"]


def flexarm(*args):
    return subprocess.run([*FLEXARM, *args], capture_output=True, text=True, check=True).stdout


def mac(a, b):
    a, b = numpy.asarray(a, complex), numpy.asarray(b, complex)
    return abs(numpy.vdot(a, b)) ** 2 / (numpy.vdot(a, a).real * numpy.vdot(b, b).real)


def stable(previous, poles, f_tol=0.01, z_tol=0.05):
    """Each pole (f, ζ) marked against the order below: is a pole within f_tol, and is its ζ within z_tol."""
    marks = []
    for f, z in poles:
        near = [q for q in previous if abs(q[0] / f - 1) <= f_tol]
        q = min(near, key=lambda q: abs(q[0] - f)) if near else None
        marks.append(q is not None and abs(q[1] / z - 1) <= z_tol)
    return marks


def ssi_cov(fs, y, q=Q, p=P, orders=ORDERS, band=BAND, consecutive=CONSECUTIVE):
    """Textbook SSI-cov of the responses y (samples × channels): [(f Hz, ζ, shape)]."""
    y = signal.decimate(y, q, axis=0) if q > 1 else y
    fs = fs / q
    n, l = y.shape
    r = [y[i:].T @ y[: n - i] / (n - i) for i in range(2 * p)]
    toeplitz = numpy.block([[r[p + a - b] for b in range(p)] for a in range(p)])
    u, s, _ = numpy.linalg.svd(toeplitz)
    diagram, previous = [], []
    for order in range(orders[0] + orders[0] % 2, orders[1] + 1, 2):
        o = u[:, :order] * numpy.sqrt(s[:order])
        a = numpy.linalg.pinv(o[:-l]) @ o[l:]
        mu, vectors = numpy.linalg.eig(a)
        lam = numpy.log(mu.astype(complex)) * fs
        f, z = abs(lam) / (2 * numpy.pi), -lam.real / abs(lam)
        keep = (lam.imag > 0) & (z > 0) & (z < 1) & (f >= band[0]) & (f <= band[1])
        order_poles = sorted(zip(f[keep], z[keep], (o[:l] @ vectors[:, keep]).T), key=lambda t: t[0])
        poles = [(fi, zi) for fi, zi, _ in order_poles]
        diagram.append((order_poles, stable(previous, poles)))
        previous = poles
    picked = []
    for f, z, shape in diagram[-1][0]:
        column = all(
            any(m and abs(g / f - 1) <= 0.01 and abs(w / z - 1) <= 0.05 for (g, w, _), m in zip(poles, marks))
            for poles, marks in diagram[-consecutive - 1 :]
        )
        if column and not any(abs(g / f - 1) <= 0.01 for g, _, _ in picked):
            picked.append((f, z, shape))
    return picked


def nearest(modes, f0):
    """The mode within 1 % of f0, or None."""
    near = [m for m in modes if abs(m[0] / f0 - 1) <= 0.01]
    return min(near, key=lambda m: abs(m[0] - f0)) if near else None


def cell(mode, f0, z0, phi):
    if mode is None:
        return f"{'not stable':>33}"
    f, z, shape = mode
    return f"{100 * (f / f0 - 1):+7.3f} % {100 * (z / z0 - 1):+6.2f} % {mac(shape, phi):.5f}"


def bench_reference():
    """Median time (s) of ssi_cov on 60 s × 8 channels at 1 kHz (the divan bench's sizes)."""
    rng = numpy.random.default_rng(1)
    y = rng.standard_normal((60_000, 8))
    timer = timeit.Timer(lambda: ssi_cov(1000.0, y))
    return statistics.median(timer.repeat(repeat=7, number=1))


def main():
    args = sys.argv[1:]
    option = lambda name, default: args[args.index(name) + 1] if name in args else default
    duration = option("--duration-s", "1200")
    first, last = map(int, option("--seeds", "1:4").split(":"))
    keep = option("--keep", None)
    if "--flexarm" in args:
        FLEXARM[:] = [option("--flexarm", None)]
    work = pathlib.Path(keep or tempfile.mkdtemp())
    work.mkdir(parents=True, exist_ok=True)
    if "--skip-cargo" not in args:
        print(f"{duration} s at 1 kHz, 40 dB: relative errors (frequency, damping) and MAC per mode")
        print(f"{'seed':>4} {'mode':>5} | {'flexarm identify modal --method ssi':>33} | {'NumPy textbook SSI-cov':>33}")
        for seed in range(first, last + 1):
            data = work / f"test-{seed}.csv"
            flexarm("identify", "synthetic", "--out", str(data), "--duration-s", duration, "--seed", str(seed))
            start = time.perf_counter()
            out = subprocess.run(
                [*FLEXARM, "identify", "modal", "--method", "ssi",
                 "--data", str(data), "--band", f"{BAND[0]}:{BAND[1]}", "--out", str(work / f"ssi-{seed}"), "--json"],
                capture_output=True, text=True)
            ours_s = time.perf_counter() - start
            ours = [] if out.returncode else [
                (m["frequency_hz"], m["damping_ratio"], [complex(*v) for _, v in m["shape"]]) for m in json.loads(out.stdout)
            ]
            table = numpy.loadtxt(data, delimiter=",", skiprows=1)
            start = time.perf_counter()
            theirs = ssi_cov(1.0 / (table[1, 0] - table[0, 0]), table[:, 2:])
            theirs_s = time.perf_counter() - start
            for f0, z0, phi in TRUTH:
                print(f"{seed:4} {f0:5.1f} | {cell(nearest(ours, f0), f0, z0, phi)} | {cell(nearest(theirs, f0), f0, z0, phi)}")
            print(f"     time: flexarm {ours_s:.2f} s (a whole process: start, read the CSV, SSI), NumPy {theirs_s:.2f} s (SSI only)")
    print(f"NumPy SSI-cov, 60 s × 8 channels at 1 kHz (decimation {Q}, {P} block rows, orders {ORDERS[0]}-{ORDERS[1]}): "
          f"median {bench_reference():.3f} s")


if __name__ == "__main__":
    main()
