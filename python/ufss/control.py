"""Verified Riccati solvers and linear-quadratic regulator design.

The solvers run in the flight code (``ufss-flight``, Rust, ``no_std``): the discrete equation
by the structure-preserving doubling algorithm (Chu, Fan, Lin & Wang 2004), the continuous one
by a Cayley transform and the same doubling (Chu, Fan & Lin 2005), each optionally followed by
Newton refinement steps (Hewer 1971; Kleinman 1968). Every answer has passed its own
verification (relative residual, symmetry, ``X >= 0``, closed-loop stability) and carries it as
``.verification``; a problem with no stabilizing solution raises :class:`RiccatiError` with the
reason (not stabilizable, not detectable, an eigenvalue on the stability boundary), never a
number. Sizes: 1 to 16 states, 1 to 4 inputs. See ``docs/riccati.md``.

The calling style is python-control's: ``X, L, G = dare(A, B, Q, R)`` (solution, closed-loop
eigenvalues, gain) and ``K, S, E = dlqr(A, B, Q, R)`` (gain, solution, closed-loop
eigenvalues); the cross weight ``S`` and descriptor ``E`` of python-control are not offered.

Examples
--------
>>> import numpy as np
>>> from ufss.control import dlqr
>>> K, S, E = dlqr(np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]]), np.eye(2), 1.0)
>>> K.shape, bool(np.all(np.abs(E) < 1.0))
((1, 2), True)
>>> dlqr(np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]]), np.eye(2), 1.0).verification.relative_residual < 1e-12
True
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, NamedTuple, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core, data
from .errors import UfssError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "dare",
    "care",
    "dlqr",
    "lqr",
    "verify_dare",
    "verify_care",
    "Verification",
    "RiccatiResult",
    "RiccatiError",
    "MAX_STATES",
    "MAX_INPUTS",
    "ScheduleError",
    "RADIUS_MAX",
    "Margins",
    "LoopMargins",
    "Design",
    "design",
    "margins",
    "frequency_response",
    "lqg_loop",
    "Schedule",
    "Lookup",
    "Certification",
    "CellResult",
]

#: Raised (a ``ValueError``) when no verified stabilizing solution exists or is found; the
#: message names the reason.
RiccatiError = _core.RiccatiError

#: Largest number of states.
MAX_STATES: int = _core.RICCATI_MAX_STATES
#: Largest number of inputs.
MAX_INPUTS: int = _core.RICCATI_MAX_INPUTS


class Verification(NamedTuple):
    """The checks a solution passed.

    Attributes
    ----------
    relative_residual : float
        ``||Res(X)||_F`` over the sum of the Frobenius norms of the equation's terms.
    asymmetry : float
        ``||X - X'||_F / ||X||_F`` of the candidate (0 for a solver's own answer).
    min_eigenvalue : float
        Smallest eigenvalue of X.
    max_eigenvalue : float
        Largest absolute eigenvalue of X.
    closed_loop : float
        Discrete: spectral radius of ``A - B K``; continuous: its largest real part.
    iterations : int
        Doubling iterations (0 for a verified candidate).
    refinement_steps : int
        Newton steps kept.
    """

    relative_residual: float
    asymmetry: float
    min_eigenvalue: float
    max_eigenvalue: float
    closed_loop: float
    iterations: int
    refinement_steps: int


class RiccatiResult(tuple[Any, ...]):
    """A tuple of three arrays (as python-control returns them) with ``.verification``."""

    _info: tuple[float, float, float, float, float, int, int]

    @property
    def verification(self) -> Verification:
        """The checks the solution passed."""
        return Verification._make(self._info)


def _result(items: tuple[Any, Any, Any], info: Any) -> RiccatiResult:
    res = tuple.__new__(RiccatiResult, items)
    res._info = info
    return res


def _matrix(name: str, value: ArrayLike, rows: int | None, cols: int | None) -> NDArray[np.float64]:
    try:
        m = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: not an array of numbers ({e})") from None
    if m.ndim == 0:
        m = m.reshape(1, 1)
    elif m.ndim == 1 and name == "B":
        m = m.reshape(-1, 1)
    if m.ndim != 2 or (rows is not None and m.shape[0] != rows) or (
            cols is not None and m.shape[1] != cols):
        want = f"({rows if rows is not None else 'n'}, {cols if cols is not None else 'm'})"
        raise ValueError(f"{name}: expected shape {want}, got {m.shape}")
    return m


def _call(problem: str, A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike,
          X: ArrayLike | None, dtype: str, refine_steps: int, allow_indefinite_q: bool,
          residual_tol: float | None, stability_margin: float | None,
          max_iterations: int) -> tuple[Any, ...]:
    if refine_steps < 0 or max_iterations < 1:
        raise ValueError("refine_steps must be >= 0 and max_iterations >= 1")
    try:
        # float64 2-D arrays go straight to the binding, which checks their shapes.
        return _core.riccati(problem, A, B, Q, R, X, dtype, refine_steps,  # type: ignore[arg-type]
                             allow_indefinite_q, residual_tol, stability_margin, max_iterations)
    except TypeError:
        pass
    a = _matrix("A", A, None, None)
    n = a.shape[0]
    b = _matrix("B", B, n, None)
    m = b.shape[1]
    q = _matrix("Q", Q, n, n)
    r = _matrix("R", R, m, m)
    x = None if X is None else _matrix("X", X, n, n)
    return _core.riccati(problem, a, b, q, r, x, dtype, refine_steps, allow_indefinite_q,
                         residual_tol, stability_margin, max_iterations)


def dare(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, *, dtype: str = "f64",
         refine_steps: int = 0, allow_indefinite_q: bool = False,
         residual_tol: float | None = None, stability_margin: float | None = None,
         max_iterations: int = 64) -> RiccatiResult:
    """Stabilizing solution of ``X = A'XA - A'XB (R + B'XB)^-1 B'XA + Q``.

    Parameters
    ----------
    A : array_like, (n, n)
        State matrix (1 <= n <= 16).
    B : array_like, (n, m) or (n,)
        Input matrix (1 <= m <= 4).
    Q : array_like, (n, n)
        Symmetric state weight, positive semidefinite unless ``allow_indefinite_q``.
    R : array_like, (m, m) or scalar
        Symmetric positive definite input weight.
    dtype : {"f64", "f32"}
        Word the solver runs in.
    refine_steps : int
        Newton-Hewer refinement steps after the doubling (a step that does not lower the
        residual is dropped).
    allow_indefinite_q : bool
        Accept an indefinite Q (then ``X >= 0`` is reported, not required).
    residual_tol, stability_margin : float, optional
        Verification tolerances: relative residual and asymmetry (default ``sqrt(eps)`` of
        the word); spectral radius ``<= 1 - margin`` (default ``3 sqrt(eps)``).
    max_iterations : int
        Doubling iterations allowed.

    Returns
    -------
    RiccatiResult
        ``(X, L, G)``: the solution (n, n), the closed-loop eigenvalues (n,) complex, the gain
        ``G = (R + B'XB)^-1 B'XA`` (m, n); ``.verification`` holds the checks.

    Raises
    ------
    RiccatiError
        No stabilizing solution (the reason in the message) or a failed check.
    ValueError
        Bad input (shape, NaN, R not positive definite, Q not semidefinite, not symmetric).
    """
    x, k, ev, info = _call("dare", A, B, Q, R, None, dtype, refine_steps,
                           allow_indefinite_q, residual_tol, stability_margin, max_iterations)
    return _result((x, ev, k), info)


def care(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, *, dtype: str = "f64",
         refine_steps: int = 0, allow_indefinite_q: bool = False,
         residual_tol: float | None = None, stability_margin: float | None = None,
         max_iterations: int = 64) -> RiccatiResult:
    """Stabilizing solution of ``A'X + XA - X B R^-1 B' X + Q = 0``.

    Parameters and errors as for :func:`dare`; the closed loop must have every eigenvalue's
    real part below ``-margin (||A||_F + ||BK||_F)`` and refinement steps are Newton-Kleinman.

    Returns
    -------
    RiccatiResult
        ``(X, L, G)``: the solution, the closed-loop eigenvalues, the gain ``G = R^-1 B'X``.
    """
    x, k, ev, info = _call("care", A, B, Q, R, None, dtype, refine_steps,
                           allow_indefinite_q, residual_tol, stability_margin, max_iterations)
    return _result((x, ev, k), info)


def dlqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, *, dtype: str = "f64",
         refine_steps: int = 0, residual_tol: float | None = None,
         stability_margin: float | None = None, max_iterations: int = 64) -> RiccatiResult:
    """Discrete LQ regulator ``u = -K x`` for ``x[k+1] = A x[k] + B u[k]``.

    Minimizes ``sum x'Qx + u'Ru`` (Q >= 0, R > 0). Parameters and errors as for :func:`dare`.

    Returns
    -------
    RiccatiResult
        ``(K, S, E)``: the gain (m, n), the DARE solution (n, n), the closed-loop eigenvalues.
    """
    x, k, ev, info = _call("dlqr", A, B, Q, R, None, dtype, refine_steps, False,
                           residual_tol, stability_margin, max_iterations)
    return _result((k, x, ev), info)


def lqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, *, dtype: str = "f64",
        refine_steps: int = 0, residual_tol: float | None = None,
        stability_margin: float | None = None, max_iterations: int = 64) -> RiccatiResult:
    """Continuous LQ regulator ``u = -K x`` for ``x' = A x + B u``.

    Minimizes ``int x'Qx + u'Ru dt`` (Q >= 0, R > 0). Parameters and errors as for
    :func:`care`.

    Returns
    -------
    RiccatiResult
        ``(K, S, E)``: the gain (m, n), the CARE solution (n, n), the closed-loop eigenvalues.
    """
    x, k, ev, info = _call("lqr", A, B, Q, R, None, dtype, refine_steps, False,
                           residual_tol, stability_margin, max_iterations)
    return _result((k, x, ev), info)


def verify_dare(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, X: ArrayLike, *,
                dtype: str = "f64", allow_indefinite_q: bool = False,
                residual_tol: float | None = None,
                stability_margin: float | None = None) -> Verification:
    """Verify a candidate stabilizing DARE solution X (from any solver).

    Returns
    -------
    Verification
        The values of the checks it passed.

    Raises
    ------
    RiccatiError
        A check failed (e.g. an X with a tiny residual that is not the stabilizing one).
    """
    return Verification._make(_call("dare", A, B, Q, R, X, dtype, 0, allow_indefinite_q,
                                    residual_tol, stability_margin, 1)[3])


def verify_care(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, X: ArrayLike, *,
                dtype: str = "f64", allow_indefinite_q: bool = False,
                residual_tol: float | None = None,
                stability_margin: float | None = None) -> Verification:
    """Verify a candidate stabilizing CARE solution X; as :func:`verify_dare`."""
    return Verification._make(_call("care", A, B, Q, R, X, dtype, 0, allow_indefinite_q,
                                    residual_tol, stability_margin, 1)[3])


# --- Phase II: LQG design, loop margins and the gain schedule (docs/phase2.md) -------------

#: Raised (a ``ValueError``, also a :class:`~ufss.errors.UfssError` once converted by this
#: module) for a refused controller, model or schedule file or a design that fails on it.
ScheduleError = _core.ScheduleError

#: The certification's default bound on the closed-loop spectral radius.
RADIUS_MAX: float = 0.995


def _file(kind: str, value: str | os.PathLike[str]) -> str:
    return str(data.resolve(kind, str(value)))


def _schedule_call(f: Any, *args: Any, **kwargs: Any) -> Any:
    try:
        return f(*args, **kwargs)
    except _core.ScheduleError as exc:
        raise UfssError(str(exc)) from None


@dataclass(frozen=True)
class Margins:
    """Classical margins of a single-input loop broken at the plant input.

    Attributes
    ----------
    gain_margin_db : float
        How much the loop gain may rise before instability (dB; ``inf`` when the Nyquist
        curve never crosses the negative real axis inside the unit circle).
    gain_reduction_db : float
        How much it may fall (dB, negative; ``-inf`` when no crossing lies outside the unit
        circle).
    phase_margin_deg : float
        The smallest phase margin over the gain crossovers (``inf`` when ``|L|`` never
        crosses 1).
    crossover : float
        The gain crossover of that phase margin (rad/s; NaN when none).
    min_return_difference : float
        ``min |1 + L|`` over the frequencies (the distance of the Nyquist curve from -1; at
        least 1 for the continuous LQ loop, which gives GM = inf and PM >= 60 deg).
    """

    gain_margin_db: float
    gain_reduction_db: float
    phase_margin_deg: float
    crossover: float
    min_return_difference: float

    def as_dict(self) -> dict[str, float | None]:
        """The margins as JSON-ready values (``None`` for infinities and NaN)."""
        return {k: (float(v) if np.isfinite(v) else None) for k, v in self.__dict__.items()}


def frequency_response(A: ArrayLike, B: ArrayLike, C: ArrayLike, w: ArrayLike, *,
                       dt: float | None = None) -> NDArray[np.complex128]:
    """``C (vI - A)^-1 B`` at ``v = jw`` (continuous) or ``v = exp(jw dt)`` (discrete).

    Parameters
    ----------
    A, B, C
        State-space matrices of a single-input single-output system (B is n x 1, C 1 x n).
    w
        Frequencies (rad/s).
    dt
        Sample period (s) for a discrete system.

    Returns
    -------
    ndarray of complex
        The response at each frequency.
    """
    a = np.asarray(A, dtype=float)
    b = np.asarray(B, dtype=float).reshape(-1, 1)
    c = np.asarray(C, dtype=float).reshape(1, -1)
    w = np.asarray(w, dtype=float)
    v = np.exp(1j * w * dt) if dt is not None else 1j * w
    m = v[:, None, None] * np.eye(a.shape[0])[None] - a[None]
    x = np.linalg.solve(m, np.broadcast_to(b, (len(w),) + b.shape))
    return (c[None] @ x)[:, 0, 0]


def _crossings(f: NDArray[np.float64], w: NDArray[np.float64]) -> list[tuple[int, float]]:
    """Where ``f`` changes sign: (index, linear interpolation fraction)."""
    s = np.sign(f)
    out = []
    for i in np.nonzero(s[:-1] * s[1:] < 0)[0]:
        out.append((int(i), float(f[i] / (f[i] - f[i + 1]))))
    for i in np.nonzero(f == 0)[0]:
        out.append((int(i), 0.0))
    return out


def margins(L: NDArray[np.complex128], w: NDArray[np.float64]) -> Margins:
    """Gain and phase margins from samples of a loop transfer ``L`` (negative feedback
    ``1 + L``) on an increasing frequency grid ``w`` (dense enough that crossings fall between
    neighbouring samples; crossings are interpolated linearly).

    Parameters
    ----------
    L
        Loop transfer at the frequencies.
    w
        Frequencies (rad/s), increasing.

    Returns
    -------
    Margins
        The margins.
    """
    up, down = math.inf, -math.inf
    for i, t in _crossings(L.imag, w):
        re = L.real[i] + t * (L.real[i + 1] - L.real[i]) if i + 1 < len(L) else L.real[i]
        if re >= 0:
            continue
        g = 20 * math.log10(1.0 / -re)
        if g > 0:
            up = min(up, g)
        else:
            down = max(down, g)
    # The last sample of a discrete loop (z = -1) is real: a crossing there counts too.
    if abs(L.imag[-1]) <= 1e-12 * max(1.0, abs(L[-1])) and L.real[-1] < 0:
        g = 20 * math.log10(1.0 / -L.real[-1])
        up, down = (min(up, g), down) if g > 0 else (up, max(down, g))
    pm, wc = math.inf, math.nan
    mag = np.abs(L) - 1.0
    for i, t in _crossings(mag, w):
        j = min(i + 1, len(L) - 1)
        z = L[i] + t * (L[j] - L[i])
        p = 180.0 + math.degrees(math.atan2(z.imag, z.real))
        p = (p + 180.0) % 360.0 - 180.0
        if abs(p) < abs(pm):
            pm, wc = p, float(w[i] + t * (w[j] - w[i]))
    return Margins(up, down, pm, wc, float(np.min(np.abs(1.0 + L))))


def _grid(dt: float | None) -> NDArray[np.float64]:
    top = math.pi / dt if dt is not None else 1e4
    return np.concatenate([np.geomspace(1e-5, top, 20000)])


@dataclass(frozen=True)
class LoopMargins:
    """Margins at the plant input of one design (see :func:`design`).

    Attributes
    ----------
    lq : Margins
        Discrete LQ loop with full state feedback, ``K (zI - Phi_a)^-1 Gamma_a``.
    lqg : Margins
        Discrete LQG loop: the current estimator with the steady-state Kalman gain in the loop.
    continuous_lq : Margins
        Continuous LQ loop with the same weights (CARE), ``K_c (sI - A_a)^-1 B_a``: the
        paper's claim (GM infinite, PM >= 60 deg).
    """

    lq: Margins
    lqg: Margins
    continuous_lq: Margins


@dataclass(frozen=True)
class Design:
    """The nominal LQG design of a model with a controller file.

    Attributes
    ----------
    K : ndarray, shape (1, n + 1)
        LQ gain on (state, integral of the measured error); ``u = -K [xh; xi]``.
    L : ndarray, shape (n, z)
        Current estimator gain, ``xh = xb + L (y - H xb)``.
    Phi_a, Gamma_a : ndarray
        The augmented discrete plant at the CCS period.
    H : ndarray, shape (z, n)
        Measurement matrix.
    A_c, B_c, K_c : ndarray
        The continuous augmented plant and its CARE gain (same weights).
    regulator_poles, estimator_poles, continuous_poles : ndarray of complex
        Closed-loop eigenvalues.
    integral : tuple of (int, int) or None
        The integrated state and the output measuring it.
    period_s : float
        The CCS period.
    margins : LoopMargins
        The margins at the plant input.
    """

    K: NDArray[np.float64]
    L: NDArray[np.float64]
    Phi_a: NDArray[np.float64]
    Gamma_a: NDArray[np.float64]
    H: NDArray[np.float64]
    A_c: NDArray[np.float64]
    B_c: NDArray[np.float64]
    K_c: NDArray[np.float64]
    regulator_poles: NDArray[np.complex128]
    estimator_poles: NDArray[np.complex128]
    continuous_poles: NDArray[np.complex128]
    integral: tuple[int, int] | None
    period_s: float
    margins: LoopMargins


def lqg_loop(Phi_a: ArrayLike, Gamma_a: ArrayLike, H: ArrayLike, K: ArrayLike, L: ArrayLike,
             integral: tuple[int, int] | None, dt: float
             ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The LQG loop broken at the plant input, as a state-space ``(A, B, C)`` from the plant
    input ``v`` to ``-u`` (states: plant x, estimator prior xb, integral xi; see
    ``ufss_flight::lqg::design``).

    Parameters
    ----------
    Phi_a, Gamma_a
        Augmented discrete plant ((n+1) x (n+1), (n+1) x 1).
    H
        Measurement matrix (z x n).
    K, L
        Gains (1 x (n+1), n x z).
    integral
        (state, output) of the integral, or None.
    dt
        The period.

    Returns
    -------
    tuple of ndarray
        ``A`` (2n+1 square), ``B`` (2n+1, 1), ``C`` (1, 2n+1).
    """
    pa = np.asarray(Phi_a, float)
    n = pa.shape[0] - 1
    phi, gam = pa[:n, :n], np.asarray(Gamma_a, float).reshape(-1, 1)[:n]
    h, k, l = np.asarray(H, float), np.asarray(K, float).reshape(1, -1), np.asarray(L, float)
    kx, ki = k[:, :n], k[:, n:]
    lh = l @ h
    ilh = np.eye(n) - lh
    # -u = Kx L H x + Kx (I - LH) xb + Ki xi
    c = np.hstack([kx @ lh, kx @ ilh, ki])
    a = np.zeros((2 * n + 1, 2 * n + 1))
    a[:n, :n] = phi
    a[n:2 * n, :n] = phi @ lh
    a[n:2 * n, n:2 * n] = phi @ ilh
    a[n:2 * n] -= gam @ c
    if integral is not None:
        a[2 * n, :n] = dt * h[integral[1]]
        a[2 * n, 2 * n] = 1.0
    b = np.zeros((2 * n + 1, 1))
    b[:n] = gam
    return a, b, c


def design(model: str | os.PathLike[str], controller: str | os.PathLike[str]) -> Design:
    """The nominal LQG design of ``model`` with ``controller`` and its margins at the plant
    input: the discrete LQ loop, the discrete LQG loop (Kalman estimate in the loop) and the
    continuous LQ loop of the same weights (the paper's claim of GM = inf, PM >= 60 deg).

    Parameters
    ----------
    model
        Model file (path or shipped name, e.g. ``"ufss_depth"``).
    controller
        Controller file (path or shipped name).

    Returns
    -------
    Design
        Gains, matrices, poles and margins.

    Raises
    ------
    UfssError
        A file is refused, or the model is not stabilizable/detectable with these weights.
    """
    dt, n, z, integral, mats, poles = _schedule_call(
        _core.controller_design, _file("models", model), _file("controllers", controller))
    phi_a, gamma_a, h, k, l, a_c, b_c, k_c = mats
    wd, wc = _grid(dt), _grid(None)
    lq = margins(frequency_response(phi_a, gamma_a, k, wd, dt=dt), wd)
    la, lb, lc = lqg_loop(phi_a, gamma_a, h, k, l, integral, dt)
    lqg = margins(frequency_response(la, lb, lc, wd, dt=dt), wd)
    cont = margins(frequency_response(a_c, b_c, k_c, wc), wc)
    return Design(k, l, phi_a, gamma_a, h, a_c, b_c, k_c, poles[0], poles[1], poles[2],
                  integral, dt, LoopMargins(lq, lqg, cont))



class Lookup(NamedTuple):
    """One read of a schedule (the flight lookup).

    Attributes
    ----------
    K : ndarray, shape (1, n + 1)
        Interpolated LQ gain (the integral gain last).
    L : ndarray, shape (n, z)
        Interpolated estimator gain.
    clamped : dict of str to str
        Per axis: ``"inside"``, ``"below"``, ``"above"`` (clamped to the edge) or ``"nan"``.
    cell : tuple of int
        Per axis, the lower grid index of the cell used.
    """

    K: NDArray[np.float64]
    L: NDArray[np.float64]
    clamped: dict[str, str]
    cell: tuple[int, ...]


@dataclass(frozen=True)
class CellResult:
    """The worst check of one cell.

    Attributes
    ----------
    cell : tuple of int
        Lower grid index per axis.
    lq : float
        Worst spectral radius of the LQ loop with the interpolated K.
    estimator : float
        Worst spectral radius of the estimator error with the interpolated L.
    at : dict of str to float
        Axis values of the worst check.
    """

    cell: tuple[int, ...]
    lq: float
    estimator: float
    at: dict[str, float]

    @property
    def worst(self) -> float:
        """The LQG loop's radius (the worse of the two, by separation)."""
        return max(self.lq, self.estimator)


@dataclass(frozen=True)
class Certification:
    """What :meth:`Schedule.certify` checked and found.

    Attributes
    ----------
    radius_max : float
        Bound on the closed-loop spectral radius.
    random_points : int
        Random interior points per cell (besides its centre).
    seed : int
        Their seed.
    checks : int
        Models checked.
    grid_worst : tuple of float
        Worst (LQ, estimator) radius at the grid points.
    cells : list of CellResult
        Per cell, row-major.
    worst_cell : CellResult
        The cell with the largest radius.
    """

    radius_max: float
    random_points: int
    seed: int
    checks: int
    grid_worst: tuple[float, float]
    cells: list[CellResult]
    worst_cell: CellResult

    @property
    def failed_cells(self) -> list[CellResult]:
        """Cells with a check over the bound."""
        return [c for c in self.cells if c.worst > self.radius_max]

    @property
    def passed(self) -> bool:
        """Whether every check is within the bound."""
        return not self.failed_cells and max(self.grid_worst) <= self.radius_max

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready report."""
        def cell(c: CellResult) -> dict[str, Any]:
            return {"cell": list(c.cell), "lq_radius": c.lq, "estimator_radius": c.estimator,
                    "at": c.at}
        return {"passed": self.passed, "radius_max": self.radius_max,
                "random_points_per_cell": self.random_points, "seed": self.seed,
                "checks": self.checks, "grid_worst": {"lq_radius": self.grid_worst[0],
                                                      "estimator_radius": self.grid_worst[1]},
                "failed_cells": len(self.failed_cells), "worst_cell": cell(self.worst_cell),
                "cells": [cell(c) for c in self.cells]}

    def markdown(self, title: str) -> str:
        """A short Markdown report naming the worst cell."""
        w = self.worst_cell
        at = ", ".join(f"{k} = {v:.6g}" for k, v in w.at.items())
        lines = [
            f"# Certification: {title}", "",
            f"- result: **{'passed' if self.passed else 'FAILED'}** (closed-loop spectral radius "
            f"<= {self.radius_max} for the LQ loop and the estimator error, hence the LQG loop)",
            f"- checks: {self.checks} models (every grid point, every cell's centre and "
            f"{self.random_points} random interior points per cell, seed {self.seed})",
            f"- worst at the grid points: LQ {self.grid_worst[0]:.6f}, estimator "
            f"{self.grid_worst[1]:.6f}",
            f"- worst cell {list(w.cell)}: LQ {w.lq:.6f}, estimator {w.estimator:.6f} at {at}",
            f"- cells over the bound: {len(self.failed_cells)} of {len(self.cells)}", "",
        ]
        return "\n".join(lines)


#: File names :meth:`Schedule.write` uses inside its folder.
SCHEDULE_FILE = "schedule.ufss"


class Schedule:
    """A gain schedule: LQ gain K and estimator gain L on a grid over model parameters.

    Make one with :meth:`compute` (designs at every grid point of a controller file's
    ``[schedule]``) or :meth:`load` (a versioned schedule file); read it with :meth:`lookup`
    (the flight code's multilinear interpolation, clamped and flagged off the grid), check it
    with :meth:`certify`, draw it with :meth:`plot`, write it with :meth:`write`.
    """

    def __init__(self, core: Any) -> None:
        self._s = core

    @classmethod
    def compute(cls, model: str | os.PathLike[str],
                controller: str | os.PathLike[str]) -> "Schedule":
        """Design the gains on the controller's grid.

        Parameters
        ----------
        model, controller
            Files (paths or shipped names).

        Returns
        -------
        Schedule
            The schedule.

        Raises
        ------
        UfssError
            A file is refused or a design fails (the message names the grid point).
        """
        return cls(_schedule_call(_core.GainSchedule.compute, _file("models", model),
                                  _file("controllers", controller)))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "Schedule":
        """Read a schedule file (``schedule.ufss``, or a folder holding one).

        Parameters
        ----------
        path
            The file or its folder.

        Returns
        -------
        Schedule
            The schedule.

        Raises
        ------
        UfssError
            The file cannot be read or is not a valid schedule (the message names the field).
        """
        p = Path(path)
        if p.is_dir():
            p = p / SCHEDULE_FILE
        try:
            raw = p.read_bytes()
        except OSError as exc:
            raise UfssError(f"{p}: cannot read the schedule file: {exc.strerror}") from None
        return cls(_schedule_call(_core.GainSchedule.decode, raw, str(p)))

    @property
    def model(self) -> str:
        """The model's name."""
        return str(self._s.model)

    @property
    def controller(self) -> str:
        """The controller's name."""
        return str(self._s.controller)

    @property
    def loop(self) -> str:
        """``"depth"`` or ``"heading"``."""
        return str(self._s.loop_kind)

    @property
    def period_s(self) -> float:
        """The CCS period (s)."""
        return float(self._s.period_s)

    @property
    def axes(self) -> dict[str, NDArray[np.float64]]:
        """Axis name -> its increasing levels, in axis order."""
        return {name: np.asarray(levels) for name, levels in self._s.axes}

    @property
    def shape(self) -> tuple[int, ...]:
        """Levels per axis."""
        return tuple(len(v) for v in self.axes.values())

    @property
    def K(self) -> NDArray[np.float64]:
        """K at the grid points, shape ``shape + (n + 1,)``."""
        return np.asarray(self._s.k).reshape(self.shape + (self._s.n + 1,))

    @property
    def L(self) -> NDArray[np.float64]:
        """L at the grid points, shape ``shape + (n, z)``."""
        return np.asarray(self._s.l).reshape(self.shape + (self._s.n, self._s.z))

    @property
    def integral(self) -> tuple[int, int] | None:
        """(integrated state, output measuring it), or None."""
        i = self._s.integral
        return None if i is None else (int(i[0]), int(i[1]))

    def lookup(self, params: Mapping[str, float] | Sequence[float]) -> Lookup:
        """The gains at ``params`` by the flight code's lookup (never raises off the grid:
        each coordinate is clamped to its axis and flagged).

        Parameters
        ----------
        params
            One value per axis: a mapping by axis name (every axis) or a sequence in axis
            order.

        Returns
        -------
        Lookup
            K, L, the clamp per axis and the cell.

        Raises
        ------
        UfssError
            ``params`` names an unknown axis, misses one or has the wrong length.
        """
        names = list(self.axes)
        if isinstance(params, Mapping):
            extra = sorted(set(params) - set(names))
            missing = [n for n in names if n not in params]
            if extra or missing:
                raise UfssError(f"params: axes are {', '.join(names)}"
                                + (f"; unknown: {', '.join(extra)}" if extra else "")
                                + (f"; missing: {', '.join(missing)}" if missing else ""))
            values = [float(params[n]) for n in names]
        else:
            values = [float(v) for v in params]
            if len(values) != len(names):
                raise UfssError(f"params: {len(values)} values for {len(names)} axes "
                                f"({', '.join(names)})")
        k, l, clamps, cell = _schedule_call(self._s.lookup, values)
        n, z = self._s.n, self._s.z
        return Lookup(np.asarray(k).reshape(1, n + 1), np.asarray(l).reshape(n, z),
                      dict(zip(names, clamps)), tuple(cell))

    def certify(self, model: str | os.PathLike[str], *, radius_max: float = RADIUS_MAX,
                random_points: int = 8, seed: int = 1) -> Certification:
        """Check that the interpolated gains stabilize ``model`` everywhere on the grid.

        At every grid point, every cell's centre and ``random_points`` seeded random interior
        points of every cell (its corners are grid points), the model with the axis entries
        substituted, discretized at the period, closed with the gains the flight lookup gives
        there: the LQ loop and the estimator error (hence the LQG loop, by separation) must have
        spectral radius at most ``radius_max``.

        Parameters
        ----------
        model
            The model file the schedule was computed from (path or shipped name).
        radius_max
            The bound (default 0.995).
        random_points
            Random interior points per cell.
        seed
            Their seed.

        Returns
        -------
        Certification
            The report (``.passed``, ``.worst_cell``).
        """
        if not (math.isfinite(radius_max) and radius_max > 0):
            raise UfssError(f"radius_max: {radius_max}; must be finite and over 0")
        if random_points < 0:
            raise UfssError(f"random_points: {random_points}; must be at least 0")
        r = _schedule_call(self._s.certify, _file("models", model), radius_max,
                           int(random_points), int(seed))
        names = list(self.axes)
        cells = [CellResult(tuple(c), lq, est, dict(zip(names, at))) for c, lq, est, at in r[5]]
        return Certification(r[0], r[1], r[2], r[3], tuple(r[4]), cells, cells[r[6]])

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready contents (what ``schedule.json`` holds)."""
        return {
            "format": "ufss gain schedule", "version": 1,
            "model": self.model, "controller": self.controller, "loop": self.loop,
            "period_s": self.period_s,
            "states": self._s.n, "measurements": self._s.z,
            "integral": None if self.integral is None else
            {"state": self.integral[0], "output": self.integral[1]},
            "axes": [{"name": k, "levels": v.tolist()} for k, v in self.axes.items()],
            "layout": "grid points row-major over the axes (the last axis fastest); "
                      "u = -K [xh; xi], xh = xb + L (y - H xb)",
            "K": self.K.reshape(-1, self._s.n + 1).tolist(),
            "L": self.L.reshape(-1, self._s.n, self._s.z).tolist(),
        }

    def c_header(self) -> str:
        """A C header with the schedule as ``static const`` arrays (for other flight
        computers)."""
        tag = "".join(c if c.isalnum() else "_" for c in self.controller).upper() or "SCHEDULE"
        names = list(self.axes)
        n, z = self._s.n, self._s.z
        pts = int(np.prod(self.shape))
        out = [f"/* UFSS gain schedule '{self.controller}' for model '{self.model}' "
               f"({self.loop} loop), generated by ufss schedule; format version 1. */",
               "/* u = -K [xh; xi], xh = xb + L (y - H xb); grid row-major, last axis fastest. */",
               f"#ifndef UFSS_{tag}_H", f"#define UFSS_{tag}_H", "",
               f"#define UFSS_{tag}_AXES {len(names)}",
               f"#define UFSS_{tag}_STATES {n}", f"#define UFSS_{tag}_AUGMENTED {n + 1}",
               f"#define UFSS_{tag}_MEASUREMENTS {z}", f"#define UFSS_{tag}_POINTS {pts}",
               f"#define UFSS_{tag}_PERIOD_S {self.period_s!r}",
               f"static const char *const ufss_{tag.lower()}_axis_names[{len(names)}] = "
               f"{{{', '.join(json.dumps(x) for x in names)}}};",
               f"static const unsigned ufss_{tag.lower()}_axis_levels[{len(names)}] = "
               f"{{{', '.join(str(len(v)) for v in self.axes.values())}}};"]
        for i, (name, v) in enumerate(self.axes.items()):
            out.append(f"static const double ufss_{tag.lower()}_axis{i}[{len(v)}] = /* {name} */ "
                       f"{{{', '.join(repr(float(x)) for x in v)}}};")
        k = self.K.reshape(pts, n + 1)
        lm = self.L.reshape(pts, n, z)
        out.append(f"static const double ufss_{tag.lower()}_K[{pts}][{n + 1}] = {{")
        out += ["  {" + ", ".join(repr(float(x)) for x in row) + "}," for row in k]
        out.append("};")
        out.append(f"static const double ufss_{tag.lower()}_L[{pts}][{n}][{z}] = {{")
        out += ["  {" + ", ".join("{" + ", ".join(repr(float(x)) for x in r) + "}" for r in m)
                + "}," for m in lm]
        out += ["};", "", f"#endif /* UFSS_{tag}_H */", ""]
        return "\n".join(out)

    def write(self, folder: str | os.PathLike[str]) -> list[Path]:
        """Write ``schedule.ufss`` (the versioned file the flight loader reads),
        ``schedule.json`` and ``schedule.h`` into ``folder`` (which must exist).

        Parameters
        ----------
        folder
            The folder.

        Returns
        -------
        list of Path
            The files written.
        """
        d = Path(folder)
        files = [d / SCHEDULE_FILE, d / "schedule.json", d / "schedule.h"]
        files[0].write_bytes(bytes(self._s.encode()))
        files[1].write_text(json.dumps(self.as_dict(), indent=1) + "\n")
        files[2].write_text(self.c_header())
        return files

    def plot(self, gain: str = "K", index: tuple[int, ...] = (0, 0)) -> "Figure":
        """One gain entry over the first axis, one line per level of the second axis (the
        other axes at their middle level).

        Parameters
        ----------
        gain
            ``"K"`` or ``"L"``.
        index
            The entry: ``(0, j)`` of K, ``(i, j)`` of L.

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        from matplotlib.figure import Figure

        if gain not in ("K", "L"):
            raise UfssError(f"gain: {gain!r}; allowed: 'K', 'L'")
        g = self.K[..., None, :] if gain == "K" else self.L
        try:
            g = g[(...,) + tuple(index)]
        except IndexError:
            raise UfssError(f"index: {index} is outside {gain} "
                            f"{g.shape[len(self.shape):]}") from None
        names = list(self.axes)
        levels = list(self.axes.values())
        mid = tuple(len(v) // 2 for v in levels[2:])
        fig = Figure(figsize=(7, 4.5))
        ax = fig.add_subplot()
        if len(names) == 1:
            ax.plot(levels[0], g, marker="o")
        else:
            for j, v in enumerate(levels[1]):
                ax.plot(levels[0], g[(slice(None), j) + mid], marker=".",
                        label=f"{names[1]} = {v:.4g}")
            ax.legend(fontsize="small", ncol=2)
        ax.set_xlabel(names[0])
        ax.set_ylabel(f"{gain}{''.join(str(i + 1) for i in index)}")
        ax.set_title(f"{self.controller}: gain schedule ({self.model})")
        ax.grid(True, alpha=0.3)
        return fig
