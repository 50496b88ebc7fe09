"""The general quasi-static contact solver (docs/model.md, section 4).

:func:`solve` finds the equilibrium of a robot on flat ground for any voltages,
payloads and clamps without assuming where it touches: it minimises

    E[y] = 1/2 int EI (y'' - kappa0)^2 dx + int q g y dx + sum m_k g y(x_k),  y >= 0.

A discretised QP (Hermite elements, Clarabel) proposes the contact topology;
the exact piecewise-quartic conditions of that topology are then solved by
Newton for the contact positions; complementarity (y >= 0, every contact force
>= 0) is checked on the exact solution and the topology corrected until it
holds. A converged, checked solution satisfies the optimality conditions of a
convex problem, so it is *the* minimiser.

With ``g=0`` and no clamp the result is the limit of vanishing gravity: the free
shape on the supporting line of its lower convex hull beneath the centre of mass,
all contact forces zero (status 4). With a clamp and ``g=0`` it is the free shape
held flat at the clamp, pressed onto the ground where it would pass below it (the
clamp then pulls and the ground pushes).

Where the work is done: inputs and tolerances in :mod:`piezocrawl._problem`, the
QP in :mod:`piezocrawl._qp` and its proposal in :mod:`piezocrawl._proposal`, the
search in :mod:`piezocrawl._search` (checks in :mod:`piezocrawl._topology`, repairs
in :mod:`piezocrawl._repair`), the exact kernel in :mod:`piezocrawl._beam`, the
zero-gravity rest in :mod:`piezocrawl._rest`; this module is the driver.

>>> from piezocrawl import load_robot, solve
>>> eq = solve(load_robot("paper"), [300, 300, 1000, 300, 300])
>>> [round(c.x_start * 1e3, 2) for c in eq.contacts]
[-141.92, 141.92]
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Iterable, Sequence

import numpy as np

from ._beam import CLAMPED, END_KINDS, FLAT, Feature
from ._limit import limit_case
from ._problem import Problem, Start, StartKind, setup
from ._proposal import topology_from_qp
from ._qp import solve_qp
from ._rest import centre_of_mass, rest_features, rest_position
from ._search import LIMIT_PATIENCE, MAX_ROUNDS, ExactSolution, Run, search, search_each
from ._topology import lowest_point, with_clamps
from .equilibrium import (
    BALANCE_TOLERANCE,
    CONTACT_KINDS,
    STATUS_MESSAGES,
    Certificate,
    ClampReaction,
    ClampSpec,
    Contact,
    Equilibrium,
    SolveStatus,
    balance_sums,
    ground_contacts,
    point_forces,
)
from .errors import NoEquilibriumError
from .robot import Robot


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
) -> Equilibrium:
    """Quasi-static equilibrium of ``robot`` on flat ground.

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

    Examples
    --------
    >>> from piezocrawl import load_robot, solve
    >>> eq = solve(load_robot("paper"), [300, 300, 1000, 300, 300], g=0)
    >>> round(eq.contacts[1].x_start * 1e3, 2)
    148.04
    """
    problem = setup(robot, voltages, model_voltages, masses, clamp, g, allow_out_of_rating)
    eq = _solve(problem, initial, mesh_size)
    if not eq.success:
        if raise_on_failure:
            raise NoEquilibriumError(eq.message)
        warnings.warn(eq.message, RuntimeWarning, stacklevel=2)  # the caller's line
    return eq


def _solve(problem: Problem, initial, mesh_size) -> Equilibrium:
    """The rest position without gravity, else the search from every start."""
    if not (problem.clamp_left or problem.clamp_right):
        if problem.total_mass <= 0:
            raise NoEquilibriumError(
                "no equilibrium: the robot has no mass, so nothing holds it on the ground "
                "(give it mass or clamp an end)"
            )
        if problem.tab.g == 0:
            return _rest_result(problem)
    return _search_starts(problem, _starts(problem, _fitting(problem, initial), mesh_size))


WARM_FIT_FRACTION = 0.25
"""A warm start from an equilibrium whose voltages differ from the new ones by more
than this fraction of an actuator's rated span (any actuator) is not tried: it costs
more than it saves (bench/warm_start.py, unrelated solutions: warm / cold median 1.32
without the bound, 1.02 / 1.02 / 1.01 with 0.5 / 0.35 / 0.25, p90 1.5 / 1.09 / 1.03).
A gait substep moves a voltage by at most a sixth of a step, under a sixth of a rating."""


def _fitting(problem: Problem, initial):
    """The warm starts in ``initial`` that may fit (:data:`WARM_FIT_FRACTION`): an
    equilibrium of the same robot whose voltages are near, and the predicted
    topologies (extrapolations) unless every equilibrium given is far."""
    if initial is None:
        return None
    starts = initial if isinstance(initial, list | tuple) else [initial]
    eqs = [s for s in starts if isinstance(s, Equilibrium)]
    far = {id(s) for s in eqs if _voltage_distance(problem, s) > WARM_FIT_FRACTION}
    if eqs and len(far) == len(eqs):
        return []  # a prediction made from far equilibria is no better than they are
    return [s for s in starts if id(s) not in far]


def _voltage_distance(problem: Problem, eq: Equilibrium) -> float:
    """Largest voltage change from ``eq`` to ``problem``, as a fraction of each
    actuator's rated span (0 when not comparable: another robot's equilibrium or
    other loads, which the voltages do not measure)."""
    same = eq.robot is problem.robot and eq.g == problem.g and eq.payloads == problem.payloads
    if not same or len(eq.voltages) != len(problem.voltages):
        return 0.0
    lo, hi = problem.robot.voltage_ratings  # cached on the (frozen) robot
    # plain floats: numpy's max with an initial value was ~8 us of a warm-started solve
    old, spans = np.asarray(eq.voltages, dtype=float).tolist(), (hi - lo).tolist()
    steps = zip(problem.voltages.tolist(), old, spans, strict=True)
    return max((abs(v - u) / s for v, u, s in steps), default=0.0)


def _rest_result(problem: Problem) -> Equilibrium:
    """Zero gravity, no clamp: the rest position in the limit of vanishing gravity."""
    tab = problem.tab
    com = centre_of_mass(problem.robot.table, problem.payloads, problem.total_mass)
    poly, pts = rest_position(tab, com)
    topology = rest_features(tab, pts)
    contacts = tuple(Contact(CONTACT_KINDS[f.kind], f.a, f.b, 0.0) for f in topology)
    # nothing weighs anything, so no moment anywhere: M = 0 on the shape's pieces
    pieces = (poly.x, poly.c, np.zeros((1, poly.c.shape[1])))
    # nothing weighs anything: every force and both balance sums are zero
    certificate = Certificate(0.0, 0.0, lowest_point(poly)[1], 0.0)
    return Equilibrium(
        contacts=contacts,
        clamp_reactions=(),
        pieces=pieces,
        success=True,
        message=STATUS_MESSAGES[SolveStatus.REST_WITHOUT_GRAVITY],
        topology=tuple(topology),
        status=SolveStatus.REST_WITHOUT_GRAVITY,
        certificate=certificate,
        **problem.result_fields(),
    )


def _starts(problem: Problem, initial, mesh_size: float | None) -> list[Start]:
    """The starts of the search, in order: warm starts, then the QP's."""
    candidates = []
    starts = initial if isinstance(initial, list | tuple) else [initial]
    for start in starts:
        if isinstance(start, Equilibrium):
            if start.topology and start.clamp == problem.clamp:
                candidates.append(Start(StartKind.WARM, tuple(start.topology)))
        elif start:  # a contact topology (a list of features), e.g. an extrapolation
            candidates.append(Start(StartKind.WARM, tuple(start)))
    return [*candidates, *_cold_starts(mesh_size or problem.tol.length / 50)]


_COLD_STARTS: dict[float, tuple[Start, ...]] = {}


def _cold_starts(h: float) -> tuple[Start, ...]:
    """The QP and rest starts for QP element size ``h`` (kept: a Start is frozen, and
    building four per solve was a few percent of a warm-started one)."""
    hit = _COLD_STARTS.get(h)
    if hit is None:
        if len(_COLD_STARTS) >= 64:
            _COLD_STARTS.clear()
        # a coarse QP (1 cm elements on the paper robot) nearly always gets the
        # topology close enough for the repair loop; finer meshes are the fallbacks
        qp = [Start(StartKind.QP, mesh_size=h / d) for d in (1, 4, 16)]
        hit = _COLD_STARTS[h] = (qp[0], Start(StartKind.REST), qp[1], qp[2])
    return hit


def _proposal(problem: Problem, start: Start) -> tuple[str, list[Feature]]:
    """A start's topology and its label for the failure message."""
    tab, cl, cr = problem.tab, problem.clamp_left, problem.clamp_right
    if start.kind == StartKind.QP:
        qp = solve_qp(tab, cl, cr, start.mesh_size)
        # an inaccurate QP still proposes a topology: the exact search certifies or not
        label = start.kind if qp.solved else f"{start.kind} (Clarabel: {qp.status})"
        return label, topology_from_qp(tab, qp, cl, cr, problem.tol)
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


def _search_starts(problem: Problem, candidates: list[Start]) -> Equilibrium:
    """Search from each start until one is certified, no start begun past
    LIMIT_PATIENCE topologies; if that fails and the problem has junction bumps lower
    than BUMP_HEIGHT_LIMIT, the limit case without them (its message says so); then
    the starts held back. Else the failure result with the best status reached
    (balance < complementarity < no convergence); topologies tried and Newton
    iterations summed over every search. Warm starts share WARM_ROUNDS (past them a
    cold start is cheaper), cold starts the topologies tried (a later one skips)."""
    run = Run()

    def each(prob: Problem, starts: list[Start], budget, tag: str = ""):
        return search_each(prob, starts, run, budget, _proposal, search, _result, tag, MAX_ROUNDS)

    eq = each(problem, candidates, LIMIT_PATIENCE)
    held_back = run.pending
    # only now: the limit's look at every junction costs ~10 us, a warm solve ~300
    limit = None if eq is not None else limit_case(problem.tab, problem.tol.moment)
    if limit is not None:
        cold = [s for s in candidates if s.kind != StartKind.WARM]
        eq = each(dataclasses.replace(problem, tab=limit.tab), cold, None, "limit case, ")
        if eq is not None:
            return dataclasses.replace(eq, message=f"{eq.message} ({limit.describe()})")
    if eq is None and held_back:  # the exact search goes on where it paused
        eq = each(problem, held_back, None)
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


def _balance_error(cert: Certificate) -> float:
    return max(cert.force_balance_error, cert.moment_balance_error)


def _result(problem: Problem, sol: ExactSolution, tried: int, nit: int) -> Equilibrium:
    """The result object of a checked exact solution, with its certificate (``tried``
    and ``nit``: the topologies and Newton iterations of the whole solve)."""
    tab = problem.tab
    forces, clamps = sol.check.kernel_forces  # of these features and spans
    robot = problem.robot
    contacts = ground_contacts(tab, robot.table, sol.features, forces, robot.width)
    reactions = tuple(
        ClampReaction(
            "left" if c.left else "right",
            float(c.force),
            float(c.couple),
            float(c.bending_moment),
            float(c.position),
        )
        for c in clamps
    )
    g, payloads = problem.g, problem.payloads
    x_range = (float(sol.check.pieces[0][0]), float(sol.check.pieces[0][-1]))
    ground = point_forces(contacts, payloads, reactions, g, x_range)
    sums = balance_sums(robot.table, g, payloads, contacts, reactions, ground, x_range)
    f_err, m_err = sums.errors()
    certificate = Certificate(f_err, m_err, sol.check.min_height, sol.check.min_point_force)
    certified = _balance_error(certificate) <= BALANCE_TOLERANCE
    return Equilibrium(
        contacts=contacts,
        clamp_reactions=reactions,
        pieces=sol.check.pieces,
        success=certified,
        message=STATUS_MESSAGES[SolveStatus.CERTIFIED if certified else SolveStatus.BALANCE],
        iterations=nit,
        topology=tuple(sol.features),
        status=SolveStatus.CERTIFIED if certified else SolveStatus.BALANCE,
        topologies_tried=tried,
        certificate=certificate,
        **problem.result_fields(),
    )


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
    for v in np.atleast_2d(np.asarray(voltage_sets, dtype=float)):
        key = {"model_voltages": v} if model else {"voltages": v}
        eq = solve(robot, **key, initial=warm_start(older, prev), **kwargs)
        yield eq
        older, prev = (prev, eq) if eq.success else (None, None)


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
    return [t for t in (_extrapolate(older, prev), prev) if t is not None]


def _extrapolate(older: Equilibrium | None, prev: Equilibrium):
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
