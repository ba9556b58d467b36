"""``ufss adapt-study [CONFIG] [--out DIR] [--workers N] [--limit K] [--progress |
--no-progress]``: the adaptive-control study (issue #10, item 14; docs/adapt-study.md). Runs
the ``adapt`` campaign CONFIG (default the shipped ``adapt_study``: the UFSS with its pitch
damping and elevator effectiveness 0.6, 1.0 and 1.5 times nominal, 3 to 6 kn, every controller
of the study) on the local cores and writes ``DIR/runs.parquet`` (one row per run with its
``ufss run ...`` replay command), the generated inputs (``DIR/missions``, ``DIR/models``), the
study table (``DIR/study.md``, ``DIR/study.json``: metrics per case and controller, the goals
checked) and its figure (``DIR/study.png``). An interrupted study resumes in the same DIR.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from .. import data
from .campaign import MAX_WORKERS, add_limit_and_progress
from .options import name, number, path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``adapt-study`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("adapt-study", help="the adaptive-control study: controllers "
                                                  "on a vehicle unlike its design model")
    p.add_argument("config", type=name("a campaign file or name"), nargs="?",
                   default="adapt_study",
                   help="campaign TOML file of kind adapt, or a shipped campaign name: "
                        f"{data.help_names('campaigns')}; default adapt_study")
    p.add_argument("--out", type=path("an output directory"), default=None,
                   help="output folder (an interrupted study there resumes); default "
                        "out/adapt-study-<name>")
    p.add_argument("--workers", type=number(int, "a worker count", 1, MAX_WORKERS),
                   default=None,
                   help=f"local threads (1 to {MAX_WORKERS}); default the number of cores")
    add_limit_and_progress(p)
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
    from ..adapt_study import study
    from ..campaign.engine import progress_bar
    from ..campaign.spec import load_campaign

    out = args.out or Path("out") / f"adapt-study-{load_campaign(args.config).name}"
    observer, close = progress_bar(args.progress)
    t0 = time.perf_counter()
    try:
        doc = study(args.config, out, workers=args.workers, limit=args.limit,
                    progress=observer)
    finally:
        close()
    wall = time.perf_counter() - t0
    print(f"adapt-study {doc['campaign']!r}: {doc['runs']} runs finished, "
          f"{doc['failed_runs']} failed ({wall:.1f} s this time)")
    for e in doc["errors"]:
        print(f"  error: {e}")
    for g in doc["goals"]:
        print(f"  {g['status']:12s} {g['text']}: {g['detail']}")
    for f in ("runs.parquet", "study.md", "study.json", "study.png"):
        print(f"  wrote {Path(out) / f}")
    return 0
