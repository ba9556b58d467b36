"""The flight CCS flown in f32 (``ufss run --word``, ``ufss.run(word=...)``, the campaign
factor ``word``; docs/phase2.md, "The f32 flight computer"): what flew is recorded, another
word is refused by name, a study does not mix words."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import ufss
from ufss.cli import main
from ufss.errors import UfssError
from ufss.run import WORDS

#: A two-waypoint mission shared with test_run.py.
SMALL = (Path(__file__).parent / "data" / "small.toml").read_text()


@pytest.fixture()
def small(tmp_path: Path) -> Path:
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    return p


def test_f32_run_records_its_word_and_f64_files_keep_their_keys(small: Path,
                                                                tmp_path: Path) -> None:
    assert WORDS == ("f64", "f32")
    out32, out64 = tmp_path / "f32", tmp_path / "f64"
    assert main(["run", str(small), "--word", "f32", "--out", str(out32)]) == 0
    assert main(["run", str(small), "--out", str(out64)]) == 0
    s32 = json.loads((out32 / "summary.json").read_text())
    s64 = json.loads((out64 / "summary.json").read_text())
    assert s32["word"] == "f32" and "word" not in s64
    assert s32["completed"] and s32["surfaced"]
    assert set(s32) - set(s64) == {"word"}
    # The f32 CCS flies the same mission, not the same numbers.
    assert s32["max_depth_m"] != s64["max_depth_m"]
    assert abs(s32["max_depth_m"] - s64["max_depth_m"]) < 0.15


def test_python_run_in_f32(small: Path) -> None:
    r = ufss.run(small, word="f32")
    assert r.word == "f32" and r.summary["completed"]
    assert ufss.run(small).word == "f64"


@pytest.mark.parametrize("word", ["f16", "bf16", "F32", "f128", ""])
def test_another_word_is_refused_by_name(small: Path, tmp_path: Path, word: str,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(small), "--word", word, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "--word" in err and "f64" in err and "f32" in err
    assert not (tmp_path / "o").exists()
    with pytest.raises(UfssError, match=r"word .*: allowed: f64, f32"):
        ufss.run(small, word=word)


def test_a_study_does_not_mix_words(tmp_path: Path) -> None:
    from ufss.adapt_study import study

    spec = tmp_path / "mixed.toml"
    spec.write_text('kind = "adapt"\nseed = 1\n[factors]\ncontroller = "classical"\n'
                    'word = ["f64", "f32"]\n')
    with pytest.raises(UfssError, match=r"mixed.toml: word: f32, f64; a study compares"):
        study(spec, tmp_path / "out")
    assert not (tmp_path / "out").exists()
