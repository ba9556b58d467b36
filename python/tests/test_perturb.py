"""Vehicle perturbations from Python and the command line (``ufss.vehicle.perturbation``,
``ufss.run(perturb=...)``, ``ufss run --perturb``): the identity changes nothing, a scale
changes its term, bad input is refused in one line naming the term."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import ufss
from ufss.cli import main
from ufss.errors import UfssError
from ufss.units import LBF
from ufss.vehicle import PERTURBATION_TERMS, Vehicle, perturbation, perturbation_text

SMALL = (Path(__file__).parent / "data" / "small.toml").read_text()


@pytest.fixture()
def small(tmp_path: Path) -> Path:
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    return p


def test_the_table_comes_from_rust_with_dimensions() -> None:
    assert "damping.linear[4]" in PERTURBATION_TERMS
    assert PERTURBATION_TERMS["damping.linear[4]"][0] is None  # a scale
    assert PERTURBATION_TERMS["mass"][0] == "mass"
    assert PERTURBATION_TERMS["buoyancy"][0] == "force"


def test_text_and_mapping_read_the_same_and_round_trip() -> None:
    text = "damping.linear[4]=1.1, mass=5kg,buoyancy=-2lbf"
    p = perturbation(text)
    assert p == {"damping.linear[4]": 1.1, "mass": 5.0, "buoyancy": -2 * LBF}
    assert perturbation({"buoyancy": "-2lbf", "damping.linear[4]": 1.1, "mass": 5.0}) == p
    assert list(p) == [k for k in PERTURBATION_TERMS if k in p]  # the table's order
    assert perturbation(perturbation_text(p)) == p
    assert perturbation(None) == {} and perturbation("") == {}


@pytest.mark.parametrize("spec, words", [
    ("Mq=1.1", ["unknown term 'Mq'", "damping.linear[4]"]),
    ("damping.linear[4]=0", ["> 0"]),
    ("damping.linear[4]=-1", ["> 0"]),
    ("damping.linear[4]=nan", ["> 0"]),
    ("damping.linear[4]=1.1kg", ["not a scale factor"]),
    ("mass=5", ["no unit"]),
    ("mass=5N", ["not a mass unit"]),
    ("buoyancy=infN", ["finite"]),
    ("damping.linear[4]", ["TERM=VALUE"]),
    ("mass=1kg,mass=2kg", ["twice"]),
])
def test_bad_perturbations_are_refused_in_one_line(spec: str, words: list[str]) -> None:
    with pytest.raises(UfssError) as e:
        perturbation(spec)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("perturbation")
    for w in words:
        assert w in msg, msg


def test_a_scale_changes_its_term_in_the_linearization() -> None:
    v0 = Vehicle.load("ufss")
    v1 = Vehicle.load("ufss", perturb={"damping.linear[4]": 2.0})
    assert v1.perturbation == {"damping.linear[4]": 2.0}
    a0 = v0.linearize(2.5, 30.0).A
    a1 = v1.linearize(2.5, 30.0).A
    q = ufss.vehicle.STATE_NAMES.index("q")
    others = [j for j in range(12) if j != q]
    assert np.array_equal(a0[:, others], a1[:, others])
    assert a1[q, q] < a0[q, q]
    # Identity: the same numbers, bit for bit.
    a2 = Vehicle.load("ufss", perturb={"damping.linear[4]": 1.0, "mass": 0.0}).linearize(
        2.5, 30.0).A
    assert np.array_equal(a0, a2)


def test_a_perturbed_vehicle_is_checked_again_and_pickles() -> None:
    import pickle

    with pytest.raises(UfssError, match="perturbed by elevators.deflection_effectiveness=4"):
        Vehicle.load("ufss", perturb="elevators.deflection_effectiveness=4")
    v = Vehicle.load("ufss", perturb="mass=5kg")
    w = pickle.loads(pickle.dumps(v))
    assert w.perturbation == {"mass": 5.0}
    assert w.trim(2.5, 30.0).elevator == v.trim(2.5, 30.0).elevator


def test_identity_perturbation_flies_bit_identically(small: Path) -> None:
    a = ufss.run(small, seed=4, duration=300.0)
    b = ufss.run(small, seed=4, duration=300.0,
                 perturb={"damping.linear[4]": 1.0, "elevators.deflection_effectiveness": 1.0,
                          "mass": "0kg", "buoyancy": "0N"})
    assert a.signals.keys() == b.signals.keys()
    for k in a.signals:
        assert np.array_equal(a.signals[k], b.signals[k], equal_nan=True), k
    assert a.summary == b.summary and a.events == b.events
    c = ufss.run(small, seed=4, duration=300.0, perturb="mass=30kg")
    assert not np.array_equal(a["depth"], c["depth"])
    assert c.perturbation == {"mass": 30.0}


def test_run_command_records_the_perturbation(small: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["run", str(small), "--perturb", "damping.linear[4]=1.1,buoyancy=-2lbf",
                 "--out", str(out)]) == 0
    doc = json.loads((out / "summary.json").read_text())
    assert doc["perturbation"] == {"damping.linear[4]": 1.1, "buoyancy": -2 * LBF}
    # Refused at parse time, one line naming the option; nothing written.
    bad = tmp_path / "bad"
    assert main(["run", str(small), "--perturb", "Mq=1.1", "--out", str(bad)]) == 2
    assert not bad.exists()
