"""The HTML campaign report (ufss.campaign.report) on synthetic results tables that follow
the output contract: written, self-contained, names the worst runs, survives all-failed runs,
single-level factors and NaN figures."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ufss.campaign.report import write_report


def _table(n: int = 60, seed: int = 1) -> tuple[pd.DataFrame, dict]:
    rng = np.random.default_rng(seed)
    speed = rng.uniform(0.0, 0.5, n)
    fix = rng.choice(["omega", "gps"], n)
    err = 50 + 400 * speed + rng.normal(0, 5, n)
    status = np.where(np.arange(n) % 17 == 5, "error", "ok")
    df = pd.DataFrame({
        "run": np.arange(n, dtype="int64"),
        "kind": "mission",
        "seed": rng.integers(0, 2**63, n).astype("uint64"),
        "current_speed": speed,
        "fix": fix,
        "mission": "survey",
        "status": status,
        "error": [None if s == "ok" else "vehicle: trim failed at 9 kn" for s in status],
        "wall_s": rng.uniform(1, 3, n),
        "replay": [f"ufss run survey --seed {i} --current {s:.3f}m/s,0m/s"
                   for i, s in enumerate(speed)],
        "nav_error_final_m": np.where(status == "ok", err, np.nan),
        "completed": [bool(e < 200) if s == "ok" else None for e, s in zip(err, status)],
        "waypoints_captured": np.where(status == "ok", rng.integers(3, 9, n), np.nan),
    })
    # The worst: run 10 (ran) misses the recovery point by 5 km and captures nothing.
    if n > 10:
        df.loc[10, ["nav_error_final_m", "waypoints_captured"]] = [5000.0, 0.0]
        df.loc[10, "completed"] = False
    meta = {"name": "synthetic", "spec_text": "name = 'synthetic'\n", "spec_sha256": "ab" * 32,
            "seed": 7, "kind": "mission", "factors": ["current_speed", "fix", "mission"],
            "figures": [{"name": "nav_error_final_m", "help": "final nav error", "kind": "float"},
                        {"name": "completed", "help": "mission completed", "kind": "bool"},
                        {"name": "waypoints_captured", "help": "captures", "kind": "int"}],
            "runs": n, "ufss_version": "0.1.0"}
    return df, meta


def _self_contained(text: str) -> None:
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    for m in re.finditer(r'(?:src|href)="([^"]*)"', text):
        assert m.group(1).startswith("data:"), m.group(1)
    assert "http://" not in text and "https://" not in text
    assert "<script" not in text


def test_report_is_written_self_contained_and_names_the_worst_runs(tmp_path: Path) -> None:
    df, meta = _table()
    out = tmp_path / "report.html"
    write_report(df, meta, out)
    text = out.read_text(encoding="utf-8")
    _self_contained(text)
    for section in ("Success by factor", "Distributions", "Sensitivity", "Worst runs",
                    "Failures", "Spearman"):
        assert section in text, section
    # Continuous factor binned, choice factor by level, single-level factor said.
    assert "current_speed (quantile bin)" in text and "<td>gps</td>" in text
    assert "<b>mission</b> = survey" in text
    # The worst run (not completed, largest error) with its replay command, first in its table.
    worst = df.loc[10]
    worst_part = text.split('id="worst"')[1].split('id="failures"')[0]
    first_replay = re.search(r'<pre class="cmd">([^<]*)</pre>', worst_part)
    assert first_replay and first_replay.group(1) == worst.replay
    # Failures grouped with their message and replay.
    fail_part = text.split('id="failures"')[1]
    assert "vehicle: trim failed at 9 kn" in fail_part
    assert df[df.status == "error"].replay.iloc[0] in fail_part
    assert text.count("data:image/png;base64,") >= 2


def test_all_failed(tmp_path: Path) -> None:
    df, meta = _table(12)
    df["status"] = "panic"
    df["error"] = "thread panicked"
    for c in ("nav_error_final_m", "waypoints_captured"):
        df[c] = np.nan
    df["completed"] = None
    out = tmp_path / "r.html"
    write_report(df, meta, out)
    text = out.read_text(encoding="utf-8")
    _self_contained(text)
    assert "No run ran" in text and "thread panicked" in text


def test_single_level_factors_and_nan_figures(tmp_path: Path) -> None:
    df, meta = _table(20)
    df["current_speed"] = 0.25
    df["fix"] = "omega"
    df.loc[::3, "nav_error_final_m"] = np.nan
    df["waypoints_captured"] = np.nan
    out = tmp_path / "r.html"
    write_report(df, meta, out)
    text = out.read_text(encoding="utf-8")
    _self_contained(text)
    assert "No factor varies" in text
    assert "No finite value" in text and "waypoints_captured" in text
    assert "NaN/null" not in text or "nav_error_final_m" in text


def test_missing_contract_columns_are_refused(tmp_path: Path) -> None:
    df, meta = _table(5)
    with pytest.raises(ValueError, match="status"):
        write_report(df.drop(columns=["status"]), meta, tmp_path / "r.html")
    assert not (tmp_path / "r.html").exists()
