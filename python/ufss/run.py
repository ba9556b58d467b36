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

from pathlib import Path
import sys
from typing import Any, Callable, Mapping

import numpy as np

from . import _core
from . import data as data_files
from .errors import UfssError
from .telemetry import FT, RunResult, capture_ring, file_columns, summary_rows

# RunResult and the file presentation live in the leaf module ``ufss.telemetry`` (shared
# with ``ufss.report`` and ``ufss.mcap_log``); they are re-exported here.
__all__ = ["RunResult", "run", "CONTROLLERS", "PHASE2_DEFAULTS", "FIXES", "WORDS", "FT", "file_columns", "summary_rows",
           "capture_ring"]

#: Controllers the flight CCS offers (``ufss_sim::sil::controller::CONTROLLERS``): the
#: paper's Phase I classical autopilots, and the Phase II LQG of depth-keeping flight on a
#: fixed design (docs/phase2.md, "In the CCS").
CONTROLLERS: tuple[str, ...] = tuple(_core.SIL_CONTROLLERS)
#: The Phase II files used when a Phase II controller is asked for without them: the
#: vehicle-derived depth/pitch model and its controller file.
PHASE2_DEFAULTS: dict[str, str] = {"model": "ufss_depth_vehicle",
                                   "controller_file": "ufss_depth_vehicle"}
#: Words the flight CCS flies in (``ufss_sim::sil::WORDS``): the ground code's f64 and a
#: 32-bit flight computer's f32 (docs/phase2.md, "The f32 flight computer").
WORDS: tuple[str, ...] = tuple(_core.SIL_WORDS)
#: Position-fix receivers: the paper's OMEGA, or GPS.
FIXES: tuple[str, ...] = ("omega", "gps")


def run(mission: str | Path, vehicle: str | None = None, controller: str = "classical",
        seed: int = 0, fix: str | None = None, current: tuple[float, float] | None = None,
        duration: float | None = None, scenario: str | Path | None = None,
        progress: bool | Callable[[float, float], Any] | None = None,
        overrides: Mapping[str, str] | None = None,
        perturb: str | Mapping[str, float | str] | None = None,
        model: str | Path | None = None, controller_file: str | Path | None = None,
        design_model: str | Path | None = None, schedule: str | Path | None = None,
        word: str = "f64") -> RunResult:
    """Fly a mission file with the flight CCS on the 6-DOF vehicle.

    Parameters
    ----------
    mission
        Mission TOML file, or a shipped mission name (``"survey"``, ``"timed"``:
        :func:`ufss.data.names` ``("missions")``).
    vehicle
        Shipped vehicle name or vehicle TOML path; ``None``: ``"ufss"``.
    controller
        ``"classical"`` (the paper's Phase I autopilots), ``"lqg"`` (the Phase II LQG in
        depth-keeping mission flight on the fixed design of ``model`` and
        ``controller_file``; Phase I in the other modes), ``"adaptive"`` (the self-tuning
        regulator: the identifier on line, the schedule's gains at the estimate, the
        supervisor falling back to Phase I) or ``"adaptive-online"`` (the same with the DARE
        solved on board at each batch); docs/phase2.md, "In the CCS".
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
        law uses; ``None``: :data:`PHASE2_DEFAULTS`. Only with a Phase II controller.
    controller_file
        Phase II: the controller file (or shipped name): weights, noise, schedule grid;
        ``None``: :data:`PHASE2_DEFAULTS`. Only with a Phase II controller.
    design_model
        ``"lqg"`` only: design the fixed LQG on this model file (or shipped name) instead of
        ``model`` (the oracle: a model of the vehicle actually flown).
    schedule
        ``"adaptive"`` only: the gain schedule (the folder ``ufss schedule`` wrote, or its
        ``schedule.ufss``); ``None``: computed in memory from ``controller_file`` and
        ``model``.
    word
        The word the flight CCS flies in (:data:`WORDS`): ``"f64"`` (default) or ``"f32"``,
        a 32-bit flight computer: the configuration is validated in f64, cast to f32 and
        validated again (a value beyond f32's range or a Phase II loop no longer stable is
        an error naming the field); sensor readings enter the CCS rounded to f32, its
        commands and telemetry leave widened to f64; the world stays f64.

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
    if controller not in CONTROLLERS:
        raise UfssError(f"controller {controller!r}: allowed: {', '.join(CONTROLLERS)}")
    phase2 = _phase2_files(controller, model, controller_file, design_model, schedule)
    if word not in WORDS:
        raise UfssError(f"word {word!r}: allowed: {', '.join(WORDS)}")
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
                              controller=phase2.get("controller", "classical"),
                              model=phase2.get("model"),
                              controller_file=phase2.get("controller_file"),
                              design_model=phase2.get("design_model"),
                              schedule=phase2.get("schedule"), word=word)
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
        perturbation=perturb_si,
        phase2_files={k: v for k, v in phase2.items() if k != "controller"},
        word=str(d["word"]),
    )


def _phase2_files(controller: str, model: str | Path | None,
                  controller_file: str | Path | None, design_model: str | Path | None,
                  schedule: str | Path | None) -> dict[str, str]:
    """The Phase II keyword arguments of ``_core.run_mission`` (resolved paths), refusing
    Phase II files for the classical controller, a design model but for ``lqg`` and a
    schedule but for ``adaptive``.

    Raises
    ------
    UfssError
        Naming the argument.
    """
    given = {"model": model, "controller_file": controller_file, "design_model": design_model,
             "schedule": schedule}
    if controller == "classical":
        extra = [k for k, v in given.items() if v is not None]
        if extra:
            raise UfssError(f"{extra[0]}: only with a Phase II controller "
                            f"({', '.join(c for c in CONTROLLERS if c != 'classical')})")
        return {}
    if design_model is not None and controller != "lqg":
        raise UfssError("design_model: only with controller 'lqg' (a fixed design)")
    if schedule is not None and controller != "adaptive":
        raise UfssError("schedule: only with controller 'adaptive' (the table's gains)")
    out = {"controller": controller,
           "model": str(data_files.resolve("models", model or PHASE2_DEFAULTS["model"])),
           "controller_file": str(data_files.resolve(
               "controllers", controller_file or PHASE2_DEFAULTS["controller_file"]))}
    if design_model is not None:
        out["design_model"] = str(data_files.resolve("models", design_model))
    if schedule is not None:
        sp = Path(schedule)
        if not (sp / "schedule.ufss" if sp.is_dir() else sp).is_file():
            raise UfssError(f"schedule {str(schedule)!r}: not a schedule.ufss file nor a folder "
                            "holding one (write one with ufss schedule MODEL --controller C "
                            "--out DIR)")
        out["schedule"] = str(sp)
    return out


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
