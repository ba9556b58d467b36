"""``ufss maneuver VEHICLE turning-circle|zigzag|pitch-step|speed-run [options] [--json]
[--out DIR]``: a standard open-loop manoeuvre from trim, its key numbers and a figure."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ..errors import UfssError
from ..io import staged_output
from ..vehicle import SimulationResult, Vehicle, parse_quantity
from .trim import add_flight_arguments

KINDS = ("turning-circle", "zigzag", "pitch-step", "speed-run")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``maneuver`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("maneuver", help="run a standard open-loop manoeuvre from trim")
    add_flight_arguments(p)
    p.add_argument("kind", choices=KINDS, help="the manoeuvre")
    p.add_argument("--amplitude", default="15deg",
                   help="rudder (turning circle, zigzag) or elevator (pitch step) deflection; default 15deg")
    p.add_argument("--rpm", type=float, default=None,
                   help="shaft speed: the target of speed-run (required there), else held (default trim)")
    p.add_argument("--duration", default=None, help="simulated time with unit (s, min); default per manoeuvre")
    p.add_argument("--step", type=float, default=0.1, help="integration step (s)")
    p.add_argument("--no-depth-hold", action="store_true",
                   help="fix the elevator at trim instead of holding depth with the paper's Phase I law")
    p.add_argument("--out", type=Path, default=None, help="directory for the figure, CSV and JSON")
    p.set_defaults(func=run)


def figure(res: SimulationResult, kind: str, title: str, path: Path) -> None:
    """Draw the manoeuvre: track and the main signals.

    Parameters
    ----------
    res
        The result.
    kind
        Manoeuvre name.
    title
        Figure title.
    path
        PNG file to write.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s, t = res.signals, res.time
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    ax[0, 0].plot(s["east"], s["north"])
    ax[0, 0].set_xlabel("east (m)")
    ax[0, 0].set_ylabel("north (m)")
    ax[0, 0].set_aspect("equal", adjustable="datalim")
    ax[0, 0].set_title("track")
    ax[0, 1].plot(t, np.degrees(s["pitch"]), label="pitch")
    ax[0, 1].plot(t, np.degrees(s["roll"]), label="roll")
    ax[0, 1].set_ylabel("pitch, roll (deg)")
    ax[0, 1].legend(loc="upper left")
    ay = ax[0, 1].twinx()
    ay.plot(t, np.degrees(np.unwrap(s["yaw"])), "C2", label="yaw")
    ay.set_ylabel("yaw (deg)")
    ay.legend(loc="upper right")
    ax[1, 0].plot(t, np.degrees(s["upper_rudder"]), label="rudder")
    ax[1, 0].plot(t, np.degrees(s["port_elevator"]), label="elevator")
    ax[1, 0].set_ylabel("fin (deg)")
    ax[1, 0].set_xlabel("time (s)")
    ax[1, 0].legend()
    ax[1, 1].plot(t, s["speed"], label="speed (m/s)")
    ax2 = ax[1, 1].twinx()
    ax2.plot(t, s["depth"], "C1", label="depth (m)")
    ax2.invert_yaxis()
    ax[1, 1].set_xlabel("time (s)")
    ax[1, 1].set_ylabel("speed (m/s)")
    ax2.set_ylabel("depth (m)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    """Run and report.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status.
    """
    v = Vehicle.load(args.vehicle)
    if args.kind == "speed-run" and args.rpm is None:
        raise UfssError("speed-run needs --rpm (the shaft speed to run at)")
    speed = parse_quantity(args.speed, "speed")
    depth = parse_quantity(args.depth, "length")
    amp = parse_quantity(args.amplitude, "angle")
    dur = None if args.duration is None else parse_quantity(args.duration, "time")
    res = v.maneuver(args.kind, speed, depth, amp, rpm=args.rpm, duration=dur, step=args.step,
                     depth_hold=not args.no_depth_hold)
    title = (f"{v.name} {args.kind}: {speed / (1852 / 3600):.2f} kn, {depth / 0.3048:.0f} ft, "
             f"amplitude {np.degrees(amp):.1f} deg" + (f", {args.rpm:.0f} rpm" if args.rpm else ""))
    out = {"vehicle": v.name, "maneuver": args.kind, "speed_m_s": speed, "depth_m": depth,
           "depth_hold": not args.no_depth_hold,
           "amplitude_deg": float(np.degrees(amp)), "rpm": args.rpm,
           "numbers": {k: {"value": val, "unit": u} for k, (val, u) in res.numbers.items()}}
    if args.out is not None:
        stem = f"{v.name.lower().replace(' ', '')}_{args.kind}"
        with staged_output(args.out) as tmp:
            figure(res, args.kind, title, tmp / f"{stem}.png")
            res.to_pandas().to_csv(tmp / f"{stem}.csv")
            (tmp / f"{stem}.json").write_text(json.dumps(out, indent=2))
        out["files"] = [str(args.out / f"{stem}.{e}") for e in ("png", "csv", "json")]
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(title)
    for k, (val, u) in res.numbers.items():
        print(f"  {k:26s} {val:12.4f} {u}")
    for f in out.get("files", []):
        print(f"  wrote {f}")
    return 0
