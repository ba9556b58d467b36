"""``ufss maneuver VEHICLE turning-circle|zigzag|pitch-step|speed-run [options] [--json]
[--out DIR]``: a standard open-loop manoeuvre from trim, its key numbers and a figure."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from ..errors import UfssError
from ..io import staged_output
from ..units import DEG, FT, KN, quantity
from ..vehicle import SimulationResult, Vehicle
from .options import path
from .trim import add_flight_arguments, fin_limit, flight_point, rpm_limit, trim_error

KINDS = ("turning-circle", "zigzag", "pitch-step", "speed-run")
#: Default fin amplitude per manoeuvre (rad): 15 deg rudder (ITTC), and a 2 deg elevator step
#: for the pitch step, which in the default 60 s climbs the UFSS about 21 m from 100 ft and
#: keeps it submerged (15 deg broached it at 25 s, 5 deg at 47 s).
AMPLITUDE = {"turning-circle": 15.0 * DEG, "zigzag": 15.0 * DEG, "pitch-step": 2.0 * DEG,
             "speed-run": 0.0}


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
    p.add_argument("--amplitude", type=quantity("angle", "a fin amplitude", "deg", 0.0,
                                                low_open=True), default=None,
                   help="rudder (turning circle, zigzag) or elevator (pitch step) deflection with "
                        "unit (deg, rad), up to the vehicle's fin limit; default 15deg, pitch "
                        "step 2deg")
    p.add_argument("--rpm", type=quantity("rpm", "a shaft speed", "rpm", 0.0), default=None,
                   help="shaft speed (rpm), 0 to the vehicle's maximum: the target of speed-run "
                        "(required there), else held (default trim)")
    p.add_argument("--duration", type=quantity("time", "a duration", "s", 0.0, 6 * 3600.0,
                                               low_open=True), default=None,
                   help="simulated time with unit (s, min, h), over 10 s (the fin step) up to "
                        "6 h; default per manoeuvre (600s, zigzag 300s, pitch step 60s)")
    p.add_argument("--step", type=quantity("time", "an integration step", "s", 0.0, 1.0,
                                           low_open=True), default=0.1,
                   help="integration step with unit (s), up to 1 s; default 0.1s")
    p.add_argument("--no-depth-hold", action="store_true",
                   help="fix the elevator at trim instead of holding depth with the paper's Phase I law")
    p.add_argument("--out", type=path("an output directory"), default=None,
                   help="directory for the figure, CSV and JSON")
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


def warn_surface(v: Vehicle, res: SimulationResult, who: str) -> None:
    """Warn on standard error when the vehicle reached the surface during the run (its
    centre line within half a hull diameter of it).

    Parameters
    ----------
    v
        The vehicle.
    res
        The run.
    who
        Prefix of the message (``ufss maneuver pitch-step``).
    """
    depth = res.signals["depth"]
    hit = np.flatnonzero(depth <= 0.5 * float(v.summary()["max_diameter_m"]))
    if hit.size:
        print(f"{who}: warning: the vehicle reached the surface at t = {res.time[hit[0]]:.1f} s "
              f"(depth {depth[hit[0]]:.2f} m); the run past it is not level-flight physics",
              file=sys.stderr)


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
        raise UfssError("--rpm: speed-run needs --rpm (the shaft speed to run at)")
    speed, depth, _ = flight_point(v, args)
    amp = fin_limit(v, "--amplitude",
                    AMPLITUDE[args.kind] if args.amplitude is None else args.amplitude)
    if args.rpm is not None:
        rpm_limit(v, "--rpm", args.rpm)
    dur = args.duration
    if dur is not None and args.kind != "speed-run" and dur <= 10.0 + args.step:
        raise UfssError(f"--duration: {dur:g} s; {args.kind} steps the fins at 10 s: give more "
                        f"than {10.0 + args.step:g} s")
    try:
        v.trim(speed, depth)
    except UfssError as exc:
        raise trim_error(v, speed, exc) from None
    res = v.maneuver(args.kind, speed, depth, amp, rpm=args.rpm, duration=dur, step=args.step,
                     depth_hold=not args.no_depth_hold)
    warn_surface(v, res, f"ufss maneuver {args.kind}")
    title = (f"{v.name} {args.kind}: {speed / KN:.2f} kn, {depth / FT:.0f} ft, "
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
