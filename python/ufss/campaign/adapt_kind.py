"""The ``adapt`` run kind: one mission of the adaptive-control study (``ufss adapt-study``,
issue #10 item 14, docs/adapt-study.md) flown by one controller on a vehicle whose true
hydrodynamics differ from the nominal design model, scored from its telemetry.

A configuration names the truth (``truth_scale`` on the pitch damping ``damping.linear[4]``
and the elevator effectiveness ``elevators.deflection_effectiveness``, on top of any other
perturbation factor of :data:`ufss.vehicle.PERTURBATION_TERMS`), the speed, the controller
and the world (a scenario: a mid-mission buoyancy change, the fault set). Two kinds of input
are made for it, deterministically, in the study's folder (:attr:`AdaptKind.folder`, set by
``ufss adapt-study``) so that every run's replay command is an ordinary ``ufss run``:

``missions/<mission>-<speed>kn.toml``
    The study mission with its launch speed replaced by the run's speed (the mission's only
    speed: the study refuses a mission with waypoint or command speeds).
``models/<vehicle>-<speed>kn-<depth>ft-<truth>.toml``
    The truth linearization: the seed paper's 5-state depth/pitch model of the perturbed
    vehicle at the run's speed and design depth as the exact reduction of its linearized
    depth plane (the structure of ``models/ufss_depth_vehicle.toml``), exactly as ``ufss
    linearize VEHICLE --perturb ... --speed S --depth D --depth-model --exact --out FILE``
    writes it (``<truth>`` is a hash of the perturbation). The oracle (``controller =
    "oracle"``) is the fixed LQG designed on it; the fixed LQG (``"lqg"``) flies its own
    nominal model file (``nominal_model``), from which "off" is measured.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .. import adapt_metrics as am
from ..errors import UfssError
from ..units import DEG, FT, KN
from ..vehicle import perturbation_text
from .kinds import Factor, Figure, perturbation_factors, perturbation_of, register, word_factor
from .mission_kind import _in_unit

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["AdaptKind", "ADAPT", "STUDY_CONTROLLERS", "TRUTH_TERMS", "SCHEDULED",
           "KEY_ENTRIES", "Truth", "truth_model", "model_entries", "speed_mission",
           "truth_perturbation", "score"]

#: The vehicle terms the study's truth scales (``truth_scale``): pitch damping and elevator
#: effectiveness.
TRUTH_TERMS: tuple[str, ...] = ("damping.linear[4]", "elevators.deflection_effectiveness")
#: The depth loop's key entries of the 5-state model (1-based as the paper names them): the
#: pitch dynamics and the elevator's two entries. How far the nominal model is off is the
#: largest relative change of these from the nominal model file to the truth.
KEY_ENTRIES: dict[str, tuple[str, int, int]] = {
    "A11": ("A", 0, 0), "A12": ("A", 0, 1), "A13": ("A", 0, 2), "B11": ("B", 0, 0),
    "B21": ("B", 1, 0)}
#: The scheduled (identified) parameters: the schedule axes of the adaptive controller, in
#: the order of its telemetry columns ``stc_est_<i>`` / ``stc_sigma_<i>`` (docs/phase2.md).
SCHEDULED: tuple[str, ...] = ("A12", "A13", "B11")
#: The regulator's telemetry: estimate and sigma columns (``.format(i)``), its mode (the
#: fallback code) and its count of unsafe gain applications.
EST_COLUMN, SIGMA_COLUMN, MODE_COLUMN, UNSAFE_COLUMN = ("stc_est_{}", "stc_sigma_{}",
                                                        "stc_mode", "stc_unsafe")
#: ``stc_mode`` of the fallback to the Phase I autopilot.
FALLBACK_MODE = 4

#: The study's controllers: name -> (the flight controller ``ufss run --controller`` flies,
#: the model its fixed LQG is designed on: ``None`` (its own model file) or ``"truth"``).
STUDY_CONTROLLERS: dict[str, tuple[str, str | None]] = {
    "classical": ("classical", None),
    "lqg": ("lqg", None),
    "adaptive": ("adaptive", None),
    "adaptive-online": ("adaptive-online", None),
    "oracle": ("lqg", "truth"),
}


def _factors() -> dict[str, Factor]:
    f = [
        Factor("mission", "text", "the study mission (its launch speed is the run's)",
               default="adapt_study"),
        Factor("vehicle", "text", "vehicle file or shipped name", default="ufss"),
        Factor("controller", "choice", "the study's controller: classical (Phase I), lqg "
               "(fixed, nominal model), adaptive (table), adaptive-online, oracle (fixed, "
               "truth model)", choices=tuple(STUDY_CONTROLLERS), default="classical"),
        word_factor(),
        Factor("truth_scale", "number", "scale on the true vehicle's pitch damping and "
               "elevator effectiveness", low=0.05, high=20.0, default=1.0),
        Factor("speed", "number", "through-water speed of the mission (launch speed)",
               dimension="speed", low=0.5 * KN, high=10.0 * KN, default=5.0 * KN),
        Factor("scenario", "text", "scenario file or shipped name (buoyancy change, faults); "
               "unset: calm water", optional=True),
        Factor("noise_seed", "integer", "the seed every run of this level flies (common random "
               "numbers: the controllers of a case see the same sensor noise); unset: the "
               "run's own seed", low=0, high=2**63 - 1, optional=True),
        Factor("design_depth", "number", "depth of the truth linearization",
               dimension="length", low=1.0, high=1500.0 * FT, default=100.0 * FT),
        Factor("nominal_model", "text", "the nominal design model file the Phase II "
               "controllers fly (ufss run --model); how far off it is from the truth",
               default="ufss_depth_vehicle"),
        Factor("judge_from", "number", "start of the judged window (after convergence)",
               dimension="time", low=0.0, high=1e6, default=3600.0),
        Factor("judge_to", "number", "end of the judged window", dimension="time", low=0.0,
               high=1e6, default=5400.0),
        Factor("depth_controller", "text", "the Phase II controllers' depth controller file "
               "(ufss run --controller-file); its Bryson limits weigh every run's depth LQ "
               "cost", default="ufss_depth_vehicle"),
        Factor("heading_controller", "text", "controller file whose Bryson limits weigh the "
               "heading loop's LQ cost", default="ufss_heading"),
    ]
    return {**{x.name: x for x in f}, **perturbation_factors("true vehicle's")}


_FIGURES = (
    Figure("completed", "the CCS reached Complete", "bool"),
    Figure("abort", "the breach that aborted the mission (null: none)", "text"),
    Figure("model_off", "how far the nominal model is off: largest relative change of A11, "
           "A12, A13, B11, B21 from the nominal model file to the truth linearization"),
    Figure("truth_A11", "the truth linearization's A11 (1/s)"),
    Figure("truth_A12", "the truth linearization's A12 (1/s^2)"),
    Figure("truth_A13", "the truth linearization's A13 (1/s^3)"),
    Figure("truth_B11", "the truth linearization's B11 (1/s^3)"),
    Figure("truth_B21", "the truth linearization's B21 (1/s^2)"),
    Figure("depth_rms_m", "RMS true depth error over the judged window (m)"),
    Figure("heading_rms_rad", "RMS true heading error over the judged window (rad)"),
    Figure("depth_overshoot_percent", "worst depth-step overshoot in the window (% of step)"),
    Figure("depth_settling_s", "worst depth-step settling time, 2 % band (s; inf: a step "
           "never settled)"),
    Figure("heading_overshoot_percent", "worst heading-step overshoot (% of step)"),
    Figure("heading_settling_s", "worst heading-step settling time, 2 % band (s; inf: a "
           "step never settled)"),
    Figure("elevator_rate_rms_rad_s", "RMS commanded elevator rate (rad/s)"),
    Figure("rudder_rate_rms_rad_s", "RMS commanded rudder rate (rad/s)"),
    Figure("elevator_saturated_s", "time the elevator was saturated in the window (s)"),
    Figure("rudder_saturated_s", "time the rudder was saturated in the window (s)"),
    Figure("lq_cost_depth", "depth loop's mean LQ cost per cycle, Bryson weights of the depth "
           "controller file"),
    Figure("lq_cost_heading", "heading loop's mean LQ cost per cycle, Bryson weights of the "
           "heading controller file"),
    Figure("lq_cost", "lq_cost_depth + lq_cost_heading"),
    Figure("param_convergence_s", "time from which every scheduled parameter estimate stays "
           "within 10 % of the truth (s; null: never, or no estimates)"),
    Figure("param_final_error", "largest relative error of the estimates against the truth at "
           "the window's end (null: no estimates)"),
    Figure("unsafe_gain_applications", "gains applied that the supervisor should have refused "
           "(null: the controller reports none)", "int"),
    Figure("fallback_s", "time in the window the regulator had fallen back to the Phase I "
           "autopilot (s; null: not a Phase II controller)"),
)


@dataclass(frozen=True)
class Truth:
    """A linearization of the depth/pitch model written as a model file.

    Attributes
    ----------
    path
        The model file.
    params
        The key entries (:data:`KEY_ENTRIES`) in the model's units (deg, ft, s).
    trim
        The level-flight trim (:meth:`ufss.vehicle.Trim.as_dict`).
    argv
        The ``ufss linearize ...`` command that writes the same file.
    """

    path: Path
    params: Mapping[str, float]
    trim: Mapping[str, Any]
    argv: tuple[str, ...]


_LOCK = threading.Lock()
_TRUTHS: dict[tuple[Any, ...], Truth] = {}


def _write_once(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` unless it holds it already (atomic: a temporary file beside
    it, then renamed; concurrent writers of the same text are harmless)."""
    if path.is_file() and path.read_text() == text:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    tmp.write_text(text)
    tmp.replace(path)


def _slug(perturb: Mapping[str, float]) -> str:
    if not perturb:
        return "nominal"
    return "truth-" + hashlib.sha256(perturbation_text(perturb).encode()).hexdigest()[:10]


def model_entries(A: Any, B: Any) -> dict[str, float]:
    """The key entries (:data:`KEY_ENTRIES`) of a 5-state model's A and B."""
    a, b = np.asarray(A, dtype=float), np.asarray(B, dtype=float).reshape(-1, 1)
    return {n: float((a if m == "A" else b)[i, j]) for n, (m, i, j) in KEY_ENTRIES.items()}


def nominal_entries(model: str) -> dict[str, float]:
    """The key entries of a model file (a path or a shipped name).

    Raises
    ------
    UfssError
        The file cannot be read or has no 5-state A and B.
    """
    from .. import data

    p = data.resolve("models", model)
    try:
        doc = tomllib.loads(p.read_text())
        out = model_entries(doc["A"], doc["B"])
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, KeyError, ValueError,
            TypeError, IndexError) as exc:
        raise UfssError(f"nominal_model: {p}: not a 5-state depth/pitch model file "
                        f"({type(exc).__name__}: {exc})") from None
    if not all(math.isfinite(v) for v in out.values()):
        raise UfssError(f"nominal_model: {p}: A and B must be finite")
    return out


def truth_model(folder: Path, vehicle: str, perturb: Mapping[str, float], speed: float,
                depth: float) -> Truth:
    """The exact depth/pitch reduction of the (perturbed) vehicle's linearization, written
    once into ``folder/models`` (see the module documentation).

    Raises
    ------
    UfssError
        The vehicle cannot be trimmed there, or the result is not finite.
    """
    from ..commands.linearize import exact_depth_model, model_toml
    from ..vehicle import Vehicle

    key = (str(folder), vehicle, tuple(perturb.items()), speed, depth)
    with _LOCK:
        hit = _TRUTHS.get(key)
    if hit is not None:
        return hit
    doc = exact_depth_model(Vehicle.load(vehicle, perturb=dict(perturb)), speed, depth)
    stem = Path(vehicle).stem
    path = (folder / "models" /
            f"{stem}-{_in_unit(speed, KN)}kn-{_in_unit(depth, FT)}ft-{_slug(perturb)}.toml")
    _write_once(path, model_toml(doc))
    argv = ["ufss", "linearize", vehicle, "--speed", f"{_in_unit(speed, KN)}kn", "--depth",
            f"{_in_unit(depth, FT)}ft", "--depth-model", "--exact", "--out", str(path)]
    if perturb:
        argv[3:3] = ["--perturb", perturbation_text(perturb)]
    t = Truth(path, model_entries(doc["A"], doc["B"]), doc["trim"], tuple(argv))
    with _LOCK:
        _TRUTHS[key] = t
    return t


_SPEED_LINE = re.compile(r"^(\s*)speed_(kn|rpm)\s*=.*$")


def speed_mission(template: Path, speed: float, folder: Path) -> Path:
    """The mission ``template`` with its launch speed replaced by ``speed`` (m/s), written once
    into ``folder/missions``.

    Raises
    ------
    UfssError
        The template has no ``[launch]`` speed, or speeds elsewhere (waypoints, commands:
        they would override the run's speed).
    """
    text = template.read_text()
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UfssError(f"{template}: not TOML: {exc}") from None
    for table in ("waypoint", "command"):
        for i, row in enumerate(doc.get(table, [])):
            if isinstance(row, dict) and ({"speed_kn", "speed_rpm"} & set(row)):
                raise UfssError(f"{template}: {table}[{i + 1}]: sets a speed; the study "
                                "mission's only speed is [launch]'s (the run's speed)")
    out, section, done = [], "", False
    for line in text.splitlines():
        head = line.strip()
        if head.startswith("["):
            section = head
        m = _SPEED_LINE.match(line)
        if m and section == "[launch]" and not done:
            line = f"{m.group(1)}speed_kn = {_in_unit(speed, KN)}"
            done = True
        out.append(line)
    if not done:
        raise UfssError(f"{template}: [launch]: no speed_kn or speed_rpm line; the study sets "
                        "the launch speed")
    path = folder / "missions" / f"{template.stem}-{_in_unit(speed, KN)}kn.toml"
    _write_once(path, "\n".join(out) + "\n")
    return path


def flown_seed(config: Mapping[str, Any], seed: int) -> int:
    """The seed a run flies: ``noise_seed`` when the configuration sets it, else the run's."""
    s = config.get("noise_seed")
    return int(seed if s is None else s)


def scheduled_truth(truth: Mapping[str, float], nominal: Mapping[str, float]
                    ) -> dict[str, float]:
    """The scheduled parameters' true values as the regulator parametrizes them: A12 and A13
    of the truth, and the equivalent B11 that keeps the pitch-rate zero where the vehicle has
    it with A11 and B21 at the nominal model's values, ``(B11 - A11 B21)_truth + (A11
    B21)_nominal`` (docs/phase2.md, "In the CCS")."""
    return {"A12": truth["A12"], "A13": truth["A13"],
            "B11": truth["B11"] - truth["A11"] * truth["B21"]
            + nominal["A11"] * nominal["B21"]}


def estimates(s: Mapping[str, np.ndarray]) -> tuple[dict[str, np.ndarray],
                                                     dict[str, np.ndarray]]:
    """The regulator's estimates and sigmas by parameter name (empty without them)."""
    est = {n: s[EST_COLUMN.format(i)] for i, n in enumerate(SCHEDULED)
           if EST_COLUMN.format(i) in s}
    sig = {n: s[SIGMA_COLUMN.format(i)] for i, n in enumerate(SCHEDULED)
           if SIGMA_COLUMN.format(i) in s}
    return est, sig


def truth_perturbation(config: Mapping[str, Any]) -> dict[str, float]:
    """The true vehicle's perturbation: the perturbation factors, with ``truth_scale`` on
    :data:`TRUTH_TERMS`."""
    p = perturbation_of(config)
    s = float(config.get("truth_scale", 1.0))
    if s != 1.0:
        for term in TRUTH_TERMS:
            p[term] = p.get(term, 1.0) * s
    return p


class AdaptKind:
    """The ``adapt`` kind (see the module documentation)."""

    name = "adapt"
    factors: Mapping[str, Factor] = _factors()
    figures: Sequence[Figure] = _FIGURES

    def __init__(self) -> None:
        #: The study folder the generated missions and models go to (``ufss adapt-study``
        #: sets it to its output folder; ``None``: ``out/adapt-inputs``).
        self.folder: Path | None = None

    def _folder(self) -> Path:
        return self.folder if self.folder is not None else Path("out") / "adapt-inputs"

    def check(self, configs: Sequence[Mapping[str, Any]]) -> None:
        """Check before anything runs: the missions (a launch speed and no other), the
        vehicle and its perturbations, the controller files, the judged windows.

        Raises
        ------
        UfssError
            Naming the factor.
        """
        from .. import data
        from ..commands.check import check_mission, check_scenario
        from ..vehicle import Vehicle

        for m in {c["mission"] for c in configs}:
            check_mission(m)
        for key in {(c["mission"], c.get("scenario")) for c in configs}:
            if key[1] is not None:
                check_scenario(key[1], key[0])
        for v, p in {(c["vehicle"], tuple(truth_perturbation(c).items())) for c in configs}:
            Vehicle.load(v, perturb=dict(p))
        for c in configs:
            if not c["judge_from"] < c["judge_to"]:
                raise UfssError("judge_from, judge_to: the judged window must start before it "
                                "ends")
        for m in {c["nominal_model"] for c in configs}:
            nominal_entries(m)
        for f in ("depth_controller", "heading_controller"):
            for name in {c[f] for c in configs}:
                try:
                    am.bryson_limits(name)
                except UfssError as exc:
                    raise UfssError(f"{f}: {exc}") from None
        for m in {c["mission"] for c in configs}:
            text = data.resolve("missions", m).read_text()
            if not any(_SPEED_LINE.match(x) for x in text.splitlines()):
                raise UfssError(f"mission: {m}: [launch] has no speed line to set")

    def _inputs(self, config: Mapping[str, Any]) -> tuple[Path, Truth]:
        """The run's mission and truth linearization (made once)."""
        from .. import data

        folder = self._folder()
        mission = speed_mission(data.resolve("missions", config["mission"]),
                                float(config["speed"]), folder)
        truth = truth_model(folder, config["vehicle"], truth_perturbation(config),
                            float(config["speed"]), float(config["design_depth"]))
        return mission, truth

    def run_arguments(self, config: Mapping[str, Any], truth: Truth, *,
                      check: bool = True) -> dict[str, Any]:
        """The ``ufss.run`` keywords flying this configuration's controller (one place maps
        the study's controllers to the flight CCS's); with ``check``, a controller this build
        lacks is refused (the replay command is made without the check).

        Raises
        ------
        UfssError
            With ``check``: the flight CCS has no such controller.
        """
        from ..run import CONTROLLERS

        flown, design = STUDY_CONTROLLERS[config["controller"]]
        if check and flown not in CONTROLLERS:
            raise UfssError(f"controller {config['controller']!r}: this build's flight CCS "
                            f"has no {flown!r} controller (it has {', '.join(CONTROLLERS)})")
        kw: dict[str, Any] = {"controller": flown, "word": str(config["word"])}
        if flown != "classical":
            kw["model"] = str(config["nominal_model"])
            kw["controller_file"] = str(config["depth_controller"])
        if design == "truth":
            kw["design_model"] = str(truth.path)
        return kw

    def execute(self, config: Mapping[str, Any], seed: int,
                telemetry: Path | None = None) -> dict[str, Any]:
        """Fly the configuration; its metrics (and the telemetry file when asked)."""
        from ..run import run
        from ..telemetry import file_frame

        mission, truth = self._inputs(config)
        res = run(mission, vehicle=config["vehicle"], seed=flown_seed(config, seed),
                  scenario=config.get("scenario"), progress=False,
                  perturb=truth_perturbation(config) or None,
                  **self.run_arguments(config, truth))
        out = score(res.time, res.signals, config, truth)
        out["completed"] = bool(res.summary["completed"])
        out["abort"] = res.summary["abort"]
        out["model_off"] = am.relative_change(nominal_entries(config["nominal_model"]),
                                              truth.params, list(KEY_ENTRIES))
        if telemetry is not None:
            tmp = telemetry.with_name(telemetry.name + ".tmp")
            file_frame(res).to_parquet(tmp, engine="pyarrow", index=False)
            tmp.replace(telemetry)
        return out

    def replay(self, config: Mapping[str, Any], seed: int) -> list[str]:
        """``ufss run MISSION --vehicle V --controller C --word W --seed N [--perturb ...] [--scenario
        S]`` on the generated mission (and model file)."""
        mission, truth = self._inputs(config)
        kw = self.run_arguments(config, truth, check=False)
        argv = ["ufss", "run", str(mission), "--vehicle", str(config["vehicle"]),
                "--controller", kw["controller"], "--word", kw["word"],
                "--seed", str(flown_seed(config, seed))]
        for key, opt in (("model", "--model"), ("controller_file", "--controller-file"),
                         ("design_model", "--design-model")):
            if key in kw:
                argv += [opt, kw[key]]
        p = truth_perturbation(config)
        if p:
            argv += ["--perturb", perturbation_text(p)]
        if config.get("scenario") is not None:
            argv += ["--scenario", str(config["scenario"])]
        return argv


def score(t: np.ndarray, s: Mapping[str, np.ndarray], config: Mapping[str, Any],
          truth: Truth) -> dict[str, Any]:
    """The metrics of one flown mission (the figures but completion and model_off).

    Parameters
    ----------
    t, s
        Telemetry time (s) and signals (SI) of :class:`ufss.telemetry.RunResult`.
    config
        The configuration (judged window, controller files).
    truth
        The truth linearization (trim, scheduled parameters).
    """
    mask = am.window(t, float(config["judge_from"]), float(config["judge_to"]))
    depth_err = s["depth"] - s["depth_cmd"]
    head_err = am.wrap(s["heading"] - s["heading_cmd"])
    head_cmd = np.unwrap(s["heading_cmd"])
    d_over, d_settle, _ = am.step_summary(t, s["depth"], s["depth_cmd"], mask, least=0.01)
    h_over, h_settle, _ = am.step_summary(t, head_cmd + head_err, head_cmd, mask, least=1e-4)
    trim = truth.trim
    yaw_rate = np.gradient(np.unwrap(s["heading"]), t)
    j_depth = am.lq_cost({"depth": depth_err, "pitch": s["pitch"] - trim["pitch_deg"] * DEG,
                          "elevator": s["elevator_cmd"] - trim["elevator_deg"] * DEG},
                         am.bryson_limits(config["depth_controller"]), mask)
    j_head = am.lq_cost({"heading": head_err, "yaw_rate": yaw_rate,
                         "rudder": s["rudder_cmd"] - trim["rudder_deg"] * DEG},
                        am.bryson_limits(config["heading_controller"]), mask)
    est, _ = estimates(s)
    target = scheduled_truth(truth.params, nominal_entries(config["nominal_model"]))
    conv, final = am.convergence(t, est, target, mask) if est else (None, math.nan)
    unsafe = s.get(UNSAFE_COLUMN)
    mode = s.get(MODE_COLUMN)
    return {
        **{f"truth_{n}": v for n, v in truth.params.items()},
        "depth_rms_m": am.rms(depth_err, mask), "heading_rms_rad": am.rms(head_err, mask),
        "depth_overshoot_percent": d_over,
        "depth_settling_s": math.inf if d_settle is None else d_settle,
        "heading_overshoot_percent": h_over,
        "heading_settling_s": math.inf if h_settle is None else h_settle,
        "elevator_rate_rms_rad_s": am.rate_rms(t, s["elevator_cmd"], mask),
        "rudder_rate_rms_rad_s": am.rate_rms(t, s["rudder_cmd"], mask),
        "elevator_saturated_s": am.held_time(t, s["elevator_saturated"], mask),
        "rudder_saturated_s": am.held_time(t, s["rudder_saturated"], mask),
        "lq_cost_depth": j_depth, "lq_cost_heading": j_head, "lq_cost": j_depth + j_head,
        "param_convergence_s": conv if est else None,
        "param_final_error": final if est else None,
        "unsafe_gain_applications": None if unsafe is None else int(np.nanmax(unsafe)),
        "fallback_s": None if mode is None else am.held_time(t, mode == FALLBACK_MODE, mask),
    }


#: The registered instance.
ADAPT = AdaptKind()
register(ADAPT)
