"""Software in the loop: the flight CCS flying the 6-DOF vehicle through a mission file.

The run is in Rust (``ufss_sim::sil``; seed paper, Fig. 2): the vehicle is integrated at
0.1 s, its sensors (12-bit A/D, OMEGA or GPS, one seeded generator) are sampled at the CCS
rate (1 Hz) into the CCS sensor frame, and the CCS actuator frame drives the fins, propeller,
ballast pump and trim mass. One telemetry row per CCS cycle holds truth and the CCS's
estimates, commands, modes, integrator and saturations. SI inside; the files written by
``ufss run`` carry the paper's units in the column names.

Examples
--------
>>> import ufss
>>> r = ufss.run("survey", scenario="demo", seed=0)  # doctest: +SKIP
>>> r.summary["waypoints_captured"], r.to_pandas()["depth"].max()  # doctest: +SKIP
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
import sys
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from . import _core
from . import data as data_files
from .errors import UfssError
from .units import FT, INCH, KN, LB, NMI

__all__ = ["RunResult", "run", "CONTROLLERS", "FIXES", "file_columns", "summary_rows",
           "capture_ring"]

#: Controllers the flight CCS offers: the paper's Phase I classical autopilots.
CONTROLLERS: tuple[str, ...] = ("classical",)
#: Position-fix receivers: the paper's OMEGA, or GPS.
FIXES: tuple[str, ...] = ("omega", "gps")


@dataclass
class RunResult:
    """A finished software-in-the-loop run.

    Attributes
    ----------
    time : ndarray, shape (N,)
        Mission time of each CCS cycle (s).
    signals : dict of str to ndarray
        Telemetry columns (SI; ``units`` gives each unit; codes and flags as floats).
    units : dict of str to str
        Unit of each signal.
    events : list of dict
        ``t_s``, ``kind`` (``waypoint_captured``, ``waypoint_passed``, ``fix_accepted``,
        ``fix_rejected``, ``mode_change``, ``abort``, ``surfaced``, ``sensor_screened``,
        ``popup_timeout``, ``waypoint_skipped``, ``acoustic_sent``, ``acoustic_lost``,
        ``acoustic_received``, ``acoustic_rejected``, ``acoustic_reply``), ``index``,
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

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.signals[name]

    def to_pandas(self) -> Any:
        """The telemetry as a :class:`pandas.DataFrame` indexed by time (s); units in
        ``df.attrs["units"]``."""
        import pandas as pd

        df = pd.DataFrame(self.signals, index=pd.Index(self.time, name="time"))
        df.attrs["units"] = dict(self.units)
        return df

    def events_frame(self) -> Any:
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


def run(mission: str | Path, vehicle: str | None = None, controller: str = "classical",
        seed: int = 0, fix: str | None = None, current: tuple[float, float] | None = None,
        duration: float | None = None, scenario: str | Path | None = None,
        progress: bool | Callable[[float, float], Any] | None = None) -> RunResult:
    """Fly a mission file with the flight CCS on the 6-DOF vehicle.

    Parameters
    ----------
    mission
        Mission TOML file, or a shipped mission name (``"survey"``, ``"timed"``:
        :func:`ufss.data.names` ``("missions")``).
    vehicle
        Shipped vehicle name or vehicle TOML path; ``None``: ``"ufss"``.
    controller
        ``"classical"`` (the paper's Phase I autopilots; the only one the flight CCS has).
    seed
        Seed of the sensor noise, fix errors and acoustic losses (0 <= seed < 2**64).
    fix
        Position-fix receiver: ``"omega"`` (the paper's) or ``"gps"``; ``None``: the
        scenario's, else OMEGA.
    current
        Uniform current north, east (m/s); ``None``: the scenario's, else none.
    duration
        Longest run (s); ``None``: the mission's time limit plus 20 minutes.
    scenario
        Scenario TOML file, or a shipped scenario name (``"demo"``, ``"faults"``): current,
        receiver, sensor faults, acoustic link and the commands the ship sends; ``None``: calm
        water, no faults, no commands.
    progress
        ``True``: a progress bar on standard error for runs that take over 2 s; ``False``:
        none; ``None``: a bar when standard error is a terminal; a callable:
        ``progress(t_s, limit_s)`` every 600 CCS cycles (an exception it raises, e.g.
        KeyboardInterrupt, stops the run and is raised again).

    Returns
    -------
    RunResult

    Raises
    ------
    UfssError
        Bad mission or scenario file (file:line: key) or name, vehicle, seed, controller,
        fix or current.
    """
    vehicle = "ufss" if vehicle is None else str(vehicle)
    if controller not in CONTROLLERS:
        raise UfssError(f"controller {controller!r}: allowed: {', '.join(CONTROLLERS)}")
    if fix is not None and fix not in FIXES:
        raise UfssError(f"fix {fix!r}: allowed: {', '.join(FIXES)}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64:
        raise UfssError(f"seed {seed!r}: must be an integer 0 <= seed < 2**64")
    cur: tuple[float, float] | None = None
    if current is not None:
        try:
            cn, ce = (float(c) for c in current)
        except (TypeError, ValueError):
            raise UfssError(f"current {current!r}: give (north, east) in m/s") from None
        if not (np.isfinite(cn) and np.isfinite(ce)):
            raise UfssError(f"current {current!r}: must be finite")
        cur = (cn, ce)
    path = data_files.resolve("missions", mission)
    if scenario is not None:
        scenario = data_files.resolve("scenarios", scenario)
    bar = None
    callback: Callable[[float, float], Any] | None
    if callable(progress):
        callback = progress
    elif progress or (progress is None and sys.stderr.isatty()):
        bar, callback = _progress_bar(path.stem)
    else:
        callback = None
    try:
        d = _core.run_mission(str(path), vehicle, int(seed), fix, cur,
                              None if duration is None else float(duration),
                              scenario=None if scenario is None else str(scenario),
                              progress=callback)
    except _core.MissionFileError as exc:
        raise UfssError(str(exc)) from None
    except _core.VehicleFileError as exc:
        raise UfssError(str(exc)) from None
    except ValueError as exc:
        raise UfssError(f"{path}: {exc}") from None
    finally:
        if bar is not None:
            bar.close()
    data = np.asarray(d["data"])
    names, units = list(d["names"]), list(d["units"])
    signals = {n: np.ascontiguousarray(data[:, i]) for i, n in enumerate(names) if n != "t"}
    cne = d["current_ne_m_s"]
    return RunResult(
        time=np.ascontiguousarray(data[:, names.index("t")]),
        signals=signals,
        units={n: u for n, u in zip(names, units) if n != "t"},
        events=[dict(e) for e in d["events"]],
        summary=dict(d["summary"]),
        mission=str(d["mission"]),
        waypoints=[dict(w) for w in d["waypoints"]],
        vehicle=vehicle,
        seed=int(seed),
        fix=str(d["fix"]),
        controller=controller,
        scenario=str(d["scenario"]),
        current=(float(cne[0]), float(cne[1])),
    )



#: SI unit -> (file unit suffix, factor dividing the SI value).
_FILE_UNITS: dict[str, tuple[str, float]] = {
    "deg": ("deg", 1.0),
    "rad": ("deg", np.pi / 180.0),
    "rad/s": ("deg_s", np.pi / 180.0),
    "m/s": ("kn", KN),
    "kg": ("lb", LB),
    "rpm": ("rpm", 1.0),
    "s": ("s", 1.0),
    "1": ("frac", 1.0),
}
#: Vertical quantities in feet (the paper's depth unit); horizontal distances stay in metres.
_FEET = {"depth", "depth_cmd", "depth_error"}


def file_columns(res: RunResult) -> dict[str, np.ndarray]:
    """The telemetry with the paper's units in the column names.

    Parameters
    ----------
    res
        The run.

    Returns
    -------
    dict of str to ndarray
        ``time_s`` first, then every signal, e.g. ``depth_ft``, ``heading_deg``,
        ``speed_kn``, ``ballast_cmd_lb``, ``trim_in``, ``mode_code``.
    """
    out: dict[str, np.ndarray] = {"time_s": res.time}
    for name, v in res.signals.items():
        unit = res.units[name]
        if name in _FEET:
            out[f"{name}_ft"] = v / FT
        elif name in ("trim", "trim_cmd"):
            out[f"{name}_in"] = v / INCH
        elif unit in _FILE_UNITS:
            suffix, k = _FILE_UNITS[unit]
            out[f"{name}_{suffix}"] = v / k
        elif unit == "m":
            out[f"{name}_m"] = v
        else:  # code, flag, index, bits
            out[f"{name}_{unit}"] = v
    return out


def missed_recovery(res: RunResult) -> float | None:
    """The true distance (m) from the recovery point when the CCS declared the mission complete,
    if it is beyond what navigation error explains (the last waypoint's capture radius plus
    three fix standard deviations); else ``None``. A mission flown against a current it cannot
    stem "completes" on its estimate tens of kilometres away."""
    s = res.summary
    d = s.get("completion_distance_to_recovery_m")
    if not s["completed"] or d is None or not res.waypoints:
        return None
    allowed = float(res.waypoints[-1]["capture_radius_m"]) + 3.0 * float(s.get("fix_sigma_m") or 0.0)
    return float(d) if d > allowed else None


def summary_rows(res: RunResult, wall_s: float) -> list[tuple[str, str]]:
    """The summary as (label, value) rows for printing."""
    s = res.summary

    def opt(v: Any, fmt: str) -> str:
        return "n/a" if v is None else format(v, fmt)

    ce, ct = s["current_estimate_ne_m_s"], s["current_truth_ne_m_s"]
    missed = missed_recovery(res)
    return [
        ("mission", f"{res.mission} on {res.vehicle}, seed {res.seed}, {res.fix} fixes, "
                    f"scenario {res.scenario}"),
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


def _progress_bar(name: str) -> tuple[Any, Callable[[float, float], None]]:
    """A tqdm bar in mission time on standard error, shown once a run has taken 2 s."""
    from tqdm import tqdm

    bar = tqdm(total=None, desc=f"flying {name}", unit="s", unit_scale=False, delay=2.0,
               file=sys.stderr, leave=False, dynamic_ncols=True,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} s mission time "
                          "[{elapsed}<{remaining}]")

    def update(t_s: float, limit_s: float) -> None:
        if bar.total != limit_s:
            bar.total = limit_s
        bar.update(t_s - bar.n)

    return bar, update
