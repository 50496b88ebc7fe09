"""One gait step's voltage ramp: substeps, friction events, substep refinement.

Between two voltage states the voltages ramp linearly; at every substep the exact
equilibrium gives the shape and a friction rule (:mod:`piezocrawl.friction`) the
rigid shift. A substep in which the contact that stuck lets go is bisected until
that moment is placed well enough (:func:`run_step`); a step's ramp is refined until
its motion no longer changes by more than its share of the tolerance
(:func:`converged_step`); the cycles are run step after step, and a cycle that
starts as the one before it did is not run again but copied
(:func:`walk_cycles`). Used by :func:`piezocrawl.gait.simulate_gait`.

A run computes nothing twice: each equilibrium once per voltage set
(:attr:`Ramp.solved`: a finer ramp, a later cycle, a hold step and the return to the
rest state reuse it) and each friction increment once per step, pair of equilibria
and friction history (:meth:`Ramp.increment`). Only the run's own equilibria are
reused, so its numbers never depend on what ran before it.

Why this module is long: a step's ramp, its friction events, its refinement and the
cycles are one loop whose state (:class:`RampState`) passes from each to the next.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from tqdm.auto import tqdm

from ._motion import ContactTrack, StepMotion, advance_tracks, start_tracks, update_tracks
from .equilibrium import Equilibrium
from .friction import outermost_contact
from .friction_rules import FrictionIncrement, FrictionRule
from .robot import Robot
from .solver import Prepared, solve, warm_start

# a friction event (the sticking contact lets go) is located to within this fraction
# of a substep: it is what limits the accuracy of the motion, not the substeps
EVENT_BISECTIONS = 8


@dataclass
class RampState:
    """What one substep hands to the next: position, shape and friction history."""

    u: float
    """Rigid displacement of the strip's centre so far, m."""
    eq: Equilibrium
    older: Equilibrium | None
    """The equilibrium before ``eq`` (for the solver's warm start)."""
    held_at: float | tuple[float, ...] | None
    """Strip position(s) of the contact(s) that stick (:attr:`FrictionIncrement.held_at`)."""
    at_rest: bool


@dataclass
class StepRun:
    """One step ramped with a given number of substeps."""

    end: RampState
    motion: np.ndarray
    """centre, left tip, right tip, left foot, right foot (m)."""
    feet_at: tuple[float, float]
    substeps: int
    slides: bool = False
    ties: int = 0
    """Increments decided by the friction tie rule (:attr:`FrictionIncrement.tie`)."""
    start_eq: Equilibrium | None = None
    increments: list = field(default_factory=list)
    """The run's friction increments in order, each with its equilibrium: the contacts'
    slips are built from them (:meth:`slips`) only for the runs a step table shows (the
    first cycle's converged ramps), not at every substep of every run."""
    at_end: np.ndarray | None = None
    """Horizontal positions of the tips and feet in the end shape, m from its centre
    (what the trajectories record after the step: :meth:`Walk.record`)."""

    def slips(self, length: float) -> tuple[list[ContactTrack], tuple[float, float]]:
        """The contacts' tracks over the step and the sliding distances of the two
        outermost points (the feet), on a strip of ``length`` (m)."""
        tracks = start_tracks(self.start_eq)
        foot_slip = [0.0, 0.0]
        for inc, eq in self.increments:
            _record_slips(inc, eq, tracks, foot_slip, length)
        return tracks, (foot_slip[0], foot_slip[1])


@dataclass(frozen=True)
class Ramp:
    """What every step of a gait run shares."""

    robot: Robot
    rule: FrictionRule
    g_normal: float
    """The part of gravity normal to the ground, m/s^2."""
    masses: object
    event_tolerance: float
    """A friction event is located when it changes a step's motion by more than this
    (m, shared among the substeps)."""
    ground: object = None
    """What the strip stands on (:mod:`piezocrawl.ground`; None: the rigid flat ground),
    fixed in the robot's frame for the whole run (see :func:`solve_keywords`)."""
    solved: dict = field(default_factory=dict, compare=False, repr=False)
    """Every equilibrium of the run by its voltages (their bytes): the same voltages are
    the same problem (robot, masses and gravity are the run's), so a hold step (two
    equal states), the last step's end (the rest state the run starts from) or a state
    the gait passes twice is not solved again."""

    increments: dict = field(default_factory=dict, compare=False, repr=False)
    """Every friction increment of the run by its arguments (:meth:`increment`)."""

    @cached_property
    def prepared(self) -> Prepared:
        """The run's robot and loads checked and built once for all its solves
        (:class:`~piezocrawl.solver.Prepared`: ``solve`` bit for bit; the rest state's
        solve has already checked the masses)."""
        return Prepared(self.robot, masses=self.masses, g=self.g_normal)

    def known(self, eq: Equilibrium) -> None:
        """Let the run reuse ``eq`` (solved with this run's robot, masses and gravity)."""
        self.solved.setdefault(np.asarray(eq.voltages, dtype=float).tobytes(), eq)

    def increment(self, k: int, prev, eq, held_at, at_rest: bool) -> FrictionIncrement:
        """``rule.increment(k, prev, eq, held_at, at_rest)``, each one computed once a run.

        The gait's rules are pure functions of these arguments (the rule's own fields
        are fixed for the run), and a later cycle, or a finer ramp of the same step,
        asks again for the same increments (the four Coulomb paper gaits at the default
        tolerance, three cycles: 440-712 increments, 206-347 distinct). The equilibria
        are keyed by ``id``, which is safe while they live: the kept entry holds them,
        and a hit must be the same objects.
        """
        key = (k, id(prev), id(eq), held_at, at_rest)
        hit = self.increments.get(key)
        if hit is not None and hit[0] is prev and hit[1] is eq:
            return hit[2]
        inc = self.rule.increment(k, prev, eq, held_at, at_rest)
        self.increments[key] = (prev, eq, inc)
        return inc


def solve_keywords(ground) -> dict:
    """The ground keyword of a gait's solves: ``{"ground": ground}``, or nothing for the
    rigid flat ground (None), so that a gait on flat ground calls ``solve`` as before.

    The ground is fixed in the robot's frame for the whole run: a cycle moves the strip
    by under a millimetre (Fig. 20: 0.78 mm) against grounds whose features (the force
    rig's 9 cm platforms and their gaps) are centimetres, so where the strip lies on
    them is taken as where it starts.
    """
    return {} if ground is None else {"ground": ground}


# ============================================================================ ramp fractions
# A ramp fraction is an exact rational, the pair (numerator, denominator) in lowest
# terms (denominator > 0): a finer ramp's substeps and a coarser one's bisection points
# are then the same keys of a step's cache, whatever the substeps, and a fraction's
# voltages are those of its correctly rounded float (what ``float(Fraction)`` gives).
# Pairs of ints rather than ``Fraction``s: the gait asks for a few hundred a cycle, and
# a Fraction's hash, comparisons and arithmetic are Python-level (~1-3 us each).
def ratio(p: int, q: int) -> tuple[int, int]:
    """The ramp fraction ``p / q`` (``q > 0``), in lowest terms."""
    g = math.gcd(p, q)
    return (p // g, q // g)


def midpoint(lo: tuple[int, int], hi: tuple[int, int]) -> tuple[int, int]:
    """The ramp fraction halfway between ``lo`` and ``hi``."""
    return ratio(lo[0] * hi[1] + hi[0] * lo[1], 2 * lo[1] * hi[1])


def before(x: tuple[int, int], y: tuple[int, int]) -> bool:
    """Whether ramp fraction ``x`` is below ``y``."""
    return x[0] * y[1] < y[0] * x[1]


def equilibrium_at(ramp: Ramp, f: tuple[int, int], a, b, prev, older, cache) -> Equilibrium:
    """The equilibrium at ramp fraction ``f`` (:func:`ratio`) from ``a`` to ``b`` (cached
    by ``f``, and by its voltages in :attr:`Ramp.solved`).

    ``older`` may also be a list of starts, given to the solver as they are (the
    bisection's, :func:`bisection_starts`); else the warm start is
    :func:`~piezocrawl.solver.warm_start` of ``older`` and ``prev``.
    """
    eq = cache.get(f)
    if eq is None:
        v = a + (b - a) * (f[0] / f[1])  # int / int: correctly rounded, as float(Fraction)
        eq = ramp.solved.get(v.tobytes())
        if eq is None:
            eq = solve_state(ramp, v, _initial(ramp, older, prev))
            ramp.known(eq)
        cache[f] = eq
    return eq


def solve_state(ramp: Ramp, v: np.ndarray, initial) -> Equilibrium:
    """The equilibrium at voltages ``v`` (``solve`` with the run's robot, masses, gravity
    and ground): on flat ground through the run's :attr:`Ramp.prepared`, which spares
    every substep checking and building the loads again (~25 us of a ~250 us warm
    solve); on another ground by ``solve`` itself."""
    if ramp.ground is None:
        return ramp.prepared.solve(v, initial=initial, allow_out_of_rating=True)
    return solve(ramp.robot, v, masses=ramp.masses, g=ramp.g_normal, initial=initial,
                 allow_out_of_rating=True, **solve_keywords(ramp.ground))


def _initial(ramp: Ramp, older, prev):
    """The solve's warm starts; none on a ground (its solves start afresh)."""
    if ramp.ground is not None:
        return None
    return older if isinstance(older, list) else warm_start(older, prev)


def bisection_starts(lo: Equilibrium, hi: Equilibrium) -> list[Equilibrium]:
    """Warm starts for a bisection's midpoint between equilibria ``lo`` and ``hi``.

    With the same contact layout at both ends, ``lo``'s (the midpoint nearly always has
    it). Where the layouts differ, ``hi``'s first: a friction event is often the layout
    change itself, so the midpoint more often has the layout of the end where the
    contact has let go (the four Coulomb paper gaits, both presets, two cycles: 116
    midpoints had ``hi``'s layout, 52 ``lo``'s, 68 neither), and a warm start that does
    not fit costs the solver's warm rounds and then a cold start (~1.5 ms instead of
    ~0.4 ms).
    """
    same = [f.kind for f in lo.topology] == [f.kind for f in hi.topology]
    return [lo] if same else [hi, lo]


def _event_at(ramp, k, state, a, b, f0, f1, n, cache) -> tuple[tuple, Equilibrium, object]:
    """Where in ramp fractions ``(f0, f1]`` a friction event happens, its equilibrium and
    increment.

    The bracket is bisected until placing the event wrongly within it could cost no
    more than the event tolerance (the motion at stake scales with the bracket), or
    down to 1/2^EVENT_BISECTIONS of a substep.
    """
    eq = equilibrium_at(ramp, f1, a, b, state.eq, state.older, cache)
    inc = ramp.increment(k, state.eq, eq, state.held_at, state.at_rest)
    at_stake = abs(inc.shift - inc.kept_shift) if inc.lets_go else 0.0
    if not (at_stake > ramp.event_tolerance / n or inc.slides):
        return f1, eq, inc
    finest = n * 2**EVENT_BISECTIONS  # the finest bracket is 1 / finest
    lo_f, hi_f = f0, f1
    width_p, width_q = f1[0] * f0[1] - f0[0] * f1[1], f1[1] * f0[1]  # f1 - f0
    # the increments tried, by ramp fraction: the event's own is one of them (the rule
    # is a pure function of the two equilibria and the friction history, all fixed here)
    tried = {f1: inc}
    while True:
        # the bracket hi_f - lo_f = gap_p / gap_q, exactly; its share of the width
        # correctly rounded (int / int), as float((hi_f - lo_f) / width) of Fractions
        gap_p, gap_q = hi_f[0] * lo_f[1] - lo_f[0] * hi_f[1], hi_f[1] * lo_f[1]
        if not (gap_p * finest > gap_q and (
            inc.slides
            or at_stake * ((gap_p * width_q) / (gap_q * width_p)) > ramp.event_tolerance
        )):
            break
        mid = midpoint(lo_f, hi_f)
        trial = tried[mid] = ramp.increment(
            k,
            state.eq,
            equilibrium_at(
                ramp,
                mid,
                a,
                b,
                None,
                bisection_starts(cache.get(lo_f, state.eq), cache[hi_f]),
                cache,
            ),
            state.held_at,
            state.at_rest,
        )
        if trial.lets_go or trial.slides:
            hi_f = mid
        else:
            lo_f = mid
    f1 = lo_f if before(f0, lo_f) else hi_f
    return f1, cache[f1], tried[f1]


def run_step(ramp: Ramp, k: int, start: RampState, a, b, n: int, cache: dict) -> StepRun:
    """Ramp the voltages from ``a`` to ``b`` in ``n`` substeps from ``start``.

    A substep in which the sticking contact lets go is bisected (:func:`_event_at`).
    ``cache`` maps ramp fractions to equilibria, so refining reuses every solve.
    """
    state = start
    increments = []
    f0 = (0, 1)
    ties = 0
    for j in range(1, n + 1):
        target = ratio(j, n)
        while before(f0, target):
            f1, eq, inc = _event_at(ramp, k, state, a, b, f0, target, n, cache)
            if inc.slides:
                return StepRun(state, np.full(5, np.nan), (0.0, 0.0), n, True)
            ties += inc.tie
            increments.append((inc, eq))
            state = RampState(state.u + inc.shift, eq, state.eq, inc.held_at, False)
            f0 = f1
    prev, u = state.eq, state.u
    lo, hi = prev.x_range
    feet = (outermost_contact(prev, "left"), outermost_contact(prev, "right"))
    pts = np.array([lo, hi, *feet])
    at_end = prev.horizontal_position(pts)
    moved = (u + at_end) - (start.u + start.eq.horizontal_position(pts))
    motion = np.array([u - start.u, moved[0], moved[1], moved[2], moved[3]])
    return StepRun(state, motion, feet, n, ties=ties, start_eq=start.eq, increments=increments,
                   at_end=at_end)


def _record_slips(inc: FrictionIncrement, eq, tracks, foot_slip: list, length: float) -> None:
    """Add an increment's slips to the contacts' tracks and the two outermost points
    (from what the fused increment computed of them where it did:
    :attr:`FrictionIncrement.tracked`, the same floats)."""
    if inc.tracked is not None:
        pieces, left, right = inc.tracked
        advance_tracks(tracks, pieces, length)
        foot_slip[0] += abs(left)
        foot_slip[1] += abs(right)
        return
    slips = (inc.shift + inc.shape_slips).tolist()
    update_tracks(tracks, eq, slips, inc.points.owner.tolist(), length)
    # the outermost points (the first of equal positions, as numpy's argmin/argmax)
    s = inc.points.positions.tolist()
    foot_slip[0] += abs(slips[min(range(len(s)), key=s.__getitem__)])
    foot_slip[1] += abs(slips[max(range(len(s)), key=s.__getitem__)])


def converged_step(ramp, k, start, a, b, substeps, share, max_substeps, cache):
    """Refine a step's ramp until its motion changes by no more than ``share`` (the
    step's part of the tolerance) from half as many substeps.

    The first comparison is ``substeps`` against ``substeps // 2`` (the coarse run's
    equilibria are among the fine run's, so it costs no solves); then the substeps
    double. Returns the run and the last change (nan if ``share`` is None: no
    refinement, ``substeps`` as given). ``cache`` holds the step's equilibria by ramp
    fraction (the same in every cycle).
    """
    if share is None:
        return run_step(ramp, k, start, a, b, substeps, cache), math.nan
    n = max(substeps // 2, 1)
    run = run_step(ramp, k, start, a, b, n, cache)
    change = math.inf
    while n < max_substeps:
        n = substeps if n < substeps else 2 * n
        fine = run_step(ramp, k, start, a, b, n, cache)
        if run.slides and fine.slides:
            change = 0.0
        elif run.slides or fine.slides:
            change = math.inf
        else:
            change = float(np.max(np.abs(fine.motion - run.motion)))
        run = fine
        if change <= share:
            break
    return run, change


def same_start(x: RampState, y: RampState, length: float) -> bool:
    """Whether two cycle starts evolve alike: the shape is the gait's last state in
    both, so only the friction history can differ."""
    if x.at_rest != y.at_rest or (x.held_at is None) != (y.held_at is None):
        return False
    hx, hy = np.atleast_1d(x.held_at or 0.0), np.atleast_1d(y.held_at or 0.0)
    same = (hx == hy) | (np.abs(hx - hy) <= 1e-9 * length) if hx.size == hy.size else False
    return bool(np.all(same))


# ============================================================================ cycles
@dataclass
class Walk:
    """The cycles run so far: trajectories after every step, the first cycle's rows."""

    times: list[float] = field(default_factory=lambda: [0.0])
    centre: list[float] = field(default_factory=list)
    left_tip: list[float] = field(default_factory=list)
    right_tip: list[float] = field(default_factory=list)
    left_foot: list[float] = field(default_factory=list)
    right_foot: list[float] = field(default_factory=list)
    steps: list[StepMotion] = field(default_factory=list)
    equilibria: list[Equilibrium] = field(default_factory=list)
    cycle_errors: list[float] = field(default_factory=list)
    slides: bool = False
    tie_decisions: int = 0
    """The simulated cycles' :attr:`StepRun.ties`."""

    def record(self, st: RampState, feet: tuple[float, float], h=None) -> None:
        """Append the positions after a step: ``h`` are the tips' and feet's horizontal
        positions in ``st``'s shape if known (:attr:`StepRun.at_end`)."""
        if h is None:
            lo, hi = st.eq.x_range
            h = st.eq.horizontal_position(np.array([lo, hi, *feet]))
        self.left_tip.append(st.u + h[0])
        self.right_tip.append(st.u + h[1])
        self.left_foot.append(st.u + h[2])
        self.right_foot.append(st.u + h[3])
        self.centre.append(st.u)

    def repeat_last_cycle(self, n_steps: int, times: int, step_time: float) -> None:
        """Append ``times`` copies of the last cycle, each shifted by its motion."""
        for series in (self.centre, self.left_tip, self.right_tip, self.left_foot, self.right_foot):
            last = np.array(series[-n_steps - 1 :])
            for c in range(times):
                series.extend((last[1:] + (c + 1) * (last[-1] - last[0])).tolist())
        t_last = self.times[-1]
        self.times.extend((t_last + step_time * np.arange(1, n_steps * times + 1)).tolist())


def run_cycle(walk, ramp, gait, state, caches, refine, step_notes, step_time, bar, first):
    """One cycle from ``state``: returns the state it ends in and its substep error.

    ``refine`` is (substeps, share of the tolerance per step, max substeps); the
    first cycle's step rows go to ``walk.steps``. Sets ``walk.slides`` and stops when
    the robot slides down the incline.
    """
    substeps, share, max_substeps = refine
    still = 4 * ramp.event_tolerance
    cycle_error = 0.0
    for k in range(gait.n_steps):
        a, b = gait.states[k - 1], gait.states[k]
        run, change = converged_step(ramp, k, state, a, b, substeps, share, max_substeps, caches[k])
        if run.slides:
            walk.slides = True
            return state, cycle_error
        state = run.end
        cycle_error += change
        walk.tie_decisions += run.ties
        walk.times.append(walk.times[-1] + step_time)
        walk.record(state, run.feet_at, run.at_end)
        if first:
            tracks, foot_slip = run.slips(ramp.robot.total_length)
            walk.steps.append(
                StepMotion.from_run(
                    gait.labels[k],
                    run.motion,
                    run.feet_at,
                    foot_slip,
                    tracks,
                    run.substeps,
                    change,
                    step_notes[k],
                    still,
                )
            )
            walk.equilibria.append(state.eq)
        bar.update(1)
    return state, cycle_error


def walk_cycles(ramp, gait, rest, cycles, refine, step_notes, step_time, progress) -> Walk:
    """Run up to ``cycles`` cycles from ``rest``; a cycle that starts as the one before
    it did repeats it, so the rest are copies (see :func:`simulate_gait`)."""
    n = gait.n_steps
    walk = Walk()
    ramp.known(rest)  # the last step ends in the rest state's voltages
    state = RampState(0.0, rest, None, None, True)
    walk.record(state, (outermost_contact(rest, "left"), outermost_contact(rest, "right")))
    starts: list[RampState] = []
    caches: list[dict] = [{} for _ in range(n)]
    bar = tqdm(total=cycles * n, unit="step", desc=gait.name, disable=not progress, leave=False)
    try:
        for cyc in range(cycles):
            if starts and same_start(state, starts[-1], ramp.robot.total_length):
                break
            starts.append(state)
            state, error = run_cycle(
                walk, ramp, gait, state, caches, refine, step_notes, step_time, bar, cyc == 0
            )
            if walk.slides:
                break
            walk.cycle_errors.append(error)
        simulated = len(walk.cycle_errors)
        if not walk.slides and simulated < cycles:
            walk.repeat_last_cycle(n, cycles - simulated, step_time)
            bar.update(n * (cycles - simulated))
    finally:
        bar.close()
    return walk
