"""Regenerate the shipped example identification log, ``python/ufss/data/logs/example.csv``.

The 6-DOF UFSS (``vehicles/ufss.toml``) trimmed for 5 kn at 100 ft flies a square-wave
elevator about its trim (the excitation of the paper's Fig. 10) with the shaft at trim rpm and
the rudder at trim; the UFSS sensor suite samples it at 1 Hz (noise, 12-bit A/D). Each row
holds, at ``t_s``:

- ``elevator_deg``: the elevator command about trim, held from this row to the next
  (zero-order hold); the fins follow it through their actuator dynamics;
- ``depth_ft``, ``pitch_deg``, ``pitch_rate_dps``: the depth gauge, pitch and pitch-rate
  sensors minus their trim values, the perturbations the depth/pitch models
  (``models/ufss_depth.toml``) describe.

Usage (from the checkout, after ``source scripts/setup``)::

    .venv/bin/python scripts/example_log.py python/ufss/data/logs/example.csv

The same arguments always give the same file (the sensor noise is seeded).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

import ufss

FT = 0.3048
#: What the shipped file was made with.
DEFAULTS = {"duration": 1200.0, "amplitude": 1.0, "period": 60.0, "seed": 1}


def make_log(path: Path, duration: float, amplitude: float, period: float, seed: int) -> int:
    """Simulate and write the log.

    Parameters
    ----------
    path
        The CSV to write.
    duration
        Length (s); rows at 1 Hz from 0 to ``duration - 1``.
    amplitude
        Square-wave elevator amplitude about trim (deg).
    period
        Square-wave period (s).
    seed
        Sensor-noise seed.

    Returns
    -------
    int
        Rows written.
    """
    vehicle = ufss.Vehicle.load("ufss")
    switches = np.arange(0.0, duration, period / 2.0)
    elevator = amplitude * np.where(np.arange(len(switches)) % 2 == 0, 1.0, -1.0)
    sim = ufss.simulate(vehicle, {"t": switches, "elevator": np.radians(elevator)},
                        duration=duration, step=0.05, initial="trim", speed=5.0 * 1852.0 / 3600.0,
                        depth=100.0 * FT, sensors=True, seed=seed)
    if sim.trim is None:
        raise SystemExit("example_log.py: the simulation did not start from a trim")
    depth0, pitch0 = sim.trim.x[2], sim.trim.x[4]
    sensors = sim.sensors
    t = np.asarray(sensors["depth_gauge"]["t"])
    keep = t < duration
    command = elevator[np.searchsorted(switches, t[keep], side="right") - 1]
    columns = {
        "t_s": t[keep],
        "elevator_deg": command,
        "depth_ft": (np.asarray(sensors["depth_gauge"]["v"])[keep] - depth0) / FT,
        "pitch_deg": np.degrees(np.asarray(sensors["pitch"]["v"])[keep] - pitch0),
        "pitch_rate_dps": np.degrees(np.asarray(sensors["pitch_rate"]["v"])[keep]),
    }
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(list(columns))
        for i in range(len(columns["t_s"])):
            w.writerow([_cell(columns[c][i], c) for c in columns])
    return len(columns["t_s"])


def _cell(v: float, column: str) -> str:
    if not np.isfinite(v):
        return ""  # a sensor dropout: a missing sample
    return f"{v:g}" if column in ("t_s", "elevator_deg") else f"{v:.5f}"


def main() -> None:
    """Command line: ``example_log.py OUT.csv [--duration S] [--amplitude DEG] ...``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", type=Path, help="CSV to write")
    p.add_argument("--duration", type=float, default=DEFAULTS["duration"], help="s")
    p.add_argument("--amplitude", type=float, default=DEFAULTS["amplitude"], help="deg")
    p.add_argument("--period", type=float, default=DEFAULTS["period"], help="s")
    p.add_argument("--seed", type=int, default=DEFAULTS["seed"])
    a = p.parse_args()
    n = make_log(a.out, a.duration, a.amplitude, a.period, a.seed)
    print(f"wrote {a.out} ({n} rows)")


if __name__ == "__main__":
    main()
