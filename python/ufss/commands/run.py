"""``ufss run MISSION [--scenario S] [--vehicle V] [--perturb TERM=VALUE,...]
[--controller classical|lqg|adaptive|adaptive-online] [--model M] [--controller-file C]
[--design-model M] [--schedule DIR] [--loops depth,heading] [--heading-model M]
[--heading-controller-file C] [--word f64|f32] [--seed N] [--fix omega|gps] [--current N,E]
[--set KEY=VALUE ...]
[--out DIR]``: fly a mission file with the flight CCS on the
6-DOF vehicle (software in the loop), in the world of a scenario file (current, receiver,
sensor faults, acoustic commands), and write the telemetry, the events, the summary, a figure,
an MCAP file and an HTML report. The controller and its files are the mission file's
``[controller]`` table unless an option says otherwise (each option overrides its key; what it
overrode is printed as a note and ``summary.json`` records where each came from). A progress
bar on standard error (a terminal) for runs over 2 s.

Files (all or nothing): ``telemetry.csv`` and ``telemetry.parquet`` (one row per CCS cycle;
column names carry the unit: ``depth_ft``, ``heading_deg``, ``speed_kn``; flags are booleans,
codes categories by name: ``mode``, ``source``, ``fix``, ``depth_mode``; see
:mod:`ufss.telemetry`), ``events.csv``, ``summary.json`` (mission, scenario, vehicle...), ``run.png`` (track with waypoints and fixes, depth profile, heading, fins),
``run.mcap`` (for Foxglove: truth, estimate and fixes as ``foxglove.LocationFix``, the mission
as ``foxglove.GeoJSON``, the telemetry in the file units, the events as ``foxglove.Log``; see
:mod:`ufss.mcap_log`) and ``report.html`` (one self-contained page: summary, seven figures,
events; see :mod:`ufss.report`).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from .. import data
from ..errors import UfssError
from ..io import staged_output
from ..run import (CONTROLLERS, FILE_KEYS, FIXES, LOOPS, PHASE2_DEFAULTS, WORDS, RunResult,
                   mission_controller, run as fly)
from ..telemetry import file_frame, summary_document, summary_rows
from ..units import format_quantity, parse_quantity
from ..vehicle import PERTURBATION_TERMS
from .options import SEED_MAX, assignment, choice_list, name, number, path, perturbation


def write_outputs(res: RunResult, out: Path, wall_s: float) -> list[Path]:
    """Write every file into ``out`` (all or nothing).

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    from ..mcap_log import write_mcap
    from ..report import write_figure, write_report

    names = ["telemetry.csv", "telemetry.parquet", "events.csv", "summary.json", "run.png",
             "run.mcap", "report.html"]
    with staged_output(out) as tmp:
        df = file_frame(res)
        df.to_csv(tmp / names[0], index=False)
        df.to_parquet(tmp / names[1], engine="pyarrow", index=False)
        res.events_frame().to_csv(tmp / names[2], index=False)
        (tmp / names[3]).write_text(json.dumps(summary_document(res, wall_s), indent=2))
        write_figure(res, tmp / names[4])
        write_mcap(res, tmp / names[5])
        write_report(res, tmp / names[6], wall_s=wall_s)
    return [out / n for n in names]


def parse_current(text: str) -> tuple[float, float]:
    """``"N,E"``, each with its unit (``0.1kn,0.2kn``, ``0.05m/s,0m/s``): an argparse
    ``type=``."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"{text!r}: give NORTH,EAST with units, e.g. 0.1kn,0.2kn")
    try:
        n, e = (parse_quantity(p.strip(), "speed", "kn") for p in parts)
    except UfssError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return n, e


def check_current(vehicle: str, current: tuple[float, float] | None,
                  scenario: str | None) -> None:
    """Refuse a current the vehicle cannot make way against: as fast as its cruise speed
    (``[vehicle] cruise_speed_m_s``) or faster. The current is ``--current``, else the
    scenario's.

    Raises
    ------
    UfssError
        Naming ``--current`` or the scenario file.
    """
    from ..vehicle import Vehicle
    from .check import check_scenario

    where = "--current"
    if current is None:
        if scenario is None:
            return
        current = tuple(check_scenario(scenario)["current_ne_m_s"])
        where = f"{scenario}: current"
    v = Vehicle.load(vehicle)
    cruise = v.summary().get("cruise_speed_m_s")
    speed = float(np.hypot(*current))
    if cruise is not None and speed >= cruise:
        raise UfssError(f"{where}: {format_quantity(speed, 'speed', 'kn')} is as fast as "
                        f"{v.name}'s cruise speed of {format_quantity(cruise, 'speed', 'kn')} or "
                        "faster: the vehicle could not make way against it")


def check_perturbation(vehicle: str, perturb: dict[str, float] | None) -> None:
    """Refuse, naming ``--perturb``, a perturbation the vehicle cannot take (the perturbed
    vehicle fails the vehicle file's checks).

    Raises
    ------
    UfssError
        ``--perturb: FILE: perturbed by ...: key: what; allowed``.
    """
    from ..vehicle import Vehicle

    if perturb:
        try:
            Vehicle.load(vehicle, perturb=perturb)
        except UfssError as exc:
            raise UfssError(f"--perturb: {exc}") from None


def execute(mission: str, vehicle: str | None, seed: int, fix: str | None,
            current: tuple[float, float] | None, out: Path, scenario: str | None = None,
            controller: str | None = None, overrides: dict[str, str] | None = None,
            perturb: dict[str, float] | None = None,
            phase2: dict[str, str | None] | None = None, word: str = "f64") -> int:
    """Fly, write and print (shared by ``run`` and ``demo``); a progress bar on standard
    error when it is a terminal and the run takes over 2 s. ``controller`` ``None``: the
    mission file's; what the options override in the mission file is printed as notes."""
    p2 = phase2 or {}
    t0 = time.perf_counter()
    res = fly(mission, vehicle=vehicle, seed=seed, fix=fix, current=current, scenario=scenario,
              controller=controller, overrides=overrides, perturb=perturb,
              model=p2.get("model"), controller_file=p2.get("controller_file"),
              design_model=p2.get("design_model"), schedule=p2.get("schedule"),
              loops=p2.get("loops"), heading_model=p2.get("heading_model"),
              heading_controller_file=p2.get("heading_controller_file"), word=word)
    wall = time.perf_counter() - t0
    for note in res.controller_notes:
        print(f"  note: {note}")
    files = write_outputs(res, out, wall)
    for label, value in summary_rows(res, wall):
        print(f"  {label:24s} {value}")
    for f in files:
        print(f"  wrote {f}")
    return 0


def check_phase2_options(mission: str, controller: str | None,
                         given: dict[str, object]) -> None:
    """Refuse, naming the option, Phase II options the controller flown does not take
    (``--controller``, else the mission file's ``[controller] law``, else classical).

    Raises
    ------
    UfssError
        ``--model: only with --controller lqg, adaptive or adaptive-online``...
    """
    law, where = controller, "--controller"
    if law is None:
        table = mission_controller(mission)
        law, where = ((str(table["law"]), "the mission file's controller.law")
                      if table is not None else ("classical", "the default controller"))
    phase2 = tuple(c for c in CONTROLLERS if c != "classical")
    for key, value in given.items():
        laws = FILE_KEYS[key][1] if key in FILE_KEYS else phase2
        if value is not None and law not in laws:
            opt = "--" + key.replace("_", "-")
            raise UfssError(f"{opt} {value}: only with --controller "
                            f"{' or '.join(sorted(laws))}; got {where} {law}")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``run`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("run", help="fly a mission with the flight CCS on the 6-DOF vehicle")
    p.add_argument("mission", type=name("a mission file or name"),
                   help="mission TOML file, or a shipped mission name: "
                   f"{data.help_names('missions')}")
    p.add_argument("--vehicle", type=name("a vehicle name or file"), default="ufss",
                   help="vehicle TOML file, or a shipped vehicle name: "
                        f"{data.help_names('vehicles')}; default ufss")
    p.add_argument("--perturb", type=perturbation(), default=None,
                   help="vehicle perturbation TERM=VALUE,...: scale factors (bare numbers > 0) "
                        "on the vehicle file's hydrodynamic terms and offsets with units, e.g. "
                        "damping.linear[4]=1.1,elevators.deflection_effectiveness=0.9,mass=5kg,"
                        "buoyancy=-2lbf; terms: " + ", ".join(PERTURBATION_TERMS)
                   + " (docs/vehicle-models.md, 'Perturbations'); default none")
    p.add_argument("--controller", choices=CONTROLLERS, default=None,
                   help="flight controller: classical (the paper's Phase I autopilots), lqg "
                        "(the Phase II LQG in depth- and heading-keeping flight and, with the "
                        "controller file's [reference], the depth changes; fixed design), "
                        "adaptive (the "
                        "self-tuning regulator: identifier on line, scheduled gains, fallback to "
                        "Phase I) or adaptive-online (the DARE solved on board at each batch); "
                        "docs/phase2.md, 'In the CCS'; overrides the mission file's [controller] "
                        "law (and each file option its file); default the mission file's, else "
                        "classical")
    p.add_argument("--model", type=name("a model file or name"), default=None,
                   help="Phase II: depth/pitch model file or shipped name "
                        f"({data.help_names('models')}); default the mission file's, else "
                        f"{PHASE2_DEFAULTS['model']}")
    p.add_argument("--controller-file", type=name("a controller file or name"), default=None,
                   help="Phase II: controller file or shipped name "
                        f"({data.help_names('controllers')}); default the mission file's, else "
                        f"{PHASE2_DEFAULTS['controller_file']}")
    p.add_argument("--design-model", type=name("a model file or name"), default=None,
                   help="--controller lqg: design the fixed LQG on this model file instead of "
                        "--model (the oracle: a model of the vehicle flown); default the mission "
                        "file's, else --model")
    p.add_argument("--schedule", type=path("a schedule folder or file"), default=None,
                   help="--controller adaptive: the gain schedule (a folder written by ufss "
                        "schedule, or its schedule.ufss); default the mission file's, else computed "
                        "in memory from the controller file")
    p.add_argument("--loops", type=choice_list("loops", LOOPS), default=None,
                   help="Phase II: the loops the controller flies, comma-separated: "
                        f"{','.join(LOOPS)} (the depth loop on --model/--controller-file, the "
                        f"heading loop on --heading-model/--heading-controller-file); the others "
                        "stay on Phase I; default both")
    p.add_argument("--heading-model", type=name("a model file or name"), default=None,
                   help="Phase II: the heading loop's model file or shipped name; default the "
                        f"mission file's, else {PHASE2_DEFAULTS['heading_model']}")
    p.add_argument("--heading-controller-file", type=name("a controller file or name"),
                   default=None,
                   help="Phase II: the heading loop's controller file or shipped name "
                        "(loop = \"heading\"); default the mission file's, else "
                        f"{PHASE2_DEFAULTS['heading_controller_file']}")
    p.add_argument("--word", choices=WORDS, default="f64",
                   help="the flight CCS's word: f64, or f32 (a 32-bit flight computer flying "
                        "the configuration validated in f64, cast and validated again; both "
                        "loops); docs/phase2.md, 'The f32 flight computer'; default f64")
    p.add_argument("--seed", type=number(int, "a seed", 0, SEED_MAX), default=0,
                   help="sensor-noise and fix-error seed, 0 to 2^64-1; default 0")
    p.add_argument("--scenario", type=name("a scenario file or name"), default=None,
                   help="scenario TOML file, or a shipped scenario name "
                        f"({data.help_names('scenarios')}): current, receiver, sensor faults, "
                        "acoustic commands; default calm water, no faults, no commands")
    p.add_argument("--fix", choices=FIXES, default=None,
                   help="position-fix receiver; default the scenario's, else omega")
    p.add_argument("--current", type=parse_current, default=None,
                   help="uniform current NORTH,EAST, each with its unit (kn, m/s, ft/s; e.g. "
                        "0.1kn,0.2kn), slower than the vehicle's cruise speed; default the "
                        "scenario's, else 0kn,0kn")
    p.add_argument("--set", type=assignment("a scenario key", "ocean.current_kn=[0.5,0]"),
                   action="append", default=None, metavar="KEY=VALUE",
                   dest="overrides",
                   help="set a dotted scenario key on top of the scenario (repeatable), e.g. "
                        "--set ocean.current_kn=[0.5,0] --set sensors.depth.wild_probability=0.01; "
                        "the value is TOML (text without quotes is taken as text); keys as in "
                        "scenario files (docs/ccs.md)")
    p.add_argument("--out", type=path("an output directory"), default=None,
                   help="output directory; default out/run-<mission>-seed<N>")
    p.set_defaults(func=main)



def main(args: argparse.Namespace) -> int:
    """Run the sub-command.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status.
    """
    current = args.current
    check_current(args.vehicle, current, args.scenario)
    check_perturbation(args.vehicle, args.perturb)
    out = args.out or Path("out") / f"run-{Path(args.mission).stem}-seed{args.seed}"
    overrides = None
    if args.overrides:
        empty = [k for k, v in args.overrides if v is None]
        if empty:
            raise UfssError(f"--set {empty[0]}=: give a value (TOML: 0.5, [0.1,0.2], \"gps\")")
        overrides = dict(args.overrides)
    phase2 = {"model": args.model, "controller_file": args.controller_file,
              "design_model": args.design_model, "schedule": args.schedule,
              "loops": args.loops, "heading_model": args.heading_model,
              "heading_controller_file": args.heading_controller_file}
    check_phase2_options(args.mission, args.controller, phase2)
    return execute(args.mission, args.vehicle, args.seed, args.fix, current, out, args.scenario,
                   args.controller, overrides, args.perturb,
                   {k: v for k, v in phase2.items() if v is not None}, args.word)
