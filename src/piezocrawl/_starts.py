"""Where the search starts: the warm starts that may fit, the continuation's next
guess, then the cold starts (QP meshes and the rest position) in their order.

Private module behind :func:`piezocrawl.solver.solve` (its ``initial``) and
:func:`piezocrawl.solver.warm_start` (re-exported there): a start from an equilibrium
whose voltages are far is dropped (:data:`WARM_FIT_FRACTION`), two successive
equilibria of one contact layout predict the next one's contact positions, and the
cold starts of a mesh size are built once (:func:`cold_starts`).
"""

from __future__ import annotations

import numpy as np

from ._beam import END_KINDS, FLAT
from ._problem import Problem, Start, StartKind, voltage_map
from .equilibrium import Equilibrium

WARM_FIT_FRACTION = 0.25
"""A warm start from an equilibrium whose voltages differ from the new ones by more
than this fraction of an actuator's rated span (any actuator) is not tried: it costs
more than it saves (bench/warm_start.py, unrelated solutions: warm / cold median 1.32
without the bound, 1.02 / 1.02 / 1.01 with 0.5 / 0.35 / 0.25, p90 1.5 / 1.09 / 1.03).
A gait substep moves a voltage by at most a sixth of a step, under a sixth of a rating."""


def fitting(problem: Problem, initial):
    """The warm starts in ``initial`` that may fit (:data:`WARM_FIT_FRACTION`): an
    equilibrium of the same robot whose voltages are near, and the predicted
    topologies (extrapolations) unless every equilibrium given is far."""
    if initial is None:
        return None
    starts = initial if isinstance(initial, list | tuple) else [initial]
    eqs = [s for s in starts if isinstance(s, Equilibrium)]
    far = {id(s) for s in eqs if voltage_distance(problem, s) > WARM_FIT_FRACTION}
    if eqs and len(far) == len(eqs):
        return []  # a prediction made from far equilibria is no better than they are
    return [s for s in starts if id(s) not in far]


def voltage_distance(problem: Problem, eq: Equilibrium) -> float:
    """Largest voltage change from ``eq`` to ``problem``, as a fraction of each
    actuator's rated span (0 when not comparable: another robot's equilibrium or
    other loads, which the voltages do not measure)."""
    same = eq.robot is problem.robot and eq.g == problem.g and eq.payloads == problem.payloads
    if not same or len(eq.voltages) != len(problem.voltages):
        return 0.0
    # plain floats and a loop: numpy's max with an initial value was ~8 us of a
    # warm-started solve, max over a generator half of that
    spans = voltage_map(problem.robot).span  # cached per (frozen) robot
    worst = 0.0
    old = np.asarray(eq.voltages, dtype=float).tolist()  # an Equilibrium built by hand
    for v, u, s in zip(problem.voltages.tolist(), old, spans, strict=True):
        d = abs(v - u) / s
        if d > worst:
            worst = d
    return worst


def start_list(problem: Problem, initial, mesh_size: float | None) -> list[Start]:
    """The starts of the search, in order: warm starts, then the QP's."""
    candidates = []
    starts = initial if isinstance(initial, list | tuple) else [initial]
    for start in starts:
        if isinstance(start, Equilibrium):
            if start.topology and start.clamp == problem.clamp:
                candidates.append(Start(StartKind.WARM, tuple(start.topology)))
        elif start:  # a contact topology (a list of features), e.g. an extrapolation
            candidates.append(Start(StartKind.WARM, tuple(start)))
    return [*candidates, *cold_starts(mesh_size or problem.tol.length / 50)]


COLD_STARTS: dict[float, tuple[Start, ...]] = {}


def cold_starts(h: float) -> tuple[Start, ...]:
    """The QP and rest starts for QP element size ``h`` (kept: a Start is frozen, and
    building four per solve was a few percent of a warm-started one)."""
    hit = COLD_STARTS.get(h)
    if hit is None:
        if len(COLD_STARTS) >= 64:
            COLD_STARTS.clear()
        # a coarse QP (1 cm elements on the paper robot) nearly always gets the
        # topology close enough for the repair loop; finer meshes are the fallbacks
        qp = [Start(StartKind.QP, mesh_size=h / d) for d in (1, 4, 16)]
        hit = COLD_STARTS[h] = (qp[0], Start(StartKind.REST), qp[1], qp[2])
    return hit


def warm_start(older: Equilibrium | None, prev: Equilibrium | None) -> list:
    """Starting topologies for the next solve of a continuation, best first.

    ``prev`` is the last solution and ``older`` the one before it (or None). When
    both have the same contact layout, its contact positions are extrapolated
    linearly one step ahead (a tip or a clamp stays at its end); ``prev`` itself
    follows. Pass the list as ``solve(..., initial=...)``: the one warm-start
    strategy of :func:`solve_many` and of the gait loop.
    """
    if prev is None:
        return []
    return [t for t in (extrapolate(older, prev), prev) if t is not None]


def extrapolate(older: Equilibrium | None, prev: Equilibrium):
    """Contact positions one step ahead (linear), when the topology did not change."""
    if older is None or len(older.topology) != len(prev.topology):
        return None
    out = []
    for f0, f1 in zip(older.topology, prev.topology, strict=True):
        if f0.kind != f1.kind:
            return None
        a = f1.a if f1.kind in END_KINDS else 2 * f1.a - f0.a
        b = f1.b if f1.kind in END_KINDS else 2 * f1.b - f0.b
        if f1.kind == FLAT:  # an end a flat region shares with the strip stays there
            lo, hi = prev.x_range
            a = lo if f1.a <= lo else a
            b = hi if f1.b >= hi else b
        out.append(f1.moved(a, b))
    return out
