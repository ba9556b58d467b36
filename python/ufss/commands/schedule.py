"""``ufss schedule MODEL --controller C --out DIR``: the Phase II gain schedule.

LQ and estimator gains designed at every point of the controller file's grid over the model's
parameters, certified (grid points, cell centres and seeded random interior points: the
interpolated gains must keep the closed-loop spectral radius at or under the bound), written as
the versioned schedule file the flight code loads (``schedule.ufss``), ``schedule.json``, a C
header ``schedule.h`` and the certification report (``certification.json``, ``.md``). A schedule
that fails certification is not written: only the report is, and the exit status is 1.
See ``docs/phase2.md``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ..control import RADIUS_MAX, Schedule
from ..io import staged_output
from .design import add_design_inputs
from .options import SEED_MAX, number, path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``schedule`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("schedule", help="compute and certify a Phase II gain schedule")
    add_design_inputs(p)
    p.add_argument("--out", type=path("an output directory"), default=Path("schedule_out"),
                   help="output directory (default schedule_out)")
    p.add_argument("--random-points", type=number(int, "random points per cell", 0, 1000),
                   default=8, help="random interior points per cell, 0 to 1000 (default 8)")
    p.add_argument("--seed", type=number(int, "a seed", 0, SEED_MAX), default=1,
                   help="seed of the random points (default 1)")
    p.add_argument("--radius-max", type=number(float, "a spectral-radius bound", 0.0, 1.0,
                                               low_open=True),
                   default=RADIUS_MAX,
                   help=f"bound on the closed-loop spectral radius, over 0 to 1 (default {RADIUS_MAX})")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compute, certify, write.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status: 0 certified, 1 not.
    """
    t0 = time.perf_counter()
    s = Schedule.compute(args.model, args.controller)
    t1 = time.perf_counter()
    cert = s.certify(args.model, radius_max=args.radius_max, random_points=args.random_points,
                     seed=args.seed)
    t2 = time.perf_counter()
    title = f"{s.controller} on {s.model}"
    with staged_output(args.out) as tmp:
        (tmp / "certification.json").write_text(json.dumps(cert.as_dict(), indent=1) + "\n")
        (tmp / "certification.md").write_text(cert.markdown(title))
        if cert.passed:
            s.write(tmp)
    w = cert.worst_cell
    at = ", ".join(f"{k} = {v:.6g}" for k, v in w.at.items())
    shape = " x ".join(str(n) for n in s.shape)
    print(f"{title}: {shape} grid ({', '.join(s.axes)}) designed in {1e3 * (t1 - t0):.1f} ms, "
          f"{cert.checks} checks in {1e3 * (t2 - t1):.1f} ms")
    print(f"worst cell {list(w.cell)}: LQ radius {w.lq:.6f}, estimator radius {w.estimator:.6f} "
          f"at {at} (bound {cert.radius_max})")
    if not cert.passed:
        print(f"NOT certified: {len(cert.failed_cells)} of {len(cert.cells)} cells over the bound; "
              f"only the report was written to {args.out}")
        return 1
    print(f"certified; wrote {args.out}/{{schedule.ufss, schedule.json, schedule.h, "
          f"certification.json, certification.md}}")
    return 0
