"""The ``identify`` run kind: one identification from the 6-DOF vehicle with perturbed true
hydrodynamics, against the truth linearization of the vehicle flown.

One run (``ufss_sim::ident::vehicle_id``, GIL released): the vehicle (``vehicle``, perturbed by
the scale factors and offsets named as in :data:`ufss.vehicle.PERTURBATION_TERMS`, e.g.
``damping.linear[4]`` for the linear pitch damping, ``elevators.deflection_effectiveness``
for the elevators' effectiveness) is trimmed level at ``speed`` and ``depth`` and flown
through a square-wave elevator of ``amplitude`` and ``period`` for ``duration``; depth, pitch
and pitch rate are sampled at the model's rate (1 Hz) with the model file's sensor noise
(seeded); the seed paper's depth/pitch model (``model``, eq. (1)) identifies ``parameters``
from zero or from the nominal vehicle's values (``start``), its other entries from the vehicle
flown or the nominal one (``prior``). The truth is the reduction of the linearization of the
vehicle flown at the same trim (``ufss linearize --depth-model``'s structure; docs/identifier.md,
"Vehicle-derived model").

Figures: per parameter (A12, A13, B11; null when not identified) the estimate, sigma, truth
and relative error; ``converged_10pct`` (every parameter within 10 % of truth at the end),
``truth_inside_3sigma`` (every truth inside +-3 sigma), ``converged_and_consistent`` (both),
the parameter NEES and NEES per parameter, the convergence time, the rejected fraction and
the held-out prediction fit of each output.

The replay is ``ufss identify-vehicle ...`` (:mod:`ufss.commands.identify_vehicle`), which
calls :func:`identify` with the same configuration: the same figures, bit for bit.
"""

from __future__ import annotations

import math
import shlex
from typing import Any, Mapping, Sequence

from .. import _core
from ..errors import UfssError
from ..units import DEG, FT, KN, si_unit
from ..vehicle import perturbation_text
from .kinds import Factor, Figure, perturbation_factors, perturbation_of, register

__all__ = ["IdentifyKind", "KIND", "FACTORS", "FIGURES", "PARAMETER_SETS", "identify",
           "replay_args", "replay_text"]

#: The parameter sets a run may identify (entries of the depth model, 1-based).
PARAMETER_SETS: tuple[str, ...] = ("A12,A13", "A12,A13,B11", "A11,A12,A13,B11")
#: Every parameter any set names, in column order.
PARAMETERS: tuple[str, ...] = tuple(dict.fromkeys(
    p for s in PARAMETER_SETS for p in s.split(",")))
#: The held-out fits reported, by model output.
FIT_OUTPUTS: tuple[str, ...] = ("depth", "pitch", "pitch_rate")


def _perturbation_factors() -> dict[str, Factor]:
    """One factor per perturbable vehicle term (:func:`ufss.campaign.kinds.perturbation_factors`)."""
    return perturbation_factors("true vehicle's")


FACTORS: dict[str, Factor] = {
    "vehicle": Factor("vehicle", "text", "vehicle file or shipped name (the nominal vehicle)",
                      default="ufss"),
    "model": Factor("model", "text", "depth/pitch model file or shipped name: its structure, "
                    "noise, priors and batch (A and B from the vehicle)",
                    default="ufss_depth_vehicle"),
    "speed": Factor("speed", "number", "trim speed through the water", dimension="speed",
                    low=0.5, high=10.0, default=5.0 * KN),
    "depth": Factor("depth", "number", "trim depth", dimension="length", low=5.0,
                    high=1000.0, default=100.0 * FT),
    "parameters": Factor("parameters", "choice", "the entries identified",
                         choices=PARAMETER_SETS, default="A12,A13"),
    "start": Factor("start", "choice", "initial estimates: zero (Fig. 10) or the nominal "
                    "vehicle's", choices=("zero", "nominal"), default="zero"),
    "prior": Factor("prior", "choice", "the filter model's other entries: from the vehicle "
                    "flown (truth) or the nominal vehicle", choices=("truth", "nominal"),
                    default="truth"),
    "scheme": Factor("scheme", "choice", "batch-sequential U-D (the paper's) or "
                     "per-measurement EKF", choices=("batch", "per_measurement"),
                     default="batch"),
    "gate": Factor("gate", "bool", "residual gate on (Fig. 8)", default=True),
    "gate_sigma": Factor("gate_sigma", "number", "residual gate (sigmas)", low=1.0,
                         high=100.0, default=4.0),
    "duration": Factor("duration", "number", "length of the manoeuvre", dimension="time",
                       low=60.0, high=86400.0, default=1200.0),
    "amplitude": Factor("amplitude", "number", "square-wave elevator amplitude about trim",
                        dimension="angle", low=0.05 * DEG, high=20.0 * DEG, default=2.0 * DEG),
    "period": Factor("period", "number", "square-wave period", dimension="time", low=4.0,
                     high=600.0, default=60.0),
    **_perturbation_factors(),
}

FIGURES: tuple[Figure, ...] = (
    *(Figure(f"{p}_{what}", f"{p}: {text}") for p in PARAMETERS for what, text in (
        ("estimate", "final estimate (paper units: ft, deg, s); null when not identified"),
        ("sigma", "final standard deviation"),
        ("truth", "the vehicle flown's reduced linearization"),
        ("rel_error", "(estimate - truth) / |truth|"),
    )),
    Figure("converged_10pct", "every parameter within 10 % of truth at the end", "bool"),
    Figure("truth_inside_3sigma", "every truth inside +-3 sigma at the end", "bool"),
    Figure("converged_and_consistent", "converged_10pct and truth_inside_3sigma", "bool"),
    Figure("nees", "final parameter NEES e' P^-1 e (chi-square with n dof when consistent)"),
    Figure("nees_per_parameter", "NEES / number of parameters (1 when consistent)"),
    Figure("max_abs_rel_error", "largest |relative error| over the parameters"),
    Figure("convergence_s", "earliest time from which every parameter stays within 10 % "
           "and inside +-3 sigma (s); null: never"),
    Figure("rejected_fraction", "measurements rejected by the gate, of those used"),
    *(Figure(f"fit_{o}_pct", f"{o}: 10 s prediction fit on the held-out 20 % (%)")
      for o in FIT_OUTPUTS),
    Figure("filter_failure", "the filter's failure message; null when none", "text"),
)


def _perturbation(config: Mapping[str, Any]) -> dict[str, float]:
    """The perturbation a configuration sets (:func:`ufss.campaign.kinds.perturbation_of`)."""
    return perturbation_of(config)


def identify(config: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """One identification; the figures of :data:`FIGURES`, by name.

    Parameters
    ----------
    config
        One level per factor of :data:`FACTORS` (SI); missing factors take their default.
    seed
        Sensor-noise seed (0 <= seed < 2**64).

    Returns
    -------
    dict

    Raises
    ------
    UfssError
        A vehicle, model or perturbation that cannot run (the message names it).
    """
    from .. import data as data_files

    c = {k: config.get(k, f.default) for k, f in FACTORS.items()}
    model = str(data_files.resolve("models", str(c["model"])))
    try:
        r = _core.ident_vehicle(
            model, str(c["vehicle"]), float(c["speed"]), float(c["depth"]),
            str(c["parameters"]).split(","), perturb=list(_perturbation(c).items()) or None,
            start=str(c["start"]), prior=str(c["prior"]), duration_s=float(c["duration"]),
            amplitude_deg=math.degrees(float(c["amplitude"])), period_s=float(c["period"]),
            seed=int(seed), scheme=str(c["scheme"]), gate=bool(c["gate"]),
            gate_sigma=float(c["gate_sigma"]))
    except (_core.IdentInputError, _core.VehicleFileError) as exc:
        raise UfssError(str(exc)) from None
    return _figures(r)


def _figures(r: Mapping[str, Any]) -> dict[str, Any]:
    """The figures from the native result."""
    out: dict[str, Any] = {f.name: None for f in FIGURES}
    for i, p in enumerate(r["parameters"]):
        out[f"{p}_estimate"] = float(r["estimate"][i])
        out[f"{p}_sigma"] = float(r["sigma"][i])
        out[f"{p}_truth"] = float(r["truth"][i])
        out[f"{p}_rel_error"] = float(r["relative_error"][i])
    out["converged_10pct"] = bool(r["converged_10pct"])
    out["truth_inside_3sigma"] = bool(r["truth_inside_3sigma"])
    out["converged_and_consistent"] = out["converged_10pct"] and out["truth_inside_3sigma"]
    n = len(r["parameters"])
    out["nees"] = None if r["nees"] is None else float(r["nees"])
    out["nees_per_parameter"] = None if r["nees"] is None else float(r["nees"]) / n
    out["max_abs_rel_error"] = max(abs(float(e)) for e in r["relative_error"])
    out["convergence_s"] = None if r["convergence_s"] is None else float(r["convergence_s"])
    out["rejected_fraction"] = float(r["rejected_fraction"])
    for o, fit in zip(r["outputs"], r["fit_percent"]):
        if o in FIT_OUTPUTS:
            out[f"fit_{o}_pct"] = None if fit is None else float(fit)
    fail = r["failure"]
    out["filter_failure"] = None if fail is None else f"t = {fail[0]:g} s: {fail[1]}"
    return out


def replay_args(config: Mapping[str, Any], seed: int) -> list[str]:
    """``ufss identify-vehicle ...`` reproducing :func:`identify` (config, seed) bit for bit:
    every number in SI with shortest round-trip digits."""
    c = {k: config.get(k, f.default) for k, f in FACTORS.items()}

    def si(v: Any, dim: str) -> str:
        return f"{float(v)!r}{si_unit(dim)}"

    args = ["ufss", "identify-vehicle", "--vehicle", str(c["vehicle"]), "--model",
            str(c["model"]), "--speed", si(c["speed"], "speed"), "--depth",
            si(c["depth"], "length"), "--parameters", str(c["parameters"]), "--start",
            str(c["start"]), "--prior", str(c["prior"]), "--scheme", str(c["scheme"])]
    args += (["--gate-sigma", repr(float(c["gate_sigma"]))] if c["gate"] else ["--no-gate"])
    args += ["--duration", si(c["duration"], "time"), "--amplitude",
             si(c["amplitude"], "angle"), "--period", si(c["period"], "time")]
    p = _perturbation(c)
    if p:
        args += ["--perturb", perturbation_text(p)]
    return args + ["--seed", str(int(seed))]


class IdentifyKind:
    """The ``identify`` run kind (see the module docstring)."""

    name = "identify"
    factors: Mapping[str, Factor] = FACTORS
    figures: Sequence[Figure] = FIGURES

    def execute(self, config: Mapping[str, Any], seed: int) -> dict[str, Any]:
        """One identification (:func:`identify`)."""
        return identify(config, seed)

    def replay(self, config: Mapping[str, Any], seed: int) -> list[str]:
        """The ``ufss identify-vehicle`` command (:func:`replay_args`)."""
        return replay_args(config, seed)

    def check(self, configs: Sequence[Mapping[str, Any]]) -> None:
        """Before anything runs: every model resolves, every vehicle loads and takes its
        perturbation (the perturbed vehicle passes the vehicle file's checks).

        Raises
        ------
        UfssError
            Naming the factor and the configuration.
        """
        from .. import data as data_files
        from ..vehicle import Vehicle

        seen: set[tuple[Any, ...]] = set()
        for i, config in enumerate(configs):
            c = {k: config.get(k, f.default) for k, f in FACTORS.items()}
            p = _perturbation(c)
            key = (c["vehicle"], c["model"], tuple(p.items()))
            if key in seen:
                continue
            seen.add(key)
            try:
                data_files.resolve("models", str(c["model"]))
            except UfssError as exc:
                raise UfssError(f"factors.model: {exc}") from None
            try:
                Vehicle.load(str(c["vehicle"]), perturb=p)
            except UfssError as exc:
                raise UfssError(f"factors (configuration {i}): {exc}") from None


#: The registered kind.
KIND = register(IdentifyKind())


def replay_text(config: Mapping[str, Any], seed: int) -> str:
    """The replay as one shell-quoted line."""
    return shlex.join(replay_args(config, seed))
