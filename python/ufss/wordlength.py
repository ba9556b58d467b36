"""The word-length study: U-D against the covariance forms, in f64 and f32.

Part 1 is the ill-conditioned measurement update of ``shared/reference/test-problems.md`` §1
(Dyer & McReynolds; Grewal & Andrews) swept over ``d`` in f64, f32 and the two 16-bit
floating-point words (IEEE binary16, bfloat16); part 2 a long 1 Hz run of a poorly
observable parameter-augmented depth/pitch model in f32 against an f64 U-D reference. The
numerics are in Rust (``ufss_sim::studies::wordlength``); this module tabulates and plots.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import _core

#: The long-run cases: parameter correlation time (None: random constants, tau = inf; a
#: finite tau: the seed paper's first-order Markov parameter model).
LONG_RUN_CASES: dict[str, float | None] = {
    "random constants": None,
    "Markov, tau = 1 h": 3600.0,
}

METHOD_LABEL = {"ud": "U-D (Bierman/Thornton)", "conventional": "conventional P - KHP", "joseph": "Joseph"}


@dataclass
class WordlengthStudy:
    """Results of :func:`run`.

    Attributes
    ----------
    ill
        One row per (method, dtype, d) of the ill-conditioned sweep.
    long
        One row per (case, method, dtype, checkpoint) of the long runs.
    long_summary
        One row per (case, filter) of the long runs.
    final_condition
        Condition number of the reference covariance at the end of each long-run case.
    steps
        Steps of the long run.
    """

    ill: pd.DataFrame
    long: pd.DataFrame
    long_summary: pd.DataFrame
    final_condition: dict[str, float]
    steps: int
    meta: dict[str, Any] = field(default_factory=dict)

    def ill_table(self) -> pd.DataFrame:
        """Per filter: the smallest d still handled and where it broke.

        Returns
        -------
        pandas.DataFrame
            Columns ``method``, ``dtype``, ``smallest_d_pd`` (smallest d whose posterior is
            positive definite with every larger d also so), ``smallest_d_thin_1pct`` (likewise,
            thin-direction variance within 1 %), ``first_d_not_pd``, ``first_d_failed``.
        """
        rows = []
        for (m, w), g in self.ill.groupby(["method", "dtype"], sort=False):
            g = g.sort_values("d", ascending=False)

            def run_until(ok: pd.Series) -> float:
                bad = np.flatnonzero(~ok.to_numpy())
                upto = g["d"].to_numpy()[: bad[0]] if bad.size else g["d"].to_numpy()
                return float(upto.min()) if upto.size else float("nan")

            not_pd = g.loc[~g["positive_definite"], "d"]
            failed = g.loc[g["failed"], "d"]
            rows.append(
                {
                    "method": m,
                    "dtype": w,
                    "smallest_d_pd": run_until(g["positive_definite"]),
                    "smallest_d_thin_1pct": run_until(g["thin_rel_err"].fillna(np.inf) < 0.01),
                    "first_d_not_pd": float(not_pd.max()) if len(not_pd) else float("nan"),
                    "first_d_failed": float(failed.max()) if len(failed) else float("nan"),
                }
            )
        return pd.DataFrame(rows)

    def report(self) -> str:
        """Plain-text tables of both parts, as ``ufss wordlength`` prints them."""
        lines = ["Ill-conditioned update (test-problems.md §1), d = 2^-k:"]
        t = self.ill_table()
        lines.append(
            f"  {'filter':24s} {'word':4s} {'smallest d PD':>14s} {'smallest d thin<1%':>19s} "
            f"{'first d not PD':>15s} {'first d S<=0':>13s}"
        )
        for r in t.to_dict("records"):
            lines.append(
                f"  {METHOD_LABEL[r['method']]:24s} {r['dtype']:4s} {r['smallest_d_pd']:14.2e} "
                f"{r['smallest_d_thin_1pct']:19.2e} {r['first_d_not_pd']:15.2e} "
                f"{r['first_d_failed']:13.2e}"
            )
        lines.append("")
        lines.append(
            f"Long runs: {self.steps:,} steps at 1 Hz of a 7-state depth/pitch model with two poorly "
            "observable parameters, each filter against an f64 U-D reference:"
        )
        for case, g in self.long_summary.groupby("case", sort=False):
            lines.append(f"  parameters as {case} (final condition number of P "
                         f"{self.final_condition[str(case)]:.2e}):")
            lines.append(
                f"    {'filter':24s} {'word':4s} {'max P_ii rel err':>16s} {'max thin rel err':>16s} "
                f"{'max |x-xref|/sd':>15s} {'max asymmetry':>13s} {'first not PD':>12s} {'S<=0 at':>9s}"
            )
            for r in g.to_dict("records"):
                npd = "never" if pd.isna(r["first_not_pd_step"]) else f"{int(r['first_not_pd_step']):,}"
                fail = "never" if pd.isna(r["failed_at_step"]) else f"{int(r['failed_at_step']):,}"
                lines.append(
                    f"    {METHOD_LABEL[r['method']]:24s} {r['dtype']:4s} "
                    f"{r['max_P_diag_rel_err']:16.2e} {r['max_thin_rel_err']:16.2e} "
                    f"{r['max_x_dev_sigma']:15.2e} {r['max_asymmetry']:13.2e} {npd:>12s} {fail:>9s}"
                )
        return "\n".join(lines)

    def plot(self, path: Path | str | None = None) -> Any:
        """Draw the study's four panels.

        Parameters
        ----------
        path
            Write the figure here (PNG) when given.

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(2, 2, figsize=(13, 9))
        styles = {"f64": "-", "f32": "--", "f16": ":", "bf16": "-."}
        colors = {"ud": "C0", "conventional": "C3", "joseph": "C1"}
        for (method, word), g in self.ill.groupby(["method", "dtype"], sort=False):
            m, w = str(method), str(word)
            g = g.sort_values("d")
            lab = f"{METHOD_LABEL[m]} {w}"
            for a, col in ((ax[0, 0], "thin_rel_err"), (ax[0, 1], "P_rel_err")):
                y = g[col].clip(lower=1e-17)
                a.loglog(g["d"], y, styles[w], color=colors[m], label=lab, marker=".", ms=3)
                bad = g[~g["positive_definite"] | g["failed"]]
                if len(bad):
                    a.loglog(bad["d"], np.full(len(bad), 2e2), "x", color=colors[m], ms=5)
        for a, title in (
            (ax[0, 0], "ill-conditioned update: thin-direction variance, relative error"),
            (ax[0, 1], "ill-conditioned update: max |P - P_exact| / max |P_exact|"),
        ):
            for eps, w in (
                (np.finfo(np.float64).eps, "f64"),
                (np.finfo(np.float32).eps, "f32"),
                (np.finfo(np.float16).eps, "f16"),
                (2.0**-7, "bf16"),
            ):
                a.axvline(np.sqrt(eps), color="0.6", lw=0.8, ls=styles[w])
            a.set_xlabel("d")
            a.set_title(title, fontsize=10)
            a.set_ylim(1e-17, 1e3)
            a.grid(True, which="major", alpha=0.3)
        ax[0, 0].text(0.98, 0.03, "x (top): not positive definite or S <= 0\ngrey: sqrt(eps); f64 -, f32 --, f16 :, bf16 -.", transform=ax[0, 0].transAxes, ha="right", va="bottom", fontsize=8)
        ax[0, 0].legend(fontsize=7, loc="lower left")
        case_styles = dict(zip(self.long["case"].unique(), ["-", ":", "-."]))
        f32 = self.long[self.long["dtype"] == "f32"]
        for (case, m), g in f32.groupby(["case", "method"], sort=False):
            lab = f"{METHOD_LABEL[m]} f32, {case}"
            ls = case_styles[case]
            ax[1, 0].loglog(g["step"], g["P_diag_rel_err"].clip(lower=1e-17), ls, color=colors[m], label=lab)
            ax[1, 1].loglog(g["step"], g["x_dev_sigma"].clip(lower=1e-17), ls, color=colors[m], label=lab)
            bad = g[~g["positive_definite"]]
            if len(bad):
                ax[1, 0].loglog(bad["step"], bad["P_diag_rel_err"].clip(lower=1e-17), "x", color=colors[m], ms=4)
        ax[1, 0].set_title("long runs, f32: max_i |P_ii - Pref_ii| / Pref_ii against f64 U-D (x: not PD)", fontsize=10)
        ax[1, 1].set_title("long runs, f32: max_i |x_i - xref_i| / sqrt(Pref_ii)", fontsize=10)
        for a in ax[1]:
            a.set_xlabel("step (1 s)")
            a.grid(True, alpha=0.3)
            a.legend(fontsize=7)
        fig.suptitle("UFSS word-length study (ufss wordlength)")
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=110)
        return fig


def run(steps: int = 1_000_000, check_every: int = 10_000, seed: int = 0, k_max64: int = 50, k_max32: int = 24) -> WordlengthStudy:
    """Run both parts of the study.

    Parameters
    ----------
    steps
        Length of the long run (1 s steps).
    check_every
        Checkpoint spacing of the long run, in steps.
    seed
        Seed of the long run's truth and measurement noise.
    k_max64, k_max32
        The sweep runs d = 2^-1 .. 2^-k_max in each word.

    Returns
    -------
    WordlengthStudy
        Tables and summary.
    """
    ill = pd.DataFrame(_core.wordlength_ill_conditioned(k_max64, k_max32))
    frames, summaries, conds = [], [], {}
    for case, tau in LONG_RUN_CASES.items():
        cols, summary, cond = _core.wordlength_long_run(steps, check_every, seed, parameter_tau_s=tau)
        frames.append(pd.DataFrame(cols).assign(case=case))
        summaries.append(pd.DataFrame(summary).assign(case=case))
        conds[case] = cond
    long = pd.concat(frames, ignore_index=True)
    long_summary = pd.concat(summaries, ignore_index=True)
    first = ["case"]
    return WordlengthStudy(
        ill=ill,
        long=long[first + [c for c in long.columns if c not in first]],
        long_summary=long_summary[first + [c for c in long_summary.columns if c not in first]],
        final_condition=conds,
        steps=steps,
        meta={"seed": seed, "check_every": check_every},
    )
