"""Per-step and batch cost of the U-D filter through Python, against FilterPy.

The same 7-state, 3-measurement problem for every filter: a stable coupled transition, noise on
states 0 and 3 (the seed paper's Gamma pattern), measurements of states 4, 2 and 1 (depth,
pitch, pitch rate). FilterPy's ``KalmanFilter.predict()`` + ``update(z)`` per step is the
reference; ours is ``predict(Phi, G, q)`` + ``update(z, H, r)`` per step, and ``run(...)`` for
the whole sequence in one call.

Run: ``.venv/bin/python benches/ud_python.py [--steps N] [--repeat K]``. Prints a table and
writes nothing. Times are the process's CPU time (``time.process_time``: on a shared machine
the wall clock also counts the time other processes hold the core), and the variants run
interleaved, one of each per round, so a load change hits them alike; each time is the median
over K rounds, and the ratio to FilterPy is the median of the per-round ratios (with its range
over the rounds). ``--wall`` times the wall clock instead. BLAS is pinned to one
thread before numpy loads: the 7 x 7 products are far below OpenBLAS's threading threshold, and
its idle worker threads would otherwise spin on the cores the filters run on.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import Callable

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402 (after the thread settings)

from ufss.ud import UDFilter  # noqa: E402

N, M = 7, 3


def problem(steps: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Build the benchmark problem and a measurement sequence."""
    rng = np.random.default_rng(seed)
    phi = 0.95 * np.eye(N) + rng.uniform(-0.005, 0.005, (N, N)) * (1 - np.eye(N))
    g = np.zeros((N, 2))
    g[0, 0] = 1.0
    g[3, 1] = 1.0
    q = np.array([1e-3, 2e-3])
    h = np.zeros((M, N))
    h[0, 4] = h[1, 2] = h[2, 1] = 1.0
    r = np.array([0.1, 0.01, 0.01])
    z = rng.normal(size=(steps, M))
    return {"Phi": phi, "G": g, "q": q, "H": h, "r": r, "z": z}


def once(fn: Callable[[], None], clock: Callable[[], float]) -> float:
    """Time of one call of ``fn`` on ``clock``, in seconds."""
    t0 = clock()
    fn()
    return clock() - t0


def main() -> None:
    """Measure and print the comparison."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--wall", action="store_true", help="time the wall clock, not CPU time")
    args = ap.parse_args()
    p = problem(args.steps)
    steps = args.steps

    from filterpy.kalman import KalmanFilter

    def filterpy_loop() -> None:
        kf = KalmanFilter(dim_x=N, dim_z=M)
        kf.F = p["Phi"]
        kf.Q = p["G"] @ np.diag(p["q"]) @ p["G"].T
        kf.H = p["H"]
        kf.R = np.diag(p["r"])
        kf.P = np.eye(N)
        kf.x = np.zeros((N, 1))
        for k in range(min(steps, 2000)):
            kf.predict()
            kf.update(p["z"][k])

    def ud_loop(dtype: str) -> Callable[[], None]:
        def go() -> None:
            f = UDFilter(np.zeros(N), np.eye(N), dtype=dtype)
            phi, g, q, h, r, z = p["Phi"], p["G"], p["q"], p["H"], p["r"], p["z"]
            for k in range(steps):
                f.predict(phi, g, q)
                f.update(z[k], h, r)

        return go

    def ud_batch(dtype: str) -> Callable[[], None]:
        def go() -> None:
            f = UDFilter(np.zeros(N), np.eye(N), dtype=dtype)
            f.run(p["Phi"], p["G"], p["q"], p["z"], p["H"], p["r"])

        return go

    fp_steps = min(steps, 2000)
    variants: list[tuple[str, Callable[[], None], int]] = [
        ("FilterPy KalmanFilter predict+update", filterpy_loop, fp_steps)]
    for dtype in ("f64", "f32"):
        variants.append((f"UDFilter predict+update per step ({dtype})", ud_loop(dtype), steps))
        variants.append((f"UDFilter.run batch ({dtype})", ud_batch(dtype), steps))
    per_step: dict[str, list[float]] = {name: [] for name, _, _ in variants}
    clock = time.perf_counter if args.wall else time.process_time
    for _ in range(args.repeat):
        for name, fn, k in variants:
            per_step[name].append(once(fn, clock) / k)
    fp = per_step[variants[0][0]]
    print(f"{N} states, {M} measurements per step; {steps} steps (FilterPy {fp_steps}); "
          f"median of {args.repeat} interleaved rounds, {'wall' if args.wall else 'CPU'} time")
    print(f"{'filter':48s} {'us/step':>10s} {'vs FilterPy':>12s} {'(range)':>14s}")
    for name, _, _ in variants:
        ts = per_step[name]
        ratios = [f / t for f, t in zip(fp, ts)]
        print(f"{name:48s} {statistics.median(ts) * 1e6:10.3f} {statistics.median(ratios):11.1f}x"
              f" {min(ratios):6.1f}-{max(ratios):.1f}x")


if __name__ == "__main__":
    main()
