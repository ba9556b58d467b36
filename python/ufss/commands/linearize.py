"""``ufss linearize VEHICLE --speed 5kn --depth 100ft [--perturb TERM=VALUE,...] [--plane
full|depth|heading] [--json]``: the central-difference linearization about the level-flight
trim of the vehicle (perturbed as ``ufss run --perturb`` perturbs it); ``--depth-model [--out
M.toml]`` fits the seed paper's 5-state depth/pitch model and writes it as a model file that
``ufss identify`` / ``ufss validate`` read. A result that is not finite is an error (exit 1),
never printed."""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UfssError
from ..units import DEG, quantity
from ..vehicle import Vehicle
from .options import path, perturbation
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
    p.add_argument("--perturb", type=perturbation(), default=None,
                   help="linearize the perturbed vehicle, TERM=VALUE,... as ufss run --perturb "
                        "takes it (e.g. damping.linear[4]=0.6,elevators.deflection_effectiveness"
                        "=0.6); default none")
    p.add_argument("--plane", choices=["full", "depth", "heading"], default="full",
                   help="full 12-state model, depth plane (w, q, depth, pitch) or heading plane (v, p, r, roll, yaw)")
    p.add_argument("--depth-model", action="store_true",
                   help="the seed paper's 5-state depth/pitch model (x1, pitch rate, pitch, depth rate, depth; "
                        "deg, ft, s) fitted to the 6-DOF response to a square-wave elevator, with fit %% per output")
    p.add_argument("--exact", action="store_true",
                   help="with --depth-model: the exact reduction of the linearized depth plane "
                        "(the structure of models/ufss_depth_vehicle.toml, with B21 and B41) "
                        "instead of the paper's pattern fitted to a square wave")
    p.add_argument("--amplitude", type=quantity("angle", "an elevator amplitude", "deg", 0.0,
                                                low_open=True), default=2.0 * DEG,
                   help="square-wave elevator amplitude with unit (deg, rad) for --depth-model, "
                        "up to the fins' limit; default 2deg")
    p.add_argument("--period", type=PERIOD, default=60.0,
                   help="square-wave period with unit (s, min) for --depth-model, 2 s to 10 min; "
                        "default 60s")
    p.add_argument("--out", type=path("a model file"), default=None,
                   help="with --depth-model: write the model as an identifier model file (TOML; "
                        "parameters A12, A13 at the fitted values, sigma half their size)")
    p.set_defaults(func=run)


def _finite(what: str, v: Vehicle, speed: float, depth: float, **arrays: np.ndarray) -> None:
    """Refuse a result with a NaN or infinite entry (never print one with exit 0)."""
    for name, a in arrays.items():
        if not np.all(np.isfinite(a)):
            raise UfssError(
                f"{v.name}: the {what} at {speed:.3g} m/s, {depth:.3g} m has non-finite entries "
                f"in {name}; no usable linear model here (try another --speed/--depth"
                f"{', --amplitude or --period' if what == 'depth/pitch model' else ''})")


def _vehicle(name: str, perturb: dict[str, float] | None) -> Vehicle:
    """The vehicle, perturbed; a perturbation it cannot take is refused naming ``--perturb``."""
    if not perturb:
        return Vehicle.load(name)
    Vehicle.load(name)  # the file's own problems name the file, not --perturb
    try:
        return Vehicle.load(name, perturb=perturb)
    except UfssError as exc:
        raise UfssError(f"--perturb: {exc}") from None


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
    v = _vehicle(args.vehicle, args.perturb)
    speed, depth, heading = flight_point(v, args)
    fin_limit(v, "--amplitude", args.amplitude)
    if args.depth_model:
        return run_depth_model(v, args, speed, depth)
    if args.out is not None:
        raise UfssError("--out writes a model file of the 5-state depth/pitch model: use it with "
                        "--depth-model")
    if args.exact:
        raise UfssError("--exact is the exact 5-state depth/pitch reduction: use it with "
                        "--depth-model")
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
    _finite("linearization", v, speed, depth, A=A, B=B)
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
    """Fit (or, with ``--exact``, reduce) and print the 5-state depth/pitch model.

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
    if args.exact:
        d = exact_depth_model(v, speed, depth)
    else:
        d = fitted_depth_model(v, speed, depth, args.amplitude, args.period)
    if args.out is not None:
        _write(args.out, model_toml(d))
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    np.set_printoptions(linewidth=160, precision=6, suppress=True)
    print(f"{v.name}: 5-state depth/pitch model about {d['trim']['speed_kn']:.2f} kn, {d['trim']['depth_ft']:.1f} ft")
    print("states:", ", ".join(f"{s} ({u})" for s, u in zip(d["states"], d["state_units"])), "; input elevator (deg)")
    print("A =")
    print(np.asarray(d["A"]))
    print("B =")
    print(np.asarray(d["B"]).ravel())
    if "fit_percent" in d:
        print("fit % to the 6-DOF square-wave response:",
              ", ".join(f"{k} {val:.1f}" for k, val in d["fit_percent"].items()))
    else:
        print("exact reduction of the linearized depth plane (docs/identifier.md, "
              "\"Vehicle-derived model\")")
    if args.out is not None:
        print(f"wrote {args.out}")
    return 0


def fitted_depth_model(v: Vehicle, speed: float, depth: float, amplitude: float,
                       period: float) -> dict[str, Any]:
    """The paper's 5-state pattern fitted to the 6-DOF response to a square-wave elevator of
    ``amplitude`` (rad) and ``period`` (s): the result document (A, B, units, trim, fit %).

    Raises
    ------
    UfssError
        The vehicle cannot be trimmed there, or the fit is not finite.
    """
    amplitude_deg = float(np.degrees(fin_limit(v, "--amplitude", amplitude)))
    try:
        m = v.depth_model(speed, depth, amplitude_deg=amplitude_deg, period_s=period)
    except UfssError as exc:
        raise trim_error(v, speed, exc) from None
    A, B = np.asarray(m["A"]), np.asarray(m["B"])
    _finite("depth/pitch model", v, speed, depth, A=A, B=B,
            fit=np.asarray(m["fit_percent"], dtype=float))
    return {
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
        "excitation": {"amplitude_deg": amplitude_deg, "period_s": period},
    }


def exact_depth_model(v: Vehicle, speed: float, depth: float) -> dict[str, Any]:
    """The exact reduction of the vehicle's linearized depth plane to the 5-state model
    (:meth:`ufss.vehicle.Vehicle.reduced_depth_model`): the result document (A, B, units,
    trim).

    Raises
    ------
    UfssError
        The vehicle cannot be trimmed there, or the result is not finite.
    """
    try:
        m = v.reduced_depth_model(speed, depth)
    except UfssError as exc:
        raise trim_error(v, speed, exc) from None
    A, B = np.asarray(m["A"]), np.asarray(m["B"])
    _finite("exact depth/pitch reduction", v, speed, depth, A=A, B=B)
    return {
        "vehicle": v.name,
        "model": "exact reduction of the linearized depth plane, depth/pitch",
        "trim": m["trim"].as_dict(),
        "states": list(m["states"]),
        "state_units": list(m["state_units"]),
        "inputs": ["elevator"],
        "input_units": ["deg"],
        "A": A.tolist(),
        "B": B.tolist(),
    }


#: Sensor noise (1 sigma) and process noise of the written model file, as the shipped
#: ``ufss_depth_vehicle`` model (docs/identifier.md).
_MEASUREMENT_NOISE = {"depth": 0.32, "pitch": 0.1, "pitch_rate": 0.05}
_PROCESS_NOISE = {"x1": 0.02, "depth_rate": 0.02}


def _write(out: Path, text: str) -> None:
    """Write ``text`` to ``out`` atomically (a temporary file beside it, then renamed)."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".ufss-", suffix=".toml", dir=out.parent)
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, out)
    except OSError as exc:
        raise UfssError(f"--out {out}: cannot write the model file: {exc.strerror}") from None


def _row(r: np.ndarray) -> str:
    return "[" + ", ".join(f"{float(x):.9g}" for x in r) + "]"


def model_toml(d: dict) -> str:
    """The identifier model file (TOML) of a ``--depth-model`` result.

    Parameters
    ----------
    d
        The result document of :func:`run_depth_model` (A, B, states, units, trim).

    Returns
    -------
    str
        A model file with outputs depth, pitch, pitch rate, parameters A12 and A13 at the fitted
        values (sigma half their magnitude, at least 0.01), 1 Hz measurements (batch 5 s of 5
        fine steps) and the 4-sigma gate.
    """
    A, B = np.asarray(d["A"]), np.asarray(d["B"]).reshape(-1)
    tr = d["trim"]
    lines = [
        "# Seed paper eq. (1) depth/pitch model written by `ufss linearize --depth-model --out`"
        + (" (--exact)." if "fit_percent" not in d else "."),
        f"name = \"{d['vehicle'].lower().replace(' ', '_')}_depth\"",
        f"description = \"{d['vehicle']} 5-state depth/pitch model about {tr['speed_kn']:.3f} kn, "
        f"{tr['depth_ft']:.2f} ft level trim ("
        + ("fit %: " + ", ".join(f"{k} {val:.1f}" for k, val in d["fit_percent"].items())
           if "fit_percent" in d else "exact reduction of the linearized depth plane")
        + ")\"",
        "",
        "states = " + json.dumps(d["states"]),
        "state_units = " + json.dumps(d["state_units"]),
        "inputs = [\"elevator\"]",
        "input_units = [\"deg\"]",
        "outputs = [\"depth\", \"pitch\", \"pitch_rate\"]",
        "output_units = [\"ft\", \"deg\", \"deg/s\"]",
        "A = [",
        *(f"  {_row(r)}," for r in A),
        "]",
        "B = [" + ", ".join(f"[{float(x):.9g}]" for x in B) + "]",
        "H = [",
        "  [0.0, 0.0, 0.0, 0.0, 1.0],",
        "  [0.0, 0.0, 1.0, 0.0, 0.0],",
        "  [0.0, 1.0, 0.0, 0.0, 0.0],",
        "]",
        "process_noise = { " + ", ".join(f"{k} = {v}" for k, v in _PROCESS_NOISE.items()) + " }",
        "measurement_noise = { "
        + ", ".join(f"{k} = {v}" for k, v in _MEASUREMENT_NOISE.items()) + " }",
        "",
    ]
    for name, (i, j) in (("A12", (0, 1)), ("A13", (0, 2))):
        val = float(A[i, j])
        lines += [f"[parameters.{name}]", f"initial = {val:.9g}",
                  f"sigma = {max(0.5 * abs(val), 0.01):.6g}", "tau_s = 1.0e6", ""]
    lines += ["[identifier]", "batch_s = 5.0", "fine_steps = 5", "gate_sigma = 4.0", ""]
    return "\n".join(lines)
