"""File output shared by the commands: staged (all-or-nothing) output directories, CSV."""

from __future__ import annotations

import contextlib
import csv
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Hashable, Iterator, Mapping, Sequence

from .errors import UfssError


@contextlib.contextmanager
def staged_output(out: Path) -> Iterator[Path]:
    """Write a command's outputs into a staging directory, moved into ``out`` only on success.

    If the body raises, nothing is written to ``out`` (bad input never leaves half-written
    results behind).

    Parameters
    ----------
    out
        The final output directory (created with any missing parents; on failure the
        parents created are removed again).

    Yields
    ------
    pathlib.Path
        The staging directory, beside ``out``.

    Raises
    ------
    UfssError
        ``out`` or an ancestor exists and is not a directory, or writing failed.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UfssError(f"{out}: exists and is not a directory")
    # Create missing parents (like mkdir -p), remembering them so that a failed command
    # leaves no trace.
    parent = out.absolute().parent
    created: list[Path] = []
    p = parent
    while not p.exists():
        created.append(p)
        p = p.parent
    if not p.is_dir():
        raise UfssError(f"{out}: {p} is not a directory")
    ok = False
    try:
        for d in reversed(created):
            d.mkdir()
        tmp = Path(tempfile.mkdtemp(prefix=".ufss-", dir=parent))
        try:
            yield tmp
            out.mkdir(exist_ok=True)
            for f in tmp.iterdir():
                os.replace(f, out / f.name)
            ok = True
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    except OSError as exc:
        raise UfssError(f"{out}: cannot write: {exc.strerror or exc}") from None
    finally:
        if not ok:
            for d in created:
                with contextlib.suppress(OSError):
                    d.rmdir()


def write_columns_csv(path: Path, columns: Mapping[Hashable, Sequence[Any]]) -> None:
    """Write equal-length columns as a CSV with a header row.

    Parameters
    ----------
    path
        Destination file.
    columns
        Column name (written with ``str``) to values; floats are written with ``repr``
        precision.
    """
    names = list(columns)
    n = len(columns[names[0]]) if names else 0
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for i in range(n):
            w.writerow([columns[c][i] for c in names])
