#!/usr/bin/env python3
"""Speed (and, for python-control, accuracy) of SciPy against flexarm-linear.

    pip install numpy scipy            # required
    pip install control slycot         # optional: the python-control section
    python3 crates/flexarm-linear/benches/compare_scipy.py [--markdown] [--skip-cargo]

1. Times SciPy with timeit medians on the fixture matrices of `tests/fixtures/`
   (`make_fixtures.py`): CARE and DARE at 14 and 28 states, the continuous Lyapunov
   equation and expm(A·1 ms) at 14, and the LQR/discrete LQR including the gain and the
   closed-loop poles (what `flexarm_linear::design::lqr` returns).
2. Runs `cargo bench -p flexarm-linear --bench solvers` (divan; its own seeded systems of
   the same construction with Q = I, R = I) and reads the medians.
3. Runs `cargo bench -p flexarm-linear --bench fixtures`: our solvers on exactly the
   fixture matrices SciPy was timed on.
4. Tries python-control's `lqr`/`dlqr` (Slycot and SciPy back ends) at 14 and 28 states:
   does it succeed, how large is its residual, how far is its X from the
   extended-precision reference of the fixtures.

SciPy runs with one BLAS thread (OPENBLAS_NUM_THREADS=1 etc., set before NumPy is
imported; --blas-threads N to change), as our solvers are single-threaded.
Run from anywhere; paths are relative to this file.
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import timeit
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
CRATE = HERE.parent
FIXTURES = CRATE / "tests" / "fixtures"


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--markdown", action="store_true", help="print the tables as Markdown")
    p.add_argument("--skip-cargo", action="store_true", help="SciPy and python-control only")
    p.add_argument("--blas-threads", default="1", help="BLAS threads for NumPy/SciPy (default 1)")
    return p.parse_args()


ARGS = parse_args()
for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = ARGS.blas_threads

import numpy as np  # after the thread settings
import scipy
import scipy.linalg as sla

sys.dont_write_bytecode = True  # no __pycache__ in the fixtures folder
sys.path.insert(0, str(FIXTURES))
import make_fixtures as mf  # residuals in long double


def load_cases():
    cases = {}
    for file in ("arm14.json", "arm28.json"):
        doc = json.loads((FIXTURES / file).read_text())
        for case in doc["cases"]:
            cases[case["name"]] = case
    return doc["versions"], cases


def m(v):
    return np.array(v, dtype=float)


def median_s(f):
    """Median seconds per call: autorange (≥ 0.2 s) as warm-up and to size the samples,
    then 31 samples of about 20 ms each."""
    timer = timeit.Timer(f)
    number, _ = timer.autorange()
    number = max(1, number // 10)
    return statistics.median(t / number for t in timer.repeat(repeat=31, number=number))


def scipy_problems(cases):
    """name → callable; names match the divan bench (care_flexible/14, ...)."""
    out = {}
    for name, n in (("arm14", 14), ("arm28", 28)):
        c = cases[name]
        a, b, q, r, ad, bd = (m(c[k]) for k in ("a", "b", "q", "r", "ad", "bd"))
        ql = m(c["lyap"]["q"])
        adt = a * c["dt"]

        def lqr(a=a, b=b, q=q, r=r):
            x = sla.solve_continuous_are(a, b, q, r)
            k = np.linalg.solve(r, b.T @ x)
            return x, k, np.linalg.eigvals(a - b @ k)

        def dlqr(a=ad, b=bd, q=q, r=r):
            x = sla.solve_discrete_are(a, b, q, r)
            k = np.linalg.solve(r + b.T @ x @ b, b.T @ x @ a)
            return x, k, np.linalg.eigvals(a - b @ k)

        out[f"care_flexible/{n}"] = lambda a=a, b=b, q=q, r=r: sla.solve_continuous_are(a, b, q, r)
        out[f"dare_flexible/{n}"] = lambda a=ad, b=bd, q=q, r=r: sla.solve_discrete_are(a, b, q, r)
        out[f"lqr_flexible/{n}"] = lqr
        out[f"dlqr_flexible/{n}"] = dlqr
        if n == 14:
            out[f"lyap_flexible/{n}"] = lambda a=a, q=ql: sla.solve_continuous_lyapunov(a, -q)
            out[f"expm/{n}"] = lambda x=adt: sla.expm(x)
    return out


UNITS = {"ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}


def run(cmd):
    print("$ " + " ".join(cmd), file=sys.stderr)
    proc = subprocess.run(cmd, cwd=CRATE, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        sys.stderr.write(proc.stdout + proc.stderr)
        raise SystemExit(f"{cmd[0]} failed with exit code {proc.returncode}")
    return proc.stdout


def divan_medians(bench="solvers"):
    """Parses divan's tree table: group lines `├─ care_flexible  │ …` at the left margin,
    argument rows `│  ├─ 14   fastest │ slowest │ median │ mean │ samples │ iters`."""
    text = run(["cargo", "bench", "-p", "flexarm-linear", "--bench", bench])
    out, group = {}, None
    time = r"([\d.]+) (ns|µs|us|ms|s)\s+"
    for line in text.splitlines():
        g = re.match(r"^[├╰]─ (\w+)\s+│", line)
        if g:
            group = g.group(1)
            continue
        row = re.search(rf"[├╰]─ (\d+)\s+{time}│\s+{time}│\s+{time}│", line)
        if row and group:
            value, unit = row.group(6), row.group(7)
            out[f"{group}/{row.group(1)}"] = float(value) * UNITS[unit]
    if not out:
        sys.stderr.write(text)
        raise SystemExit("could not parse the divan output")
    return out


def fixture_medians():
    return divan_medians("fixtures")


def fmt_time(s):
    if s is None:
        return "—"
    if s < 1e-3:
        return f"{s * 1e6:.1f} µs"
    return f"{s * 1e3:.3f} ms"


def fmt_ratio(a, b):
    return "—" if a is None or b is None else f"{a / b:.2f}"


def table(headers, rows, markdown):
    if markdown:
        lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
        lines += ["| " + " | ".join(row) + " |" for row in rows]
    else:
        widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(headers)]
        lines = ["  ".join(h.ljust(w) for h, w in zip(headers, widths))]
        lines.append("  ".join("-" * w for w in widths))
        lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths)) for row in rows]
    return "\n".join(lines)


def python_control(cases):
    """python-control's lqr/dlqr on the fixtures: success, residual, error vs reference."""
    try:
        import control
    except ImportError:
        return None, "python-control is not installed (pip install control)"
    try:
        import slycot

        methods = ["slycot", "scipy"]
        note = f"python-control {control.__version__}, Slycot {slycot.__version__}"
    except ImportError:
        methods = ["scipy"]
        note = f"python-control {control.__version__}, Slycot not installed"
    rows = []
    for name in ("arm14", "arm14_rigid", "arm14_cross", "arm28"):
        c = cases[name]
        a, b, q, r, ad, bd = (m(c[k]) for k in ("a", "b", "q", "r", "ad", "bd"))
        problems = []
        if "care" in c:
            problems.append(("lqr", a, b, q, r, None, c["care"]))
            problems.append(("dlqr", ad, bd, q, r, None, c["dare"]))
        else:
            cn, dn = c["care_n"], c["dare_n"]
            problems.append(("lqr N", a, b, m(cn["q"]), m(cn["r"]), m(cn["n"]), cn))
            problems.append(("dlqr N", ad, bd, m(dn["q"]), m(dn["r"]), m(dn["n"]), dn))
        for kind, aa, bb, qq, rr, nn, rec in problems:
            discrete = kind.startswith("dlqr")
            solver = control.dlqr if discrete else control.lqr
            residual = mf.dare_residual if discrete else mf.care_residual
            x_ref = m(rec["x_ref"])
            for method in methods:

                def call(solver=solver, aa=aa, bb=bb, qq=qq, rr=rr, nn=nn, method=method):
                    if nn is None:
                        return solver(aa, bb, qq, rr, method=method)
                    return solver(aa, bb, qq, rr, nn, method=method)

                label = f"{name} {kind}"
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("error")
                        _, x, _ = call()
                except Exception as e:  # noqa: BLE001  (report whatever it raises)
                    message = " ".join(str(e).split())
                    rows.append([label, method, f"fails: {type(e).__name__}: {message[:72]}…", "—", "—", "—"])
                    continue
                res = mf.rel_residual(residual(aa, bb, qq, rr, x, nn))
                err = np.linalg.norm(x - x_ref) / np.linalg.norm(x_ref)
                rows.append([label, method, "ok", f"{res:.1e}", f"{err:.1e}", fmt_time(median_s(call))])
    return rows, note


def main():
    versions, cases = load_cases()
    md = ARGS.markdown
    print(
        f"NumPy {np.__version__}, SciPy {scipy.__version__} (fixtures made with SciPy "
        f"{versions['scipy']}), BLAS threads {ARGS.blas_threads}, {os.cpu_count()} CPUs\n"
    )
    problems = scipy_problems(cases)
    scipy_t = {}
    for key, f in problems.items():
        print(f"timing SciPy {key} ...", file=sys.stderr)
        scipy_t[key] = median_s(f)
    divan, fixture = ({}, {}) if ARGS.skip_cargo else (divan_medians(), fixture_medians())

    rows = []
    for key in problems:
        s, d, f = scipy_t[key], divan.get(key), fixture.get(key)
        rows.append([key, fmt_time(s), fmt_time(d), fmt_ratio(d, s), fmt_time(f), fmt_ratio(f, s)])
    headers = [
        "case",
        "SciPy median",
        "ours: divan bench",
        "ours/SciPy",
        "ours: same matrices",
        "ours/SciPy",
    ]
    print(table(headers, rows, md))
    print(
        "\nratio < 1: flexarm-linear is faster. 'divan bench' = cargo bench --bench solvers (its own "
        "seeded systems, Q = I, R = I; it has no expm case); 'same matrices' = the fixture "
        "matrices SciPy was timed on (cargo bench --bench fixtures).\n"
    )

    rows, note = python_control(cases)
    print(note)
    if rows:
        headers = ["problem", "back end", "result", "residual", "‖X − X_ref‖/‖X_ref‖", "median"]
        print(table(headers, rows, md))
        print(
            "\nresidual: flexarm-linear's normwise relative residual, in long double; X_ref: the "
            "extended-precision reference of the fixtures."
        )


if __name__ == "__main__":
    main()
