"""The mission file's ``[controller]`` table (issue #10 item 9): the law and its files named in
the mission, resolved like every shipped name (paths relative to the mission file), refused
with the file, line and key, and overridden by ``ufss run``'s options, ``ufss.run``'s keywords
and the campaign's ``controller`` factor, each saying where it came from."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import ufss
from ufss import data
from ufss.cli import main
from ufss.errors import UfssError
from ufss.run import FILE_KEYS, controller_plan

#: The two-waypoint mission of test_run.py (no [controller] table).
SMALL = (Path(__file__).parent / "data" / "small.toml").read_text()


def _mission(folder: Path, table: str, name: str = "m.toml") -> Path:
    """The small mission with ``[controller]`` + ``table`` appended."""
    p = folder / name
    p.write_text(f"{SMALL}\n[controller]\n{table}")
    return p


def _line(p: Path, start: str) -> int:
    """The 1-based line of ``p`` that starts with ``start``."""
    return next(i for i, t in enumerate(p.read_text().splitlines(), 1) if t.startswith(start))


def test_the_shipped_adaptive_mission_names_its_controller(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert "survey_adaptive" in data.names("missions")
    assert main(["check", "survey_adaptive"]) == 0
    out = capsys.readouterr().out
    assert "controller       adaptive (model ufss_depth_vehicle, controller_file " \
           "ufss_depth_vehicle)" in out
    # The probing legs are listed (the PRBS on line 2).
    assert "probing legs          1" in out
    assert ("waypoint[4] (end of line 2): elevator 2 deg prbs, bit 5 s, register 9 bits, "
            "seed 1") in out
    plan = controller_plan("survey_adaptive", None, {})
    assert plan.law == "adaptive"
    assert plan.sources == {"law": "mission file", "model": "mission file",
                            "controller_file": "mission file", "heading_model": "default",
                            "heading_controller_file": "default"}
    assert Path(plan.files["model"]) == data.resolve("models", "ufss_depth_vehicle")
    assert plan.notes == ()


def test_check_says_when_a_mission_names_no_controller(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "survey"]) == 0
    out = capsys.readouterr().out
    assert "controller       not named" in out and "probing legs          0" in out
    assert main(["check", "survey", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["controller"] is None and s["probes"] == []


@pytest.mark.parametrize("table, key, what", [
    ('law = "pid"\n', "controller.law", '"pid" is not a flight controller; allowed: '
     '"classical", "lqg", "adaptive", "adaptive-online"'),
    ('law = "classical"\nmodel = "ufss_depth_vehicle"\n', "controller.model",
     'law "classical" takes no model'),
    ('law = "adaptive"\ndesign_model = "ufss_depth_vehicle"\n', "controller.design_model",
     'applies to law "lqg"'),
    ('law = "lqg"\nschedule = "s"\n', "controller.schedule", 'applies to law "adaptive"'),
    ('law = "lqg"\ngains = 1\n', "gains", "unknown field"),
])
def test_bad_tables_are_refused_with_file_line_and_key(tmp_path: Path, table: str, key: str,
                                                      what: str,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    p = _mission(tmp_path, table)
    line = _line(p, key.split(".")[-1])
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"{p}:{line}: " in err and key in err and what in err, err
    with pytest.raises(UfssError, match=f"{p}:{line}: "):
        ufss.run(p)


def test_files_resolve_as_shipped_names_or_relative_to_the_mission(tmp_path: Path) -> None:
    sub = tmp_path / "files"
    sub.mkdir()
    shutil.copy(data.resolve("controllers", "ufss_depth_vehicle"), sub / "mine.toml")
    folder = tmp_path / "missions"
    folder.mkdir()
    p = _mission(folder, 'law = "lqg"\nmodel = "ufss_depth_vehicle"\n'
                         'controller_file = "../files/mine.toml"\n')
    plan = controller_plan(p, None, {})
    assert Path(plan.files["controller_file"]) == folder / "../files/mine.toml"
    assert Path(plan.files["model"]) == data.resolve("models", "ufss_depth_vehicle")
    # A file the mission names that does not exist: the mission file, line and key.
    bad = _mission(folder, 'law = "lqg"\nmodel = "nowhere.toml"\n', "bad.toml")
    with pytest.raises(UfssError, match=rf"{bad}:{_line(bad, 'model')}: controller.model: "
                                        r"nowhere.toml: no such model file \(in "):
        controller_plan(bad, None, {})
    sched = _mission(folder, 'law = "adaptive"\nschedule = "no-schedule"\n', "s.toml")
    with pytest.raises(UfssError, match=rf"{sched}:{_line(sched, 'schedule')}: "
                                        "controller.schedule: 'no-schedule': not a schedule"):
        controller_plan(sched, None, {})


def test_options_override_the_mission_file_and_say_so(tmp_path: Path) -> None:
    p = _mission(tmp_path, 'law = "adaptive"\nmodel = "ufss_depth_vehicle"\n'
                           'schedule = "somewhere"\n')
    # The law overridden: the mission's schedule (adaptive only) is not used, and said so.
    plan = controller_plan(p, "lqg", {"controller_file": "ufss_depth_vehicle"})
    assert plan.law == "lqg"
    assert plan.sources == {"law": "option", "model": "mission file",
                            "controller_file": "option", "heading_model": "default",
                            "heading_controller_file": "default"}
    assert "schedule" not in plan.files
    assert any("overrides the mission file's controller.law = 'adaptive'" in n and
               f"{p}:{_line(p, 'law')}" in n for n in plan.notes), plan.notes
    assert any("controller.schedule" in n and "not used" in n for n in plan.notes)
    # A file option over the mission's file.
    plan = controller_plan(p, "lqg", {"model": "ufss_depth_vehicle"})
    assert plan.sources["model"] == "option"
    assert any("model (option) overrides the mission file's controller.model" in n
               for n in plan.notes)
    # classical from the option: none of the mission's files.
    plan = controller_plan(p, "classical", {})
    assert plan.files == {} and plan.sources == {"law": "option"}
    # An option the flown law (from the mission file) does not take.
    with pytest.raises(UfssError, match="design_model: only with controller 'lqg'; the "
                                        "controller flown is 'adaptive' \\(mission file\\)"):
        controller_plan(p, None, {"design_model": "ufss_depth_vehicle"})
    assert set(FILE_KEYS) == {"model", "controller_file", "design_model", "schedule",
                              "heading_model", "heading_controller_file"}


def test_a_run_records_where_its_controller_came_from(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    p = _mission(tmp_path, 'law = "lqg"\nmodel = "ufss_depth_vehicle"\n')
    out = tmp_path / "out"
    assert main(["run", str(p), "--controller-file", "ufss_depth_vehicle", "--out",
                 str(out)]) == 0
    printed = capsys.readouterr().out
    assert "controller               lqg (mission file); model ufss_depth_vehicle.toml " \
           "(mission file), controller_file ufss_depth_vehicle.toml (option)" in printed
    s = json.loads((out / "summary.json").read_text())
    assert s["controller"] == "lqg"
    assert s["controller_sources"] == {"law": "mission file", "model": "mission file",
                                       "controller_file": "option", "heading_model": "default",
                                       "heading_controller_file": "default"}
    assert s["controller_notes"] == []
    # The command line's law over the mission file's: classical flies, and says so.
    out2 = tmp_path / "out2"
    assert main(["run", str(p), "--controller", "classical", "--out", str(out2)]) == 0
    printed = capsys.readouterr().out
    assert "note: controller 'classical' (option) overrides the mission file's controller.law" \
        in printed
    s = json.loads((out2 / "summary.json").read_text())
    assert s["controller"] == "classical" and "phase2_files" not in s
    assert s["controller_sources"] == {"law": "option"}
    # An option the mission's law does not take is refused, naming the option.
    assert main(["run", str(p), "--schedule", str(tmp_path), "--out",
                 str(tmp_path / "out3")]) == 2
    err = capsys.readouterr().err
    assert "--schedule" in err and "the mission file's controller.law lqg" in err
    assert not (tmp_path / "out3").exists()


def test_a_mission_without_a_table_keeps_its_summary() -> None:
    # The demo's summary.json stays the baseline's: no controller_sources without a choice.
    from ufss.telemetry import summary_document

    r = ufss.run(Path(__file__).parent / "data" / "small.toml")
    assert r.controller == "classical" and r.controller_sources == {"law": "default"}
    assert "controller_sources" not in summary_document(r, 0.0)


def test_the_campaign_factor_overrides_the_mission_file(tmp_path: Path) -> None:
    from ufss.campaign.mission_kind import MISSION

    p = _mission(tmp_path, 'law = "lqg"\n')
    base = {f.name: f.default for f in MISSION.factors.values()}
    base["mission"] = str(p)
    assert base["controller"] is None
    unset = MISSION.replay(base, 3)
    assert "--controller" not in unset
    set_ = MISSION.replay({**base, "controller": "classical"}, 3)
    assert set_[set_.index("--controller") + 1] == "classical"
    flown = MISSION.execute({**base, "controller": "classical"}, 0)
    mission_law = MISSION.execute(base, 0)
    assert flown["success"] is not None and mission_law["success"] is not None
    r = ufss.run(p, controller="classical")
    assert r.controller == "classical" and not any(n.startswith("stc_") for n in r.signals)
    r = ufss.run(p)
    assert r.controller == "lqg" and "stc_mode" in r.signals


def test_the_shipped_adaptive_mission_flies_to_completion(tmp_path: Path) -> None:
    import pandas as pd

    out = tmp_path / "sa"
    assert main(["run", "survey_adaptive", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["controller"] == "adaptive" and s["completed"]
    assert s["controller_sources"]["law"] == "mission file"
    df = pd.read_csv(out / "telemetry.csv")
    assert (df["stc_unsafe_index"] == 0).all()
    assert {"adapting", "held"} <= set(df["stc_mode"])
    # The probe on line 2 reaches the elevator; the report draws the convergence.
    assert (df["probe_elevator_deg"].abs() > 1.9).any()
    text = (out / "report.html").read_text(encoding="utf-8")
    assert '<h2 id="convergence_depth">' in text and '<h2 id="stc_mode_depth">' in text


def test_check_lists_square_wave_and_timed_probes(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    text = SMALL.replace('capture_radius_ft = 150\npopup = true',
                         'capture_radius_ft = 150\npopup = true\nprobe = { channel = "rudder", '
                         'signal = "square", amplitude_deg = 1.5, period_s = 60 }', 1)
    text += ('\n[[timed]]\nstart_s = 2000\nduration_s = 100\ndepth_ft = 100\nprobe = { channel '
             '= "elevator", signal = "prbs", amplitude_deg = 2, bit_s = 4 }\n')
    p = tmp_path / "p.toml"
    p.write_text(text)
    assert main(["check", str(p)]) == 0
    out = capsys.readouterr().out
    assert "probing legs          2" in out
    assert "    waypoint[1] (east): rudder 1.5 deg square, period 60 s" in out
    assert "    timed[1]: elevator 2 deg prbs, bit 4 s, register 9 bits, seed 1" in out
