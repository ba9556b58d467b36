"""Campaign engine benchmarks (issue #11): runs per second of the Phase I qualification
survey on 1 and 2 local threads and on a 2-worker Dask LocalCluster, the scaling efficiency
from 1 to 2 threads, the scheduler's overhead per run, memory per worker, result size per
run, and the on-paper estimate for 10^6 runs on a 100-node Dask cluster.

    .venv/bin/python benches/campaign.py [--runs 100] [--full]

``--full`` also times the whole 1,000-run qualification on 2 threads. Prints a Markdown
table for benches/RESULTS.md, with the machine's load average (``uptime``) before and after:
the numbers are only as good as the machine was quiet.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import tempfile
import time
from pathlib import Path

from ufss.campaign import engine, load_kinds
from ufss.campaign.spec import load_campaign


CPU: dict[str, float] = {}


def cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def timed(c, out: Path, **kw) -> tuple[float, object]:
    """Wall time of a campaign run into a fresh folder; its process CPU time in CPU[out]."""
    shutil.rmtree(out, ignore_errors=True)
    t0, c0 = time.perf_counter(), cpu_s()
    runs = engine.run_campaign(c, out, **kw)
    CPU[out.name] = cpu_s() - c0
    return time.perf_counter() - t0, runs


def dask_overhead(n_tasks: int = 400) -> tuple[float, float, float]:
    """Per-task round trip of an empty task on a 2-worker LocalCluster (s), the cluster's
    start-up time (s), and the workers' mean resident memory after start (MiB)."""
    import psutil
    from distributed import Client, LocalCluster, wait

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    client = Client(cluster)
    start = time.perf_counter() - t0
    client.submit(bytes, 1, pure=False).result()
    t0 = time.perf_counter()
    futs = [client.submit(bytes, 1, pure=False) for _ in range(n_tasks)]
    wait(futs)
    per = (time.perf_counter() - t0) / n_tasks
    rss = client.run(lambda: psutil.Process().memory_info().rss)
    client.close()
    cluster.close()
    return per, start, sum(rss.values()) / len(rss) / 2**20


def dask_run(c, out: Path, limit: int) -> tuple[float, float, float]:
    """Wall time of ``limit`` runs on a 2-worker LocalCluster (cluster start excluded), the
    workers' peak resident memory (MiB), and the Arrow bytes returned per run."""
    import psutil
    from distributed import Client, LocalCluster

    shutil.rmtree(out, ignore_errors=True)
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    client = Client(cluster)
    client.run(load_kinds)
    # Warm each worker (imports, first run) outside the timing.
    store = engine._Store(out, c)
    store.check()
    store.open()
    items = [(i, dict(c.run(i)[0]), c.run(i)[1]) for i in range(limit)]
    import json

    warm = json.dumps({"kind": c.kind.name, "items": items[:1], "telemetry": None}).encode()
    client.run(engine._dask_batch, warm)
    blob_sizes: list[int] = []
    t0 = time.perf_counter()
    batch = max(1, limit // 4)
    blobs = [json.dumps({"kind": c.kind.name, "items": items[i:i + batch],
                         "telemetry": None}).encode() for i in range(0, limit, batch)]
    futs = [client.submit(engine._dask_batch, b, pure=False) for b in blobs]
    for f in futs:
        blob_sizes.append(len(f.result()))
    wall = time.perf_counter() - t0
    rss = client.run(lambda: psutil.Process().memory_info().rss)
    client.close()
    cluster.close()
    return wall, max(rss.values()) / 2**20, sum(blob_sizes) / limit


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100, help="runs per measurement")
    ap.add_argument("--full", action="store_true", help="also the 1,000-run qualification")
    a = ap.parse_args()
    load_before = os.getloadavg()
    c = load_campaign("qualification")
    tmp = Path(tempfile.mkdtemp(prefix="ufss-bench-campaign-"))
    # Warm-up (imports, page cache).
    timed(c, tmp / "warm", workers=1, limit=4)
    w1, r1 = timed(c, tmp / "w1", workers=1, limit=a.runs)
    w2, r2 = timed(c, tmp / "w2", workers=2, limit=a.runs)
    run_cost = float(r1["wall_s"].sum()) / a.runs  # type: ignore[index]
    local_over = (w1 - float(r1["wall_s"].sum())) / a.runs  # type: ignore[index]
    rss_local = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    parquet_bytes = (tmp / "w1" / "runs.parquet").stat().st_size / a.runs
    per_task, start, rss_idle = dask_overhead()
    wd, rss_dask, arrow_bytes = dask_run(c, tmp / "dask", a.runs)
    rate1, rate2, rated = a.runs / w1, a.runs / w2, a.runs / wd
    eff = rate2 / (2 * rate1)
    full = None
    if a.full:
        full, rf = timed(c, tmp / "full", workers=2)
    load_after = os.getloadavg()
    rows = [
        ("runs per measurement", f"{a.runs}"),
        ("1 local thread", f"{rate1:.2f} runs/s"),
        ("2 local threads", f"{rate2:.2f} runs/s"),
        ("scaling efficiency 1 -> 2 threads", f"{100 * eff:.0f} %"),
        ("CPU time per run, 1 / 2 threads (no contention: equal)",
         f"{1e3 * CPU['w1'] / a.runs:.0f} / {1e3 * CPU['w2'] / a.runs:.0f} ms"),
        ("2-worker Dask LocalCluster (start excluded)", f"{rated:.2f} runs/s"),
        ("LocalCluster start-up", f"{start:.1f} s"),
        ("mean run cost (1 thread, sum of wall_s / runs)", f"{1e3 * run_cost:.1f} ms"),
        ("local engine overhead per run (1 thread)", f"{1e3 * local_over:.2f} ms"),
        ("Dask scheduler round trip per task (empty task)", f"{1e3 * per_task:.2f} ms"),
        (f"  per run at {engine.DASK_BATCH} runs per task",
         f"{1e6 * per_task / engine.DASK_BATCH:.1f} us"),
        ("memory: local process peak RSS", f"{rss_local:.0f} MiB"),
        ("memory: Dask worker RSS idle / after runs", f"{rss_idle:.0f} / {rss_dask:.0f} MiB"),
        ("result bytes per run (Arrow IPC returned)", f"{arrow_bytes:.0f} B"),
        ("result bytes per run (runs.parquet)", f"{parquet_bytes:.0f} B"),
    ]
    if full is not None:
        rows.append(("1,000-run qualification, 2 threads", f"{full:.1f} s"))
    # On paper: 10^6 runs on 100 nodes of 2 workers like this machine.
    n, nodes, per_node = 10**6, 100, 2
    tasks = n // engine.DASK_BATCH
    compute = n * run_cost / (nodes * per_node)
    sched = tasks * per_task
    rows += [
        ("10^6 runs, 100 nodes x 2 workers: tasks", f"{tasks}"),
        ("  bytes returned through Dask", f"{n * arrow_bytes / 1e6:.0f} MB"),
        ("  compute time (run cost / 200 workers)", f"{compute / 60:.1f} min"),
        ("  scheduler time (tasks x round trip)", f"{sched:.1f} s"),
    ]
    print(f"load average before {load_before[0]:.2f}, after {load_after[0]:.2f} "
          f"({os.cpu_count()} cores)\n")
    print("| measure | value |\n| --- | --- |")
    for k, v in rows:
        print(f"| {k} | {v} |")
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
