#!/usr/bin/env python3
"""LSCF parity with sdypy-EMA (PyPI) on the same FRFs, and the circle fit beside it.

    pip install sdypy-EMA numpy   # sdypy-EMA 0.31.0 here
    python3 crates/flexarm-ident/benches/compare_sdypy.py [--keep DIR]

Not in CI (it needs PyPI). It writes the virtual random test of flexarm's sample modal
model (`flexarm identify synthetic`: 240 s at 1 kHz, 40 dB, seed 2), estimates its H1 FRFs
once (`identify frf`, 40 s Hann segments, half overlap), and hands that one frf.csv to

- flexarm: `identify modal --method lscf --band 2:40 --orders 2:40` and the circle fit per band;
- sdypy-EMA: `Model(lower=2, upper=40, pol_order_high=40, frf_form="accelerance")` and
  `get_poles("lscf")`. Its `select_closest_poles` does not find the 5 and 12 Hz poles on
  these data (it returns 0 Hz for them at any of its tolerances tried, and its LSFD then
  fails), so the script takes, at its highest order, the damped pole nearest each true
  frequency: the poles are compared, not the shapes;

and prints the frequencies and damping ratios (and flexarm's MACs against the truth), with
each program's time for the modal step.
"""

import csv
import json
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy
from sdypy import EMA

TRUTH = [(5.0, 0.02, [0.5, 0.9, 1.3]), (12.0, 0.015, [0.8, 0.4, -0.9]), (31.0, 0.01, [0.6, -0.7, 0.3])]


def flexarm(*args):
    command = ["cargo", "run", "-q", "--release", "-p", "flexarm-cli", "--", *args]
    return subprocess.run(command, capture_output=True, text=True, check=True).stdout


def mac(a, b):
    a, b = numpy.asarray(a, complex), numpy.asarray(b, complex)
    return abs(numpy.vdot(a, b)) ** 2 / (numpy.vdot(a, a).real * numpy.vdot(b, b).real)


def main():
    keep = sys.argv[sys.argv.index("--keep") + 1] if "--keep" in sys.argv else None
    work = pathlib.Path(keep or tempfile.mkdtemp())
    work.mkdir(parents=True, exist_ok=True)
    data, frf_dir = work / "test.csv", work / "frf"
    flexarm("identify", "synthetic", "--out", str(data), "--seed", "2")
    flexarm("identify", "frf", "--data", str(data), "--segment-s", "40", "--overlap", "0.5", "--out", str(frf_dir))
    frf_file = frf_dir / "frf.csv"

    start = time.perf_counter()
    ours = json.loads(flexarm("identify", "modal", "--frf", str(frf_file), "--band", "2:40", "--method", "lscf", "--json"))
    ours_s = time.perf_counter() - start
    bands = ["--band", "3.5:7", "--band", "10:15", "--band", "26:36"]
    circle = json.loads(flexarm("identify", "modal", "--frf", str(frf_file), *bands, "--json"))

    with open(frf_file) as f:
        rows = list(csv.reader(f))
    header, values = rows[0], numpy.array(rows[1:], float)
    freq = values[1:, 0]  # the 0 Hz line is undefined
    responses = (len(header) - 1) // 3
    frf = numpy.array([values[1:, 1 + 3 * r] + 1j * values[1:, 2 + 3 * r] for r in range(responses)])
    start = time.perf_counter()
    model = EMA.Model(frf=frf, freq=freq, lower=2, upper=40, pol_order_high=40, frf_form="accelerance")
    model.get_poles("lscf", show_progress=False)
    sdypy_s = time.perf_counter() - start
    top = numpy.asarray(model.all_poles[-1])
    top = top[(top.imag > 0) & (top.real < 0)]
    nearest = [top[numpy.argmin(abs(abs(top) / (2 * numpy.pi) - f0))] for f0, _, _ in TRUTH]

    print("true mode          | flexarm LSCF (LSFD)             | sdypy-EMA LSCF                  | flexarm circle fit")
    for i, (f0, z0, phi) in enumerate(TRUTH):
        o, c = ours[i], circle[i]
        ours_shape = [complex(*v) for _, v in o["shape"]]
        circle_shape = [complex(*v) for _, v in c["shape"]]
        sd_f, sd_z = abs(nearest[i]) / (2 * numpy.pi), -nearest[i].real / abs(nearest[i])
        print(
            f"{f0:5.1f} Hz {100 * z0:4.2f} % | "
            f"{o['frequency_hz']:8.4f} Hz {100 * o['damping_ratio']:5.3f} % MAC {mac(ours_shape, phi):.5f} | "
            f"{sd_f:8.4f} Hz {100 * sd_z:5.3f} %                 | "
            f"{c['frequency_hz']:8.4f} Hz {100 * c['damping_ratio']:5.3f} % MAC {mac(circle_shape, phi):.5f}"
        )
    print(f"time of the LSCF step: flexarm {ours_s:.2f} s (a whole process: start, read, fit, LSFD), sdypy-EMA {sdypy_s:.2f} s (poles only)")


if __name__ == "__main__":
    main()
