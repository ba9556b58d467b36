"""``ufss wordlength``: the word-length study (U-D against the covariance forms)."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ..errors import UfssError
from ..io import staged_output, write_columns_csv
from .options import SEED_MAX, number, path

#: Longest long run (steps of 1 s), ten times the default.
STEPS_MAX = 10_000_000
#: Default checkpoint spacing (steps), or the run length when shorter.
CHECK_EVERY = 10_000


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``wordlength`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser(
        "wordlength",
        help="word-length study: U-D vs conventional vs Joseph, f64, f32 and 16-bit",
        description=(
            "Runs the ill-conditioned update of test-problems.md across d in f64 and f32 for the "
            "U-D, conventional and Joseph filters, and a long f32 run of a poorly observable "
            "parameter-augmented model against an f64 reference; prints tables and writes "
            "ill_conditioned.csv, long_run.csv, long_run_summary.csv, wordlength.json and "
            "wordlength.png."
        ),
    )
    p.add_argument("--out", type=path("an output directory"), default=Path("out/wordlength"),
                   help="output directory (default out/wordlength)")
    p.add_argument("--steps", type=number(int, "a number of steps", 1, STEPS_MAX),
                   default=1_000_000,
                   help=f"long-run length in 1 s steps, 1 to {STEPS_MAX:,} (default 1,000,000)")
    p.add_argument("--check-every", type=number(int, "a checkpoint spacing", 1, STEPS_MAX),
                   default=None,
                   help=f"long-run checkpoint spacing in steps, 1 to --steps (default "
                        f"{CHECK_EVERY:,}, or --steps when fewer)")
    p.add_argument("--seed", type=number(int, "a seed", 0, SEED_MAX), default=0,
                   help="long-run noise seed, 0 to 2^64-1 (default 0)")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    """Run the study and write its outputs.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status.
    """
    from .. import wordlength

    check_every = min(CHECK_EVERY, args.steps) if args.check_every is None else args.check_every
    if check_every > args.steps:
        raise UfssError(f"--check-every: {check_every} is more than --steps ({args.steps}); "
                        f"allowed 1 to {args.steps}")
    with staged_output(args.out) as tmp:
        t0 = time.perf_counter()
        study = wordlength.run(steps=args.steps, check_every=check_every, seed=args.seed)
        elapsed = time.perf_counter() - t0
        write_columns_csv(tmp / "ill_conditioned.csv", study.ill.to_dict("list"))
        write_columns_csv(tmp / "long_run.csv", study.long.to_dict("list"))
        write_columns_csv(tmp / "long_run_summary.csv", study.long_summary.to_dict("list"))
        doc = {
            "ill_conditioned": study.ill_table().to_dict("records"),
            "long_run": {
                "steps": study.steps,
                "seed": args.seed,
                "final_condition_number": study.final_condition,
                "summary": study.long_summary.to_dict("records"),
            },
            "seconds": elapsed,
        }
        (tmp / "wordlength.json").write_text(json.dumps(doc, indent=2, default=float) + "\n")
        study.plot(tmp / "wordlength.png")
        text = study.report()
    print(text)
    print(f"\n({elapsed:.1f} s) wrote {args.out}/: ill_conditioned.csv long_run.csv long_run_summary.csv wordlength.json wordlength.png")
    return 0
