"""``ufss validate LOG --model M [--horizon 5s] [--out DIR]``: how well a fixed model explains
a log (MATLAB ``compare``/``resid``): fit % (100 (1 - NRMSE)) of the open-loop simulation and
of the k-step-ahead prediction (each window restarted from the Kalman filter's state estimate
at its start), residual whiteness and input cross-correlation, and the warnings. Nothing is
identified: the model's parameters are used at their initial values. A row's input is the
command at that time, held until the next row (zero-order hold).

Writes ``DIR/estimate.json`` and ``DIR/fit.png`` (staged: nothing written on an error).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import data
from ..io import staged_output
from ..units import quantity
from ..errors import UfssError
from .identify import (add_import_options, default_horizon, import_options, print_fit,
                       print_warnings)
from .options import assignment, name, path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``validate`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser(
        "validate", help="fit % of a fixed model on a log (simulation and k-step prediction)",
        description=__doc__.split("\n\n")[0] if __doc__ else None)
    p.add_argument("log", type=path("a log file or name"), nargs="+",
                   help="log file(s) (CSV, Parquet, ufss telemetry), or shipped log names: "
                        f"{data.help_names('logs')}; several are evaluated together")
    p.add_argument("--model", type=name("a model file or name"), required=True,
                   help=f"model TOML file, or a shipped model name: {data.help_names('models')}")
    p.add_argument("--column", action="append", default=[], metavar="NAME=SOURCE",
                   type=assignment("a column map", "elevator_deg=elevator_cmd_deg"),
                   help="add column NAME as a copy of the log's column SOURCE (NAME= adds an "
                        "output that was not logged); repeatable")
    add_import_options(p)
    p.add_argument("--horizon", type=quantity("time", "a prediction horizon", "s", 0.0, 3600.0,
                                              low_open=True), default=None,
                   help="k-step prediction horizon with unit (s, min), up to 1 h; default "
                        "10s, at most a quarter of the log")
    p.add_argument("--trim", choices=["none", "mean"], default="none")
    p.add_argument("--out", type=path("an output directory"), default=Path("validate_out"),
                   help="output directory; default validate_out")
    p.add_argument("--no-plot", action="store_true", help="skip the figure")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``ufss validate``.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status.
    """
    from ..identify import identify, write_json

    horizon = default_horizon(args.log[0], args.horizon, 0.0)
    opts: dict[str, object] = {"fixed": True, "holdout": 0.0, "trim": args.trim,
                               "horizon_s": horizon}
    columns: dict[str, str | None] = dict(args.column)
    imp, through_logs = import_options(args)
    if through_logs and columns:
        raise UfssError("--column is for the strict reader; with import options write it "
                        "in --map (e.g. --map elevator=elevator_cmd_deg:deg)")
    data_arg = list(args.log) if through_logs else args.log[0]
    names = ", ".join(Path(x).name for x in args.log)
    with staged_output(args.out) as tmp:
        res = identify(data_arg, args.model, columns=columns, resample=through_logs,
                       **imp, **opts)  # type: ignore[arg-type]
        doc = res.to_json()
        doc.update(log=[str(x) for x in args.log] if len(args.log) > 1 else str(args.log[0]),
                   model=str(args.model), options=opts)
        write_json(tmp / "estimate.json", doc)
        if not args.no_plot:
            res.plot_fit(path=tmp / "fit.png", title=f"{names}: {args.model} (fixed)")
    if res.log is not None:
        print(res.log.summary)
    print_fit(res)
    print(f"wrote {args.out}/estimate.json" + ("" if args.no_plot else ", fit.png"))
    print_warnings(res)
    return 0
