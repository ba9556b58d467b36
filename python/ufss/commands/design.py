"""``ufss design MODEL --controller C [--json]``: the nominal Phase II LQG design.

Prints K (LQ, the integral gain last), L (steady-state Kalman gain of the current estimator),
the closed-loop poles, and the gain and phase margins at the plant input of the discrete LQ
loop (full state), the discrete LQG loop (Kalman estimate in the loop) and the continuous LQ
loop of the same weights (the paper's claim: infinite gain margin, at least 60 deg phase).
See ``docs/phase2.md``.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from .. import data
from ..control import Margins, design
from .options import name



def add_design_inputs(p: argparse.ArgumentParser) -> None:
    """Add the positional MODEL and ``--controller`` (shared by ``design`` and ``schedule``).

    Parameters
    ----------
    p
        The sub-command's parser.
    """
    p.add_argument("model", type=name("a model file or name"),
                   help=f"model TOML file, or a shipped model name: {data.help_names('models')}")
    p.add_argument("--controller", type=name("a controller file or name"), required=True,
                   help="controller TOML file, or a shipped controller name: "
                        f"{data.help_names('controllers')}")

def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``design`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("design", help="nominal Phase II LQG design: gains, poles, margins")
    add_design_inputs(p)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def _fmt(m: Margins) -> str:
    def db(v: float) -> str:
        return "inf" if v == float("inf") else "-inf" if v == float("-inf") else f"{v:+.2f} dB"
    pm = "inf" if m.phase_margin_deg == float("inf") else f"{m.phase_margin_deg:.1f} deg"
    return (f"GM {db(m.gain_margin_db)} / {db(m.gain_reduction_db)}, PM {pm} at "
            f"{m.crossover:.4g} rad/s, min |1+L| {m.min_return_difference:.3f}")


def run(args: argparse.Namespace) -> int:
    """Design and print.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status.
    """
    d = design(args.model, args.controller)

    def poles(p: Any) -> list[list[float]]:
        return [[float(z.real), float(z.imag)] for z in p]

    out = {
        "model": str(args.model), "controller": str(args.controller), "period_s": d.period_s,
        "K": d.K.tolist(), "L": d.L.tolist(), "K_continuous": d.K_c.tolist(),
        "regulator_poles": poles(d.regulator_poles),
        "estimator_poles": poles(d.estimator_poles),
        "continuous_poles": poles(d.continuous_poles),
        "margins": {"lq": d.margins.lq.as_dict(), "lqg": d.margins.lqg.as_dict(),
                    "continuous_lq": d.margins.continuous_lq.as_dict()},
    }
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    np.set_printoptions(linewidth=140, precision=5, suppress=False)
    print(f"{args.controller} on {args.model}: LQG at {d.period_s:g} s "
          f"(u = -K [xh; xi], xh = xb + L (y - H xb))")
    print("K =", d.K.ravel())
    print("L =")
    print(d.L)
    r = lambda p: np.max(np.abs(p))  # noqa: E731
    print(f"LQ poles (|z| <= {r(d.regulator_poles):.4f}):",
          ", ".join(f"{z.real:.4f}{z.imag:+.4f}j" for z in d.regulator_poles))
    print(f"estimator poles (|z| <= {r(d.estimator_poles):.4f}):",
          ", ".join(f"{z.real:.4f}{z.imag:+.4f}j" for z in d.estimator_poles))
    print("margins at the plant input:")
    print("  discrete LQ (full state):", _fmt(d.margins.lq))
    print("  discrete LQG (Kalman estimate in the loop):", _fmt(d.margins.lqg))
    print("  continuous LQ (CARE, same weights):", _fmt(d.margins.continuous_lq))
    return 0
