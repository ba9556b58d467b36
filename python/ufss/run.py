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

from dataclasses import dataclass
from pathlib import Path
import sys
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import _core
from . import data as data_files
from .errors import UfssError
from .telemetry import FT, RunResult, capture_ring, file_columns, summary_rows

# RunResult and the file presentation live in the leaf module ``ufss.telemetry`` (shared
# with ``ufss.report`` and ``ufss.mcap_log``); they are re-exported here.
__all__ = ["RunResult", "run", "CONTROLLERS", "LOOPS", "PHASE2_DEFAULTS", "FIXES", "WORDS", "FT",
           "file_columns", "summary_rows", "capture_ring", "FILE_KEYS", "SOURCES", "ControllerPlan",
           "controller_plan", "mission_controller"]

#: Controllers the flight CCS offers (``ufss_sim::sil::controller::CONTROLLERS``): the
#: paper's Phase I classical autopilots, the Phase II LQG of mission flight on a fixed design
#: (depth-keeping, and the depth changes when the controller file has a ``[reference]``) and
#: the self-tuning regulators (docs/phase2.md, "In the CCS").
CONTROLLERS: tuple[str, ...] = tuple(_core.SIL_CONTROLLERS)
#: The loops a Phase II controller can fly (``ufss_sim::sil::controller::LOOPS``); by default
#: both, the others stay on Phase I.
LOOPS: tuple[str, ...] = tuple(_core.SIL_LOOPS)
#: The Phase II files used when a Phase II controller is asked for without them: the
#: vehicle-derived depth/pitch model and its controller file, the heading model (from the
#: vehicle's linearization) and its controller file.
PHASE2_DEFAULTS: dict[str, str] = {"model": "ufss_depth_vehicle",
                                   "controller_file": "ufss_depth_vehicle",
                                   "heading_model": "ufss_heading",
                                   "heading_controller_file": "ufss_heading"}
#: Words the flight CCS flies in (``ufss_sim::sil::WORDS``): the ground code's f64 and a
#: 32-bit flight computer's f32 (docs/phase2.md, "The f32 flight computer").
WORDS: tuple[str, ...] = tuple(_core.SIL_WORDS)
#: Position-fix receivers: the paper's OMEGA, or GPS.
FIXES: tuple[str, ...] = ("omega", "gps")


def run(mission: str | Path, vehicle: str | None = None, controller: str | None = None,
        seed: int = 0, fix: str | None = None, current: tuple[float, float] | None = None,
        duration: float | None = None, scenario: str | Path | None = None,
        progress: bool | Callable[[float, float], Any] | None = None,
        overrides: Mapping[str, str] | None = None,
        perturb: str | Mapping[str, float | str] | None = None,
        model: str | Path | None = None, controller_file: str | Path | None = None,
        design_model: str | Path | None = None, schedule: str | Path | None = None,
        loops: str | Sequence[str] | None = None, heading_model: str | Path | None = None,
        heading_controller_file: str | Path | None = None, word: str = "f64") -> RunResult:
    """Fly a mission file with the flight CCS on the 6-DOF vehicle.

    Parameters
    ----------
    mission
        Mission TOML file, or a shipped mission name (``"survey"``, ``"timed"``:
        :func:`ufss.data.names` ``("missions")``).
    vehicle
        Shipped vehicle name or vehicle TOML path; ``None``: ``"ufss"``.
    controller
        ``None``: the mission file's ``[controller] law``, else ``"classical"``; given, it
        overrides the mission file's (:func:`controller_plan`; ``RunResult.controller_sources``
        says where each part came from). ``"classical"`` (the paper's Phase I autopilots), ``"lqg"`` (the Phase II LQG in
        mission flight on the fixed design of ``model`` and ``controller_file``: depth-keeping,
        and the depth changes on a moving reference when the controller file has a
        ``[reference]``, as the shipped one; Phase I in the other modes), ``"adaptive"`` (the self-tuning
        regulator: the identifier on line, the schedule's gains at the estimate, the
        supervisor falling back to Phase I) or ``"adaptive-online"`` (the same with the DARE
        solved on board at each batch); docs/phase2.md, "In the CCS". A Phase II controller
        flies the loops of ``loops`` (the depth loop on ``model`` and ``controller_file``, the
        heading loop on :data:`PHASE2_DEFAULTS`' heading files), the others on Phase I.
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
    overrides
        Dotted scenario keys set on top of the scenario file (or of calm water), each value
        TOML text (``{"ocean.current_kn": "[0.5, 0.0]", "receiver.fix": '"gps"',
        "sensors.depth.wild_probability": "0.01", "sensors.depth.wild_ft": "330"}``; a value
        that is not TOML is taken as text): ``ufss run --set KEY=VALUE``. The result is
        checked like a scenario file (an unknown key is refused by name). ``fix`` and
        ``current``, when given, still win.
    perturb
        Vehicle perturbation (:func:`ufss.vehicle.perturbation`): scale factors on named
        hydrodynamic terms and mass/buoyancy offsets, e.g. ``{"damping.linear[4]": 1.1,
        "mass": "5kg"}`` or ``"damping.linear[4]=1.1,mass=5kg"``; ``None``: none.
    model
        Phase II: the depth/pitch model file (or shipped name) whose units and outputs the
        law uses; ``None``: the mission file's ``[controller] model``, else
        :data:`PHASE2_DEFAULTS`. Only with a Phase II controller.
    controller_file
        Phase II: the controller file (or shipped name): weights, noise, schedule grid;
        ``None``: the mission file's, else :data:`PHASE2_DEFAULTS`. Only with a Phase II
        controller.
    design_model
        ``"lqg"`` only: design the fixed LQG on this model file (or shipped name) instead of
        ``model`` (the oracle: a model of the vehicle actually flown); ``None``: the mission
        file's, else ``model``.
    schedule
        ``"adaptive"`` only: the gain schedule (the folder ``ufss schedule`` wrote, or its
        ``schedule.ufss``); ``None``: the mission file's, else computed in memory from
        ``controller_file`` and ``model``.
    loops
        Phase II: the loops the controller flies, ``"depth"`` and/or ``"heading"`` (a
        sequence, or comma-separated text); ``None``: both (:data:`LOOPS`). Only with a
        Phase II controller.
    heading_model, heading_controller_file
        Phase II, the heading loop: its model file (states sway, yaw rate, heading; outputs
        heading and yaw rate) and controller file (``loop = "heading"``), or shipped names;
        ``None``: the mission file's, else :data:`PHASE2_DEFAULTS` (``ufss_heading``). Only
        with a Phase II controller.
    word
        The word the flight CCS flies in (:data:`WORDS`): ``"f64"`` (default) or ``"f32"``,
        a 32-bit flight computer: the configuration (both loops' laws and tables) is
        validated in f64, cast to f32 and validated again (a value beyond f32's range or a
        Phase II loop no longer stable is an error naming the field); sensor readings enter
        the CCS rounded to f32, its commands and telemetry leave widened to f64; the world
        stays f64.

    Returns
    -------
    RunResult

    Raises
    ------
    UfssError
        Bad mission or scenario file (file:line: key) or name, vehicle, seed, controller,
        fix, current, perturbation or word, or a configuration that does not fit the word.
    """
    from .vehicle import perturbation

    perturb_si = perturbation(perturb)
    vehicle = "ufss" if vehicle is None else str(vehicle)
    if word not in WORDS:
        raise UfssError(f"word {word!r}: allowed: {', '.join(WORDS)}")
    plan = controller_plan(mission, controller, {
        "model": model, "controller_file": controller_file, "design_model": design_model,
        "schedule": schedule, "heading_model": heading_model,
        "heading_controller_file": heading_controller_file})
    phase2 = plan.files
    if phase2:
        phase2["loops"] = ",".join(_loops(loops))
    elif loops is not None:
        raise UfssError(f"loops {loops!r}: only with a Phase II controller "
                        f"({', '.join(c for c in CONTROLLERS if c != 'classical')}); the "
                        f"controller flown is {plan.law!r} ({plan.sources['law']})")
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
                              progress=callback,
                              overrides=None if not overrides else
                              [(str(k), str(v)) for k, v in overrides.items()],
                              perturb=list(perturb_si.items()) or None,
                              controller=plan.law,
                              model=phase2.get("model"),
                              controller_file=phase2.get("controller_file"),
                              design_model=phase2.get("design_model"),
                              schedule=phase2.get("schedule"),
                              heading_model=phase2.get("heading_model"),
                              heading_controller_file=phase2.get("heading_controller_file"),
                              loops=phase2["loops"].split(",") if phase2 else None, word=word)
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
        controller=plan.law,
        scenario=str(d["scenario"]),
        current=(float(cne[0]), float(cne[1])),
        perturbation=perturb_si,
        phase2_files=dict(phase2),
        controller_sources=dict(plan.sources),
        controller_notes=list(plan.notes),
        word=str(d["word"]),
    )


#: The Phase II files a run takes: key -> (kind of file, the controllers that take it), from
#: the native ``CONTROLLER_FILE_KEYS`` (``ufss_sim::mission``), the one table the mission
#: file's ``[controller]`` table and ``ufss run``'s options follow.
FILE_KEYS: dict[str, tuple[str, tuple[str, ...]]] = {
    k: (kind, tuple(laws)) for k, kind, laws in _core.CONTROLLER_FILE_KEYS}
#: Where a run's controller and each of its files came from (``RunResult.controller_sources``).
SOURCES: tuple[str, ...] = ("option", "mission file", "default")


@dataclass(frozen=True)
class ControllerPlan:
    """The controller a run flies and its files, merged from the options (``ufss run
    --controller ...``, :func:`run`'s keywords) over the mission file's ``[controller]``
    table over the defaults.

    Attributes
    ----------
    law : str
        The controller flown (:data:`CONTROLLERS`).
    files : dict of str to str
        The Phase II files flown, resolved (:data:`FILE_KEYS` key -> path); empty for the
        classical controller.
    sources : dict of str to str
        ``law`` and every file key -> one of :data:`SOURCES`, e.g. ``{"law": "mission
        file", "model": "option", "controller_file": "default"}``.
    notes : tuple of str
        What the options overrode in the mission file, and mission-file keys the
        controller flown does not take (ignored), one sentence each.
    """

    law: str
    files: dict[str, str]
    sources: dict[str, str]
    notes: tuple[str, ...] = ()


def mission_controller(mission: str | Path) -> dict[str, Any] | None:
    """A mission file's ``[controller]`` table as written (``law``, ``line``, ``files``: key
    -> ``{"kind", "value", "line"}``), or ``None`` without one.

    Raises
    ------
    UfssError
        The mission file is refused (every problem, file:line: key).
    """
    try:
        c = _core.check_mission(str(data_files.resolve("missions", mission)))["controller"]
    except _core.MissionFileError as exc:
        raise UfssError(str(exc)) from None
    return None if c is None else dict(c)


def _schedule_path(text: str | Path, base: Path | None, where: str) -> str:
    """A schedule folder or ``schedule.ufss`` (relative to ``base`` when given).

    Raises
    ------
    UfssError
        ``where``: not a schedule file nor a folder holding one.
    """
    sp = Path(text) if base is None else base / text
    if not (sp / "schedule.ufss" if sp.is_dir() else sp).is_file():
        raise UfssError(f"{where} {str(text)!r}: not a schedule.ufss file nor a folder holding "
                        "one (write one with ufss schedule MODEL --controller C --out DIR)")
    return str(sp)


def controller_plan(mission: str | Path, controller: str | None,
                    given: Mapping[str, str | Path | None]) -> ControllerPlan:
    """Merge the controller options over the mission file's ``[controller]`` table.

    The law is ``controller`` when given, else the mission file's ``law``, else
    ``"classical"``. Each file (:data:`FILE_KEYS`) is the option when given, else the mission
    file's when the law flown takes it (names resolved by :func:`ufss.data.resolve`, paths
    relative to the mission file), else the default (:data:`PHASE2_DEFAULTS`) for a Phase II
    law. Options the law flown does not take are refused; mission-file keys it does not take
    (the law was overridden) are ignored and said so in ``notes``.

    Parameters
    ----------
    mission
        The mission file or shipped name.
    controller
        The controller option (``None``: the mission file's).
    given
        The file options by key (``None``: not given).

    Returns
    -------
    ControllerPlan

    Raises
    ------
    UfssError
        Naming the argument, or ``mission.toml:LINE: controller.KEY`` for a file the mission
        names that does not exist.
    """
    unknown = sorted(set(given) - set(FILE_KEYS))
    if unknown:
        raise UfssError(f"{unknown[0]}: not a controller file; allowed: {', '.join(FILE_KEYS)}")
    if controller is not None and controller not in CONTROLLERS:
        raise UfssError(f"controller {controller!r}: allowed: {', '.join(CONTROLLERS)}")
    path = data_files.resolve("missions", mission)
    table = mission_controller(path)
    notes: list[str] = []
    if controller is not None:
        law, sources = controller, {"law": "option"}
        if table is not None and table["law"] != controller:
            notes.append(f"controller {controller!r} (option) overrides the mission file's "
                         f"controller.law = {table['law']!r} ({path}:{table['line']})")
    elif table is not None:
        law, sources = str(table["law"]), {"law": "mission file"}
    else:
        law, sources = "classical", {"law": "default"}
    files: dict[str, str] = {}
    for key, (kind, laws) in FILE_KEYS.items():
        opt = given.get(key)
        mine = None if table is None else table["files"].get(key)
        if opt is not None:
            if law not in laws:
                phase2 = tuple(c for c in CONTROLLERS if c != "classical")
                which = (f"a Phase II controller ({', '.join(phase2)})" if laws == phase2
                         else f"controller {' or '.join(map(repr, laws))}")
                raise UfssError(f"{key}: only with {which}; the controller flown is {law!r} "
                                f"({sources['law']})")
            files[key] = (_schedule_path(opt, None, "schedule") if kind == "schedule"
                          else str(data_files.resolve(kind, opt)))
            sources[key] = "option"
            if mine is not None:
                notes.append(f"{key} (option) overrides the mission file's controller.{key} "
                             f"= {mine['value']!r} ({path}:{mine['line']})")
        elif mine is not None:
            where = f"{path}:{mine['line']}: controller.{key}:"
            if law not in laws:
                notes.append(f"the mission file's controller.{key} ({path}:{mine['line']}) is "
                             f"not used: controller {law!r} takes none")
                continue
            try:
                files[key] = (_schedule_path(mine["value"], path.parent, where)
                              if kind == "schedule" else
                              str(data_files.resolve(kind, mine["value"], base=path.parent)))
            except UfssError as exc:
                if kind == "schedule":
                    raise
                raise UfssError(f"{where} {exc}") from None
            sources[key] = "mission file"
        elif law in laws and key in PHASE2_DEFAULTS:
            files[key] = str(data_files.resolve(kind, PHASE2_DEFAULTS[key]))
            sources[key] = "default"
    return ControllerPlan(law, files, sources, tuple(notes))


def _loops(loops: str | Sequence[str] | None) -> list[str]:
    """The loops a Phase II controller flies: ``None`` is every loop of :data:`LOOPS`; a text
    is comma-separated (``"depth,heading"``).

    Raises
    ------
    UfssError
        An unknown, repeated or missing loop.
    """
    if loops is None:
        return list(LOOPS)
    items = [x.strip() for x in loops.split(",")] if isinstance(loops, str) else list(loops)
    allowed = ", ".join(LOOPS)
    if not items or any(not isinstance(x, str) or x not in LOOPS for x in items):
        raise UfssError(f"loops {loops!r}: give one or more of {allowed}, comma-separated")
    if len(set(items)) != len(items):
        raise UfssError(f"loops {loops!r}: a loop is named twice; allowed: {allowed}")
    return [x for x in LOOPS if x in items]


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
