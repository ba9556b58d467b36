"""Benchmark: ``ufss identify`` end to end on a 24-hour 1 Hz log (86,400 rows).

Generates the log (simulated depth model, square-wave elevator) in a temporary directory,
then times the whole command in a fresh process (interpreter start, imports, CSV parsing,
identification, fit metrics, history CSV, figure, estimate.json), best and median of N runs.
Target: <= 1 s. Results go to benches/RESULTS.md, section "Identifier".

Usage: ``.venv/bin/python benches/identify_24h.py [--runs 5] [--no-plot]``
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    """Run the benchmark and print the timings.

    Returns
    -------
    int
        Exit status.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--no-plot", action="store_true", help="also time without the figure")
    args = ap.parse_args()
    from ufss.identify import model_path, simulate_log

    model = model_path("ufss_depth")
    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "log24h.csv"
        simulate_log(model, log, duration_s=86400.0, seed=1)
        rows = sum(1 for _ in log.open()) - 1
        print(f"log: {rows} rows, {log.stat().st_size / 1e6:.1f} MB")
        variants = [("with figure", [])]
        if args.no_plot:
            variants.append(("without figure", ["--no-plot"]))
        for label, extra in variants:
            times = []
            for i in range(args.runs):
                out = Path(d) / f"out{i}"
                cmd = [sys.executable, "-m", "ufss.cli", "identify", str(log), "--model",
                       str(model), "--out", str(out), *extra]
                t0 = time.perf_counter()
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
                times.append(time.perf_counter() - t0)
            print(
                f"ufss identify, 86,400 rows, {label}: best {min(times):.3f} s, "
                f"median {statistics.median(times):.3f} s over {args.runs} runs"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
