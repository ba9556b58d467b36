"""``ufss identify LOG [LOG ...] --model MODEL.toml [--map ...] [--format FILE] [--out DIR]``:
identification from logged data. LOG and MODEL are files or shipped names (``ufss identify
example --model ufss_depth`` works out of the box).

Two ways in. Without import options a single CSV log is read strictly by the native reader
(columns ``t_s`` and ``<signal>_<unit>``, rows on the model's fine grid; ``--column`` copies a
column under a name it recognizes, kept for old scripts). With any of ``--map``, ``--format``,
``--delimiter``, ``--time-unit``, ``--segment``, ``--where``, ``--gap``, ``--tolerance``,
``--resample``, or several logs, the logs go through :func:`ufss.logs.load`: read in their own
shape (CSV with any delimiter, Parquet, ufss telemetry), mapped with units, split at gaps,
chosen by time range or condition, resampled onto the grid (inputs held, outputs interpolated),
and identified together as segments (state re-initialized at each, parameters carried); what
was done is printed.

A row's input is the command at that time, held until the next row (zero-order hold), unless
``--input-hold`` (or the log format) says otherwise; by default the rate check identifies the
log again at half its rate and adds the shift beyond its statistics to the reported sigma
(``--no-rate-check`` skips it; a declared ``--input-hold zero`` does too).

Writes ``DIR/estimate.json``, ``DIR/history.csv`` and ``DIR/identify.png`` and prints a short
table. Outputs are written to a temporary directory and moved into place only when the whole
run succeeded: on an error nothing is written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from .. import data
from ..io import staged_output
from ..logs import INPUT_HOLDS
from ..errors import UfssError
from ..units import UNITS, quantity
from .options import assignment, name, number, path, quantity_or


def _fmt(v: float | None) -> str:
    return "   n/a" if v is None else f"{v:6.1f}"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``identify`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser(
        "identify",
        help="identify model parameters from logs (batch-sequential U-D EKF)",
        description=(
            "Identify the parameters named in MODEL.toml from LOG.csv. Columns: t_s (or "
            "time_s) and <signal>_<unit> for each model input and output, e.g. "
            "t_s,elevator_deg,depth_ft,pitch_deg,pitch_rate_dps; units convert (depth_m, "
            "pitch_rad, pitch_rate_rad_s, ...); a row's inputs are the command at its time, held "
            "until the next row (zero-order hold), unless --input-hold says otherwise; by "
            "default the rate check (the log again at half its rate) tests that and its term "
            "is in the reported sigma; extra columns are ignored; an empty output "
            "cell is a missing sample. Rows must lie on the model's fine grid (gaps allowed). "
            "A log in its own shape (other names, units, delimiter, Parquet, jittered times, "
            "gaps, several logs): give --map and/or --format (or --resample) and it is read "
            "through ufss.logs and resampled onto the grid: inputs held (zero-order), outputs "
            "interpolated near their samples, gaps and conditions splitting it into segments "
            "(state re-initialized, parameters carried). The telemetry of ufss run / ufss "
            "demo: --format telemetry --trim mean."
        ),
    )
    p.add_argument("log", type=path("a log file or name"), nargs="+",
                   help="log file(s) (CSV, Parquet, ufss telemetry), or shipped log names: "
                        f"{data.help_names('logs')}; several are identified together")
    p.add_argument("--model", type=name("a model file or name"), required=True,
                   help=f"model TOML file, or a shipped model name: {data.help_names('models')}")
    p.add_argument("--column", action="append", default=[], metavar="NAME=SOURCE",
                   type=assignment("a column map", "elevator_deg=elevator_cmd_deg"),
                   help="add column NAME (e.g. elevator_deg) as a copy of the log's column "
                        "SOURCE; NAME= (empty) adds an output that was not logged (all samples "
                        "missing); repeatable")
    add_import_options(p)
    p.add_argument("--out", type=path("an output directory"), default=Path("identify_out"),
                   help="output directory; default identify_out")
    p.add_argument("--scheme", choices=["batch", "per_measurement"], default="batch")
    p.add_argument("--covariance", choices=["ud", "conventional", "joseph"], default="ud")
    p.add_argument("--dtype", choices=["f64", "f32"], default="f64")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--gate", type=number(float, "a residual gate (sigmas)", 0.0, 1e3,
                                         low_open=True), default=None,
                   help="residual gate in sigmas, over 0 up to 1000; default the model file's")
    g.add_argument("--no-gate", action="store_true", help="accept every measurement")
    p.add_argument("--holdout", type=number(float, "a held-out fraction", 0.0, 0.95,
                                            high_open=True), default=0.2,
                   help="held-out tail fraction, 0 to under 0.95; default 0.2")
    p.add_argument("--horizon", type=quantity("time", "a prediction horizon", "s", 0.0, 3600.0,
                                              low_open=True), default=None,
                   help="fit prediction horizon with unit (s, min), up to 1 h; default 10s, "
                        "at most a quarter of the hold-out (of the log for --fixed)")
    p.add_argument("--delay", type=delay_arg, default=None,
                   help="input delay: a time with unit (whole or fractional fine steps Dt: "
                        "the held input is split over two steps) or 'auto' (chosen over 0..10 "
                        "steps, then refined to 0.1 step, by the one-step prediction error); "
                        "needs rows on the grid (any import option resamples); default none")
    p.add_argument("--uncertainty", choices=["robust", "filter"], default="robust",
                   help="which sigma is reported first: 'robust' (default: the larger of the "
                        "filter's and the model-error-robust sandwich sigma) or 'filter' (the "
                        "filter's own; no extra runs); both are in estimate.json")
    add_rate_check_options(p)
    p.add_argument("--fixed", action="store_true",
                   help="identify nothing: evaluate the model with its parameters at their "
                        "initial values (as ufss validate)")
    p.add_argument("--trim", choices=["none", "mean"], default="none")
    p.add_argument("--no-plot", action="store_true", help="skip the figure")
    p.set_defaults(func=run)


def add_rate_check_options(p: argparse.ArgumentParser) -> None:
    """Add ``--rate-check [auto|on|off]`` and ``--no-rate-check`` (one destination).

    Parameters
    ----------
    p
        The sub-command's parser.
    """
    from ..identify import RATE_CHECK

    g = p.add_mutually_exclusive_group()
    g.add_argument("--rate-check", nargs="?", choices=list(RATE_CHECK), const="on",
                   default="auto",
                   help="identify the log again at half its rate (inputs held over two rows, "
                        "or interpolated with --input-hold linear) and add the estimates' "
                        "shift beyond its statistics to the sigma (the input between rows as "
                        "a model error), warning 'rate_sensitive' when it is significant; "
                        "'auto' (default): on unless the input hold is declared zero "
                        "(--input-hold zero, or the log format, e.g. telemetry: the input "
                        "really is held at the row rate) or the log is under "
                        "200 grid rows; --rate-check alone is 'on'; any reader path")
    g.add_argument("--no-rate-check", dest="rate_check", action="store_const", const="off",
                   help="do not run the rate check (as --rate-check off)")


#: ``--delay``: ``auto`` or a time with unit (0 to 10 min).
delay_arg = quantity_or("auto", quantity("time", "an input delay", "s", 0.0, 600.0))


def add_import_options(p: argparse.ArgumentParser) -> None:
    """Add the options that read a log in its own shape through :mod:`ufss.logs` (shared by
    ``identify`` and ``validate``).

    Parameters
    ----------
    p
        The sub-command's parser.
    """
    g = p.add_argument_group("import (through ufss.logs; any of these selects it)")
    g.add_argument("--map", action="append", default=[], metavar="SIGNAL=EXPR:UNIT,...",
                   type=name("a column map"),
                   help="model signal from a column or arithmetic over columns with its unit, "
                        "e.g. depth=depth_m:m,pitch=pitch_deg:deg,"
                        "elevator=0.5*(port+stbd):deg; time=COLUMN:UNIT names the time; "
                        "SIGNAL= marks an output not logged; repeatable")
    g.add_argument("--format", type=name("a log-format file or name"), default=None,
                   help="log-format TOML file (time, map, delimiter, segments, where, gap, "
                        "tolerance, input_hold), or a shipped name: " + data.help_names("logformats"))
    g.add_argument("--delimiter", type=name("a delimiter"), default=None,
                   help="CSV delimiter (one character) or 'whitespace'; default sniffed")
    g.add_argument("--time-unit", choices=list(UNITS["time"]), default=None,
                   help="unit of the time column when its name does not say")
    g.add_argument("--segment", action="append", default=[], metavar="START:END",
                   type=name("a time range START:END"),
                   help="identify from this time range only (from each log's first row, "
                        "with units: 100s:900s, 2min:, :15min); repeatable")
    g.add_argument("--where", action="append", default=[], metavar="CONDITION",
                   type=name("a condition"),
                   help="keep rows where CONDITION holds, e.g. 'rpm > 100', 'depth > 2m' "
                        "(columns or mapped signals); runs become segments; repeatable")
    g.add_argument("--gap", type=quantity("time", "a gap", "s", 0.0, 86400.0, low_open=True),
                   default=None, help="a longer sample interval ends a segment; default 5 "
                                      "median intervals, at least 2 fine steps")
    g.add_argument("--tolerance", type=quantity("time", "a tolerance", "s", 0.0, 3600.0,
                                                low_open=True), default=None,
                   help="outputs are interpolated at grid times within this of a sample; "
                        "default half a fine step")
    g.add_argument("--input-hold", choices=list(INPUT_HOLDS), default=None,
                   help="how an input is taken between rows: 'zero' (the command held until "
                        "the next row, as by default, but declared: the input really is held at "
                        "the row rate, so the rate check is not run) or 'linear' (interpolated "
                        "between rows, averaged over each fine step: for a command sampled from "
                        "a faster one); not given: held, and tested by the rate check")
    g.add_argument("--resample", action="store_true",
                   help="read through ufss.logs with no other import option")


def import_options(args: argparse.Namespace) -> tuple[dict[str, object], bool]:
    """The :mod:`ufss.logs` options given, and whether the logs go through it (any import
    option, ``--resample`` or several logs).

    Parameters
    ----------
    args
        Parsed arguments of a command with :func:`add_import_options` and a ``log`` list.

    Returns
    -------
    (dict, bool)
        Keyword options of :func:`ufss.identify` and whether to resample.
    """
    imp: dict[str, object] = {
        k: v for k, v in [("map", args.map), ("format", args.format),
                          ("delimiter", args.delimiter), ("time_unit", args.time_unit),
                          ("segments", args.segment), ("where", args.where),
                          ("gap", args.gap), ("tolerance", args.tolerance),
                          ("input_hold", args.input_hold)] if v
    }
    return imp, bool(imp) or args.resample or len(args.log) > 1


def run(args: argparse.Namespace) -> int:
    """Run ``ufss identify``.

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

    opts: dict[str, object] = {
        "scheme": args.scheme,
        "covariance": args.covariance,
        "dtype": args.dtype,
        "holdout": args.holdout,
        "horizon_s": default_horizon(args.log[0], args.horizon, args.holdout),
        "trim": args.trim,
    }
    if args.fixed:
        opts["fixed"] = True
    if args.no_gate:
        opts["gate_sigma"] = None
    elif args.gate is not None:
        opts["gate_sigma"] = args.gate
    columns: dict[str, str | None] = dict(args.column)
    imp, through_logs = import_options(args)
    if through_logs and columns:
        raise UfssError("--column is for the strict reader; with import options write it "
                        "in --map (e.g. --map elevator=elevator_cmd_deg:deg)")
    data: Any = list(args.log) if through_logs else args.log[0]
    with staged_output(args.out) as tmp:
        res = identify(data, args.model, columns=columns, history_csv=tmp / "history.csv",
                       resample=through_logs, delay=args.delay, uncertainty=args.uncertainty,
                       rate_check=args.rate_check, **imp, **opts)  # type: ignore[arg-type]
        doc = res.to_json()
        doc["log"] = [str(x) for x in args.log] if len(args.log) > 1 else str(args.log[0])
        if res.log is not None:
            doc["import"] = {
                "summary": res.log.summary.splitlines(),
                "segments": res.log.n_segments,
                "channels": {c.name: {"unit": c.unit, "role": c.role, "source": c.source}
                             for c in res.log.channels.values()},
                "options": {k: (v if isinstance(v, (str, float, int)) else list(v))  # type: ignore[call-overload]
                            for k, v in imp.items()},
            }
        doc["model"] = str(args.model)
        doc["options"] = {**opts, "rate_check": args.rate_check}
        if columns:
            doc["columns"] = columns
        write_json(tmp / "estimate.json", doc)
        if not args.no_plot:
            names = ", ".join(Path(x).name for x in args.log)
            if res.names:
                res.plot(path=tmp / "identify.png", title=f"{names}: parameter estimates")
            res.plot_fit(path=tmp / "fit.png", title=f"{names}: measured and model")
    if res.log is not None:
        print(res.log.summary)
    print_estimates(res)
    print(f"rejected measurements: {res.rejected} {res.rejected_by_output}")
    if res.delay is not None:
        print(f"input delay: {res.delay['delay_s']:.4g} s = {res.delay['steps']:.3g} fine "
              f"step(s) of {res.delay['dt_s']:g} s"
              + (" (auto: one-step prediction error)" if args.delay == "auto" else ""))
    print_fit(res)
    print(f"wrote {args.out}/estimate.json, history.csv"
          + ("" if args.no_plot else (", identify.png" if res.names else "") + ", fit.png"))
    print_warnings(res)
    return 0


def default_horizon(log: Path, horizon: float | None, holdout: float) -> float:
    """The prediction horizon: the one given, else 10 s capped at a quarter of the hold-out
    (of the whole log when nothing is held out) so that enough windows are scored.

    Parameters
    ----------
    log
        The log (file or shipped name) whose duration is read.
    horizon
        The ``--horizon`` given (s) or None.
    holdout
        The held-out fraction.

    Returns
    -------
    float
        Horizon (s), at least one sample of 0.1 s.
    """
    if horizon is not None:
        return horizon
    from ..identify import log_duration

    span = log_duration(log)
    part = span * (holdout if holdout > 0 else 1.0)
    return float(max(0.1, min(10.0, part / 4.0))) if part > 0 else 10.0


def print_estimates(res: Any) -> None:
    """Print the parameter table: estimate, the reported sigma first (robust unless
    ``--uncertainty filter``), then the filter's own.

    Parameters
    ----------
    res
        An :class:`ufss.identify.IdentificationResult`.
    """
    if not res.names:
        return
    base = "filter" if res.uncertainty == "filter" else "robust"
    rate = bool(res.sigma_rate)
    print(f"{'parameter':>10} {'estimate':>12} {'sigma':>10}"
          + (f" {'= ' + base:>10} {'(+) rate':>10}" if rate else f" {'(' + base + ')':>10}")
          + f" {'filter sigma':>13}")
    for n in res.names:
        print(f"{n:>10} {res.estimate[n]:12.6g} {res.sigma[n]:10.3g}"
              + (f" {res.sigma_base[n]:10.3g} {res.sigma_rate[n]:10.3g}" if rate else
                 f" {'':>10}")
              + f" {res.sigma_filter[n]:13.3g}")
    cons = res.diagnostics.get("consistency")
    if cons and "chi2" in cons:
        print(f"segments identified alone: {len(cons['segments'])}, chi2 = {cons['chi2']:.1f} "
              f"({cons['dof']} dof, 99 % point {cons['chi2_99']:.1f}): "
              + ("consistent" if cons["consistent"] else
                 f"NOT consistent (sigmas x {cons['sigma_scale']:.2g} to agree)"))
    print_rate_check(res)


def print_rate_check(res: Any) -> None:
    """Print what the rate check did: skipped (and why), failed, or its line per parameter.

    Parameters
    ----------
    res
        An :class:`ufss.identify.IdentificationResult`.
    """
    rc = res.diagnostics.get("rate_check")
    if not rc:
        return
    if "skipped" in rc:
        print(f"rate check: not run ({rc['skipped']})")
    elif "error" in rc:
        print(f"rate check: not identified at half the rate ({rc['error']})")
    else:
        print(f"rate check (the log at half its rate, inputs "
              f"{'held' if rc['hold'] == 'zero' else 'interpolated'}): " + ", ".join(
                  f"{n} {d['half_rate']:.6g} (shift {d['shift']:+.3g}, {d['z']:.1f} sigma; "
                  f"rate term {d['sigma_rate']:.3g})" for n, d in rc["parameters"].items())
              + (": SENSITIVE to the rate" if rc["sensitive"] else ": not sensitive"))


def print_fit(res: Any) -> None:
    """Print the fit table of a result.

    Parameters
    ----------
    res
        An :class:`ufss.identify.IdentificationResult`.
    """
    h = res.fit["horizon_s"]
    print(f"fit % (100 (1 - NRMSE)), {h:g} s-ahead prediction / open-loop simulation:")
    print(f"{'output':>12} {'used':>6} {'holdout':>7} {'sim used':>8} {'sim hold':>8}")
    for o in res.fit["prediction"]["used"]:
        print(
            f"{o:>12} {_fmt(res.fit['prediction']['used'][o])} "
            f"{_fmt(res.fit['prediction']['holdout'][o]):>7} "
            f"{_fmt(res.fit['simulation']['used'][o]):>8} "
            f"{_fmt(res.fit['simulation']['holdout'][o]):>8}"
        )


def print_warnings(res: Any) -> None:
    """Print the run's status and ``warning: ...`` lines on stderr (impossible to miss).

    Parameters
    ----------
    res
        An :class:`ufss.identify.IdentificationResult`.
    """
    for w in res.warnings:
        print(f"warning: {w['message']}", file=sys.stderr)
    status = res.diagnostics.get("status", "ok")
    if status == "locked_out":
        print("warning: the filter locked out (most measurements rejected): the estimates are "
              "NOT converged", file=sys.stderr)
    print(f"status: {status}" + (f" ({len(res.warnings)} warning(s))" if res.warnings else ""),
          file=sys.stderr)
