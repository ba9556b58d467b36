"""The ``mission`` run kind: one mission flown software-in-the-loop by the flight CCS on the
6-DOF vehicle (:func:`ufss.run`), in a world set by the campaign's factors.

Every world factor becomes an argument of ``ufss run`` so that the replay command is exact and
self-contained: the current (speed and the direction it sets toward, clockwise from north) is
``--current=N,E`` in m/s; the receiver, its quality, the sensors' noise, dropouts and wild
points and the acoustic loss are dotted scenario keys set with ``--set`` on top of the
scenario file (``receiver.fix``, ``receiver.cep_m``, ``sensors.noise_scale``,
``sensors.<channel>.noise_scale | dropout_probability | wild_probability | wild_<unit>``,
``acoustic.loss_probability``; see docs/ccs.md); fault schedules and acoustic commands are
scenario files (``scenario = "faults"``). The vehicle's perturbation (scale factors on named
hydrodynamic terms, mass and buoyancy offsets; one factor per term of
:data:`ufss.vehicle.PERTURBATION_TERMS`) is ``--perturb TERM=VALUE,...``. Numbers are written with Python's shortest
round-trip ``repr``, which the Rust parser reads back to the same double, so the replay flies
the same run bit for bit.
"""

from __future__ import annotations

import math
import shlex
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import UfssError
from ..run import CONTROLLERS, FIXES
from ..units import DEG, FT, KN
from ..vehicle import perturbation_text
from .kinds import Factor, Figure, perturbation_factors, perturbation_of, register, word_factor

__all__ = ["MissionKind", "MISSION", "CHANNELS", "success"]

#: The analog channels a campaign can make noisier or wild (the scenario's ``[sensors.*]``
#: tables): name -> (dimension of its wild-point size, the scenario key's unit suffix, the
#: SI value of that unit: the size is written as SI / unit, which gives back the level as
#: written, ``30deg`` -> ``wild_deg=30.0``).
CHANNELS: dict[str, tuple[str | None, str, float]] = {
    "speed": ("speed", "kn", KN),
    "heading": ("angle", "deg", DEG),
    "depth": ("length", "ft", FT),
    "pitch": ("angle", "deg", DEG),
    "roll": ("angle", "deg", DEG),
    "roll_rate": ("rate", "deg_s", DEG),
    "pitch_rate": ("rate", "deg_s", DEG),
    "yaw_rate": ("rate", "deg_s", DEG),
    "battery": (None, "frac", 1.0),
}


def _factors() -> dict[str, Factor]:
    f = [
        Factor("mission", "text", "mission file or shipped name", default="survey"),
        Factor("vehicle", "text", "vehicle file or shipped name", default="ufss"),
        Factor("scenario", "text", "scenario file or shipped name (fault schedules, acoustic "
               "commands); unset: calm water", optional=True),
        Factor("controller", "choice", "flight controller (ufss run --controller; overrides "
               "the mission file's [controller] law); unset: the mission file's, else classical",
               choices=CONTROLLERS, optional=True),
        word_factor(),
        Factor("fix", "choice", "position-fix receiver (receiver.fix); unset: the scenario's",
               choices=FIXES, optional=True),
        Factor("fix_cep", "number", "receiver circular error probable (receiver.cep_m); "
               "needs fix", dimension="length", low=1e-3, high=1e6, optional=True),
        Factor("current_speed", "number", "uniform current speed; unset: the scenario's",
               dimension="speed", low=0.0, high=2.5, optional=True),
        Factor("current_direction", "number", "direction the current sets toward, clockwise "
               "from north (with current_speed; unset: north)", dimension="angle",
               low=-2 * math.pi, high=2 * math.pi, optional=True),
        Factor("noise_scale", "number", "factor on every analog sensor's white noise "
               "(sensors.noise_scale)", low=0.0, high=1000.0, optional=True),
        Factor("acoustic_loss", "number", "probability an acoustic word is lost "
               "(acoustic.loss_probability)", low=0.0, high=1.0, optional=True),
    ]
    for ch, (dim, _, _) in CHANNELS.items():
        f += [
            Factor(f"{ch}_noise_scale", "number", f"factor on the {ch} sensor's noise",
                   low=0.0, high=1000.0, optional=True),
            Factor(f"{ch}_dropout_probability", "number", f"probability a {ch} sample is "
                   "missing", low=0.0, high=1.0, optional=True),
            Factor(f"{ch}_wild_probability", "number", f"probability a {ch} sample is a wild "
                   f"point (with {ch}_wild_size)", low=0.0, high=1.0, optional=True),
            Factor(f"{ch}_wild_size", "number", f"size of a {ch} wild point (sign random)",
                   dimension=dim, optional=True),
        ]
    return {**{x.name: x for x in f}, **perturbation_factors()}


_FIGURES = (
    Figure("success", "completed, not aborted, at the surface at the end", "bool"),
    Figure("completed", "the CCS reached Complete", "bool"),
    Figure("abort", "the breach that aborted the mission (null: none)", "text"),
    Figure("surfaced", "at the surface when the run ended", "bool"),
    Figure("waypoints_total", "waypoints in the mission", "int"),
    Figure("waypoints_captured", "waypoints captured inside their radius", "int"),
    Figure("waypoints_passed", "waypoints passed outside their radius", "int"),
    Figure("waypoints_skipped", "waypoints skipped", "int"),
    Figure("mission_time_s", "mission time at the end (s)"),
    Figure("max_depth_m", "deepest true depth (m)"),
    Figure("depth_overshoot_m", "deepest true depth beyond the deepest depth command (m)"),
    Figure("nav_error_final_m", "final navigation error, estimate minus truth (m)"),
    Figure("nav_error_max_m", "largest navigation error over the run (m)"),
    Figure("final_distance_to_recovery_m", "true distance from the recovery point at the end "
           "(m)"),
    Figure("completion_distance_to_recovery_m", "true distance from the recovery point when "
           "the CCS declared the mission complete (m)"),
    Figure("dr_error_percent_max", "largest dead-reckoning drift, % of distance run"),
    Figure("dr_error_percent_mean", "mean dead-reckoning drift, % of distance run"),
    Figure("fixes_accepted", "position fixes accepted", "int"),
    Figure("popup_timeouts", "pop-ups that timed out without an accepted fix", "int"),
    Figure("fixes_rejected", "position fixes rejected", "int"),
    Figure("acoustic_sent", "acoustic commands sent", "int"),
    Figure("acoustic_acted", "acoustic commands acted on", "int"),
    Figure("distance_run_m", "distance run through the water (m)"),
)


def success(summary: Mapping[str, Any]) -> bool:
    """A mission flown to the end: the CCS reached Complete without an abort and the vehicle
    is at the surface."""
    return bool(summary["completed"]) and summary["abort"] is None and bool(summary["surfaced"])


def _num(x: float) -> str:
    """A double as TOML text that reads back to the same double."""
    return repr(float(x))


def _in_unit(si: float, unit: float) -> str:
    """``si`` in a unit (``unit`` its SI value) as the shortest decimal that gives ``si``
    back when multiplied by ``unit`` (as the scenario parser does): ``30deg`` stays 30."""
    v = si / unit
    for digits in (15, 16, 17):
        r = float(f"{v:.{digits}g}")
        if r * unit == si:
            return repr(r)
    return repr(v)


class MissionKind:
    """The ``mission`` kind (see the module documentation)."""

    name = "mission"
    factors: Mapping[str, Factor] = _factors()
    figures: Sequence[Figure] = _FIGURES

    def check(self, configs: Sequence[Mapping[str, Any]]) -> None:
        """Check what the factors name before anything runs: every distinct mission,
        scenario (against each mission) and vehicle, and the factors that need another
        (``fix_cep`` needs ``fix``, ``<channel>_wild_probability`` its ``_wild_size``).

        Raises
        ------
        UfssError
            Naming the factor (and the file's own problems).
        """
        from ..commands.check import check_mission, check_scenario
        from ..vehicle import Vehicle

        for key in {(c["mission"], c.get("scenario")) for c in configs}:
            check_mission(key[0])
            if key[1] is not None:
                check_scenario(key[1], key[0])
        for v, p in {(c["vehicle"], tuple(perturbation_of(c).items())) for c in configs}:
            Vehicle.load(v, perturb=dict(p))
        for c in configs:
            if c.get("fix_cep") is not None and c.get("fix") is None:
                raise UfssError("fix_cep: needs fix (the receiver whose CEP it sets)")
            for ch in CHANNELS:
                if (c.get(f"{ch}_wild_probability") is None) != (c.get(f"{ch}_wild_size")
                                                                 is None):
                    raise UfssError(f"{ch}_wild_probability and {ch}_wild_size: give both "
                                    "or neither")

    def overrides(self, config: Mapping[str, Any]) -> dict[str, str]:
        """The dotted scenario keys this configuration sets (``ufss run --set``)."""
        out: dict[str, str] = {}
        if config.get("fix") is not None:
            out["receiver.fix"] = f'"{config["fix"]}"'
        if config.get("fix_cep") is not None:
            out["receiver.cep_m"] = _num(config["fix_cep"])
        if config.get("noise_scale") is not None:
            out["sensors.noise_scale"] = _num(config["noise_scale"])
        if config.get("acoustic_loss") is not None:
            out["acoustic.loss_probability"] = _num(config["acoustic_loss"])
        for ch, (_, unit, k) in CHANNELS.items():
            for what in ("noise_scale", "dropout_probability", "wild_probability"):
                v = config.get(f"{ch}_{what}")
                if v is not None:
                    out[f"sensors.{ch}.{what}"] = _num(v)
            size = config.get(f"{ch}_wild_size")
            if size is not None:
                out[f"sensors.{ch}.wild_{unit}"] = _in_unit(size, k)
        return out

    def current(self, config: Mapping[str, Any]) -> tuple[float, float] | None:
        """The current north, east (m/s), or ``None`` (the scenario's)."""
        speed = config.get("current_speed")
        if speed is None:
            return None
        d = config.get("current_direction") or 0.0
        return (speed * math.cos(d), speed * math.sin(d))

    def execute(self, config: Mapping[str, Any], seed: int,
                telemetry: Path | None = None) -> dict[str, Any]:
        """Fly the configuration; the summary figures (and the telemetry file when asked)."""
        from ..run import run
        from ..telemetry import file_frame

        res = run(config["mission"], vehicle=config["vehicle"],
                  controller=config.get("controller"), seed=seed, current=self.current(config),
                  scenario=config.get("scenario"), progress=False,
                  overrides=self.overrides(config), perturb=perturbation_of(config) or None,
                  word=config["word"])
        s = res.summary
        depth = res.signals["depth"]
        depth_cmd = res.signals["depth_cmd"]
        pos_err = res.signals["position_error"]
        out: dict[str, Any] = {f.name: s.get(f.name) for f in self.figures}
        out["success"] = success(s)
        out["depth_overshoot_m"] = float(np.nanmax(depth) - np.nanmax(depth_cmd))
        out["nav_error_final_m"] = s["final_position_error_m"]
        out["nav_error_max_m"] = float(np.nanmax(pos_err))
        out["popup_timeouts"] = sum(e["kind"] == "popup_timeout" for e in res.events)
        if telemetry is not None:
            tmp = telemetry.with_name(telemetry.name + ".tmp")
            file_frame(res).to_parquet(tmp, engine="pyarrow", index=False)
            tmp.replace(telemetry)
        return out

    def replay(self, config: Mapping[str, Any], seed: int) -> list[str]:
        """``ufss run MISSION --vehicle V [--controller C] --word W --seed N [--perturb ...]
        [--scenario S] [--current=N,E] [--set KEY=VALUE ...]``."""
        argv = ["ufss", "run", str(config["mission"]), "--vehicle", str(config["vehicle"])]
        if config.get("controller") is not None:
            argv += ["--controller", str(config["controller"])]
        argv += ["--word", str(config["word"]), "--seed", str(seed)]
        p = perturbation_of(config)
        if p:
            argv += ["--perturb", perturbation_text(p)]
        if config.get("scenario") is not None:
            argv += ["--scenario", str(config["scenario"])]
        cur = self.current(config)
        if cur is not None:
            argv.append(f"--current={_num(cur[0])}m/s,{_num(cur[1])}m/s")
        for k, v in self.overrides(config).items():
            argv += ["--set", f"{k}={v}"]
        return argv


#: The registered instance.
MISSION = register(MissionKind())


def replay_text(argv: list[str]) -> str:
    """A replay argument vector as one shell-quoted line."""
    return shlex.join(argv)
