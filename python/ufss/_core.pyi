"""Type stubs of the native module ``ufss._core`` (Rust, PyO3).

Each section belongs to one area of the bindings (``crates/ufss-py/src/<area>.rs``).
"""

from typing import Any, Callable, final

import numpy as np
from numpy.typing import ArrayLike, NDArray
from typing_extensions import Self, disjoint_base

__all__ = [
    "KalmanFilter", "CovarianceError", "MAX_STATES", "wordlength_ill_conditioned",
    "wordlength_long_run", "ident_identify", "ident_model_info", "ident_fig10", "ident_simulate", "ident_study",
    "IdentInputError", "VehicleModel", "VehicleFileError", "check_mission", "check_scenario",
    "MissionFileError", "run_mission", "mix_fins", "RICCATI_MAX_STATES", "RICCATI_MAX_INPUTS",
    "RiccatiError", "riccati",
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

# --- Vehicle simulation (crates/ufss-py/src/vehicle.rs) -------------------------------------

class VehicleFileError(ValueError):
    """A vehicle file was refused: the message names the file, the key and the allowed range."""

@final
class VehicleModel:
    """A loaded, validated vehicle (wrapped by :class:`ufss.vehicle.Vehicle`)."""

    @staticmethod
    def load(name_or_path: str) -> "VehicleModel": ...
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

def mix_fins(rudder: ArrayLike, elevator: ArrayLike, roll: ArrayLike) -> NDArray[np.float64]:
    """Fin deflections (n, 4) (rad: upper, lower rudder, port, starboard elevator) from rudder,
    elevator and roll commands (rad), by the flight code's one mixing law (``FinMixer``)."""

# --- Mission files (crates/ufss-py/src/mission.rs) -------------------------------------------

class MissionFileError(ValueError):
    """A mission file was refused: one line per problem (file:line: key: what; allowed)."""

def check_mission(path: str) -> dict[str, Any]:
    """Parse and validate a mission file; its summary (name, description, waypoints,
    waypoint_names, timed_segments, commands, track_length_m, deepest_command_m,
    popup_waypoints, popup_interval_s, time_limit_s, max_depth_m, region_vertices)."""
    ...

def check_scenario(path: str, mission: str | None = None) -> dict[str, Any]:
    """Parse and validate a scenario file, against a mission file when given (a new-depth
    command beyond its maximum depth is refused); its summary (name, description,
    current_ne_m_s, receiver, faults, acoustic_commands, acoustic_vocabulary,
    loss_probability, bit_error_probability, sound_speed_m_s, warnings: "file:line: key:
    message" strings, e.g. an acoustic command after the mission's time limit). Raises
    MissionFileError."""
    ...

# --- Software in the loop (crates/ufss-py/src/sil.rs) ----------------------------------------

def run_mission(mission: str, vehicle: str, seed: int = 0, fix: str | None = None,
                current_ne: tuple[float, float] | None = None,
                duration_limit_s: float | None = None, step_s: float = 0.1,
                ccs_dt_s: float = 1.0, scenario: str | None = None,
                progress: Callable[[float, float], Any] | None = None) -> dict[str, Any]:
    """Fly a mission file with the flight CCS on the 6-DOF vehicle (GIL released), in the
    world of the scenario file (current, receiver, sensor faults, acoustic commands); ``fix``
    and ``current_ne`` override the scenario's. ``progress(t_s, limit_s)`` is called every 600
    cycles; an exception it raises stops the run and is raised again. Returns names, units
    (SI), data (N x columns, one row per CCS cycle), events (list of dicts: t_s, kind, index,
    detail), summary (dict), mission and scenario (names), fix (receiver name),
    current_ne_m_s, waypoints (list of dicts). Raises MissionFileError (mission or scenario
    file), VehicleFileError, or ValueError (bad option, fix not omega/gps)."""
    ...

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
