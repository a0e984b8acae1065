#!/usr/bin/env python3
"""FRF estimation in SciPy beside flexarm-ident, on the size of issue 12's goal:
60 s of a force and 8 responses at 1 kHz, the analyser preset of §5.1.2 (4 s Hann
records, no overlap, the mean removed: 15 averages of 4000 samples), H1 = Pxy/Pxx
and the coherence for every response.

    pip install numpy scipy
    python3 crates/flexarm-ident/benches/compare_scipy.py [--skip-cargo]

It prints
1. SciPy's median time (timeit, one BLAS thread irrelevant here: FFTs are pocketfft)
   for `welch` of the force, then `csd`, `welch` and `coherence` per response (what a
   SciPy user writes), and for the leaner `csd` + `welch` per response with the
   coherence from them;
2. flexarm's median from `cargo bench -p flexarm-ident --bench spectra` (divan), the
   same sizes and settings (its signals are its own; the cost does not depend on
   the values), and the ratios;
3. the parity on equal signals: `cargo test -p flexarm-ident --test scipy_reference`
   with its worst differences, relative to each array's largest value.
"""

import re
import statistics
import subprocess
import sys
import timeit

import numpy
from scipy import signal

FS = 1000.0
SECONDS = 60
RESPONSES = 8
KW = dict(fs=FS, window="hann", nperseg=4000, noverlap=0, detrend="constant")


def signals():
    rng = numpy.random.default_rng(1)
    force = rng.uniform(-0.5, 0.5, int(FS * SECONDS))
    responses = [0.5 * numpy.roll(force, -c) + numpy.sin(0.01 * numpy.arange(force.size) * (c + 1)) for c in range(RESPONSES)]
    return force, responses


def everything(force, responses):
    _, pxx = signal.welch(force, **KW)
    out = []
    for y in responses:
        _, pxy = signal.csd(force, y, **KW)
        _, cxy = signal.coherence(force, y, **KW)
        out.append((pxy / pxx, cxy))
    return out


def lean(force, responses):
    _, pxx = signal.welch(force, **KW)
    out = []
    for y in responses:
        _, pxy = signal.csd(force, y, **KW)
        _, pyy = signal.welch(y, **KW)
        out.append((pxy / pxx, numpy.abs(pxy) ** 2 / (pxx * pyy)))
    return out


def median_s(function, *args):
    timer = timeit.Timer(lambda: function(*args))
    number, _ = timer.autorange()
    return statistics.median(t / number for t in timer.repeat(repeat=15, number=number))


def divan_median_ms(output, name):
    line = next(l for l in output.splitlines() if name in l)
    value, unit = re.findall(r"([0-9.]+) (ns|µs|ms|s)\b", line)[2]
    return float(value) * {"ns": 1e-6, "µs": 1e-3, "ms": 1.0, "s": 1e3}[unit]


def main():
    force, responses = signals()
    scipy_all = median_s(everything, force, responses) * 1e3
    scipy_lean = median_s(lean, force, responses) * 1e3
    print(f"SciPy welch+csd+coherence per response:                {scipy_all:8.2f} ms")
    print(f"SciPy welch+csd per response, coherence from them:      {scipy_lean:8.2f} ms")
    if "--skip-cargo" in sys.argv:
        return
    bench = subprocess.run(
        ["cargo", "bench", "-p", "flexarm-ident", "--bench", "spectra"], capture_output=True, text=True, check=True
    ).stdout
    ours = divan_median_ms(bench, "frf_60s_8_channels_1khz")
    print(f"flexarm-ident cross_spectra + H1 + coherence:           {ours:8.2f} ms")
    print(f"ratio SciPy / flexarm: {scipy_all / ours:.1f} (welch+csd+coherence), {scipy_lean / ours:.1f} (lean)")
    parity = subprocess.run(
        ["cargo", "test", "-q", "-p", "flexarm-ident", "--test", "scipy_reference", "--", "--nocapture"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    print("\nparity on equal signals (tests/scipy_reference.rs):")
    print("\n".join(l for l in parity.splitlines() if "worst" in l))


if __name__ == "__main__":
    main()
