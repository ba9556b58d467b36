"""``ufss demo [--out DIR]``: the shipped survey (``missions/survey.toml``) flown by the flight
CCS on the 6-DOF UFSS vehicle with the paper's sensors (OMEGA fixes), seed 0, in a uniform
current of 0.1 m/s north and 0.15 m/s east (0.35 kn); writes the same files as ``ufss run``."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import UfssError
from .run import execute

#: The demo's uniform current (north, east), m/s.
CURRENT = (0.1, 0.15)

#: The shipped survey mission, found from the package (source checkout layout).
SURVEY = Path(__file__).resolve().parents[3] / "missions" / "survey.toml"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("demo", help="fly the shipped survey on the UFSS vehicle (seed 0)")
    p.add_argument("--out", type=Path, default=Path("out") / "demo",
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
    if not SURVEY.is_file():
        raise UfssError(f"{SURVEY}: the shipped survey mission is missing")
    print(
        f"ufss demo: {SURVEY.name} on ufss, seed 0, OMEGA fixes, current "
        f"{CURRENT[0]} m/s N, {CURRENT[1]} m/s E"
    )
    return execute(str(SURVEY), "ufss", 0, "omega", CURRENT, args.out)
