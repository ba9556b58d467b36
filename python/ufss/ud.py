"""U-D factorized Kalman filtering, with conventional and Joseph covariance references.

The filters run in the flight code (``ufss-flight``, Rust, ``no_std``) at the word length you
choose (``dtype="f64"`` or ``"f32"``); numpy arrays go in (any float dtype) and come out in the
filter's word: ``float64`` for an ``f64`` filter, ``float32`` for an ``f32`` one (``x``, ``P``,
``U``, ``D``, the ``y``/``S`` arrays of a vector update and every ``run`` output; a scalar update's
``y`` and ``S`` are Python floats holding the filter's value exactly).

The covariance of :class:`UDFilter` is kept as Bierman's factors ``P = U D U'`` (U unit upper
triangular, D diagonal): Thornton's modified weighted Gram-Schmidt time update, Bierman's scalar
measurement update and Bierman's colored-noise (first-order Markov) update all work on the
factors (Bierman 1977, *Factorization Methods for Discrete Sequential Estimation*).
:class:`ConventionalFilter` (``P - K h P``) and :class:`JosephFilter` carry ``P`` itself and
exist as references: on ill-conditioned problems they lose positive definiteness where the U-D
filter does not (``ufss wordlength``).

Examples
--------
>>> import numpy as np
>>> from ufss.ud import UDFilter
>>> f = UDFilter(np.zeros(2), np.eye(2))
>>> f.predict(np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]]), [0.01])
>>> accepted, y, S = f.update(1.2, np.array([1.0, 0.0]), 0.25, gate=4.0)
>>> bool(accepted), round(y, 3)
(True, 1.2)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core

__all__ = [
    "factorize",
    "UDFilter",
    "ConventionalFilter",
    "JosephFilter",
    "CovarianceError",
    "MAX_STATES",
]

#: Raised when a covariance filter's innovation variance ``h P h' + r`` comes out non-positive:
#: the covariance has lost positive definiteness (never raised by :class:`UDFilter`).
CovarianceError = _core.CovarianceError

#: Largest state dimension supported.
MAX_STATES: int = _core.MAX_STATES


class _Filter(_core.KalmanFilter):
    """Common interface of the three filters.

    The methods ``predict``, ``update``, ``markov``, ``variance_along`` and ``run`` are native
    (documented in ``ufss/_core.pyi``); they are not wrapped in Python so that a per-step call
    costs one native call.
    """

    # No instance dict: attribute look-ups of the native methods stay on the type.
    __slots__ = ()
    _kind: str = ""

    def __new__(cls, x: ArrayLike, P: ArrayLike, dtype: str = "f64") -> "_Filter":
        return super().__new__(cls, cls._kind, x, P, dtype)

    def __init__(self, x: ArrayLike, P: ArrayLike, dtype: str = "f64") -> None:
        """Create a filter at estimate ``x`` with covariance ``P``.

        Parameters
        ----------
        x
            Initial state estimate, shape ``(n,)``, ``1 <= n <= MAX_STATES``.
        P
            Initial covariance, shape ``(n, n)``: symmetric positive definite.
        dtype
            Filter word, ``"f64"`` or ``"f32"``.

        Raises
        ------
        ValueError
            Wrong shape, NaN/Inf, ``P`` not symmetric or not positive definite, unknown dtype.
        """

    def __getnewargs__(self) -> tuple[Any, ...]:
        return (self.x, self.P, self.dtype)

    def __getstate__(self) -> dict[str, Any]:
        return {"x": self.x, "P": self.P}

    def __setstate__(self, state: dict[str, Any]) -> None:
        # The dense filters are rebuilt from (x, P) by __new__ already.
        pass

    def __copy__(self) -> "_Filter":
        import pickle

        return pickle.loads(pickle.dumps(self))

    def __deepcopy__(self, memo: dict[int, Any]) -> "_Filter":
        return self.__copy__()

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.n_states}, dtype={self.dtype!r})"


class UDFilter(_Filter):
    """Kalman filter with U-D factorized covariance ``P = U D U'`` (Bierman 1977).

    Properties ``x``, ``P`` (rebuilt), ``U``, ``D``, ``n_states``, ``dtype``, ``kind``.
    """

    __slots__ = ()
    _kind = "ud"

    def __getstate__(self) -> dict[str, Any]:
        return {"x": self.x, "U": self.U, "D": self.D}

    def __setstate__(self, state: dict[str, Any]) -> None:
        # Restore the factors exactly (a round trip through P would round thin directions).
        self._set_ud(state["x"], state["U"], state["D"])


class ConventionalFilter(_Filter):
    """Kalman filter carrying ``P``, measurement update ``P - K h P`` (not symmetrized)."""

    __slots__ = ()
    _kind = "conventional"


class JosephFilter(_Filter):
    """Kalman filter carrying ``P``, Joseph measurement update
    ``(I - K h) P (I - K h)' + K r K'``."""

    __slots__ = ()
    _kind = "joseph"


def factorize(P: ArrayLike, dtype: str = "f64") -> tuple[NDArray[np.floating[Any]],
                                                         NDArray[np.floating[Any]]]:
    """U-D factorization ``P = U diag(D) U'`` (Bierman 1977, p. 52), in the flight code.

    Parameters
    ----------
    P
        Symmetric positive-definite matrix, ``(n, n)``, ``1 <= n <= MAX_STATES``.
    dtype
        Word to factor in, ``"f64"`` or ``"f32"``.

    Returns
    -------
    U, D
        Unit upper-triangular ``(n, n)`` and the diagonal ``(n,)``, in the word ``dtype``
        (float64 or float32).

    Raises
    ------
    ValueError
        ``P`` is not square, not symmetric, not positive definite (naming the pivot), or holds
        NaN/Inf.
    """
    p = np.asarray(P, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] != p.shape[1]:
        raise ValueError(f"P: expected a square (n, n) matrix, got shape {p.shape}")
    f = UDFilter(np.zeros(p.shape[0]), p, dtype=dtype)
    return f.U, f.D
