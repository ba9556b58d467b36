"""The ``identify`` campaign run kind and ``ufss identify-vehicle``: one identification from the
perturbed 6-DOF vehicle against the truth linearization of the vehicle flown; the replay
command reproduces the figures bit for bit."""

from __future__ import annotations

import contextlib
import io
import json
import math
import shlex

import pytest

from ufss.campaign.identify_kind import FACTORS, FIGURES, KIND, identify
from ufss.campaign.kinds import KINDS
from ufss.cli import main
from ufss.errors import UfssError
from ufss.identify import model_path
from ufss.units import DEG

#: A short run: 10 minutes of the manoeuvre.
SHORT = {"duration": 600.0}


def _replayed(config: dict, seed: int) -> dict:
    argv = KIND.replay(config, seed)
    assert argv[:2] == ["ufss", "identify-vehicle"]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main([*argv[1:], "--json"]) == 0
    return json.loads(out.getvalue())


def test_registered_with_factors_and_figures() -> None:
    assert KINDS["identify"] is KIND
    assert {"speed", "parameters", "seed"} - set(FACTORS) == {"seed"}
    assert "damping.linear[4]" in FACTORS and FACTORS["damping.linear[4]"].default == 1.0
    assert FACTORS["mass"].dimension == "mass"
    names = [f.name for f in FIGURES]
    assert len(names) == len(set(names))
    for n in ("A12_estimate", "A13_truth", "converged_10pct", "truth_inside_3sigma", "nees",
              "rejected_fraction", "fit_pitch_pct"):
        assert n in names


def test_nominal_truth_is_the_shipped_vehicle_model() -> None:
    r = KIND.execute(SHORT, 3)
    assert set(r) == {f.name for f in FIGURES}
    # The shipped model file is this very reduction at 5 kn, 100 ft (to 1e-3, as
    # crates/ufss-sim/tests/ident_vehicle_model.rs checks it).
    text = model_path("ufss_depth_vehicle").read_text()
    assert "-0.822072" in text and "-0.0326127" in text
    assert math.isclose(r["A12_truth"], -0.822072, rel_tol=1e-3)
    assert math.isclose(r["A13_truth"], -0.0326127, rel_tol=1e-3)
    assert r["B11_estimate"] is None  # not identified in the default set
    assert r["nees"] is not None and r["nees"] >= 0
    assert 0.0 <= r["rejected_fraction"] <= 1.0


def test_a_perturbation_moves_the_truth_and_the_replay_is_exact() -> None:
    cfg = {**SHORT, "damping.linear[4]": 1.4, "elevators.deflection_effectiveness": 0.7,
           "parameters": "A12,A13,B11", "amplitude": 3 * DEG, "mass": 5.0}
    a = identify(cfg, 11)
    nominal = identify({**SHORT, "parameters": "A12,A13,B11"}, 11)
    assert a["A12_truth"] != nominal["A12_truth"]
    assert abs(a["B11_truth"] / nominal["B11_truth"] - 0.7) < 0.1  # elevator effectiveness
    assert identify(cfg, 11) == a  # deterministic
    assert identify(cfg, 12)["A12_estimate"] != a["A12_estimate"]  # the seed is the noise
    assert _replayed(cfg, 11) == a  # bit for bit through the command line
    line = shlex.join(KIND.replay(cfg, 11))
    assert "--perturb" in line and "damping.linear[4]=1.4" in line and "--seed 11" in line


def test_bad_configurations_are_refused_by_name() -> None:
    with pytest.raises(UfssError, match="perturbed by elevators.deflection_effectiveness=4"):
        identify({**SHORT, "elevators.deflection_effectiveness": 4.0}, 0)
    with pytest.raises(UfssError, match="vehicle"):
        identify({**SHORT, "vehicle": "nosuch"}, 0)
