"""The sweep: a spec's design cut into chunks, evaluated on a local process pool or
an existing Dask cluster, every chunk written as it finishes (:mod:`.writer`).

- Chunks are contiguous runs of ``chunk`` row ids (the last may be shorter); a
  chunk is the unit of work, of writing and of resuming.
- Locally (the default) a :class:`~concurrent.futures.ProcessPoolExecutor` of
  ``workers`` processes runs them (one worker: this process), with at most two
  chunks per worker in flight, so memory stays flat however many rows there are.
- ``scheduler="tcp://HOST:PORT"`` submits the same chunks to a running Dask
  distributed cluster (:class:`distributed.Client`); no cluster is started here.
  A worker lost mid-chunk is Dask's to retry (its scheduler re-runs the task
  elsewhere); the client writes each chunk's part when its result arrives, once per
  future, and writing a part is idempotent anyway.
- A progress bar (tqdm, stderr) counts rows.
- Interrupted (Ctrl-C; ``piezocrawl sweep`` turns SIGTERM into the same exit), the
  local pool's queued chunks are cancelled and its workers stopped, so no idle worker
  outlives the sweep; the chunks written so far stay for ``--resume``. A Python
  program calling :func:`run_sweep` gets this on Ctrl-C (KeyboardInterrupt); for
  SIGTERM it must turn the signal into an exception itself, as the CLI does
  (``signal.signal(signal.SIGTERM, ...)`` raising KeyboardInterrupt), or the pool's
  workers outlive it.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import warnings
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import robot_from_dict
from ..errors import ConfigError
from .designs import design_values
from .evaluate import column_type, evaluate_chunk, table_columns
from .writer import PartStore, table_format

IN_FLIGHT_PER_WORKER = 2
"""Local chunks submitted ahead per worker: enough to keep it busy, few enough that
finished results never pile up."""


@dataclass(frozen=True)
class SweepSummary:
    """What :func:`run_sweep` did."""

    out: str
    rows: int
    chunks: int
    resumed_chunks: int
    """Chunks found finished (``resume``) and not run again."""
    failed_rows: int
    """Rows of the chunks run now with ``success`` False."""


def _chunk_plan(spec, n: int) -> list[range]:
    return [range(a, min(a + spec.chunk, n)) for a in range(0, n, spec.chunk)]


def run_sweep(
    spec,
    out: str | Path,
    *,
    resume: bool = False,
    force: bool = False,
    workers: int | None = None,
    chunk: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> SweepSummary:
    """Evaluate every configuration of ``spec`` and write the table ``out``.

    Parameters
    ----------
    spec
        A :class:`~piezocrawl.studies.spec.Spec` (:func:`~.spec.load_spec`).
    out
        ``TABLE.parquet`` or ``TABLE.csv``; never overwritten without ``force``.
    resume
        Keep the finished chunks of an interrupted sweep of the same spec.
    force
        Replace an existing table (and, without ``resume``, unfinished parts).
    workers
        Local processes (default: the CPU count; 1: this process). Ignored with
        ``scheduler``.
    chunk
        Rows per chunk (default: the spec's ``chunk``).
    scheduler
        Address of a running Dask scheduler (``tcp://HOST:PORT``).
    """
    out = Path(out)
    fmt = table_format(out)
    if chunk is not None:
        if not (isinstance(chunk, int) and chunk >= 1):
            raise ConfigError(f"--chunk: allowed an integer >= 1, got {chunk!r}")
        spec = dataclasses.replace(spec, chunk=chunk)
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise ConfigError(f"--workers: allowed an integer >= 1, got {workers!r}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        n_act = robot_from_dict(spec.robot_data, spec.robot_label).n_actuators
    values = design_values(spec)
    plan = _chunk_plan(spec, len(values))
    columns = table_columns(spec, n_act)
    manifest = {"digest": spec.digest(), "rows": len(values), "chunk": spec.chunk,
                "columns": columns}
    store = PartStore(out, manifest, {c: column_type(c) for c in columns})
    store.start(resume, force)
    pending = [k for k in range(len(plan)) if not (resume and store.done(k))]
    jobs = [(k, np.asarray(plan[k]), values[plan[k].start:plan[k].stop]) for k in pending]
    bar = _bar(len(values), sum(len(plan[k]) for k in range(len(plan)) if k not in
                                set(pending)), progress)
    failed = 0
    runner = _dask if scheduler else _local
    try:
        for k, table in runner(spec, jobs, n_act, workers, scheduler):
            store.write(k, table)
            failed += table["success"].count(False)
            bar.update(len(table["row"]))
    finally:
        bar.close()
    store.finish(len(plan), fmt)
    return SweepSummary(str(out), len(values), len(plan), len(plan) - len(pending), failed)


def _bar(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="cfg", disable=not enabled,
                desc="sweep", smoothing=0.1)


def _local(spec, jobs, n_act, workers, scheduler):
    """Chunks on this process (one worker) or a process pool, as they finish."""
    workers = min(workers or os.cpu_count() or 1, max(len(jobs), 1))
    if workers == 1:
        for k, ids, vals in jobs:
            yield k, evaluate_chunk(spec, ids, vals, n_act)
        return
    queue = list(jobs)
    pool = ProcessPoolExecutor(workers, initializer=_worker_signals)
    completed = False
    try:
        running = {}
        while queue or running:
            while queue and len(running) < IN_FLIGHT_PER_WORKER * workers:
                k, ids, vals = queue.pop(0)
                running[pool.submit(evaluate_chunk, spec, ids, vals, n_act)] = k
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                yield running.pop(future), future.result()
        completed = True
    finally:
        if completed:
            pool.shutdown()
        else:  # an interrupt, a failed write, or the generator closed early
            _stop(pool)


def _worker_signals() -> None:
    """A pool worker leaves interrupts to the sweep's process, which stops it: Ctrl-C
    reaches the whole process group, and a SIGTERM handler inherited from the CLI
    would turn :func:`_stop`'s terminate into an exception the worker outlives."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _stop(pool: ProcessPoolExecutor) -> None:
    """Cancel the queued chunks and end the running workers now (a chunk in a worker
    is lost, not written: ``--resume`` runs it again)."""
    if hasattr(pool, "terminate_workers"):  # Python >= 3.14
        pool.terminate_workers()
        return
    workers = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in workers:
        process.terminate()
    for process in workers:
        process.join(5)


def _dask(spec, jobs, n_act, workers, scheduler):
    """Chunks on the Dask cluster at ``scheduler``, as they finish."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ConfigError(
            "--scheduler: needs dask distributed (the 'studies' extra): "
            "pip install 'piezocrawl[studies]'"
        ) from None
    try:
        client = Client(scheduler, timeout="20s")
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"--scheduler: cannot reach {scheduler}: {exc}") from None
    try:
        [spec_future] = client.scatter([spec], broadcast=True)
        futures = {
            client.submit(evaluate_chunk, spec_future, ids, vals, n_act,
                          key=f"piezocrawl-sweep-{spec.digest()}-{k}"): k
            for k, ids, vals in jobs
        }
        for future, table in as_completed(futures, with_results=True):
            yield futures[future], table
            future.release()
    finally:
        client.close()
