"""``ufss trim VEHICLE --speed 5kn --depth 100ft [--json]``: level-flight trim."""

from __future__ import annotations

import argparse
import json

from .. import data
from ..vehicle import Vehicle, parse_quantity


def add_flight_arguments(p: argparse.ArgumentParser) -> None:
    """Add the vehicle, speed, depth and heading arguments shared by the vehicle commands.

    Parameters
    ----------
    p
        The sub-command parser.
    """
    p.add_argument("vehicle", help="vehicle TOML file, or a shipped vehicle name: "
                   f"{data.help_names('vehicles')}")
    p.add_argument("--speed", default="5kn", help="through-water speed with unit (kn, m/s, ft/s); default 5kn")
    p.add_argument("--depth", default="100ft", help="depth with unit (ft, m); default 100ft")
    p.add_argument("--heading", default="0deg", help="heading with unit (deg, rad); default 0deg")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``trim`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("trim", help="trim a vehicle for straight, level flight")
    add_flight_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Trim and print.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status.
    """
    v = Vehicle.load(args.vehicle)
    t = v.trim(
        parse_quantity(args.speed, "speed"),
        parse_quantity(args.depth, "length"),
        parse_quantity(args.heading, "angle"),
    )
    d = {"vehicle": v.name, **t.as_dict()}
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    print(f"{v.name}: level-flight trim")
    print(f"  speed        {d['speed_kn']:9.3f} kn  ({d['speed_m_s']:.4f} m/s)")
    print(f"  depth        {d['depth_ft']:9.1f} ft  ({d['depth_m']:.3f} m)")
    print(f"  shaft speed  {d['rpm']:9.2f} rpm")
    print(f"  pitch        {d['pitch_deg']:9.3f} deg")
    print(f"  angle of attack {d['alpha_deg']:6.3f} deg")
    print(f"  elevator     {d['elevator_deg']:9.3f} deg (up positive)")
    print(f"  rudder       {d['rudder_deg']:9.3f} deg")
    print(f"  roll         {d['roll_deg']:9.3f} deg")
    print(f"  residual     {d['residual']:9.2e} (max |x_dot|, SI)")
    return 0
