"""``ufss wordlength``: the word-length study (U-D against the covariance forms)."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ..errors import UfssError
from ..io import staged_output, write_columns_csv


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
    p.add_argument("--out", type=Path, default=Path("out/wordlength"), help="output directory (default out/wordlength)")
    p.add_argument("--steps", type=int, default=1_000_000, help="long-run length in 1 s steps (default 1,000,000)")
    p.add_argument("--check-every", type=int, default=10_000, help="long-run checkpoint spacing (default 10,000)")
    p.add_argument("--seed", type=int, default=0, help="long-run noise seed (default 0)")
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

    if args.steps < 1:
        raise UfssError(f"--steps: {args.steps} must be >= 1")
    if args.check_every < 1 or args.check_every > args.steps:
        raise UfssError(f"--check-every: {args.check_every} must be between 1 and --steps ({args.steps})")
    if args.seed < 0:
        raise UfssError(f"--seed: {args.seed} must be >= 0")
    with staged_output(args.out) as tmp:
        t0 = time.perf_counter()
        study = wordlength.run(steps=args.steps, check_every=args.check_every, seed=args.seed)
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
