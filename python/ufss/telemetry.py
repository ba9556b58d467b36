"""What a software-in-the-loop run produced, and how it is presented in the files.

The leaf module that :mod:`ufss.run`, :mod:`ufss.report` and :mod:`ufss.mcap_log` all use (and
that imports none of them at module level): the :class:`RunResult` type, the description of
every telemetry column in the files (:class:`Column`: name, unit word, scale, axis label and,
for the code columns, the names of the codes), the event kinds with their severity, and the
printed summary rows.

Presentation of the files (``telemetry.csv``, ``telemetry.parquet``, the MCAP ``/telemetry``):

- numeric columns carry the paper's unit in the name: ``depth_ft``, ``heading_deg``,
  ``speed_kn``, ``ballast_lb``, ``trim_in``, ``battery_soc_fraction``; a name that already
  ends in its unit is not suffixed again (``rpm``, ``rpm_cmd``);
- flags are boolean columns without a suffix (``integrator_held``: ``True``/``False``);
- codes are categorical columns holding names (:data:`CATEGORIES`): ``mode`` (``mission``,
  ``pop-up``...), ``source``, ``fix`` (``none``/``accepted``/``rejected``) and ``depth_mode``;
  Parquet stores them dictionary-encoded (pandas ``category``), the CSV and the MCAP write
  the names.
- one row per CCS cycle (1 s): truth and the CCS's estimates at the cycle time, and the commands
  the cycle sent (``*_cmd``, ``rudder_cmd``...), which the actuators hold until the next row
  (zero-order hold), as the identifier assumes when it reads a log.

Examples
--------
>>> from ufss.telemetry import column
>>> column("depth", "m").file_name, column("mode", "code").categories[1]
('depth_ft', 'mission')
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
from numpy.typing import NDArray

from .units import FT, INCH, KN, LB, NMI

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["RunResult", "controller_chosen", "controller_row", "Column", "column", "columns", "file_columns", "file_frame",
           "CATEGORIES", "code_of", "EVENT_SEVERITY", "WARNING_KINDS", "summary_rows", "capture_ring",
           "summary_document", "unwrap_deg", "missed_recovery", "FT", "KN", "LB", "INCH"]


#: Names of the telemetry codes, by column: the flight code's ``CcsMode::code`` (abort codes
#: are 10 + ``Breach::code``; the names are those of the ``mode_change`` events),
#: ``CommandSource::code``, the fix code of ``ufss_sim::sil`` (0 none, 1 accepted, 2
#: rejected), ``DepthMode::code`` and the Phase II regulator's ``StcMode::code`` and
#: ``Reason::code`` (``ufss_flight::stc``).
CATEGORIES: dict[str, dict[int, str]] = {
    "mode": {0: "pre-dive", 1: "mission", 2: "pop-up", 3: "complete",
             11: "abort (MaxDepth)", 12: "abort (TimeLimit)", 13: "abort (Region)",
             14: "abort (Battery)", 15: "abort (SensorLoss)", 16: "abort (Commanded)"},
    "source": {0: "surface", 1: "waypoint", 2: "timed", 3: "pop-up", 4: "complete",
               5: "acoustic"},
    "fix": {0: "none", 1: "accepted", 2: "rejected"},
    "depth_mode": {0: "surface", 1: "transition", 2: "depth"},
    "stc_mode": {0: "phase1", 1: "lqg", 2: "adapting", 3: "held", 4: "fallback"},
    "stc_reason": {0: "none", 1: "not keeping (depth or heading)", 2: "outside the capture band",
                   3: "input fault", 4: "warming up", 5: "sigma high",
                   6: "identifier unhealthy", 7: "new gains unstable", 8: "identifier error",
                   9: "estimate not finite", 10: "estimate off the grid", 11: "filter diverging",
                   12: "filter locked out", 13: "no stabilizing gains"},
}
# The heading loop's regulator has the same codes (the same flight code, `stc_heading_*`).
CATEGORIES["stc_heading_mode"] = CATEGORIES["stc_mode"]
CATEGORIES["stc_heading_reason"] = CATEGORIES["stc_reason"]



def code_of(signal: str, name: str) -> float:
    """The telemetry code (as the float in ``RunResult.signals``) of category ``name`` of the
    code column ``signal``, e.g. ``code_of("fix", "accepted") == 1.0``.

    Raises
    ------
    KeyError
        ``signal`` is not a code column or ``name`` not one of its categories.
    """
    for code, n in CATEGORIES[signal].items():
        if n == name:
            return float(code)
    raise KeyError(f"{signal}: no category {name!r}")


#: Every event kind and its severity (``"info"`` or ``"warning"``): warnings are highlighted
#: in the report and logged at level WARNING in the MCAP file.
EVENT_SEVERITY: dict[str, str] = {
    "waypoint_captured": "info",
    "waypoint_passed": "info",
    "fix_accepted": "info",
    "fix_rejected": "warning",
    "mode_change": "info",
    "abort": "warning",
    "surfaced": "info",
    "sensor_screened": "warning",
    "popup_timeout": "warning",
    "waypoint_skipped": "info",
    "acoustic_sent": "info",
    "acoustic_lost": "warning",
    "acoustic_received": "info",
    "acoustic_rejected": "warning",
    "acoustic_reply": "info",
    "controller_mode": "info",
    "fault_started": "warning",
    "fault_ended": "info",
    "vehicle_changed": "warning",
}
#: Event kinds of severity ``"warning"``.
WARNING_KINDS: frozenset[str] = frozenset(k for k, v in EVENT_SEVERITY.items() if v == "warning")


@dataclass(frozen=True)
class Column:
    """How one telemetry signal is written to the files.

    Attributes
    ----------
    name : str
        Signal name (``RunResult.signals`` key, SI).
    si_unit : str
        Its SI unit as the simulator gives it (``"m"``, ``"rad"``, ``"1"``, ``"flag"``,
        ``"code"``...).
    file_name : str
        Column name in the files.
    unit : str
        Unit word in the files: ``"ft"``, ``"deg"``, ``"kn"``, ``"fraction"``, ``"boolean"``,
        ``"category"``...
    scale : float
        File value = SI value / ``scale`` (1 for flags and codes).
    label : str
        Axis label, e.g. ``"depth (ft)"``.
    categories : dict of int to str or None
        Code -> name, for the code columns.
    """

    name: str
    si_unit: str
    file_name: str
    unit: str
    scale: float
    label: str
    categories: Mapping[int, str] | None = None


#: SI unit -> (unit word in the files, factor dividing the SI value).
_FILE_UNITS: dict[str, tuple[str, float]] = {
    "deg": ("deg", 1.0),
    "rad": ("deg", np.pi / 180.0),
    "rad/s": ("deg_s", np.pi / 180.0),
    "m/s": ("kn", KN),
    "kg": ("lb", LB),
    "m": ("m", 1.0),
    "rpm": ("rpm", 1.0),
    "s": ("s", 1.0),
    "1": ("fraction", 1.0),
}
#: Lengths in the paper's units other than metres: vertical quantities in feet (the paper's
#: depth unit; horizontal distances stay in metres), the trim mass's travel in inches.
_LENGTHS: dict[str, tuple[str, float]] = {
    "depth": ("ft", FT), "depth_cmd": ("ft", FT), "depth_error": ("ft", FT),
    "trim": ("in", INCH), "trim_cmd": ("in", INCH),
}


def column(name: str, si_unit: str) -> Column:
    """The file presentation of signal ``name`` in ``si_unit``.

    Parameters
    ----------
    name
        Signal name.
    si_unit
        Its SI unit (``RunResult.units[name]``).

    Returns
    -------
    Column
    """
    words = name.split("_")
    if si_unit == "flag":
        return Column(name, si_unit, name, "boolean", 1.0, f"{name.replace('_', ' ')} (true/false)")
    if si_unit == "code":
        return Column(name, si_unit, name, "category", 1.0, name.replace("_", " "),
                      CATEGORIES.get(name, {}))
    if si_unit == "m" and name in _LENGTHS:
        unit, k = _LENGTHS[name]
    else:
        unit, k = _FILE_UNITS.get(si_unit, (si_unit, 1.0))  # N, index, bits: as given
    file_name = name if unit in words else f"{name}_{unit}"
    shown = unit.replace("_s", "/s")
    return Column(name, si_unit, file_name, unit, k, f"{name.replace('_', ' ')} ({shown})")


def columns(res: RunResult) -> list[Column]:
    """The file presentation of every signal of a run, in telemetry order.

    Parameters
    ----------
    res
        The run.

    Returns
    -------
    list of Column
    """
    return [res.column(n) for n in res.signals]


def _names(c: Column, v: NDArray[np.float64]) -> NDArray[np.object_]:
    """Code column values -> their names (``None`` where NaN, ``"code N"`` if unnamed)."""
    cats = c.categories or {}
    out = np.empty(len(v), dtype=object)
    for i, x in enumerate(v.tolist()):
        out[i] = None if x != x else cats.get(int(x), f"code {int(x)}")
    return out


def file_columns(res: RunResult) -> dict[str, NDArray[Any]]:
    """The telemetry as written to the files: ``time_s``, then every signal in the paper's
    units (float), flags as booleans and codes as names (object arrays of str).

    Parameters
    ----------
    res
        The run.

    Returns
    -------
    dict of str to ndarray
        ``time_s`` first, then every signal, e.g. ``depth_ft``, ``heading_deg``,
        ``speed_kn``, ``ballast_cmd_lb``, ``trim_in``, ``mode``, ``integrator_held``.
    """
    out: dict[str, NDArray[Any]] = {"time_s": res.time}
    for c in columns(res):
        v = res.signals[c.name]
        if c.unit == "boolean":
            out[c.file_name] = v != 0.0
        elif c.unit == "category":
            out[c.file_name] = _names(c, v)
        else:
            out[c.file_name] = v / c.scale
    return out


def file_frame(res: RunResult) -> pd.DataFrame:
    """The telemetry as a :class:`pandas.DataFrame` of :func:`file_columns`, the code columns
    categorical (every named code a category, in code order), for the CSV and Parquet files.

    Parameters
    ----------
    res
        The run.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    df = pd.DataFrame(file_columns(res))
    for c in columns(res):
        if c.unit == "category":
            names = list((c.categories or {}).values())
            extra = sorted(set(df[c.file_name].dropna()) - set(names))
            df[c.file_name] = pd.Categorical(df[c.file_name], categories=names + extra)
    return df


def unwrap_deg(rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """An angle series (rad) in degrees without the 360-degree jumps at north (NaNs kept).

    Parameters
    ----------
    rad
        Angles (rad).

    Returns
    -------
    ndarray
        Degrees, continuous where the input is.
    """
    out = np.degrees(np.asarray(rad, dtype=np.float64))
    ok = np.isfinite(out)
    out[ok] = np.degrees(np.unwrap(np.radians(out[ok])))
    return out


@dataclass
class RunResult:
    """A finished software-in-the-loop run.

    Attributes
    ----------
    time : ndarray, shape (N,)
        Mission time of each CCS cycle (s).
    signals : dict of str to ndarray
        Telemetry columns (SI; ``units`` gives each unit; codes and flags as floats; the
        names of the codes in :data:`ufss.telemetry.CATEGORIES`).
    units : dict of str to str
        Unit of each signal.
    events : list of dict
        ``t_s``, ``kind`` (the keys of :data:`ufss.telemetry.EVENT_SEVERITY`), ``index``,
        ``detail``.
    summary : dict
        Waypoints captured of total, completion, abort, final position error (m), distance
        to the recovery point (m), max depth (m), mission time (s), fixes, dead-reckoning
        drift between fixes (% of distance run), current estimate and truth (m/s), the
        receiver's sigma (``fix_sigma_m``), acoustic commands sent/carried out and status
        replies heard, waypoints skipped.
    mission : str
        Mission name.
    waypoints : list of dict
        The mission's waypoints (name, lat_deg, lon_deg, depth_m, capture_radius_m).
    vehicle, seed, fix, controller
        What was flown.
    scenario : str
        Scenario name (``"calm"`` without a scenario file).
    current : tuple of float
        Uniform current flown in, north and east (m/s).
    perturbation : dict of str to float
        The vehicle perturbation flown (term -> SI value, :func:`ufss.vehicle.perturbation`);
        empty: the vehicle as its file says.
    phase2_files : dict of str to str
        The Phase II files flown (``model``, ``controller_file``, ``design_model``,
        ``schedule``: paths); empty for the classical controller.
    controller_sources : dict of str to str
        Where the controller (``law``) and each Phase II file came from: ``"option"``
        (``ufss run --controller ...`` or :func:`ufss.run`'s keyword), ``"mission file"``
        (its ``[controller]`` table) or ``"default"``.
    controller_notes : list of str
        What the options overrode in the mission file's ``[controller]`` table, and its
        keys the controller flown ignored.
    word : str
        The word the flight CCS flew in (``"f64"``, ``"f32"``).
    """

    time: NDArray[np.float64]
    signals: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    events: list[dict[str, Any]]
    summary: dict[str, Any]
    mission: str
    waypoints: list[dict[str, Any]] = field(default_factory=list)
    vehicle: str = "ufss"
    seed: int = 0
    fix: str = "omega"
    controller: str = "classical"
    scenario: str = "calm"
    current: tuple[float, float] = (0.0, 0.0)
    perturbation: dict[str, float] = field(default_factory=dict)
    phase2_files: dict[str, str] = field(default_factory=dict)
    controller_sources: dict[str, str] = field(default_factory=lambda: {"law": "default"})
    controller_notes: list[str] = field(default_factory=list)
    word: str = "f64"

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.signals[name]

    def column(self, name: str) -> Column:
        """The file presentation of signal ``name`` in its unit (:func:`column` of ``name``
        and ``units[name]``).

        Parameters
        ----------
        name
            Signal name (a key of ``signals``).

        Returns
        -------
        Column
        """
        return column(name, self.units[name])

    def to_pandas(self) -> pd.DataFrame:
        """The telemetry as a :class:`pandas.DataFrame` indexed by time (s); units in
        ``df.attrs["units"]``."""
        import pandas as pd

        df = pd.DataFrame(self.signals, index=pd.Index(self.time, name="time"))
        df.attrs["units"] = dict(self.units)
        return df

    def events_frame(self) -> pd.DataFrame:
        """The events as a :class:`pandas.DataFrame` (columns t_s, kind, index, detail)."""
        import pandas as pd

        return pd.DataFrame(self.events, columns=["t_s", "kind", "index", "detail"])

    def write_mcap(self, path: str | Path) -> None:
        """Write the run as an MCAP file for Foxglove and Rerun (Foxglove protobuf schemas for
        the positions, mission and events; JSON for the telemetry).

        Parameters
        ----------
        path
            File to write (overwritten).

        See Also
        --------
        ufss.mcap_log.write_mcap : the channels (``/truth/position``, ``/nav/position``,
            ``/fix/accepted``, ``/fix/rejected``, ``/mission``, ``/telemetry``, ``/events``)
            and the time base (2000-01-01 UTC plus mission time).
        """
        from .mcap_log import write_mcap

        write_mcap(self, path)

    def report(self, path: str | Path) -> None:
        """Write a self-contained HTML report of the run (inline CSS and figures).

        Parameters
        ----------
        path
            File to write (overwritten).

        See Also
        --------
        ufss.report.write_report : what the report holds.
        """
        from .report import write_report

        write_report(self, path)


def missed_recovery(res: RunResult) -> float | None:
    """The true distance (m) from the recovery point when the CCS declared the mission complete,
    if it is beyond what navigation error explains (the last waypoint's capture radius plus
    three fix standard deviations); else ``None``. A mission flown against a current it cannot
    stem "completes" on its estimate tens of kilometres away.

    Parameters
    ----------
    res
        The run.

    Returns
    -------
    float or None
    """
    s = res.summary
    d = s.get("completion_distance_to_recovery_m")
    if not s["completed"] or d is None or not res.waypoints:
        return None
    allowed = (float(res.waypoints[-1]["capture_radius_m"])
               + 3.0 * float(s.get("fix_sigma_m") or 0.0))
    return float(d) if d > allowed else None


def controller_chosen(res: RunResult) -> bool:
    """Whether the run's controller was chosen (by an option or the mission file) rather
    than the classical default: then the summary says where it and its files came from."""
    return res.controller_sources != {"law": "default"} or bool(res.controller_notes)


def controller_row(res: RunResult) -> str:
    """The controller and where it and each of its files came from, e.g. ``"adaptive
    (mission file); model ufss_depth_vehicle.toml (default), schedule sched (option)"``."""
    src = res.controller_sources
    parts = [f"{res.controller} ({src.get('law', 'default')})"]
    files = ", ".join(f"{k} {Path(v).name} ({src.get(k, 'default')})"
                      for k, v in res.phase2_files.items())
    return "; ".join(parts + ([files] if files else []))


def summary_rows(res: RunResult, wall_s: float) -> list[tuple[str, str]]:
    """The summary as (label, value) rows for printing.

    Parameters
    ----------
    res
        The run.
    wall_s
        Wall time of the run (s).

    Returns
    -------
    list of (str, str)
    """
    s = res.summary

    def opt(v: Any, fmt: str) -> str:
        return "n/a" if v is None else format(v, fmt)

    ce, ct = s["current_estimate_ne_m_s"], s["current_truth_ne_m_s"]
    missed = missed_recovery(res)
    return [
        ("mission", f"{res.mission} on {res.vehicle}, seed {res.seed}, {res.fix} fixes"),
        ("scenario", res.scenario),
        *([("controller", controller_row(res))] if controller_chosen(res) else []),
        ("waypoints captured", f"{s['waypoints_captured']} of {s['waypoints_total']}"
                               f" ({s['waypoints_passed']} passed outside the radius"
                               f", {s['waypoints_skipped']} skipped)"),
        ("outcome", ("not completed" if not s["completed"] else "completed" if missed is None
                     else f"completed on the CCS's estimate but {missed / 1000:.1f} km from the "
                          "recovery point (beyond capture radius + 3 fix sigmas)")
         + (f", ABORT ({s['abort']})" if s["abort"] else "")
         + (", surfaced" if s["surfaced"] else ", not at the surface")),
        ("mission time", f"{s['mission_time_s']:.0f} s ({s['mission_time_s'] / 3600:.2f} h)"),
        ("max depth", f"{s['max_depth_m'] / FT:.1f} ft"),
        ("distance run", f"{s['distance_run_m'] / NMI:.2f} nmi"),
        ("final position error", f"{s['final_position_error_m']:.1f} m (estimate - truth)"),
        ("recovery point", f"{opt(s['completion_distance_to_recovery_m'], '.0f')} m at completion, "
                           f"{opt(s['final_distance_to_recovery_m'], '.0f')} m at the end (truth)"),
        ("fixes", f"{s['fixes_accepted']} accepted, {s['fixes_rejected']} rejected"),
        ("acoustic link", f"{s['acoustic_sent']} commands sent, {s['acoustic_acted']} carried out, "
                          f"{s['acoustic_replies']} status replies heard"),
        ("DR drift between fixes", f"max {opt(s['dr_error_percent_max'], '.2f')} %, "
                                   f"mean {opt(s['dr_error_percent_mean'], '.2f')} % of distance run"),
        ("current (N, E)", f"estimate {ce[0] / KN:.3f}, {ce[1] / KN:.3f} kn; "
                           f"truth {ct[0] / KN:.3f}, {ct[1] / KN:.3f} kn"),
        ("wall time", f"{wall_s:.2f} s"),
    ]


def summary_document(res: RunResult, wall_s: float) -> dict[str, Any]:
    """The contents of ``summary.json``: what was flown (mission, scenario, vehicle, seed,
    fix receiver, controller, the vehicle perturbation when there is one, the flight CCS's
    word when it is not f64, the Phase II model and controller files when a Phase II
    controller flew, where the controller and its files came from (``controller_sources``,
    ``controller_notes``) when an option or the mission file chose it), the wall time,
    then the run's summary.

    Parameters
    ----------
    res
        The run.
    wall_s
        Wall time of the run (s).

    Returns
    -------
    dict
    """
    perturbed = {"perturbation": dict(res.perturbation)} if res.perturbation else {}
    phase2 = {"phase2_files": dict(res.phase2_files)} if res.phase2_files else {}
    chosen = ({"controller_sources": dict(res.controller_sources),
               "controller_notes": list(res.controller_notes)} if controller_chosen(res) else {})
    word = {"word": res.word} if res.word != "f64" else {}
    return {"mission": res.mission, "scenario": res.scenario, "vehicle": res.vehicle,
            **perturbed, "seed": res.seed, "fix": res.fix, "controller": res.controller,
            **word, **phase2, **chosen, "wall_time_s": wall_s, **res.summary}


def capture_ring(lat_deg: float, lon_deg: float, radius_m: float,
                 n: int = 48) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A closed circle of ``radius_m`` about a point, for maps (flat earth about the point).

    Parameters
    ----------
    lat_deg, lon_deg
        The centre (deg).
    radius_m
        Radius (m).
    n
        Segments; the ring has ``n + 1`` points, the last equal to the first.

    Returns
    -------
    lon, lat : ndarray, shape (n + 1,)
        The ring (deg).
    """
    a = np.linspace(0.0, 2.0 * np.pi, n + 1)
    a[-1] = 0.0
    r_lat = radius_m / 111_132.954  # m per degree of latitude (mean meridian)
    r_lon = r_lat / max(np.cos(np.radians(lat_deg)), 1e-9)
    return lon_deg + r_lon * np.sin(a), lat_deg + r_lat * np.cos(a)
