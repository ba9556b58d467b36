"""Scenario faults and mid-mission changes from the CLI and ``ufss.run``: NaN readings, wild
points, jammed fins, buoyancy and hydrodynamic changes (docs/ccs.md, "Scenario files")."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import ufss
from ufss.cli import main
from ufss.errors import UfssError

#: A two-waypoint mission shared with test_run.py.
SMALL = (Path(__file__).parent / "data" / "small.toml").read_text()

JAM = {
    "fault[1].actuator": "elevators",
    "fault[1].start_s": "300",
    "fault[1].end_s": "400",
    "fault[1].kind": "stuck",
    "fault[1].at_deg": "3",
}


@pytest.fixture()
def small(tmp_path: Path) -> Path:
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    return p


def test_phase2_faults_fly_the_survey_and_are_logged(tmp_path: Path) -> None:
    out = tmp_path / "p2"
    assert main(["run", "survey", "--scenario", "phase2_faults", "--out", str(out)]) == 0
    ev = pd.read_csv(out / "events.csv")
    started = ev[ev.kind == "fault_started"]
    assert list(started.t_s) == [400.0, 600.0, 800.0]
    assert list(ev[ev.kind == "fault_ended"].t_s) == [420.0, 660.0, 950.0]
    assert "depth nan" in started.detail.iloc[0]
    assert "port_elevator stuck at 5.00 deg" in started.detail.iloc[2]
    changed = ev[ev.kind == "vehicle_changed"]
    assert list(changed.t_s) == [1650.0, 2500.0] and list(changed["index"]) == [1, 2]
    assert "damping.linear[4]=0.6" in changed.detail.iloc[1]
    # Every NaN depth reading was screened (depth is bit 2).
    nan = ev[(ev.kind == "sensor_screened") & ev.t_s.between(400, 419)]
    assert len(nan) == 20 and all(int(i) & 4 for i in nan["index"])
    tel = pd.read_csv(out / "telemetry.csv")
    jammed = tel[tel.time_s.between(801, 950)]
    assert np.allclose(jammed.port_elevator_deg, 5.0)
    assert not np.allclose(jammed.elevator_cmd_deg, 5.0)
    s = json.loads((out / "summary.json").read_text())
    assert s["completed"] and s["waypoints_captured"] == 7


def test_check_lists_faults_and_changes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "survey", "--scenario", "phase2_faults"]) == 0
    out = capsys.readouterr().out
    assert "sensor faults         2  (nan, wild)" in out
    assert "jammed fins           1" in out and "vehicle changes       2" in out
    assert main(["check", "survey", "--scenario", "phase2_faults", "--json"]) == 0
    sc = json.loads(capsys.readouterr().out)["scenario"]
    assert (sc["faults"], sc["fin_faults"], sc["changes"]) == (2, 1, 2)
    assert sc["fault_kinds"] == ["nan", "wild"]


def test_set_adds_a_jammed_fin_and_a_change(small: Path) -> None:
    r = ufss.run(small, duration=600.0, overrides=JAM | {"change[1].t_s": "350",
                                                         "change[1].buoyancy_lbf": "-2"})
    t = r.time
    held = (t > 300.5) & (t <= 400.0)
    for fin in ("port_elevator", "starboard_elevator"):
        assert np.allclose(r[fin][held], np.radians(3.0))
    assert not np.allclose(r["port_elevator"][t > 420.0], np.radians(3.0))
    kinds = [(e["kind"], e["t_s"]) for e in r.events if e["kind"] in
             ("fault_started", "fault_ended", "vehicle_changed")]
    assert kinds == [("fault_started", 300.0), ("vehicle_changed", 350.0),
                     ("fault_ended", 400.0)]
    # Against the same jam without the change: equal to the change, then 2 lbf heavier.
    jam = ufss.run(small, duration=600.0, overrides=JAM)
    i = np.searchsorted(t, 350.0)
    assert np.array_equal(r.time[: i + 1], jam.time[: i + 1])
    assert np.array_equal(r["depth"][: i + 1], jam["depth"][: i + 1])
    drop = r["net_buoyancy"][i + 1] - jam["net_buoyancy"][i + 1]
    assert drop == pytest.approx(-2 * 4.4482216, rel=0.05)


@pytest.mark.parametrize("key, value, msg", [
    ("fault[1].at_deg", "40", r"calm with --set:\d+: fault\[1\].at_deg: 40 deg is beyond "
                              r"the port_elevator's deflection limit, 25 deg"),
    ("fault[1].actuator", "aft_fin", r"fault\[1\].actuator: \"aft_fin\" is not a fin; allowed "
                                     r"upper_rudder"),
    ("fault[1].at_deg", "\"three\"", r"fault\[1\].at_deg"),
    ("change[1].t_s", "-5", r"change\[1\].t_s: -5 is not a mission time"),
    ("fault[3].kind", "nan", r"fault\[3\]: the file has 1 \[\[fault\]\] table\(s\)"),
])
def test_bad_faults_and_changes_exit_2_and_write_nothing(
        small: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        key: str, value: str, msg: str) -> None:
    sets = dict(JAM, **{key: value})
    if key.startswith("change"):
        sets["change[1].buoyancy_lbf"] = "1"
    with pytest.raises(UfssError, match=msg):
        ufss.run(small, duration=60.0, overrides=sets)
    out = tmp_path / "o"
    argv = ["run", str(small), "--out", str(out)]
    for k, v in sets.items():
        argv += ["--set", f"{k}={v}"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and key.split(".")[0] in err and not out.exists()
