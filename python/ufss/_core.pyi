"""Type stubs of the native module ``ufss._core`` (Rust, PyO3).

Each section belongs to one area of the bindings (``crates/ufss-py/src/<area>.rs``).
"""

from typing import Any, Callable, final

import numpy as np
from numpy.typing import ArrayLike, NDArray
from typing_extensions import Self, disjoint_base

__all__ = [
    "KalmanFilter", "CovarianceError", "MAX_STATES", "wordlength_ill_conditioned",
    "wordlength_long_run", "ident_identify", "ident_model_info", "ident_fig10", "ident_simulate",
    "ident_study", "ident_vehicle",
    "IdentInputError", "VehicleModel", "VehicleFileError", "check_mission", "check_scenario",
    "CONTROLLER_FILE_KEYS",
    "MissionFileError", "run_mission", "SIL_CONTROLLERS", "SIL_LOOPS", "SIL_WORDS", "mix_fins", "perturbation_terms", "RICCATI_MAX_STATES",
    "RICCATI_MAX_INPUTS", "RiccatiError", "riccati", "ScheduleError", "controller_design",
    "GainSchedule",
]

#: An array in the filter's word: float64 for an ``f64`` filter, float32 for an ``f32`` one.
_Word = NDArray[np.float64] | NDArray[np.float32]

# --- U-D library (crates/ufss-py/src/ud.rs) -------------------------------------------------

MAX_STATES: int

class CovarianceError(ArithmeticError):
    """The covariance lost positive definiteness (innovation variance h P h' + r <= 0)."""

@disjoint_base
class KalmanFilter:
    """Kalman filter of 1..MAX_STATES states, word ``dtype``, covariance ``kind``.

    ``kind`` is ``"ud"`` (U-D factors), ``"conventional"`` (P - K h P) or ``"joseph"``.
    Use the subclasses in :mod:`ufss.ud`.
    """

    def __new__(cls, kind: str, x: ArrayLike, P: ArrayLike, dtype: str = "f64") -> Self: ...
    @property
    def n_states(self) -> int: ...
    @property
    def dtype(self) -> str: ...
    @property
    def kind(self) -> str: ...
    @property
    def x(self) -> _Word:
        """State estimate, (n,) (a copy, in the filter's word)."""
    @property
    def P(self) -> _Word:
        """Covariance, (n, n) (rebuilt from the factors for U-D; in the filter's word)."""
    @property
    def U(self) -> _Word:
        """Unit upper-triangular factor, (n, n); AttributeError for covariance filters."""
    @property
    def D(self) -> _Word:
        """Diagonal factor, (n,); AttributeError for covariance filters."""
    def variance_along(self, v: ArrayLike) -> float:
        """v' P v; from the factors for U-D (sum_i D_i (U' v)_i^2)."""
    def predict(self, Phi: ArrayLike, G: ArrayLike, q: ArrayLike) -> None:
        """Time update x' = Phi x + G w.

        Phi (n, n); G (n, r), r <= n, or (n,); q (r,) variances or (r, r) covariance.
        Thornton's MWGS on the factors for U-D (Bierman 1977, p. 127). ValueError on bad input
        (the filter is unchanged).
        """
    def update(
        self, z: ArrayLike, h: ArrayLike, r: ArrayLike, gate: float | None = None
    ) -> tuple[Any, Any, Any]:
        """Measurement update as sequential scalars, returning (accepted, y, S).

        Scalar: z float, h (n,), r float -> (bool, float, float). Vector: z (m,), h (m, n),
        r (m,) variances or (m, m) covariance (whitened first) -> three (m,) arrays (bool, and
        y, S in the filter's word). A
        measurement with y^2 > gate^2 S is rejected and changes nothing. ValueError on bad
        input; CovarianceError when a covariance filter's S <= 0 (unchanged either way).
        """
    def markov(self, indices: list[int], tau: ArrayLike, sigma: ArrayLike, dt: float) -> None:
        """p' = m p + w, m = exp(-dt/tau), var(w) = sigma^2 (1 - m^2), for each index."""
    def run(
        self,
        Phi: ArrayLike,
        G: ArrayLike,
        q: ArrayLike,
        z: ArrayLike,
        H: ArrayLike,
        r: ArrayLike,
        gate: float | None = None,
        valid: ArrayLike | None = None,
        store_P: bool = False,
    ) -> dict[str, NDArray[Any]]:
        """Whole sequence in one call (predict then update each step), GIL released.

        Phi, G, q, H, r: one value for all steps or one per step (leading steps axis);
        z (steps, m); valid (steps, m) mask. Returns x, P_diag (steps, n), y, S, accepted
        (steps, m) and P (steps, n, n) when store_P, in the filter's word (accepted bool).
        """
    def _set_ud(self, x: ArrayLike, U: ArrayLike, D: ArrayLike) -> None: ...

# --- Numerical studies (crates/ufss-py/src/studies.rs) -------------------------------------

def wordlength_ill_conditioned(k_max64: int = 50, k_max32: int = 24) -> dict[str, list[Any]]:
    """The ill-conditioned sweep, d = 2^-1 .. 2^-k_max (each word): equal-length columns."""
def wordlength_long_run(
    steps: int = 1_000_000,
    check_every: int = 10_000,
    seed: int = 0,
    amplitude_deg: float = 2.0,
    half_period_s: int = 30,
    q_scale: float = 1.0,
    r_scale: float = 1.0,
    parameter_tau_s: float | None = None,
) -> tuple[dict[str, list[Any]], list[dict[str, Any]], float]:
    """The long run of the parameter-augmented depth/pitch model: (checkpoint columns,
    summary rows, final condition number of the reference covariance)."""

# --- Identifier (crates/ufss-py/src/ident.rs) -----------------------------------------------

class IdentInputError(Exception):
    """A model file, log or option the identifier cannot use (names file/line/column/key)."""

def ident_identify(
    model_path: str,
    data: str | dict[str, ArrayLike],
    options: dict[str, Any] | None = None,
    history_csv: str | None = None,
) -> dict[str, Any]: ...
def ident_model_info(model_path: str) -> dict[str, Any]: ...
def ident_fig10(
    model_path: str,
    parameters: list[str],
    duration_s: float = 600.0,
    seed: int = 10,
    amplitude: float = 2.0,
    period_s: float = 60.0,
    quantize: bool = True,
) -> dict[str, Any]: ...
def ident_simulate(
    model_path: str,
    duration_s: float = 600.0,
    seed: int = 0,
    excitation: str = "square",
    amplitude: float = 2.0,
    period_s: float = 60.0,
    f_min_hz: float = 0.005,
    f_max_hz: float = 0.1,
    quantize: bool = True,
    wild_output: str | None = None,
    wild_fraction: float = 0.02,
    wild_sigma: float = 20.0,
    csv_path: str | None = None,
) -> dict[str, Any]: ...
def ident_study(
    model_path: str,
    kind: str,
    parameters: list[str],
    seeds: int = 1,
    duration_s: float = 600.0,
    seed0: int = 0,
    fraction: float = 0.02,
    sigma_multiple: float = 20.0,
    quantize: bool = False,
    tau_s: float | None = None,
    output: str = "depth",
    fine_steps: int | None = None,
) -> dict[str, Any]: ...

def ident_vehicle(
    model_path: str,
    vehicle: str,
    speed_m_s: float,
    depth_m: float,
    parameters: list[str],
    perturb: list[tuple[str, float]] | None = None,
    start: str = "zero",
    prior: str = "truth",
    duration_s: float = 1200.0,
    amplitude_deg: float = 2.0,
    period_s: float = 60.0,
    seed: int = 0,
    scheme: str = "batch",
    gate: bool = True,
    gate_sigma: float | None = None,
    step_s: float = 0.05,
) -> dict[str, Any]:
    """One identification from the (perturbed) 6-DOF vehicle against the reduced linearization
    of the vehicle flown (GIL released): parameters, estimate, sigma, truth, nominal,
    relative_error, error_sigmas, nees, converged_10pct, truth_inside_3sigma, convergence_s,
    rejected_fraction, outputs, fit_percent, failure. Raises IdentInputError or
    VehicleFileError."""

# --- Vehicle simulation (crates/ufss-py/src/vehicle.rs) -------------------------------------

class VehicleFileError(ValueError):
    """A vehicle file was refused: the message names the file, the key and the allowed range."""

@final
class VehicleModel:
    """A loaded, validated vehicle (wrapped by :class:`ufss.vehicle.Vehicle`)."""

    @staticmethod
    def load(name_or_path: str) -> "VehicleModel": ...
    def perturbed(self, pairs: list[tuple[str, float]]) -> "VehicleModel":
        """This vehicle with the perturbation (term, value SI) pairs applied and checked again;
        raises VehicleFileError naming the term or the perturbed key."""
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    def summary(self) -> dict[str, Any]: ...
    def trim(self, speed: float, depth: float, heading: float = 0.0,
             ocean: dict[str, Any] | None = None) -> dict[str, Any]: ...
    def linearize(self, speed: float, depth: float, heading: float = 0.0,
                  ocean: dict[str, Any] | None = None) -> dict[str, Any]: ...
    def simulate(self, times: ArrayLike, rows: ArrayLike, duration: float, step: float,
                 record_every: int, initial: str, speed: float, depth: float, heading: float,
                 x0: ArrayLike | None = None, ocean: dict[str, Any] | None = None,
                 sensors: dict[str, Any] | None = None, seed: int = 0) -> dict[str, Any]: ...
    def maneuver(self, kind: str, speed: float, depth: float, amplitude: float,
                 rpm: float | None = None, duration: float | None = None, step: float = 0.1,
                 depth_hold: bool = True, ocean: dict[str, Any] | None = None) -> dict[str, Any]: ...
    def depth_model(self, speed: float, depth: float, amplitude_deg: float = 2.0,
                    period_s: float = 60.0, duration_s: float = 600.0, step: float = 0.1,
                    ocean: dict[str, Any] | None = None) -> dict[str, Any]:
        """The seed paper's 5-state depth/pitch model fitted to the 6-DOF response to a
        square-wave elevator: A, B, names, state_units, inputs, fit_percent, outputs, trim."""
    def reduced_depth_model(self, speed: float, depth: float, heading: float = 0.0,
                            ocean: dict[str, Any] | None = None) -> dict[str, Any]:
        """The seed paper's 5-state depth/pitch model as the exact reduction of the linearized
        depth plane at the level trim: A, B, states, state_units, inputs, trim."""

def perturbation_terms() -> list[tuple[str, str | None, str]]:
    """The perturbable vehicle terms: (name, ``ufss.units`` dimension of an offset or None for
    a scale factor, help), the one table of ``ufss_sim::vehicle::perturb``."""

def mix_fins(rudder: ArrayLike, elevator: ArrayLike, roll: ArrayLike) -> NDArray[np.float64]:
    """Fin deflections (n, 4) (rad: upper, lower rudder, port, starboard elevator) from rudder,
    elevator and roll commands (rad), by the flight code's one mixing law (``FinMixer``)."""

# --- Mission files (crates/ufss-py/src/mission.rs) -------------------------------------------

class MissionFileError(ValueError):
    """A mission file was refused: one line per problem (file:line: key: what; allowed)."""

def check_mission(path: str) -> dict[str, Any]:
    """Parse and validate a mission file; its summary (name, description, waypoints,
    waypoint_names, timed_segments, commands, track_length_m, deepest_command_m,
    popup_waypoints, popup_interval_s, time_limit_s, max_depth_m, region_vertices, probes:
    the probing legs, controller: the ``[controller]`` table as written or None)."""
    ...

#: The files a mission's ``[controller]`` table and ``ufss run`` take: (key, kind, the laws
#: that take it) (``ufss_sim::mission::CONTROLLER_FILE_KEYS``).
CONTROLLER_FILE_KEYS: list[tuple[str, str, list[str]]]

def check_scenario(path: str, mission: str | None = None) -> dict[str, Any]:
    """Parse and validate a scenario file, against a mission file when given (a new-depth
    command beyond its maximum depth is refused); its summary (name, description,
    current_ne_m_s, receiver, faults: sensor faults, fault_kinds: each sensor fault's kind
    ("dropout", "offset", "nan", "wild"), fin_faults: jammed-fin faults, changes: mid-mission
    vehicle changes, change_terms: each change's terms ("name=value,..."), acoustic_commands,
    acoustic_vocabulary,
    loss_probability, bit_error_probability, sound_speed_m_s, warnings: "file:line: key:
    message" strings, e.g. an acoustic command after the mission's time limit). Raises
    MissionFileError."""
    ...

# --- Software in the loop (crates/ufss-py/src/sil.rs) ----------------------------------------

def run_mission(mission: str, vehicle: str, seed: int = 0, fix: str | None = None,
                current_ne: tuple[float, float] | None = None,
                duration_limit_s: float | None = None, step_s: float = 0.1,
                ccs_dt_s: float = 1.0, scenario: str | None = None,
                progress: Callable[[float, float], Any] | None = None,
                overrides: list[tuple[str, str]] | None = None,
                perturb: list[tuple[str, float]] | None = None,
                controller: str = "classical", model: str | None = None,
                controller_file: str | None = None,
                design_model: str | None = None,
                schedule: str | None = None, heading_model: str | None = None,
                heading_controller_file: str | None = None,
                loops: list[str] | None = None, word: str = "f64") -> dict[str, Any]:
    """Fly a mission file with the flight CCS on the 6-DOF vehicle (GIL released), in the
    world of the scenario file (current, receiver, sensor faults, acoustic commands); ``fix``
    and ``current_ne`` override the scenario's, ``overrides`` (dotted key, TOML value) set
    scenario keys on top of it. ``progress(t_s, limit_s)`` is called every 600
    cycles; an exception it raises stops the run and is raised again. ``perturb``: (term, value
    SI) pairs perturbing the vehicle (:func:`perturbation_terms`). Returns names, units
    (SI), data (N x columns, one row per CCS cycle), events (list of dicts: t_s, kind, index,
    detail), summary (dict), mission and scenario (names), fix (receiver name),
    current_ne_m_s, waypoints (list of dicts). Raises MissionFileError (mission or scenario
    file), VehicleFileError, or ValueError (bad option, fix not omega/gps). ``controller``
    (:data:`SIL_CONTROLLERS`): ``"classical"``, or ``"lqg"``, ``"adaptive"``,
    ``"adaptive-online"`` with ``model`` and ``controller_file`` (paths; ``design_model``: the
    model the fixed LQG is designed on, the oracle; ``schedule``: a schedule.ufss or its
    folder for ``"adaptive"``) for the depth loop, ``heading_model`` and
    ``heading_controller_file`` for the heading loop; ``loops`` (:data:`SIL_LOOPS`, default
    both) the loops the Phase II controller flies; model, controller or schedule file errors
    raise MissionFileError. ``word`` (:data:`SIL_WORDS`): the word the CCS flies in, ``"f64"``
    or ``"f32"`` (the configuration validated in f64, then cast and validated again; a value
    that overflows f32 or a loop no longer stable raises ValueError naming the field); the
    dict's ``word`` says which flew."""
    ...

#: The depth laws the SIL's CCS flies (``ufss_sim::sil::controller::CONTROLLERS``).
SIL_CONTROLLERS: list[str]
#: The loops a Phase II controller flies (``ufss_sim::sil::controller::LOOPS``).
SIL_LOOPS: list[str]

#: The words the SIL's CCS flies in (``ufss_sim::sil::WORDS``): ``"f64"``, ``"f32"``.
SIL_WORDS: list[str]

# --- Riccati solvers and LQ design (crates/ufss-py/src/control.rs) ---------------------------

class RiccatiError(ValueError):
    """No verified stabilizing solution; the reason is in the message."""

RICCATI_MAX_STATES: int
RICCATI_MAX_INPUTS: int

def riccati(problem: str, a: NDArray[np.float64], b: NDArray[np.float64],
            q: NDArray[np.float64], r: NDArray[np.float64],
            x: NDArray[np.float64] | None = None, dtype: str = "f64", refine_steps: int = 0,
            allow_indefinite_q: bool = False, residual_tol: float | None = None,
            stability_margin: float | None = None, max_iterations: int = 64,
            ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.complex128],
                       tuple[float, float, float, float, float, int, int]]:
    """Solve (or with ``x``, verify) one problem ("dare", "care", "dlqr", "lqr") on 2-D
    float64 arrays (n x n, n x m, n x n, m x m). Returns X (n x n), K (m x n), the closed-loop
    eigenvalues (n,) and the verification values (relative_residual, asymmetry,
    min_eigenvalue, max_eigenvalue, closed_loop, iterations, refinement_steps). Raises RiccatiError (no
    verified stabilizing solution) or ValueError (bad input)."""
    ...

# --- Phase II design and gain schedule (crates/ufss-py/src/control.rs) ------------------------

class ScheduleError(ValueError):
    """A controller, model or schedule file (or a design on it) was refused."""

def controller_design(model: str, controller: str) -> tuple[
        float, int, int, tuple[int, int] | None, list[NDArray[np.float64]],
        list[NDArray[np.complex128]]]:
    """The nominal design: (period_s, n, z, integral, [Phi_a, Gamma_a, H, K, L, A_c, B_c, K_c],
    [LQ poles, estimator poles, continuous LQ poles]). Raises ScheduleError."""
    ...

@final
class GainSchedule:
    """A gain schedule (wrapped by :class:`ufss.control.Schedule`)."""

    @staticmethod
    def compute(model: str, controller: str) -> GainSchedule:
        """Design on the controller's grid. Raises ScheduleError."""
        ...
    @staticmethod
    def decode(data: bytes, file: str) -> GainSchedule:
        """Read a schedule file's bytes. Raises ScheduleError."""
        ...
    def encode(self) -> bytes:
        """The versioned file's bytes."""
        ...
    @property
    def model(self) -> str: ...
    @property
    def controller(self) -> str: ...
    @property
    def loop_kind(self) -> str: ...
    @property
    def period_s(self) -> float: ...
    @property
    def n(self) -> int: ...
    @property
    def z(self) -> int: ...
    @property
    def integral(self) -> tuple[int, int] | None: ...
    @property
    def axes(self) -> list[tuple[str, list[float]]]: ...
    @property
    def k(self) -> NDArray[np.float64]: ...
    @property
    def l(self) -> NDArray[np.float64]: ...
    def lookup(self, params: list[float]) -> tuple[list[float], list[float], list[str],
                                                     list[int]]:
        """The flight lookup: (K, L row-major, clamps, cells)."""
        ...
    def certify(self, model: str, radius_max: float, random_points: int,
                seed: int) -> tuple[float, int, int, int, tuple[float, float],
                                        list[tuple[list[int], float, float, list[float]]], int]:
        """Certify against a model file. Raises ScheduleError."""
        ...
