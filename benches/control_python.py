"""Cost of the verified DARE through Python, against SciPy, in the same run.

The paper's depth/pitch model (``models/ufss_depth.toml``, eq. (1)) sampled at 1 s (Phi =
exp(A h) and Gamma by the matrix exponential, here ``scipy.linalg.expm`` of the augmented
matrix), Q = I, R = 1: ``ufss.control.dare`` (doubling + verification, f64 and f32) and
``ufss.control.dlqr`` against ``scipy.linalg.solve_discrete_are`` (with OpenBLAS's threads
and with one thread; the ratio is taken against the faster).

Run: ``.venv/bin/python benches/control_python.py [--calls N] [--repeat K]``. Prints a table
and writes nothing. Timings are wall-clock medians over K repeats of N calls on this machine.
"""

from __future__ import annotations

import argparse
import statistics
import time
import tomllib
from pathlib import Path
from typing import Callable

import numpy as np
import scipy.linalg as sl
from threadpoolctl import threadpool_limits

from ufss.control import dare, dlqr

MODEL = Path(__file__).resolve().parent.parent / "models" / "ufss_depth.toml"


def depth_model(h: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Phi and Gamma of the depth/pitch model over a step of ``h`` seconds."""
    m = tomllib.loads(MODEL.read_text())
    a = np.array(m["A"], dtype=float)
    b = np.array(m["B"], dtype=float)
    n, k = b.shape
    c = np.zeros((n + k, n + k))
    c[:n, :n] = a
    c[:n, n:] = b
    e = sl.expm(c * h)
    return e[:n, :n], e[:n, n:]


def median_time(f: Callable[[], object], calls: int, repeat: int) -> float:
    """Median over ``repeat`` runs of the mean time of one of ``calls`` calls."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(calls):
            f()
        times.append((time.perf_counter() - t) / calls)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    phi, gam = depth_model()
    q, r = np.eye(5), np.eye(1)
    xs = sl.solve_discrete_are(phi, gam, q, r)
    x = dare(phi, gam, q, r)[0]
    print(f"agreement with SciPy: {np.linalg.norm(x - xs) / np.linalg.norm(xs):.1e}")
    sp_calls = max(args.calls // 10, 50)
    t_sp_threads = median_time(lambda: sl.solve_discrete_are(phi, gam, q, r), sp_calls,
                               args.repeat)
    # OpenBLAS threads slow SciPy's small LAPACK calls down on a loaded machine: the faster of
    # the two is the reference.
    with threadpool_limits(1):
        t_sp = median_time(lambda: sl.solve_discrete_are(phi, gam, q, r), sp_calls, args.repeat)
    rows = [("scipy.linalg.solve_discrete_are (BLAS threads)", t_sp_threads),
            ("scipy.linalg.solve_discrete_are (1 thread)", t_sp)]
    t_sp = min(t_sp, t_sp_threads)
    for dtype in ("f64", "f32"):
        rows.append((f"ufss.control.dare ({dtype})",
                     median_time(lambda: dare(phi, gam, q, r, dtype=dtype), args.calls, args.repeat)))
    rows.append(("ufss.control.dlqr (f64)",
                 median_time(lambda: dlqr(phi, gam, q, r), args.calls, args.repeat)))
    print(f"5-state 1-input DARE; median of {args.repeat} x {args.calls} calls")
    print(f"{'solver':48s} {'us/call':>10s} {'vs SciPy':>10s}")
    for name, t in rows:
        print(f"{name:48s} {t * 1e6:10.2f} {t_sp / t:9.1f}x")


if __name__ == "__main__":
    main()
