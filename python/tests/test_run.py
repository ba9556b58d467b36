"""``ufss.run``, ``ufss run`` and ``ufss demo``: the flight CCS flying the 6-DOF vehicle
(software in the loop) through Python and the command line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import ufss
from ufss.cli import main
from ufss.errors import UfssError

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "missions" / "survey.toml"
FT = 0.3048

#: A two-waypoint mission shared with test_report.py.
SMALL = (Path(__file__).parent / "data" / "small.toml").read_text()


@pytest.fixture()
def small(tmp_path: Path) -> Path:
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    return p


def test_run_flies_a_small_mission(small: Path) -> None:
    r = ufss.run(small, seed=3)
    s = r.summary
    assert (s["waypoints_captured"], s["waypoints_total"]) == (2, 2)
    assert s["completed"] and s["surfaced"] and s["abort"] is None
    # The 100 ft leg, with at most a few feet of overshoot.
    assert 95 * FT < s["max_depth_m"] < 110 * FT
    # One row per 1 s CCS cycle; truth and the CCS's estimate side by side.
    assert np.allclose(np.diff(r.time), 1.0)
    df = r.to_pandas()
    assert len(df) == len(r.time) and df.attrs["units"]["depth"] == "m"
    for c in ("lat", "depth", "heading", "est_lat", "depth_cmd", "integrator", "mode",
              "rudder_saturated", "current_north"):
        assert c in df.columns
    kinds = [e["kind"] for e in r.events]
    assert kinds.count("waypoint_captured") == 2 and kinds[-1] == "surfaced"
    assert "fix_accepted" in kinds  # the pop-up at the first waypoint (OMEGA)
    assert r.events_frame().shape[1] == 4
    # The end: mode 3 (complete), at the surface.
    assert df["mode"].iloc[-1] == 3.0 and df["depth"].iloc[-1] < 1.0


def test_seed_repeats_and_changes_the_run(small: Path) -> None:
    a = ufss.run(small, seed=1, duration=200.0)
    b = ufss.run(small, seed=1, duration=200.0)
    c = ufss.run(small, seed=2, duration=200.0)
    assert np.array_equal(a["depth"], b["depth"])
    assert not np.array_equal(a["depth"], c["depth"])
    assert len(a.time) == 201


@pytest.mark.parametrize("kw,msg", [
    ({"seed": -1}, "seed"),
    ({"controller": "lqr"}, "controller"),
    ({"fix": "loran"}, "fix"),
    ({"vehicle": "nosuch"}, "nosuch"),
    ({"current": (np.nan, 0.0)}, "current"),
])
def test_bad_arguments_raise(small: Path, kw: dict, msg: str) -> None:
    with pytest.raises(UfssError, match=msg):
        ufss.run(small, **kw)


def test_cli_run_writes_every_file(small: Path, tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "o" / "run"
    assert main(["run", str(small), "--seed", "0", "--current", "0.1kn,0.1kn", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "waypoints captured" in text and "2 of 2" in text
    names = {p.name for p in out.iterdir()}
    assert names == {"telemetry.csv", "telemetry.parquet", "events.csv", "summary.json", "run.png",
                     "run.mcap", "report.html"}
    csv = pd.read_csv(out / "telemetry.csv")
    pq = pd.read_parquet(out / "telemetry.parquet")
    assert list(csv.columns) == list(pq.columns)
    for c in ("time_s", "lat_deg", "depth_ft", "heading_deg", "speed_kn", "depth_cmd_ft",
              "rudder_cmd_deg", "ballast_cmd_lb", "trim_in", "mode", "position_error_m", "rpm",
              "battery_soc_fraction", "integrator_held"):
        assert c in csv.columns, c
    assert csv["depth_ft"].max() == pytest.approx(pq["depth_ft"].max())
    assert 95 < csv["depth_ft"].max() < 110
    s = json.loads((out / "summary.json").read_text())
    assert s["waypoints_captured"] == 2 and s["seed"] == 0 and s["vehicle"] == "ufss"
    assert s["scenario"] == "calm" and "scenario" in text
    assert set(csv["mode"]) <= {"pre-dive", "mission", "pop-up", "complete"}
    assert pq["mode"].dtype == "category" and pq["integrator_held"].dtype == bool
    assert s["current_truth_ne_m_s"] == pytest.approx([0.1 * 1852 / 3600] * 2)
    ev = pd.read_csv(out / "events.csv")
    assert (ev["kind"] == "waypoint_captured").sum() == 2
    assert (out / "run.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_bad_input_exits_2_and_writes_nothing(small: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.replace("depth_ft = 100", "depth_ft = 100\nspeed_knots = 5"))
    out = tmp_path / "new" / "out"
    assert main(["run", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "speed_knots" in err
    assert not (tmp_path / "new").exists()
    assert main(["run", str(small), "--vehicle", "nosuch", "--out", str(out)]) == 2
    assert "nosuch" in capsys.readouterr().err
    assert main(["run", str(small), "--seed", "-4", "--out", str(out)]) == 2
    assert "seed" in capsys.readouterr().err
    assert main(["run", str(tmp_path / "missing.toml"), "--out", str(out)]) == 2
    assert "missing.toml" in capsys.readouterr().err
    assert main(["run", str(small), "--current", "0.1", "--out", str(out)]) == 2
    assert main(["run", str(small), "--controller", "lqr", "--out", str(out)]) == 2
    assert "classical" in capsys.readouterr().err
    assert not (tmp_path / "new").exists()
    assert main(["run", str(small), "--seed", "x"]) == 2


def test_demo_flies_the_survey(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert (s["waypoints_captured"], s["waypoints_total"]) == (7, 7)
    assert s["completed"] and s["surfaced"] and s["abort"] is None
    assert "7 of 7" in capsys.readouterr().out


SCENARIO = """
name = "talk"
[ocean]
current_kn = [0.2, 0.0]
[receiver]
fix = "gps"
[acoustic]
[[acoustic.command]]
t_s = 120
send = "status_ping"
[[acoustic.command]]
t_s = 150
send = "new_depth"
depth_ft = 150
[[fault]]
sensor = "heading"
start_s = 200
end_s = 210
kind = "dropout"
"""


def test_scenario_sets_the_world_and_sends_commands(small: Path, tmp_path: Path) -> None:
    sc = tmp_path / "talk.toml"
    sc.write_text(SCENARIO)
    r = ufss.run(small, scenario=sc, duration=600.0)
    assert r.scenario == "talk" and r.fix == "gps"
    assert r.current == pytest.approx((0.2 * 1852 / 3600, 0.0))
    kinds = [e["kind"] for e in r.events]
    assert kinds.count("acoustic_sent") == 2 and kinds.count("acoustic_received") == 2
    assert kinds.count("acoustic_reply") == 1
    reply = next(e for e in r.events if e["kind"] == "acoustic_reply")
    assert "status: depth" in reply["detail"] and reply["t_s"] > 120.0
    # The new depth holds until the first waypoint (the table says 100 ft).
    t = r.time
    i = np.searchsorted(t, 250.0)
    assert r["depth_cmd"][i] == pytest.approx(150 * FT) and r["source"][i] == 5.0
    cap = next(e["t_s"] for e in r.events if e["kind"] == "waypoint_captured")
    assert cap > 250.0
    # The heading dropout is screened, bits 1 (heading).
    screened = [e for e in r.events if e["kind"] == "sensor_screened" and 200 <= e["t_s"] < 211]
    assert len(screened) >= 10 and all(int(e["index"]) & 2 for e in screened)
    s = r.summary
    assert (s["acoustic_sent"], s["acoustic_acted"], s["acoustic_replies"]) == (2, 2, 1)
    # Explicit arguments override the scenario's.
    r2 = ufss.run(small, scenario=sc, duration=60.0, fix="omega", current=(0.0, 0.0))
    assert r2.fix == "omega" and r2.current == (0.0, 0.0)


def test_bad_scenario_is_refused_with_file_line_and_key(small: Path, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    sc = tmp_path / "deep.toml"
    # The small mission's limit is 300 ft: a 400 ft command is refused for it.
    sc.write_text(SCENARIO.replace("depth_ft = 150", "depth_ft = 400"))
    with pytest.raises(UfssError, match=r"deep.toml:14: acoustic.command\[2\].depth_ft: 400 is "
                                        r"beyond the mission's max_depth_ft; allowed 0..300"):
        ufss.run(small, scenario=sc)
    out = tmp_path / "o"
    assert main(["run", str(small), "--scenario", str(sc), "--out", str(out)]) == 2
    assert "deep.toml:14" in capsys.readouterr().err and not out.exists()
    assert main(["check", str(small), "--scenario", str(sc)]) == 2
    assert "depth_ft: 400" in capsys.readouterr().err
    with pytest.raises(UfssError, match="no such scenario"):
        ufss.run(small, scenario=tmp_path / "none.toml")
    sc.write_text(SCENARIO.replace('send = "status_ping"', 'send = "dance"'))
    assert main(["check", str(small), "--scenario", str(sc)]) == 2
    err = capsys.readouterr().err
    assert "acoustic.command[1].send" in err and "status_ping" in err
    assert main(["check", str(SURVEY), "--scenario", str(ROOT / "scenarios" / "demo.toml")]) == 0
    assert 'valid scenario "demo"' in capsys.readouterr().out


def test_progress_callback_and_interrupt(small: Path) -> None:
    calls: list[tuple[float, float]] = []
    r = ufss.run(small, duration=1500.0, progress=lambda t, lim: calls.append((t, lim)))
    assert [c[0] for c in calls] == [0.0, 600.0, 1200.0][: len(calls)] and len(calls) >= 2
    assert all(lim == 1500.0 for _, lim in calls)
    assert len(r.time) > 1200

    class Stop(Exception):
        pass

    def stop(t: float, lim: float) -> None:
        if t >= 600.0:
            raise Stop("enough")

    with pytest.raises(Stop):
        ufss.run(small, duration=1500.0, progress=stop)
    # The bar itself (tqdm on standard error) runs to the end without error.
    ufss.run(small, duration=100.0, progress=True)


def test_timed_mission_flies_on_the_clock() -> None:
    r = ufss.run(ROOT / "missions" / "timed.toml", duration=3000.0)
    s = r.summary
    assert s["waypoints_total"] == 0 and s["completed"] and s["surfaced"]
    assert s["final_distance_to_recovery_m"] is None
    # The timed legs: heading 090 at 200 ft, then 000 at 300 ft.
    t = r.time
    i, j = np.searchsorted(t, 600.0), np.searchsorted(t, 1200.0)
    assert r["source"][i] == 2.0 and r["heading_cmd"][i] == pytest.approx(np.pi / 2)
    assert abs(r["depth"][i] / FT - 200) < 10 and abs(r["depth"][j] / FT - 300) < 10


@pytest.mark.parametrize("controller", ["lqg", "adaptive", "adaptive-online"])
def test_phase2_controllers_fly_the_survey(controller: str, tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / controller
    assert main(["run", "survey", "--controller", controller, "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controller"] == controller and summary["completed"]
    assert summary["phase2_files"]["model"].endswith("ufss_depth_vehicle.toml")
    df = pd.read_csv(out / "telemetry.csv")
    assert {"stc_mode", "stc_reason", "stc_k_depth_model", "stc_unsafe_index"} <= set(df.columns)
    assert (df["stc_unsafe_index"] == 0).all()
    flown = {"lqg": {"lqg"}, "adaptive": {"held", "adapting", "fallback"},
             "adaptive-online": {"held", "adapting", "fallback"}}[controller]
    assert set(df["stc_mode"]) & flown
    # Both loops by default: the heading loop's columns from the same table.
    assert (df["stc_heading_unsafe_index"] == 0).all()
    assert set(df["stc_heading_mode"]) & flown
    events = pd.read_csv(out / "events.csv")
    assert (events["kind"] == "controller_mode").any()


def test_classical_runs_keep_their_columns(small: Path) -> None:
    r = ufss.run(small)
    assert not any(n.startswith("stc_") for n in r.signals)
    assert r.phase2_files == {}


@pytest.mark.parametrize("kw, msg", [
    ({"model": "ufss_depth_vehicle"}, "model: only with a Phase II controller"),
    ({"controller": "adaptive", "design_model": "ufss_depth_vehicle"},
     "design_model: only with controller 'lqg'"),
    ({"controller": "lqg", "schedule": "nowhere"}, "schedule: only with controller 'adaptive'"),
    ({"controller": "adaptive", "schedule": "nowhere"}, "not a schedule.ufss file"),
    ({"controller": "lqg", "model": "ufss_heading"}, "depth/pitch model of 5 states"),
    ({"controller": "lqg", "controller_file": "ufss_heading"}, "the depth loop"),
    ({"loops": "depth"}, "loops 'depth': only with a Phase II controller"),
    ({"controller": "lqg", "loops": "depth,pitch"}, "give one or more of depth, heading"),
    ({"controller": "lqg", "loops": "depth,depth"}, "a loop is named twice"),
    ({"controller": "lqg", "loops": ""}, "give one or more of depth, heading"),
    ({"heading_model": "ufss_heading"}, "heading_model: only with a Phase II controller"),
    ({"controller": "lqg", "heading_model": "ufss_depth_vehicle"}, "heading model of 3 states"),
    ({"controller": "adaptive", "heading_controller_file": "ufss_depth_vehicle"},
     "for the depth loop"),
])
def test_bad_phase2_arguments_raise(small: Path, kw: dict, msg: str) -> None:
    with pytest.raises(UfssError, match=msg):
        ufss.run(small, **kw)


@pytest.mark.parametrize("loops, flown, phase1", [
    ("depth", "stc_mode", "stc_heading_mode"),
    (["heading"], "stc_heading_mode", "stc_mode"),
])
def test_loops_choose_what_the_phase2_controller_flies(loops: object, flown: str,
                                                         phase1: str) -> None:
    """A loop left out of ``loops`` stays on Phase I (its mode column is phase1 throughout);
    the default flies both (docs/phase2.md, "The heading loop")."""
    r = ufss.run("survey", controller="lqg", loops=loops)  # type: ignore[arg-type]
    assert r.summary["completed"]
    assert (r.signals[phase1] == 0).all()
    assert (r.signals[flown] == 1).any()
    both = ufss.run("survey", controller="lqg")
    assert (both.signals["stc_mode"] == 1).any() and (both.signals["stc_heading_mode"] == 1).any()
    assert both.phase2_files["loops"] == "depth,heading"
