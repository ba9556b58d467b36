"""Cost of the Phase II gain schedule through Python: the 10 x 10 x 10 depth grid (1000 LQG
designs: ZOH, verified DARE for K, verified filter DARE for L) and its certification (every
grid point, every cell's centre and 8 random interior points per cell: 7,561 models
discretized and closed with the interpolated gains), and one lookup through the binding.

Run: ``.venv/bin/python benches/schedule_python.py [--repeat K]``. Prints a table and writes
nothing. Wall-clock best and median over K repeats on this machine.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Callable

from ufss.control import Schedule


def _time(f: Callable[[], object], repeat: int, number: int = 1) -> tuple[float, float]:
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(number):
            f()
        ts.append((time.perf_counter() - t) / number)
    return min(ts), statistics.median(ts)


def main() -> None:
    """Time and print."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    s = Schedule.compute("ufss_depth", "ufss_depth")
    rows = [
        ("grid: 1000 LQG designs (Schedule.compute)",
         _time(lambda: Schedule.compute("ufss_depth", "ufss_depth"), args.repeat)),
        ("certification: 7561 checks (Schedule.certify)",
         _time(lambda: s.certify("ufss_depth"), args.repeat)),
        ("one lookup through Python (Schedule.lookup)",
         _time(lambda: s.lookup([-8.0, -0.3, 2.5]), args.repeat, 1000)),
    ]
    print(f"{'case':48s} {'best':>10s} {'median':>10s}")
    for name, (best, med) in rows:
        unit, f = ("ms", 1e3) if best > 1e-3 else ("us", 1e6)
        print(f"{name:48s} {best * f:8.2f} {unit} {med * f:8.2f} {unit}")


if __name__ == "__main__":
    main()
