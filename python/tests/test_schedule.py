"""Phase II: the nominal LQG design and its margins (against SciPy's frequency responses and a
closed-form loop), the gain schedule (lookup, clamping, certification of the shipped
controllers, a too-coarse schedule found out), the file formats and bad input."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.signal as ss

from ufss import data
from ufss.cli import main
from ufss.control import (Schedule, design, frequency_response, lqg_loop, margins)
from ufss.errors import UfssError


@pytest.fixture(scope="module")
def depth() -> Schedule:
    return Schedule.compute("ufss_depth", "ufss_depth")


def test_controllers_are_a_shipped_kind() -> None:
    assert data.names("controllers") == ["ufss_depth", "ufss_depth_vehicle", "ufss_heading"]
    assert (Path(__file__).parents[2] / "controllers").resolve() == \
        data.resolve("controllers", "ufss_depth").parent.resolve()


def test_frequency_response_matches_scipy() -> None:
    # SciPy evaluates through the transfer-function polynomials, whose conditioning near the
    # multiple pole at z = 1 (depth, its integral, their estimates) costs it up to 3e-5
    # relative at 1e-3 rad/s: compared from 0.05 rad/s, where SciPy is good to 1e-7.
    d = design("ufss_depth", "ufss_depth")
    w = np.geomspace(0.05, math.pi, 50)
    ours = frequency_response(d.Phi_a, d.Gamma_a, d.K, w, dt=d.period_s)
    _, ref = ss.dfreqresp(ss.StateSpace(d.Phi_a, d.Gamma_a, d.K, [[0.0]], dt=d.period_s), w=w)
    assert np.allclose(ours, np.ravel(ref), rtol=1e-6, atol=1e-12)
    a, b, c = lqg_loop(d.Phi_a, d.Gamma_a, d.H, d.K, d.L, d.integral, d.period_s)
    _, ref = ss.dfreqresp(ss.StateSpace(a, b, c, [[0.0]], dt=d.period_s), w=w)
    assert np.allclose(frequency_response(a, b, c, w, dt=d.period_s), np.ravel(ref), rtol=1e-6,
                       atol=1e-12)
    _, ref = ss.freqresp(ss.StateSpace(d.A_c, d.B_c, d.K_c, [[0.0]]), w=w)
    assert np.allclose(frequency_response(d.A_c, d.B_c, d.K_c, w), ref, rtol=1e-6)
    # The LQG loop closed again (v = u) has the LQ and the estimator poles (separation).
    closed = np.linalg.eigvals(a - b @ c)
    expect = np.concatenate([d.regulator_poles, d.estimator_poles])
    assert np.allclose(np.sort_complex(closed), np.sort_complex(expect), atol=1e-8)


def test_margins_of_a_closed_form_loop() -> None:
    # L(s) = 2 / (s + 1)^3: phase crossover at sqrt(3) with |L| = 1/4 (GM 12.04 dB); gain
    # crossover at sqrt(2^(2/3) - 1) with phase -3 atan(w).
    a = np.array([[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, -1.0]])
    b, c = np.array([[0.0], [0.0], [2.0]]), np.array([[1.0, 0.0, 0.0]])
    w = np.geomspace(1e-3, 1e3, 20000)
    m = margins(frequency_response(a, b, c, w), w)
    assert m.gain_margin_db == pytest.approx(20 * math.log10(4), abs=1e-3)
    assert m.gain_reduction_db == -math.inf
    wc = math.sqrt(2 ** (2 / 3) - 1)
    assert m.crossover == pytest.approx(wc, rel=1e-3)
    assert m.phase_margin_deg == pytest.approx(180 - 3 * math.degrees(math.atan(wc)), abs=0.05)


@pytest.mark.parametrize("name", ["ufss_depth", "ufss_heading"])
def test_margins_agree_with_python_control(name: str) -> None:
    # python-control (test extra) finds the phase margin, its crossover and min |1 + L| by its
    # own method; its gain margin is the smallest over the crossings (upward or downward in one
    # number), so it is not compared.
    ct = pytest.importorskip("control")
    d = design(name, name)
    a, b, c = lqg_loop(d.Phi_a, d.Gamma_a, d.H, d.K, d.L, d.integral, d.period_s)
    # (Its stability margin min |1 + L| comes out infinite for these continuous loops: only
    # the discrete loops' are compared.)
    for ours, sys, discrete in [
            (d.margins.lq, ct.ss(d.Phi_a, d.Gamma_a, d.K, 0, d.period_s), True),
            (d.margins.lqg, ct.ss(a, b, c, 0, d.period_s), True),
            (d.margins.continuous_lq, ct.ss(d.A_c, d.B_c, d.K_c, 0), False)]:
        with warnings.catch_warnings():
            # python-control says when it falls back to its frequency-response method.
            warnings.simplefilter("ignore")
            _, pm, sm, _, wgc, _ = ct.stability_margins(sys)
        assert ours.phase_margin_deg == pytest.approx(pm, rel=1e-6)
        assert ours.crossover == pytest.approx(wgc, rel=1e-5)
        if discrete:
            assert ours.min_return_difference == pytest.approx(sm, rel=1e-6)


@pytest.mark.parametrize("name", ["ufss_depth", "ufss_heading"])
def test_continuous_lq_has_the_papers_margins_and_the_lqg_loses_some(name: str) -> None:
    d = design(name, name)
    c = d.margins.continuous_lq
    # Kalman's inequality |1 + L(jw)| >= 1: GM infinite, PM >= 60 deg.
    assert c.min_return_difference >= 1 - 1e-6
    assert c.gain_margin_db == math.inf and c.phase_margin_deg >= 60
    assert np.all(np.abs(d.regulator_poles) < 0.995)
    assert np.all(np.abs(d.estimator_poles) < 0.995)
    # Sampled at 1 Hz, and with the estimate in the loop, the guarantee is gone.
    assert d.margins.lq.min_return_difference < 1
    assert d.margins.lqg.min_return_difference < 1


def test_lookup_reads_grid_points_interpolates_and_clamps(depth: Schedule) -> None:
    axes = depth.axes
    assert list(axes) == ["A12", "A13", "B11"] and depth.shape == (10, 10, 10)
    assert depth.K.shape == (10, 10, 10, 6) and depth.L.shape == (10, 10, 10, 5, 3)
    g = depth.lookup({"A12": axes["A12"][3], "A13": axes["A13"][4], "B11": axes["B11"][5]})
    assert np.array_equal(g.K[0], depth.K[3, 4, 5]) and np.array_equal(g.L, depth.L[3, 4, 5])
    assert g.cell == (3, 4, 5) and set(g.clamped.values()) == {"inside"}
    # Halfway along one axis: the mean of the two neighbours.
    mid = 0.5 * (axes["B11"][5] + axes["B11"][6])
    g = depth.lookup([axes["A12"][3], axes["A13"][4], mid])
    assert np.allclose(g.K[0], 0.5 * (depth.K[3, 4, 5] + depth.K[3, 4, 6]), rtol=1e-12)
    g = depth.lookup([-100.0, 100.0, float("nan")])
    assert g.clamped == {"A12": "below", "A13": "above", "B11": "nan"}
    assert np.array_equal(g.K[0], depth.K[0, 9, 0])
    with pytest.raises(UfssError, match="missing: B11"):
        depth.lookup({"A12": 1.0, "A13": 0.0})
    with pytest.raises(UfssError, match="2 values for 3 axes"):
        depth.lookup([1.0, 2.0])


@pytest.mark.parametrize("name", ["ufss_depth", "ufss_heading"])
def test_shipped_schedules_are_certified(name: str) -> None:
    s = Schedule.compute(name, name)
    c = s.certify(name)
    assert c.passed, c.markdown(name)
    cells = int(np.prod([n - 1 for n in s.shape]))
    assert len(c.cells) == cells and c.checks == int(np.prod(s.shape)) + 9 * cells
    assert c.worst_cell.worst == max(x.worst for x in c.cells)


def test_a_too_coarse_schedule_fails_and_names_the_worst_cell(tmp_path: Path) -> None:
    text = data.resolve("controllers", "ufss_depth").read_text()
    head = text[:text.index("[[schedule.axis]]")]
    p = tmp_path / "coarse.toml"
    p.write_text(head + '[[schedule.axis]]\nname = "B11"\nlevels = [0.1, 20.0]\n')
    s = Schedule.compute("ufss_depth", p)
    c = s.certify("ufss_depth")
    assert not c.passed and c.worst_cell.worst > 0.995
    assert "FAILED" in c.markdown("coarse") and "worst cell [0]" in c.markdown("coarse")
    out = tmp_path / "out"
    assert main(["schedule", "ufss_depth", "--controller", str(p), "--out", str(out)]) == 1
    assert sorted(x.name for x in out.iterdir()) == ["certification.json", "certification.md"]


def test_schedule_command_writes_files_that_load_back(tmp_path: Path,
                                                      depth: Schedule) -> None:
    out = tmp_path / "s"
    assert main(["schedule", "ufss_depth", "--controller", "ufss_depth", "--out", str(out)]) == 0
    names = sorted(x.name for x in out.iterdir())
    assert names == ["certification.json", "certification.md", "schedule.h", "schedule.json",
                     "schedule.ufss"]
    back = Schedule.load(out)
    assert np.array_equal(back.K, depth.K) and np.array_equal(back.L, depth.L)
    j = json.loads((out / "schedule.json").read_text())
    assert j["version"] == 1 and [a["name"] for a in j["axes"]] == ["A12", "A13", "B11"]
    assert np.array_equal(np.array(j["K"]).reshape(depth.K.shape), depth.K)
    h = (out / "schedule.h").read_text()
    assert "static const double ufss_ufss_depth_K[1000][6]" in h
    assert json.loads((out / "certification.json").read_text())["passed"] is True


def test_bad_schedule_files_are_refused(tmp_path: Path, depth: Schedule) -> None:
    depth.write(tmp_path)
    raw = (tmp_path / "schedule.ufss").read_bytes()
    bad = tmp_path / "bad.ufss"
    for data_, msg in [(raw[:50], "truncated"), (b"NOTAFILE" + raw[8:], "magic"),
                       (raw[:-1] + bytes([raw[-1] ^ 1]), "checksum")]:
        bad.write_bytes(data_)
        with pytest.raises(UfssError, match=msg):
            Schedule.load(bad)
    with pytest.raises(UfssError, match="cannot read the schedule file"):
        Schedule.load(tmp_path / "missing.ufss")


def test_bad_controller_files_name_the_key_and_write_nothing(tmp_path: Path) -> None:
    text = data.resolve("controllers", "ufss_depth").read_text()
    cases = [
        (text.replace("pitch_max_deg = 10.0", "pitch_max_deg = -10.0"),
         "limits.pitch_max_deg: -10"),
        (text.replace("points = 10\n", "points = 1\n", 1), "points: 1; allowed 2 to 16"),
        (text.replace('loop = "depth"', 'loop = "roll"'), 'loop: "roll"; allowed'),
        (text + "\nextra = 1\n", "extra"),
        (text.replace("from = 1.5\nto = 3.5\npoints = 10", "levels = [-1.0, 0.0, 1.0]"),
         r"grid point 1 \(A12 = -12, A13 = -0.8, B11 = 0\).*not stabilizable"),
        (text.replace("depth_max_ft = 25.0", "depth_max_m = 0.0"), "limits.depth_max_m"),
    ]
    for i, (t, msg) in enumerate(cases):
        p = tmp_path / f"c{i}.toml"
        p.write_text(t)
        with pytest.raises(UfssError, match=msg) as e:
            Schedule.compute("ufss_depth", p)
        assert str(p) in str(e.value)
        out = tmp_path / f"out{i}"
        assert main(["schedule", "ufss_depth", "--controller", str(p), "--out", str(out)]) == 2
        assert not out.exists()
    # A model whose depth is not measured: the integral has nothing to accumulate.
    m = data.resolve("models", "ufss_depth").read_text()
    mp = tmp_path / "m.toml"
    mp.write_text(m.replace("[0.0, 0.0, 0.0, 0.0, 1.0],\n  [0.0, 0.0, 1.0",
                            "[0.0, 0.0, 0.0, 1.0, 0.0],\n  [0.0, 0.0, 1.0"))
    with pytest.raises(UfssError, match="integral_state"):
        Schedule.compute(mp, "ufss_depth")


def test_design_command_prints_margins(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["design", "ufss_depth", "--controller", "ufss_depth", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["K"][0]) == 6 and out["margins"]["continuous_lq"]["gain_margin_db"] is None
    assert main(["design", "ufss_heading", "--controller", "ufss_heading"]) == 0
    assert "discrete LQG" in capsys.readouterr().out


def test_plot_draws_one_line_per_level_of_the_second_axis(depth: Schedule) -> None:
    fig = depth.plot("K", (0, 5))
    ax = fig.axes[0]
    assert len(ax.lines) == 10 and ax.get_xlabel() == "A12"
    assert np.array_equal(ax.lines[3].get_ydata(), depth.K[:, 3, 5, 5])
    fig = depth.plot("L", (4, 0))
    assert np.array_equal(fig.axes[0].lines[0].get_ydata(), depth.L[:, 0, 5, 4, 0])
    with pytest.raises(UfssError, match="index"):
        depth.plot("L", (7, 0))
    with pytest.raises(UfssError, match="gain"):
        depth.plot("X")
