"""The CCS flown in f32 against f64 through the SIL (issue 10, item 15; docs/phase2.md, "The
f32 flight computer"): the demo (survey in the demo scenario, classical) and the survey with
each Phase II law, same seed, printing the largest true depth and heading differences, whether
the events are the same (and the first that is not), and for the Phase II laws the identifier's
final estimates and sigmas, the fallback time and the unsafe count.

    .venv/bin/python benches/word_f32.py

Telemetry rows hold the command of their cycle until the next row (zero-order hold); the
differences are taken row by row (same mission time).
"""

from __future__ import annotations

import numpy as np

from ufss.run import run

CASES = (("survey", "demo", "classical"), ("survey", None, "classical"),
         ("survey", None, "lqg"), ("survey", None, "adaptive"),
         ("survey", None, "adaptive-online"))


def _events(res):  # type: ignore[no-untyped-def]
    return [(e["t_s"], e["kind"], e["index"], e["detail"]) for e in res.events]


def _last_finite(x: np.ndarray) -> float:
    """The last finite value (the identifier's columns are NaN while it does not run)."""
    f = x[np.isfinite(x)]
    return float(f[-1]) if f.size else float("nan")


def compare(mission: str, scenario: str | None, controller: str) -> None:
    """Fly one case in both words and print the comparison."""
    a = run(mission, scenario=scenario, controller=controller, progress=False, word="f64")
    b = run(mission, scenario=scenario, controller=controller, progress=False, word="f32")
    n = min(len(a.time), len(b.time))
    dz = np.abs(a["depth"][:n] - b["depth"][:n])
    dpsi = np.abs((a["heading"][:n] - b["heading"][:n] + np.pi) % (2 * np.pi) - np.pi)
    ea, eb = _events(a), _events(b)
    first = next((i for i, (x, y) in enumerate(zip(ea, eb)) if x != y), None)
    same = ea == eb
    print(f"## {mission} / {scenario or 'calm'} / {controller}")
    print(f"rows f64 {len(a.time)}, f32 {len(b.time)}; max |depth diff| {dz.max():.3e} m, "
          f"max |heading diff| {np.degrees(dpsi.max()):.3e} deg (first > 0 at "
          f"t = {a.time[np.argmax(dz > 0)] if dz.max() > 0 else float('nan'):.0f} s)")
    print(f"events: {len(ea)} / {len(eb)}, identical: {same}"
          + ("" if same or first is None else f"; first difference #{first}: {ea[first]} | "
             f"{eb[first]}"))
    for k in ("max_depth_m", "mission_time_s", "final_position_error_m", "waypoints_captured"):
        print(f"  {k}: f64 {a.summary[k]}, f32 {b.summary[k]}")
    if controller in ("adaptive", "adaptive-online"):
        for w, r in (("f64", a), ("f32", b)):
            est = [_last_finite(r[f"stc_est_{i}"]) for i in range(3)]
            sig = [_last_finite(r[f"stc_sigma_{i}"]) for i in range(3)]
            fallback = int(np.sum(r["stc_mode"] == 4))
            print(f"  {w}: final estimate {np.round(est, 5).tolist()}, sigma "
                  f"{np.round(sig, 5).tolist()}, fallback {fallback} s, NIS mean "
                  f"{np.nanmean(r['stc_nis']):.3f}, unsafe "
                  f"{int(r['stc_unsafe'][-1])}")
    print()


def main() -> None:
    """All cases."""
    for case in CASES:
        compare(*case)


if __name__ == "__main__":
    main()
