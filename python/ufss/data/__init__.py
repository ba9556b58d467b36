"""The files shipped with the package, and the one rule for naming them.

Vehicles, identifier models, missions, scenarios, example logs and campaigns live inside the package
(``ufss/data/<kind>/<name>.<ext>``, read through :mod:`importlib.resources`), so an installed
wheel has them wherever it runs; the top-level ``vehicles/``, ``models/``, ``missions/``,
``scenarios/`` and ``campaigns/`` of a source checkout are links to these folders. Wherever a command or a Python
function asks for one of these files it takes either a path or a shipped name:

- an existing file at the path given is used as it is;
- otherwise a shipped name (``"survey"`` or ``"survey.toml"``, no folder part) is looked up in
  the package (a folder of the same name does not hide it);
- anything else (a folder, a missing file, an unknown name) is a
  :class:`~ufss.errors.UfssError` that says which and lists the shipped names.

Rust's ``load_vehicle`` (``crates/ufss-sim/src/vehicle/mod.rs``) follows the same rule for
vehicles, which it embeds.

Examples
--------
>>> from ufss import data
>>> data.names("missions")
['survey', 'timed']
>>> data.resolve("missions", "survey").name
'survey.toml'
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from ..errors import UfssError

__all__ = ["KINDS", "names", "resolve", "shipped", "help_names"]

#: Kind of shipped file -> (file extension, what one file is called in messages).
KINDS: dict[str, tuple[str, str]] = {
    "vehicles": (".toml", "vehicle"),
    "models": (".toml", "model"),
    "missions": (".toml", "mission"),
    "scenarios": (".toml", "scenario"),
    "logs": (".csv", "log"),
    "controllers": (".toml", "controller"),
    "campaigns": (".toml", "campaign"),
    "logformats": (".toml", "log format"),
}


def _kind(kind: str) -> tuple[str, str]:
    try:
        return KINDS[kind]
    except KeyError:
        raise UfssError(f"{kind!r}: not a kind of shipped file; allowed: "
                        f"{', '.join(KINDS)}") from None


def _folder(kind: str) -> Path:
    # The package is installed as files (it holds a native module), so the resource folder is
    # a directory on disk; Rust reads the files by path.
    return Path(str(resources.files(__name__).joinpath(kind)))


def names(kind: str) -> list[str]:
    """The shipped names of one kind, sorted.

    Parameters
    ----------
    kind
        One of :data:`KINDS`: ``"vehicles"``, ``"models"``, ``"missions"``, ``"scenarios"``,
        ``"logs"``.

    Returns
    -------
    list of str
        File names without the extension, e.g. ``["survey", "timed"]``.

    Raises
    ------
    UfssError
        If ``kind`` is not one of :data:`KINDS`.
    """
    ext, _ = _kind(kind)
    folder = _folder(kind)
    if not folder.is_dir():
        return []
    return sorted(p.name[: -len(ext)] for p in folder.iterdir()
                  if p.name.endswith(ext) and p.is_file())


def shipped(kind: str, name: str) -> Path:
    """The path of one shipped file.

    Parameters
    ----------
    kind
        One of :data:`KINDS`.
    name
        A shipped name, with or without the extension.

    Returns
    -------
    pathlib.Path
        The file inside the installed package.

    Raises
    ------
    UfssError
        If there is no such shipped file (the message lists the shipped names).
    """
    ext, what = _kind(kind)
    stem = name[: -len(ext)] if name.endswith(ext) else name
    if stem in names(kind):
        return _folder(kind) / f"{stem}{ext}"
    raise UfssError(f"{name}: not a shipped {what} name (shipped: {help_names(kind)})")


def help_names(kind: str) -> str:
    """The shipped names of one kind as a comma-separated list, for help texts and messages.

    Parameters
    ----------
    kind
        One of :data:`KINDS`.

    Returns
    -------
    str
        E.g. ``"survey, timed"`` (``"none"`` when nothing of the kind is shipped).
    """
    return ", ".join(names(kind)) or "none"


def resolve(kind: str, name_or_path: str | os.PathLike[str],
            base: str | os.PathLike[str] | None = None) -> Path:
    """A file argument: an existing file, else a shipped name.

    Parameters
    ----------
    kind
        One of :data:`KINDS`.
    name_or_path
        A path to a file (used as given when it exists), or a shipped name such as
        ``"survey"`` / ``"survey.toml"``.
    base
        The folder a relative path is taken from (a file that names another file, e.g. a
        mission file's ``[controller] model``, names it relative to itself); ``None``: the
        current directory.

    Returns
    -------
    pathlib.Path
        The file to read.

    Raises
    ------
    UfssError
        When the path is a folder, or is neither an existing file nor a shipped name; the
        message names the argument, says which, and lists the shipped names.
    """
    ext, what = _kind(kind)
    p = Path(name_or_path) if base is None else Path(base) / name_or_path
    if p.is_file():
        return p
    text = os.fspath(name_or_path)
    stem = text[: -len(ext)] if text.endswith(ext) else text
    if os.sep not in text and "/" not in text and stem in names(kind):
        return _folder(kind) / f"{stem}{ext}"
    shipped_names = f"(shipped: {help_names(kind)})"
    if p.is_dir():
        raise UfssError(f"{name_or_path}: is a folder; a {what} file ({ext}) or a shipped "
                        f"{what} name is required {shipped_names}")
    if p.exists():
        raise UfssError(f"{name_or_path}: not a regular file; a {what} file ({ext}) or a "
                        f"shipped {what} name is required {shipped_names}")
    where = "" if base is None else f" (in {base})"
    raise UfssError(f"{name_or_path}: no such {what} file{where}, and not a shipped {what} name "
                    f"{shipped_names}")
