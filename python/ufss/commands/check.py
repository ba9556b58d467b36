"""``ufss check MISSION [--json]``: validate a mission control table file (``missions/*.toml``).

Every problem is reported, one per line, as ``file:line: key: what is wrong; what is allowed``
and the command exits with status 2; a valid file prints its headline numbers.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from .. import _core
from ..errors import UfssError

FT = 0.3048
NMI = 1852.0


def check_mission(path: str) -> dict[str, Any]:
    """Parse and validate a mission file.

    Parameters
    ----------
    path
        The mission TOML file.

    Returns
    -------
    dict
        Summary: name, counts, track length (m), deepest command (m), limits.

    Raises
    ------
    UfssError
        When the file is refused; the message lists every problem.
    """
    try:
        return dict(_core.check_mission(str(path)))
    except _core.MissionFileError as exc:
        raise UfssError(str(exc)) from None


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``check`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("check", help="validate a mission control table file")
    p.add_argument("mission", help="path to a mission TOML file (e.g. missions/survey.toml)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check and print.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status (0: valid).
    """
    s = check_mission(args.mission)
    if args.json:
        print(json.dumps(s, indent=2))
        return 0
    print(f"{args.mission}: valid mission \"{s['name']}\"")
    if s["description"]:
        print(f"  {s['description']}")
    print(f"  waypoints        {s['waypoints']:6d}  track {s['track_length_m'] / NMI:.2f} nmi "
          f"({s['track_length_m'] / 1000.0:.2f} km) from the launch point")
    print(f"  timed segments   {s['timed_segments']:6d}")
    print(f"  timed commands   {s['commands']:6d}  (speed, trim, ballast)")
    interval = s["popup_interval_s"]
    sched = f"every {interval:.0f} s" if interval is not None else "not scheduled"
    print(f"  pop-ups          {s['popup_waypoints']:6d}  at waypoints; {sched}")
    print(f"  deepest command  {s['deepest_command_m'] / FT:8.1f} ft  "
          f"(limit {s['max_depth_m'] / FT:.1f} ft)")
    print(f"  time limit       {s['time_limit_s'] / 3600.0:8.2f} h")
    return 0
