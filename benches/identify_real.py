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
identified from the same 2 Hz rows without sensor noise and from perfect data (the 20 Hz truth with the exact 10 Hz commands, no noise, no
pitch rate, on a 0.05 s grid), which separates the reduced model's own error from the 2 Hz
log's. The summary: the estimates' mean and sd over the seeds against the median sigma, the
bias against the truth, coverage of the truth, of the seeds' mean and of the perfect-data
estimate, and the warnings per code. Results go to docs/identifier.md and benches/RESULTS.md.

``--amplitudes 1.5,3.5,7,12`` sweeps the manoeuvre: the setpoint steps are uniform in +-A ft
(default 8; 1.5, 3.5, 7 and 12 ft give pitch excursions of about 2, 5, 10 and 15 deg), and
one summary row per amplitude separates statistics from model error: the measured pitch
excursion, the bias of the 2 Hz estimates and of the perfect-data ones against the truth
linearization, the robust sigma (and its size relative to the estimate), the scatter over the
seeds against it, and the coverage of the truth by +-3 sigma; also what the ways of
showing model error do there: the rate check (on by default: the same log at half its rate;
the ``rate_sensitive`` warning, the reported sigma = sqrt(sigma_robust^2 + rate term^2) and
the extrapolated estimate 2 p - p_half) and the Birge-ratio scaling of the sigma by the
consistency of ``--split`` time segments (sqrt(chi2/dof) when > 1).

Needs the example binary: ``cargo build --release -p ufss-sim --example depth_control_log``.

Usage: ``.venv/bin/python benches/identify_real.py [--seeds 20] [--duration 1800] [--gate G]
[--amplitudes A1,A2,...] [--split K] [--input-hold linear]``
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
from typing import Any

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


def raw_log(truth_csv: Path, seed: int, out: Path, noise: float = 1.0) -> int:
    """The 2 Hz jittered, noisy log without pitch rate, in m and rad; returns its rows.
    ``noise`` scales :data:`NOISE` (0: the same rows without sensor noise)."""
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
        "depth_m": (s["depth_ft"].to_numpy() + noise * NOISE["depth_ft"] * rng.standard_normal(len(t)))
        * FT,
        "pitch_rad": np.radians(s["pitch_deg"].to_numpy()
                                + noise * NOISE["pitch_deg"] * rng.standard_normal(len(t))),
    }).to_csv(out, index=False, float_format="%.6g")
    return len(t)


def one_seed(tmp: Path, model: Path, truth: dict[str, float], seed: int, step_ft: float,
             duration: float, split: int, opts: dict[str, Any]) -> dict[str, object]:
    """Simulate, log and identify one flight; the row of the table."""
    from ufss.identify import identify

    tc = tmp / f"truth{seed}_{step_ft:g}.csv"
    subprocess.run([str(EXAMPLE), str(duration), str(seed), str(tc), str(step_ft)], check=True)
    log = tmp / f"log{seed}_{step_ft:g}.csv"
    n_raw = raw_log(tc, seed, log)
    # The defaults: the rate check runs (the hold is not declared) and its term is in sigma.
    r = identify(log, model, map=MAP, holdout=0.2, **opts)
    rc = r.diagnostics["rate_check"]["parameters"]
    # The same manoeuvre with perfect data: the 20 Hz truth (exact 10 Hz commands, no
    # noise, no pitch rate) on a 0.05 s grid: what the reduced model converges to on
    # this flight, i.e. its model error without the 2 Hz log's.
    gate = {k: v for k, v in opts.items() if k != "input_hold"}
    perfect = identify(tc, tmp / "ufss_depth_vehicle_2x_20hz.toml",
                       columns={"pitch_rate_dps": None}, holdout=0.2,
                       uncertainty="filter", rate_check="off", **gate)
    # The same 2 Hz rows without sensor noise: the log's sampling and held command alone.
    clean = tmp / f"clean{seed}_{step_ft:g}.csv"
    raw_log(tc, seed, clean, noise=0.0)
    r0 = identify(clean, model, map=MAP, holdout=0.2, uncertainty="filter", rate_check="off",
                  **opts)
    used = int(r.raw["rows_used"])  # rejections are counted on the identification part
    n_meas = sum(int(np.sum(~np.isnan(c.values[:used])))
                 for c in r.log.channels.values() if c.role == "output")
    rej = r.rejected / max(n_meas, 1)
    sim = r.fit["simulation"]["holdout"]
    pitch = pd.read_csv(tc)["pitch_deg"].abs()
    row: dict[str, object] = {
        "seed": seed, "step_ft": step_ft, "raw_rows": n_raw,
        "pitch_max_deg": float(pitch.max()), "pitch_p99_deg": float(pitch.quantile(0.99)),
        **{f"{n}": r.estimate[n] for n in truth},
        **{f"{n}_perfect": perfect.estimate[n] for n in truth},
        **{f"{n}_noisefree": r0.estimate[n] for n in truth},
        **{f"{n}_sigma": r.sigma[n] for n in truth},
        **{f"{n}_sigma_filter": r.sigma_filter[n] for n in truth},
        **{f"{n}_sigma_base": r.sigma_base[n] for n in truth},
        **{f"{n}_shift": rc[n]["shift"] for n in truth},
        **{f"{n}_half": rc[n]["half_rate"] for n in truth},
        **{f"{n}_shift_z": rc[n]["z"] for n in truth},
        **{f"{n}_sigma_total": rc[n]["sigma_total"] for n in truth},
        **{f"{n}_extrapolated": rc[n]["extrapolated"] for n in truth},
        "warnings": sorted({w["code"] for w in r.warnings}),
        "sim_holdout_depth": sim["depth"], "sim_holdout_pitch": sim["pitch"],
        "rejected_fraction": rej, "lockout": rej > 0.5,
    }
    if split > 1:
        # The same log cut into `split` equal time segments (state re-initialized at each):
        # the consistency check's Birge ratio sqrt(chi2/dof), the factor by which the
        # segments' disagreement says the sigmas are too small.
        t_end = float(r.log.columns()["t_s"][-1])
        cuts = [t_end * i / split for i in range(split + 1)]
        # 5 s gaps between the ranges make them separate segments.
        rs = identify(log, model, map=MAP, holdout=0.2, rate_check="off", **opts,
                      segments=[f"{a:.3f}s:{b - 5:.3f}s" for a, b in zip(cuts[:-1], cuts[1:])])
        c = rs.diagnostics.get("consistency", {})
        row["birge"] = float(c.get("sigma_scale", math.nan))
        row.update({f"{n}_split": rs.estimate[n] for n in truth})
        row.update({f"{n}_sigma_split": rs.sigma[n] for n in truth})
    return row


def summary(f: pd.DataFrame, truth: dict[str, float]) -> dict[str, object]:
    """One amplitude's numbers: bias, perfect-data bias, sigma, scatter and coverage."""
    out: dict[str, object] = {
        "step_ft": float(f["step_ft"].iloc[0]), "seeds": len(f),
        "pitch_max_deg": float(f["pitch_max_deg"].median()),
        "pitch_p99_deg": float(f["pitch_p99_deg"].median()),
        "lockouts": int(f["lockout"].sum()),
        "rate_sensitive": int(sum("rate_sensitive" in w for w in f["warnings"])),
    }
    for n in truth:
        est, sig, perf = (f[n].to_numpy(), f[f"{n}_sigma"].to_numpy(),
                          f[f"{n}_perfect"].to_numpy())
        err = np.abs(est - truth[n])
        out[n] = {
            "bias_pct": 100 * (est.mean() / truth[n] - 1),
            "perfect_bias_pct": 100 * (perf.mean() / truth[n] - 1),
            "noisefree_bias_pct": 100 * (f[f"{n}_noisefree"].mean() / truth[n] - 1),
            "sigma_pct": 100 * float(np.median(sig)) / abs(est.mean()),
            "sd_over_sigma": float(est.std(ddof=1) / np.median(sig)),
            "coverage": int(np.sum(err <= 3 * sig)),
            "coverage_filter": int(np.sum(err <= 3 * f[f"{n}_sigma_filter"].to_numpy())),
            # Without the rate term (the robust sigma alone), and with the whole shift as
            # the term (sqrt(sigma^2 + shift^2), the opt-in check's sigma_total before).
            "coverage_base": int(np.sum(err <= 3 * f[f"{n}_sigma_base"].to_numpy())),
            "coverage_whole_shift": int(np.sum(err <= 3 * np.hypot(
                f[f"{n}_sigma_base"].to_numpy(), f[f"{n}_shift"].to_numpy()))),
            "coverage_of_perfect": int(np.sum(np.abs(est - perf) <= 3 * sig)),
            # The rate check's model-error term: sqrt(sigma^2 + shift^2).
            "sigma_total_pct": 100 * float(np.median(f[f"{n}_sigma_total"])) / abs(est.mean()),
            "coverage_total": int(np.sum(err <= 3 * f[f"{n}_sigma_total"].to_numpy())),
            "extrapolated_bias_pct": 100 * (f[f"{n}_extrapolated"].mean() / truth[n] - 1),
            "extrapolated_sd_pct": 100 * float(f[f"{n}_extrapolated"].std(ddof=1)) / abs(truth[n]),
        }
        if "birge" in f:
            b = f["birge"].to_numpy()
            es, ss = f[f"{n}_split"].to_numpy(), f[f"{n}_sigma_split"].to_numpy()
            out[n].update({  # type: ignore[attr-defined]
                "birge_median": float(np.median(b)),
                "birge_sigma_pct": 100 * float(np.median(ss * b)) / abs(es.mean()),
                "coverage_split": int(np.sum(np.abs(es - truth[n]) <= 3 * ss)),
                "coverage_birge": int(np.sum(np.abs(es - truth[n]) <= 3 * ss * b)),
            })
    return out


def print_seeds(f: pd.DataFrame, truth: dict[str, float]) -> None:
    """The one-amplitude report of before (per-seed lines were printed as they ran)."""
    med = lambda c: statistics.median([v for v in f[c] if v is not None and v == v])  # noqa: E731
    inside = {n: np.abs(f[n].to_numpy() - truth[n]) <= 3 * f[f"{n}_sigma"].to_numpy()
              for n in truth}
    inside_f = {n: np.abs(f[n].to_numpy() - truth[n]) <= 3 * f[f"{n}_sigma_filter"].to_numpy()
                for n in truth}
    print(f"{len(f)} seeds: hold-out simulation fit median depth {med('sim_holdout_depth'):.1f} %,"
          f" pitch {med('sim_holdout_pitch'):.1f} % (min {f['sim_holdout_depth'].min():.1f} / "
          f"{f['sim_holdout_pitch'].min():.1f}); truth inside +-3 sigma: "
          + ", ".join(f"{n} {int(inside[n].sum())}/{len(f)}" for n in truth)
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
              f"sigma of the truth {int(inside[n].sum())}/{len(f)} (filter sigma "
              f"{int(inside_f[n].sum())}/{len(f)}), of the seeds' mean "
              f"{int(np.sum(np.abs(est - mean) <= 3 * sig))}/{len(f)}")
    cov = {n: summary(f, truth)[n] for n in truth}
    print("truth inside +-3 sigma, reported (the robust sigma with the rate term) / the robust "
          "sigma alone / with the whole shift as the term / the filter's: " + "; ".join(
              f"{n} {c['coverage']}/{len(f)}, {c['coverage_base']}/{len(f)}, "  # type: ignore[index]
              f"{c['coverage_whole_shift']}/{len(f)}, {c['coverage_filter']}/{len(f)}"  # type: ignore[index]
              for n, c in cov.items()))
    codes = sorted({c for w in f["warnings"] for c in w})
    print("warnings (seeds): " + ", ".join(
        f"{c} {sum(c in w for w in f['warnings'])}" for c in codes))


def print_sweep(rows: list[dict[str, object]], truth: dict[str, float]) -> None:
    """The amplitude sweep's table (one line per amplitude and parameter)."""
    print("step ft | pitch max (p99) deg | rate_sensitive | param | bias % | perfect-data "
          "bias % | noise-free 2 Hz bias % | sigma % of est. | sd/sigma | truth in 3 sigma (robust alone; filter) | rate check: sigma % (reported = sigma_total), truth in 3 sigma with the whole shift, extrapolated bias % (sd %) | split: Birge, "
          "in 3 sigma, Birge-scaled in 3 sigma, its sigma %")
    for s in rows:
        for n in truth:
            d = s[n]
            assert isinstance(d, dict)
            split = (f" | {d['birge_median']:.2f}, {d['coverage_split']}/{s['seeds']}, "
                     f"{d['coverage_birge']}/{s['seeds']}, {d['birge_sigma_pct']:.1f}"
                     if "birge_median" in d else "")
            print(f"{s['step_ft']:g} | {s['pitch_max_deg']:.1f} ({s['pitch_p99_deg']:.1f}) | "
                  f"{s['rate_sensitive']}/{s['seeds']} | {n} | {d['bias_pct']:+.1f} | "
                  f"{d['perfect_bias_pct']:+.1f} | {d['noisefree_bias_pct']:+.1f} | "
                  f"{d['sigma_pct']:.1f} | "
                  f"{d['sd_over_sigma']:.2f} | {d['coverage']}/{s['seeds']} "
                  f"({d['coverage_base']}/{s['seeds']}; {d['coverage_filter']}/{s['seeds']}) | "
                  f"{d['sigma_total_pct']:.1f}, "
                  f"{d['coverage_whole_shift']}/{s['seeds']}, {d['extrapolated_bias_pct']:+.1f} "
                  f"({d['extrapolated_sd_pct']:.1f}){split}", flush=True)


def main() -> int:
    """Run the study and print the table and the summary.

    Returns
    -------
    int
        Exit status.
    """
    from ufss.logs import INPUT_HOLDS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--duration", type=float, default=1800.0, help="seconds per log")
    ap.add_argument("--gate", type=float, default=None, help="gate (sigmas); default the model's")
    ap.add_argument("--amplitudes", type=str, default=None,
                    help="comma-separated setpoint step amplitudes (ft); default 8")
    ap.add_argument("--split", type=int, default=0,
                    help="also identify each log cut into K time segments (consistency, Birge)")
    ap.add_argument("--input-hold", choices=list(INPUT_HOLDS), default=None,
                    help="how the 2 Hz log's command is taken between rows (ufss.logs)")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows here")
    args = ap.parse_args()
    if not EXAMPLE.exists():
        print("build it first: cargo build --release -p ufss-sim --example depth_control_log")
        return 2
    amps = [8.0] if args.amplitudes is None else [float(a) for a in args.amplitudes.split(",")]
    opts: dict[str, Any] = {} if args.gate is None else {"gate_sigma": args.gate}
    hold = {} if args.input_hold is None else {"input_hold": args.input_hold}
    rows: list[dict[str, object]] = []
    sums: list[dict[str, object]] = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        model, truth = model_2x(tmp)
        print(f"truth (linearization): {truth}; start {({n: 2 * v for n, v in truth.items()})}")
        for amp in amps:
            part = []
            for seed in range(args.seeds):
                row = one_seed(tmp, model, truth, seed, amp, args.duration, args.split,
                               {**opts, **hold})
                part.append(row)
                print(f"A {amp:g} ft seed {seed:2d}: pitch max {row['pitch_max_deg']:5.1f} deg  "
                      + "  ".join(f"{n} {row[n]:+.4f}±{row[f'{n}_sigma']:.4f} "
                                  f"(perfect {row[f'{n}_perfect']:+.4f})" for n in truth)
                      + f"  warnings {','.join(row['warnings'])}"  # type: ignore[arg-type]
                      + (f"  Birge {row['birge']:.2f}" if "birge" in row else ""), flush=True)
            rows += part
            f = pd.DataFrame(part)
            if len(amps) == 1:
                print_seeds(f, truth)
            sums.append(summary(f, truth))
    print_sweep(sums, truth)
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "summary": sums}, indent=1,
                                        default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
