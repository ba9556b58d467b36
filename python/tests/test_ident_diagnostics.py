"""Issue #12 items 4-10: lock-out recovery, whiteness, validate, linearize --out."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ufss import ident_diagnostics as dg
from ufss.identify import identify, simulate_log


def _ufss(*args: str) -> subprocess.CompletedProcess[str]:
    code = "import sys; from ufss import cli; sys.exit(cli.main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True)


def test_whiteness_matches_a_numpy_reference() -> None:
    rng = np.random.default_rng(1)
    e = rng.standard_normal(500)
    w = dg.whiteness(e, 10)
    x = e - e.mean()
    full = np.correlate(x, x, "full")[len(x) - 1:] / (x @ x)
    assert np.allclose(w["acf"], full[:11], atol=1e-12)
    n = len(e)
    q = n * (n + 2) * sum(full[k] ** 2 / (n - k) for k in range(1, 11))
    assert w["ljung_box"] == pytest.approx(q, rel=1e-12)
    assert w["white"] is True
    # An AR(1) with coefficient 0.8 is coloured; its inflation is near (1 + a) / (1 - a) = 9.
    ar = np.zeros(5000)
    for k in range(1, 5000):
        ar[k] = 0.8 * ar[k - 1] + rng.standard_normal()
    wa = dg.whiteness(ar, 20)
    assert wa["white"] is False and 6.0 < wa["inflation"] < 10.0


def test_sandwich_reduces_to_the_model_covariance_and_grows_with_colour() -> None:
    """Linear least squares eps = y - X p (psi = -X): with white unit-variance residuals the
    sandwich equals (X'X)^-1 up to sampling error; with AR(1) residuals (a = 0.8) and an
    AR(1) regressor (0.8) the variance of the estimate is about (1 + a b) / (1 - a b) = 4.6
    times larger (the long-run variance of the score), and the sandwich finds it."""
    rng = np.random.default_rng(3)
    n = 20000

    def ar(a: float) -> np.ndarray:
        x = np.zeros(n)
        w = rng.standard_normal(n) * np.sqrt(1 - a * a)
        for k in range(1, n):
            x[k] = a * x[k - 1] + w[k]
        return x

    x = ar(0.8)
    psi = -x[:, None, None]
    white = dg.sandwich(rng.standard_normal(n)[:, None], psi)
    assert white["factor"][0] == pytest.approx(1.0, abs=0.1)
    assert white["model_covariance"][0, 0] == pytest.approx(1.0 / (x @ x), rel=1e-9)
    col = dg.sandwich(ar(0.8)[:, None], psi)
    assert col["factor"][0] ** 2 == pytest.approx((1 + 0.64) / (1 - 0.64), rel=0.25)
    assert col["lag"] > 5
    # The prior bounds a parameter the data do not inform.
    none = dg.sandwich(rng.standard_normal(n)[:, None], np.zeros((n, 1, 1)),
                       prior_sigma=np.array([2.0]))
    assert np.sqrt(none["covariance"][0, 0]) == pytest.approx(2.0)


def test_robust_sigma_is_the_filters_on_an_exact_model_and_larger_under_model_error(
        tmp_path: Path) -> None:
    log = tmp_path / "exact.csv"
    simulate_log("ufss_depth_vehicle", log, duration_s=600.0, seed=2)
    r = identify(log, "ufss_depth_vehicle")
    assert r.uncertainty == "robust"
    for n in r.names:  # the filter's sigma (with the parameter noise) is the larger here
        assert r.diagnostics["robust"]["sigma_sandwich"][n] < r.sigma_filter[n]
        assert r.sigma[n] == r.sigma_filter[n]
    # The glider's coloured, closed-loop compass residuals: the sandwich widens A11 and B12.
    g = identify("glider_comet", "glider_heading", format="glider_comet", trim="mean",
                 gate_sigma=None)
    assert g.sigma["A11"] > 1.5 * g.sigma_filter["A11"]
    assert g.sigma["B12"] > 1.5 * g.sigma_filter["B12"]
    assert all(g.sigma[n] >= g.sigma_filter[n] for n in g.names)
    f = identify(log, "ufss_depth_vehicle", uncertainty="filter")
    assert f.sigma == f.sigma_filter == r.sigma_filter and f.estimate == r.estimate
    with pytest.raises(Exception, match="uncertainty 'x': allowed robust, filter"):
        identify(log, "ufss_depth_vehicle", uncertainty="x")


def test_chi2_quantile_against_scipy() -> None:
    stats = pytest.importorskip("scipy.stats")
    for dof in (3, 10, 20, 40):
        assert dg.chi2_quantile(0.99, dof) == pytest.approx(stats.chi2.ppf(0.99, dof), rel=0.01)


def test_consistency_of_runs() -> None:
    c = np.diag([0.01, 0.04])
    ok = dg.consistency([[1.0, 2.0], [1.05, 2.1]], [c, c])
    assert ok["consistent"] and ok["dof"] == 2
    bad = dg.consistency([[1.0, 2.0], [2.0, 2.0]], [c, c])
    assert not bad["consistent"] and bad["sigma_scale"] > 3


@pytest.fixture(scope="module")
def remus(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("remus")
    model = d / "remus.toml"
    r = _ufss("linearize", "remus100", "--speed", "1.45m/s", "--depth", "4m", "--depth-model",
              "--out", str(model))
    assert r.returncode == 0, r.stderr
    assert "nan" not in r.stdout.lower()
    log = d / "log.csv"
    simulate_log(model, log, duration_s=600, seed=3)
    return model, log


def test_linearize_model_file_round_trip(remus: tuple[Path, Path]) -> None:
    model, log = remus
    import tomllib

    truth = tomllib.loads(model.read_text())["parameters"]
    res = identify(log, model)
    for n in ("A12", "A13"):
        err = res.estimate[n] - truth[n]["initial"]
        assert abs(err) < 3 * res.sigma[n], (n, res.estimate[n], truth[n]["initial"])
    assert res.diagnostics["whiteness"]["pitch"]["white"]


def test_validate_fit_matches_a_hand_computation(remus: tuple[Path, Path],
                                                 tmp_path: Path) -> None:
    model, log = remus
    res = identify(log, model, fixed=True, holdout=0.0, horizon_s=5.0)
    assert res.names == []
    for k, o in enumerate(res.raw["outputs"]):
        z = np.asarray(res.raw["measured"][k])
        for kind in ("simulation", "prediction"):
            yh = np.asarray(res.raw["fit"][kind][k])
            ok = np.isfinite(z) & np.isfinite(yh)
            hand = 100 * (1 - np.linalg.norm(z[ok] - yh[ok]) / np.linalg.norm(z[ok] - z[ok].mean()))
            assert res.fit[kind]["used"][o] == pytest.approx(hand, rel=1e-9)
    out = tmp_path / "v"
    r = _ufss("validate", str(log), "--model", str(model), "--out", str(out))
    assert r.returncode == 0, r.stderr
    doc = json.loads((out / "estimate.json").read_text())
    assert doc["parameters"] == {} and (out / "fit.png").exists()
    assert doc["fit"]["horizon_s"] <= 10.0


def test_lockout_is_reported_and_recovered(remus: tuple[Path, Path], tmp_path: Path) -> None:
    """REMUS data, the UFSS model as nominal: without re-initialization the depth output is
    locked out (80 % rejected); with the default it recovers and says so."""
    _, log = remus
    from ufss import data

    text = data.resolve("models", "ufss_depth_vehicle").read_text()
    off = tmp_path / "off.toml"
    off.write_text(text.replace("gate_sigma = 4.0", "gate_sigma = 4.0\nreinit_after = 0", 1))
    locked = identify(log, off)
    assert locked.diagnostics["status"] == "locked_out"
    assert locked.rejected_by_output["depth"] > 0.5 * 480
    r = _ufss("identify", str(log), "--model", "ufss_depth_vehicle", "--out",
              str(tmp_path / "on"), "--no-plot")
    assert r.returncode == 0, r.stderr
    assert "warning: the filter locked out on depth and re-initialized" in r.stderr
    doc = json.loads((tmp_path / "on" / "estimate.json").read_text())
    assert doc["status"] == "warnings"
    assert doc["reinit_times"]["depth"]
    assert doc["rejected_by_output"]["depth"] < 0.3 * 480
    codes = {w["code"] for w in doc["warnings"]}
    assert {"reinitialized", "coloured"} <= codes


def test_delay_is_recovered(tmp_path: Path) -> None:
    """A log whose commands lead the response by 3 s (3 fine steps of ufss_depth): the
    prediction-error grid picks 3 steps."""
    import pandas as pd

    from ufss.ident_delay import estimate_delay, on_grid_columns

    log = tmp_path / "log.csv"
    simulate_log("ufss_depth", log, duration_s=400, seed=5, excitation="prbs")
    df = pd.read_csv(log)
    u = df["elevator_deg"].to_numpy()
    df["elevator_deg"] = np.concatenate([u[3:], np.full(3, u[-1])])
    est = estimate_delay(on_grid_columns(df, 1.0), "ufss_depth", max_steps=6)
    assert est["steps"] == 3, est
    assert est["criterion"][3] < min(c for k, c in enumerate(est["criterion"]) if k != 3)


def _fractional_delay_log(tmp_path: Path, delay_s: float = 2.5) -> "Any":
    """A 1 s log of ufss_depth_vehicle whose logged command leads the response by 2.5 s:
    simulated on a 0.1 s grid (square wave switching every 30 s), the response sampled at
    t + 0.5 s and the command at t + 0.5 s + delay, so that the logged command switches on
    the 1 s grid while the vehicle sees it 2.5 steps later (mid-step)."""
    import pandas as pd

    from ufss.identify import model_path

    fine = tmp_path / "fine.toml"
    fine.write_text(model_path("ufss_depth_vehicle").read_text()
                    .replace("fine_steps = 5 ", "fine_steps = 50 "))
    sim = simulate_log(fine, None, duration_s=900.0, seed=3, excitation="square",
                       amplitude=0.5, period_s=60.0)
    u = np.asarray(sim["u"]["elevator"])
    z = {k: np.asarray(v) for k, v in sim["z"].items()}
    lead = int(round((0.5 + delay_s) / 0.1))
    j = np.arange((len(u) - lead - 10) // 10)
    return pd.DataFrame({"t_s": j.astype(float), "elevator_deg": u[10 * j + lead],
                         "depth_ft": z["depth"][10 * j + 5], "pitch_deg": z["pitch"][10 * j + 5],
                         "pitch_rate_dps": z["pitch_rate"][10 * j + 5]})


def test_fractional_delay_is_recovered_and_used(tmp_path: Path) -> None:
    """A known 2.5-step delay on a 1 s grid: the whole-step grid brackets it (2 and 3 are the
    best whole delays), the fractional refinement finds 2.5, and identifying with it beats
    both whole delays (through the strict reader and through the import options)."""
    from ufss.ident_delay import estimate_delay, on_grid_columns
    from ufss.identify import identify

    df = _fractional_delay_log(tmp_path)
    est = estimate_delay(on_grid_columns(df, 1.0), "ufss_depth_vehicle", max_steps=6)
    crit = est["criterion"]
    assert sorted(range(len(crit)), key=crit.__getitem__)[:2] in ([2, 3], [3, 2]), crit
    assert abs(est["steps"] - 2.5) < 0.15, est
    assert min(c for _, c in est["fractional"]) < min(crit)
    res = {d: identify(df, "ufss_depth_vehicle", delay=d) for d in (2.0, 2.5, 3.0)}
    mse = {d: float(np.nanmean(np.concatenate(r.raw["innovations"]) ** 2))
           for d, r in res.items()}
    assert mse[2.5] < min(mse[2.0], mse[3.0]), mse
    raw = df.rename(columns={"t_s": "stamp", "elevator_deg": "fin", "depth_ft": "z_ft"})
    auto = identify(raw, "ufss_depth_vehicle", delay="auto",
                    map="time=stamp:s,elevator=fin:deg,depth=z_ft:ft")
    assert auto.delay is not None and abs(auto.delay["steps"] - 2.5) < 0.15, auto.delay
    assert auto.log is not None


def _pitch_loop_log(seed: int, closed: bool, n: int = 900) -> "Any":
    """ufss_depth_vehicle simulated (Euler, 0.01 s; the model's process noise held over each
    1 s row) under either a pitch feedback u = -0.1 pitch (driven by the disturbances
    alone) or an open-loop +-0.5 deg, 60 s square wave; sensors as the model file says."""
    import tomllib

    import pandas as pd

    from ufss.identify import model_path

    m = tomllib.loads(model_path("ufss_depth_vehicle").read_text())
    a, b = np.array(m["A"]), np.array(m["B"])[:, 0]
    rng = np.random.default_rng(seed)
    x, rows = np.zeros(5), []
    for k in range(n):
        z = x[[4, 2, 1]] + rng.standard_normal(3) * [0.1, 0.05, 0.02]
        u = -0.1 * z[1] if closed else 0.5 * np.sign(np.sin(2 * np.pi * (k + 0.5) / 60))
        rows.append([float(k), u, *z])
        w = np.zeros(5)
        w[0], w[3] = 0.02 * rng.standard_normal(2)
        for _ in range(100):
            x = x + 0.01 * (a @ x + b * u + w)
    return pd.DataFrame(rows, columns=["t_s", "elevator_deg", "depth_ft", "pitch_deg",
                                       "pitch_rate_dps"])


def test_closed_loop_warning_separates_feedback_from_open_loop() -> None:
    """The input-residual cross-correlation at lags <= 0 (MATLAB resid's feedback sign)
    flags a pitch loop driven by disturbances (whose estimates are biased) and not an
    open-loop square wave on the same vehicle."""
    for seed in (0, 1):
        closed = identify(_pitch_loop_log(seed, True), "ufss_depth_vehicle")
        assert closed.diagnostics["measures"]["feedback_z"] > dg.CLOSED_LOOP_WARN
        assert "closed_loop" in {w["code"] for w in closed.warnings}
        open_ = identify(_pitch_loop_log(seed, False), "ufss_depth_vehicle")
        assert open_.diagnostics["measures"]["feedback_z"] < dg.CLOSED_LOOP_WARN
        assert "closed_loop" not in {w["code"] for w in open_.warnings}
        assert abs(open_.estimate["A12"] / -0.822072 - 1) < 0.05
        assert abs(closed.estimate["A12"] / -0.822072 - 1) > 0.3  # what feedback does


def test_clean_logs_raise_no_warning(tmp_path: Path) -> None:
    """The calibrated thresholds: a log of the model itself warns nothing, a 1 %-amplitude
    excitation warns about excitation."""
    for exc in ("square", "prbs", "multisine"):
        log = tmp_path / f"{exc}.csv"
        simulate_log("ufss_depth_vehicle", log, duration_s=600.0, seed=4, excitation=exc)
        r = identify(log, "ufss_depth_vehicle")
        if exc != "square":
            # A PRBS or multisine moving at every row, really held at the row rate: halving
            # the rate changes it, which the rate check cannot tell from a command sampled
            # from a faster one (docs/identifier.md, "The rate check by default"); declared
            # held, it is not run and nothing warns.
            assert [w["code"] for w in r.warnings] == ["rate_sensitive"]
            r = identify(log, "ufss_depth_vehicle", input_hold="zero")
        assert r.warnings == [] and r.diagnostics["status"] == "ok", r.warnings
    weak = tmp_path / "weak.csv"
    simulate_log("ufss_depth_vehicle", weak, duration_s=600.0, seed=1, amplitude=0.005)
    codes = {w["code"] for w in identify(weak, "ufss_depth_vehicle").warnings}
    assert "excitation" in codes


def test_delay_columns_split_the_held_input_per_segment() -> None:
    """u'_k = (1 - f) u_(k-m) + f u_(k-m-1), restarting at each segment with its first
    command; whole delays are plain shifts."""
    from ufss.ident_delay import delay_columns

    cols = {"t_s": np.arange(6.0), "segment": np.array([0, 0, 0, 1, 1, 1.0]),
            "elevator_deg": np.array([1.0, 2, 3, 10, 20, 30]), "depth_ft": np.zeros(6)}
    whole = delay_columns(cols, ["elevator"], 1.0)
    assert whole["elevator_deg"].tolist() == [1, 1, 2, 10, 10, 20]
    frac = delay_columns(cols, ["elevator"], 1.25)
    assert np.allclose(frac["elevator_deg"], [1, 1, 1.75, 10, 10, 17.5])
    assert cols["elevator_deg"].tolist() == [1, 2, 3, 10, 20, 30]  # the input is not changed
    assert frac["t_s"].tolist() == list(range(6))
    with pytest.raises(Exception, match="must be finite and >= 0"):
        delay_columns(cols, ["elevator"], -1.0)
