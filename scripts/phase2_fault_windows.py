"""Depth error and pitch in the windows of ``scenarios/phase2_faults.toml``: a faulted run
against the same mission flown without faults (docs/ccs.md, "Scenario files").

Usage::

    scripts/ufss run survey --scenario phase2_faults --out /tmp/p2
    scripts/ufss run survey --out /tmp/clean
    .venv/bin/python scripts/phase2_fault_windows.py /tmp/p2 /tmp/clean

Reads each run's ``telemetry.csv`` (one row per CCS cycle; a row's command is the one given at
that time, held until the next row: zero-order hold). Depth error is truth minus command.
"""

from __future__ import annotations

import math
import sys

import pandas as pd

#: (start s, end s, what): the windows reported.
WINDOWS = [
    (400, 480, "NaN depth, 400-420 s"),
    (600, 720, "pitch wild points, 600-660 s"),
    (800, 1000, "port elevator jammed, 800-950 s"),
    (1650, 1950, "after the hydrodynamic change, 1650 s"),
    (2500, 2600, "after the buoyancy change, 2500 s"),
    (2600, 2900, "the step to 300 ft, 2600 s"),
]


def window_stats(tel: pd.DataFrame, t0: float, t1: float) -> str:
    """Depth error max and RMS (ft) and the largest pitch (deg) over ``t0 <= t < t1``."""
    w = tel[(tel.time_s >= t0) & (tel.time_s < t1)]
    e = w.depth_ft - w.depth_cmd_ft
    rms = math.sqrt(float((e * e).mean()))
    return (f"depth error max {e.abs().max():6.2f} ft rms {rms:5.2f} ft, "
            f"|pitch| max {w.pitch_deg.abs().max():5.2f} deg")


def main(argv: list[str]) -> int:
    """Print one line per window for the faulted and the clean run."""
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    faulted, clean = (pd.read_csv(f"{d}/telemetry.csv") for d in argv)
    for t0, t1, what in WINDOWS:
        print(f"{what:40s} faulted: {window_stats(faulted, t0, t1)} | "
              f"clean: {window_stats(clean, t0, t1)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
