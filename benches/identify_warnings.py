"""Measurement behind the identifier's warning thresholds (issue #12, item 6; the table in
docs/identifier.md, "How the thresholds were set"): the diagnostics' measures
(``IdentificationResult.diagnostics["measures"]``) and the warnings raised, on logs with no
problem and on logs with a known one.

Clean: 600 s of ``ufss_depth`` and ``ufss_depth_vehicle`` simulated from the model itself
(seeds 0-4; square wave, PRBS, multisine), 60 s of each, 24 h of ``ufss_depth`` (the log
of ``benches/identify_24h.py``), the shipped example log. The simulated logs' input really
is held at the row rate, so they are read with that declared (``input_hold="zero"``: the rate
check, which cannot tell such an input moving at every row from one sampled from a faster
command, is not run; its own measurement is ``benches/identify_real.py``). Problems:
the closed-loop 6-DOF logs of ``benches/identify_real.py`` (needs its example binary), the
glider log (closed heading loop) with and without the gate, a 1 %-amplitude excitation.

Usage: ``.venv/bin/python benches/identify_warnings.py [--seeds 20]``
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import identify_real as real  # noqa: E402


def row(name: str, r: Any) -> str:
    """One line: the measures and the warning codes of a result."""
    m = r.diagnostics["measures"]
    rej = max([v for v in m["rejected_fraction"].values() if v is not None] or [0.0])
    so = max([v for v in m["sigma_over_prior"].values() if v is not None] or [0.0])
    acf = [v for o, v in m.get("residual_acf_max", {}).items()
           if v is not None and r.diagnostics["whiteness"][o]["white"] is False]
    fb = m["feedback_z"]
    return (f"{name:34s} feedback z {'n/a' if fb is None else f'{fb:5.1f}':>5}  rejected "
            f"{rej:5.3f}  |r| (not white) {max(acf) if acf else 0.0:4.2f}  sigma/prior "
            f"{so:5.3f}  pole move {m['pole_move']:4.2f}  corr "
            f"{m.get('parameter_correlation', 0.0):+5.2f}  "
            f"warnings {sorted({w['code'] for w in r.warnings})}")


def main() -> int:
    """Print one line per log.

    Returns
    -------
    int
        Exit status.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="closed-loop 6-DOF seeds")
    args = ap.parse_args()
    from ufss.identify import identify, simulate_log

    held = {"input_hold": "zero"}  # the simulated logs' input is held at the row rate

    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for m in ("ufss_depth", "ufss_depth_vehicle"):
            for seed in range(5):
                for exc in ("square", "prbs", "multisine"):
                    p = tmp / f"{m}_{exc}_{seed}.csv"
                    simulate_log(m, p, duration_s=600.0, seed=seed, excitation=exc)
                    print(row(f"clean {m} {exc} {seed}", identify(p, m, **held)), flush=True)
            p = tmp / f"{m}_short.csv"
            simulate_log(m, p, duration_s=60.0, seed=1)
            print(row(f"clean {m} 60 s", identify(p, m, holdout=0.0, **held)))
            p = tmp / f"{m}_weak.csv"
            simulate_log(m, p, duration_s=600.0, seed=1, amplitude=0.005)
            print(row(f"weak excitation {m}", identify(p, m, **held)))
        p = tmp / "day.csv"
        simulate_log("ufss_depth", p, duration_s=86400.0, seed=1)
        print(row("clean ufss_depth 24 h", identify(p, "ufss_depth", **held)))
        print(row("example / ufss_depth", identify("example", "ufss_depth")))
        print(row("example / ufss_depth_vehicle", identify("example", "ufss_depth_vehicle")))
        glider = dict(format="glider_comet", trim="mean")
        print(row("glider, gate", identify("glider_comet", "glider_heading", **glider)))
        print(row("glider, no gate", identify("glider_comet", "glider_heading",
                                              gate_sigma=None, **glider)))
        if not real.EXAMPLE.exists():
            print("closed-loop 6-DOF logs skipped: cargo build --release -p ufss-sim "
                  "--example depth_control_log")
            return 0
        model, _ = real.model_2x(tmp)
        for seed in range(args.seeds):
            tc, log = tmp / f"truth{seed}.csv", tmp / f"log{seed}.csv"
            subprocess.run([str(real.EXAMPLE), "1800", str(seed), str(tc)], check=True)
            real.raw_log(tc, seed, log)
            print(row(f"closed-loop 6-DOF seed {seed}", identify(log, model, map=real.MAP)),
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
