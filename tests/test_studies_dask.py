"""The Dask path of a sweep (issue #14), against a ``LocalCluster`` started here: the
same table as a local run, and a worker killed mid-sweep loses and duplicates no row.
Slow (CI runs them with ``-m slow``).
"""

import os
import threading
import time

import pyarrow.parquet as pq
import pytest

from piezocrawl.studies import spec_from_dict
from piezocrawl.studies.runner import run_sweep

distributed = pytest.importorskip("distributed")
pytestmark = [
    pytest.mark.slow,  # a cluster's start-up and its workers' imports: ~1 min
    pytest.mark.xdist_group("dask"),  # one pytest-xdist worker, one cluster (not two)
]


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
        memory_limit="1GiB",
    ) as c:
        yield c


def _spec():
    # a gait per row (its step 1 voltage of #5 varies): chunks slow enough to kill one
    return spec_from_dict({
        "outputs": ["max_height_m", "per_cycle_ideal_m"],
        "vary": {"gait[1][5]": {"min": 200.0, "max": 300.0, "n": 12}},
        "fixed": {"voltages": [300, 300, 1000, 300, 0]},
    })


@pytest.fixture(scope="module")
def local_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "t.parquet"
    run_sweep(_spec(), out, chunk=1, workers=1, progress=False)
    return pq.read_table(out)


def test_dask_gives_the_local_table(cluster, local_table, tmp_path):
    out = tmp_path / "t.parquet"
    run_sweep(_spec(), out, chunk=1, scheduler=cluster.scheduler_address, progress=False)
    assert pq.read_table(out).equals(local_table)


def test_a_worker_killed_mid_sweep_loses_no_row(cluster, local_table, tmp_path):
    """One worker is killed (``os._exit`` in it) once the first chunk is written, while
    others run; Dask re-runs its tasks, and the table has every row once, as locally."""
    out = tmp_path / "t.parquet"
    parts = tmp_path / "t.parquet.parts"
    seen = {}

    async def die():  # client.run(wait=False) takes only coroutines; local: sent by value
        os._exit(1)

    def kill():
        with distributed.Client(cluster.scheduler_address, timeout="20s") as client:
            while not list(parts.glob("part-*.parquet")):
                time.sleep(0.02)
            busy = [w for w, tasks in client.processing().items() if tasks]
            seen["written"] = len(list(parts.glob("part-*.parquet")))
            seen["victim"] = busy[0] if busy else None
            if busy:
                client.run(die, workers=busy[:1], wait=False)
                seen["killed"] = True

    killer = threading.Thread(target=kill)
    killer.start()
    run_sweep(_spec(), out, chunk=1, scheduler=cluster.scheduler_address, progress=False)
    killer.join(timeout=60)
    assert seen.get("killed") and seen["written"] < 12  # killed mid-sweep
    assert seen["victim"] not in cluster.scheduler_info["workers"]  # it is gone
    table = pq.read_table(out)
    assert table.column("row").to_pylist() == list(range(12))
    assert table.equals(local_table)
