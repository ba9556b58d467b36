"""``ufss campaign SPEC [--out DIR] [--workers N] [--dask local|ADDRESS] [--limit K]
[--telemetry] [--progress | --no-progress] [--no-report]``: run a campaign file (many runs
of one kind over factors: missions, vehicles, currents, receivers, sensor noise and wild
points, faults, ...) on the local cores or a Dask cluster, and write ``DIR/runs.parquet``
(one row per run, with the ``ufss run ...`` command that replays it), ``DIR/campaign.json``
and ``DIR/report.html``.

An interrupted campaign (Ctrl-C: the runs in flight finish and are kept, exit status 130)
resumes where it stopped when the same command is given again; a run that fails is recorded
with its error and the campaign goes on. See docs/campaigns.md.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from .. import data
from ..campaign import write_report
from ..errors import UfssError
from .options import name, number, path

#: Most local threads or LocalCluster workers one command asks for.
MAX_WORKERS = 1024


def dask_address(text: str | None) -> str | None:
    """``--dask``: ``local`` or a scheduler address (``tcp://host:8786``, ``host:8786``).

    Raises
    ------
    UfssError
        Naming ``--dask``.
    """
    if text is None:
        return None
    t = text.strip()
    if t == "local" or (":" in t and not any(c.isspace() for c in t) and len(t) > 2):
        return t
    raise UfssError(f'--dask: "{text}" is not local or a scheduler address (tcp://host:8786)')


def add_limit_and_progress(p: argparse.ArgumentParser) -> None:
    """``--limit K`` and ``--progress`` / ``--no-progress``, shared by the commands that run a
    campaign (``campaign``, ``adapt-study``).

    Parameters
    ----------
    p
        The sub-command's parser.
    """
    p.add_argument("--limit", type=number(int, "a run count", 1, 2**32 - 1), default=None,
                   help="run only the campaign's first K runs (a quick look)")
    bar = p.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None,
                     help="progress bar on standard error (default: when it is a terminal)")
    bar.add_argument("--no-progress", dest="progress", action="store_false",
                     help="no progress bar")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``campaign`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("campaign", help="run a campaign: many runs over factors, "
                                               "locally or on Dask")
    p.add_argument("spec", type=name("a campaign file or name"),
                   help="campaign TOML file, or a shipped campaign name: "
                        f"{data.help_names('campaigns')}")
    p.add_argument("--out", type=path("an output directory"), default=None,
                   help="output folder (an interrupted campaign there resumes); default "
                        "out/campaign-<name>")
    p.add_argument("--workers", type=number(int, "a worker count", 1, MAX_WORKERS),
                   default=None,
                   help=f"local threads, or LocalCluster workers with --dask local (1 to "
                        f"{MAX_WORKERS}); default the number of cores ({os.cpu_count()})")
    p.add_argument("--dask", type=name("local or a scheduler address"), default=None,
                   metavar="local|ADDRESS",
                   help="run on dask.distributed: local (a LocalCluster) or a scheduler "
                        "address; default the local threads (no Dask needed)")
    p.add_argument("--telemetry", action="store_true",
                   help="also write each run's telemetry to DIR/telemetry/ (off by default)")
    add_limit_and_progress(p)
    p.add_argument("--no-report", dest="report", action="store_false",
                   help="do not write DIR/report.html")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    """Run the sub-command.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status: 0, 2 on bad input, 130 when interrupted.
    """
    from ..campaign.engine import progress_bar, run_campaign
    from ..campaign.spec import load_campaign

    dask = dask_address(args.dask)
    c = load_campaign(args.spec)
    out = args.out or Path("out") / f"campaign-{c.name}"
    if dask is not None and dask != "local" and args.workers is not None:
        raise UfssError("--workers: a remote Dask cluster has its own workers; give "
                        "--workers only with --dask local or without --dask")
    observer, close = progress_bar(args.progress)
    t0 = time.perf_counter()
    try:
        runs = run_campaign(c, out, workers=args.workers, dask=dask, limit=args.limit,
                            telemetry=args.telemetry, progress=observer)
    finally:
        close()
    wall = time.perf_counter() - t0
    report = write_report(runs, Path(out)) if args.report else None
    failed = int((runs["status"] != "ok").sum())
    print(f"campaign {c.name!r}: {len(runs)} of {c.runs} runs finished, {failed} failed "
          f"({wall:.1f} s this time)")
    if "success" in runs and len(runs):
        print(f"  success rate     {100.0 * runs['success'].fillna(False).mean():.1f} %")
    print(f"  wrote {Path(out) / 'runs.parquet'}")
    if report is not None:
        print(f"  wrote {report}")
    return 0
