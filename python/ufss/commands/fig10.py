"""``ufss fig10 [--out DIR]``: the seed paper's Fig. 10, parameters identified from simulated
test data (initial estimates zero, 1 Hz measurements, square-wave elevator), and the
three-parameter case of its conclusion.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
from typing import Any

import numpy as np

from .. import data
from ..errors import UfssError
from ..io import staged_output
from ..units import DEG, quantity
from .options import SEED_MAX, name, number, path

CASES: dict[str, list[str]] = {"fig10": ["A12", "A13"], "fig10_3param": ["A12", "A13", "B11"]}


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``fig10`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser(
        "fig10",
        help="reproduce the paper's Fig. 10 (parameter identification from simulated data)",
    )
    p.add_argument("--out", type=path("an output directory"), default=Path("fig10_out"),
                   help="output directory; default fig10_out")
    p.add_argument("--model", type=name("a model file or name"), default="ufss_depth",
                   help="model TOML file, or a shipped model name: "
                        f"{data.help_names('models')}; default ufss_depth")
    p.add_argument("--seed", type=number(int, "a seed", 0, SEED_MAX), default=10,
                   help="simulation seed, 0 to 2^64-1; default 10")
    p.add_argument("--duration", type=quantity("time", "a data length", "s", 0.0, 24 * 3600.0,
                                               low_open=True), default=600.0,
                   help="simulated data length with unit (s, min, h), up to 24 h; default 600s")
    p.add_argument("--amplitude", type=quantity("angle", "an elevator amplitude", "deg", 0.0,
                                                low_open=True), default=2.0 * DEG,
                   help="square-wave elevator with unit (deg, rad), over 0 up to the UFSS fin "
                        "limit; default 2deg")
    p.add_argument("--period", type=quantity("time", "a square-wave period", "s", 0.0,
                                             low_open=True), default=60.0,
                   help="square-wave period with unit (s, min), up to the data length; "
                        "default 60s")
    p.set_defaults(func=run)


def amplitude_deg(args: argparse.Namespace) -> float:
    """``--amplitude`` in deg (the model's unit), checked against the UFSS fin limit."""
    from ..vehicle import Vehicle
    from .trim import fin_limit

    return float(np.degrees(fin_limit(Vehicle.load("ufss"), "--amplitude", args.amplitude)))


def run_case(model: str, params: list[str], args: argparse.Namespace) -> dict[str, Any]:
    """Run one case.

    Parameters
    ----------
    model
        Model path.
    params
        Parameter names.
    args
        Parsed arguments (seed, duration, amplitude, period).

    Returns
    -------
    dict
        The native result.
    """
    from .. import _core
    from ..identify import _call

    return _call(
        _core.ident_fig10,
        model,
        params,
        duration_s=args.duration,
        seed=args.seed,
        amplitude=amplitude_deg(args),
        period_s=args.period,
    )


def run(args: argparse.Namespace) -> int:
    """Run ``ufss fig10``.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status.
    """
    from ..identify import model_path, plot_history, write_json

    amplitude_deg(args)
    if args.period > args.duration:
        raise UfssError(f"--period: {args.period:g} s is longer than --duration "
                        f"({args.duration:g} s): the elevator would never switch")
    model = str(model_path(args.model))
    summary: dict[str, Any] = {}
    with staged_output(args.out) as tmp:
        for case, params in CASES.items():
            r = run_case(model, params, args)
            names = list(r["names"])
            with open(tmp / f"{case}_history.csv", "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["t_s"] + [c for n in names for c in (n, f"{n}_sigma", f"{n}_truth")])
                for i, t in enumerate(r["history_t"]):
                    row: list[float] = [float(t)]
                    for k in range(len(names)):
                        row += [
                            float(r["history_estimate"][k][i]),
                            float(r["history_sigma"][k][i]),
                            float(r["truth"][k]),
                        ]
                    w.writerow(row)
            plot_history(
                names,
                r["history_t"],
                r["history_estimate"],
                r["history_sigma"],
                truth=list(r["truth"]),
                path=tmp / f"{case}.png",
                title=(
                    f"EKF parameter identification from simulated test data ({', '.join(names)})\n"
                    f"initial estimates 0, 1 Hz measurements, square-wave elevator"
                ),
            )
            summary[case] = {
                "parameters": names,
                "truth": [float(v) for v in r["truth"]],
                "final_estimate": [float(v) for v in r["estimate"]],
                "final_sigma": [float(v) for v in r["sigma"]],
                "final_relative_error": [float(v) for v in r["final_relative_error"]],
                "final_error_sigmas": [float(v) for v in r["final_error_sigmas"]],
                "convergence_s": r["convergence_s"],
                "rejected": int(r["rejected"]),
                "seed": args.seed,
                "duration_s": args.duration,
            }
        write_json(tmp / "fig10.json", summary)
    for case, s in summary.items():
        conv = s["convergence_s"]
        print(f"{case}: {', '.join(s['parameters'])}")
        print(
            "  converged (all within 10 % of truth and inside +-3 sigma from then on) at "
            + ("never" if conv is None else f"{conv:g} s")
        )
        for n, tv, e, sg, re in zip(
            s["parameters"], s["truth"], s["final_estimate"], s["final_sigma"],
            s["final_relative_error"],
        ):
            print(f"  {n}: truth {tv:g}, final {e:.5g} +- {sg:.2g} ({100 * re:+.2f} %)")
    print(f"wrote {args.out}/fig10.png, fig10_history.csv, fig10_3param.png, "
          "fig10_3param_history.csv, fig10.json")
    return 0
