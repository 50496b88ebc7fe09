"""The lean warm path without a :class:`~piezocrawl._problem.Problem`: from the physical
voltages of one solve and a predicted topology to the certified result, for the common
case of a continuation (issue #10).

Private module behind :func:`piezocrawl.solver.Prepared.solve` and
:func:`~piezocrawl.solver.iter_solutions`. What does not change between the solves of
one robot and its loads is kept once (:class:`LeanLoads`: the packed piece table with
zero curvature, the strip's ends, the tolerances, the certificate's data of a strip
whose natural-curvature moment stays below the weight's, the voltage data and the
result's constant fields); a solve picks the first warm start that may fit
(:func:`lean_start`, ``fitting_for``'s choice), packs its topology and makes one
compiled call (``_warm.solve_lean``, its answers in one array:
``_lean_call.solve_lean_one``): the voltages checked and converted, the moment and the
start's normal form checked, Newton, the check and the certificate. Every
number is the one the full path computes (``converted``, ``Loads.problem``, then
``solver._warm_fit``): the same piece table, tolerances, certificate data and result
fields. Where the common case does not hold (clamps, no gravity or mass, voltages the
robot refuses, a curvature moment above the weight's, a start that is not normal
already, a kernel that leaves the check to Python, the pure-Python kernels) it answers
None and the full path runs, from the start, with the full path's errors; where the
start does not fit it answers :data:`~piezocrawl._beam.NOT_FITTED`: the solver tries
the next warm start the same way (``solver._lean_try``), and after the last the search
runs at once (tests/test_warm.py, tests/test_lean.py and tests/test_warm_lean.py compare
both paths bit for bit; tests/test_warm_solve_lean.py the kernel with the Python
steps it replaces). Where every equilibrium given is far (``_problem.FAR``) no path
tries a warm start, and the solver drops it at once (2026-12-24: with the lean loads
kept per ``Loads``, :func:`lean_loads`, a far start costs ~5 us more than a cold
solve instead of ~17 us, interleaved on a loaded machine).

Since 2026-12-24 its Newton is watched (:data:`WATCH`, :mod:`piezocrawl._watch`): where a
gap halves at every full step (a double root) the merged layout is tried at once
(:func:`_merged_try`); Newton crept on 16 iterations, to 45 nm short of the merge.

Where the time of a warm solve went before this call (bench/warm_lines.py, in place,
on a loaded machine: ~250 us a solve): the kernel ~30 % (it costs 1.7-2.7x its time
alone in a loop: in a solve it runs from cold caches), numba's dispatch a microsecond
or two, and the rest Python in a dozen stages of 3-15 % each, none dominant: the
voltages' conversion and check, the warm starts' distances, the piece curvatures and
moment check, the normal-form test, the table copy, the topology packed and unpacked,
new features, the result object. After the compiled call took them in (stop 24), in
place again (bench/warm_lines.py, perf_counter_ns, medians, load ~9 on 2 cores, ~85 us a
solve): the kernel with its dispatch 43 %, the topology packed 14 %, the first start 9 %,
the moved features 8 %, the result object 7 %, the kernel's array read 7 %, the views
of the pieces 6 %, the voltages as an array 5 %.
"""

from __future__ import annotations

import numpy as np

from ._beam import (
    NEWTON_GAP,
    NOT_FITTED,
    POINT,
    Feature,
    NewtonFailure,
    packed_topology,
)
from ._cache import ObjectCache
from ._merge import Crept, Merged, Spent, merged
from ._problem import FAR, WARM_FIT_FRACTION, Loads, first_fitting
from ._search import NUMERIC_FAILURES
from ._voltages import voltage_map
from .equilibrium import Equilibrium, certified_result, lean_template
from .robot import Robot

__all__ = ["FAR", "LONE_NEWTON_ITERATIONS", "NEWTON", "UNBALANCED", "VIOLATED", "WATCH",
           "Crept", "LeanLoads", "Merged", "Spent", "lean_loads", "lean_result", "lean_start",
           "lean_voltages", "positioned"]


class LeanLoads:
    """What every lean solve of ``robot`` under ``loads`` shares (module docstring)."""

    __slots__ = ("robot", "loads", "common", "template", "x0", "x1", "moment_scale",
                 "certificate", "vmap", "voltage_data", "n_actuators", "result")

    def __init__(self, robot: Robot, loads: Loads):
        self.robot, self.loads = robot, loads
        layout, tol = loads.layout, loads.gravity_tolerances
        # as _solve: a clamp, no mass or no gravity take the full path
        self.common = not (loads.clamp_left or loads.clamp_right) and (
            loads.total_mass > 0 and loads.g != 0
        )
        self.template = loads.kernel_template
        self.x0, self.x1 = layout.x[0], layout.x[-1]
        self.moment_scale = tol.moment_scale
        self.certificate = loads.gravity_certificate
        self.vmap = vm = voltage_map(robot)  # held: the cache's lookup was ~2 us a solve
        self.voltage_data = _voltage_data(vm, layout.segment, layout.EI, self.x0, self.x1,
                                          tol.moment_scale, tol.merge_gap)
        self.n_actuators = len(vm.lo)
        # every field of a lean result but those of one solve, in their order
        self.result = lean_template(dict(robot=robot, voltages=None, model_voltages=None,
                                         g=loads.g, clamp=loads.clamp, payloads=loads.payloads))


_LEANS = ObjectCache(64)


def lean_loads(robot: Robot, loads: Loads) -> LeanLoads:
    """``LeanLoads(robot, loads)``, kept per robot and :class:`~piezocrawl._problem.Loads`
    object (it reads nothing else, and keeps ``loads``, so no other takes its id): a
    ``solve(..., initial=...)`` call makes a new ``Prepared`` each time, and building
    its lean loads was ~8 us of each (timeit, 2026-12-24), 5 % of a cold solve that a
    far warm start then costs more than a cold one (bench/warm_start.py)."""
    lean = _LEANS.get(robot, id(loads), lambda: LeanLoads(robot, loads))
    return lean if lean.loads is loads else LeanLoads(robot, loads)


def _voltage_data(vm, segment, EI, x0, x1, moment_scale, merge_gap) -> np.ndarray:
    """``_warm.solve_lean``'s voltage data: how :meth:`VoltageMap.convert` and
    ``Loads.problem`` turn voltages into the curvature of each of the layout's pieces
    (``segment``: the robot table's piece of each), what it checks them against."""
    acting = {}
    for a, k in enumerate(vm.piece):  # as convert's loop: the last actuator on a piece
        acting[k] = a
    has_residual = vm.residual is not None
    residual = [vm.residual[s] if has_residual else 0.0 for s in segment]
    head = [len(vm.lo), len(EI), moment_scale, merge_gap, NEWTON_GAP * (x1 - x0),
            float(has_residual)]
    return np.array([*head, *vm.lo, *vm.hi, *vm.gamma, *vm.reference,
                     *[acting.get(s, -1) for s in segment], *residual, *EI], dtype=np.float64)


def lean_voltages(voltages):
    """The physical ``voltages`` as a new 1-D float array (the result keeps it), or None
    where they are not one (the full path converts and checks them)."""
    try:
        v_phys = np.array(voltages, dtype=float)
    except (TypeError, ValueError):
        return None
    return v_phys if v_phys.ndim == 1 else None


def lean_start(lean: LeanLoads, v_phys: np.ndarray, initial):
    """The topology of the first warm start that may fit (``solver._first_topology_of``
    of ``fitting_for``'s first), or None: nothing for the lean path to try, or
    :data:`FAR`: nothing for any path to try (every equilibrium given is far)."""
    kind = type(initial)
    if kind is Equilibrium:  # an equilibrium alone: first_fitting's answer, without its loop
        if _far(lean, v_phys, initial):
            return FAR
        return (initial.topology or None) if initial.clamp == lean.loads.clamp else None
    if kind is list and len(initial) == 2:
        first, prev = initial
        if type(first) is list and type(prev) is Equilibrium:  # warm_start's [ahead, prev]
            # first_fitting's answer for it, without its loop over a list of two
            return FAR if _far(lean, v_phys, prev) else first or None
    loads = lean.loads
    first = first_fitting(lean.robot, loads.g, loads.payloads, v_phys.tolist(),
                          lean.vmap.span, initial)
    if first is FAR:
        return first
    if isinstance(first, list | tuple):
        return first or None
    if isinstance(first, Equilibrium) and first.clamp == loads.clamp:
        return first.topology or None
    return None


def _far(lean: LeanLoads, v_phys: np.ndarray, eq: Equilibrium) -> bool:
    """``_problem._distance(...) > WARM_FIT_FRACTION`` of ``eq`` (the same comparisons
    and operations: the same answer)."""
    loads = lean.loads
    if not (eq.robot is lean.robot and eq.g == loads.g and eq.payloads == loads.payloads):
        return False
    if len(eq.voltages) != len(v_phys):
        return False
    old = np.asarray(eq.voltages, dtype=float).tolist()  # an Equilibrium built by hand
    worst = 0.0
    for v, u, s in zip(v_phys.tolist(), old, lean.vmap.span, strict=True):
        d = abs(v - u) / s
        if d > worst:
            worst = d
    return worst > WARM_FIT_FRACTION


def lean_result(lean: LeanLoads, v_phys: np.ndarray, allow_out_of_rating: bool, topology,
                *, max_iter: int, balance: float, misfit: list | None = None,
                keep_round: bool = False, watch: bool | None = None):
    """The certified :class:`~piezocrawl.equilibrium.Equilibrium` of the physical
    voltages ``v_phys`` from the predicted ``topology`` (the first warm start), or
    :data:`~piezocrawl._beam.NOT_FITTED` (the search runs), or None (the full path:
    not the common case, or the pure-Python kernels). ``misfit``, if given, gets why a
    start did not fit appended: :data:`NEWTON` (Newton failed), :data:`VIOLATED` (a
    complementarity check failed) or :data:`UNBALANCED` (the balance), and Newton's
    iterations (0 where it failed); with ``keep_round``, also the round as the search's
    first round solves it (:func:`_round_of`: what ``_beam.solve_checked`` answers or
    raises for ``topology``, or None where the lean call does not tell) and the
    topology. ``watch`` (default :data:`WATCH`): Newton watched for a merge
    (:func:`_merged_try`)."""
    if watch is None:
        watch = WATCH
    features = list(topology)
    packed = packed_topology(features, lean.x0, lean.x1, max_iter, lean.moment_scale)
    if packed is None:
        return None
    ints, floats, params, slots = packed
    call = _lean_call()
    try:
        res = call.solve_lean_one(lean.template, v_phys, lean.voltage_data,
                                  allow_out_of_rating, ints, floats, params, lean.certificate,
                                  watch)
        if watch and res[0] == 0 and res[1] == call.MERGING:
            args = (lean, v_phys, allow_out_of_rating, max_iter, balance, misfit, keep_round)
            return _merged_try(args, features, merged(positioned(
                features, slots, res[call.FRONT : call.FRONT + len(slots)].tolist()),
                int(res[3]), lean.x0, lean.x1))
        eq = _answer(lean, call, res, v_phys, features, slots, balance, misfit)
    except NUMERIC_FAILURES:  # as solver._warm_fit: the search runs
        if misfit is not None:
            misfit += [NEWTON, 0]
        eq = res = NOT_FITTED
    if keep_round and misfit:
        kept = None if res is NOT_FITTED else _round_of(lean, call, res, features, slots, max_iter)
        misfit += [kept, features]
    return eq


WATCH = True
"""Whether the lean path's Newton is watched for a merge (:mod:`piezocrawl._watch`,
2026-12-24, issue #10; False: ``_kernel.newton`` alone, as before, for the tests)."""


def _merged_try(args: tuple, start: list[Feature], layout):
    """:func:`lean_result` (``args``: its) where the watched Newton stopped on ``start``
    at a merge: the merged ``layout`` tried (its counters one topology more), or, where
    the lean path cannot take that (None), ``start`` unwatched, as before the watch.
    A misfit's topology is :class:`Merged` (the search's first round starts there)."""
    lean, v_phys, allow, max_iter, balance, misfit, keep_round = args
    known = len(misfit) if misfit is not None else 0
    kw = dict(max_iter=max_iter, balance=balance, misfit=misfit, keep_round=keep_round)
    eq = None if layout is None else lean_result(lean, v_phys, allow, layout, **kw)
    if eq is None:
        if misfit is not None:
            del misfit[known:]
        return lean_result(lean, v_phys, allow, start, watch=False, **kw)
    if isinstance(eq, Equilibrium):
        eq.__dict__.update(topologies_tried=eq.topologies_tried + 1)
    elif keep_round and misfit and len(misfit) >= known + 4:
        mark = Merged(misfit[-1])
        mark.merges = getattr(misfit[-1], "merges", 0) + 1
        misfit[-1] = mark
    return eq


NEWTON, VIOLATED, UNBALANCED = "newton", "violated", "unbalanced"
"""Why a lean try did not fit (``lean_result``'s ``misfit``)."""


_CALL = None
"""The compiled call's module (:mod:`piezocrawl._lean_call`), imported on first use
(numba is imported with the first compiled solve, not with the package)."""


def _lean_call():
    global _CALL
    if _CALL is None:
        from . import _lean_call

        _CALL = _lean_call
    return _CALL


def _answer(lean: LeanLoads, call, res: np.ndarray, v_phys, features, slots, balance: float,
            misfit: list | None = None):
    """The result from ``_lean_call.solve_lean_one``'s array: what
    ``_beam.certified_answer`` and ``_certified_parts`` read off ``solve_lean``'s
    arrays, then ``certified_result``; None where the full path decides (voltages,
    moment or start not the common case, a Python check or the reference's lookup to
    decide), NOT_FITTED where the start does not fit (why: :func:`lean_result`)."""
    n, front_at = len(slots), call.FRONT
    front = res[: front_at + n].tolist()
    if front[0] != 0:  # not _warm.LEAN_GO: the full path
        return None
    head, verdict = front[1 : 1 + call.WARM_HEADER], front[1 + call.WARM_HEADER : front_at]
    if head[0] != 0:  # Newton's status other than OK
        if head[0] == call.REFERENCE:
            return None
        if misfit is not None:
            misfit += [NEWTON, 0]
        return NOT_FITTED
    if verdict[0] == 0 and (verdict[1] or not max(verdict[3], verdict[4]) <= balance):
        if misfit is not None:
            misfit += [VIOLATED if verdict[1] else UNBALANCED, int(head[1])]
        return NOT_FITTED
    if verdict[0] != 0:
        return None  # the Python check decides: the full path
    it, nb, n_forces, n_clamps = int(head[1]), int(head[2]), int(head[3]), int(head[4])
    if it:
        features = positioned(features, slots, front[front_at:])
    model_at = front_at + n
    out_at = model_at + lean.n_actuators
    m = nb - 1
    k = out_at + call.WARM_HEADER + 2 * n
    y_at, m_at, rest_at = k + nb, k + nb + 5 * m, k + nb + 8 * m
    pieces = (res[k:y_at], res[y_at:m_at].reshape(5, m), res[m_at:rest_at].reshape(3, m))
    clamps_at = rest_at + 2 * n_forces
    rows = (res, clamps_at, n_clamps, res[clamps_at + 5 * n_clamps :], int(verdict[5]),
            int(verdict[6]))
    min_force = None if n_forces == 0 else verdict[2]
    parts = (pieces, head[6], min_force, verdict[3], verdict[4], rows)
    return certified_result(lean.result, v_phys, res[model_at:out_at], features, it, parts)


def _round_of(lean: LeanLoads, call, res: np.ndarray, features, slots, max_iter: int):
    """What ``_beam.solve_checked(tab, features, ...)`` answers for a start that did not fit,
    read off the lean call's array ``res`` (the same doubles; Newton's iterates are the same
    whatever its budget, up to the lean one, ``max_iter``): (features, iterations, pieces,
    lowest point, forces, clamps) where Newton converged; where it stopped on a failure
    whose last iterate it keeps (contacts colliding, a step rejected, a singular Jacobian, a
    step not finite, the residual stalled: the search's Newton stalls at the same iteration,
    whatever its budget), the :class:`~piezocrawl._beam.NewtonFailure` with that iterate
    (all the search reads of it; the reference's subclass for a collision, a rejected
    step, a stall); :class:`Spent` where the lean budget ran out (12 or 24, below the
    search's NEWTON_MAX_ITER), :class:`Crept` where the watch stopped a creeping Newton;
    None where it cannot tell (degenerate residuals, clamps)."""
    n, front_at = len(slots), call.FRONT
    head = res[1 : 1 + call.WARM_HEADER].tolist()
    status = head[0]
    if status != 0:
        from ._beam import ContactsCollide, Stalled, StepRejected
        from ._kernel import BUDGET, COLLIDE, NON_FINITE, SINGULAR, STALLED, STEP_REJECTED
        from ._watch import CREPT

        if status == BUDGET:
            return Spent(max_iter)
        if status == CREPT:
            return Crept(max_iter)
        if status not in (COLLIDE, STEP_REJECTED, SINGULAR, NON_FINITE, STALLED):
            return None
        last = positioned(features, slots, res[front_at : front_at + n].tolist())
        kind = {COLLIDE: ContactsCollide, STEP_REJECTED: StepRejected, STALLED: Stalled}
        return kind.get(status, NewtonFailure)("Newton stopped on the lean path", last)
    it, nb, n_forces, n_clamps = int(head[1]), int(head[2]), int(head[3]), int(head[4])
    if n_clamps:
        return None
    feats = positioned(features, slots, res[front_at : front_at + n].tolist()) if it else features
    m = nb - 1
    k = front_at + n + lean.n_actuators + call.WARM_HEADER + 2 * n
    y_at, m_at, rest_at = k + nb, k + nb + 5 * m, k + nb + 8 * m
    pieces = (res[k:y_at], res[y_at:m_at].reshape(5, m), res[m_at:rest_at].reshape(3, m))
    rest = res[rest_at : rest_at + 2 * n_forces].tolist()
    forces = list(zip(rest[::2], rest[1::2], strict=True))
    return feats, it, pieces, (head[5], head[6]), forces, []


LONE_NEWTON_ITERATIONS = 24
"""Newton's budget for a lone warm start's lean try (``solver._lean_try``; two or more
starts keep ``solver.LEAN_NEWTON_ITERATIONS``, 12). Since 2026-12-24 24 instead of the
search's 40: bench/warm_start.py's lean tries (--n 600, near and unrelated starts) that
converged took 3-21 iterations (fits 3-12, 16, 19 and 21; misfits ending in a merge
19-21), and the 13 of its 138 layout changes whose Newton ran out of the 40 (~10 us an
iteration) then went to the QP's start anyway (``_relayout.QP_AFTER_FAILURE``); the
budget spent (:class:`Spent`) is such a failure."""


_new, _set = object.__new__, object.__setattr__


def positioned(features: list[Feature], slots, z: list) -> list[Feature]:
    """``_beam.set_positions(features, slots, z)`` (``z`` a list of floats): the same
    features, each moved one made as the frozen dataclass's ``__init__`` makes it (its
    three fields set through ``object.__setattr__``, no ``__dict__`` materialised)
    without that call: 2.2x faster (5.2 against 2.3 us a feature on the loaded machine,
    timeit), and a lean solve moves two to four. A flat whose both edges move is made
    once, not once per edge (``slots`` list a feature's unknowns next to each other,
    ``a`` first: ``_beam.unknowns``' order)."""
    n = len(slots)
    if len(z) != n:
        raise ValueError(f"positioned: {len(z)} positions for {n} unknowns")
    out = list(features)
    j = 0
    while j < n:
        i, side = slots[j]
        f = out[i]
        kind = f.kind
        if kind == POINT:
            a = b = z[j]
        elif side:
            a, b = f.a, z[j]
        elif j + 1 < n and slots[j + 1][0] == i:  # the flat's other edge moves too
            a, b = z[j], z[j + 1]
            j += 1
        else:
            a, b = z[j], f.b
        moved = _new(Feature)
        _set(moved, "kind", kind)
        _set(moved, "a", a)
        _set(moved, "b", b)
        out[i] = moved
        j += 1
    return out
