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

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core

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
