"""The campaign engine: run a campaign's runs on local threads or a Dask cluster, store each
finished batch at once, resume where an interrupted campaign stopped (issue #11, items 2-5).

Output folder
-------------
``campaign.json``
    What the campaign is: ``{"name", "spec_text", "spec_sha256", "seed", "kind", "factors",
    "figures": [{"name", "help", "kind"}], "runs", "ufss_version"}``. A folder whose
    ``campaign.json`` has another ``spec_sha256`` (or a non-empty folder without one) is
    refused untouched.
``runs/part-<first run>-<last run>.parquet``
    One file per finished batch, written under a temporary name then renamed (a crash never
    leaves half a part). The runs in them are not run again.
``runs.parquet``
    Every finished run in run order, rewritten (atomically) at the end of every invocation:
    ``run`` (int64), ``kind``, ``seed`` (uint64), one column per factor (SI numbers, text),
    ``status`` (``ok`` | ``error`` | ``panic``), ``error`` (null when ok), ``wall_s``,
    ``replay`` (the shell-quoted ``ufss ...`` command that replays the run bit for bit), then
    one column per figure of the kind (null for a failed run).
``telemetry/run-<run>.parquet``
    With ``telemetry=True``: each run's telemetry (one row per CCS cycle; a row's input is
    the command at that time, held until the next row), written by the worker that ran it.

Every column but ``wall_s`` depends only on the campaign file and the run index, never on the
order, the number of workers or the executor: run ``i``'s seed is
:func:`ufss.campaign.spec.run_seed` ``(seed, i)``.
"""

from __future__ import annotations

import io
import json
import os
import shlex
import sys
import time
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ..errors import UfssError
from .kinds import KINDS, RunKind
from .spec import Campaign

__all__ = ["run_campaign", "schema", "execute_runs", "DASK_BATCH", "LOCAL_BATCH", "Progress"]

#: Runs per Dask task: large enough that the scheduler's per-task cost (about a millisecond)
#: is small beside the runs' (about 0.1 s each), small enough to balance the workers.
DASK_BATCH = 200
#: Runs per local task (threads share one process: small batches keep the bar smooth and
#: Ctrl-C prompt).
LOCAL_BATCH = 4
_ARROW = {"float": pa.float64(), "int": pa.int64(), "bool": pa.bool_(), "text": pa.string()}
_FACTOR_ARROW = {"number": pa.float64(), "integer": pa.int64(), "bool": pa.bool_(),
                 "choice": pa.string(), "text": pa.string()}

#: A progress observer: ``progress(done, failed, total)`` after every finished batch.
Progress = Callable[[int, int, int], None]


def schema(kind: RunKind) -> pa.Schema:
    """The Arrow schema of ``runs.parquet`` for a kind (one source for every part)."""
    fields = [pa.field("run", pa.int64()), pa.field("kind", pa.string()),
              pa.field("seed", pa.uint64())]
    fields += [pa.field(n, _FACTOR_ARROW[f.type]) for n, f in kind.factors.items()]
    fields += [pa.field("status", pa.string()), pa.field("error", pa.string()),
               pa.field("wall_s", pa.float64()), pa.field("replay", pa.string())]
    fields += [pa.field(f.name, _ARROW[f.kind]) for f in kind.figures]
    return pa.schema(fields)


def _is_panic(exc: BaseException) -> bool:
    """A Rust panic raised through PyO3 (``pyo3_runtime.PanicException``)."""
    return type(exc).__name__ == "PanicException"


def execute_runs(kind_name: str, items: Sequence[tuple[int, Mapping[str, Any], int]],
                 telemetry_dir: str | None = None) -> list[dict[str, Any]]:
    """Run ``(index, config, seed)`` items one after the other; one result row each.

    A run that raises is recorded with status ``error`` (or ``panic`` for a Rust panic) and
    its message; KeyboardInterrupt and SystemExit go through.
    """
    from . import load_kinds

    load_kinds()
    kind = KINDS[kind_name]
    rows = []
    for index, config, seed in items:
        row: dict[str, Any] = {"run": index, "kind": kind_name, "seed": seed, **config,
                               "replay": shlex.join(kind.replay(config, seed))}
        extra = ({} if telemetry_dir is None
                 else {"telemetry": Path(telemetry_dir) / f"run-{index:06d}.parquet"})
        t0 = time.perf_counter()
        try:
            figures = kind.execute(config, seed, **extra)
            row.update(status="ok", error=None)
            row.update({f.name: figures.get(f.name) for f in kind.figures})
        except Exception as exc:
            row.update(status="error", error=f"{type(exc).__name__}: {exc}")
        except BaseException as exc:
            if not _is_panic(exc):
                raise
            row.update(status="panic", error=f"panic: {exc}")
        row["wall_s"] = time.perf_counter() - t0
        rows.append(row)
    return rows


def _dask_batch(blob: bytes) -> bytes:
    """A Dask task: a batch shipped as JSON bytes, its result rows returned as Arrow IPC
    bytes (exact doubles)."""
    job = json.loads(blob)
    rows = execute_runs(job["kind"], [tuple(i) for i in job["items"]], job["telemetry"])
    from . import load_kinds

    load_kinds()
    table = pa.Table.from_pylist(rows, schema=schema(KINDS[job["kind"]]))
    sink = io.BytesIO()
    with pa.ipc.new_stream(sink, table.schema) as w:
        w.write_table(table)
    return sink.getvalue()


class _Store:
    """The output folder: identity check, finished runs, part files and ``runs.parquet``."""

    def __init__(self, out: Path, c: Campaign) -> None:
        self.out, self.c = Path(out), c
        self.parts = self.out / "runs"
        self.schema = schema(c.kind)

    def meta(self) -> dict[str, Any]:
        from .. import __version__

        k = self.c.kind
        return {"name": self.c.name, "spec_text": self.c.text,
                "spec_sha256": self.c.spec_sha256, "seed": self.c.seed, "kind": k.name,
                "factors": list(k.factors),
                "figures": [{"name": f.name, "help": f.help, "kind": f.kind}
                            for f in k.figures],
                "runs": self.c.runs, "ufss_version": __version__}

    def check(self) -> None:
        """Refuse a folder holding something else (nothing is touched)."""
        if self.out.exists() and not self.out.is_dir():
            raise UfssError(f"{self.out}: not a folder")
        mf = self.out / "campaign.json"
        if mf.is_file():
            try:
                sha = json.loads(mf.read_text()).get("spec_sha256")
            except (OSError, ValueError, AttributeError):
                raise UfssError(f"{mf}: not a campaign.json; choose another --out") from None
            if sha != self.c.spec_sha256:
                raise UfssError(f"{self.out}: holds a different campaign (campaign.json "
                                f"spec_sha256 {str(sha)[:12]}..., {self.c.source} is "
                                f"{self.c.spec_sha256[:12]}...); choose another --out")
        elif self.out.is_dir() and any(self.out.iterdir()):
            raise UfssError(f"{self.out}: not empty and not a campaign folder (no "
                            "campaign.json); choose another --out")

    def open(self) -> None:
        self.parts.mkdir(parents=True, exist_ok=True)
        mf = self.out / "campaign.json"
        if not mf.is_file():
            _atomic_write(mf, json.dumps(self.meta(), indent=2).encode())

    def finished(self) -> dict[int, str]:
        """Run index -> status of every run stored."""
        done: dict[int, str] = {}
        if self.parts.is_dir():
            for p in sorted(self.parts.glob("part-*.parquet")):
                t = pq.read_table(p, columns=["run", "status"])
                done.update(zip(t.column("run").to_pylist(), t.column("status").to_pylist()))
        return done

    def write_part(self, table: pa.Table) -> None:
        runs = table.column("run").to_pylist()
        name = f"part-{min(runs):09d}-{max(runs):09d}-{len(runs)}.parquet"
        tmp = self.parts / f".{name}.tmp"
        pq.write_table(table, tmp)
        tmp.replace(self.parts / name)

    def consolidate(self) -> pd.DataFrame:
        parts = sorted(self.parts.glob("part-*.parquet"))
        tables = [pq.read_table(p, schema=self.schema) for p in parts]
        table = (pa.concat_tables(tables) if tables
                 else self.schema.empty_table()).sort_by("run")
        tmp = self.out / ".runs.parquet.tmp"
        pq.write_table(table, tmp)
        tmp.replace(self.out / "runs.parquet")
        return table.to_pandas()


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(data)
    tmp.replace(path)


def _batches(items: list[tuple[int, dict[str, Any], int]],
             size: int) -> Iterator[list[tuple[int, dict[str, Any], int]]]:
    for i in range(0, len(items), size):
        yield items[i:i + size]


def run_campaign(c: Campaign, out: str | Path, *, workers: int | None = None,
                 dask: str | None = None, limit: int | None = None, telemetry: bool = False,
                 progress: Progress | None = None,
                 batch: int | None = None) -> pd.DataFrame:
    """Run the campaign's runs not yet in ``out`` and return every finished run.

    Parameters
    ----------
    c
        The campaign.
    out
        Output folder (made; an earlier run of the same campaign there is resumed).
    workers
        Local threads (default: the machine's cores); with ``dask="local"``, the
        LocalCluster's worker processes.
    dask
        ``None``: local threads; ``"local"``: a ``dask.distributed`` LocalCluster; else the
        address of a scheduler (``tcp://host:8786``).
    limit
        Run only the campaign's first ``limit`` runs.
    telemetry
        Also write each run's telemetry to ``out/telemetry/``.
    progress
        Called as ``progress(done, failed, total)`` (counting runs finished before).
    batch
        Runs per task (default :data:`LOCAL_BATCH` locally, :data:`DASK_BATCH` on Dask).

    Returns
    -------
    pandas.DataFrame
        ``runs.parquet``: every finished run, in run order.

    Raises
    ------
    KeyboardInterrupt
        After the runs in flight have finished and been stored.
    """
    if dask is not None:
        _distributed()  # refused before the output folder is touched
    store = _Store(Path(out), c)
    store.check()
    store.open()
    n = c.runs if limit is None else min(limit, c.runs)
    done = store.finished()
    todo: list[tuple[int, dict[str, Any], int]] = []
    for i in range(n):
        if i not in done:
            cfg, seed = c.run(i)
            todo.append((i, dict(cfg), seed))
    tdir = None
    if telemetry:
        (store.out / "telemetry").mkdir(exist_ok=True)
        tdir = str(store.out / "telemetry")
    before = [s for i, s in done.items() if i < n]
    counts = {"done": len(before), "failed": sum(s != "ok" for s in before)}
    total = n

    def stored(table: pa.Table) -> None:
        store.write_part(table)
        counts["done"] += table.num_rows
        counts["failed"] += sum(s != "ok" for s in table.column("status").to_pylist())
        if progress is not None:
            progress(counts["done"], counts["failed"], total)

    if progress is not None:
        progress(counts["done"], counts["failed"], total)
    try:
        if dask is None:
            _run_local(c.kind.name, todo, workers or os.cpu_count() or 1,
                       batch or LOCAL_BATCH, tdir, store.schema, stored)
        else:
            _run_dask(c.kind.name, todo, dask, workers, batch or DASK_BATCH, tdir, stored)
    finally:
        frame = store.consolidate()
    return frame


def _run_local(kind: str, todo: list[tuple[int, dict[str, Any], int]], workers: int,
               batch: int, tdir: str | None, sch: pa.Schema,
               stored: Callable[[pa.Table], None]) -> None:
    """A thread pool: the native runs release the GIL, so threads run in parallel. On
    Ctrl-C the batches not started are cancelled, those in flight finish and are stored."""
    pending: set[Future[list[dict[str, Any]]]] = set()
    queue = iter(_batches(todo, batch))
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="ufss-run") as pool:
        def fill() -> None:
            for b in queue:
                pending.add(pool.submit(execute_runs, kind, b, tdir))
                if len(pending) >= 2 * workers:
                    break

        fill()
        try:
            while pending:
                finished, _ = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                for f in finished:
                    pending.discard(f)
                    stored(pa.Table.from_pylist(f.result(), schema=sch))
                fill()
        except KeyboardInterrupt:
            for f in pending:
                f.cancel()
            for f in list(pending):
                if not f.cancelled():
                    try:
                        stored(pa.Table.from_pylist(f.result(), schema=sch))
                    except Exception:  # noqa: BLE001 - the interrupt is what is reported
                        pass
            raise



def _distributed() -> None:
    """Refuse ``--dask`` when ``dask.distributed`` is not installed (an optional extra)."""
    import importlib.util

    if importlib.util.find_spec("distributed") is None:
        raise UfssError("--dask needs dask.distributed: pip install 'ufss[campaign]' "
                        "(or dask[distributed])")

def _run_dask(kind: str, todo: list[tuple[int, dict[str, Any], int]], address: str,
              workers: int | None, batch: int, tdir: str | None,
              stored: Callable[[pa.Table], None]) -> None:
    """Batches as Dask tasks (JSON bytes in, Arrow IPC bytes out). A lost worker's tasks are
    rerun by the scheduler; finished batches are stored as they come."""
    _distributed()
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if address == "local":
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(address, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise UfssError(f"--dask {address}: cannot reach the scheduler: {exc}") from None
    try:
        blobs = [json.dumps({"kind": kind, "items": b, "telemetry": tdir}).encode()
                 for b in _batches(todo, batch)]
        futures = [client.submit(_dask_batch, b, pure=False) for b in blobs]
        try:
            for fut in as_completed(futures):
                data = fut.result()
                with pa.ipc.open_stream(data) as r:
                    stored(r.read_all())
                fut.release()  # stored: a worker lost later need not recompute it
        except KeyboardInterrupt:
            client.cancel(futures)
            raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def progress_bar(enabled: bool | None) -> tuple[Progress | None, Callable[[], None]]:
    """A tqdm bar on standard error (runs done, failures, rate, time left): shown when
    ``enabled``, or when standard error is a terminal for ``None``."""
    if not (enabled or (enabled is None and sys.stderr.isatty())):
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=0, desc="campaign", unit="run", file=sys.stderr, dynamic_ncols=True,
               smoothing=0.05)
    first: list[int] = []

    def update(done: int, failed: int, total: int) -> None:
        if not first:
            first.append(done)
            bar.reset(total=total)
            bar.initial = done
        bar.n = done
        bar.set_postfix_str(f"{failed} failed", refresh=False)
        bar.refresh()

    return update, bar.close
