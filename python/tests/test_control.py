"""ufss.control against SciPy on random stabilizable problems, the closed forms of the
CAREX/DAREX collection, the residual-only counterexample, and bad input."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sl
from threadpoolctl import threadpool_limits

from ufss.control import (RiccatiError, RiccatiResult, Verification, care, dare, dlqr, lqr,
                          verify_care, verify_dare)

#: Random problems per equation (10,000 in all), seed fixed.
PER_EQUATION = 5000
#: Largest ||X - X_scipy||_F / ||X_scipy||_F accepted (the worst seen: 3e-10 DARE, 9e-8 CARE,
#: on the least well-conditioned draws).
RTOL = 1e-6


def _problems(continuous: bool, seed: int) -> list[tuple[np.ndarray, ...]]:
    """Random stabilizable problems, 1 to 8 states, 1 to 4 inputs: A with its spectrum placed
    so that up to a few modes are unstable (spectral radius 0.3 to 1.3; largest real part
    -1 to 0.5), B generic (controllable with probability one), Q >= 0.1 I, R >= 0.5 I."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(PER_EQUATION):
        n = int(rng.integers(1, 9))
        m = int(rng.integers(1, 5))
        a = rng.standard_normal((n, n)) / np.sqrt(n)
        ev = np.linalg.eigvals(a)
        if continuous:
            a = a - (ev.real.max() - rng.uniform(-0.5, 1.0)) * np.eye(n)
        else:
            a = a * rng.uniform(0.3, 1.3) / max(np.abs(ev).max(), 1e-3)
        b = rng.standard_normal((n, m))
        c = rng.standard_normal((n, n))
        q = c.T @ c / n + 0.1 * np.eye(n)
        d = rng.standard_normal((m, m))
        r = d.T @ d / m + 0.5 * np.eye(m)
        out.append((a, b, q, r))
    return out


@pytest.mark.parametrize("continuous", [False, True], ids=["dare", "care"])
def test_random_problems_against_scipy(continuous: bool) -> None:
    solve = care if continuous else dare
    reference = sl.solve_continuous_are if continuous else sl.solve_discrete_are
    worst = 0.0
    # SciPy's small LAPACK calls run 4x slower with OpenBLAS threads on a loaded machine.
    with threadpool_limits(1):
        pairs = [(solve(a, b, q, r), reference(a, b, q, r))
                 for a, b, q, r in _problems(continuous, seed=20261215 + continuous)]
    for (x, ev, k), xs in pairs:
        err = np.linalg.norm(x - xs) / np.linalg.norm(xs)
        assert err <= RTOL, (err, x, xs)
        worst = max(worst, err)
        bound = -1e-12 if continuous else 1.0
        assert (ev.real.max() if continuous else np.abs(ev).max()) < bound
    print(f"{'care' if continuous else 'dare'}: worst relative difference {worst:.2e}")


def test_result_shape_and_verification() -> None:
    a = np.array([[1.0, 1.0], [0.0, 1.0]])
    b = np.array([0.5, 1.0])  # a vector is one input column
    res = dare(a, b, np.eye(2), 1.0)
    assert isinstance(res, RiccatiResult) and isinstance(res.verification, Verification)
    x, ev, g = res
    assert x.shape == (2, 2) and ev.shape == (2,) and g.shape == (1, 2)
    v = res.verification
    assert v.relative_residual < 1e-14 and v.closed_loop < 1.0 and v.min_eigenvalue > 0
    k, s, e = dlqr(a, b, np.eye(2), 1.0)
    np.testing.assert_allclose(k, g, rtol=1e-15)
    np.testing.assert_allclose(s, x, rtol=1e-15)
    np.testing.assert_allclose(np.sort_complex(e), np.sort_complex(np.linalg.eigvals(a - b[:, None] @ k)), atol=1e-12)
    k, s, e = lqr(a, b, np.eye(2), 1.0)
    np.testing.assert_allclose(s, sl.solve_continuous_are(a, b[:, None], np.eye(2), np.eye(1)), rtol=1e-12)
    assert np.all(e.real < 0)
    x32 = dare(a, b, np.eye(2), 1.0, dtype="f32")[0]
    np.testing.assert_allclose(x32, x, rtol=1e-5)


def test_closed_forms() -> None:
    e = 1e-6
    t = np.sqrt(1 + e * e)
    x12 = 1 / (2 + t)
    x = care(np.diag([1.0, -2.0]), np.array([[e], [0.0]]), np.ones((2, 2)), 1.0)[0]
    want = np.array([[(1 + t) / e**2, x12], [x12, (1 - e * e * x12 * x12) / 4]])
    assert np.abs(x - want).max() / np.abs(want).max() < 1e-12
    r = 1e6
    q = np.array([[9.0, 6.0], [6.0, 4.0]])
    x = dare(np.array([[4.0, 3.0], [-4.5, -3.5]]), np.array([[1.0], [-1.0]]), q, r)[0]
    np.testing.assert_allclose(x, (1 + np.sqrt(1 + 4 * r)) / 2 * q, rtol=1e-11)


def test_residual_only_check_would_pass_the_other_solution() -> None:
    # Scalar a = 2, q = 1: x^2 - 4x - 1 = 0; 2 + sqrt 5 is stabilizing, 2 - sqrt 5 is not.
    a, b, q, r = [[2.0]], [[1.0]], [[1.0]], [[1.0]]
    good = verify_dare(a, b, q, r, [[2 + np.sqrt(5)]])
    assert good.closed_loop < 1
    with pytest.raises(RiccatiError, match="X >= 0|closed-loop"):
        verify_dare(a, b, q, r, [[2 - np.sqrt(5)]])
    # Continuous a = 1, q = 0: X = 0 solves it exactly and is >= 0, but is not stabilizing.
    with pytest.raises(RiccatiError, match="closed-loop"):
        verify_care([[1.0]], [[1.0]], [[0.0]], [[1.0]], [[0.0]])
    assert abs(care([[1.0]], [[1.0]], [[0.0]], [[1.0]])[0][0, 0] - 2.0) < 1e-14


def test_no_stabilizing_solution() -> None:
    with pytest.raises(RiccatiError, match="not stabilizable"):
        dare(np.diag([2.0, 0.5]), [[0.0], [1.0]], np.eye(2), 1.0)
    with pytest.raises(RiccatiError, match="not detectable"):
        dare(np.diag([1.0, 0.5]), [[1.0], [1.0]], np.diag([0.0, 1.0]), 1.0)
    with pytest.raises(RiccatiError, match="not detectable"):
        lqr(np.diag([0.0, -1.0]), [[1.0], [1.0]], np.diag([0.0, 1.0]), 1.0)


@pytest.mark.parametrize("args, match", [
    (dict(A=np.ones((2, 3))), "A: expected a square matrix"),
    (dict(B=np.ones((3, 1))), r"B: expected shape \(2, m\)"),
    (dict(Q=np.ones((3, 3))), r"Q: expected shape \(2, 2\)"),
    (dict(R=np.eye(2)), r"R: expected shape \(1, 1\)"),
    (dict(A=[[np.nan, 0.0], [0.0, 0.5]]), "A holds NaN"),
    (dict(R=[[0.0]]), "R is not positive definite"),
    (dict(Q=-np.eye(2)), "Q is not positive semidefinite"),
    (dict(Q=[[1.0, 1.0], [0.0, 1.0]]), "Q is not symmetric"),
    (dict(A="x"), "A: not an array of numbers"),
    (dict(A=np.eye(17), B=np.ones((17, 1)), Q=np.eye(17)), "17 states given, allowed 1 to 16"),
    (dict(B=np.ones((2, 5)), R=np.eye(5)), "5 inputs given, allowed 1 to 4"),
])
def test_bad_input_names_the_argument(args: dict[str, object], match: str) -> None:
    base: dict[str, object] = dict(A=np.diag([0.9, 0.5]), B=[[1.0], [1.0]], Q=np.eye(2), R=1.0)
    base.update(args)
    with pytest.raises(ValueError, match=match):
        dlqr(base["A"], base["B"], base["Q"], base["R"])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="dtype"):
        dare(np.eye(1) * 0.5, [[1.0]], [[1.0]], [[1.0]], dtype="f16")
