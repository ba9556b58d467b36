"""A run as one self-contained HTML report.

One file with no external references: inline CSS, every figure an inline base64 PNG
(matplotlib, Agg backend), every text escaped with :func:`html.escape`. It holds a header
(mission, vehicle, seed, fix receiver, controller), the summary table (the rows ``ufss run``
prints), seven figures — track map, depth profile, heading, pitch, fins, navigation error,
current estimate — and the events table.

Examples
--------
>>> import ufss
>>> ufss.run("missions/survey.toml").report("report.html")  # doctest: +SKIP
"""

from __future__ import annotations

import base64
import html
import io
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from .telemetry import (WARNING_KINDS, RunResult, capture_ring, code_of, column, summary_rows,
                        unwrap_deg)

__all__ = ["write_report", "write_figure", "FIGURES"]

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
    return column(name, res.units[name]).label


def _in_file_units(res: RunResult, name: str) -> np.ndarray:
    """Signal ``name`` in the file units (``depth`` in ft, angles in deg, speeds in kn)."""
    return res.signals[name] / column(name, res.units[name]).scale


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
