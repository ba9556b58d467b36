"""``ufss check MISSION [--scenario S] [--json]`` or ``ufss check --campaign F``: validate a mission control table file
(``missions/*.toml``, or a shipped mission name) and, with ``--scenario``, a scenario file
(``scenarios/*.toml``, or a shipped scenario name) against it; or a campaign file (``campaigns/*.toml``, or a shipped campaign name; see
docs/campaigns.md).

Every problem is reported, one per line, as ``file:line: key: what is wrong; what is allowed``
and the command exits with status 2; a valid file prints its headline numbers, and what is
allowed but likely a mistake (an acoustic command after the mission's time limit) as
``warning: file:line: key: ...`` on standard error.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from .. import _core, data
from ..errors import UfssError
from ..units import FT, NMI
from .options import name


def check_mission(path: str) -> dict[str, Any]:
    """Parse and validate a mission file.

    Parameters
    ----------
    path
        The mission TOML file, or a shipped mission name.

    Returns
    -------
    dict
        Summary: name, counts, track length (m), deepest command (m), limits, ``probes``
        (the probing legs: ``where``, ``name``, ``channel``, ``signal``, ``amplitude_deg``,
        ``period_s`` or ``bit_s``, ``register``, ``seed``) and ``controller`` (the
        ``[controller]`` table as written: ``law``, ``line``, ``files``; ``None`` without
        one).

    Raises
    ------
    UfssError
        When the file is refused; the message lists every problem.
    """
    try:
        return dict(_core.check_mission(str(data.resolve("missions", path))))
    except _core.MissionFileError as exc:
        raise UfssError(str(exc)) from None


def probe_lines(probes: list[dict[str, Any]]) -> list[str]:
    """The probing legs of a mission summary, one line each (a heading line and one per leg:
    where, the channel, the signal and its settings)."""
    out = [f"  probing legs     {len(probes):6d}"]
    for p in probes:
        where = p["where"] + (f" ({p['name']})" if p["name"] else "")
        if p["signal"] == "square":
            sig = f"square, period {p['period_s']:g} s"
        else:
            sig = (f"prbs, bit {p['bit_s']:g} s, register {p['register']} bits, "
                   f"seed {p['seed']}")
        out.append(f"    {where}: {p['channel']} {p['amplitude_deg']:g} deg {sig}")
    return out


def controller_line(c: dict[str, Any] | None) -> str:
    """The mission's ``[controller]`` table in one line (or that it names none)."""
    if c is None:
        return "  controller       not named (classical unless ufss run --controller says)"
    files = ", ".join(f"{k} {v['value']}" for k, v in c["files"].items())
    return f"  controller       {c['law']}" + (f" ({files})" if files else "")


def check_scenario(path: str, mission: str | None = None) -> dict[str, Any]:
    """Parse and validate a scenario file, against a mission file when given.

    Parameters
    ----------
    path
        The scenario TOML file, or a shipped scenario name.
    mission
        The mission (file or shipped name) it is to be flown with: a new-depth command beyond
        the mission's maximum depth is refused.

    Returns
    -------
    dict
        Summary: name, current (m/s), receiver, fault and acoustic-command counts, link
        settings, and ``warnings`` (``file:line: key: message`` strings: allowed but likely a
        mistake against the mission, e.g. an acoustic command after its time limit).

    Raises
    ------
    UfssError
        When either file is refused; the message lists every problem.
    """
    try:
        sc = data.resolve("scenarios", path)
        ms = None if mission is None else data.resolve("missions", mission)
        return dict(_core.check_scenario(str(sc), None if ms is None else str(ms)))
    except _core.MissionFileError as exc:
        raise UfssError(str(exc)) from None


def check_campaign(path: str, as_json: bool) -> int:
    """Validate a campaign file and print what it expands to (exit status 0 when valid)."""
    from ..campaign.spec import load_campaign

    c = load_campaign(path)
    summary = {"name": c.name, "kind": c.kind.name, "design": c.design, "seed": c.seed,
               "configurations": len(c.configs), "seeds": c.seeds, "runs": c.runs,
               "factors": list(c.set_factors), "spec_sha256": c.spec_sha256}
    if as_json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"{path}: valid campaign \"{c.name}\" ({c.kind.name} runs)")
    if c.description:
        print(f"  {c.description}")
    print(f"  design           {c.design}: {len(c.configs)} configurations x {c.seeds} "
          f"seeds = {c.runs} runs")
    print(f"  factors set      {', '.join(c.set_factors) or 'none (the defaults)'}")
    print(f"  campaign seed    {c.seed}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``check`` sub-command.

    Parameters
    ----------
    subparsers
        The top-level parser's sub-parsers.
    """
    p = subparsers.add_parser("check", help="validate a mission control table file")
    p.add_argument("mission", type=name("a mission file or name"), nargs="?", default=None,
                   help="mission TOML file, or a shipped mission name: "
                   f"{data.help_names('missions')}")
    p.add_argument("--campaign", type=name("a campaign file or name"), default=None,
                   help="validate a campaign file instead (or shipped campaign name: "
                        f"{data.help_names('campaigns')}): its factors, levels, "
                        "distributions and the missions, scenarios and vehicles it names")
    p.add_argument("--scenario", type=name("a scenario file or name"), default=None,
                   help="also validate this scenario file (or shipped scenario name: "
                        f"{data.help_names('scenarios')}) against the mission")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check and print.

    Parameters
    ----------
    args
        Parsed arguments.

    Returns
    -------
    int
        Exit status (0: valid).
    """
    if args.campaign is not None:
        if args.mission is not None or args.scenario is not None:
            raise UfssError("--campaign: give a campaign alone (its missions and scenarios "
                            "are checked with it)")
        return check_campaign(args.campaign, args.json)
    if args.mission is None:
        raise UfssError("give a mission file or name, or --campaign FILE")
    s = check_mission(args.mission)
    sc = None if args.scenario is None else check_scenario(args.scenario, args.mission)
    if args.json:
        print(json.dumps(s if sc is None else {"mission": s, "scenario": sc}, indent=2))
        return 0
    print(f"{args.mission}: valid mission \"{s['name']}\"")
    if s["description"]:
        print(f"  {s['description']}")
    print(f"  waypoints        {s['waypoints']:6d}  track {s['track_length_m'] / NMI:.2f} nmi "
          f"({s['track_length_m'] / 1000.0:.2f} km) from the launch point")
    print(f"  timed segments   {s['timed_segments']:6d}")
    print(f"  timed commands   {s['commands']:6d}  (speed, trim, ballast)")
    interval = s["popup_interval_s"]
    sched = f"every {interval:.0f} s" if interval is not None else "not scheduled"
    print(f"  pop-ups          {s['popup_waypoints']:6d}  at waypoints; {sched}")
    print(f"  deepest command  {s['deepest_command_m'] / FT:8.1f} ft  "
          f"(limit {s['max_depth_m'] / FT:.1f} ft)")
    print(f"  time limit       {s['time_limit_s'] / 3600.0:8.2f} h")
    for line in probe_lines(s["probes"]):
        print(line)
    print(controller_line(s["controller"]))
    if sc is not None:
        cn, ce = sc["current_ne_m_s"]
        print(f"{args.scenario}: valid scenario \"{sc['name']}\" for this mission")
        if sc["description"]:
            print(f"  {sc['description']}")
        print(f"  current          {cn:.3f} m/s N, {ce:.3f} m/s E")
        print(f"  receiver         {sc['receiver'] or 'not named (omega)'}")
        kinds = ", ".join(sorted(set(sc["fault_kinds"]))) or "none"
        print(f"  sensor faults    {sc['faults']:6d}  ({kinds})")
        print(f"  jammed fins      {sc['fin_faults']:6d}  (jam angles checked against the "
              "vehicle when the run starts)")
        print(f"  vehicle changes  {sc['changes']:6d}  {'; '.join(sc['change_terms'])}")
        cmds = ", ".join(sc["acoustic_vocabulary"]) or "none"
        print(f"  acoustic         {sc['acoustic_commands']:6d}  commands ({cmds}); "
              f"loss {sc['loss_probability']:.2f}, bit error {sc['bit_error_probability']:.2f}")
        for w in sc["warnings"]:
            print(f"warning: {w}", file=sys.stderr)
    return 0
