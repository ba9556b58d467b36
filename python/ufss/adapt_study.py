"""The adaptive-control study (issue #10, item 14; docs/adapt-study.md): the study table, its
goals and its figure from the runs of an ``adapt`` campaign (:mod:`ufss.campaign.adapt_kind`).

:func:`study` runs the campaign (the engine: workers, seeds, resumption, replay commands) and
writes, next to ``runs.parquet``:

``study.json``
    ``{"campaign", "judged", "rows": [...], "goals": [...]}``: one row per scenario x truth
    case x speed x controller with the metrics (paper units: ft, deg, s) and the LQ cost
    relative to the oracle's, and every goal with its status (``pass``, ``fail`` or ``not
    measured``, with why), decided from the rows, never written by hand.
``study.md``
    The same as markdown tables.
``study.png``
    The LQ cost relative to the oracle per truth case and controller, and the scheduled
    parameters' estimates with +-sigma bands against the truth linearization for one case.

The goals (:data:`GOALS`): after convergence (the judged window) the self-tuning regulator's
LQ cost within :data:`ORACLE_MARGIN` of the oracle's; lower than the fixed nominal LQG's
wherever the nominal model is off by :data:`MODEL_OFF_MIN` or more; zero unsafe gain
applications in every adaptive run (the fault set included).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from .errors import UfssError
from .units import DEG, FT, KN

__all__ = ["ORACLE_MARGIN", "MODEL_OFF_MIN", "JUDGED_COST", "ADAPTIVE", "GOALS", "NEVER",
           "study_rows", "goals", "markdown", "write_figure", "study", "write_study"]

#: Goal 1: the self-tuning regulator's LQ cost at most 5 % over the oracle's.
ORACLE_MARGIN = 0.05
#: Goal 2 applies where the nominal model is off by 40 % or more.
MODEL_OFF_MIN = 0.40
#: The cost the goals judge: the depth loop's, the loop the Phase II controllers fly (the
#: heading loop is the Phase I autopilot's for every controller; its cost is in the table).
JUDGED_COST = "lq_cost_depth"
#: The self-tuning regulators of the study.
ADAPTIVE: tuple[str, ...] = ("adaptive", "adaptive-online")
#: The goals, by key: what each says.
GOALS: dict[str, str] = {
    "oracle": f"after convergence, the self-tuning regulator's depth LQ cost within "
              f"{100 * ORACLE_MARGIN:.0f} % of the oracle LQG's",
    "fixed": f"the self-tuning regulator's depth LQ cost below the fixed nominal LQG's "
             f"wherever the nominal model is off by {100 * MODEL_OFF_MIN:.0f} % or more",
    "unsafe": "zero unsafe gain applications in every adaptive run (the fault set included)",
}

#: Row columns: (key in study.json, heading in study.md, runs.parquet figure, factor to the
#: shown unit, format).
_COLUMNS: tuple[tuple[str, str, str, float, str], ...] = (
    ("depth_rms_ft", "depth RMS (ft)", "depth_rms_m", 1 / FT, "{:.2f}"),
    ("heading_rms_deg", "heading RMS (deg)", "heading_rms_rad", 1 / DEG, "{:.2f}"),
    ("depth_overshoot_percent", "depth overshoot (%)", "depth_overshoot_percent", 1.0,
     "{:.1f}"),
    ("depth_settling_s", "depth settling (s)", "depth_settling_s", 1.0, "{:.0f}"),
    ("heading_overshoot_percent", "heading overshoot (%)", "heading_overshoot_percent", 1.0,
     "{:.1f}"),
    ("heading_settling_s", "heading settling (s)", "heading_settling_s", 1.0, "{:.0f}"),
    ("elevator_rate_rms_deg_s", "elevator rate RMS (deg/s)", "elevator_rate_rms_rad_s",
     1 / DEG, "{:.2f}"),
    ("rudder_rate_rms_deg_s", "rudder rate RMS (deg/s)", "rudder_rate_rms_rad_s", 1 / DEG,
     "{:.2f}"),
    ("elevator_saturated_s", "elevator saturated (s)", "elevator_saturated_s", 1.0, "{:.0f}"),
    ("rudder_saturated_s", "rudder saturated (s)", "rudder_saturated_s", 1.0, "{:.0f}"),
    ("lq_cost_depth", "LQ cost depth", "lq_cost_depth", 1.0, "{:.4f}"),
    ("lq_cost_heading", "LQ cost heading", "lq_cost_heading", 1.0, "{:.4f}"),
    ("lq_cost", "LQ cost", "lq_cost", 1.0, "{:.4f}"),
    ("param_convergence_s", "convergence (s)", "param_convergence_s", 1.0, "{:.0f}"),
    ("param_final_error_percent", "final error (%)", "param_final_error", 100.0, "{:.1f}"),
    ("unsafe_gain_applications", "unsafe", "unsafe_gain_applications", 1.0, "{:.0f}"),
    ("fallback_s", "fallback (s)", "fallback_s", 1.0, "{:.0f}"),
)


def _text(x: Any) -> str | None:
    """A text factor, ``None`` for a null (pandas gives NaN)."""
    return x if isinstance(x, str) else None


#: A settling time's value when a step never settled inside the band.
NEVER = "never"


def _value(x: Any) -> float | None:
    """A figure as a float, ``None`` for a null/NaN."""
    if x is None:
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return None if math.isnan(v) else v


def _case(r: Mapping[str, Any]) -> tuple[Any, ...]:
    return (_text(r.get("scenario")) or "calm", round(float(r["truth_scale"]), 9),
            round(float(r["speed"]) / KN, 6))


def study_rows(runs: pd.DataFrame) -> list[dict[str, Any]]:
    """One row per scenario x truth case x speed x controller of the finished runs (mean over
    seeds), in shown units, with ``lq_cost_vs_oracle`` (the :data:`JUDGED_COST` over the
    oracle's of the same case, minus 1; ``None`` without an oracle run)."""
    ok = runs[runs["status"] == "ok"]
    rows: list[dict[str, Any]] = []
    groups: dict[tuple[Any, ...], list[Mapping[str, Any]]] = {}
    for r in ok.to_dict("records"):
        groups.setdefault((*_case(r), r["controller"]), []).append(r)
    for key in sorted(groups):
        rs = groups[key]
        row: dict[str, Any] = {"scenario": key[0], "truth_scale": key[1], "speed_kn": key[2],
                               "controller": key[3], "runs": len(rs),
                               "completed": all(bool(r["completed"]) for r in rs),
                               "model_off": _mean(rs, "model_off")}
        for key_, _, fig, k, _ in _COLUMNS:
            vals = [_value(r[fig]) for r in rs]
            if any(v == math.inf for v in vals):
                row[key_] = NEVER
                continue
            row[key_] = (None if any(v is None for v in vals) else
                        float(np.mean([v * k for v in vals if v is not None])))
        rows.append(row)
    oracle = {(r["scenario"], r["truth_scale"], r["speed_kn"]): r[JUDGED_COST]
              for r in rows if r["controller"] == "oracle"}
    for r in rows:
        j0 = oracle.get((r["scenario"], r["truth_scale"], r["speed_kn"]))
        r["lq_cost_vs_oracle"] = (None if j0 is None or r[JUDGED_COST] is None or j0 <= 0
                                  else r[JUDGED_COST] / j0 - 1.0)
    return rows


def _mean(rs: Sequence[Mapping[str, Any]], fig: str) -> float | None:
    vals = [_value(r[fig]) for r in rs]
    given = [v for v in vals if v is not None]
    return None if len(given) < len(vals) else float(np.mean(given))


def _label(r: Mapping[str, Any]) -> str:
    return f"{r['scenario']}, truth x{r['truth_scale']:g}, {r['speed_kn']:g} kn"


def goals(rows: Sequence[Mapping[str, Any]], judged_from: float = math.inf,
          calm: str = "calm") -> list[dict[str, Any]]:
    """Every goal of :data:`GOALS` decided from the study rows.

    Parameters
    ----------
    rows
        :func:`study_rows`.
    judged_from
        Start of the judged window (s): an adaptive run whose estimates converge later (or
        never) is named in the oracle goal's detail.
    calm
        The scenario whose runs judge the first two goals (the study's first; the others are
        the fault set).

    Returns
    -------
    list of dict
        ``{"goal", "text", "status": "pass" | "fail" | "not measured", "detail",
        "checked", "failed"}``.
    """
    by = {(r["scenario"], r["truth_scale"], r["speed_kn"], r["controller"]): r for r in rows}
    adaptive = [c for c in ADAPTIVE if any(r["controller"] == c for r in rows)]
    cases = sorted({k[:3] for k in by if k[0] == calm})
    out = []

    def decide(goal: str, checked: list[str], failed: list[str], missing: str,
               note: str = "") -> None:
        if not checked:
            status, detail = "not measured", missing
        else:
            status = "fail" if failed else "pass"
            detail = (f"{len(checked) - len(failed)} of {len(checked)} checks pass"
                      + (f"; failing: {'; '.join(failed)}" if failed else "") + note)
        out.append({"goal": goal, "text": GOALS[goal], "status": status, "detail": detail,
                    "checked": len(checked), "failed": failed})

    checked, failed = [], []
    for c in cases:
        o = by.get(c + ("oracle",))
        if o is None or o[JUDGED_COST] is None:
            continue
        for a in adaptive:
            r = by.get(c + (a,))
            if r is None or r["lq_cost_vs_oracle"] is None:
                continue
            checked.append(f"{a} {_label(r)}")
            if r["lq_cost_vs_oracle"] > ORACLE_MARGIN:
                failed.append(f"{a} {_label(r)}: {100 * r['lq_cost_vs_oracle']:+.1f} %")
    late = [f"{r['controller']} {_label(r)}" for r in rows if r["controller"] in ADAPTIVE
            and (r["param_convergence_s"] is None or r["param_convergence_s"] > judged_from)]
    conv = (f"; not converged before the judged window: {len(late)} run(s)" if late else "")
    decide("oracle", checked, failed, _missing(rows, ("oracle", *ADAPTIVE)), conv)
    checked, failed = [], []
    for c in cases:
        f = by.get(c + ("lqg",))
        if f is None or f[JUDGED_COST] is None or f["model_off"] is None:
            continue
        if f["model_off"] < MODEL_OFF_MIN:
            continue
        for a in adaptive:
            r = by.get(c + (a,))
            if r is None or r[JUDGED_COST] is None:
                continue
            checked.append(f"{a} {_label(r)}")
            if not r[JUDGED_COST] < f[JUDGED_COST]:
                failed.append(f"{a} {_label(r)}: {r[JUDGED_COST]:.4f} vs lqg {f[JUDGED_COST]:.4f}")
    decide("fixed", checked, failed, _missing(rows, ("lqg", *ADAPTIVE)))
    checked, failed = [], []
    for r in rows:
        if r["controller"] not in ADAPTIVE:
            continue
        if r["unsafe_gain_applications"] is None:
            continue
        checked.append(f"{r['controller']} {_label(r)}")
        if r["unsafe_gain_applications"] != 0:
            failed.append(f"{r['controller']} {_label(r)}: {r['unsafe_gain_applications']:.0f}")
    scen = sorted({r["scenario"] for r in rows if r["controller"] in ADAPTIVE})
    decide("unsafe", checked, failed, _missing(rows, ADAPTIVE) if not adaptive else
           "the adaptive runs report no unsafe-gain count",
           f"; scenarios flown: {', '.join(scen)}")
    return out


def _missing(rows: Sequence[Mapping[str, Any]], needed: Sequence[str]) -> str:
    have = {r["controller"] for r in rows}
    lack = [c for c in needed if c not in have]
    if not lack:
        return "no case has every run this goal compares"
    return f"no finished run of {', '.join(lack)} (not in this build, or failed)"


def _fmt(v: Any, f: str) -> str:
    return "n/a" if v is None else v if isinstance(v, str) else f.format(v)


def markdown(rows: Sequence[Mapping[str, Any]], gs: Sequence[Mapping[str, Any]],
             title: str, judged: tuple[float, float], calm: str = "calm") -> str:
    """The study as markdown: the goals, the LQ cost relative to the oracle per case and
    controller, then every metric per run."""
    lines = [f"# {title}", "",
             f"Judged window: {judged[0]:.0f} s to {judged[1]:.0f} s of mission time (after "
             "convergence). n/a: not measured (no such run, or no estimates); never: a step "
             "that never settled inside the 2 % band before the next. Goals 1 and 2 judge the "
             f"runs of scenario {calm}; every scenario's runs count for goal 3.", "", "## Goals", "",
             "| goal | status | detail |", "|---|---|---|"]
    lines += [f"| {g['text']} | **{g['status']}** | {g['detail']} |" for g in gs]
    ctrls = [c for c in ("classical", "lqg", "adaptive", "adaptive-online", "oracle")
             if any(r["controller"] == c for r in rows)]
    lines += ["", "## Depth LQ cost relative to the oracle", "",
              "| scenario | truth | speed (kn) | model off (%) | "
              + " | ".join(ctrls) + " |", "|---|---|---|---|" + "---|" * len(ctrls)]
    by = {(r["scenario"], r["truth_scale"], r["speed_kn"], r["controller"]): r for r in rows}
    for c in sorted({k[:3] for k in by}):
        any_row = next(by[c + (k,)] for k in ctrls if c + (k,) in by)
        cells = []
        for k in ctrls:
            r = by.get(c + (k,))
            if r is None:
                cells.append("n/a")
            elif r["lq_cost_vs_oracle"] is None:
                cells.append(_fmt(r[JUDGED_COST], "J {:.4f}"))
            else:
                cells.append(f"{100 * r['lq_cost_vs_oracle']:+.1f} %")
        off = any_row["model_off"]
        lines.append(f"| {c[0]} | x{c[1]:g} | {c[2]:g} | "
                     f"{_fmt(None if off is None else 100 * off, '{:.0f}')} | "
                     + " | ".join(cells) + " |")
    lines += ["", "## Every run", "",
              "| scenario | truth | speed (kn) | controller | completed | "
              + " | ".join(c[1] for c in _COLUMNS) + " |",
              "|---|---|---|---|---|" + "---|" * len(_COLUMNS)]
    for r in rows:
        lines.append(f"| {r['scenario']} | x{r['truth_scale']:g} | {r['speed_kn']:g} | "
                     f"{r['controller']} | {'yes' if r['completed'] else 'no'} | "
                     + " | ".join(_fmt(r[key], f) for key, _, _, _, f in _COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def write_figure(rows: Sequence[Mapping[str, Any]], path: Path,
                 trace: Mapping[str, Any] | None, calm: str = "calm") -> None:
    """The study figure (PNG): LQ cost relative to the oracle per truth case and controller
    (one marker per speed), and, when ``trace`` is given, the scheduled parameters' estimates
    with +-sigma bands against the truth linearization for that case.

    Parameters
    ----------
    rows
        :func:`study_rows`.
    path
        The PNG to write.
    trace
        ``{"label", "t", "estimates": {name: array}, "sigmas": {name: array}, "truth":
        {name: value}}`` or ``None`` (no adaptive run with estimates).
    calm
        The scenario of the goals' runs (the first panel's).
    """
    from matplotlib.figure import Figure

    n = 1 + (0 if trace is None else len(trace["estimates"]))
    fig = Figure(figsize=(11, 3.2 * n if n > 1 else 4.0), layout="constrained")
    axes = fig.subplots(n, 1, squeeze=False)[:, 0]
    ax = axes[0]
    ctrls = [c for c in ("classical", "lqg", "adaptive", "adaptive-online")
             if any(r["controller"] == c for r in rows)]
    relative = any(r["scenario"] == calm and r["lq_cost_vs_oracle"] is not None
                   for r in rows)
    key = "lq_cost_vs_oracle" if relative else JUDGED_COST
    shown = [r for r in rows if r["scenario"] == calm and r[key] is not None]
    truths = sorted({r["truth_scale"] for r in shown})
    width = 0.8 / max(1, len(ctrls))
    for k, c in enumerate(ctrls):
        for i, s in enumerate(truths):
            ys = [(100 if relative else 1) * r[key] for r in shown
                  if r["controller"] == c and r["truth_scale"] == s]
            xs = [i + (k - (len(ctrls) - 1) / 2) * width] * len(ys)
            ax.plot(xs, ys, "o", color=f"C{k}", label=c if i == 0 else None, ms=5)
    ax.set_xticks(range(len(truths)), [f"truth x{s:g}" for s in truths])
    if relative:
        ax.axhline(100 * ORACLE_MARGIN, color="k", ls="--", lw=0.8,
                   label=f"goal: oracle + {100 * ORACLE_MARGIN:.0f} %")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.grid(axis="y", lw=0.3)
        ax.set_ylabel("depth LQ cost over the oracle's (%)")
        ax.set_title(f"Depth LQ cost relative to the oracle LQG (one marker per speed, "
                     f"scenario {calm})")
    else:
        ax.set_ylabel("depth LQ cost")
        ax.set_title(f"Depth LQ cost per truth case (one marker per speed, scenario {calm}; "
                     "no oracle runs: relative cost not measured)")
    if shown:
        ax.legend(fontsize=8, ncol=3)
    if trace is not None:
        t = np.asarray(trace["t"], dtype=float)
        for ax, name in zip(axes[1:], trace["estimates"]):
            e = np.asarray(trace["estimates"][name], dtype=float)
            sd = np.asarray(trace["sigmas"].get(name, np.full_like(e, np.nan)), dtype=float)
            ax.plot(t, e, color="C0", lw=1.0, label=f"{name} estimate")
            ax.fill_between(t, e - sd, e + sd, color="C0", alpha=0.25, label="+-1 sigma")
            ax.axhline(trace["truth"][name], color="C3", ls="--", label="truth linearization")
            ax.set_ylabel(name)
            ax.legend(fontsize=8, loc="upper right")
        axes[1].set_title(f"Parameter convergence: {trace['label']}")
        axes[-1].set_xlabel("mission time (s)")
    tmp = path.with_name(f".{path.name}.tmp")
    fig.savefig(tmp, format="png", dpi=110)
    tmp.replace(path)


def _atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)


def write_study(runs: pd.DataFrame, out: Path, title: str, judged: tuple[float, float],
                trace: Mapping[str, Any] | None, calm: str = "calm") -> dict[str, Any]:
    """``study.json``, ``study.md`` and ``study.png`` in ``out`` (each written atomically);
    ``calm`` is the scenario whose runs judge the first two goals; ``word`` in the JSON
    document is the flight CCS's word the runs flew. Returns the JSON document."""
    rows = study_rows(runs)
    gs = goals(rows, judged[0], calm)
    word = ", ".join(sorted({str(w) for w in runs["word"]})) if "word" in runs else "f64"
    doc = {"campaign": title, "word": word, "judged": list(judged), "goal_scenario": calm,
           "rows": rows,
           "goals": gs,
           "runs": int(len(runs)), "failed_runs": int((runs["status"] != "ok").sum()),
           "errors": sorted({str(e) for e in runs.loc[runs["status"] != "ok", "error"]})}
    _atomic(out / "study.json", json.dumps(doc, indent=2, allow_nan=False))
    _atomic(out / "study.md", markdown(rows, gs, title, judged, calm))
    write_figure(rows, out / "study.png", trace, calm)
    return doc


def study(config: str | Path, out: str | Path, *, workers: int | None = None,
          limit: int | None = None,
          progress: Callable[[int, int, int], None] | None = None) -> dict[str, Any]:
    """Run an ``adapt`` campaign (resuming in ``out``) and write the study files.

    Parameters
    ----------
    config
        A campaign file of kind ``adapt``, or a shipped name (``"adapt_study"``).
    out
        The output folder (the campaign's, plus ``missions/``, ``models/`` and the study
        files).
    workers
        Local threads (default: the cores).
    limit
        Run only the campaign's first ``limit`` runs.
    progress
        ``progress(done, failed, total)`` after each batch.

    Returns
    -------
    dict
        The ``study.json`` document.

    Raises
    ------
    UfssError
        A bad file, a campaign of another kind, an output folder holding something else.
    """
    from .campaign import load_kinds
    from .campaign.adapt_kind import ADAPT
    from .campaign.engine import run_campaign
    from .campaign.spec import load_campaign

    load_kinds()
    c = load_campaign(config)
    if c.kind.name != ADAPT.name:
        raise UfssError(f"{c.source}: kind: {c.kind.name!r}; the study takes a campaign of "
                        f"kind {ADAPT.name!r} (e.g. the shipped adapt_study)")
    words = sorted({str(cfg["word"]) for cfg in c.configs})
    if len(words) > 1:
        raise UfssError(f"{c.source}: word: {', '.join(words)}; a study compares its "
                        "controllers in one word: fly each word as its own study")
    out = Path(out)
    ADAPT.folder = out
    try:
        runs = run_campaign(c, out, workers=workers, limit=limit, progress=progress)
        cfg0 = c.configs[0]
        judged = (float(cfg0["judge_from"]), float(cfg0["judge_to"]))
        calm = cfg0.get("scenario") or "calm"
        title = c.name if words == ["f64"] else f"{c.name} (CCS in {', '.join(words)})"
        return write_study(runs, out, title, judged, _trace(runs), calm)
    finally:
        ADAPT.folder = None


def _trace(runs: pd.DataFrame) -> dict[str, Any] | None:
    """The convergence trace of one run of the table regulator (the first finished run of the
    most-off case), flown again from its configuration (deterministic)."""
    from .campaign.adapt_kind import (ADAPT, estimates, flown_seed, nominal_entries,
                                      scheduled_truth, truth_perturbation)
    from .run import run

    ok = runs[(runs["status"] == "ok") & (runs["controller"] == ADAPTIVE[0])]
    if ok.empty:
        return None
    r = ok.sort_values(["model_off", "run"], ascending=[False, True]).iloc[0]
    config = {k: (None if isinstance(r[k], float) and math.isnan(r[k]) else r[k])
              for k in ADAPT.factors}
    mission, truth = ADAPT._inputs(config)
    res = run(mission, vehicle=config["vehicle"], seed=flown_seed(config, int(r["seed"])),
              scenario=config.get("scenario"), progress=False,
              perturb=truth_perturbation(config) or None,
              **ADAPT.run_arguments(config, truth))
    est, sig = estimates(res.signals)
    target = scheduled_truth(truth.params, nominal_entries(str(config["nominal_model"])))
    return {"label": f"{r['controller']}, truth x{r['truth_scale']:g}, "
                     f"{float(r['speed']) / KN:g} kn", "t": res.time, "estimates": est,
            "sigmas": sig, "truth": target}
