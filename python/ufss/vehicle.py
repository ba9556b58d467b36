"""Vehicle simulation: load a vehicle, trim, linearize, run open loop and standard manoeuvres.

The numerics are in Rust (``ufss_sim::vehicle``); this module converts units, names things
and shapes the results. SI inside (m, s, rad, kg, N); :func:`ufss.units.parse_quantity`
(re-exported here) reads the paper's units (``5kn``, ``100ft``) at the edge.

Examples
--------
>>> import ufss
>>> v = ufss.Vehicle.load("ufss")
>>> trim = v.trim(speed=ufss.vehicle.parse_quantity("5kn", "speed"), depth=30.48)
>>> res = ufss.simulate(v, {"t": [0, 10], "rudder": [0.0, 0.1]}, duration=60.0,
...                     speed=2.572, depth=30.48)
>>> res.to_pandas()["yaw"].iloc[-1]  # doctest: +SKIP
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .errors import UfssError
from .units import FT, KN, parse_quantity

__all__ = [
    "Vehicle",
    "Trim",
    "LinearModel",
    "SimulationResult",
    "simulate",
    "parse_quantity",
    "STATE_NAMES",
    "INPUT_NAMES",
    "PERTURBATION_TERMS",
    "perturbation",
    "perturbation_text",
]

#: State names of the 12-state model, in order.
STATE_NAMES: tuple[str, ...] = (
    "north", "east", "depth", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r",
)
#: Input names of the 12-state linear model.
INPUT_NAMES: tuple[str, ...] = (
    "upper_rudder", "lower_rudder", "port_elevator", "starboard_elevator", "rpm",
)
STATE_UNITS: tuple[str, ...] = (
    "m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s",
)

#: The perturbable vehicle terms, name -> (dimension of an offset, ``None`` for a scale
#: factor; help): the Rust table ``ufss_sim::vehicle::perturb::TERMS``, read once.
PERTURBATION_TERMS: dict[str, tuple[str | None, str]] = {
    n: (dim, text) for n, dim, text in _core.perturbation_terms()
}
_PERTURBATION_UNIT = {"mass": "kg", "force": "N"}


def perturbation(spec: str | Mapping[str, float | str] | None) -> dict[str, float]:
    """Read a vehicle perturbation: scale factors on named hydrodynamic terms, mass and
    buoyancy offsets (``docs/vehicle-models.md``, "Perturbations").

    Parameters
    ----------
    spec
        ``"damping.linear[4]=1.1,elevators.deflection_effectiveness=0.9,mass=5kg,buoyancy=-2lbf"``
        or the same as a mapping (``{"damping.linear[4]": 1.1, "mass": "5kg"}``). A scale is a
        bare number > 0 (1: unchanged); an offset carries its unit (``kg``, ``lb`` for
        ``mass``; ``N``, ``lbf`` for ``buoyancy``), or is a number in SI in a mapping. Names:
        :data:`PERTURBATION_TERMS`. ``None`` or empty: no perturbation.

    Returns
    -------
    dict
        Term -> value (SI), in the table's order.

    Raises
    ------
    UfssError
        One line naming the term and what is allowed.
    """
    if spec is None:
        return {}
    items: list[tuple[str, float | str]]
    if isinstance(spec, str):
        items = []
        for part in (p.strip() for p in spec.split(",")):
            if not part:
                continue
            key, eq, text = part.partition("=")
            if not eq or not key.strip() or not text.strip():
                raise UfssError(f'perturbation: "{part}" is not TERM=VALUE; e.g. '
                                "damping.linear[4]=1.1,mass=5kg")
            items.append((key.strip(), text.strip()))
    elif isinstance(spec, Mapping):
        items = [(str(k), v) for k, v in spec.items()]
    else:
        raise UfssError(f"perturbation {spec!r}: give a mapping term -> value or "
                        '"TERM=VALUE,..." text')
    out: dict[str, float] = {}
    for key, value in items:
        if key not in PERTURBATION_TERMS:
            raise UfssError(f"perturbation: unknown term {key!r}; allowed: "
                            f"{', '.join(PERTURBATION_TERMS)}")
        if key in out:
            raise UfssError(f"perturbation: {key!r} is given twice; give each term once")
        out[key] = _perturbation_value(key, value)
    return {k: out[k] for k in PERTURBATION_TERMS if k in out}


def _perturbation_value(key: str, value: float | str) -> float:
    """One term's value in SI: a scale factor > 0, or an offset with its unit."""
    dim = PERTURBATION_TERMS[key][0]
    if dim is not None:
        try:
            return parse_quantity(value, dim, _PERTURBATION_UNIT.get(dim))
        except UfssError as exc:
            raise UfssError(f"perturbation: {key}: {exc}") from None
    if isinstance(value, bool):
        raise UfssError(f"perturbation: {key}: {value!r} is not a scale factor")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise UfssError(f"perturbation: {key}: {value!r} is not a scale factor; a scale is a "
                        "bare number > 0, e.g. 1.1") from None
    if not (np.isfinite(v) and v > 0):
        raise UfssError(f"perturbation: {key}: scale {value!r} is not allowed; a scale factor "
                        "is finite and > 0 (1: unchanged)")
    return v


def perturbation_text(p: Mapping[str, float]) -> str:
    """``TERM=VALUE,...`` that :func:`perturbation` reads back to exactly ``p`` (SI values,
    shortest round-trip digits, offsets with their SI unit); empty for no perturbation."""
    parts = []
    for k, v in p.items():
        dim = PERTURBATION_TERMS[k][0]
        parts.append(f"{k}={float(v)!r}{_PERTURBATION_UNIT[dim] if dim else ''}")
    return ",".join(parts)


@dataclass(frozen=True)
class Trim:
    """A level-flight equilibrium.

    Attributes
    ----------
    x : ndarray, shape (12,)
        State (see :data:`STATE_NAMES`), SI.
    fins : ndarray, shape (4,)
        Fin deflections (rad): upper rudder, lower rudder, port, starboard elevator.
    rpm : float
        Shaft speed (rpm).
    rudder, elevator, alpha : float
        Rudder, elevator and angle of attack (rad).
    speed : float
        Through-water speed (m/s).
    residual : float
        Largest state derivative at the trim (SI), at most 1e-9.
    """

    x: NDArray[np.float64]
    fins: NDArray[np.float64]
    rpm: float
    rudder: float
    elevator: float
    alpha: float
    speed: float
    residual: float
    iterations: int

    @classmethod
    def _from(cls, d: Mapping[str, Any]) -> "Trim":
        return cls(
            x=np.asarray(d["x"]), fins=np.asarray(d["fins"]), rpm=float(d["rpm"]),
            rudder=float(d["rudder"]), elevator=float(d["elevator"]), alpha=float(d["alpha"]),
            speed=float(d["speed"]), residual=float(d["residual"]),
            iterations=int(d["iterations"]),
        )

    def as_dict(self) -> dict[str, Any]:
        """The trim in SI and in the paper's units, JSON-ready."""
        return {
            "speed_m_s": self.speed,
            "speed_kn": self.speed / KN,
            "depth_m": float(self.x[2]),
            "depth_ft": float(self.x[2] / FT),
            "rpm": self.rpm,
            "pitch_deg": float(np.degrees(self.x[4])),
            "roll_deg": float(np.degrees(self.x[3])),
            "alpha_deg": float(np.degrees(self.alpha)),
            "elevator_deg": float(np.degrees(self.elevator)),
            "rudder_deg": float(np.degrees(self.rudder)),
            "u_m_s": float(self.x[6]),
            "v_m_s": float(self.x[7]),
            "w_m_s": float(self.x[8]),
            "fins_deg": [float(v) for v in np.degrees(self.fins)],
            "residual": self.residual,
            "iterations": self.iterations,
        }


@dataclass(frozen=True)
class LinearModel:
    """``x_dot = A x + B u`` about a trim (SI; inputs in rad and rpm).

    Attributes
    ----------
    A : ndarray, shape (12, 12)
    B : ndarray, shape (12, 5)
    trim : Trim
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    trim: Trim
    states: tuple[str, ...] = STATE_NAMES
    inputs: tuple[str, ...] = INPUT_NAMES

    def depth_plane(self) -> tuple[NDArray[np.float64], NDArray[np.float64], tuple[str, ...]]:
        """States (w, q, depth, pitch), input elevator (both elevators).

        Returns
        -------
        A, B, names
            ``A`` (4, 4), ``B`` (4,), state names.
        """
        idx = [8, 10, 2, 4]
        return self.A[np.ix_(idx, idx)], self.B[idx, 2] + self.B[idx, 3], ("w", "q", "depth", "pitch")

    def heading_plane(self) -> tuple[NDArray[np.float64], NDArray[np.float64], tuple[str, ...]]:
        """States (v, p, r, roll, yaw), input rudder (both rudders).

        Returns
        -------
        A, B, names
            ``A`` (5, 5), ``B`` (5,), state names.
        """
        idx = [7, 9, 11, 3, 5]
        return self.A[np.ix_(idx, idx)], self.B[idx, 0] + self.B[idx, 1], ("v", "p", "r", "roll", "yaw")


@dataclass(frozen=True)
class SimulationResult:
    """Time response in the style of python-control's ``TimeResponseData``.

    Attributes
    ----------
    time : ndarray, shape (N,)
        Time (s).
    signals : dict of str to ndarray
        Named signals, each shape (N,).
    units : dict of str to str
        Unit of each signal.
    states : ndarray, shape (12, N)
        The 12 states (python-control layout: signals by rows).
    trim : Trim or None
        The initial trim, when the run started from one.
    sensors : dict
        Sensor channels (when requested): name -> ``{"t", "v", "unit"}``; ``v`` is NaN for a
        dropout, and carries noise, bias, wild points and 12-bit quantization.
    fixes : dict
        Position fixes (when requested): receiver (``omega``, ``gps``) -> ``{"t", "north",
        "east"}`` (m, local NED).
    """

    time: NDArray[np.float64]
    signals: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    trim: Trim | None = None
    numbers: dict[str, tuple[float, str]] = field(default_factory=dict)
    sensors: dict[str, dict[str, Any]] = field(default_factory=dict)
    fixes: dict[str, dict[str, NDArray[np.float64]]] = field(default_factory=dict)

    @property
    def t(self) -> NDArray[np.float64]:
        """Alias of :attr:`time` (python-control)."""
        return self.time

    @property
    def states(self) -> NDArray[np.float64]:
        return np.vstack([self.signals[n] for n in STATE_NAMES])

    @property
    def outputs(self) -> NDArray[np.float64]:
        """All signals, rows in :attr:`signal_labels` order."""
        return np.vstack(list(self.signals.values()))

    @property
    def signal_labels(self) -> list[str]:
        return list(self.signals)

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.signals[name]

    def to_pandas(self) -> "Any":
        """The signals as a :class:`pandas.DataFrame` indexed by time (s); units in
        ``df.attrs["units"]``."""
        import pandas as pd

        df = pd.DataFrame(self.signals, index=pd.Index(self.time, name="time"))
        df.attrs["units"] = dict(self.units)
        return df


def _result(d: Mapping[str, Any], numbers: dict[str, tuple[float, str]] | None = None) -> SimulationResult:
    data = np.asarray(d["data"])
    names = list(d["names"])
    sig = {n: data[:, i].copy() for i, n in enumerate(names)}
    trim = Trim._from(d["trim"]) if d.get("trim") is not None else None
    sensors = {k: {"t": np.asarray(v["t"]), "v": np.asarray(v["v"]), "unit": str(v["unit"])}
               for k, v in (d.get("sensors") or {}).items()}
    fixes = {k: {kk: np.asarray(vv) for kk, vv in v.items()} for k, v in (d.get("fixes") or {}).items()}
    return SimulationResult(
        time=np.asarray(d["t"]), signals=sig, units=dict(zip(names, d["units"])), trim=trim,
        numbers=numbers or {}, sensors=sensors, fixes=fixes,
    )


class Vehicle:
    """A validated vehicle model (``vehicles/*.toml``).

    Use :meth:`load`; the file's keys, ranges and provenance are documented in
    ``docs/vehicle-ufss.md`` and ``docs/vehicle-models.md``.
    """

    def __init__(self, model: "_core.VehicleModel", spec: str | None = None,
                 perturb: Mapping[str, float] | None = None) -> None:
        self._m = model
        self._spec = spec
        self._perturb = dict(perturb or {})

    def __reduce__(self) -> tuple[Any, tuple[str, dict[str, float]]]:
        # Pickled by the name or path it was loaded from and its perturbation (for process
        # pools and Dask).
        if self._spec is None:
            raise TypeError("a Vehicle not made by Vehicle.load cannot be pickled")
        return (Vehicle.load, (self._spec, self._perturb))

    @classmethod
    def load(cls, name_or_path: str,
             perturb: str | Mapping[str, float | str] | None = None) -> "Vehicle":
        """Load a vehicle from a TOML file, or by shipped name (``"ufss"``, ``"remus100"``,
        ``"npsauv"``: :func:`ufss.data.names` ``("vehicles")``) when no such file exists.

        Parameters
        ----------
        name_or_path
            File or shipped name.
        perturb
            A perturbation (:func:`perturbation`): scale factors on named terms, mass and
            buoyancy offsets; ``None``: the vehicle as its file says.

        Raises
        ------
        UfssError
            Naming the file, the key and the allowed range when the file is refused, or the
            term when the perturbation is (the perturbed vehicle is checked again as a file).
        """
        p = perturbation(perturb)
        try:
            m = _core.VehicleModel.load(str(name_or_path))
            if p:
                m = m.perturbed(list(p.items()))
            return cls(m, str(name_or_path), p)
        except _core.VehicleFileError as exc:
            raise UfssError(str(exc)) from None

    @property
    def perturbation(self) -> dict[str, float]:
        """The perturbation applied (term -> SI value; empty: none)."""
        return dict(self._perturb)

    @property
    def name(self) -> str:
        return self._m.name

    @property
    def source(self) -> str:
        return self._m.source

    def summary(self) -> dict[str, Any]:
        """Main particulars (SI)."""
        return dict(self._m.summary())

    def __repr__(self) -> str:
        return f"Vehicle({self.name!r}, source={self.source!r})"

    def trim(self, speed: float, depth: float, heading: float = 0.0,
             ocean: Mapping[str, Any] | None = None) -> Trim:
        """Trim for straight level flight.

        Parameters
        ----------
        speed
            Through-water speed (m/s).
        depth
            Depth (m).
        heading
            Heading (rad).
        ocean
            Ocean settings (see :func:`simulate`); default: the standard profile, no current.

        Returns
        -------
        Trim

        Raises
        ------
        UfssError
            If no trim exists within the fin and rpm limits.
        """
        try:
            return Trim._from(self._m.trim(float(speed), float(depth), float(heading), _ocean(ocean)))
        except ValueError as exc:
            raise UfssError(f"{self.name}: {exc}") from None

    def linearize(self, speed: float, depth: float, heading: float = 0.0,
                  ocean: Mapping[str, Any] | None = None) -> LinearModel:
        """Trim, then linearize the 12-state model by central differences.

        Returns
        -------
        LinearModel
            ``A`` (12, 12) and ``B`` (12, 5) with the trim.
        """
        try:
            d = self._m.linearize(float(speed), float(depth), float(heading), _ocean(ocean))
        except ValueError as exc:
            raise UfssError(f"{self.name}: {exc}") from None
        return LinearModel(A=np.asarray(d["A"]), B=np.asarray(d["B"]), trim=Trim._from(d["trim"]))

    def depth_model(self, speed: float, depth: float, amplitude_deg: float = 2.0,
                    period_s: float = 60.0, duration_s: float = 600.0, step: float = 0.1,
                    ocean: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The seed paper's 5-state depth/pitch model (eq. (1)) fitted to the 6-DOF response.

        States ``(x1, pitch_rate, pitch, depth_rate, depth)`` in deg, ft, s; input elevator
        (deg, up positive); non-zero A11 A12 A13 A21 A32 A41 A42 A43 A44 A54 and B11.
        Identified by output error from a square-wave elevator of ``amplitude_deg`` and
        ``period_s`` flown for ``duration_s`` (docs/vehicle-ufss.md, section 10).

        Returns
        -------
        dict
            ``A`` (5, 5), ``B`` (5, 1), ``fit_percent`` (depth, pitch, pitch rate), names,
            units and the ``trim``.
        """
        try:
            d = dict(self._m.depth_model(float(speed), float(depth), float(amplitude_deg),
                                         float(period_s), float(duration_s), float(step),
                                         _ocean(ocean)))
        except ValueError as exc:
            raise UfssError(f"{self.name}: {exc}") from None
        d["trim"] = Trim._from(d["trim"])
        return d

    def reduced_depth_model(self, speed: float, depth: float, heading: float = 0.0,
                            ocean: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The seed paper's 5-state depth/pitch model as the exact reduction of the linearized
        depth plane at the level trim (docs/identifier.md, "Vehicle-derived model": the
        structure of ``models/ufss_depth_vehicle.toml``, with B21 and B41).

        Returns
        -------
        dict
            ``A`` (5, 5), ``B`` (5, 1) in deg, ft, s, names, units and the ``trim``.
        """
        try:
            d = dict(self._m.reduced_depth_model(float(speed), float(depth), float(heading),
                                                 _ocean(ocean)))
        except ValueError as exc:
            raise UfssError(f"{self.name}: {exc}") from None
        d["trim"] = Trim._from(d["trim"])
        return d

    def maneuver(self, kind: str, speed: float, depth: float, amplitude: float = np.radians(15.0),
                 rpm: float | None = None, duration: float | None = None, step: float = 0.1,
                 depth_hold: bool = True,
                 ocean: Mapping[str, Any] | None = None) -> SimulationResult:
        """Run a standard manoeuvre from trim.

        Parameters
        ----------
        kind
            ``"turning-circle"``, ``"zigzag"``, ``"pitch-step"`` or ``"speed-run"``.
        amplitude
            Fin amplitude (rad): rudder for turning circle and zigzag, elevator for pitch step.
        rpm
            Target shaft speed for ``speed-run`` (required) or a fixed rpm for the others.
        depth_hold
            Hold depth with the paper's Phase I depth/pitch law (turning circle, zigzag, speed
            run; the speed run also holds heading). ``False``: elevator fixed at trim.

        Returns
        -------
        SimulationResult
            With the key numbers in ``numbers`` (name -> (value, unit)).
        """
        try:
            d = self._m.maneuver(kind, float(speed), float(depth), float(amplitude),
                                 None if rpm is None else float(rpm),
                                 None if duration is None else float(duration), float(step),
                                 bool(depth_hold), _ocean(ocean))
        except (ValueError, RuntimeError) as exc:
            raise UfssError(f"{self.name} {kind}: {exc}") from None
        nums = {k: (float(v["value"]), str(v["unit"])) for k, v in d["numbers"].items()}
        return _result({**d, "trim": None}, nums)


def _ocean(o: Mapping[str, Any] | None) -> dict[str, Any] | None:
    if o is None:
        return None
    if not isinstance(o, Mapping):
        raise UfssError("ocean must be a mapping (dict)")
    return {k: (float(v) if np.ndim(v) == 0 else list(np.asarray(v, float).tolist()))
            for k, v in o.items()}


_CONTROL_KEYS = ("upper_rudder", "lower_rudder", "port_elevator", "starboard_elevator",
                 "rpm", "ballast", "trim")


def simulate(vehicle: Vehicle, controls: Mapping[str, ArrayLike] | None = None,
             duration: float = 60.0, *, step: float = 0.1, record_every: int = 1,
             initial: str = "trim", speed: float = 5.0 * KN, depth: float = 100.0 * FT,
             heading: float = 0.0, x0: ArrayLike | None = None,
             ocean: Mapping[str, Any] | None = None,
             sensors: bool | Mapping[str, Any] | None = None, seed: int = 0) -> SimulationResult:
    """Open-loop simulation of the full nonlinear vehicle with actuators.

    Parameters
    ----------
    vehicle
        From :meth:`Vehicle.load`.
    controls
        Commands held from the times in ``"t"`` (zero-order hold): any of
        ``rudder``, ``elevator``, ``roll`` (rad, mixed onto the four fins), the single fins
        ``upper_rudder``, ``lower_rudder``, ``port_elevator``, ``starboard_elevator`` (rad,
        added to the mixed value), ``rpm``, ``ballast`` (kg of water), ``trim`` (m). Fins and
        rpm not given hold their initial (trim) values; ``rudder``/``elevator`` are
        deflections *about the trim*. ``None``: hold the trim.
    duration
        Simulated time (s).
    step
        Integration step (s); 0.2 s gives 1e-6 relative accuracy over an hour for the UFSS.
    record_every
        Record every n-th step.
    initial
        ``"trim"`` (at ``speed``, ``depth``, ``heading``), ``"surface"`` (floating at rest) or
        ``"state"`` (``x0``, 12 values, actuators neutral).
    ocean
        ``density`` (uniform ocean), ``current_ned`` (3, m/s), ``current_profile_depth_m`` and
        ``current_profile_ne`` ((n, 2), m/s), ``tidal_amplitude_ne``, ``tidal_period_s``,
        ``profile_depth_m``, ``profile_temperature_c``, ``profile_salinity_psu``. Default:
        the standard sea-water profile (18 degC surface, 35 psu), or a uniform ocean at the
        vehicle file's reference density when that is not sea water (NPS AUV II: 1000).
    sensors
        ``True`` for the UFSS suite (speed log, compass, depth gauge, pitch, roll, three rate
        gyros through a 12-bit A/D at 1 Hz; OMEGA), or a dict overriding it: ``omega`` and
        ``gps`` (bool) and per channel ``{"rate_hz", "noise_sd", "bias", "range", "bits",
        "dropout_prob", "wild_prob", "wild_size"}`` (SI).
    seed
        Seed of the run's random generator (sensors only); same seed, same samples.

    Returns
    -------
    SimulationResult
        Signals with units, ``to_pandas()``.

    Raises
    ------
    UfssError
        On bad arguments (named) or when no trim exists.
    """
    controls = dict(controls or {})
    allowed = {"t", "rudder", "elevator", "roll", *_CONTROL_KEYS}
    unknown = sorted(set(controls) - allowed)
    if unknown:
        raise UfssError(f"controls: unknown key(s) {unknown}; allowed: {sorted(allowed)}")
    keys = [k for k in controls if k != "t"]
    if keys and "t" not in controls:
        raise UfssError("controls: give the command times as 't' (s)")
    t = np.atleast_1d(np.asarray(controls.get("t", []), dtype=float))
    n = t.size
    cols = {}
    for k in keys:
        v = np.atleast_1d(np.asarray(controls[k], dtype=float))
        if v.size == 1 and n > 1:
            v = np.full(n, float(v[0]))
        if v.shape != (n,):
            raise UfssError(f"controls[{k!r}]: expected {n} values (one per time), got shape {v.shape}")
        if not np.isfinite(v).all():
            raise UfssError(f"controls[{k!r}]: values must be finite")
        cols[k] = v
    if not np.isfinite(t).all():
        raise UfssError("controls['t']: times must be finite")
    if "rpm" in cols:
        top = float(vehicle.summary()["max_rpm"])
        bad = np.flatnonzero((cols["rpm"] < 0.0) | (cols["rpm"] > top))
        if bad.size:
            raise UfssError(f"controls['rpm']: {cols['rpm'][bad[0]]:g} rpm at t = {t[bad[0]]:g} s; "
                            f"{vehicle.name}'s motor runs 0 to {top:g} rpm")
    rows = np.full((n, 7), np.nan)
    mixed = any(k in cols for k in ("rudder", "elevator", "roll"))
    single = any(k in cols for k in _CONTROL_KEYS[:4])
    if mixed or single:
        # Deflections are about the trim: add the trim fin angles.
        base = np.zeros(4)
        if initial == "trim":
            base = vehicle.trim(speed, depth, heading, ocean).fins
        dr, de, da = (cols.get(k, np.zeros(n)) for k in ("rudder", "elevator", "roll"))
        fins = _core.mix_fins(dr, de, da) + base
        for j, k in enumerate(_CONTROL_KEYS[:4]):
            if k in cols:
                fins[:, j] += cols[k]
        rows[:, :4] = fins
        limits = np.asarray(vehicle.summary()["fin_limits_rad"], dtype=float)
        over = ~(np.abs(fins) <= limits + 1e-12)
        if over.any():
            i, j = np.argwhere(over)[0]
            raise UfssError(f"controls: {_CONTROL_KEYS[j]} {np.degrees(fins[i, j]):.3f} deg at "
                            f"t = {t[i]:g} s is beyond {vehicle.name}'s fin limit of "
                            f"{np.degrees(limits[j]):.3f} deg")
    for j, k in enumerate(_CONTROL_KEYS[4:], start=4):
        if k in cols:
            rows[:, j] = cols[k]
    try:
        sens = None if not sensors else ({} if sensors is True else dict(sensors))
        d = vehicle._m.simulate(t, rows, float(duration), float(step), int(record_every), initial,
                                float(speed), float(depth), float(heading),
                                None if x0 is None else np.asarray(x0, float), _ocean(ocean),
                                sens, int(seed))
    except ValueError as exc:
        raise UfssError(f"simulate {vehicle.name}: {exc}") from None
    return _result(d)
