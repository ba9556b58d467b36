"""Benchmark: ``ufss identify`` end to end on a 24-hour 1 Hz log (86,400 rows).

Generates the log (simulated depth model, square-wave elevator) in a temporary directory,
then times the whole command in a fresh process (interpreter start, imports, CSV parsing,
identification, fit metrics, history CSV, figure, estimate.json), best and median of N runs.
Target: <= 1 s. Results go to benches/RESULTS.md, section "Identifier".

``--import-rate HZ`` also times the real-log path (issue #12): the same 24 h written as a log in
its own shape at HZ (10: 864,000 rows) with 0.8-1.2 x jittered times, depth in metres, pitch
in radians, no pitch-rate channel, read by ``ufss identify --map ...`` (CSV parse, column map,
resampling onto the 1 s grid, identification, outputs), end to end in a fresh process.

Each is timed with the defaults (the robust sigma and the rate check, which identifies the
log again at half its rate) and, with ``--no-plot``, without the figure and without the
rate check.

Usage: ``.venv/bin/python benches/identify_24h.py [--runs 5] [--no-plot] [--import-rate 10]``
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
    ap.add_argument("--import-rate", type=float, default=None,
                    help="also time a raw log at this rate (Hz) through the import path")
    args = ap.parse_args()
    from ufss.identify import model_path, simulate_log

    model = model_path("ufss_depth")
    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "log24h.csv"
        simulate_log(model, log, duration_s=86400.0, seed=1)
        rows = sum(1 for _ in log.open()) - 1
        print(f"log: {rows} rows, {log.stat().st_size / 1e6:.1f} MB")
        variants = [("with figure (defaults: robust sigma, rate check)", [])]
        if args.no_plot:
            variants.append(("without figure", ["--no-plot"]))
            variants.append(("without figure, --no-rate-check", ["--no-plot", "--no-rate-check"]))
            variants.append(("without figure, --uncertainty filter --no-rate-check",
                             ["--no-plot", "--uncertainty", "filter", "--no-rate-check"]))
        for label, extra in variants:
            times = []
            for i in range(args.runs):
                out = Path(d) / f"out{i}"
                cmd = [sys.executable, "-m", "ufss.cli", "identify", str(log), "--model",
                       str(model), "--out", str(out), *extra]
                t0 = time.perf_counter()
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
                times.append(time.perf_counter() - t0)
            print(
                f"ufss identify, 86,400 rows, {label}: best {min(times):.3f} s, "
                f"median {statistics.median(times):.3f} s over {args.runs} runs"
            )
        if args.import_rate:
            time_import(model, log, Path(d), args.import_rate, args.runs)
    return 0


def time_import(model: Path, log: Path, d: Path, rate: float, runs: int) -> None:
    """Write the 1 Hz log as a jittered raw log at ``rate`` and time ``ufss identify --map``."""
    import numpy as np
    import pandas as pd

    src = pd.read_csv(log)
    rng = np.random.default_rng(2)
    dt = (1.0 / rate) * rng.uniform(0.8, 1.2, size=int(len(src) * rate * 1.1))
    t = np.cumsum(dt)
    t = t[t <= src["t_s"].iloc[-1]]
    i = np.searchsorted(src["t_s"].to_numpy(), t, side="right") - 1
    raw = pd.DataFrame({
        "time": np.round(t, 3),
        "elev": src["elevator_deg"].to_numpy()[i],
        "depth_m": np.interp(t, src["t_s"], src["depth_ft"].fillna(0.0)) * 0.3048,
        "pitch_rad": np.radians(np.interp(t, src["t_s"], src["pitch_deg"].fillna(0.0))),
    })
    path = d / "raw.csv"
    raw.to_csv(path, index=False, float_format="%.8g")
    print(f"raw log: {len(raw):,} rows at {rate:g} Hz (jittered), {path.stat().st_size / 1e6:.1f} MB")
    for label, extra in [("defaults (rate check)", []), ("--no-rate-check", ["--no-rate-check"])]:
        times = []
        for k in range(runs):
            out = d / f"imp{k}{len(extra)}"
            cmd = [sys.executable, "-m", "ufss.cli", "identify", str(path), "--model",
                   str(model), "--map",
                   "time=time:s,elevator=elev:deg,depth=depth_m:m,pitch=pitch_rad:rad",
                   "--no-plot", "--out", str(out), *extra]
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            times.append(time.perf_counter() - t0)
        print(f"ufss identify --map, {len(raw):,} raw rows imported, resampled and identified, "
              f"{label}: best {min(times):.3f} s, median {statistics.median(times):.3f} s over "
              f"{runs} runs", flush=True)


if __name__ == "__main__":
    sys.exit(main())
