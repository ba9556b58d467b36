"""Per-step and batch cost of the U-D filter through Python, against FilterPy.

The same 7-state, 3-measurement problem for every filter: a stable coupled transition, noise on
states 0 and 3 (the seed paper's Gamma pattern), measurements of states 4, 2 and 1 (depth,
pitch, pitch rate). FilterPy's ``KalmanFilter.predict()`` + ``update(z)`` per step is the
reference; ours is ``predict(Phi, G, q)`` + ``update(z, H, r)`` per step, and ``run(...)`` for
the whole sequence in one call.

Run: ``.venv/bin/python benches/ud_python.py [--steps N] [--repeat K]``. Prints a table and
writes nothing. Timings are wall-clock medians over K repeats on this machine.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Callable

import numpy as np

from ufss.ud import UDFilter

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


def median_time(fn: Callable[[], None], repeat: int) -> float:
    """Median wall time of ``fn`` over ``repeat`` runs, in seconds."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    """Measure and print the comparison."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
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
    t_fp = median_time(filterpy_loop, args.repeat) / fp_steps
    rows = [("FilterPy KalmanFilter predict+update", t_fp)]
    for dtype in ("f64", "f32"):
        rows.append((f"UDFilter predict+update per step ({dtype})", median_time(ud_loop(dtype), args.repeat) / steps))
        rows.append((f"UDFilter.run batch ({dtype})", median_time(ud_batch(dtype), args.repeat) / steps))
    print(f"{N} states, {M} measurements per step; {steps} steps (FilterPy {fp_steps}); median of {args.repeat}")
    print(f"{'filter':48s} {'us/step':>10s} {'vs FilterPy':>12s}")
    for name, t in rows:
        print(f"{name:48s} {t * 1e6:10.3f} {t_fp / t:11.1f}x")


if __name__ == "__main__":
    main()
