"""Type stubs of the native module ``ufss._core`` (Rust, PyO3).

Each section belongs to one area of the bindings (``crates/ufss-py/src/<area>.rs``).
"""

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

# --- U-D library (crates/ufss-py/src/ud.rs) -------------------------------------------------

MAX_STATES: int

class CovarianceError(ArithmeticError):
    """The covariance lost positive definiteness (innovation variance h P h' + r <= 0)."""

class KalmanFilter:
    """Kalman filter of 1..MAX_STATES states, word ``dtype``, covariance ``kind``.

    ``kind`` is ``"ud"`` (U-D factors), ``"conventional"`` (P - K h P) or ``"joseph"``.
    Use the subclasses in :mod:`ufss.ud`.
    """

    def __new__(cls, kind: str, x: ArrayLike, P: ArrayLike, dtype: str = "f64") -> "KalmanFilter": ...
    @property
    def n_states(self) -> int: ...
    @property
    def dtype(self) -> str: ...
    @property
    def kind(self) -> str: ...
    @property
    def x(self) -> NDArray[np.float64]:
        """State estimate, (n,) (a copy)."""
    @property
    def P(self) -> NDArray[np.float64]:
        """Covariance, (n, n) (rebuilt from the factors for U-D)."""
    @property
    def U(self) -> NDArray[np.float64]:
        """Unit upper-triangular factor, (n, n); AttributeError for covariance filters."""
    @property
    def D(self) -> NDArray[np.float64]:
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
        r (m,) variances or (m, m) covariance (whitened first) -> three (m,) arrays. A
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
        (steps, m) and P (steps, n, n) when store_P.
        """
    def _set_ud(self, x: ArrayLike, U: ArrayLike, D: ArrayLike) -> None: ...
