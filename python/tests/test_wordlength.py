"""``ufss wordlength``: outputs, the findings it is built to show, and bad arguments."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from ufss.cli import main


def test_wordlength_writes_everything(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "wl"
    assert main(["wordlength", "--steps", "20000", "--check-every", "5000", "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert names == {"ill_conditioned.csv", "long_run.csv", "long_run_summary.csv", "wordlength.json", "wordlength.png"}
    ill = pd.read_csv(out / "ill_conditioned.csv")
    assert set(ill["method"]) == {"ud", "conventional", "joseph"}
    assert set(ill["dtype"]) == {"f64", "f32", "f16", "bf16"}
    # The findings the study exists for: U-D stays positive definite everywhere; the
    # conventional f32 filter fails outright below sqrt(eps_f32) = 3.4e-4.
    assert ill.loc[ill["method"] == "ud", "positive_definite"].all()
    conv32 = ill[(ill["method"] == "conventional") & (ill["dtype"] == "f32")]
    assert conv32.loc[conv32["failed"], "d"].max() < 3.5e-4
    # In bfloat16 too: U-D positive definite to d = 2^-7, the conventional form refused.
    bf = ill[ill["dtype"] == "bf16"]
    assert bf.loc[bf["method"] == "ud", "positive_definite"].all()
    assert bf.loc[bf["method"] == "conventional", "failed"].any()
    long = pd.read_csv(out / "long_run.csv")
    assert long["step"].max() == 20000
    assert set(long["case"]) == {"random constants", "Markov, tau = 1 h"}
    summary = pd.read_csv(out / "long_run_summary.csv")
    ud32 = summary[(summary["method"] == "ud") & (summary["dtype"] == "f32")]
    assert ud32["first_not_pd_step"].isna().all() and ud32["failed_at_step"].isna().all()
    doc = json.loads((out / "wordlength.json").read_text())
    assert doc["long_run"]["steps"] == 20000
    assert (out / "wordlength.png").stat().st_size > 10_000
    text = capsys.readouterr().out
    assert "Ill-conditioned update" in text and "Long run" in text


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--steps", "0"], '--steps: "0" is zero; a number of steps is an integer from 1'),
        (["--steps", "100", "--check-every", "1000"],
         "--check-every: 1000 is more than --steps (100); allowed 1 to 100"),
        (["--seed", "-1"], '--seed: "-1" is negative; a seed is an integer from 0'),
    ],
)
def test_bad_arguments_exit_2_and_write_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    out = tmp_path / "wl"
    assert main(["wordlength", *argv, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_missing_parents_are_created_and_removed_again_on_failure(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "no" / "such" / "dir"
    assert main(["wordlength", "--steps", "10", "--check-every", "5", "--out", str(out)]) == 0
    assert (out / "wordlength.png").exists()
    # An ancestor that is a file: refused, nothing created.
    (tmp_path / "file").write_text("x")
    bad = tmp_path / "file" / "sub" / "dir"
    assert main(["wordlength", "--steps", "10", "--check-every", "5", "--out", str(bad)]) == 2
    assert "is not a directory" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "no"]
