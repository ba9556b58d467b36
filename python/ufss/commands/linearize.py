"""``ufss linearize VEHICLE --speed 5kn --depth 100ft [--plane full|depth|heading] [--json]``:
the central-difference linearization about the level-flight trim."""

from __future__ import annotations

import argparse
import json

import numpy as np

from ..vehicle import Vehicle, parse_quantity
from .trim import add_flight_arguments


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``linearize`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("linearize", help="linearize a vehicle about its level-flight trim")
    add_flight_arguments(p)
    p.add_argument("--plane", choices=["full", "depth", "heading"], default="full",
                   help="full 12-state model, depth plane (w, q, depth, pitch) or heading plane (v, p, r, roll, yaw)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Linearize and print.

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
    lin = v.linearize(
        parse_quantity(args.speed, "speed"),
        parse_quantity(args.depth, "length"),
        parse_quantity(args.heading, "angle"),
    )
    if args.plane == "depth":
        A, B, states = lin.depth_plane()
        inputs: tuple[str, ...] = ("elevator",)
        B = B[:, None]
    elif args.plane == "heading":
        A, B, states = lin.heading_plane()
        inputs = ("rudder",)
        B = B[:, None]
    else:
        A, B, states, inputs = lin.A, lin.B, lin.states, lin.inputs
    eig = np.linalg.eigvals(A)
    d = {
        "vehicle": v.name,
        "plane": args.plane,
        "trim": lin.trim.as_dict(),
        "states": list(states),
        "inputs": list(inputs),
        "units": "SI: m, s, rad; rpm for the shaft input",
        "A": A.tolist(),
        "B": B.tolist(),
        "eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
    }
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    np.set_printoptions(linewidth=160, precision=5, suppress=False)
    print(f"{v.name}: linear model ({args.plane}) about {d['trim']['speed_kn']:.2f} kn, "
          f"{d['trim']['depth_ft']:.1f} ft, {d['trim']['rpm']:.1f} rpm")
    print("states:", ", ".join(states))
    print("inputs:", ", ".join(inputs))
    print("A =")
    print(A)
    print("B =")
    print(B)
    print("eigenvalues:", ", ".join(f"{e.real:.4g}{e.imag:+.4g}j" for e in eig))
    return 0
