"""Solver workers: separate processes the server hands each solve to, with a time
limit, so a hung or crashed solve costs a restarted worker, never the server.

A :class:`Worker` is one process (``spawn``: a fresh interpreter, no copy of the
server's threads or sockets) reading ``(kind, request)`` from a pipe (the request's
body as bytes: the worker reads and checks it too, so that every line of the package
a request runs is under the time limit) and answering
``("ok", answer)`` or ``("error", status, message, field, fields)``. A worker that
does not answer within the time limit is killed and started again (the next call
waits for it to be ready, under its own start-up limit). :class:`WorkerPool` keeps a
fixed number of them and lends one per request; waiting requests are bounded
(:data:`~piezocrawl.serve.limits.MAX_WAITING`), beyond them the server answers 503.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import traceback

from .limits import MAX_WAITING, RequestError, SolveTimeout

START_TIME_LIMIT = 600.0
"""Seconds a worker may take for each step of its start: the import, then each
:data:`WARM_UP` solve (it reports each one done). On a fresh install the first solve
compiles most of the solver's kernels: 90 s on the two-core development machine with
a second compile beside it (24 Dec), longer under load; with the kernels cached on
disk the whole start takes ~4 s. A limit on the whole start killed workers that were
still compiling (CI, load 8: each restart began the compile again), so a worker is
restarted only when one step stalls."""


WARM_UP = (
    ("state", b'{"voltages": [300, 300, 1000, 300, 300]}'),
    ("state", b'{"voltages": [0, 0, 0, 0, 0]}'),
    ("state", b'{"voltages": [2, 2, 2, 2, 2]}'),
    ("state", b'{"voltages": [300, 0, 1000, 0, 300]}'),
    # the bounded fallback (_kernel.bounded_trf): since 24 Dec a nearly flat strip
    # ([2]*5) no longer needs it, and a fresh install compiled it inside a request
    # (33.6 s, a 504 in CI's 200-request test)
    ("state", b'{"voltages": [13.905, 191.862, 161.388, 73.443, 78.822]}'),
    ("gait", b'{"cycles": 1}'),
)
"""What a worker solves before it reports ready: on a fresh install the first solves
compile the solver's kernels (tens of seconds, then cached on disk), and a request's
time limit must not be spent on that (review: ``[1]*5`` and ``[2]*5`` timed out at
10 s on a fresh install). Different voltages reach different kernels (flats, points,
the bounded fallback); the gait its own path. Once cached, the warm-up takes well
under a second."""


def worker_main(conn) -> None:
    """A worker's loop: warm up (one solve, so that the first request is fast), then
    answer requests until the pipe closes."""
    from ..errors import PiezocrawlError
    from . import compute

    conn.send(("started",))
    for kind, body in WARM_UP:
        try:
            compute.answer(kind, body)
        except Exception:  # a warm-up failure must not stop the worker: requests report
            pass
        conn.send(("warmed", kind))
    conn.send(("ready",))
    while True:
        try:
            kind, request = conn.recv()
        except (EOFError, OSError):
            return
        try:
            conn.send(("ok", compute.answer(kind, request)))
        except RequestError as exc:
            conn.send(("error", exc.status, str(exc), exc.field, exc.fields))
        except PiezocrawlError as exc:
            conn.send(("error", 422, str(exc), "", []))
        except Exception as exc:  # the server must answer, whatever the solver raised
            detail = traceback.format_exception_only(type(exc), exc)[-1].strip()
            conn.send(("error", 500, f"the solver failed unexpectedly: {detail}", "", []))


class Worker:
    """One solver process and its pipe; :meth:`call` runs one request (one at a time:
    the pool lends a worker to one request)."""

    def __init__(self, context):
        self.context = context
        self.restarts = 0
        self.ready = False
        self._start()

    def _start(self) -> None:
        self.conn, child = self.context.Pipe()
        self.process = self.context.Process(target=worker_main, args=(child,), daemon=True)
        self.process.start()
        child.close()
        self.ready = False

    def restart(self) -> None:
        self.process.kill()
        self.process.join(5)
        self.conn.close()
        self.restarts += 1
        self._start()

    def wait_ready(self) -> None:
        if self.ready:
            return
        while True:  # ("started",), one ("warmed", kind) per WARM_UP solve, ("ready",)
            if not self.conn.poll(START_TIME_LIMIT):
                self.restart()
                raise RequestError("the solver worker did not start in time", status=503)
            if self._receive()[0] == "ready":
                break
        self.ready = True

    def _receive(self):
        try:
            return self.conn.recv()
        except (EOFError, OSError):
            self.restart()
            raise RequestError("the solver worker stopped unexpectedly and was restarted; "
                               "try again", status=500) from None

    async def call(self, kind: str, request, time_limit: float, what: str):
        """The answer of ``kind`` to ``request``; :class:`SolveTimeout` after
        ``time_limit`` seconds (the process is killed and restarted). The reply is
        awaited on the pipe itself (the event loop watches it): no thread in between,
        each hop between processes costs a scheduling slice on a loaded machine."""
        if not self.ready:
            await asyncio.to_thread(self.wait_ready)
        loop = asyncio.get_running_loop()
        readable = loop.create_future()
        fd = self.conn.fileno()
        loop.add_reader(fd, lambda: readable.done() or readable.set_result(None))
        try:
            self.conn.send((kind, request))
            await asyncio.wait_for(readable, time_limit)
        except TimeoutError:
            loop.remove_reader(fd)
            await asyncio.to_thread(self.restart)
            raise SolveTimeout(time_limit, what) from None
        except asyncio.CancelledError:
            # its answer would be read as the next request's: start afresh
            loop.remove_reader(fd)
            self.restart()
            raise
        loop.remove_reader(fd)
        reply = self._receive()
        if reply[0] == "ok":
            return reply[1]
        _, status, message, field, fields = reply
        raise RequestError(message, field, status=status, fields=fields)

    def stop(self) -> None:
        self.conn.close()
        self.process.kill()
        self.process.join(5)


class WorkerPool:
    """``size`` workers lent one request at a time (asyncio side: :meth:`run`)."""

    def __init__(self, size: int = 1):
        context = multiprocessing.get_context("spawn")
        self.workers = [Worker(context) for _ in range(size)]
        self.idle: asyncio.Queue | None = None
        self.waiting = 0

    def _queue(self) -> asyncio.Queue:
        if self.idle is None:  # made in the server's event loop, on first use
            self.idle = asyncio.Queue()
            for w in self.workers:
                self.idle.put_nowait(w)
        return self.idle

    async def run(self, kind: str, request, time_limit: float, what: str):
        queue = self._queue()
        if self.waiting >= MAX_WAITING:
            raise RequestError(f"the server is busy ({self.waiting} requests waiting); "
                               "try again", status=503)
        self.waiting += 1
        try:
            worker = await queue.get()
        finally:
            self.waiting -= 1
        try:
            return await worker.call(kind, request, time_limit, what)
        finally:
            queue.put_nowait(worker)

    @property
    def restarts(self) -> int:
        return sum(w.restarts for w in self.workers)

    def stop(self) -> None:
        for w in self.workers:
            w.stop()
