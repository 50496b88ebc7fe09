"""The general quasi-static contact solver (docs/model.md, section 4).

:func:`solve` finds the equilibrium of a robot on flat ground for any voltages,
payloads and clamps without assuming where it touches: it minimises

    E[y] = 1/2 int EI (y'' - kappa0)^2 dx + int q g y dx + sum m_k g y(x_k),  y >= 0.

A discretised QP (Hermite elements, Clarabel) proposes the contact topology; the exact
piecewise-quartic conditions of that topology are then solved by Newton for the contact
positions; complementarity (y >= 0, every contact force >= 0) is checked on the exact
solution and the topology corrected until it holds. A converged, checked solution
satisfies the optimality conditions of a convex problem, so it is *the* minimiser.

With ``g=0`` and no clamp the result is the limit of vanishing gravity: the free shape
on the supporting line of its lower convex hull beneath the centre of mass, all contact
forces zero (status 4). With a clamp and ``g=0`` it is the free shape held flat at the
clamp, pressed onto the ground where it would pass below it (the clamp then pulls and
the ground pushes).

Where the work is done: inputs, loads and tolerances in :mod:`piezocrawl._problem`, the
QP in :mod:`piezocrawl._qp` (its proposal: :mod:`piezocrawl._proposal`), the search in
:mod:`piezocrawl._search` (checks: :mod:`piezocrawl._topology`, repairs:
:mod:`piezocrawl._repair`), the exact kernel in :mod:`piezocrawl._beam`, the zero-gravity
rest in :mod:`piezocrawl._rest`; other grounds in :mod:`piezocrawl._ground_solve`. This
module is the driver; :class:`Prepared` keeps what a continuation's solves share.

Why this module is long: it is the one front door, and the order of the flat ground's
starts (warm fit, search, limit case, held-back starts; a second search without
Newton's stall test, the finest QP first, its QPs not solved again: 2026-12-24) reads
best in one place.

>>> from piezocrawl import load_robot, solve
>>> eq = solve(load_robot("paper"), [300, 300, 1000, 300, 300])
>>> [round(c.x_start * 1e3, 2) for c in eq.contacts]
[-141.92, 141.92]
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from ._beam import (
    CLAMPED,
    FLAT,
    NOT_FITTED,
    STALLS,
    Feature,
    Unchecked,
    solve_certified,
    solve_checked,
    without_stall,
)
from ._foundation import solve_on_foundation
from ._ground_solve import solve_ground
from ._lean import (
    FAR,
    LONE_NEWTON_ITERATIONS,
    LeanLoads,
    lean_loads,
    lean_result,
    lean_start,
    lean_voltages,
)
from ._limit import limit_case
from ._problem import (
    WARM_FIT_FRACTION,
    Problem,
    Start,
    StartKind,
    fitting,
    fitting_for,
    is_normal,
    loads,
    setup,
    start_list,
    warm_start,
)
from ._proposal import topology_from_qp
from ._qp import finer_mesh, solve_qp
from ._relayout import WarmSpent, cold_round, relayout
from ._rest import centre_of_mass, rest_features, rest_position
from ._search import (
    LIMIT_PATIENCE,
    MAX_ROUNDS,
    NUMERIC_FAILURES,
    ExactSolution,
    Run,
    search,
    search_each,
)
from ._topology import check_solved, lowest_point, normalize, with_clamps
from ._voltages import converted, voltage_map
from .equilibrium import (
    BALANCE_TOLERANCE,
    STATUS_MESSAGES,
    ClampSpec,
    Equilibrium,
    certified_result,
    checked_result,
    lean_template,
    new_frozen,
    rest_equilibrium,
)
from .errors import ConfigError, NoEquilibriumError
from .ground import Foundation
from .robot import Robot

__all__ = ["Prepared", "WARM_FIT_FRACTION", "iter_solutions", "solve", "solve_many", "warm_start"]


def solve(
    robot: Robot,
    voltages: Sequence[float] | None = None,
    *,
    model_voltages: Sequence[float] | None = None,
    masses: Iterable = (),
    clamp: ClampSpec = None,
    g: float | None = None,
    allow_out_of_rating: bool = False,
    initial: Equilibrium | list | None = None,
    mesh_size: float | None = None,
    raise_on_failure: bool = True,
    ground=None,
) -> Equilibrium:
    """Quasi-static equilibrium of ``robot`` on flat ground (or on ``ground``).

    Parameters
    ----------
    robot
        The robot (:func:`piezocrawl.load_robot`).
    voltages
        Physical voltage of each actuator, V (checked against its rating).
    model_voltages
        Alternatively, the paper's P2-equivalent model voltages.
    masses
        Extra point masses ``(position_m, mass_kg)`` (positions from the centre), added
        to the robot's own payloads.
    clamp
        ``"left"``, ``"right"`` or ``"both"``: hold that end at y = 0, y' = 0 (the
        paper's clamped-actuator experiments). The clamp's force and couple are in
        :attr:`Equilibrium.clamp_reactions` (:class:`ClampReaction` for the signs) and
        count in the balance certificate.
    g
        Gravitational acceleration in m/s^2 (not a factor). Default: the robot's own
        ``gravity`` field (9.8 m/s^2 in both presets, the paper's value). ``g=0``: the
        rest position without gravity (module docstring).
    initial
        A nearby equilibrium whose contact topology starts the search (warm start), or
        a list whose items are equilibria or predicted topologies, tried in turn. A
        topology is itself a list of ``Feature``, so one predicted topology is passed
        as ``[[feature, ...]]`` (a bare ``[feature, ...]`` is read as a list of starts
        and is not accepted).
    mesh_size
        Element size of the QP that proposes the topology (default length/50; finer
        meshes are tried if the exact solution cannot be certified from it).
    raise_on_failure
        If False, a solution that could not be certified is returned with
        ``success=False`` and its ``status`` instead of raising
        :class:`NoEquilibriumError`. What certified means: :class:`Certificate`.
    ground
        None (flat), :class:`~piezocrawl.ground.Platforms` or a ``Profile``: solved and
        certified alike (:mod:`piezocrawl._ground_solve`; ``initial`` unused); or a
        :class:`~piezocrawl.ground.Foundation`: the discretised solution with its error
        bound (:mod:`piezocrawl._foundation`; ``initial`` unused).

    Examples
    --------
    >>> from piezocrawl import load_robot, solve
    >>> eq = solve(load_robot("paper"), [300, 300, 1000, 300, 300], g=0)
    >>> round(eq.contacts[1].x_start * 1e3, 2)
    148.04
    """
    if isinstance(ground, Foundation):
        return _on_foundation(robot, voltages, model_voltages, masses, clamp, g, ground,
                              mesh_size, allow_out_of_rating, raise_on_failure)
    volts = (voltages, model_voltages, allow_out_of_rating)
    prepared = _prepared(robot, masses, clamp, g, volts)
    if ground is not None:
        return prepared.solve(voltages, model_voltages=model_voltages, ground=ground,
                              allow_out_of_rating=allow_out_of_rating, mesh_size=mesh_size,
                              raise_on_failure=raise_on_failure)
    return _run(prepared, volts, initial, mesh_size, raise_on_failure)


class Prepared:
    """A robot with its loads (masses, clamp, gravity), checked once, for many solves.

    ``Prepared(robot, masses=m, clamp=c, g=g).solve(v, initial=prev)`` is ``solve(robot,
    v, masses=m, clamp=c, g=g, initial=prev)`` bit for bit, without checking and building
    again what does not depend on the voltages (:class:`~piezocrawl._problem.Loads`).

    Examples
    --------
    >>> from piezocrawl import load_robot
    >>> prepared = Prepared(load_robot("paper"), masses=[(-0.25, 0.005)])
    >>> first = prepared.solve([300, 300, 1000, 300, 300])
    >>> prepared.solve([300, 300, 990, 300, 300], initial=first).topologies_tried
    1
    """

    __slots__ = ("robot", "loads", "lean")

    def __init__(self, robot: Robot, *, masses: Iterable = (), clamp: ClampSpec = None, g=None):
        self.robot = robot
        self.loads = loads(robot, masses, clamp, g)
        self.lean = None  # its LeanLoads (kept per Loads), taken on the first warm start

    def solve(
        self,
        voltages: Sequence[float] | None = None,
        *,
        model_voltages: Sequence[float] | None = None,
        allow_out_of_rating: bool = False,
        initial: Equilibrium | list | None = None,
        mesh_size: float | None = None,
        raise_on_failure: bool = True,
        ground=None,
    ) -> Equilibrium:
        """:func:`solve` of this robot and these loads (its parameters)."""
        volts = (voltages, model_voltages, allow_out_of_rating)
        if ground is not None:
            problem = self.loads.problem(self.robot, *converted(self.robot, *volts))
            return solve_ground(problem, ground, mesh_size, raise_on_failure)
        return _run(self, volts, initial, mesh_size, raise_on_failure)


def _on_foundation(robot, voltages, model_voltages, masses, clamp, g, foundation, mesh_size,
                   allow_out_of_rating, raise_on_failure) -> Equilibrium:
    """:func:`~piezocrawl._foundation.solve_on_foundation`, a failure raised or warned
    about as :func:`_answer` does (``initial`` does not apply: nothing warm-starts)."""
    eq = solve_on_foundation(robot, voltages, model_voltages=model_voltages, masses=masses,
                             clamp=clamp, g=g, foundation=foundation, mesh_size=mesh_size,
                             allow_out_of_rating=allow_out_of_rating)
    if not eq.success:
        if raise_on_failure:
            raise NoEquilibriumError(eq.message)
        warnings.warn(eq.message, RuntimeWarning, stacklevel=3)
    return eq


def _prepared(robot: Robot, masses, clamp, g, volts: tuple) -> Prepared:
    """``Prepared(robot, ...)``; a wrong input raises :func:`setup`'s error (its order)."""
    try:
        return Prepared(robot, masses=masses, clamp=clamp, g=g)
    except ConfigError:
        setup(robot, volts[0], volts[1], masses, clamp, g, volts[2])
        raise  # setup found nothing wrong (masses given as an iterator, read once)


def _run(prepared: Prepared, volts: tuple, initial, mesh_size, raise_on_failure) -> Equilibrium:
    """Solve for ``volts`` (voltages, model voltages, allow_out_of_rating): first the
    lean path (:func:`_lean_try`) where a warm start is given, else (or where it does
    not decide) the voltages converted and the problem built."""
    lean, first = None, []
    if initial is not None and volts[1] is None:  # physical voltages, a warm start
        v_phys = lean_voltages(volts[0])
        if v_phys is not None:
            lean = _lean_try(prepared, v_phys, volts[2], initial, first)
            if lean is FAR:  # every warm start is far: the cold solve, nothing measured again
                initial = lean = None
            elif lean is not None and lean is not NOT_FITTED:
                return lean
    kappa, v_phys, v_model = converted(prepared.robot, *volts)
    return _run_converted(prepared, kappa, v_phys, v_model, initial, mesh_size,
                          raise_on_failure, 5, lean, first)  # solve's caller


def _lean_try(prepared: Prepared, v_phys: np.ndarray, allow_out_of_rating: bool, initial,
              first: list | None = None):
    """The lean path (:func:`_lean_fit`) where the first warm start may fit: its
    result, NOT_FITTED (the search runs at once), FAR (every warm start is far: the
    cold solve follows) or None (the full path decides).
    Where the first does not fit, the other warm starts in turn (:func:`_solve`'s
    order), each on the lean path: a misfit costs one compiled Newton (~50 us) against
    the search's ~2.5 ms; a start the lean path cannot decide gives the full path the
    whole list (None). ``first`` gets why the first did not fit and its round
    (``lean_result``'s ``misfit``), which the search's first round then reads, and
    where none fits the warm starts (``fitting_for``'s list)."""
    lean = prepared.lean
    if lean is None:
        lean = prepared.lean = lean_loads(prepared.robot, prepared.loads)
    if not lean.common:
        return None
    topology = lean_start(lean, v_phys, initial)
    if not topology:
        return topology if topology is FAR else None
    # a lone warm start gets a budget of its own: where it misfits, the search's first
    # round reads its round instead of solving Newton again (LONE_NEWTON_ITERATIONS;
    # several starts: LEAN_NEWTON_ITERATIONS)
    alone = type(initial) is Equilibrium or (type(initial) is list and len(initial) == 1)
    budget = LONE_NEWTON_ITERATIONS if alone else LEAN_NEWTON_ITERATIONS
    eq = _lean_fit(lean, v_phys, allow_out_of_rating, topology, first, budget)
    if eq is not NOT_FITTED:
        return eq
    loads_ = lean.loads
    if alone:  # fitting_for's list, the start not far (lean_start measured it)
        fitted = list(initial) if type(initial) is list else [initial]
    else:
        fitted = fitting_for(prepared.robot, loads_.g, loads_.payloads, v_phys, initial)
    for topology in _warm_topologies(loads_.clamp, fitted[1:]):
        eq = _lean_fit(lean, v_phys, allow_out_of_rating, topology)
        if eq is not NOT_FITTED:
            return eq
    if first is not None:
        first.append(fitted)  # the search's warm starts: not looked for again
    return NOT_FITTED


def _run_converted(prepared: Prepared, kappa, v_phys, v_model, initial, mesh_size,
                   raise_on_failure, level: int, lean=None, first=None) -> Equilibrium:
    """Solve for converted voltages (:func:`converted`'s): the problem built and solved,
    at once by the search where the lean path answered NOT_FITTED (``lean``; the full
    path's lean try would fail the same way), its first warm start's first two rounds
    first on the cheap path (:func:`~piezocrawl._relayout.relayout`: the same result)
    (``level``: the caller's frame for a warning)."""
    robot, loads_ = prepared.robot, prepared.loads
    problem = loads_.problem(robot, kappa, v_phys, v_model)
    if lean is NOT_FITTED:
        if first and len(first) == 5:  # _lean_try's misfit and warm starts
            fitted = first[4]
        else:
            fitted = fitting_for(robot, loads_.g, loads_.payloads, v_phys, initial)
        starts = start_list(problem, fitted, mesh_size)
        eq = _layout_change(prepared.lean, problem, starts, v_phys, first) if RELAYOUT else None
        if eq is None:
            eq = _search_twice(problem, starts)
        return _answered(eq, raise_on_failure, level)
    return _answer(problem, initial, mesh_size, raise_on_failure, level)


RELAYOUT = True
"""Whether a layout change from a warm start takes :func:`_layout_change` before the
search (False: the search alone, as before; the tests compare both)."""


def _layout_change(lean: LeanLoads, problem: Problem, starts: list[Start], v_phys,
                   first: list | None = None):
    """The search of a layout change from a warm start, as :func:`_search_starts`
    begins it, its rounds on the lean path where they can be: the first warm start's two
    rounds (:func:`~piezocrawl._relayout.relayout`), then the first cold start (the
    QP's) without solving them again, its first round on the lean path, the rest by the
    search; the same result. None where that does not certify: the whole search runs
    as before (its failures, limit case and held-back starts). ``first``: the lean
    try's misfit of the first warm start (:func:`_lean_try`)."""
    if starts[0].kind != StartKind.WARM:
        return None
    eq = relayout(lean, problem, _proposal(problem, starts[0])[1], v_phys, first)
    if not isinstance(eq, WarmSpent):
        return eq
    # the warm rounds are spent: the other warm starts are skipped, the cold ones follow
    cold = [s for s in starts if s.kind != StartKind.WARM]
    proposed = _proposal(problem, cold[0])
    first = normalize(problem.tab, proposed[1], problem.tol.merge_gap)
    found = cold_round(lean, problem, v_phys, first, eq.tried + 1, eq.nit)
    if found is not None:
        return found

    def propose(prob: Problem, start: Start):  # the QP's proposal is not solved twice
        return proposed if start is cold[0] else _proposal(prob, start)

    run = Run(tried=eq.tried, nit=eq.nit)
    return search_each(problem, cold, run, LIMIT_PATIENCE, propose, search, _result, "",
                       MAX_ROUNDS)


def _lean_fit(lean: LeanLoads, v_phys, allow_out_of_rating: bool, topology,
              misfit: list | None = None, max_iter: int = 0):
    """:func:`_warm_fit` of a warm start's ``topology`` (:func:`_first_topology_of`
    of one that may fit) from the physical voltages, without building the problem
    (:func:`~piezocrawl._lean.lean_result`): its result, NOT_FITTED, or None (not the
    common case: the full path decides); ``misfit`` gets why not and the round.
    ``max_iter``: Newton's budget (0: :data:`LEAN_NEWTON_ITERATIONS`)."""
    return lean_result(lean, v_phys, allow_out_of_rating, topology,
                       max_iter=max_iter or LEAN_NEWTON_ITERATIONS, balance=BALANCE_TOLERANCE,
                       misfit=misfit, keep_round=misfit is not None)


def _answer(problem: Problem, initial, mesh_size, raise_on_failure, level: int) -> Equilibrium:
    """:func:`_solve`, a failure raised or warned about (``level``: the caller's frame)."""
    return _answered(_solve(problem, initial, mesh_size), raise_on_failure, level + 1)


def _answered(eq: Equilibrium, raise_on_failure, level: int) -> Equilibrium:
    """``eq``, raised (:class:`NoEquilibriumError`) or warned about if it failed."""
    if not eq.success:
        if raise_on_failure:
            raise NoEquilibriumError(eq.message)
        warnings.warn(eq.message, RuntimeWarning, stacklevel=level)
    return eq


def _solve(problem: Problem, initial, mesh_size) -> Equilibrium:
    """The rest without gravity, else the first warm start that fits, else the search."""
    if not (problem.clamp_left or problem.clamp_right):
        if problem.total_mass <= 0:
            raise NoEquilibriumError(
                "no equilibrium: the robot has no mass, so nothing holds it on the ground "
                "(give it mass or clamp an end)"
            )
        if problem.tab.g == 0:
            return _rest_result(problem)
    fitted = fitting(problem, initial)
    for topology in _warm_topologies(problem.clamp, fitted or ()):  # start_list's order
        eq = _warm_fit(problem, topology)
        if eq is not None:
            return eq
    starts = start_list(problem, fitted, mesh_size)
    eq = _search_twice(problem, starts)
    if eq.success or problem.tab.g != 0.0:
        return eq
    return _clarabel_search(problem, starts, eq)


def _clarabel_search(problem: Problem, starts: list[Start], failed: Equilibrium) -> Equilibrium:
    """A zero-gravity search that certified nothing, run again from Clarabel's full
    settings' QP proposals (``solve_qp(..., banded=False)``), the counters of both summed.
    Without gravity the first QP is the banded kernel's (:func:`~piezocrawl._qp.solve_qp`,
    2026-12-25), and where the strip lies on the ground carrying no force its answer
    and Clarabel's propose different reports of one shape; from one of them the search
    can cycle (tests/test_clamp.py's touch points either side of a junction)."""

    def propose(prob: Problem, start: Start) -> tuple[str, list[Feature]]:
        return _proposal(prob, start, banded=False)

    again = _search_starts(problem, starts, propose)
    # the message of the status reported, then why the first search failed
    return _summed(failed, again, "; searched again from Clarabel's QP proposals, after a "
                   "search from the banded kernel's: " + failed.message)


def _summed(first: Equilibrium, again: Equilibrium, failure_note: str) -> Equilibrium:
    """The result of a search run ``again`` after ``first`` failed, with the counters of
    both summed, ``failure_note`` after its message if it failed too: a copy of the fresh
    result with the counters changed (its lazy parts kept)."""
    fields = {**again.__dict__, "topologies_tried": first.topologies_tried + again.topologies_tried,
              "iterations": first.iterations + again.iterations}
    if not again.success:
        fields["message"] = again.message + failure_note
    return new_frozen(Equilibrium, **fields)


def _search_twice(problem: Problem, starts: list[Start]) -> Equilibrium:
    """:func:`_search_starts`, and where it certifies nothing, again without Newton's
    stall test (:func:`~piezocrawl._beam.without_stall`), the counters of both summed.
    A flagged limit case is a certified answer and is kept (searched again, stress
    #29019 took 49 + 49 topologies, 119 ms, to the same limit case). The stall
    test saves the iterations of Newtons that fail anyway, but the search goes on from
    the iterate it stopped at, another than the failure it saves would leave: stress
    #88317 of seed 0 failed so from every start. A search in which no Newton stalled
    (:data:`~piezocrawl._beam.STALLS`) would take the same path: it is not run again
    (tests/test_solver.py's forced failures search once). A second failure's message
    says the search ran twice. The second search takes the finest QP start first
    (:data:`SECOND_FINEST_FIRST`) and reuses the first's QP proposals
    (:func:`_remembered`, 2026-12-24)."""
    stalls = STALLS[0]
    propose = _remembered(problem)
    eq = _search_starts(problem, starts, propose)
    if eq.success or STALLS[0] == stalls:
        return eq
    if SECOND_FINEST_FIRST:
        warm = [s for s in starts if s.kind == StartKind.WARM]
        starts = warm + [s for s in starts if s.kind != StartKind.WARM][::-1]
    with without_stall():
        again = _search_starts(problem, starts, propose)
    return _summed(eq, again, "; searched again without Newton's stall test")


SECOND_FINEST_FIRST = True
"""The second search of :func:`_search_twice` takes the cold starts in reverse order,
the finest QP (h / 16) first, the coarse QP last (warm starts first, as before;
2026-12-24, issue #10). The first search has spent the coarse starts already, and the
finest QP's proposal is the closest: stress #88317 of seed 0 (clamped both ends, the
only solve of the 10^5 stress run searched twice) certified 44 + 58 topologies in
103 ms from the coarse QP, 44 + 4 in 48 ms from the finest (second solve timed,
alternating with 38a190c, two cores shared; with :func:`_remembered` alone 74 ms).
The same equilibrium bit for bit (heights on 4,001 points, contacts, clamp
reactions: tools29 shapes.py of both). Reversed, the order's finer-QP leg after a QP
start that spends its whole MAX_ROUNDS (``_search.FINER_ROUNDS``) goes to the next
coarser QP start instead. (Since 2026-12-24 #88317 certifies in its first search: its
finest QP's touch point is moved off a junction, ``_proposal._off_junctions``.)"""


LIMIT_FINEST_FIRST = True
"""The limit case's search (:func:`_search_starts`) takes the cold starts in reverse
order, the finest QP (h / 16) first (2026-12-25, issue #10), as the second search does
(:data:`SECOND_FINEST_FIRST`) and for the same reason: the limit is searched only after
the exact problem's coarse QP and its h / 4 leg spent :data:`LIMIT_PATIENCE`
topologies, and the finest proposal is the nearest. Stress #91477 of seed 0 (the 10^5
run's slowest, 38-53 ms) then certifies the limit in 1 topology instead of 55 (80 -> 26
in all, the same equilibrium bit for bit). Only solves that reach the limit case
change: of the 31 rows of that run past LIMIT_PATIENCE, 4 took fewer topologies (-54,
-15, -12, -1) and 5 more (+10, +7, +5, +2, +1), all with the same heights within
1.2e-16 m on 2,001 points; timed in pairs beside main, the 31 rows' total 0.68 and
0.90 x, their slowest 34 and 33 ms against 51 and 46."""


def _remembered(problem: Problem) -> Callable:
    """:func:`_proposal`, each QP start's proposal for ``problem`` made once and handed
    out again (a copy of its list) to the second search of :func:`_search_twice`: a
    QP's proposal reads neither Newton nor its stall test, so the second search's is
    the first's, bit for bit, and the QP at h / 16 costs 20-35 ms (stress #88317 and
    #29019 of seed 0, 2026-12-24). Other problems (the limit case's) and other starts
    are proposed afresh."""
    made: dict = {}

    def propose(prob: Problem, start: Start) -> tuple[str, list[Feature]]:
        if prob is not problem or start.kind != StartKind.QP:
            return _proposal(prob, start)
        if start not in made:
            made[start] = _proposal(prob, start)
        label, features = made[start]
        return label, list(features)

    return propose


def _warm_topologies(clamp: ClampSpec, starts):
    """The topologies of the warm ``starts`` (:func:`fitting`'s list) that
    :func:`start_list` makes warm starts, in its order (:func:`_first_topology_of`
    of each). Each is tried as it is before the search: in a gait (one Coulomb cycle,
    4 x 20) 5 of the 92 solves that keep the contact layout had a first start that
    did not fit, and in all five the search found the layout of a start."""
    for start in starts:
        topology = _first_topology_of(clamp, start)
        if topology:
            yield topology


def _first_topology_of(clamp: ClampSpec, first):
    """The topology of the first warm start as :func:`start_list` makes it a start: a
    predicted topology itself, an equilibrium's if it has one and the problem's clamp
    (else None: the first start is not warm). From an equilibrium alone 4 in 10 misfit
    on bench/warm_start.py's near starts and pay the lean try twice, but it is a
    compiled Newton now (~50 us against a full search's ~1 ms), and in a gait 31 of 44
    such starts fit (one Coulomb cycle, 4 x 20)."""
    if isinstance(first, list | tuple):
        return first
    if isinstance(first, Equilibrium) and first.clamp == clamp:
        return first.topology
    return None


LEAN_NEWTON_ITERATIONS = 12
"""Newton iterations the lean warm path allows before it gives the start to the full
search, which repeats them (Newton's iterates are the same up to there). Fits took 2-12
on the bench ramp and the paper gaits; misfits that end in two contacts merging, 21.
A lone warm start (an equilibrium alone, or a list of one) gets more instead (since
2026-12-24, ``_lean.LONE_NEWTON_ITERATIONS``, 24): no other start would follow it, so
where it misfits the search's first round reads its round (``lean_result``'s
``keep_round``) instead of solving those iterations again (bench/warm_start.py's near
starts over 600 sets: 51 of 138 layout changes ran past the 12, most then converging in
19-21); where it runs out, the QP's start follows (``_relayout.QP_AFTER_FAILURE``)."""


def _warm_fit(problem: Problem, topology) -> Equilibrium | None:
    """The certified result when the predicted ``topology`` (the first warm start) holds
    as it is: the search's first round (:func:`~piezocrawl._search.search`: the start
    as :func:`_proposal` gives it, normalised, Newton without the fallback, checked)
    without its bookkeeping. Else None: the full search runs."""
    tab, tol = problem.tab, problem.tol
    cl, cr = problem.clamp_left, problem.clamp_right
    # with_clamps without clamps is a copy of the list
    start = with_clamps(tab, tuple(topology), cl, cr) if cl or cr else list(topology)
    gap = tol.merge_gap
    features = start if is_normal(tab, start, gap) else normalize(tab, start, gap)
    try:  # Newton, the check and the certificate's numbers: one compiled call
        fitted = solve_certified(tab, features, problem.certify_data(), scale=tol.moment_scale,
                                 max_iter=LEAN_NEWTON_ITERATIONS, balance=BALANCE_TOLERANCE)
    except NUMERIC_FAILURES:
        return None
    if fitted is NOT_FITTED:
        return None
    if fitted is not None and not isinstance(fitted, Unchecked):
        template = lean_template(problem.result_fields())
        return certified_result(template, problem.voltages, problem.model_voltages, *fitted)
    try:  # else Newton and what the check reads off its solution, checked in Python
        features, iterations, *solved = fitted or solve_checked(
            tab, features, scale=tol.moment_scale, max_iter=LEAN_NEWTON_ITERATIONS
        )
    except NUMERIC_FAILURES:
        return None
    checked = check_solved(tab, features, *solved, tol)
    if checked.violations:
        return None
    eq = checked_result(problem, features, checked, 1, iterations, BALANCE_TOLERANCE)
    return eq if eq.success else None


def _rest_result(problem: Problem) -> Equilibrium:
    """Zero gravity, no clamp: the rest position in the limit of vanishing gravity."""
    com = centre_of_mass(problem.robot.table, problem.payloads, problem.total_mass)
    poly, pts = rest_position(problem.tab, com)
    topology = rest_features(problem.tab, pts)
    return rest_equilibrium(poly, topology, lowest_point(poly)[1], problem.result_fields())


def _proposal(problem: Problem, start: Start, banded: bool = True) -> tuple[str, list[Feature]]:
    """A start's topology and its label for the failure message (``banded``: as
    :func:`~piezocrawl._qp.solve_qp` takes it)."""
    tab, cl, cr = problem.tab, problem.clamp_left, problem.clamp_right
    if start.kind == StartKind.QP:
        qp = solve_qp(tab, cl, cr, start.mesh_size, banded=banded)
        # an inaccurate QP still proposes a topology: the exact search certifies or not
        label = start.kind if qp.solved else f"{start.kind} (Clarabel: {qp.status})"
        finer = finer_mesh(tab, start.mesh_size)  # its junction points moved off
        return label, topology_from_qp(tab, qp, cl, cr, problem.tol, finer)
    if start.kind == StartKind.REST:
        # where the free shape would rest: a good start when gravity is weak; when
        # clamped, the clamps alone (the free shape held at the clamped end)
        if cl or cr:
            clamps = [Feature(CLAMPED, x, x) for x, on in ((tab.x0, cl), (tab.x1, cr)) if on]
            return start.kind, clamps
        com = centre_of_mass(problem.robot.table, problem.payloads, problem.total_mass)
        return start.kind, rest_features(tab, rest_position(tab, com)[1])
    # a warm or given topology is a start only: the problem's clamps hold whatever it says
    return start.kind, with_clamps(tab, start.topology, cl, cr)


def _search_starts(problem: Problem, candidates: list[Start],
                   propose: Callable = _proposal) -> Equilibrium:
    """Search from each start until one is certified, no start begun past
    LIMIT_PATIENCE topologies. If that fails and the problem has junction bumps lower
    than BUMP_HEIGHT_LIMIT: the limit case without them, whose certified topology with
    the bumps cut back in starts the exact problem. Then the starts held back; only
    if all of these fail, the limit's own solution where it is faithful
    (:func:`_faithful_limit`, flagged). Else the failure result with the best status
    reached (balance < complementarity < no convergence); topologies tried and Newton
    iterations summed over every search. Warm starts share WARM_ROUNDS per problem
    (past them a cold start is cheaper), cold starts the topologies tried (a later one
    skips). ``propose``: :func:`_proposal` or :func:`_remembered`'s."""
    run = Run()

    def each(prob: Problem, starts: list[Start], budget, tag: str = ""):
        return search_each(prob, starts, run, budget, propose, search, _result, tag, MAX_ROUNDS)

    eq = each(problem, candidates, LIMIT_PATIENCE)
    held_back = run.pending
    # only now: the limit's look at every junction costs ~10 us, a warm solve ~300
    limit = None if eq is not None else limit_case(problem.tab, problem.tol.moment)
    approx = None
    if limit is not None:
        cold = [s for s in candidates if s.kind != StartKind.WARM]
        if LIMIT_FINEST_FIRST:
            cold = cold[::-1]
        limit_problem = dataclasses.replace(problem, tab=limit.tab)
        approx = each(limit_problem, cold, None, "limit case, ")
    if approx is not None:  # the exact problem from the limit's topology, bumps cut in
        start = Start(StartKind.WARM, tuple(limit.exact_start(list(approx.topology), problem.tol)))
        # a copy of the problem: its own WARM_ROUNDS (the run keeps budgets per problem
        # by id, and both copies stay bound here, so no id is reused within the run)
        fresh = dataclasses.replace(problem)
        eq = each(fresh, [start], None, "from the limit case, ")
    if eq is None and held_back:  # the exact search goes on where it paused
        eq = each(problem, held_back, None)
    if eq is None and approx is not None:
        eq = _faithful_limit(approx, limit, run.failures)
    if eq is not None:
        return eq
    tab = problem.tab
    return Equilibrium(
        contacts=(),
        clamp_reactions=(),
        pieces=(np.array([tab.x0, tab.x1]), np.zeros((1, 1)), np.zeros((1, 1))),
        success=False,
        message=f"{STATUS_MESSAGES[run.status]} (the solver could not certify an "
        f"equilibrium from any start: {'; '.join(run.failures)})",
        iterations=run.nit,
        status=run.status,
        topologies_tried=run.tried,
        certificate=run.best,
        **problem.result_fields(),
    )


def _faithful_limit(approx: Equilibrium, limit, failures: list[str]) -> Equilibrium | None:
    """The limit case's result (its ``limit`` field and message say so) where its flats
    cover every piece whose curvature the limit changed and every dropped junction's
    bump, so that only bumps of at most ``limit.bump_height`` separate it from the
    exact solution; else None, with the reason added to ``failures`` (a lifted piece
    bends with its changed curvature, a bump past a flat's edge lifts the strip
    differently: both far more than the height limit)."""
    flats = [(c.x_start, c.x_end) for c in approx.contacts if c.kind == FLAT]
    lifted, crowded = limit.lifted_pieces(flats), limit.crowded_junctions(flats)
    if lifted or crowded:
        where = ", ".join(f"{x * 1e3:.4g}" for x in crowded)
        failures.append(
            f"limit case certified but not faithful (pieces {list(lifted)} lifted, "
            f"bumps at x = [{where}] mm past a flat's edge)"
        )
        return None
    message = f"limit case, not the exact solution: {approx.message} ({limit.describe()})"
    return dataclasses.replace(approx, message=message, limit=limit)


def _result(problem: Problem, sol: ExactSolution, tried: int, nit: int) -> Equilibrium:
    """The result object of a checked exact solution, with its certificate (``tried``
    and ``nit``: the topologies and Newton iterations of the whole solve)."""
    return checked_result(problem, sol.features, sol.check, tried, nit, BALANCE_TOLERANCE)


def solve_many(robot: Robot, voltage_sets, *, model: bool = False, **kwargs) -> list[Equilibrium]:
    """Equilibria for many voltage sets, each warm-started from the one before.

    ``voltage_sets`` is an (n, n_actuators) array of physical voltages (or model
    voltages with ``model=True``); other keywords go to :func:`solve`. Failures are
    returned with ``success=False`` rather than raised (one at a time:
    :func:`iter_solutions`)."""
    return list(iter_solutions(robot, voltage_sets, model=model, **kwargs))


def iter_solutions(robot: Robot, voltage_sets, *, model: bool = False, **kwargs):
    """:func:`solve_many` as a generator: each equilibrium yielded once solved, not kept."""
    prev = older = None
    kwargs.setdefault("raise_on_failure", False)
    rows = np.atleast_2d(np.asarray(voltage_sets, dtype=float))
    if not len(rows):
        return
    fixed = {k: kwargs.pop(k) for k in ("masses", "clamp", "g") if k in kwargs}
    first = (None, rows[0]) if model else (rows[0], None)
    volts = (*first, kwargs.get("allow_out_of_rating", False))
    prepared = _prepared(robot, fixed.get("masses", ()), fixed.get("clamp"), fixed.get("g"), volts)
    # physical voltages converted all at once (the same bits, VoltageMap.convert_rows);
    # a row that is not the common case, or other keywords, take Prepared.solve
    plain = not model and set(kwargs) <= {"allow_out_of_rating", "mesh_size", "raise_on_failure"}
    batch = voltage_map(robot).convert_rows(rows, volts[2]) if plain else None
    # a ground other than the flat one is solved by its own search, which takes no start
    # (and a platform's touches cannot be extrapolated: Touch has no ``moved``)
    warm = kwargs.get("ground") is None
    for k, v in enumerate(rows):
        if batch is not None and batch[0][k]:
            initial, v_phys, first = warm_start(older, prev), v.copy(), []
            eq = _lean_try(prepared, v_phys, volts[2], initial, first)
            if eq is FAR:  # as _run: the cold solve
                initial = eq = None
            if eq is None or eq is NOT_FITTED:
                eq = _run_converted(prepared, batch[1][k], v_phys, batch[2][k].copy(),
                                    initial, kwargs.get("mesh_size"),
                                    kwargs["raise_on_failure"], 3, eq, first)
        else:
            key = {"model_voltages": v} if model else {"voltages": v}
            eq = prepared.solve(**key, initial=warm_start(older, prev) if warm else None,
                                **kwargs)
        yield eq
        older, prev = (prev, eq) if eq.success else (None, None)
