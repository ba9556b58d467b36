"""``ufss.io.staged_output``: all-or-nothing command outputs."""

from __future__ import annotations

from pathlib import Path

import pytest

from ufss.errors import UfssError
from ufss.io import staged_output, write_columns_csv


def test_success_moves_every_file_in(tmp_path: Path) -> None:
    out = tmp_path / "a" / "b"
    with staged_output(out) as tmp:
        write_columns_csv(tmp / "t.csv", {"x_m": [1.0, 2.0], "ok": [True, False]})
        (tmp / "s.json").write_text("{}")
    assert sorted(p.name for p in out.iterdir()) == ["s.json", "t.csv"]
    assert (out / "t.csv").read_text().splitlines() == ["x_m,ok", "1.0,True", "2.0,False"]
    assert [p.name for p in tmp_path.iterdir()] == ["a"]  # no staging directory left


def test_failure_writes_nothing_and_removes_created_parents(tmp_path: Path) -> None:
    out = tmp_path / "a" / "b"
    with pytest.raises(RuntimeError):
        with staged_output(out) as tmp:
            (tmp / "half.csv").write_text("x")
            raise RuntimeError("bad input found half-way")
    assert list(tmp_path.iterdir()) == []


def test_failure_keeps_existing_outputs(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.csv").write_text("old")
    with pytest.raises(RuntimeError):
        with staged_output(out) as tmp:
            (tmp / "old.csv").write_text("new, half-written")
            raise RuntimeError("late failure")
    assert (out / "old.csv").read_text() == "old"


def test_out_that_is_a_file_is_refused(tmp_path: Path) -> None:
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(UfssError, match="exists and is not a directory"):
        with staged_output(f):
            pass
