"""``ufss linearize VEHICLE --speed 5kn --depth 100ft [--plane full|depth|heading] [--json]``:
the central-difference linearization about the level-flight trim."""

from __future__ import annotations

import argparse
import json

import numpy as np

from ..errors import UfssError
from ..units import DEG, quantity
from ..vehicle import Vehicle
from .trim import add_flight_arguments, fin_limit, flight_point, trim_error

#: Square-wave period of the depth-model fit: 2 s (two samples of the 1 Hz model) to 10 min.
PERIOD = quantity("time", "a square-wave period", "s", 2.0, 600.0)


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
    p.add_argument("--depth-model", action="store_true",
                   help="the seed paper's 5-state depth/pitch model (x1, pitch rate, pitch, depth rate, depth; "
                        "deg, ft, s) fitted to the 6-DOF response to a square-wave elevator, with fit %% per output")
    p.add_argument("--amplitude", type=quantity("angle", "an elevator amplitude", "deg", 0.0,
                                                low_open=True), default=2.0 * DEG,
                   help="square-wave elevator amplitude with unit (deg, rad) for --depth-model, "
                        "up to the fins' limit; default 2deg")
    p.add_argument("--period", type=PERIOD, default=60.0,
                   help="square-wave period with unit (s, min) for --depth-model, 2 s to 10 min; "
                        "default 60s")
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
    speed, depth, heading = flight_point(v, args)
    fin_limit(v, "--amplitude", args.amplitude)
    if args.depth_model:
        return run_depth_model(v, args, speed, depth)
    try:
        lin = v.linearize(speed, depth, heading)
    except UfssError as exc:
        raise trim_error(v, speed, exc) from None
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


def run_depth_model(v: Vehicle, args: argparse.Namespace, speed: float, depth: float) -> int:
    """Fit and print the 5-state depth/pitch model.

    Parameters
    ----------
    v
        The vehicle.
    args
        Parsed arguments.
    speed, depth
        The trim (m/s, m).

    Returns
    -------
    int
        Exit status.
    """
    amplitude_deg = float(np.degrees(fin_limit(v, "--amplitude", args.amplitude)))
    try:
        m = v.depth_model(speed, depth, amplitude_deg=amplitude_deg, period_s=args.period)
    except UfssError as exc:
        raise trim_error(v, speed, exc) from None
    A, B = np.asarray(m["A"]), np.asarray(m["B"])
    d = {
        "vehicle": v.name,
        "model": "seed paper eq. (1), depth/pitch",
        "trim": m["trim"].as_dict(),
        "states": list(m["states"]),
        "state_units": list(m["state_units"]),
        "inputs": ["elevator"],
        "input_units": ["deg"],
        "A": A.tolist(),
        "B": B.tolist(),
        "fit_percent": dict(zip(m["outputs"], m["fit_percent"])),
        "excitation": {"amplitude_deg": amplitude_deg, "period_s": args.period},
    }
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    np.set_printoptions(linewidth=160, precision=6, suppress=True)
    print(f"{v.name}: 5-state depth/pitch model about {d['trim']['speed_kn']:.2f} kn, {d['trim']['depth_ft']:.1f} ft")
    print("states:", ", ".join(f"{s} ({u})" for s, u in zip(d["states"], d["state_units"])), "; input elevator (deg)")
    print("A =")
    print(A)
    print("B =")
    print(B.ravel())
    print("fit % to the 6-DOF square-wave response:",
          ", ".join(f"{k} {val:.1f}" for k, val in d["fit_percent"].items()))
    return 0
