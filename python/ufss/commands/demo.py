"""``ufss demo [--out DIR]``: the shipped survey (``missions/survey.toml``) flown by the flight
CCS on the 6-DOF UFSS vehicle with the paper's sensors, seed 0, in the demo scenario
(``scenarios/demo.toml``: OMEGA fixes, a uniform current of 0.1 m/s north and 0.15 m/s east
(0.35 kn), an acoustic link from a ship at the launch point with two status pings and a
new-depth command); writes the same files as ``ufss run``."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import UfssError
from .options import path
from .run import execute

_ROOT = Path(__file__).resolve().parents[3]
#: The shipped survey mission, found from the package (source checkout layout).
SURVEY = _ROOT / "missions" / "survey.toml"
#: The demo's scenario.
SCENARIO = _ROOT / "scenarios" / "demo.toml"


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
    for f in (SURVEY, SCENARIO):
        if not f.is_file():
            raise UfssError(f"{f}: the shipped demo file is missing")
    print(f"ufss demo: {SURVEY.name} on ufss, seed 0, scenario {SCENARIO.name}")
    return execute(str(SURVEY), "ufss", 0, None, None, args.out, str(SCENARIO))
