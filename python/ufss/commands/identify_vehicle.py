"""``ufss identify-vehicle [--vehicle V] [--perturb TERM=VALUE,...] [--speed 5kn] [--depth 100ft]
[--parameters A12,A13] [--start zero|nominal] [--prior truth|nominal] [--scheme batch|per_measurement]
[--gate-sigma 4 | --no-gate] [--duration 20min] [--amplitude 2deg] [--period 60s] [--seed N]
[--json]``: one identification from the 6-DOF vehicle with perturbed true hydrodynamics,
against the truth linearization of the vehicle flown (the ``identify`` campaign run kind,
:mod:`ufss.campaign.identify_kind`; every campaign run's replay command). Prints the figures
(``--json``: one JSON object), writes nothing.
"""

from __future__ import annotations

import argparse
import json
import math

from .. import data
from ..campaign.identify_kind import FACTORS, FIGURES, PARAMETER_SETS, identify
from ..units import quantity
from .options import SEED_MAX, name, number, perturbation
from .run import check_perturbation


def _q(factor: str, what: str, unit: str) -> object:
    """A quantity option with the factor's dimension and bounds (one source)."""
    f = FACTORS[factor]
    assert f.dimension is not None
    lo = -math.inf if f.low is None else f.low
    hi = math.inf if f.high is None else f.high
    return quantity(f.dimension, what, unit, lo, hi)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``identify-vehicle`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser(
        "identify-vehicle",
        help="identify the depth model from the (perturbed) 6-DOF vehicle against its truth "
             "linearization")
    p.add_argument("--vehicle", type=name("a vehicle name or file"), default="ufss",
                   help="nominal vehicle TOML file, or a shipped vehicle name: "
                        f"{data.help_names('vehicles')}; default ufss")
    p.add_argument("--model", type=name("a model file or name"), default="ufss_depth_vehicle",
                   help="depth/pitch model TOML file or shipped name "
                        f"({data.help_names('models')}): structure, noise, priors, batch; "
                        "default ufss_depth_vehicle")
    p.add_argument("--perturb", type=perturbation("a perturbation of the true vehicle"),
                   default=None,
                   help="the true vehicle's perturbation TERM=VALUE,... (scale factors, mass "
                        "and buoyancy offsets with units), e.g. "
                        "damping.linear[4]=1.3,elevators.deflection_effectiveness=0.7; "
                        "default none")
    p.add_argument("--speed", type=_q("speed", "a speed", "kn"), default=FACTORS["speed"].default,
                   help="trim speed with unit (kn, m/s); default 5kn")
    p.add_argument("--depth", type=_q("depth", "a depth", "ft"), default=FACTORS["depth"].default,
                   help="trim depth with unit (ft, m); default 100ft")
    p.add_argument("--parameters", choices=PARAMETER_SETS, default=FACTORS["parameters"].default,
                   help="entries identified; default A12,A13")
    p.add_argument("--start", choices=FACTORS["start"].choices, default="zero",
                   help="initial estimates: zero (Fig. 10) or the nominal vehicle's; default zero")
    p.add_argument("--prior", choices=FACTORS["prior"].choices, default="truth",
                   help="the filter model's other entries from the vehicle flown (truth) or the "
                        "nominal vehicle; default truth")
    p.add_argument("--scheme", choices=FACTORS["scheme"].choices, default="batch",
                   help="batch-sequential U-D (the paper's) or per-measurement EKF; default batch")
    g = p.add_mutually_exclusive_group()
    f = FACTORS["gate_sigma"]
    g.add_argument("--gate-sigma", type=number(float, "a gate", f.low or 1.0, f.high or 100.0),
                   default=f.default, help=f"residual gate in sigmas, {f.low:g} to {f.high:g}; "
                                           f"default {f.default:g}")
    g.add_argument("--no-gate", action="store_true", help="no residual gate")
    p.add_argument("--duration", type=_q("duration", "a duration", "min"),
                   default=FACTORS["duration"].default,
                   help="manoeuvre length with unit (s, min, h), 1 min to 24 h; default 20min")
    p.add_argument("--amplitude", type=_q("amplitude", "an elevator amplitude", "deg"),
                   default=FACTORS["amplitude"].default,
                   help="square-wave elevator amplitude with unit (deg, rad), 0.05 to 20 deg; "
                        "default 2deg")
    p.add_argument("--period", type=_q("period", "a square-wave period", "s"),
                   default=FACTORS["period"].default,
                   help="square-wave period with unit (s, min), 4 s to 10 min; default 60s")
    p.add_argument("--seed", type=number(int, "a seed", 0, SEED_MAX), default=0,
                   help="sensor-noise seed, 0 to 2^64-1; default 0")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Identify once and print the figures.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status.
    """
    check_perturbation(args.vehicle, args.perturb)
    config = {"vehicle": args.vehicle, "model": args.model, "speed": args.speed,
              "depth": args.depth, "parameters": args.parameters, "start": args.start,
              "prior": args.prior, "scheme": args.scheme, "gate": not args.no_gate,
              "gate_sigma": args.gate_sigma, "duration": args.duration,
              "amplitude": args.amplitude, "period": args.period, **(args.perturb or {})}
    figures = identify(config, args.seed)
    if args.json:
        print(json.dumps(figures, indent=2))
        return 0
    for fig in FIGURES:
        v = figures[fig.name]
        if v is not None:
            print(f"  {fig.name:28s} {v:.6g}" if isinstance(v, float) else
                  f"  {fig.name:28s} {v}")
    return 0
