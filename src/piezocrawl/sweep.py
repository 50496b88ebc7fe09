"""Sweeps: many equilibria of one robot, returned as arrays (issue #10).

:func:`sweep` solves a robot for every row of a voltage array and returns a
:class:`SweepResult` of NumPy arrays, one row per configuration, in the order given:
the numbers a design study plots (contact force per actuator and per half, the outer
contacts, the hump height, the end clearances) and the solver's status, not a list
of :class:`~piezocrawl.equilibrium.Equilibrium` objects (each costs about 4 kB to
keep or send to another process).

The rows are solved in an order that keeps consecutive configurations near, so
each warm-starts from the one before (:func:`~piezocrawl.solver.warm_start`; a
start that does not fit gives way to a cold one at once): ``order="serpentine"``
sorts the rows lexicographically on their voltages, reversing the direction of every
coordinate within each value of the one before (boustrophedon), so on a grid two
consecutive rows differ by one step of one voltage. With ``workers > 1`` the
ordered rows are cut into that many contiguous chunks solved in separate processes.

>>> import numpy as np
>>> from piezocrawl import load_robot
>>> from piezocrawl.sweep import sweep
>>> robot = load_robot("paper")
>>> v = np.array([[0, 0, v3, 0, 0] for v3 in (0.0, 500.0, 1000.0)])
>>> res = sweep(robot, v)
>>> res.success.tolist(), res.n_contacts.tolist()
([True, True, True], [1, 2, 2])
"""

from __future__ import annotations

from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, fields

import numpy as np

from ._readout import Readout
from .errors import ConfigError
from .robot import Robot
from .solver import iter_solutions

__all__ = ["SweepResult", "serpentine_order", "sweep"]


@dataclass(frozen=True)
class SweepResult:
    """Equilibria of a sweep as arrays, one row per configuration (SI units).

    Rows that could not be certified have ``success`` False, their ``status`` and NaN
    in every physical field.
    """

    voltages: np.ndarray
    """(n, n_actuators) physical voltages, V (model voltages if the sweep was given
    model voltages)."""
    success: np.ndarray
    """(n,) bool: certified (:class:`~piezocrawl.equilibrium.Certificate`)."""
    status: np.ndarray
    """(n,) int: :class:`~piezocrawl.equilibrium.SolveStatus` codes."""
    nit: np.ndarray
    """(n,) int: Newton iterations."""
    n_contacts: np.ndarray
    """(n,) int: ground contacts (touch points, flat regions, tips)."""
    outer_contacts: np.ndarray
    """(n, 2) m from the centre: where the leftmost contact starts and the rightmost
    ends (NaN without contact)."""
    actuator_force: np.ndarray
    """(n, n_actuators) ground force on every actuator, N."""
    half_force: np.ndarray
    """(n, 2) ground force on the left and right halves, N."""
    max_height: np.ndarray
    """(n,) highest point of the strip, m."""
    end_clearance: np.ndarray
    """(n, 2) height of the left and right ends, m."""

    def __len__(self) -> int:
        return len(self.success)

    def to_dict(self) -> dict[str, np.ndarray]:
        """The fields as a dict of arrays (e.g. for ``pandas.DataFrame`` after
        splitting the 2-D ones, or ``np.savez``)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _rows(robot: Robot, volts: np.ndarray, model: bool, kwargs: dict) -> dict:
    """Solve ``volts`` in order (warm-started) and keep only the numbers, keyed by
    :class:`SweepResult`'s field names: what a worker process sends back.

    The certified results are read out together (:class:`~piezocrawl._readout.Readout`,
    compiled, the same bits as the results' properties); per row only the status and
    the contacts' count and ends are kept as Python values.
    """
    n, m = volts.shape
    success = np.zeros(n, dtype=bool)
    status = np.zeros(n, dtype=int)
    nit = np.zeros(n, dtype=int)
    n_contacts = np.zeros(n, dtype=int)
    outer = np.full((n, 2), np.nan)
    readout, solved = Readout(robot), []
    # one equilibrium at a time: a worker's chunk of a 10^6 sweep never holds them all
    for i, eq in enumerate(iter_solutions(robot, volts, model=model, **kwargs)):
        success[i], status[i], nit[i] = eq.success, eq.status, eq.nit
        if not eq.success:
            continue
        contacts = eq.contacts
        n_contacts[i] = len(contacts)
        if contacts:
            outer[i] = contacts[0].x_start, contacts[-1].x_end
        readout.add(eq)
        solved.append(i)
    got = readout.finish()
    actuator, half = np.full((n, m), np.nan), np.full((n, 2), np.nan)
    height, clearance = np.full(n, np.nan), np.full((n, 2), np.nan)
    actuator[solved] = got["segment_force"][:, robot.actuator_indices]
    half[solved], height[solved], clearance[solved] = (
        got["half_force"], got["max_height"], got["end_clearance"])
    return {"success": success, "status": status, "nit": nit, "n_contacts": n_contacts,
            "outer_contacts": outer, "actuator_force": actuator, "half_force": half,
            "max_height": height, "end_clearance": clearance}


def serpentine_order(values: np.ndarray) -> np.ndarray:
    """Indices that visit the rows of ``values`` as a snake through the grid of their
    distinct values: first column slowest, and every later column running forwards
    or backwards so that it continues where it stopped (boustrophedon). On a full
    grid consecutive rows then differ in one coordinate by one step; scattered rows
    (all values distinct) come out sorted by the first column.

    >>> serpentine_order(np.array([[0, 0], [0, 1], [1, 0], [1, 1]])).tolist()
    [0, 1, 3, 2]
    """
    values = np.asarray(values, dtype=float)
    n, m = values.shape
    keys = np.empty((m, n))
    # parity of the number of complete sweeps of the current column before each row:
    # count_{j+1} = count_j K_j + t_j, of which only the parity is needed
    odd = np.zeros(n, dtype=bool)
    for j in range(m):
        distinct, rank = np.unique(values[:, j], return_inverse=True)
        t = np.where(odd, len(distinct) - 1 - rank, rank)  # position along this sweep
        keys[j] = t
        odd = (odd & (len(distinct) % 2 == 1)) ^ (t % 2 == 1)
    return np.lexsort(keys[::-1])


def sweep(
    robot: Robot,
    voltages,
    *,
    model: bool = False,
    order: str = "serpentine",
    workers: int = 1,
    masses: Iterable = (),
    clamp: str | None = None,
    g: float | None = None,
    allow_out_of_rating: bool = False,
) -> SweepResult:
    """Equilibria of ``robot`` for every row of ``voltages``, as arrays.

    Parameters
    ----------
    robot
        The robot.
    voltages
        (n, n_actuators) physical voltages, V (model voltages with ``model=True``),
        checked against the ratings like :func:`~piezocrawl.solver.solve`'s.
    order
        ``"serpentine"`` (default): solve in the order of :func:`serpentine_order`,
        so each configuration warm-starts from a near one; ``"given"``: in the rows'
        order. The result is in the rows' order either way.
    workers
        Processes (1 = this one). The ordered rows are cut into ``workers``
        contiguous chunks; each chunk's first row starts cold.
    masses, clamp, g, allow_out_of_rating
        As for :func:`~piezocrawl.solver.solve`, the same for every row.

    Returns
    -------
    SweepResult
        One row per configuration; failures have ``success`` False and NaN.
    """
    volts = np.atleast_2d(np.asarray(voltages, dtype=float))
    if volts.ndim != 2 or volts.shape[1] != robot.n_actuators:
        raise ConfigError(
            f"voltages: expected shape (n, {robot.n_actuators}) (one column per "
            f"actuator), got {np.shape(voltages)}"
        )
    if order not in ("serpentine", "given"):
        raise ConfigError(f"order: allowed 'serpentine' or 'given', got {order!r}")
    if not (isinstance(workers, int) and workers >= 1):
        raise ConfigError(f"workers: allowed an integer >= 1, got {workers!r}")
    n = len(volts)
    perm = serpentine_order(volts) if order == "serpentine" else np.arange(n)
    kwargs = dict(masses=tuple(masses), clamp=clamp, g=g, allow_out_of_rating=allow_out_of_rating)
    chunks = [c for c in np.array_split(perm, min(workers, max(n, 1))) if len(c)]
    if len(chunks) <= 1:  # one process (also for no rows: empty arrays of each shape)
        parts = [_rows(robot, volts[perm], model, kwargs)]
    else:
        with ProcessPoolExecutor(len(chunks)) as pool:
            jobs = [pool.submit(_rows, robot, volts[c], model, kwargs) for c in chunks]
            parts = [job.result() for job in jobs]
    back = np.empty(n, dtype=int)
    back[perm] = np.arange(n)  # row i of the input was solved at position back[i]
    solved = {key: np.concatenate([p[key] for p in parts])[back] for key in parts[0]}
    return SweepResult(voltages=volts, **solved)
