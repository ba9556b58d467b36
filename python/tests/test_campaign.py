"""Campaigns (issue #11): campaign files, expansion, seeds, execution on threads and Dask,
resumption, failures recorded, and replay commands that reproduce a run bit for bit."""

from __future__ import annotations

import json
import shlex
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd
import pytest

import ufss
from ufss import cli
from ufss.campaign import engine, kinds, load_kinds
from ufss.campaign.kinds import Factor, Figure
from ufss.campaign.spec import DESIGN_KEY, load_campaign, parse_campaign, run_seed
from ufss.errors import UfssError

load_kinds()

MISSION = """
name = "t"
kind = "mission"
seed = 7
design = "factorial"
seeds = 2
[factors]
mission = "survey"
fix = ["omega", "gps"]
current_speed = ["0.2kn", "0.8kn"]
current_direction = "135deg"
noise_scale = 1.5
depth_wild_probability = 0.01
depth_wild_size = "100ft"
"damping.linear[4]" = 1.05
mass = "2kg"
"""


class Flaky:
    """A fast test kind: run x fails when x is 2 (an error) or 3 (a Rust panic)."""

    name = "flaky"
    factors = {"x": Factor("x", "integer", "level", low=0, high=100)}
    figures = (Figure("y", "x times the seed's low bits", "int"),)
    calls: list[int] = []

    def execute(self, config: Mapping[str, Any], seed: int) -> dict[str, Any]:
        self.calls.append(config["x"])
        if config["x"] == 2:
            raise ValueError("two is refused")
        if config["x"] == 3:
            raise type("PanicException", (BaseException,), {})("index out of bounds")
        return {"y": config["x"] * (seed % 1000)}

    def replay(self, config: Mapping[str, Any], seed: int) -> list[str]:
        return ["ufss", "flaky", str(config["x"]), "--seed", str(seed)]


FLAKY = kinds.register(Flaky())
FLAKY_SPEC = 'kind = "flaky"\nseed = 3\nseeds = 3\n[factors]\nx = [0, 1, 2, 3, 4]\n'


def spec(text: str, tmp_path: Path, name: str = "c.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def frame(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=["wall_s"]).reset_index(drop=True)


@pytest.mark.parametrize("text, words", [
    ('kind = "mission"\n[factors]\ncurent_speed = "1kn"\n', ["factors.curent_speed",
                                                              "not a factor"]),
    ('kind = "mission"\n[factors]\ncurrent_speed = 0.5\n', ["factors.current_speed",
                                                            "no unit"]),
    ('kind = "mission"\n[factors]\ncurrent_speed = "0.5ft"\n', ["factors.current_speed",
                                                                "not a speed unit"]),
    ('kind = "mission"\n[factors]\nfix = ["omega", 3]\n', ["factors.fix[2]", "not text"]),
    ('kind = "mission"\ndesign = "lhs"\nsize = 10\n[factors]\n'
     'current_speed = { uniform = ["1kn", "0.5kn"] }\n', ["factors.current_speed.uniform",
                                                         "not below"]),
    ('kind = "mission"\ndesign = "lhs"\nsize = 10\n[factors]\n'
     'noise_scale = { normal = [1.0, 0.1], low = 5.0, high = 6.0 }\n',
     ["factors.noise_scale", "no probability"]),
    ('kind = "mission"\ndesign = "lhs"\nsize = 10\n[factors]\n'
     'noise_scale = { normal = [1.0, -0.1] }\n', ["normal[2]", "not positive"]),
    ('kind = "mission"\n[factors]\ncurrent_speed = "9kn"\n', ["out of range"]),
    ('kind = "mission"\n[factors]\nfix = []\n', ["factors.fix", "no level"]),
    ('kind = "mission"\ndesign = "list"\n', ["empty"]),
    ('kind = "mission"\n[factors]\nnoise_scale = { uniform = [1.0, 2.0] }\n', ["lhs"]),
    ('kind = "boat"\n', ["kind", "mission"]),
    ('kind = "mission"\nseeds = 0\n', ["seeds"]),
    ('kind = "mission"\ncolour = 1\n', ["colour", "unknown key"]),
    ('kind = "mission"\n[factors]\nfix_cep = "10m"\n', ["fix_cep: needs fix"]),
    ('kind = "mission"\n[factors]\nmission = "nowhere"\n', ["nowhere"]),
])
def test_bad_campaign_files_are_refused_naming_the_file_and_key(text: str, words: list[str],
                                                                tmp_path: Path) -> None:
    p = spec(text, tmp_path)
    with pytest.raises(UfssError) as e:
        load_campaign(p)
    msg = str(e.value)
    assert msg.startswith(str(p)), msg
    for w in words:
        assert w in msg, msg
    # ... and on the command line, one line, nothing written.
    out = tmp_path / "out"
    assert cli.main(["campaign", str(p), "--out", str(out)]) == 2
    assert not out.exists()


def test_factorial_expansion_counts_and_order(tmp_path: Path) -> None:
    c = load_campaign(spec(MISSION, tmp_path))
    assert (len(c.configs), c.seeds, c.runs) == (4, 2, 8)
    assert [cfg["fix"] for cfg in c.configs] == ["omega", "omega", "gps", "gps"]
    assert c.configs[1]["current_speed"] == pytest.approx(0.8 * ufss.units.KN)
    cfg, seed = c.run(3)
    assert cfg is c.configs[1] and seed == run_seed(7, 3)
    assert c.configs[0]["scenario"] is None and c.configs[0]["vehicle"] == "ufss"


def test_latin_hypercube_puts_one_point_in_every_stratum(tmp_path: Path) -> None:
    n = 50
    c = load_campaign(spec(f'kind = "mission"\ndesign = "lhs"\nsize = {n}\nseed = 5\n'
                           '[factors]\ncurrent_speed = { uniform = ["0kn", "1kn"] }\n'
                           'noise_scale = { normal = [1.0, 0.3], low = 0.5, high = 1.5 }\n'
                           'fix = ["omega", "gps"]\n', tmp_path))
    speed = np.array([cfg["current_speed"] for cfg in c.configs]) / (1.0 * ufss.units.KN)
    assert sorted(np.floor(speed * n).astype(int)) == list(range(n))
    noise = np.array([cfg["noise_scale"] for cfg in c.configs])
    assert noise.min() >= 0.5 and noise.max() <= 1.5
    assert [cfg["fix"] for cfg in c.configs].count("gps") == n // 2
    again = load_campaign(spec(c.text, tmp_path, "again.toml"))
    assert [dict(x) for x in again.configs] == [dict(x) for x in c.configs]
    other = load_campaign(spec(c.text.replace("seed = 5", "seed = 6"), tmp_path, "o.toml"))
    assert [x["current_speed"] for x in other.configs] != [x["current_speed"]
                                                           for x in c.configs]


def test_run_seeds_are_spawned_from_the_campaign_seed_and_the_index() -> None:
    ss = np.random.SeedSequence(11, spawn_key=(4,))
    assert run_seed(11, 4) == int(ss.generate_state(1, dtype=np.uint64)[0])
    seeds = [run_seed(11, i) for i in range(1000)]
    assert len(set(seeds)) == 1000 and run_seed(11, DESIGN_KEY) not in seeds
    assert [run_seed(11, i) for i in reversed(range(1000))] == seeds[::-1]


def test_failures_are_recorded_and_the_campaign_goes_on(tmp_path: Path) -> None:
    c = parse_campaign(FLAKY_SPEC, tmp_path / "f.toml")
    runs = engine.run_campaign(c, tmp_path / "out", workers=2)
    assert list(runs["run"]) == list(range(15))
    by_x = runs.groupby("x")["status"].agg(set).to_dict()
    assert by_x == {0: {"ok"}, 1: {"ok"}, 2: {"error"}, 3: {"panic"}, 4: {"ok"}}
    bad = runs[runs["x"] == 2].iloc[0]
    assert bad["error"] == "ValueError: two is refused" and pd.isna(bad["y"])
    assert runs[runs["status"] == "ok"]["error"].isna().all()
    assert runs["seed"].dtype == np.uint64
    assert list(runs["replay"])[0] == f"ufss flaky 0 --seed {run_seed(3, 0)}"
    meta = json.loads((tmp_path / "out" / "campaign.json").read_text())
    assert meta["runs"] == 15 and meta["kind"] == "flaky" and meta["factors"] == ["x"]
    assert meta["figures"] == [{"name": "y", "help": "x times the seed's low bits",
                                "kind": "int"}]
    assert pd.read_parquet(tmp_path / "out" / "runs.parquet").equals(runs)


def test_an_interrupted_campaign_resumes_without_redoing_runs(tmp_path: Path) -> None:
    c = parse_campaign(FLAKY_SPEC, tmp_path / "f.toml")
    full = engine.run_campaign(c, tmp_path / "full", workers=1, batch=2)
    out = tmp_path / "part"

    def stop(done: int, failed: int, total: int) -> None:
        if done >= 6:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        engine.run_campaign(c, out, workers=1, batch=2, progress=stop)
    kept = pd.read_parquet(out / "runs.parquet")
    assert 6 <= len(kept) < 15
    FLAKY.calls.clear()
    resumed = engine.run_campaign(c, out, workers=2, batch=2)
    assert len(FLAKY.calls) == 15 - len(kept)
    assert frame(resumed).equals(frame(full))
    # A limit takes the first runs, and a later full run adds only the rest.
    lim = engine.run_campaign(c, tmp_path / "lim", workers=2, limit=4)
    assert list(lim["run"]) == [0, 1, 2, 3]


def test_a_folder_holding_another_campaign_is_refused_untouched(tmp_path: Path) -> None:
    c = parse_campaign(FLAKY_SPEC, tmp_path / "f.toml")
    out = tmp_path / "out"
    engine.run_campaign(c, out, limit=2)
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    other = parse_campaign(FLAKY_SPEC.replace("seed = 3", "seed = 4"), tmp_path / "g.toml")
    with pytest.raises(UfssError, match="holds a different campaign"):
        engine.run_campaign(other, out)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "notes.txt").write_text("mine")
    with pytest.raises(UfssError, match="not a campaign folder"):
        engine.run_campaign(c, junk)
    assert [p.name for p in junk.iterdir()] == ["notes.txt"]


def test_mission_campaign_is_identical_on_1_and_2_threads_and_dask(tmp_path: Path) -> None:
    p = spec(MISSION, tmp_path)
    one = ufss.campaign(p, tmp_path / "one", workers=1, report=False)
    two = ufss.campaign(p, tmp_path / "two", workers=2, report=False)
    assert (one["status"] == "ok").all(), one["error"].tolist()
    assert frame(one).equals(frame(two))
    assert len(set(one["nav_error_final_m"])) == 8
    pytest.importorskip("distributed")
    c = load_campaign(p)
    dask = engine.run_campaign(c, tmp_path / "dask", workers=2, dask="local", batch=3)
    assert frame(dask).equals(frame(one))


def test_replay_commands_reproduce_the_runs_bit_for_bit(tmp_path: Path) -> None:
    p = spec(MISSION, tmp_path)
    runs = ufss.campaign(p, tmp_path / "c", limit=4, workers=2, report=False)
    for i in (1, 2):
        row = runs.iloc[i]
        argv = shlex.split(row["replay"])
        assert argv[:2] == ["ufss", "run"] and "--set" in argv and "--perturb" in argv
        out = tmp_path / f"replay{i}"
        assert cli.main(argv[1:] + ["--out", str(out)]) == 0
        s = json.loads((out / "summary.json").read_text())
        assert s["final_position_error_m"] == row["nav_error_final_m"]
        for k in ("max_depth_m", "dr_error_percent_max", "dr_error_percent_mean",
                  "mission_time_s", "distance_run_m", "waypoints_captured",
                  "final_distance_to_recovery_m", "fixes_accepted"):
            assert s[k] == row[k], k
        assert s["seed"] == row["seed"] and s["fix"] == row["fix"]


def test_campaign_command_writes_the_dataset_and_resumes(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    p = spec(MISSION, tmp_path)
    out = tmp_path / "cli"
    assert cli.main(["campaign", str(p), "--out", str(out), "--limit", "2", "--workers",
                     "2", "--no-report", "--telemetry"]) == 0
    assert "2 of 8 runs finished, 0 failed" in capsys.readouterr().out
    assert cli.main(["check", "--campaign", str(p)]) == 0
    assert "4 configurations x 2 seeds = 8 runs" in capsys.readouterr().out
    df = pd.read_parquet(out / "runs.parquet")
    assert list(df.columns[:4]) == ["run", "kind", "seed", "mission"]
    assert list(df["run"]) == [0, 1]
    tel = pd.read_parquet(out / "telemetry" / "run-000001.parquet")
    assert len(tel) == df["mission_time_s"][1] + 1 and "depth_ft" in tel


def test_the_shipped_qualification_campaign_reads() -> None:
    c = load_campaign("qualification")
    assert c.runs >= 1000 and c.kind.name == "mission"
    speeds = np.array([cfg["current_speed"] for cfg in c.configs])
    assert speeds.min() >= 0 and speeds.max() <= 1.0 * ufss.units.KN
    assert {cfg["fix"] for cfg in c.configs} == {"omega", "gps"}
    assert "qualification" in ufss.data.names("campaigns")
    scale = np.array([cfg["elevators.deflection_effectiveness"] for cfg in c.configs])
    assert scale.min() >= 0.9 and scale.max() <= 1.1 and np.ptp(scale) > 0.19


def test_dask_missing_is_refused_before_anything_is_written(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "distributed" else real(name, *a))
    c = load_campaign(spec(MISSION, tmp_path))
    with pytest.raises(UfssError, match=r"--dask needs dask.distributed"):
        engine.run_campaign(c, tmp_path / "out", dask="local")
    assert not (tmp_path / "out").exists()
