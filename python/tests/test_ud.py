"""The U-D library through Python: agreement with dense formulas and FilterPy, the gate,
pickling, the batch call, and bad input."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from ufss.ud import CovarianceError, ConventionalFilter, JosephFilter, MAX_STATES, UDFilter, factorize

ALL = [UDFilter, ConventionalFilter, JosephFilter]


def spd(n: int, rng: np.random.Generator) -> np.ndarray:
    a = rng.uniform(-1, 1, (n, n))
    return a @ a.T + n / 4 * np.eye(n)


@pytest.mark.parametrize("cls", ALL)
@pytest.mark.parametrize("n", [1, 3, 7, 12, 16])
def test_cycle_matches_dense_formulas(cls: type, n: int) -> None:
    rng = np.random.default_rng(n)
    p0 = spd(n, rng)
    x0 = rng.normal(size=n)
    phi = rng.uniform(-0.5, 0.5, (n, n))
    g = rng.normal(size=(n, 2)) if n >= 2 else np.ones((1, 1))
    q = np.array([0.3, 0.7])[: g.shape[1]]
    h = rng.normal(size=n)
    z, r = 0.7, 0.4
    f = cls(x0, p0)
    f.predict(phi, g, q)
    accepted, y, s = f.update(z, h, r)
    xp = phi @ x0
    pp = phi @ p0 @ phi.T + g @ np.diag(q) @ g.T
    s_want = h @ pp @ h + r
    k = pp @ h / s_want
    y_want = z - h @ xp
    assert accepted is True
    assert y == pytest.approx(y_want, rel=1e-12, abs=1e-12)
    assert s == pytest.approx(s_want, rel=1e-12)
    np.testing.assert_allclose(f.x, xp + k * y_want, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(f.P, pp - np.outer(k, h @ pp), rtol=1e-10, atol=1e-12 * np.abs(pp).max())
    assert f.x.dtype == np.float64 and f.x.shape == (n,)
    assert f.P.shape == (n, n)


def test_properties_of_the_factors() -> None:
    rng = np.random.default_rng(1)
    p = spd(5, rng)
    f = UDFilter(np.zeros(5), p)
    u, d = f.U, f.D
    assert u.shape == (5, 5) and d.shape == (5,)
    np.testing.assert_array_equal(np.diag(u), np.ones(5))
    np.testing.assert_array_equal(np.tril(u, -1), np.zeros((5, 5)))
    assert (d > 0).all()
    np.testing.assert_allclose(u @ np.diag(d) @ u.T, p, rtol=1e-12)
    v = rng.normal(size=5)
    assert f.variance_along(v) == pytest.approx(v @ p @ v, rel=1e-12)
    for cls in (ConventionalFilter, JosephFilter):
        with pytest.raises(AttributeError, match="U-D factors"):
            _ = cls(np.zeros(5), p).U


def test_f32_filter_runs_in_single_precision() -> None:
    f = UDFilter(np.zeros(2), np.eye(2) * 0.1, dtype="f32")
    assert f.dtype == "f32"
    np.testing.assert_array_equal(f.D, np.float32(0.1))
    f.update(1.0, np.array([1.0, 0.0]), 0.3)
    # Every output is exactly an f32 value widened to f64.
    assert (f.x.astype(np.float32).astype(np.float64) == f.x).all()


def test_matches_filterpy_over_a_sequence() -> None:
    filterpy = pytest.importorskip("filterpy.kalman")
    rng = np.random.default_rng(7)
    n, m = 7, 3
    phi = 0.95 * np.eye(n) + rng.uniform(-0.01, 0.01, (n, n))
    g = np.zeros((n, 2))
    g[0, 0] = g[3, 1] = 1.0
    q = np.array([1e-2, 2e-2])
    h = np.zeros((m, n))
    h[0, 4] = h[1, 2] = h[2, 1] = 1.0
    r = np.array([0.1, 0.01, 0.02])
    kf = filterpy.KalmanFilter(dim_x=n, dim_z=m)
    kf.F, kf.Q, kf.H, kf.R = phi, g @ np.diag(q) @ g.T, h, np.diag(r)
    kf.P, kf.x = np.eye(n), np.zeros((n, 1))
    fs = [cls(np.zeros(n), np.eye(n)) for cls in ALL]
    for _ in range(200):
        z = rng.normal(size=m)
        kf.predict()
        kf.update(z)
        for f in fs:
            f.predict(phi, g, q)
            f.update(z, h, r)
    for f in fs:
        np.testing.assert_allclose(f.x, kf.x.ravel(), rtol=1e-9, atol=1e-11)
        np.testing.assert_allclose(f.P, kf.P, rtol=1e-9, atol=1e-12)


def test_correlated_noise_matches_batch_formula() -> None:
    rng = np.random.default_rng(3)
    n = 4
    p = spd(n, rng)
    h = rng.normal(size=(2, n))
    rr = np.array([[0.5, 0.2], [0.2, 0.4]])
    z = np.array([0.3, -0.2])
    f = UDFilter(np.zeros(n), p)
    f.update(z, h, rr)
    s = h @ p @ h.T + rr
    k = p @ h.T @ np.linalg.inv(s)
    np.testing.assert_allclose(f.P, p - k @ h @ p, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(f.x, k @ z, rtol=1e-10, atol=1e-12)
    g = rng.normal(size=(n, 2))
    qq = np.array([[0.3, 0.1], [0.1, 0.2]])
    f2 = UDFilter(np.zeros(n), p)
    f2.predict(np.eye(n), g, qq)
    np.testing.assert_allclose(f2.P, p + g @ qq @ g.T, rtol=1e-10)


@pytest.mark.parametrize("cls", ALL)
def test_gate_rejection_changes_nothing(cls: type) -> None:
    f = cls(np.array([0.1, 0.2]), np.eye(2))
    x, p = f.x, f.P
    accepted, y, s = f.update(100.0, np.array([1.0, 0.0]), 0.5, gate=3.0)
    assert accepted is False and y**2 > 9 * s
    np.testing.assert_array_equal(f.x, x)
    np.testing.assert_array_equal(f.P, p)
    acc, ys, ss = f.update(np.array([0.2, 100.0]), np.eye(2), np.array([0.5, 0.5]), gate=3.0)
    assert acc.tolist() == [True, False]
    assert ys.shape == ss.shape == (2,)


def test_markov_drives_variance_to_sigma_squared() -> None:
    f = UDFilter(np.array([1.0, 2.0]), np.array([[9.0, 1.0], [1.0, 1.0]]))
    for _ in range(2000):
        f.markov([0], 10.0, 2.0, 1.0)
    np.testing.assert_allclose(f.P, [[4.0, 0.0], [0.0, 1.0]], atol=1e-9)
    assert abs(f.x[0]) < 1e-80
    f.markov([0, 1], [np.inf, 0.0], [1.0, 3.0], 1.0)
    assert f.P[1, 1] == pytest.approx(9.0)


@pytest.mark.parametrize("cls", ALL)
@pytest.mark.parametrize("dtype", ["f64", "f32"])
def test_pickle_round_trip_is_exact(cls: type, dtype: str) -> None:
    rng = np.random.default_rng(5)
    f = cls(rng.normal(size=4), spd(4, rng), dtype=dtype)
    f.update(0.3, rng.normal(size=4), 0.2)
    g = pickle.loads(pickle.dumps(f))
    assert type(g) is cls and g.dtype == dtype
    np.testing.assert_array_equal(g.x, f.x)
    np.testing.assert_array_equal(g.P, f.P)
    if cls is UDFilter:
        np.testing.assert_array_equal(g.U, f.U)
        np.testing.assert_array_equal(g.D, f.D)


@pytest.mark.parametrize("cls", ALL)
def test_batch_run_equals_step_by_step(cls: type) -> None:
    rng = np.random.default_rng(11)
    n, m, steps = 5, 2, 50
    phi = np.eye(n) + 0.05 * rng.normal(size=(steps, n, n))
    g = rng.normal(size=(n, 2))
    q = np.array([0.01, 0.02])
    h = rng.normal(size=(m, n))
    r = np.array([0.2, 0.3])
    z = rng.normal(size=(steps, m))
    valid = rng.uniform(size=(steps, m)) > 0.2
    a, b = cls(np.zeros(n), np.eye(n)), cls(np.zeros(n), np.eye(n))
    out = a.run(phi, g, q, z, h, r, gate=5.0, valid=valid, store_P=True)
    for k in range(steps):
        b.predict(phi[k], g, q)
        for j in range(m):
            if valid[k, j]:
                acc, y, s = b.update(z[k, j], h[j], r[j], gate=5.0)
                assert out["accepted"][k, j] == acc
                assert out["y"][k, j] == y and out["S"][k, j] == s
            else:
                assert np.isnan(out["y"][k, j]) and not out["accepted"][k, j]
        np.testing.assert_array_equal(out["x"][k], b.x)
        np.testing.assert_array_equal(out["P"][k], b.P)
        np.testing.assert_allclose(out["P_diag"][k], np.diag(b.P), rtol=1e-12)
    np.testing.assert_array_equal(a.x, b.x)
    assert out["x"].shape == (steps, n) and out["accepted"].dtype == bool


def test_ill_conditioned_problem_from_python() -> None:
    # test-problems.md §1 at d = 2^-40 (f64) and 2^-17 (f32).
    for d, dtype, tol in ((2.0**-40, "f64", 1e-3), (2.0**-17, "f32", 5e-3)):
        f = UDFilter(np.array([1.0, 1.0, -1.0]), np.eye(3), dtype=dtype)
        f.update(np.zeros(2), np.array([[1, 1, 1], [1, 1, 1 + d]], float), np.array([d * d, d * d]))
        assert (f.D > 0).all()
        exact = 5 * d * d / (3 * (8 + 2 * d + 2 * d * d))
        v = np.ones(3) / np.sqrt(3)
        assert abs(f.variance_along(v) - exact) / exact < tol
    c = ConventionalFilter(np.array([1.0, 1.0, -1.0]), np.eye(3), dtype="f32")
    d = 2.0**-13
    c.update(0.0, np.ones(3), d * d)
    x, p = c.x, c.P
    with pytest.raises(CovarianceError, match="positive definiteness"):
        c.update(0.0, np.array([1, 1, 1 + d]), d * d)
    np.testing.assert_array_equal(c.P, p)
    np.testing.assert_array_equal(c.x, x)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda f: f.predict(np.eye(2), np.ones((3, 1)), [0.1]), r"Phi: expected shape \(3, 3\), got \(2, 2\)"),
        (lambda f: f.predict(np.eye(3), np.ones((2, 1)), [0.1]), r"G: expected shape"),
        (lambda f: f.predict(np.eye(3), np.ones((3, 1)), [0.1, 0.2]), r"q: expected shape"),
        (lambda f: f.predict(np.eye(3), np.ones((3, 1)), [-0.1]), r"q: element 0 must be >= 0"),
        (lambda f: f.predict(np.full((3, 3), np.nan), np.ones((3, 1)), [0.1]), r"Phi: element 0 is NaN"),
        (lambda f: f.predict(np.eye(3), np.ones((3, 4)), np.ones(4)), r"G: 4 given, at most 3"),
        (lambda f: f.update(np.nan, np.ones(3), 1.0), r"z: element 0 is NaN"),
        (lambda f: f.update("abc", np.ones(3), 1.0), r"z: not an array of numbers"),
        (lambda f: f.predict(None, np.ones((3, 1)), [0.1]), r"Phi: expected shape \(3, 3\)"),
        (lambda f: f.update(1.0, np.array([1.0, np.inf, 0.0]), 1.0), r"h: element 1 is NaN or infinite"),
        (lambda f: f.update(1.0, np.ones(3), 0.0), r"r: element 0 must be > 0"),
        (lambda f: f.update(1.0, np.ones(2), 1.0), r"h: expected shape \(3,\)"),
        (lambda f: f.update([1.0, 2.0], np.ones((2, 3)), [1.0]), r"r: expected shape"),
        (lambda f: f.update(1.0, np.ones(3), 1.0, gate=0.0), r"gate: element 0 must be > 0"),
        (lambda f: f.update([1.0, 1.0], np.ones((2, 3)), [[1.0, 2.0], [2.0, 1.0]]), r"r: not positive definite"),
        (lambda f: f.markov([3], 1.0, 1.0, 1.0), r"indices: 3 is not a state index"),
        (lambda f: f.markov([0, 0], 1.0, 1.0, 1.0), r"indices: state index 0 is out of range or repeated"),
        (lambda f: f.markov([0], -1.0, 1.0, 1.0), r"tau: element 0 must be >= 0"),
        (lambda f: f.run(np.eye(3), np.ones((3, 1)), [0.1], np.array([[1.0], [np.nan]]), np.ones((1, 3)), [1.0]), r"step 1: z: element 0 is NaN"),
        (lambda f: f.run(np.eye(3), np.ones((3, 1)), [0.1], np.ones((4, 2)), np.ones((2, 3)), [1.0, -1.0]), r"r: element 1 must be > 0"),
        (lambda f: f.run(np.eye(3), np.ones((3, 1)), np.array([[0.1], [-0.1]]), np.ones((2, 1)), np.ones((1, 3)), [1.0]), r"q: element 1 must be >= 0"),
    ],
)
@pytest.mark.parametrize("cls", ALL)
def test_bad_input_raises_value_error_and_changes_nothing(cls: type, call, match: str) -> None:
    f = cls(np.array([0.1, 0.2, 0.3]), np.eye(3))
    x, p = f.x, f.P
    with pytest.raises(ValueError, match=match):
        call(f)
    if "step 1" not in match:
        np.testing.assert_array_equal(f.x, x)
        np.testing.assert_array_equal(f.P, p)


@pytest.mark.parametrize(
    "args, match",
    [
        ((np.zeros(2), np.array([[1.0, 2.0], [2.0, 1.0]])), r"P: not positive definite"),
        ((np.zeros(2), np.array([[1.0, 0.5], [0.4, 1.0]])), r"P: not symmetric at \(0, 1\)"),
        ((np.zeros(2), np.eye(3)), r"P: expected shape \(2, 2\), got \(3, 3\)"),
        ((np.zeros(2), np.ones((2, 3))), r"P: expected shape"),
        ((np.zeros((2, 2)), np.eye(2)), r"x: expected shape"),
        ((np.zeros(MAX_STATES + 1), np.eye(MAX_STATES + 1)), r"x: expected shape \(n,\) with 1 <= n <= 16"),
        ((np.array([np.nan, 0.0]), np.eye(2)), r"x: element 0 is NaN"),
    ],
)
@pytest.mark.parametrize("cls", ALL)
def test_bad_construction(cls: type, args: tuple, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        cls(*args)


def test_unknown_dtype() -> None:
    with pytest.raises(ValueError, match=r"dtype: 'f16' is not one of 'f64', 'f32'"):
        UDFilter(np.zeros(2), np.eye(2), dtype="f16")


def test_factorize() -> None:
    rng = np.random.default_rng(2)
    p = spd(6, rng)
    u, d = factorize(p)
    np.testing.assert_allclose(u @ np.diag(d) @ u.T, p, rtol=1e-12)
    assert np.allclose(np.tril(u, -1), 0) and np.all(np.diag(u) == 1) and np.all(d > 0)
    with pytest.raises(ValueError, match=r"P: not positive definite \(U-D pivot 0"):
        factorize(np.array([[1.0, 2.0], [2.0, 1.0]]))
    with pytest.raises(ValueError, match="square"):
        factorize(np.ones((2, 3)))


@pytest.mark.parametrize("dtype,np_dtype", [("f64", np.float64), ("f32", np.float32)])
def test_results_come_in_the_filters_word(dtype: str, np_dtype: type) -> None:
    f = UDFilter(np.zeros(3), np.eye(3), dtype=dtype)
    f.predict(np.eye(3), np.eye(3)[:, :1], [0.1])
    acc, y, s = f.update(np.array([0.5, -0.2]), np.eye(3)[:2], np.array([0.1, 0.2]))
    assert acc.dtype == bool and y.dtype == np_dtype and s.dtype == np_dtype
    for a in (f.x, f.P, f.U, f.D):
        assert a.dtype == np_dtype
    out = f.run(np.eye(3), np.eye(3)[:, :1], [0.1], np.zeros((4, 2)), np.eye(3)[:2], [0.1, 0.2])
    assert {k: v.dtype for k, v in out.items()} == {
        "x": np_dtype, "P_diag": np_dtype, "y": np_dtype, "S": np_dtype, "accepted": bool}
    c = ConventionalFilter(np.zeros(2), np.eye(2), dtype=dtype)
    assert c.x.dtype == np_dtype and c.P.dtype == np_dtype


def test_bad_update_leaves_the_filter_unchanged_and_names_the_argument() -> None:
    f = UDFilter(np.zeros(3), np.eye(3))
    x, u, d = f.x, f.U, f.D
    with pytest.raises(ValueError, match="r"):
        f.update(np.array([0.5, -0.2]), np.eye(3)[:2], np.array([0.1, 0.0]))
    with pytest.raises(ValueError, match="h: expected shape"):
        f.update(np.array([0.5, -0.2]), np.eye(3), np.array([0.1, 0.1]))
    with pytest.raises(ValueError, match="z"):
        f.update(np.array([np.nan, -0.2]), np.eye(3)[:2], np.array([0.1, 0.1]))
    with pytest.raises(ValueError, match="at most 3 dimensions"):
        f.predict(np.zeros((1, 1, 1, 3)), np.eye(3)[:, :1], [0.1])
    assert (f.x == x).all() and (f.U == u).all() and (f.D == d).all()


def test_vector_update_beyond_the_stack_buffer_equals_scalar_updates() -> None:
    # 20 measurements (over the 16 kept on the stack) give the same as 20 scalar updates.
    rng = np.random.default_rng(3)
    h = rng.normal(size=(20, 3))
    z, r = rng.normal(size=20), rng.uniform(0.5, 1.0, 20)
    a, b = UDFilter(np.zeros(3), np.eye(3)), UDFilter(np.zeros(3), np.eye(3))
    acc, y, s = a.update(z, h, r)
    for k in range(20):
        ok, yk, sk = b.update(float(z[k]), h[k], float(r[k]))
        assert (ok, yk, sk) == (acc[k], y[k], s[k])
    assert (a.x == b.x).all() and (a.U == b.U).all() and (a.D == b.D).all()


def _step(f: UDFilter, k: int) -> tuple:
    phi = np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.1], [0.0, 0.0, 0.9]])
    f.predict(phi, np.eye(3)[:, :1], [0.01])
    return f.update(np.array([0.3 * k, -0.1 * k]), np.eye(3)[:2], np.array([0.1, 0.2]))


@pytest.mark.parametrize("dtype", ["f64", "f32"])
def test_update_results_are_never_overwritten_by_a_later_call(dtype: str) -> None:
    # A result still referred to (the tuple, one array, a view of it) keeps its values; a
    # dropped one may be recycled, and then holds exactly what a fresh one would.
    f = UDFilter(np.zeros(3), np.eye(3), dtype=dtype)
    ref = UDFilter(np.zeros(3), np.eye(3), dtype=dtype)
    kept = []
    for k in range(12):
        got, want = _step(f, k), _step(ref, k)
        kept.append(want)  # never dropped: every result of `ref` is a new tuple
        assert all(
            (a == b).all() and a.dtype == b.dtype and a.shape == b.shape for a, b in zip(got, want))
        if k % 4 == 1:
            held = got
        elif k % 4 == 2:
            view = got[1][:]
        elif k % 4 == 3:
            got[2].shape = (1, 2)  # reshaped in place, then dropped
        del got
    assert len({id(t) for t in kept}) == len(kept)
    snapshot = [a.copy() for a in held]
    v = view.copy()
    for k in range(3):
        _step(f, k)
    assert all((a == b).all() for a, b in zip(held, snapshot)) and (view == v).all()
    acc, y, s = _step(f, 0)
    assert acc.shape == y.shape == s.shape == (2,) and acc.dtype == bool


def test_arguments_in_any_layout_give_the_same_step() -> None:
    # Contiguous float64 arrays are read in place, anything else copied: same results.
    rng = np.random.default_rng(5)
    phi = np.eye(4) + 0.01 * rng.normal(size=(4, 4))
    g, q = rng.normal(size=(4, 2)), np.array([0.01, 0.02])
    h, z, r = rng.normal(size=(3, 4)), rng.normal(size=3), np.array([0.1, 0.2, 0.3])
    layouts = [
        (phi, g, q, z, h, r),
        (np.asfortranarray(phi), np.asfortranarray(g), q.tolist(), z.astype(">f8"),
         h[::-1][::-1], np.repeat(r, 2)[::2]),
        (phi.tolist(), g.astype(">f8"), np.repeat(q, 3)[::3], np.repeat(z, 2)[::2],
         np.asfortranarray(h), r.astype(">f8")),
    ]
    results = []
    for phi_, g_, q_, z_, h_, r_ in layouts:
        f = UDFilter(np.zeros(4), np.eye(4))
        f.predict(phi_, g_, q_)
        results.append((f.update(z_, h_, r_), f.x, f.U, f.D))
    for out, x, u, d in results[1:]:
        assert all((a == b).all() for a, b in zip(out, results[0][0]))
        assert (x == results[0][1]).all() and (u == results[0][2]).all() and (d == results[0][3]).all()
