"""The adaptive-control study (issue #10, item 14): its metrics on crafted signals with known
answers, its inputs (speed missions, truth linearizations, ``linearize --perturb``), its
goals, and ``ufss adapt-study`` end to end on a few runs."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ufss import adapt_metrics as am
from ufss.adapt_study import MODEL_OFF_MIN, ORACLE_MARGIN, goals, study_rows
from ufss.campaign.adapt_kind import speed_mission, truth_perturbation
from ufss.errors import UfssError
from ufss.units import DEG, FT, KN

ROOT = Path(__file__).resolve().parents[2]


def _ufss(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ufss.cli", *args], capture_output=True,
                          text=True, cwd=cwd)


# --- metrics ----------------------------------------------------------------------------

def test_window_is_half_open_and_rms_skips_nan() -> None:
    t = np.arange(10.0)
    m = am.window(t, 2.0, 5.0)
    assert list(np.flatnonzero(m)) == [2, 3, 4]
    assert am.rms([3.0, -4.0, math.nan, 3.0, -4.0], [1, 1, 1, 1, 1]) == pytest.approx(
        math.sqrt(12.5))
    assert math.isnan(am.rms([math.nan], None))


def test_first_order_step_settles_at_tau_ln50_without_overshoot() -> None:
    t = np.arange(0.0, 300.0)
    cmd = np.where(t < 100, 0.0, 50.0)
    tau = 10.0
    y = np.where(t < 100, 0.0, 50.0 * (1.0 - np.exp(-(t - 100.0) / tau)))
    (s,) = am.steps(cmd, am.window(t, 0.0, 300.0))
    assert (s.start, s.end, s.before, s.after) == (100, 300, 0.0, 50.0)
    r = am.step_response(t, y, s)
    assert r.overshoot_percent == 0.0
    # inside the 2 % band from the first sample with exp(-k / tau) <= 0.02: k = 40.
    assert r.settling_s == math.ceil(tau * math.log(50.0)) == 40


def test_overshoot_in_the_step_direction_and_a_step_that_never_settles() -> None:
    t = np.arange(0.0, 20.0)
    cmd = np.where(t < 5, 100.0, 60.0)           # a step down of 40
    y = np.full(20, 60.0)
    y[:5] = 100.0
    y[7] = 52.0                                  # 8 below the new command: 20 % overshoot
    (s,) = am.steps(cmd, am.window(t, 0.0, 20.0))
    r = am.step_response(t, y, s)
    assert r.overshoot_percent == pytest.approx(20.0)
    assert r.settling_s == 3.0                   # inside from sample 8, the step at 5
    y[-1] = 61.0                                 # outside the 0.8 band at the end
    assert am.step_response(t, y, s).settling_s is None
    over, settle, n = am.step_summary(t, y, cmd, am.window(t, 0.0, 20.0))
    assert (over, settle, n) == (pytest.approx(20.0), None, 1)
    assert math.isnan(am.step_summary(t, y, np.zeros(20), am.window(t, 0.0, 20.0))[0])


def test_steps_only_inside_the_window() -> None:
    cmd = np.array([0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0])
    t = np.arange(8.0)
    ss = am.steps(cmd, am.window(t, 3.0, 6.0))
    assert [(s.start, s.end, s.after) for s in ss] == [(4, 6, 2.0)]


def test_fin_rate_and_saturation_time() -> None:
    t = np.arange(0.0, 11.0)
    x = 0.5 * t                                 # 0.5 rad/s throughout
    assert am.rate_rms(t, x, am.window(t, 0.0, 11.0)) == pytest.approx(0.5)
    flag = np.array([0, 1, 1, 0, 0, 1, 0, 0, 0, 0, 1], dtype=float)
    assert am.held_time(t, flag, am.window(t, 0.0, 6.0)) == 3.0
    assert am.held_time(t, flag, am.window(t, 0.0, 11.0)) == 4.0


def test_bryson_limits_of_the_shipped_depth_controller_and_the_lq_cost() -> None:
    lim = am.bryson_limits("ufss_depth")
    assert lim == pytest.approx({"elevator": 25 * DEG, "pitch": 10 * DEG, "depth": 25 * FT})
    head = am.bryson_limits("ufss_heading")
    assert head["yaw_rate"] == pytest.approx(5 * DEG)
    n = 6
    sig = {k: np.full(n, v) for k, v in lim.items()}        # every term at its limit
    sig["depth"] = np.full(n, 2 * lim["depth"])              # depth at twice: 4
    assert am.lq_cost(sig, lim, np.ones(n, bool)) == pytest.approx(1 + 1 + 4)
    with pytest.raises(UfssError, match="no signal for the limit 'pitch'"):
        am.lq_cost({"depth": sig["depth"], "elevator": sig["elevator"]}, lim, np.ones(n, bool))


def test_bryson_limits_refuses_a_bad_key(tmp_path: Path) -> None:
    p = tmp_path / "c.toml"
    p.write_text("[limits]\nelevator_max_furlong = 3\n")
    with pytest.raises(UfssError, match=r"\[limits\] elevator_max_furlong"):
        am.bryson_limits(p)


def test_convergence_time_and_final_error() -> None:
    t = np.arange(0.0, 100.0)
    truth = {"A12": -8.0, "B11": 2.0}
    est = {"A12": -8.0 * (1 - np.exp(-t / 10.0)),            # within 10 % from t = 24
           "B11": np.full(100, 2.1)}                          # 5 % off throughout
    conv, final = am.convergence(t, est, truth, am.window(t, 50.0, 100.0))
    assert conv == math.ceil(10 * math.log(10.0)) == 24
    assert final == pytest.approx(0.05)
    est["B11"] = np.where(t > 90, 3.0, 2.1)                   # leaves the band at the end
    assert am.convergence(t, est, truth, am.window(t, 50.0, 100.0))[0] is None


def test_relative_change_and_wrap() -> None:
    assert am.relative_change({"a": -8.0, "b": 2.0}, {"a": -4.0, "b": 2.2}, ["a", "b"]) == 0.5
    assert am.wrap([3 * math.pi / 2, -3 * math.pi / 2]) == pytest.approx(
        [-math.pi / 2, math.pi / 2])


# --- inputs -----------------------------------------------------------------------------

def test_speed_mission_replaces_the_launch_speed(tmp_path: Path) -> None:
    src = ROOT / "missions" / "adapt_study.toml"
    p = speed_mission(src, 3.5 * KN, tmp_path)
    assert p == tmp_path / "missions" / "adapt_study-3.5kn.toml"
    text = p.read_text()
    assert "speed_kn = 3.5" in text and text.count("speed_kn") == 1
    assert text.replace("speed_kn = 3.5", "speed_kn = 5") == src.read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(src.read_text() + "\n[[command]]\nt_s = 100\nspeed_kn = 4\n")
    with pytest.raises(UfssError, match=r"command\[1\]: sets a speed"):
        speed_mission(bad, 3.5 * KN, tmp_path)


def test_truth_perturbation_scales_the_truth_terms_on_top_of_others() -> None:
    p = truth_perturbation({"truth_scale": 0.6, "elevators.deflection_effectiveness": 2.0,
                            "mass": 0.0})
    assert p == {"damping.linear[4]": 0.6,
                 "elevators.deflection_effectiveness": pytest.approx(1.2)}
    assert truth_perturbation({"truth_scale": 1.0}) == {}


def test_linearize_takes_perturb_and_reduces_exactly(tmp_path: Path) -> None:
    import tomllib

    def model(*extra: str) -> tuple[np.ndarray, np.ndarray]:
        r = _ufss("linearize", "ufss", "--speed", "5kn", "--depth", "100ft", "--depth-model",
                  "--exact", "--json", *extra)
        assert r.returncode == 0, r.stderr
        d = json.loads(r.stdout)
        return np.asarray(d["A"]), np.asarray(d["B"]).ravel()

    A, B = model()
    shipped = tomllib.loads((ROOT / "models" / "ufss_depth_vehicle.toml").read_text())
    assert np.allclose(A, shipped["A"], rtol=1e-5, atol=1e-6)
    assert np.allclose(B, np.asarray(shipped["B"]).ravel(), rtol=1e-4, atol=1e-6)
    _, weak = model("--perturb", "elevators.deflection_effectiveness=0.6")
    assert weak[1] / B[1] == pytest.approx(0.6, rel=1e-2)          # B21: the elevator moment
    out = tmp_path / "m.toml"
    r = _ufss("linearize", "ufss", "--depth-model", "--exact", "--out", str(out))
    assert r.returncode == 0 and "exact reduction" in out.read_text()
    r = _ufss("linearize", "ufss", "--perturb", "damping.linear[9]=2")
    assert r.returncode == 2 and "--perturb" in r.stderr and "Traceback" not in r.stderr
    r = _ufss("linearize", "ufss", "--exact")
    assert r.returncode == 2 and "--exact" in r.stderr


# --- goals ------------------------------------------------------------------------------

def _runs(costs: dict[str, float], off: float, unsafe: int | None = 0) -> pd.DataFrame:
    rows = []
    for i, (c, j) in enumerate(costs.items()):
        rows.append({"run": i, "status": "ok", "scenario": None, "truth_scale": 0.6,
                     "speed": 4 * KN, "controller": c, "completed": True, "model_off": off,
"depth_rms_m": 1.0, "heading_rms_rad": 0.1,
                     "depth_overshoot_percent": 5.0, "depth_settling_s": 60.0,
                     "heading_overshoot_percent": 1.0, "heading_settling_s": 40.0,
                     "elevator_rate_rms_rad_s": 0.01, "rudder_rate_rms_rad_s": 0.01,
                     "elevator_saturated_s": 0.0, "rudder_saturated_s": 0.0, "lq_cost": 2 * j,
                     "lq_cost_depth": j, "lq_cost_heading": j,
                     "param_convergence_s": 900.0 if c.startswith("adaptive") else None,
                     "param_final_error": 0.02 if c.startswith("adaptive") else None,
                     "unsafe_gain_applications": unsafe if c.startswith("adaptive")
                     else None, "fallback_s": 0.0})
    return pd.DataFrame(rows)


def test_goals_pass_fail_and_not_measured_from_the_rows() -> None:
    ok = {g["goal"]: g for g in goals(study_rows(_runs(
        {"oracle": 1.0, "lqg": 1.3, "adaptive": 1.0 + ORACLE_MARGIN / 2}, MODEL_OFF_MIN)))}
    assert [ok[k]["status"] for k in ("oracle", "fixed", "unsafe")] == ["pass"] * 3
    bad = {g["goal"]: g for g in goals(study_rows(_runs(
        {"oracle": 1.0, "lqg": 1.05, "adaptive": 1.1}, 0.5, unsafe=2)))}
    assert [bad[k]["status"] for k in ("oracle", "fixed", "unsafe")] == ["fail"] * 3
    assert "+10.0 %" in bad["oracle"]["detail"]
    # the fixed-LQG goal does not apply below the threshold
    small = {g["goal"]: g for g in goals(study_rows(_runs(
        {"oracle": 1.0, "lqg": 1.0, "adaptive": 1.2}, MODEL_OFF_MIN / 2)))}
    assert small["fixed"]["status"] == "not measured"
    none = {g["goal"]: g for g in goals(study_rows(_runs({"classical": 2.0}, 0.5)))}
    assert all(g["status"] == "not measured" for g in none.values())
    assert "adaptive" in none["unsafe"]["detail"]


# --- the command ------------------------------------------------------------------------

def test_adapt_study_command_writes_the_study(tmp_path: Path) -> None:
    out = tmp_path / "study"
    r = _ufss("adapt-study", "--out", str(out), "--limit", "2", "--workers", "2",
              "--no-progress")
    assert r.returncode == 0, r.stderr
    doc = json.loads((out / "study.json").read_text())
    # the first two runs: one case flown with its two noise seeds, one row (their mean)
    assert doc["runs"] == 2 and len(doc["rows"]) == 1 and doc["rows"][0]["runs"] == 2
    assert {g["goal"] for g in doc["goals"]} == {"oracle", "fixed", "unsafe"}
    assert all(g["status"] in ("pass", "fail", "not measured") for g in doc["goals"])
    assert (out / "study.png").read_bytes()[:4] == b"\x89PNG"
    assert "## Goals" in (out / "study.md").read_text()
    runs = pd.read_parquet(out / "runs.parquet")
    assert list(runs["status"]) == ["ok", "ok"]
    assert (runs["depth_rms_m"] > 0).all() and (runs["lq_cost"] > 0).all()
    # the replay command flies the generated mission
    assert str(out / "missions" / "adapt_study-3.0kn.toml") in runs["replay"][0]
    (model,) = (out / "models").glob("ufss-3.0kn-100.0ft-truth-*.toml")
    assert "exact reduction" in model.read_text()


def test_adapt_study_refuses_another_kind(tmp_path: Path) -> None:
    r = _ufss("adapt-study", "qualification", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "kind" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x").exists()
