"""Campaigns: many runs of missions and identifications, reproducible per run (issue #11).

A campaign file (:mod:`ufss.campaign.spec`) names one run kind and its factors' levels or
distributions; :func:`campaign` expands it, runs what is not yet in the output folder on the
local cores (threads: the native runs release the GIL) or a Dask cluster
(:mod:`ufss.campaign.engine`) and returns one row per run. The contract between the engine and
the run kinds is :mod:`ufss.campaign.kinds`.

Examples
--------
>>> import ufss
>>> runs = ufss.campaign("qualification", out="out/qual", limit=20)  # doctest: +SKIP
>>> runs.groupby("fix")["success"].mean()  # doctest: +SKIP
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

__all__ = ["campaign", "load_kinds", "KIND_MODULES"]

#: The modules that register the run kinds (a missing one is skipped).
KIND_MODULES: tuple[str, ...] = ("ufss.campaign.mission_kind", "ufss.campaign.identify_kind",
                                 "ufss.campaign.adapt_kind")


def load_kinds() -> None:
    """Import every run kind's module (each registers itself in
    :data:`ufss.campaign.kinds.KINDS`)."""
    for m in KIND_MODULES:
        try:
            importlib.import_module(m)
        except ModuleNotFoundError as exc:
            if exc.name != m:
                raise


def campaign(spec: str | Path, out: str | Path, *, workers: int | None = None,
             dask: str | None = None, limit: int | None = None, telemetry: bool = False,
             progress: bool | None = False, report: bool = True) -> Any:
    """Run a campaign file and return its runs.

    Parameters
    ----------
    spec
        Campaign TOML file, or a shipped campaign name (``"qualification"``).
    out
        Output folder: ``runs.parquet``, ``campaign.json``, ``runs/`` (parts; an interrupted
        campaign resumes from them), ``telemetry/`` (when asked) and ``report.html``.
    workers
        Local threads (default: the cores), or the Dask LocalCluster's workers.
    dask
        ``None``: local; ``"local"``: a ``dask.distributed`` LocalCluster; else a
        scheduler address.
    limit
        Run only the first ``limit`` runs.
    telemetry
        Also write each run's telemetry (``out/telemetry/run-NNNNNN.parquet``).
    progress
        A progress bar on standard error (``None``: when it is a terminal).
    report
        Write ``out/report.html`` at the end (when :mod:`ufss.campaign.report` is there).

    Returns
    -------
    pandas.DataFrame
        One row per finished run (see :mod:`ufss.campaign.engine` for the columns).

    Raises
    ------
    UfssError
        A bad campaign file (file and key), or an output folder holding another campaign.
    """
    from .engine import progress_bar, run_campaign
    from .spec import load_campaign

    c = load_campaign(spec)
    observer, close = progress_bar(progress)
    try:
        runs = run_campaign(c, out, workers=workers, dask=dask, limit=limit,
                            telemetry=telemetry, progress=observer)
    finally:
        close()
    if report:
        write_report(runs, Path(out))
    return runs


def write_report(runs: Any, out: Path) -> Path | None:
    """``out/report.html`` from the runs and ``out/campaign.json``, with
    :func:`ufss.campaign.report.write_report`; ``None`` when that module is not installed."""
    import json

    try:
        report = importlib.import_module("ufss.campaign.report")
    except ModuleNotFoundError as exc:
        if exc.name != "ufss.campaign.report":
            raise
        return None
    meta = json.loads((out / "campaign.json").read_text())
    path = out / "report.html"
    report.write_report(runs, meta, path)
    return path
