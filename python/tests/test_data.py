"""``ufss.data``: shipped files by name wherever a file is asked for, and the example log."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import ufss
from ufss import data
from ufss.cli import main
from ufss.errors import UfssError
from ufss.identify import TELEMETRY_COLUMNS

ROOT = Path(__file__).resolve().parents[2]


def test_names_are_the_shipped_files() -> None:
    assert data.names("missions") == ["adapt_study", "probe_quiet", "survey", "survey_adaptive",
                                      "survey_probe",
                                      "timed"]
    assert data.names("scenarios") == ["adapt_faults", "adapt_study", "demo", "faults",
                                       "phase2_faults"]
    assert data.names("vehicles") == ["npsauv", "remus100", "ufss"]
    assert data.names("models") == ["glider_heading", "ufss_depth", "ufss_depth_vehicle",
                                    "ufss_heading"]
    assert data.names("controllers") == ["ufss_depth", "ufss_depth_vehicle", "ufss_heading"]
    assert data.names("logformats") == ["glider_comet", "telemetry"]
    assert data.names("logs") == ["example", "glider_comet"]
    with pytest.raises(UfssError, match="not a kind of shipped file; allowed: vehicles"):
        data.names("campaign")


def test_checkout_folders_are_the_package_folders() -> None:
    # One copy of each file: the top-level folders of the checkout lead into the package.
    for kind in ("vehicles", "models", "missions", "scenarios", "controllers"):
        assert (ROOT / kind).resolve() == data.shipped(kind, data.names(kind)[0]).parent.resolve()


def test_resolve_file_name_folder_and_unknown(tmp_path: Path, monkeypatch) -> None:
    assert data.resolve("missions", "survey") == data.shipped("missions", "survey")
    assert data.resolve("missions", "survey.toml").name == "survey.toml"
    # An existing file wins over a shipped name, and is used as given.
    monkeypatch.chdir(tmp_path)
    Path("survey.toml").write_text("# mine\n")
    assert data.resolve("missions", "survey.toml") == Path("survey.toml")
    # A folder named like a shipped file does not hide it; other folders are refused as such.
    (tmp_path / "demo").mkdir()
    assert data.resolve("scenarios", "demo") == data.shipped("scenarios", "demo")
    with pytest.raises(UfssError, match=r"^missions: is a folder; a mission file \(\.toml\) "
                                        r"or a shipped mission name is required "
                                        r"\(shipped: adapt_study, probe_quiet, survey, survey_adaptive, survey_probe, timed\)$"):
        (tmp_path / "missions").mkdir()
        data.resolve("missions", "missions")
    with pytest.raises(UfssError, match=r"nosuch: no such scenario file, and not a shipped "
                                        r"scenario name \(shipped: adapt_faults, adapt_study, demo, faults, "
                                        r"phase2_faults\)"):
        data.resolve("scenarios", "nosuch")
    # A name with a folder part is a path, never a shipped name.
    with pytest.raises(UfssError, match="no such model file"):
        data.resolve("models", os.path.join("elsewhere", "ufss_depth"))
    with pytest.raises(UfssError, match="not a shipped log name"):
        data.shipped("logs", "survey")


def test_vehicle_load_follows_the_same_rule(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ufss").mkdir()
    assert ufss.Vehicle.load("ufss").name == ufss.Vehicle.load(
        str(data.shipped("vehicles", "ufss"))).name
    with pytest.raises(UfssError, match=r"^vehicles: is a folder; a vehicle file \(\.toml\)"):
        (tmp_path / "vehicles").mkdir()
        ufss.Vehicle.load("vehicles")
    for name in data.names("vehicles"):  # Rust embeds exactly the files the package ships
        assert ufss.Vehicle.load(name).summary() == ufss.Vehicle.load(
            str(data.shipped("vehicles", name))).summary()


def test_commands_take_shipped_names_and_list_them(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["check", "timed", "--scenario", "faults"]) == 0
    assert 'valid mission "' in capsys.readouterr().out
    (tmp_path / "missions").mkdir()
    assert main(["run", "missions"]) == 2
    err = capsys.readouterr().err
    assert "missions: is a folder; a mission file (.toml) or a shipped mission name" in err
    for argv, names in ((["run", "--help"], "probe_quiet, survey, survey_adaptive, survey_probe, timed"), (["run", "--help"], "demo, faults"),
                        (["identify", "--help"], "ufss_depth, ufss_depth_vehicle"),
                        (["identify", "--help"], "example"),
                        (["trim", "--help"], "npsauv, remus100, ufss")):
        assert main(argv) == 0
        assert names in " ".join(capsys.readouterr().out.split()), argv


def test_example_log_identifies_out_of_the_box(tmp_path: Path, capsys) -> None:
    log = pd.read_csv(data.shipped("logs", "example"))
    assert list(log.columns) == ["t_s", "elevator_deg", "depth_ft", "pitch_deg", "pitch_rate_dps"]
    assert np.allclose(np.diff(log["t_s"]), 1.0) and set(log["elevator_deg"]) == {-1.0, 1.0}
    res = ufss.identify("example", "ufss_depth")
    # The 6-DOF vehicle against the model reduced from it (truth -8.043, -0.3197): close in
    # A12, the weaker A13 within 30 %.
    assert abs(res.estimate["A12"] / -8.043377 - 1) < 0.05
    assert abs(res.estimate["A13"] / -0.319678 - 1) < 0.3
    assert min(res.fit["prediction"]["holdout"].values()) > 60.0
    assert main(["identify", "example", "--model", "ufss_depth", "--no-plot",
                 "--out", str(tmp_path / "id")]) == 0
    assert (tmp_path / "id" / "estimate.json").is_file()


def test_example_log_is_what_its_script_makes(tmp_path: Path) -> None:
    import runpy

    script = runpy.run_path(str(ROOT / "scripts" / "example_log.py"))
    out = tmp_path / "example.csv"
    script["make_log"](out, **script["DEFAULTS"])
    assert out.read_text() == data.shipped("logs", "example").read_text()


def test_run_telemetry_identifies_with_the_column_map(tmp_path: Path, capsys) -> None:
    small = tmp_path / "small.toml"
    small.write_text((Path(__file__).parent / "data" / "small.toml").read_text())
    out = tmp_path / "run"
    assert main(["run", str(small), "--out", str(out)]) == 0
    tel = out / "telemetry.csv"
    with pytest.raises(UfssError, match="missing input column for `elevator`"):
        ufss.identify(tel, "ufss_depth")
    res = ufss.identify(tel, "ufss_depth", columns=TELEMETRY_COLUMNS, trim="mean")
    assert set(res.estimate) == {"A12", "A13"}
    assert res.rejected_by_output["pitch_rate"] == 0  # not logged: nothing to accept or reject
    assert res.fit["prediction"]["used"]["pitch_rate"] is None
    argv = ["identify", str(tel), "--model", "ufss_depth", "--no-plot", "--trim", "mean",
            "--out", str(tmp_path / "id")]
    columns = [a for k, v in TELEMETRY_COLUMNS.items() for a in ("--column", f"{k}={v or ''}")]
    assert main(argv + columns) == 0
    capsys.readouterr()
    assert main(argv + ["--column", "elevator_deg"]) == 2
    assert '--column: "elevator_deg" is not NAME=VALUE' in capsys.readouterr().err
    with pytest.raises(UfssError, match="has no column 'rudder_cmd'; it has time_s, lat_deg"):
        ufss.identify(tel, "ufss_depth", columns={"elevator_deg": "rudder_cmd"})
