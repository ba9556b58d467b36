"""A lost Dask worker during a campaign (issue #11, item 5), checked by hand: 40 qualification
runs in tasks of 5 on a 2-worker LocalCluster, one worker process killed (SIGKILL) 6 s in;
the scheduler reruns its tasks elsewhere, the nanny restarts it, and the dataset is compared
with the same runs on local threads.

    .venv/bin/python benches/campaign_lost_worker.py

Prints the runs' statuses, the wall time and whether the two datasets are identical (every
column but ``wall_s``).
"""

from __future__ import annotations

import os
import shutil
import signal
import tempfile
import threading
import time
from pathlib import Path

from distributed import Client, LocalCluster

from ufss.campaign import engine
from ufss.campaign.spec import load_campaign


def main() -> None:
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None)
    client = Client(cluster)
    c = load_campaign("qualification")
    tmp = Path(tempfile.mkdtemp(prefix="ufss-lost-worker-"))

    def kill() -> None:
        time.sleep(6)
        w = next(iter(client.scheduler_info()["workers"]))
        pid = client.run(os.getpid, workers=[w])[w]
        os.kill(pid, signal.SIGKILL)
        print(f"killed worker {w} (pid {pid})", flush=True)

    threading.Thread(target=kill, daemon=True).start()
    t0 = time.perf_counter()
    runs = engine.run_campaign(c, tmp / "dask", dask=cluster.scheduler_address, limit=40,
                               batch=5)
    wall = time.perf_counter() - t0
    ref = engine.run_campaign(c, tmp / "threads", workers=2, limit=40)
    same = runs.drop(columns="wall_s").equals(ref.drop(columns="wall_s"))
    print(f"{len(runs)} runs {runs['status'].value_counts().to_dict()} in {wall:.1f} s; "
          f"identical to local threads: {same}")
    client.close()
    cluster.close()
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
