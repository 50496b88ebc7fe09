"""A solver worker's start: each step has its own limit (``START_TIME_LIMIT``), so a
worker still compiling on a fresh install is not killed for it, and a stalled step is.

The worker here is a fake: a pipe whose far end sends the start's messages on a timer,
so the limit can be a fraction of a second (a real worker needs seconds to import)."""

from __future__ import annotations

import multiprocessing
import threading
import time

import pytest

from piezocrawl.serve import workers
from piezocrawl.serve.limits import RequestError


class _FakeWorker(workers.Worker):
    """A :class:`~piezocrawl.serve.workers.Worker` on a pipe the test feeds: no process;
    a restart only counts."""

    def _start(self) -> None:
        self.conn, self.far = multiprocessing.Pipe()
        self.ready = False

    def restart(self) -> None:
        self.restarts += 1


def _send_later(conn, messages, gap: float) -> threading.Thread:
    def run():
        for message in messages:
            time.sleep(gap)
            conn.send(message)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


START = [("started",), *(("warmed", kind) for kind, _ in workers.WARM_UP), ("ready",)]


def test_a_start_longer_than_the_limit_in_short_steps_is_ready(monkeypatch):
    """Eight steps of 0.15 s against a 0.5 s limit: 1.2 s in all, more than twice the
    limit, and the worker is ready without a restart (a limit on the whole start, as
    before 24 Dec, restarted it after 0.5 s)."""
    monkeypatch.setattr(workers, "START_TIME_LIMIT", 0.5)
    worker = _FakeWorker(multiprocessing.get_context("spawn"))
    assert len(START) == len(workers.WARM_UP) + 2 >= 4
    thread = _send_later(worker.far, START, 0.15)
    t0 = time.monotonic()
    worker.wait_ready()
    assert worker.ready and worker.restarts == 0
    assert time.monotonic() - t0 > 2 * workers.START_TIME_LIMIT
    thread.join()


def test_a_stalled_step_restarts_the_worker_with_a_503(monkeypatch):
    """The same start with its third message late (0.8 s against 0.5 s): a 503 that
    says the worker did not start in time, and one restart."""
    monkeypatch.setattr(workers, "START_TIME_LIMIT", 0.5)
    worker = _FakeWorker(multiprocessing.get_context("spawn"))
    worker.far.send(START[0])
    worker.far.send(START[1])
    with pytest.raises(RequestError, match="did not start in time") as caught:
        worker.wait_ready()
    assert caught.value.status == 503
    assert worker.restarts == 1 and not worker.ready
