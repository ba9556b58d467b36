"""Benchmark: identification from realistic logs of the 6-DOF vehicle (issue #12, "What to
measure"): not the identifier's own model but the nonlinear UFSS with actuators under a
closed-loop proportional depth/pitch autopilot (10 Hz, random depth-setpoint steps, the
elevator saturating at +-15 deg), logged at 2 Hz nominal with 0.4/0.6 s jitter, sensor noise,
no pitch-rate channel, in the log's own units (m, rad) read through ``ufss.logs`` with a
column map; identified with ``models/ufss_depth_vehicle.toml`` (the vehicle's linearization at
5 kn, 100 ft: the truth) from a start 2x away from the truth, Dt = 0.5 s.

Per seed: hold-out open-loop simulation fit % (depth, pitch), whether the truth is inside +-3
sigma of each estimate (the reported, robust sigma and the filter's), the rejected fraction,
lock-out (over half the measurements rejected) and the warnings; and the same flight
identified from perfect data (the 20 Hz truth with the exact 10 Hz commands, no noise, no
pitch rate, on a 0.05 s grid), which separates the reduced model's own error from the 2 Hz
log's. The summary: the estimates' mean and sd over the seeds against the median sigma, the
bias against the truth, coverage of the truth, of the seeds' mean and of the perfect-data
estimate, and the warnings per code. Results go to docs/identifier.md and benches/RESULTS.md.

Needs the example binary: ``cargo build --release -p ufss-sim --example depth_control_log``.

Usage: ``.venv/bin/python benches/identify_real.py [--seeds 20] [--duration 1800] [--gate G]``
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "target" / "release" / "examples" / "depth_control_log"
FT = 0.3048
#: Sensor noise (1 sigma) added to the 2 Hz log: depth gauge (ft), pitch (deg).
NOISE = {"depth_ft": 0.1, "pitch_deg": 0.1}
MAP = "time=time:s,elevator=elev_cmd:deg,depth=depth_m:m,pitch=pitch_rad:rad"


def model_2x(tmp: Path) -> tuple[Path, dict[str, float]]:
    """ufss_depth_vehicle with Dt = 0.5 s and the parameters started at 2x their truth."""
    from ufss.identify import model_path

    text = model_path("ufss_depth_vehicle").read_text()
    a = re.search(r"A = \[(.*?)\n\]", text, re.S)
    assert a is not None
    rows = [[float(v) for v in r.strip().strip("[],").split(",")]
            for r in a.group(1).strip().splitlines()]
    truth = {"A12": rows[0][1], "A13": rows[0][2]}
    for name, v in truth.items():
        text = re.sub(rf"(\[parameters\.{name}\]\ninitial = )[-0-9.eE]+", rf"\g<1>{2 * v}", text)
    text = text.replace("fine_steps = 5 ", "fine_steps = 10")
    p = tmp / "ufss_depth_vehicle_2x.toml"
    p.write_text(text)
    (tmp / "ufss_depth_vehicle_2x_20hz.toml").write_text(
        text.replace("fine_steps = 10", "fine_steps = 100"))
    return p, truth


def raw_log(truth_csv: Path, seed: int, out: Path) -> int:
    """The 2 Hz jittered, noisy log without pitch rate, in m and rad; returns its rows."""
    d = pd.read_csv(truth_csv)
    rng = np.random.default_rng(seed)
    t_end = float(d["t_s"].iloc[-1])
    steps = rng.choice([0.4, 0.6], size=int(t_end / 0.4) + 2)
    t = np.concatenate([[0.0], np.cumsum(steps)])
    t = t[t <= t_end]
    idx = np.rint(t / 0.05).astype(int)  # truth rows every 0.05 s
    s = d.iloc[idx]
    pd.DataFrame({
        "time": np.round(t, 3),
        "elev_cmd": s["elevator_deg"].to_numpy(),
        "depth_m": (s["depth_ft"].to_numpy() + NOISE["depth_ft"] * rng.standard_normal(len(t)))
        * FT,
        "pitch_rad": np.radians(s["pitch_deg"].to_numpy()
                                + NOISE["pitch_deg"] * rng.standard_normal(len(t))),
    }).to_csv(out, index=False, float_format="%.6g")
    return len(t)


def main() -> int:
    """Run the study and print the table and the summary.

    Returns
    -------
    int
        Exit status.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--duration", type=float, default=1800.0, help="seconds per log")
    ap.add_argument("--gate", type=float, default=None, help="gate (sigmas); default the model's")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows here")
    args = ap.parse_args()
    if not EXAMPLE.exists():
        print("build it first: cargo build --release -p ufss-sim --example depth_control_log")
        return 2
    from ufss.identify import identify

    opts = {} if args.gate is None else {"gate_sigma": args.gate}
    rows = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        model, truth = model_2x(tmp)
        for seed in range(args.seeds):
            tc = tmp / f"truth{seed}.csv"
            subprocess.run([str(EXAMPLE), str(args.duration), str(seed), str(tc)], check=True)
            log = tmp / f"log{seed}.csv"
            n_raw = raw_log(tc, seed, log)
            r = identify(log, model, map=MAP, holdout=0.2, **opts)
            # The same manoeuvre with perfect data: the 20 Hz truth (exact 10 Hz commands, no
            # noise, no pitch rate) on a 0.05 s grid: what the reduced model converges to on
            # this flight, i.e. its model error without the 2 Hz log's.
            perfect = identify(tc, tmp / "ufss_depth_vehicle_2x_20hz.toml",
                               columns={"pitch_rate_dps": None}, holdout=0.2,
                               uncertainty="filter", **opts)
            used = int(r.raw["rows_used"])  # rejections are counted on the identification part
            n_meas = sum(int(np.sum(~np.isnan(c.values[:used])))
                         for c in r.log.channels.values() if c.role == "output")
            rej = r.rejected / max(n_meas, 1)
            inside = {n: abs(r.estimate[n] - truth[n]) <= 3 * r.sigma[n] for n in truth}
            inside_f = {n: abs(r.estimate[n] - truth[n]) <= 3 * r.sigma_filter[n]
                        for n in truth}
            sim = r.fit["simulation"]["holdout"]
            rows.append({
                "seed": seed, "raw_rows": n_raw,
                **{f"{n}": r.estimate[n] for n in truth},
                **{f"{n}_perfect": perfect.estimate[n] for n in truth},
                **{f"{n}_sigma": r.sigma[n] for n in truth},
                **{f"{n}_sigma_filter": r.sigma_filter[n] for n in truth},
                **{f"{n}_in_3sigma": inside[n] for n in truth},
                **{f"{n}_in_3sigma_filter": inside_f[n] for n in truth},
                "warnings": sorted({w["code"] for w in r.warnings}),
                "sim_holdout_depth": sim["depth"], "sim_holdout_pitch": sim["pitch"],
                "rejected_fraction": rej, "lockout": rej > 0.5,
            })
            print(f"seed {seed:2d}: " + "  ".join(
                f"{n} {r.estimate[n]:+.4f}±{r.sigma[n]:.4f} (filter {r.sigma_filter[n]:.4f}; "
                f"{'in' if inside[n] else 'OUT'})"
                for n in truth)
                + f"  sim fit hold depth {sim['depth'] or math.nan:6.1f} pitch "
                  f"{sim['pitch'] or math.nan:6.1f}  rejected {100 * rej:4.1f} %", flush=True)
        print(f"truth (linearization): {truth}; start {({n: 2 * v for n, v in truth.items()})}")
        print(r.log.summary.splitlines()[0])
    f = pd.DataFrame(rows)
    med = lambda c: statistics.median([v for v in f[c] if v is not None and v == v])  # noqa: E731
    print(f"{len(f)} seeds: hold-out simulation fit median depth {med('sim_holdout_depth'):.1f} %,"
          f" pitch {med('sim_holdout_pitch'):.1f} % (min {f['sim_holdout_depth'].min():.1f} / "
          f"{f['sim_holdout_pitch'].min():.1f}); truth inside +-3 sigma: "
          + ", ".join(f"{n} {int(f[f'{n}_in_3sigma'].sum())}/{len(f)}" for n in truth)
          + f"; lock-outs {int(f['lockout'].sum())}/{len(f)}; rejected median "
            f"{100 * med('rejected_fraction'):.1f} %")
    for n in truth:
        est, sig = f[n].to_numpy(), f[f"{n}_sigma"].to_numpy()
        mean = float(est.mean())
        perf = f[f"{n}_perfect"].to_numpy()
        print(f"{n} from perfect 20 Hz data of the same flights: mean {perf.mean():+.4f} "
              f"({100 * (perf.mean() / truth[n] - 1):+.0f} % against the linearization), "
              f"range {perf.min():+.4f} .. {perf.max():+.4f}; the 2 Hz estimate inside +-3 "
              f"sigma of it {int(np.sum(np.abs(est - perf) <= 3 * sig))}/{len(f)}")
        print(f"{n}: estimates {mean:+.4f} (mean) +- {est.std(ddof=1):.4f} (sd over seeds), "
              f"bias against the truth {mean - truth[n]:+.4f} ({100 * (mean / truth[n] - 1):+.0f} "
              f"%); sigma median {statistics.median(sig):.4f} ({100 * statistics.median(sig) / abs(mean):.1f} "
              f"% of the estimate; filter {statistics.median(f[f'{n}_sigma_filter']):.4f}); "
              f"sd / median sigma {est.std(ddof=1) / statistics.median(sig):.2f}; inside +-3 "
              f"sigma of the truth {int(f[f'{n}_in_3sigma'].sum())}/{len(f)} (filter sigma "
              f"{int(f[f'{n}_in_3sigma_filter'].sum())}/{len(f)}), of the seeds' mean "
              f"{int(np.sum(np.abs(est - mean) <= 3 * sig))}/{len(f)}")
    codes = sorted({c for w in f["warnings"] for c in w})
    print("warnings (seeds): " + ", ".join(
        f"{c} {sum(c in w for w in f['warnings'])}" for c in codes))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
