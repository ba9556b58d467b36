"""Figure and table for docs/phase2.md, "Excitation": the depth/pitch model's A12 and A13
identified on the 6-DOF UFSS flying missions/probe_quiet.toml (a 2 deg elevator PRBS leg,
then quiet level flight), with the model file's Markov time constant and others. The test
python/tests/test_markov_drift.py checks the same run.

Run: ``.venv/bin/python scripts/markov_drift.py docs/figures/markov_drift.png``
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import ufss  # noqa: E402
from ufss.data import resolve  # noqa: E402
from ufss.telemetry import file_frame  # noqa: E402

TAUS = ("inf", "1.0e6", "3600.0", "600.0")


def main(out: str) -> None:
    res = ufss.run("probe_quiet")
    frame = file_frame(res)
    legs, t = frame["leg_index"].to_numpy(), frame["time_s"].to_numpy()
    start, quiet, end = t[legs == 1][0], t[legs == 2][0], t[legs == 2][-1]
    text = Path(resolve("models", "ufss_depth")).read_text()
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "telemetry.csv"
        frame.to_csv(log, index=False)
        for tau in TAUS:
            model = Path(tmp) / f"m_{tau}.toml"
            model.write_text(text.replace("tau_s = 1.0e6", f"tau_s = {tau}"))
            r = ufss.identify(str(log), str(model), format="telemetry", trim="mean",
                              segments=[f"{start}s:{end}s"], holdout=0.0)
            h = r.history
            for ax, p in zip(axes, ("A12", "A13")):
                line, = ax.plot(h.index, h[p], label=f"tau = {tau} s")
                ax.fill_between(h.index, h[p] - h[f"{p}_sigma"], h[p] + h[f"{p}_sigma"],
                                color=line.get_color(), alpha=0.15)
                q0 = h[h.index <= quiet].iloc[-1]
                print(f"{tau:>7} {p}: quiet start {q0[p]:.4g} +- {q0[p + '_sigma']:.3g}, "
                      f"end {h[p].iloc[-1]:.4g} +- {h[p + '_sigma'].iloc[-1]:.3g}")
    for ax, p, lim in zip(axes, ("A12", "A13"), ((-12, -4), (-0.8, 0.0))):
        ax.axvspan(start, quiet, color="0.9", label="PRBS on the elevator")
        ax.set_ylim(*lim)
        ax.set_ylabel(p)
    axes[0].legend(loc="lower right", fontsize=8)
    axes[1].set_xlabel("mission time (s)")
    fig.suptitle("probe_quiet: estimates +- sigma, excited leg (shaded) then quiet level flight")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "markov_drift.png")
