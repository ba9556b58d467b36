"""File output shared by the commands: staged (all-or-nothing) output directories, CSV."""

from __future__ import annotations

import contextlib
import csv
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

from .errors import UfssError


@contextlib.contextmanager
def staged_output(out: Path) -> Iterator[Path]:
    """Write a command's outputs into a staging directory, moved into ``out`` only on success.

    If the body raises, nothing is written to ``out`` (bad input never leaves half-written
    results behind).

    Parameters
    ----------
    out
        The final output directory (created if needed; its parent must exist).

    Yields
    ------
    pathlib.Path
        The staging directory, beside ``out``.

    Raises
    ------
    UfssError
        The parent of ``out`` does not exist, or ``out`` exists and is not a directory.
    """
    out = Path(out)
    parent = out.resolve().parent
    if not parent.is_dir():
        raise UfssError(f"{out}: parent directory {parent} does not exist")
    if out.exists() and not out.is_dir():
        raise UfssError(f"{out}: exists and is not a directory")
    tmp = Path(tempfile.mkdtemp(prefix=".ufss-", dir=parent))
    try:
        yield tmp
        out.mkdir(exist_ok=True)
        for f in tmp.iterdir():
            os.replace(f, out / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def write_columns_csv(path: Path, columns: Mapping[str, Sequence[Any]]) -> None:
    """Write equal-length columns as a CSV with a header row.

    Parameters
    ----------
    path
        Destination file.
    columns
        Column name to values; floats are written with ``repr`` precision.
    """
    names = list(columns)
    n = len(columns[names[0]]) if names else 0
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for i in range(n):
            w.writerow([columns[c][i] for c in names])
