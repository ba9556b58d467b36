"""A campaign as one self-contained HTML report (``DIR/report.html``).

Reads the results table of any run kind (the output contract of :mod:`ufss.campaign`:
``run``, ``kind``, ``seed``, one column per factor, ``status``, ``error``, ``wall_s``,
``replay``, then one column per figure) and the campaign's ``campaign.json`` (``meta``). One
file with no external references: the run report's inline CSS and base64 PNG figures
(:mod:`ufss.report`), every text escaped. Sections:

- **Runs**: counts by status, wall time.
- **Success by factor**: for each factor that varies, per level (a continuous factor binned
  into up to five quantile bins) the runs, the share that ran (status ``ok``) and, of those,
  the share true of every yes/no figure (``converged_10pct``, ``completed``...).
- **Distributions**: a histogram and the empirical CDF of every numeric figure (runs that
  ran; NaN and null left out, counted).
- **Sensitivity**: of every figure to every factor that varies: Spearman's rank correlation
  for a numeric factor; for every factor the main effect, the spread (largest minus smallest)
  of the figure's mean over the factor's levels or bins in units of the figure's standard
  deviation; and the binned main-effect curves of the strongest pairs.
- **Worst runs**, with their replay commands: ranked by the number of yes/no figures that are
  false, then by the mean badness percentile over the figures with a direction
  (``meta["figures"][i]["better"]`` = ``"lower"`` or ``"higher"`` when given, else from the
  name: errors, drifts, overshoots, NEES, rejections are better lower; fits, captures,
  rates better higher).
- **Failures**: errors grouped by message, and every failed run with its replay.
"""

from __future__ import annotations

import html
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from ..report import _CSS, _png

__all__ = ["write_report", "render", "CONTRACT_COLUMNS", "LEVELS_MAX", "BINS"]

#: The columns every results table has before its factors and figures.
CONTRACT_COLUMNS: tuple[str, ...] = ("run", "kind", "seed", "status", "error", "wall_s",
                                     "replay")
#: A numeric factor with more distinct levels than this is binned.
LEVELS_MAX = 8
#: Quantile bins of a continuous factor.
BINS = 5
#: Worst runs listed.
WORST = 10
#: Failed runs listed one by one.
FAILURES_LISTED = 50
#: Main-effect curves drawn (the strongest figure-factor pairs).
EFFECT_PANELS = 6
#: Name fragments giving a figure's direction when the campaign does not
#: (``"better": "lower"``/``"higher"`` in ``meta["figures"]``).
LOWER_IS_BETTER = ("error", "drift", "overshoot", "nees", "rejected", "miss", "wall")
HIGHER_IS_BETTER = ("fit", "captured", "capture", "rate", "success")

_EXTRA_CSS = "pre.cmd{white-space:pre-wrap;word-break:break-all;font-size:.85em;margin:0}"


def _figure_specs(runs: pd.DataFrame, meta: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The figures (name, help, kind, better) of ``meta`` that are columns of ``runs``;
    without ``meta["figures"]``, every column after the contract and the factors."""
    figs = meta.get("figures")
    if not figs:
        skip = set(CONTRACT_COLUMNS) | set(meta.get("factors") or [])
        figs = [{"name": c, "help": "", "kind": _kind_of(runs[c])} for c in runs.columns
                if c not in skip]
    return [dict(f) for f in figs if f.get("name") in runs.columns]


def _kind_of(col: pd.Series) -> str:
    if pd.api.types.is_bool_dtype(col):
        return "bool"
    if pd.api.types.is_numeric_dtype(col):
        return "float"
    return "text"


def _better(fig: Mapping[str, Any]) -> str | None:
    """``"lower"``, ``"higher"`` or ``None`` (no direction)."""
    if fig.get("better") in ("lower", "higher"):
        return str(fig["better"])
    if fig.get("kind") == "bool":
        return "higher"
    n = str(fig["name"]).lower()
    if any(k in n for k in LOWER_IS_BETTER):
        return "lower"
    if any(k in n for k in HIGHER_IS_BETTER):
        return "higher"
    return None


def _numeric(col: pd.Series) -> pd.Series:
    """The column as floats (booleans 0/1, text and null as NaN)."""
    if pd.api.types.is_bool_dtype(col) or col.dtype == object:
        col = col.map(lambda v: float(v) if isinstance(v, (bool, int, float, np.number))
                      and not isinstance(v, str) and v is not None else np.nan)
    return pd.to_numeric(col, errors="coerce").astype(float)


def _levels(col: pd.Series) -> tuple[pd.Series, bool]:
    """Level labels of a factor (numeric factors with many levels in quantile bins) and
    whether it was binned."""
    if pd.api.types.is_numeric_dtype(col) and not pd.api.types.is_bool_dtype(col) \
            and col.nunique(dropna=True) > LEVELS_MAX:
        binned = pd.qcut(col, BINS, duplicates="drop")
        return binned.astype(str), True
    return col.astype(str), False


def _varied(runs: pd.DataFrame, factors: Sequence[str]) -> tuple[list[str], list[str]]:
    """Factors that vary and those with a single level."""
    varied: list[str] = []
    constant: list[str] = []
    for f in factors:
        if f not in runs.columns:
            continue
        (varied if runs[f].nunique(dropna=False) > 1 else constant).append(f)
    return varied, constant


def _fmt(v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        return f"{v:.4g}"
    return str(v)


def _table(head: Sequence[str], rows: Sequence[Sequence[Any]], num: Sequence[bool] = ()) -> str:
    e = html.escape
    out = ["<table><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr>"]
    for r in rows:
        cells = []
        for i, v in enumerate(r):
            cls = ' class="num"' if i < len(num) and num[i] else ""
            cells.append(f"<td{cls}>{v if isinstance(v, _Raw) else e(_fmt(v))}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    return "\n".join(out) + "</table>"


class _Raw(str):
    """HTML already escaped."""


def _cmd(text: Any) -> _Raw:
    return _Raw(f'<pre class="cmd">{html.escape(str(text or ""))}</pre>')


def _runs_section(runs: pd.DataFrame) -> str:
    counts = runs["status"].value_counts()
    wall = _numeric(runs["wall_s"]) if "wall_s" in runs else pd.Series(dtype=float)
    rows: list[tuple[Any, ...]] = [
        (s, int(counts.get(s, 0)), 100.0 * counts.get(s, 0) / max(len(runs), 1))
        for s in ("ok", "error", "panic")]
    rows += [(s, int(n), 100.0 * n / len(runs)) for s, n in counts.items()
             if s not in ("ok", "error", "panic")]
    t = _table(("status", "runs", "%"), rows, (False, True, True))
    w = wall.dropna()
    extra = (f"<p>Wall time: {w.sum():.1f} s in all, median {w.median():.3g} s per run, "
             f"longest {w.max():.3g} s.</p>") if len(w) else ""
    return t + extra


def _success_section(runs: pd.DataFrame, varied: list[str], constant: list[str],
                     bools: list[str]) -> str:
    ok = runs["status"] == "ok"
    parts = []
    if constant:
        parts.append("<p>Single-level factors: " + ", ".join(
            f"<b>{html.escape(f)}</b> = {html.escape(_fmt(runs[f].iloc[0]))}" for f in constant)
            + ".</p>")
    if not varied:
        parts.append("<p>No factor varies.</p>")
    for f in varied:
        lv, binned = _levels(runs[f])
        head = [f + (" (quantile bin)" if binned else ""), "runs", "ran ok %"]
        head += [f"{b} %" for b in bools]
        rows = []
        for level, idx in runs.groupby(lv, sort=True, observed=True).groups.items():
            sub = runs.loc[idx]
            sok = sub["status"] == "ok"
            row: list[Any] = [level, len(sub), 100.0 * sok.mean()]
            for b in bools:
                v = _numeric(sub.loc[sok, b]).dropna()
                row.append(100.0 * v.mean() if len(v) else None)
            rows.append(row)
        parts.append(f"<h3>{html.escape(f)}</h3>" + _table(
            head, rows, [False] + [True] * (len(head) - 1)))
    overall = [["all runs", len(runs), 100.0 * ok.mean()] + [
        (100.0 * _numeric(runs.loc[ok, b]).dropna().mean()
         if _numeric(runs.loc[ok, b]).notna().any() else None) for b in bools]]
    return _table(["", "runs", "ran ok %"] + [f"{b} %" for b in bools], overall,
                  [False] + [True] * (2 + len(bools))) + "\n".join(parts)


def _distributions(runs: pd.DataFrame, numeric: list[dict[str, Any]]) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = runs[runs["status"] == "ok"]
    panels = []
    for f in numeric:
        v = _numeric(ok[f["name"]])
        finite = v[np.isfinite(v)]
        panels.append((f, finite, int(len(v) - len(finite))))
    shown = [p for p in panels if len(p[1])]
    parts = []
    empty = [p[0]["name"] for p in panels if not len(p[1])]
    if empty:
        parts.append("<p>No finite value (of the runs that ran): "
                     + html.escape(", ".join(empty)) + ".</p>")
    per = 12
    for start in range(0, len(shown), per):
        chunk = shown[start:start + per]
        cols = 3
        rows = math.ceil(len(chunk) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(10, 2.6 * rows), squeeze=False)
        for ax in axes.flat[len(chunk):]:
            ax.set_visible(False)
        for ax, (f, v, missing) in zip(axes.flat, chunk):
            ax.hist(v, bins=min(30, max(5, int(np.sqrt(len(v))))), color="#4878a8", alpha=.75)
            ax.set_ylabel("runs", fontsize=8)
            ax2 = ax.twinx()
            xs = np.sort(v.to_numpy())
            ax2.step(xs, np.arange(1, len(xs) + 1) / len(xs), where="post", color="#c03030",
                     lw=1.2)
            ax2.set_ylim(0, 1.02)
            ax2.tick_params(labelsize=7)
            title = f["name"] + (f" ({missing} NaN/null)" if missing else "")
            ax.set_title(title, fontsize=9)
            ax.tick_params(labelsize=7)
        fig.tight_layout()
        parts.append(f'<figure><img alt="distributions" src="{_png(fig)}"><figcaption>'
                     "Histogram (blue, runs) and empirical CDF (red, right axis) of each "
                     "figure over the runs that ran.</figcaption></figure>")
    return "\n".join(parts) or "<p>No run ran: no distribution.</p>"


def _effects(runs: pd.DataFrame, varied: list[str], figs: list[dict[str, Any]]
             ) -> dict[tuple[str, str], tuple[float | None, float | None, pd.Series]]:
    """(figure, factor) -> (Spearman rho or None, main-effect spread / sd or None, level
    means)."""
    ok = runs[runs["status"] == "ok"]
    out: dict[tuple[str, str], tuple[float | None, float | None, pd.Series]] = {}
    for f in figs:
        y = _numeric(ok[f["name"]])
        good = np.isfinite(y)
        for c in varied:
            x = ok[c]
            rho = None
            if pd.api.types.is_numeric_dtype(x) and not pd.api.types.is_bool_dtype(x):
                xs, ys = x[good].astype(float), y[good]
                if xs.nunique() > 1 and ys.nunique() > 1:
                    rho = float(xs.rank().corr(ys.rank()))
            lv, _ = _levels(x)
            means = y[good].groupby(lv[good], sort=True, observed=True).mean()
            sd = float(y[good].std()) if good.sum() > 1 else 0.0
            spread = (float(means.max() - means.min()) / sd
                      if len(means) > 1 and sd > 0 and math.isfinite(sd) else None)
            out[(f["name"], c)] = (rho, spread, means)
    return out


def _sensitivity(runs: pd.DataFrame, varied: list[str], figs: list[dict[str, Any]]) -> str:
    if not varied:
        return "<p>No factor varies: no sensitivity.</p>"
    if not (runs["status"] == "ok").any():
        return "<p>No run ran: no sensitivity.</p>"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    eff = _effects(runs, varied, figs)
    head = ["figure"] + [f"{c}: ρ / spread" for c in varied]
    rows = []
    for f in figs:
        row: list[Any] = [f["name"]]
        for c in varied:
            rho, spread, _ = eff[(f["name"], c)]
            row.append(f"{_fmt(rho)} / {_fmt(spread)}")
        rows.append(row)
    parts = ["<p>ρ: Spearman's rank correlation of the figure with a numeric factor (– for a "
             "choice or text factor, or a constant figure). Spread: the largest minus the "
             "smallest mean of the figure over the factor's levels (continuous factors in "
             f"{BINS} quantile bins), in standard deviations of the figure. Runs that ran, "
             "NaN and null left out.</p>", _table(head, rows)]
    strongest = sorted(((s, k) for k, (_, s, _) in eff.items() if s is not None),
                       key=lambda t: -t[0])[:EFFECT_PANELS]
    if strongest:
        cols = 3
        nrows = math.ceil(len(strongest) / cols)
        fig, axes = plt.subplots(nrows, cols, figsize=(10, 2.6 * nrows), squeeze=False)
        for ax in axes.flat[len(strongest):]:
            ax.set_visible(False)
        for ax, (s, (fname, c)) in zip(axes.flat, strongest):
            means = eff[(fname, c)][2]
            ax.plot(range(len(means)), means.to_numpy(), "o-", color="#4878a8")
            ax.set_xticks(range(len(means)))
            ax.set_xticklabels([str(i)[:14] for i in means.index], rotation=30, ha="right",
                               fontsize=6)
            ax.set_title(f"{fname}\nby {c} (spread {s:.2g} sd)", fontsize=8)
            ax.tick_params(labelsize=7)
        fig.tight_layout()
        parts.append(f'<figure><img alt="main effects" src="{_png(fig)}"><figcaption>'
                     "Main effects: the figure's mean per level (or quantile bin) of the "
                     "factor, for the strongest pairs.</figcaption></figure>")
    return "\n".join(parts)


def _worst(runs: pd.DataFrame, figs: list[dict[str, Any]]) -> str:
    ok = runs[runs["status"] == "ok"]
    if ok.empty:
        return "<p>No run ran: see the failures.</p>"
    bools = [f["name"] for f in figs if f.get("kind") == "bool"]
    directed = [(f["name"], _better(f)) for f in figs
                if f.get("kind") in ("float", "int") and _better(f)]
    fails = pd.Series(0, index=ok.index, dtype=float)
    for b in bools:
        fails += (_numeric(ok[b]) == 0).astype(float)
    bad = []
    for name, better in directed:
        y = _numeric(ok[name])
        if better == "lower" and ("error" in name or "nees" in name):
            y = y.abs()
        pct = y.rank(pct=True, ascending=(better == "lower"))
        bad.append(pct.fillna(1.0))
    badness = (pd.concat(bad, axis=1).mean(axis=1) if bad
               else pd.Series(0.0, index=ok.index))
    order = pd.DataFrame({"fails": fails, "bad": badness}).sort_values(
        ["fails", "bad"], ascending=False).index[:WORST]
    shown = bools + [n for n, _ in directed][:6]
    head = ["run", "seed", "failed checks", "badness"] + shown + ["replay"]
    rows = []
    for i in order:
        r = ok.loc[i]
        rows.append([int(r["run"]), int(r["seed"]), int(fails[i]), float(badness[i])]
                    + [r[s] for s in shown] + [_cmd(r.get("replay"))])
    return ("<p>Ranked by the number of yes/no figures that are false, then by the mean "
            "badness percentile (1: worst of all runs) over the figures with a direction "
            "(" + html.escape(", ".join(f"{n} {b}" for n, b in directed) or "none") + " is "
            "better).</p>" + _table(head, rows, [True] * 4 + [True] * len(shown)))


def _failures(runs: pd.DataFrame) -> str:
    bad = runs[runs["status"] != "ok"]
    if bad.empty:
        return "<p>None: every run ran.</p>"
    groups = bad.groupby(bad["error"].fillna("(no message)").astype(str).str.slice(0, 300))
    summary = sorted(((len(g), msg, g["status"].iloc[0]) for msg, g in groups),
                     key=lambda t: -t[0])
    parts = [_table(("runs", "status", "error"), [(n, s, m) for n, m, s in summary],
                    (True, False, False))]
    rows = [(int(r["run"]), int(r["seed"]), r["status"], r.get("error"), _cmd(r.get("replay")))
            for _, r in bad.head(FAILURES_LISTED).iterrows()]
    more = (f"<p>The first {FAILURES_LISTED} of {len(bad)} failed runs.</p>"
            if len(bad) > FAILURES_LISTED else "")
    return "\n".join(parts + [more, _table(("run", "seed", "status", "error", "replay"), rows,
                                           (True, True))])


def render(runs: pd.DataFrame, meta: Mapping[str, Any]) -> str:
    """The report as an HTML string (see the module docstring).

    Parameters
    ----------
    runs
        The results table (``runs.parquet``).
    meta
        ``campaign.json``: name, kind, seed, spec_sha256, factors, figures, runs,
        ufss_version.

    Returns
    -------
    str
        A complete HTML document without external references.
    """
    e = html.escape
    missing = [c for c in ("run", "seed", "status") if c not in runs.columns]
    if missing:
        raise ValueError(f"campaign results: missing column(s) {', '.join(missing)}; the "
                         f"table needs {', '.join(CONTRACT_COLUMNS)}")
    factors = [f for f in (meta.get("factors") or []) if f in runs.columns]
    varied, constant = _varied(runs, factors)
    figs = _figure_specs(runs, meta)
    bools = [f["name"] for f in figs if f.get("kind") == "bool"]
    numeric = [f for f in figs if f.get("kind") in ("float", "int")]
    name = str(meta.get("name", "campaign"))
    info = "".join(f"<span><b>{e(k)}</b> {e(_fmt(meta.get(k)))}</span>" for k in (
        "kind", "runs", "seed", "ufss_version") if meta.get(k) is not None)
    sha = meta.get("spec_sha256")
    parts = [
        "<!DOCTYPE html>",
        "<html lang=\"en\"><head><meta charset=\"utf-8\">",
        f"<title>UFSS campaign: {e(name)}</title>",
        f"<style>{_CSS}{_EXTRA_CSS}</style></head><body>",
        f"<h1>UFSS campaign: {e(name)}</h1>",
        f"<p class=\"meta\">{info}</p>",
        f"<p class=\"meta\"><span><b>spec sha256</b> {e(str(sha))}</span></p>" if sha else "",
        f"<p>{len(runs)} runs in this table.</p>",
        "<h2 id=\"runs\">Runs</h2>", _runs_section(runs),
        "<h2 id=\"success\">Success by factor</h2>",
        _success_section(runs, varied, constant, bools),
        "<h2 id=\"distributions\">Distributions</h2>", _distributions(runs, numeric),
        "<h2 id=\"sensitivity\">Sensitivity</h2>", _sensitivity(runs, varied, numeric + [
            f for f in figs if f.get("kind") == "bool"]),
        "<h2 id=\"worst\">Worst runs</h2>", _worst(runs, figs),
        "<h2 id=\"failures\">Failures</h2>", _failures(runs),
    ]
    if meta.get("spec_text"):
        parts += ["<h2 id=\"spec\">Campaign file</h2>",
                  f"<pre class=\"cmd\">{e(str(meta['spec_text']))}</pre>"]
    parts.append("</body></html>")
    return "\n".join(p for p in parts if p) + "\n"


def write_report(runs: pd.DataFrame, meta: Mapping[str, Any], path: str | Path) -> None:
    """Write the campaign's self-contained HTML report (all or nothing: a temporary file in
    the same folder, then renamed).

    Parameters
    ----------
    runs
        The results table (``runs.parquet``; the output contract of :mod:`ufss.campaign`).
    meta
        The campaign's ``campaign.json`` document.
    path
        HTML file to write (UTF-8; replaced).
    """
    path = Path(path)
    text = render(runs, meta)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
