"""A run as one self-contained HTML report.

One file with no external references: inline CSS, every figure an inline base64 PNG
(matplotlib, Agg backend), every text escaped with :func:`html.escape`. It holds a header
(mission, vehicle, seed, fix receiver, controller), the summary table (the rows ``ufss run``
prints), seven figures — track map, depth profile, heading, pitch, fins, navigation error,
current estimate — and the events table.

A run flown by an adaptive controller (``adaptive``, ``adaptive-online``) adds, per regulated
loop found in the telemetry (:func:`stc_loops`: the ``stc_est_<i>`` columns of the depth loop,
``stc_<loop>_est_<i>`` of another), two figures and a table: the **parameter convergence**
(each identified parameter's estimate with +-1 and +-3 sigma bands against the truth
linearization of the vehicle flown, :func:`truth_parameters`), the **regulator's mode
timeline** (phase1 / lqg / adapting / held / fallback, and the reason) with the identifier's
health (NIS per scalar measurement and the rejected fraction over the supervisor's window),
and the final estimates against the truth. A row's estimate is the one the cycle used; the
telemetry's inputs are the commands at that time, held until the next row (zero-order hold).

Examples
--------
>>> import ufss
>>> ufss.run("missions/survey.toml").report("report.html")  # doctest: +SKIP
"""

from __future__ import annotations

import base64
import html
import io
import re
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .campaign.adapt_kind import model_entries, scheduled_truth
from .errors import UfssError
from .telemetry import (CATEGORIES, WARNING_KINDS, RunResult, capture_ring, code_of,
                        summary_rows, unwrap_deg)
from .units import FT, KN, UNITS
from .vehicle import Vehicle, perturbation_text

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["write_report", "write_figure", "FIGURES", "ADAPTIVE", "StcLoop", "stc_loops",
           "Truth", "truth_parameters"]

#: Figure ids and titles, in report order.
FIGURES: tuple[tuple[str, str], ...] = (
    ("track", "Track: truth and CCS estimate, waypoints, fixes"),
    ("depth", "Depth profile"),
    ("heading", "Heading"),
    ("pitch", "Pitch"),
    ("fins", "Fins"),
    ("nav_error", "Navigation error"),
    ("current", "Current: CCS estimate and truth"),
)
#: The controllers whose runs get the parameter-convergence figures.
ADAPTIVE: tuple[str, ...] = ("adaptive", "adaptive-online")
#: A regulator's estimate column: ``stc_est_<i>`` (the depth loop) or ``stc_<loop>_est_<i>``.
_EST = re.compile(r"^(?P<prefix>stc(?:_(?P<loop>[a-z]+))?)_est_(?P<index>\d+)$")
#: Each loop's Phase II files in ``RunResult.phase2_files``: the depth loop's keys are plain
#: (``model``, ``controller_file``, ``schedule``), another loop's carry its name first
#: (``heading_model``...).
_DEPTH = "depth"
#: Colours of the regulator's modes on the timeline (the ``stc_mode`` names).
_MODE_COLORS = {"phase1": "#bbbbbb", "lqg": "#1f77b4", "adapting": "#2ca02c", "held": "#ff7f0e",
                "fallback": "#d62728"}

#: Events shown open; longer lists start collapsed.
OPEN_EVENTS = 25
#: Figure resolution (dots per inch); 8 x 3.2 in figures at this dpi are about 40 KB each.
DPI = 80

_CSS = """
body{font-family:-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:1.5em auto;
max-width:66em;color:#222;line-height:1.4;padding:0 1em}
h1{font-size:1.5em;margin-bottom:.2em}h2{font-size:1.15em;margin-top:1.6em;
border-bottom:1px solid #ccc}
table{border-collapse:collapse;font-size:.92em}td,th{padding:.2em .7em;text-align:left;
vertical-align:top;border-bottom:1px solid #eee}th{background:#f4f4f4}
td.num{text-align:right;font-variant-numeric:tabular-nums}
.meta span{margin-right:1.5em}.meta b{color:#555;font-weight:600}
figure{margin:1em 0}figure img{max-width:100%;height:auto}figcaption{font-size:.9em;color:#555}
tr.warn td{color:#a40000}summary{cursor:pointer;font-weight:600}
"""

def _png(fig: Any) -> str:
    """The figure as a base64 PNG ``data:`` URI; closes the figure."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    # zlib level 3: a third faster than the default 6 for about 10 % more bytes.
    fig.savefig(buf, format="png", dpi=DPI, pil_kwargs={"compress_level": 3})
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _fix_times(res: RunResult) -> dict[str, np.ndarray]:
    """Mission times (s) of the accepted and of the rejected fixes."""
    fx = res.signals["fix"]
    return {o: res.time[fx == code_of("fix", o)] for o in ("accepted", "rejected")}


def _label(res: RunResult, name: str) -> str:
    """The axis label of signal ``name`` in the file units, e.g. ``"depth (ft)"``."""
    return res.column(name).label


def _in_file_units(res: RunResult, name: str) -> np.ndarray:
    """Signal ``name`` in the file units (``depth`` in ft, angles in deg, speeds in kn)."""
    return res.signals[name] / res.column(name).scale


def _track(a: Any, res: RunResult, ms: float = 6.0) -> None:
    """The track map on axes ``a``: truth and estimate, waypoints numbered in their capture
    circles, accepted and rejected fixes; latitude and longitude in plain decimal degrees
    (no offset label), one degree of latitude as long as its metres in longitude."""
    from matplotlib.ticker import MaxNLocator

    s = res.signals
    a.plot(s["lon"], s["lat"], lw=1.2, label="truth")
    a.plot(s["est_lon"], s["est_lat"], "--", lw=0.9, label="CCS estimate")
    for i, w in enumerate(res.waypoints):
        x, y = capture_ring(float(w["lat_deg"]), float(w["lon_deg"]), float(w["capture_radius_m"]))
        a.plot(x, y, "k-", lw=0.6, alpha=0.6, label="capture radius" if i == 0 else None)
        a.plot(w["lon_deg"], w["lat_deg"], "ks", ms=4, label="waypoints" if i == 0 else None)
        a.annotate(str(i), (w["lon_deg"], w["lat_deg"]), textcoords="offset points",
                   xytext=(5, 5), fontsize=9)
    for outcome, mk in (("accepted", "g^"), ("rejected", "rx")):
        m = s["fix"] == code_of("fix", outcome)
        if m.any():
            a.plot(s["fix_lon"][m], s["fix_lat"][m], mk, ms=ms, label=f"fix {outcome}")
    a.set_xlabel("longitude (deg)")
    a.set_ylabel("latitude (deg)")
    lat0 = np.nanmean(s["lat"]) if np.isfinite(s["lat"]).any() else 0.0
    a.set_aspect(1.0 / np.cos(np.radians(lat0)), adjustable="datalim")
    a.ticklabel_format(axis="both", style="plain", useOffset=False)
    a.xaxis.set_major_locator(MaxNLocator(5))
    a.grid(alpha=0.3)


def _figures(res: RunResult) -> dict[str, str]:
    """Every figure of the report as a data URI, by id."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s, t = res.signals, res.time / 60.0
    out: dict[str, str] = {}
    wide = (8.0, 3.2)

    # Fixed margins and legends beside the axes: tight_layout and loc="best" were about
    # two thirds of the drawing time.
    def legend(ax: Any) -> None:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)

    def margins(fig: Any, bottom: float = 0.15) -> None:
        fig.subplots_adjust(left=0.09, right=0.78, bottom=bottom, top=0.96, hspace=0.12)

    def series(ax: Any, ylabel: str, *lines: tuple[np.ndarray, str, str]) -> None:
        for y, style, label in lines:
            ax.plot(t, y, style, lw=1.0, label=label)
        ax.set_ylabel(ylabel)
        ax.set_xlabel("mission time (min)")
        ax.grid(alpha=0.3)
        legend(ax)

    # Track map.
    fig, a = plt.subplots(figsize=(8.0, 6.0))
    _track(a, res)
    legend(a)
    fig.subplots_adjust(left=0.11, right=0.78, bottom=0.08, top=0.97)
    out["track"] = _png(fig)

    fig, a = plt.subplots(figsize=wide)
    series(a, _label(res, "depth"), (_in_file_units(res, "depth"), "-", "depth (truth)"),
           (_in_file_units(res, "depth_cmd"), "--", "command"))
    a.invert_yaxis()
    margins(fig)
    out["depth"] = _png(fig)

    fig, a = plt.subplots(figsize=wide)
    series(a, "heading (deg, unwrapped)", (unwrap_deg(s["heading"]), "-", "heading (truth)"),
           (unwrap_deg(s["heading_cmd"]), "--", "command"))
    margins(fig)
    out["heading"] = _png(fig)

    fig, a = plt.subplots(figsize=wide)
    series(a, _label(res, "pitch"), (_in_file_units(res, "pitch"), "-", "pitch (truth)"),
           (_in_file_units(res, "pitch_cmd"), "--", "command"))
    margins(fig)
    out["pitch"] = _png(fig)

    fig, a = plt.subplots(figsize=wide)
    series(a, "fin angle (deg)",
           *((np.degrees(s[n]), "-", n.replace("_", " "))
             for n in ("upper_rudder", "lower_rudder", "port_elevator", "starboard_elevator")))
    margins(fig)
    out["fins"] = _png(fig)

    fig, a = plt.subplots(figsize=wide)
    radius = np.hypot(s["est_sd_north"], s["est_sd_east"])
    series(a, "position error (m)", (s["position_error"], "-", "|estimate - truth|"),
           (radius, "--", "1-sigma radius (est.)"))
    for (outcome, times), color in zip(_fix_times(res).items(), ("g", "r")):
        for k, tf in enumerate(times / 60.0):
            a.axvline(tf, color=color, lw=0.8, alpha=0.7, label=f"fix {outcome}" if k == 0 else None)
    legend(a)
    margins(fig)
    out["nav_error"] = _png(fig)

    fig, ax = plt.subplots(2, 1, figsize=(8.0, 4.8), sharex=True)
    for a, c in zip(ax, ("north", "east")):
        a.plot(t, _in_file_units(res, f"est_current_{c}"), "-", lw=1.0, label="CCS estimate")
        a.plot(t, _in_file_units(res, f"current_{c}"), "--", lw=1.0, label="truth")
        a.set_ylabel(_label(res, f"current_{c}"))
        a.grid(alpha=0.3)
        legend(a)
    ax[1].set_xlabel("mission time (min)")
    margins(fig, bottom=0.1)
    out["current"] = _png(fig)
    return out


@dataclass(frozen=True)
class StcLoop:
    """One regulated loop's telemetry columns.

    Attributes
    ----------
    loop : str
        ``"depth"`` or the loop's name in its column prefix (``"heading"``).
    prefix : str
        The column prefix: ``"stc"`` or ``"stc_<loop>"``.
    count : int
        The number of identified parameters (``<prefix>_est_0`` ...).
    """

    loop: str
    prefix: str
    count: int

    def column(self, what: str) -> str:
        """The loop's column ``<prefix>_<what>`` (``est_0``, ``sigma_0``, ``mode``...)."""
        return f"{self.prefix}_{what}"

    def files(self, res: RunResult) -> dict[str, str]:
        """The loop's Phase II files of the run (``model``, ``controller_file``,
        ``schedule``), found under the loop's keys of ``res.phase2_files``."""
        lead = "" if self.loop == _DEPTH else f"{self.loop}_"
        return {k: res.phase2_files[lead + k] for k in ("model", "controller_file", "schedule")
                if lead + k in res.phase2_files}


def stc_loops(res: RunResult) -> list[StcLoop]:
    """The regulated loops of a run: every column prefix with estimate columns holding an
    estimate (a loop the run left on Phase I, ``--loops``, has its columns empty), the depth
    loop first.

    Parameters
    ----------
    res
        The run.

    Returns
    -------
    list of StcLoop
        Empty for a run without the regulator's estimates.
    """
    found: dict[tuple[str, str], int] = {}
    for name, values in res.signals.items():
        m = _EST.match(name)
        if m and np.isfinite(np.asarray(values, dtype=float)).any():
            key = (m["loop"] or _DEPTH, m["prefix"])
            found[key] = max(found.get(key, 0), int(m["index"]) + 1)
    loops = [StcLoop(loop, prefix, n) for (loop, prefix), n in found.items()]
    return sorted(loops, key=lambda x: (x.loop != _DEPTH, x.loop))


@dataclass(frozen=True)
class Truth:
    """The identified parameters' true values: the truth linearization of the vehicle flown
    at the flight condition of the regulated flight.

    Attributes
    ----------
    names : tuple of str
        The identified parameters (the schedule's axes, in telemetry order).
    entries : dict of str to float
        Each parameter's entry of the truth linearization (model units).
    values : dict of str to float
        Each parameter's true value as the regulator parametrizes it (the entry, or for the
        depth loop's B11 the equivalent with A11 and B21 at the design model's values).
    nominal : dict of str to float
        Each parameter's value in the design model file (the regulator's starting point).
    speed_m_s, depth_m : float
        The flight condition linearized at: the median true speed and commanded depth over
        the cycles the regulator was engaged.
    how : str
        What the truth is, in words (and the ``ufss linearize`` command that gives it).
    """

    names: tuple[str, ...]
    entries: dict[str, float]
    values: dict[str, float]
    nominal: dict[str, float]
    speed_m_s: float
    depth_m: float
    how: str


def _axes(files: dict[str, str]) -> list[str]:
    """The identified parameters of a loop: its schedule's axis names."""
    from .control import Schedule

    if "schedule" in files:
        return list(Schedule.load(files["schedule"]).axes)
    return list(Schedule.compute(files["model"], files["controller_file"]).axes)


def _entry(A: Any, B: Any, name: str) -> float:
    """Entry ``A12``/``B11`` (1-based, as the paper names them) of A or B."""
    m = re.fullmatch(r"([AB])(\d)(\d)", name)
    if m is None:
        raise UfssError(f"{name}: not an entry of A or B (A12, B11)")
    i, j = int(m[2]) - 1, int(m[3]) - 1
    return float(np.asarray(A if m[1] == "A" else B, dtype=float).reshape(len(A), -1)[i, j])


def _engaged(res: RunResult, lp: StcLoop) -> np.ndarray:
    """The cycles the loop's regulator flew (its mode not phase1), else every cycle."""
    mode = res.signals.get(lp.column("mode"))
    if mode is None:
        return np.ones(len(res.time), dtype=bool)
    on = np.isfinite(mode) & (mode != code_of("stc_mode", "phase1"))
    return on if on.any() else np.ones(len(res.time), dtype=bool)


def _depth_plane(v: Any, speed: float, depth: float,
                 doc: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The depth loop's truth: the exact reduction of the linearized depth plane to the
    5-state model (deg, ft, s), as ``ufss linearize ... --depth-model --exact``."""
    m = v.reduced_depth_model(speed, depth)
    return np.asarray(m["A"], dtype=float), np.asarray(m["B"], dtype=float).reshape(-1, 1)


#: The heading model's state names -> the heading plane's (``LinearModel.heading_plane``).
_HEADING_PLANE = {"sway": "v", "roll_rate": "p", "yaw_rate": "r", "roll": "roll",
                  "heading": "yaw"}


def _to_si(unit: str) -> float:
    """The factor taking a value in ``unit`` (``"ft/s"``, ``"deg"``...) to SI."""
    for table in UNITS.values():
        if unit in table:
            return table[unit]
    raise UfssError(f"{unit!r}: not a unit of ufss.units.UNITS")


def _heading_plane(v: Any, speed: float, depth: float,
                   doc: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The heading loop's truth: the linearized heading plane (``ufss linearize ... --plane
    heading``) restricted to the model's states (roll and roll rate dropped when the model
    drops them) in the model's units, as ``models/ufss_heading.toml`` was made."""
    A, B, names = v.linearize(speed, depth).heading_plane()
    try:
        idx = [names.index(_HEADING_PLANE[n]) for n in doc["states"]]
    except (KeyError, ValueError):
        raise UfssError(f"heading model states {doc.get('states')}: allowed "
                        f"{', '.join(_HEADING_PLANE)}") from None
    si = np.array([_to_si(u) for u in doc["state_units"]])
    u_si = _to_si(doc["input_units"][0])
    a = A[np.ix_(idx, idx)] * si[None, :] / si[:, None]
    b = (B[idx] * u_si / si).reshape(-1, 1)
    return a, b


#: Each loop's truth linearization in its model's units, and the ``ufss linearize`` options
#: that give the plane it comes from.
_PLANES = {_DEPTH: (_depth_plane, "--depth-model --exact"),
           "heading": (_heading_plane, "--plane heading")}


def truth_parameters(res: RunResult, lp: StcLoop) -> Truth:
    """The truth of the loop's identified parameters: the linearization of the (perturbed)
    vehicle flown at the median true speed and commanded depth of the regulated flight, in
    the loop's model (depth: the exact depth/pitch reduction,
    :meth:`ufss.vehicle.Vehicle.reduced_depth_model`, as ``ufss linearize VEHICLE --perturb
    ... --speed S --depth D --depth-model --exact``; heading: the heading plane on the
    model's states). Changes a scenario makes to the vehicle in flight are not in it.

    Parameters
    ----------
    res
        The run (its vehicle, perturbation and Phase II files).
    lp
        The loop.

    Returns
    -------
    Truth

    Raises
    ------
    UfssError
        A loop without a truth linearization here, its files missing, or the vehicle cannot
        be trimmed there.
    """
    if lp.loop not in _PLANES:
        raise UfssError(f"{lp.loop} loop: no truth linearization for it (loops: "
                        f"{', '.join(_PLANES)})")
    plane, options = _PLANES[lp.loop]
    files = lp.files(res)
    if "model" not in files or "controller_file" not in files:
        raise UfssError(f"the run names no {lp.loop} model and controller file")
    names = tuple(_axes(files))
    on = _engaged(res, lp)
    speed = float(np.nanmedian(res.signals["speed"][on]))
    depth = float(np.nanmedian(res.signals["depth_cmd"][on]))
    v = Vehicle.load(res.vehicle, perturb=dict(res.perturbation) or None)
    doc = tomllib.loads(Path(files["model"]).read_text())
    A, B = plane(v, speed, depth, doc)
    entries = {n: _entry(A, B, n) for n in names}
    nominal = {n: _entry(doc["A"], doc["B"], n) for n in names}
    values = dict(entries)
    if lp.loop == _DEPTH:
        values.update({n: x for n, x in scheduled_truth(
            model_entries(A, B), model_entries(doc["A"], doc["B"])).items() if n in values})
    perturb = (f" --perturb {perturbation_text(res.perturbation)}" if res.perturbation else "")
    how = (f"ufss linearize {res.vehicle}{perturb} --speed {speed / KN:.3f}kn --depth "
           f"{depth / FT:.1f}ft {options}")
    return Truth(names, entries, values, nominal, speed, depth, how)


def _names_of(res: RunResult, lp: StcLoop) -> tuple[list[str], Truth | None, str]:
    """The loop's parameter names, its truth (or ``None``) and why there is none."""
    try:
        truth = truth_parameters(res, lp)
        names = list(truth.names)
        if len(names) == lp.count:
            return names, truth, ""
        why = (f"the schedule has {len(names)} axes, the telemetry {lp.count} estimates")
    except UfssError as exc:
        why = str(exc)
        try:
            names = _axes(lp.files(res))
        except (UfssError, KeyError):
            names = []
    if len(names) != lp.count:
        names = [f"parameter {i}" for i in range(lp.count)]
    return names, None, why


def _codes(col: str, base: str) -> dict[int, str]:
    """The code names of a code column (its own, else those of the depth loop's ``base``)."""
    return dict(CATEGORIES.get(col) or CATEGORIES[base])


def _spans(t: np.ndarray, v: np.ndarray) -> list[tuple[float, float, float]]:
    """Runs of equal finite values: (start, width, value), in the units of ``t``."""
    out: list[tuple[float, float, float]] = []
    if not len(t):
        return out
    step = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    start = 0
    for k in range(1, len(v) + 1):
        if k == len(v) or v[k] != v[start]:
            if np.isfinite(v[start]):
                out.append((float(t[start]), float(t[k - 1] - t[start] + step), float(v[start])))
            start = k
    return out


def _stc_figures(res: RunResult, lp: StcLoop, names: list[str],
                 truth: Truth | None) -> tuple[str, str]:
    """The loop's convergence figure and its mode / health figure, as data URIs."""
    import matplotlib.pyplot as plt

    s, t = res.signals, res.time / 60.0
    n = lp.count
    fig, ax = plt.subplots(n, 1, figsize=(8.0, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for i, a in enumerate(ax[:, 0]):
        est, sig = s[lp.column(f"est_{i}")], s[lp.column(f"sigma_{i}")]
        a.fill_between(t, est - 3 * sig, est + 3 * sig, color="#1f77b4", alpha=0.15, lw=0,
                       label="+-3 sigma")
        a.fill_between(t, est - sig, est + sig, color="#1f77b4", alpha=0.35, lw=0,
                       label="+-1 sigma")
        a.plot(t, est, "-", color="#1f77b4", lw=1.0, label="estimate")
        if truth is not None:
            a.axhline(truth.values[names[i]], color="k", ls="--", lw=1.0,
                      label="truth (linearization)")
            if truth.entries[names[i]] != truth.values[names[i]]:
                a.axhline(truth.entries[names[i]], color="k", ls=":", lw=1.0,
                          label="linearization entry")
            a.axhline(truth.nominal[names[i]], color="#7f7f7f", ls="-.", lw=0.8,
                      label="design model")
        finite = est[np.isfinite(est)]
        if finite.size and truth is not None:
            lo = min(float(finite.min()), truth.values[names[i]], truth.nominal[names[i]])
            hi = max(float(finite.max()), truth.values[names[i]], truth.nominal[names[i]])
            pad = 0.15 * (hi - lo or abs(hi) or 1.0)
            a.set_ylim(lo - pad, hi + pad)
        a.set_ylabel(names[i])
        a.grid(alpha=0.3)
        if i == 0:
            a.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax[-1, 0].set_xlabel("mission time (min)")
    fig.subplots_adjust(left=0.11, right=0.74, bottom=0.5 / (1.9 * n + 0.6), top=0.97,
                        hspace=0.12)
    conv = _png(fig)

    fig, (am, ar, ah) = plt.subplots(3, 1, figsize=(8.0, 5.4), sharex=True,
                                     gridspec_kw={"height_ratios": [0.45, 0.45, 1.6]})
    modes = _codes(lp.column("mode"), "stc_mode")
    reasons = _codes(lp.column("reason"), "stc_reason")
    cmap = plt.get_cmap("tab20")
    for a, col, cats, what in ((am, lp.column("mode"), modes, "mode"),
                               (ar, lp.column("reason"), reasons, "reason")):
        seen: set[str] = set()
        for x0, w, code in _spans(t, s[col]) if col in s else []:
            name = cats.get(int(code), f"code {int(code)}")
            color = (_MODE_COLORS.get(name, "#999999") if what == "mode"
                     else cmap(int(code) % 20))
            a.broken_barh([(x0, w)], (0.0, 1.0), facecolors=color,
                          label=None if name in seen else name)
            seen.add(name)
        a.set_yticks([])
        a.set_ylabel(what, rotation=0, ha="right", va="center")
        a.set_ylim(0.0, 1.0)
    am.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.3), borderaxespad=0.0,
              ncol=2)
    fig.legend(*ar.get_legend_handles_labels(), fontsize=7, loc="lower center", ncol=3,
               title="reason", title_fontsize=7, frameon=False)
    if lp.column("nis") in s:
        ah.plot(t, s[lp.column("nis")], "-", lw=1.0, label="NIS per scalar")
    ah.set_yscale("symlog", linthresh=1.0)
    ah.set_ylabel("NIS (window mean)")
    ah.set_xlabel("mission time (min)")
    ah.grid(alpha=0.3)
    ax2 = ah.twinx()
    if lp.column("rejected") in s:
        ax2.plot(t, s[lp.column("rejected")], "--", color="#d62728", lw=1.0,
                 label="rejected fraction")
    ax2.set_ylim(0.0, 1.0)
    ax2.set_ylabel("rejected fraction")
    h1, l1 = ah.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ah.legend(h1 + h2, l1 + l2, fontsize=8, loc="upper left", bbox_to_anchor=(1.12, 1.0),
              borderaxespad=0.0)
    fig.subplots_adjust(left=0.12, right=0.72, bottom=0.27, top=0.95, hspace=0.12)
    return conv, _png(fig)


def _final_table(res: RunResult, lp: StcLoop, names: list[str], truth: Truth | None) -> str:
    """The last finite estimate of each parameter against its truth."""
    e = html.escape
    head = ["parameter", "design model", "truth (linearization)", "truth as identified",
            "final estimate", "sigma", "error (sigmas)"]
    rows = []
    for i, n in enumerate(names):
        est, sig = res.signals[lp.column(f"est_{i}")], res.signals[lp.column(f"sigma_{i}")]
        ok = np.flatnonzero(np.isfinite(est) & np.isfinite(sig))
        x, sd = (float(est[ok[-1]]), float(sig[ok[-1]])) if ok.size else (np.nan, np.nan)
        if truth is None:
            cells = [n, "", "", "", f"{x:.6g}", f"{sd:.3g}", ""]
        else:
            tv = truth.values[n]
            z = (x - tv) / sd if sd > 0 else np.nan
            cells = [n, f"{truth.nominal[n]:.6g}", f"{truth.entries[n]:.6g}", f"{tv:.6g}",
                     f"{x:.6g}", f"{sd:.3g}", f"{z:+.2f}"]
        rows.append("<tr>" + "".join(f"<td>{e(c)}</td>" if k == 0 else
                                     f"<td class=\"num\">{e(c)}</td>"
                                     for k, c in enumerate(cells)) + "</tr>")
    return ("<table class=\"stc\"><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr>"
            + "".join(rows) + "</table>")


def _stc_sections(res: RunResult) -> list[str]:
    """The adaptive run's sections (figures, captions, tables), per loop; none for a run
    without an adaptive controller."""
    if res.controller not in ADAPTIVE:
        return []
    e = html.escape
    out = []
    for lp in stc_loops(res):
        names, truth, why = _names_of(res, lp)
        conv, health = _stc_figures(res, lp, names, truth)
        if truth is not None:
            cap = (f"Truth: {truth.how} (the median true speed, "
                   f"{truth.speed_m_s / KN:.2f} kn, and commanded depth, "
                   f"{truth.depth_m / FT:.0f} ft, while the regulator flew). "
                   + ("Truth as identified: the value the regulator's parametrization "
                      "converges to (B11 with A11 and B21 held at the design model's)."
                      if lp.loop == _DEPTH else ""))
        else:
            cap = f"No truth linearization: {why}."
        title = f"Parameter convergence ({lp.loop} loop): estimate +-sigma against the truth"
        out += [f"<h2 id=\"convergence_{e(lp.loop)}\">{e(title)}</h2>",
                f"<figure><img alt=\"{e(title)}\" src=\"{conv}\">"
                f"<figcaption>{e(cap)}</figcaption></figure>",
                _final_table(res, lp, names, truth)]
        title = f"Regulator mode and identifier health ({lp.loop} loop)"
        out += [f"<h2 id=\"stc_mode_{e(lp.loop)}\">{e(title)}</h2>",
                f"<figure><img alt=\"{e(title)}\" src=\"{health}\"><figcaption>Mode "
                "and reason per CCS cycle; NIS: the mean normalized innovation squared per "
                "scalar measurement, and the fraction the residual gate rejected, over the "
                "supervisor's window.</figcaption></figure>"]
    return out


def write_figure(res: RunResult, path: str | Path) -> None:
    """The run's overview figure (``run.png``): track (latitude and longitude in plain
    degrees, waypoints, fixes), depth profile, heading (unwrapped) and fins.

    Parameters
    ----------
    res
        The run.
    path
        PNG file to write (overwritten).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s, t = res.signals, res.time / 60.0
    fig, ax = plt.subplots(2, 2, figsize=(12, 9))
    a = ax[0, 0]
    _track(a, res, ms=4.0)
    a.legend(fontsize=8)
    a.set_title("track")
    a = ax[0, 1]
    a.plot(t, _in_file_units(res, "depth"), label="depth")
    a.plot(t, _in_file_units(res, "depth_cmd"), "--", label="command")
    a.invert_yaxis()
    a.set_ylabel(_label(res, "depth"))
    a.set_title("depth profile")
    a.legend(fontsize=8)
    a = ax[1, 0]
    a.plot(t, unwrap_deg(s["heading"]), label="heading")
    a.plot(t, unwrap_deg(s["heading_cmd"]), "--", label="command")
    a.set_ylabel("heading (deg, unwrapped)")
    a.set_xlabel("mission time (min)")
    a.legend(fontsize=8)
    a = ax[1, 1]
    a.plot(t, np.degrees(0.5 * (s["upper_rudder"] + s["lower_rudder"])), label="rudder")
    a.plot(t, np.degrees(0.5 * (s["port_elevator"] + s["starboard_elevator"])), label="elevator")
    a.set_ylabel("fin (deg)")
    a.set_xlabel("mission time (min)")
    a.legend(fontsize=8)
    sm = res.summary
    fig.suptitle(f"{res.mission} on {res.vehicle} (scenario {res.scenario}, seed {res.seed}, "
                 f"{res.fix}): {sm['waypoints_captured']}/{sm['waypoints_total']} waypoints, "
                 f"final position error {sm['final_position_error_m']:.0f} m")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _summary_table(res: RunResult, wall_s: float | None) -> str:

    rows = summary_rows(res, 0.0 if wall_s is None else wall_s)
    body = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
                   for k, v in rows if not (wall_s is None and k == "wall time"))
    return f"<table class=\"summary\">{body}</table>"


def _events_table(res: RunResult) -> str:
    ev = res.events
    if not ev:
        return "<p>No events.</p>"
    counts = Counter(str(e["kind"]) for e in ev)
    label = ", ".join(f"{n} {k}" for k, n in sorted(counts.items()))
    rows = []
    for e in ev:
        kind = str(e["kind"])
        cls = " class=\"warn\"" if kind in WARNING_KINDS else ""
        rows.append(f"<tr{cls}><td class=\"num\">{float(e['t_s']):.0f}</td>"
                    f"<td>{html.escape(kind)}</td><td class=\"num\">{html.escape(str(e.get('index', '')))}</td>"
                    f"<td>{html.escape(str(e.get('detail', '')))}</td></tr>")
    table = ("<table class=\"events\"><tr><th>t (s)</th><th>kind</th><th>index</th>"
             "<th>detail</th></tr>" + "".join(rows) + "</table>")
    opened = " open" if len(ev) <= OPEN_EVENTS else ""
    return (f"<details{opened}><summary>{len(ev)} events ({html.escape(label)})</summary>"
            f"{table}</details>")


def render(res: RunResult, wall_s: float | None = None) -> str:
    """The report as an HTML string.

    Parameters
    ----------
    res
        The run.
    wall_s
        Wall time of the run (s), shown in the summary when given.

    Returns
    -------
    str
        A complete HTML document without external references.
    """
    e = html.escape
    figs = _figures(res)
    meta = "".join(f"<span><b>{e(k)}</b> {e(str(v))}</span>" for k, v in (
        ("mission", res.mission), ("vehicle", res.vehicle), ("seed", res.seed),
        ("fix", res.fix), ("controller", res.controller), ("scenario", res.scenario)))
    parts = [
        "<!DOCTYPE html>",
        "<html lang=\"en\"><head><meta charset=\"utf-8\">",
        f"<title>UFSS run: {e(res.mission)} on {e(res.vehicle)}, seed {e(str(res.seed))}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>UFSS run: {e(res.mission)}</h1>",
        f"<p class=\"meta\">{meta}</p>",
        "<h2>Summary</h2>",
        _summary_table(res, wall_s),
    ]
    for fid, title in FIGURES:
        parts.append(f"<h2 id=\"{fid}\">{e(title)}</h2><figure><img alt=\"{e(title)}\" "
                     f"src=\"{figs[fid]}\"></figure>")
    parts += _stc_sections(res)
    parts += ["<h2>Events</h2>", _events_table(res), "</body></html>"]
    return "\n".join(parts) + "\n"


def write_report(res: RunResult, path: str | Path, wall_s: float | None = None) -> None:
    """Write the run's self-contained HTML report.

    Parameters
    ----------
    res
        The run.
    path
        HTML file to write (overwritten; UTF-8).
    wall_s
        Wall time of the run (s), shown in the summary when given.
    """
    Path(path).write_text(render(res, wall_s), encoding="utf-8")
