"""``ufss trim VEHICLE [--speed 5kn] [--depth 100ft] [--json]``: level-flight trim; speed and
depth default to the vehicle file's cruise speed and depth (``[vehicle] cruise_speed_m_s``,
``cruise_depth_m``)."""

from __future__ import annotations

import argparse
import json

from .. import data
from ..errors import UfssError
from ..units import DEG, FT, KN, format_quantity, quantity
from ..vehicle import Vehicle
from .options import name

#: Speeds an option accepts before the vehicle is asked (the trim then says whether the
#: vehicle reaches it): over 0 up to 60 kn.
SPEED = quantity("speed", "a speed", "kn", 0.0, 60.0 * KN, low_open=True)
#: Depths an option accepts: the surface to 1500 ft, the UFSS operating depth range (the
#: span its depth gauge's A/D covers, ``ufss_sim::ident::simulate::ufss_quantization``).
DEPTH = quantity("length", "a depth", "ft", 0.0, 1500.0 * FT)
#: Headings: one turn either way.
HEADING = quantity("angle", "a heading", "deg", -360.0 * DEG, 360.0 * DEG)


def add_flight_arguments(p: argparse.ArgumentParser) -> None:
    """Add the vehicle, speed, depth and heading arguments shared by the vehicle commands.

    Parameters
    ----------
    p
        The sub-command parser.
    """
    p.add_argument("vehicle", type=name("a vehicle name or file"),
                   help="vehicle TOML file, or a shipped vehicle name: "
                   f"{data.help_names('vehicles')}")
    p.add_argument("--speed", type=SPEED, default=None,
                   help="through-water speed with unit (kn, m/s, ft/s); default the vehicle "
                        "file's cruise speed ([vehicle] cruise_speed_m_s)")
    p.add_argument("--depth", type=DEPTH, default=None,
                   help="depth with unit (ft, m), one hull diameter to 1500 ft; default the "
                        "vehicle file's cruise depth ([vehicle] cruise_depth_m)")
    p.add_argument("--heading", type=HEADING, default=0.0,
                   help="heading with unit (deg, rad); default 0deg")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def flight_point(v: Vehicle, args: argparse.Namespace) -> tuple[float, float, float]:
    """Speed, depth and heading (SI) of the vehicle commands, defaults from the vehicle file.

    Parameters
    ----------
    v
        The vehicle.
    args
        Parsed arguments (``speed``, ``depth``, ``heading``; ``None`` for the default).

    Returns
    -------
    tuple of float
        Speed (m/s), depth (m), heading (rad).

    Raises
    ------
    UfssError
        When an option is left out and the vehicle file has no cruise value for it.
    """
    s = v.summary()
    out = []
    for opt, key, dim, unit in (("speed", "cruise_speed_m_s", "speed", "kn"),
                                ("depth", "cruise_depth_m", "length", "ft")):
        value = getattr(args, opt)
        if value is None:
            value = s.get(key)
            if value is None:
                raise UfssError(f"--{opt}: {v.name} ({v.source}) has no [vehicle] {key}; "
                                f"give --{opt}")
        out.append(float(value))
    least = float(s["max_diameter_m"])
    if out[1] < least:
        raise UfssError(f"--depth: {format_quantity(out[1], 'length', 'ft')} is too shallow for "
                        f"{v.name}: level flight needs the hull under water, at least one hull "
                        f"diameter ({format_quantity(least, 'length', 'ft')}, {least:g} m)")
    return out[0], out[1], float(args.heading)


def fin_limit(v: Vehicle, option: str, angle: float) -> float:
    """``angle`` (rad) if within the vehicle's smallest fin deflection limit, else an error
    naming ``option``."""
    limit = min(v.summary()["fin_limits_rad"])
    if not abs(angle) <= limit:
        raise UfssError(f"{option}: {format_quantity(angle, 'angle', 'deg')} is beyond "
                        f"{v.name}'s fin limit of {format_quantity(limit, 'angle', 'deg')}")
    return angle


def rpm_limit(v: Vehicle, option: str, rpm: float) -> float:
    """``rpm`` if within 0 to the vehicle's maximum shaft speed, else an error naming
    ``option``."""
    top = float(v.summary()["max_rpm"])
    if not 0.0 <= rpm <= top:
        raise UfssError(f"{option}: {rpm:g} rpm; {v.name}'s motor runs 0 to {top:g} rpm")
    return rpm


def trim_error(v: Vehicle, speed: float, exc: UfssError) -> UfssError:
    """The trim's refusal, naming the option: the depth is checked before (at least a hull
    diameter), so what is left is the speed."""
    return UfssError(f"--speed: {format_quantity(speed, 'speed', 'kn')} "
                     f"({speed:.4g} m/s): {exc}")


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
    speed, depth, heading = flight_point(v, args)
    try:
        t = v.trim(speed, depth, heading)
    except UfssError as exc:
        raise trim_error(v, speed, exc) from None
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
