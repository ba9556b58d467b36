"""``ufss demo [--out DIR]``: the shipped survey (mission ``survey``, ``missions/survey.toml``)
flown by the flight CCS on the 6-DOF UFSS vehicle with the paper's sensors, seed 0, in the demo
scenario (``demo``, ``scenarios/demo.toml``: OMEGA fixes, a uniform current of 0.1 m/s north
and 0.15 m/s east (0.35 kn), an acoustic link from a ship at the launch point with two status
pings and a new-depth command); writes the same files as ``ufss run``. Both files are read from
the installed package (:mod:`ufss.data`), so the demo runs from any folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import data
from .options import path
from .run import execute

#: The shipped mission the demo flies (:func:`ufss.data.names` ``("missions")``).
MISSION = "survey"
#: The shipped scenario it is flown in.
SCENARIO = "demo"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("demo", help="fly the shipped survey on the UFSS vehicle (seed 0)")
    p.add_argument("--out", type=path("an output directory"), default=Path("out") / "demo",
                   help="output directory; default out/demo")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    """Run the demo.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status.
    """
    mission = data.shipped("missions", MISSION)
    scenario = data.shipped("scenarios", SCENARIO)
    print(f"ufss demo: {mission.name} on ufss, seed 0, scenario {scenario.name}")
    return execute(str(mission), "ufss", 0, None, None, args.out, str(scenario))
