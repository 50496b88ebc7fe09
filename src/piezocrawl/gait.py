"""Gaits and quasi-static inchworm motion (paper Sec. V; docs/model.md, section 6).

A gait is a cyclic sequence of voltage states. Between two states the voltages
are ramped through substeps; at each substep the exact equilibrium gives the
shape and the contact forces, and a friction rule (:mod:`piezocrawl.friction`)
gives the rigid shift of the strip on top of its shape change:

- ``mode="coulomb"``: Coulomb stick-slip on the exact contact forces (static and
  kinetic coefficients, per segment or as a function of the position along the
  strip, and an incline). The moment the sticking contact lets go is located by
  bisection within its substep.
- ``mode="ideal"``: the paper's rule. The side whose end actuator is raised in the
  step's target state holds the material point of its outermost *ground contact*
  (the raised tip is in the air); with neither or both ends raised the two feet
  move symmetrically.

Every step's ramp is refined (substeps doubled) until the step's motion changes by
less than its share of a stated tolerance on the motion per cycle. The step table
(:class:`StepMotion`) gives the displacement of the tips (the strip's ends), the
feet (material points at the outermost contact on each side), the centre, the slip
of every contact, and the side that holds, derived from which foot did not slip.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from tqdm.auto import tqdm

from .energy import supply_energy_per_cycle
from .equilibrium import Equilibrium
from .errors import ConfigError
from .friction import (
    FrictionSpec,
    check_friction,
    contact_samples,
    coulomb_shift,  # noqa: F401  (re-exported: it lived here)
    friction_at,
    outermost_contact,
    stick_slip_shift,
)
from .gait_file import Gait, GaitSpec, GaitStep, load_gait, paper_gait
from .motion import ContactSlip, GaitResult, StepMotion
from .robot import Robot
from .solver import solve, warm_start
from .vibration import natural_frequencies

# the gait files and the result types live in their own modules; these names stay
# importable from here, where they were
__all__ = [
    "ContactSlip",
    "Gait",
    "GaitResult",
    "GaitSpec",
    "GaitStep",
    "StepMotion",
    "load_gait",
    "paper_gait",
    "simulate_gait",
]


def _end_raised(robot: Robot, state: np.ndarray) -> tuple[bool, bool]:
    # per segment, not per piece: an end actuator's inactive margin does not curl
    kappa = robot.segment_natural_curvature(state, allow_out_of_rating=True)
    return bool(kappa[0] > 0), bool(kappa[-1] > 0)


def _passive_ends(robot: Robot) -> list[str]:
    seg = set(int(k) for k in robot.table.actuator_segments)
    return [side for side, k in (("left", 0), ("right", len(robot.segments) - 1)) if k not in seg]


# the default ramp: substeps per step to start from, and the most refinement allowed
DEFAULT_SUBSTEPS = 12
MAX_SUBSTEPS = 768
DEFAULT_TOLERANCE = 0.5e-6
# a contact is the same one in the next substep if it moved along the strip by less
# than this fraction of the strip's length (contacts are >~ 10 cm apart)
_MATCH_FRACTION = 0.05
# a foot holds if it slid less than this fraction of the step's largest slip
_HOLD_FRACTION = 0.05
# pieces a flat contact region is sampled in for friction
_PER_FLAT = 8


@dataclass
class _State:
    """What one substep hands to the next: position, shape and friction history."""

    u: float
    eq: Equilibrium
    older: Equilibrium | None
    held_at: float | None
    at_rest: bool


@dataclass
class _StepRun:
    end: _State
    motion: np.ndarray
    """centre, left tip, right tip, left foot, right foot (m)."""
    feet_at: tuple[float, float]
    foot_slip: tuple[float, float]
    tracks: list
    substeps: int
    slides: bool = False


@dataclass(frozen=True)
class _Context:
    robot: Robot
    mode: str
    mu: FrictionSpec
    mu_static: FrictionSpec
    push: float
    g_normal: float
    masses: object
    raised: tuple[tuple[bool, bool], ...]
    passive: tuple[str, ...]
    event_tolerance: float
    """A friction event is located when it changes a step's motion by more than this
    (m, shared among the substeps)."""


def _samples(eq: Equilibrium):
    """Contact samples, the index of each one's contact in ``eq.contacts``, and which
    samples lie inside a flat region (not at its edges)."""
    s, n = contact_samples(eq, per_flat=_PER_FLAT)
    owner, inner = [], []
    for k, c in enumerate(eq.contacts):
        flat = c.kind == "flat"  # contact_samples: the inner pieces, then the 2 edges
        owner += [k] * (_PER_FLAT + 2 if flat else 1)
        inner += [True] * _PER_FLAT + [False] * 2 if flat else [True]
    return s, n, np.array(owner, dtype=int), np.array(inner, dtype=bool)


def _ideal_shift(ctx: _Context, k: int, prev: Equilibrium, eq: Equilibrium) -> float:
    """The paper's rule: the raised side's outermost ground contact holds.

    With neither or both ends raised (or an end the rule cannot judge) the two feet
    move symmetrically.
    """
    raised_l, raised_r = ctx.raised[k]
    sides = []
    if raised_l != raised_r and not ctx.passive:
        sides = ["left" if raised_l else "right"]
    else:
        sides = ["left", "right"]
    s = np.array([outermost_contact(eq, side) for side in sides])
    d = eq.horizontal_position(s) - prev.horizontal_position(s)
    return -float(np.mean(d))


def _held_index(s, owner, inner, held_at, length) -> int | None:
    """The sample standing for the contact that stuck before, if it still touches.

    A flat region's inner samples stand for it: they lie on the ground before and
    after, so they share one displacement; an edge may just have touched down.
    """
    if held_at is None or s.size == 0:
        return None
    i = int(np.argmin(np.abs(s - held_at)))
    if abs(s[i] - held_at) > _MATCH_FRACTION * length:
        return None  # that contact lifted off
    same = (owner == owner[i]) & inner
    return int(np.argmin(np.where(same, np.abs(s - held_at), np.inf)))


def _update_tracks(tracks, eq, slip, owner, length):
    """Add one substep's slip of every contact to the contact it continues."""
    alive = [t for t in tracks if not t["lifted"]]
    pieces = []
    for k, c in enumerate(eq.contacts):
        v = slip[owner == k]
        pieces.append((0.5 * (c.x_start + c.x_end), float(v[np.argmax(np.abs(v))])))
    pairs = sorted(
        (abs(p[0] - t["s"]), i, j) for i, p in enumerate(pieces) for j, t in enumerate(alive)
    )
    used_p, used_t = set(), set()
    for dist, i, j in pairs:
        if dist > _MATCH_FRACTION * length or i in used_p or j in used_t:
            continue
        used_p.add(i)
        used_t.add(j)
        t = alive[j]
        t["s"], t["net"], t["path"] = (
            pieces[i][0],
            t["net"] + pieces[i][1],
            t["path"] + abs(pieces[i][1]),
        )
    for j, t in enumerate(alive):
        if j not in used_t:
            t["lifted"] = True
    for i, (pos, v) in enumerate(pieces):
        if i not in used_p:
            tracks.append({"s": pos, "net": v, "path": abs(v), "lifted": False})


def _equilibrium_at(ctx: _Context, f: Fraction, a, b, prev, older, cache) -> Equilibrium:
    eq = cache.get(f)
    if eq is None:
        eq = solve(
            ctx.robot,
            a + (b - a) * float(f),
            masses=ctx.masses,
            g=ctx.g_normal,
            initial=warm_start(older, prev),
            allow_out_of_rating=True,
        )
        cache[f] = eq
    return eq


def _increment(ctx: _Context, k: int, state: _State, eq: Equilibrium):
    """One quasi-static increment from ``state`` to the shape ``eq``.

    Returns the shift, the contact samples' slips and owners, the new friction
    history, and whether a friction event happened (the group that stuck lets go or
    lifts off), which the caller locates by bisection.
    """
    prev = state.eq
    s, N, owner, inner = _samples(eq)
    d = eq.horizontal_position(s) - prev.horizontal_position(s)
    if ctx.mode == "ideal":
        du = _ideal_shift(ctx, k, prev, eq)
        return du, d, owner, s, None, False, False, du
    held = _held_index(s, owner, inner, state.held_at, ctx.robot.total_length)
    r = stick_slip_shift(
        d,
        N,
        friction_at(ctx.mu, ctx.robot, s, "mu"),
        friction_at(ctx.mu_static, ctx.robot, s, "mu_static"),
        ctx.push,
        held=held,
        at_rest=state.at_rest,
    )
    held_at = None
    if r.held is not None:
        # remember an inner sample of the contact that sticks (see _held_index)
        same = (owner == owner[r.held]) & inner & r.sticking
        held_at = float(s[int(np.argmax(same))] if np.any(same) else s[r.held])
    moved_on = held is None or r.held is None or owner[r.held] != owner[held]
    event = state.held_at is not None and not r.kept and moved_on
    kept_shift = -float(d[held]) if held is not None else r.shift
    return r.shift, d, owner, s, held_at, event, not math.isfinite(r.shift), kept_shift


# a friction event (the sticking contact lets go) is located to within this fraction
# of a substep: it is what limits the accuracy of the motion, not the substeps
_EVENT_BISECTIONS = 8


def _run_step(ctx: _Context, k: int, start: _State, a, b, n: int, cache: dict) -> _StepRun:
    """Ramp the voltages from ``a`` to ``b`` in ``n`` substeps from ``start``.

    A substep in which the sticking contact lets go is bisected until the moment it
    does is known to 1/2^_EVENT_BISECTIONS of a substep. ``cache`` maps ramp
    fractions to equilibria, so refining reuses every solve.
    """
    length = ctx.robot.total_length
    state = start
    tracks = [
        {"s": 0.5 * (c.x_start + c.x_end), "net": 0.0, "path": 0.0, "lifted": False}
        for c in start.eq.contacts
    ]
    foot_slip = [0.0, 0.0]
    f0 = Fraction(0)
    finest = Fraction(1, n * 2**_EVENT_BISECTIONS)
    for j in range(1, n + 1):
        target = Fraction(j, n)
        while f0 < target:
            f1 = target
            eq = _equilibrium_at(ctx, f1, a, b, state.eq, state.older, cache)
            out = _increment(ctx, k, state, eq)
            at_stake = abs(out[0] - out[7]) if out[5] else 0.0
            if at_stake > ctx.event_tolerance / n or out[6]:
                # the contact that stuck lets go (or the robot slides) in (f0, f1]:
                # bisect for the moment until placing it wrongly within the bracket
                # could cost no more than the event tolerance (the motion at stake
                # scales with the bracket)
                lo_f, hi_f = f0, f1
                width = f1 - f0
                precise = ctx.event_tolerance
                while hi_f - lo_f > finest and (
                    out[6] or at_stake * float((hi_f - lo_f) / width) > precise
                ):
                    mid = lo_f + (hi_f - lo_f) / 2
                    trial = _increment(
                        ctx, k, state, _equilibrium_at(ctx, mid, a, b, state.eq, None, cache)
                    )
                    if trial[5] or trial[6]:
                        hi_f = mid
                    else:
                        lo_f = mid
                f1 = lo_f if lo_f > f0 else hi_f
                eq = _equilibrium_at(ctx, f1, a, b, state.eq, state.older, cache)
                out = _increment(ctx, k, state, eq)
            du, d, owner, s, held_at, event, slides, _ = out
            if slides:
                return _StepRun(state, np.full(5, np.nan), (0.0, 0.0), (0.0, 0.0), [], n, True)
            slip = du + d
            _update_tracks(tracks, eq, slip, owner, length)
            foot_slip[0] += abs(float(slip[np.argmin(s)]))
            foot_slip[1] += abs(float(slip[np.argmax(s)]))
            state = _State(state.u + du, eq, state.eq, held_at, False)
            f0 = f1
    prev, u = state.eq, state.u
    lo, hi = prev.x_range
    feet = (outermost_contact(prev, "left"), outermost_contact(prev, "right"))
    pts = np.array([lo, hi, *feet])
    moved = (u + prev.horizontal_position(pts)) - (start.u + start.eq.horizontal_position(pts))
    motion = np.array([u - start.u, moved[0], moved[1], moved[2], moved[3]])
    return _StepRun(state, motion, feet, tuple(foot_slip), tracks, n)


def _converged_step(ctx, k, start, a, b, substeps, share, max_substeps, cache):
    """Refine a step's ramp until its motion changes by no more than ``share`` (the
    step's part of the tolerance) from half as many substeps.

    The first comparison is ``substeps`` against ``substeps // 2`` (the coarse run's
    equilibria are among the fine run's, so it costs no solves); then the substeps
    double. Returns the run and the last change (nan if ``share`` is None: no
    refinement, ``substeps`` as given). ``cache`` holds the step's equilibria by ramp
    fraction (the same in every cycle).
    """
    if share is None:
        return _run_step(ctx, k, start, a, b, substeps, cache), math.nan
    n = max(substeps // 2, 1)
    run = _run_step(ctx, k, start, a, b, n, cache)
    change = math.inf
    while n < max_substeps:
        n = substeps if n < substeps else 2 * n
        fine = _run_step(ctx, k, start, a, b, n, cache)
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


def _anchor(run: _StepRun, still: float) -> tuple[str, float | None, float]:
    """The side whose foot did not slip, the largest slip on that side, the largest slip.

    A foot holds if it slid less than ``still`` (m) or than a small fraction of the
    other foot's slip; a foot that rolls on or off the ground does not slip.
    """
    paths = [t["path"] for t in run.tracks]
    largest = max(paths, default=0.0)
    left, right = run.foot_slip
    bound = max(still, _HOLD_FRACTION * max(left, right))
    hold_l, hold_r = left <= bound, right <= bound
    name = "both" if hold_l and hold_r else "left" if hold_l else "right" if hold_r else "none"
    if name in ("left", "right"):
        side = [t["path"] for t in run.tracks if (t["s"] < 0) == (name == "left")]
        return name, max(side, default=0.0), largest
    return name, (largest if name == "both" else None), largest


def _step_motion(label: str, run: _StepRun, change: float, note: str, still: float) -> StepMotion:
    anchor, anchor_slip, largest = _anchor(run, still)
    centre, lt, rt, lf, rf = (float(v) for v in run.motion)
    slips = tuple(
        ContactSlip(
            position=float(t["s"]),
            side="left" if t["s"] < 0 else "right",
            slip=float(t["net"]),
            path=float(t["path"]),
            lifted=bool(t["lifted"]),
        )
        for t in sorted(run.tracks, key=lambda t: t["s"])
    )
    return StepMotion(
        label=label,
        left_tip=lt,
        centre=centre,
        right_tip=rt,
        left_foot=lf,
        right_foot=rf,
        left_foot_position=float(run.feet_at[0]),
        right_foot_position=float(run.feet_at[1]),
        left_foot_slip=float(run.foot_slip[0]),
        right_foot_slip=float(run.foot_slip[1]),
        contact_slips=slips,
        anchor=anchor,
        anchor_slip=anchor_slip,
        max_slip=float(largest),
        substeps=run.substeps,
        substep_change=float(change),
        note=note,
    )


def _same_start(x: _State, y: _State, length: float) -> bool:
    """Whether two cycle starts evolve alike: the shape is the gait's last state in
    both, so only the friction history can differ."""
    if x.at_rest != y.at_rest or (x.held_at is None) != (y.held_at is None):
        return False
    return x.held_at is None or abs(x.held_at - y.held_at) <= 1e-9 * length


def simulate_gait(
    robot: Robot,
    gait: Gait,
    *,
    cycles: int = 1,
    mode: str = "coulomb",
    mu: FrictionSpec = 0.3,
    mu_static: FrictionSpec | None = None,
    incline_deg: float = 0.0,
    step_time: float | None = None,
    substeps: int = DEFAULT_SUBSTEPS,
    tolerance: float | None = DEFAULT_TOLERANCE,
    max_substeps: int = MAX_SUBSTEPS,
    masses=(),
    allow_out_of_rating: bool = False,
    capacitances: Sequence[float] | None = None,
    progress: bool = False,
) -> GaitResult:
    """Run ``cycles`` of ``gait`` quasi-statically. See the module docstring.

    Parameters
    ----------
    mode
        ``"coulomb"``: stick-slip friction on the exact contact forces
        (:mod:`piezocrawl.friction`); ``"ideal"``: the paper's anchoring (the raised
        side's outermost ground contact holds).
    mu, mu_static
        Kinetic and static friction coefficients (> 0, ``mu_static >= mu``; None: the
        kinetic one): numbers, one value per segment, or callables of the position
        along the strip.
    incline_deg
        Ground slope; > 0 means +x points uphill.
    substeps
        Voltage-ramp substeps per step: the first refinement compares them with half
        as many (with ``tolerance=None``, exactly these).
    tolerance
        Bound on the substep error of the motion per cycle, m: every step's ramp is
        refined (substeps doubled, up to ``max_substeps``) until the step's motion
        changes by at most ``tolerance / n_steps``. None: ``substeps`` as given.
    progress
        Show a progress bar (stderr) over the steps simulated.

    Notes
    -----
    A cycle whose start has the same shape (the gait's last state) and the same
    friction state (the same contact sticking, or none) as the previous cycle's start
    repeats that cycle exactly, since friction coefficients move with the strip and
    the incline is uniform: it is not simulated again but reused, shifted by one
    cycle's motion. In ideal mode every cycle repeats the first; in Coulomb mode the
    first cycle starts at rest and the second usually repeats from then on.
    """
    if mode not in ("coulomb", "ideal"):
        raise ConfigError(f"mode: allowed 'coulomb' or 'ideal', got {mode!r}")
    if not (isinstance(cycles, int) and cycles >= 1):
        raise ConfigError(f"cycles: allowed a whole number >= 1, got {cycles!r}")
    if not (math.isfinite(incline_deg) and -90 < incline_deg < 90):
        raise ConfigError(f"incline_deg: allowed -90 < angle < 90, got {incline_deg}")
    if not (isinstance(substeps, int) and substeps >= 1):
        raise ConfigError(f"substeps: allowed a whole number >= 1, got {substeps!r}")
    if not (isinstance(max_substeps, int) and max_substeps >= substeps):
        raise ConfigError(
            f"max_substeps: allowed a whole number >= substeps ({substeps}), got {max_substeps!r}"
        )
    if tolerance is not None and not (math.isfinite(tolerance) and tolerance > 0):
        raise ConfigError(f"tolerance: allowed > 0 m per cycle or None, got {tolerance}")
    if step_time is None:
        step_time = robot.drive.step_time if robot.drive is not None else 5.0
    if not (math.isfinite(step_time) and step_time > 0):
        raise ConfigError(f"step_time: allowed > 0 s, got {step_time}")
    if not allow_out_of_rating:
        for k, st in enumerate(gait.states):
            robot.check_ratings(st, field=f"gait.states[{k}]")
    if mu_static is None:
        mu_static = mu
    theta = math.radians(incline_deg)
    g_normal = robot.gravity * math.cos(theta)  # the equilibria carry gravity's normal part
    lo, hi = -robot.total_length / 2, robot.total_length / 2
    rest = solve(robot, gait.states[-1], masses=masses, g=g_normal, allow_out_of_rating=True)
    s_rest, n_rest = contact_samples(rest)
    check_friction(robot, mu, mu_static, np.concatenate([s_rest, np.linspace(lo, hi, 101)]))
    n = gait.n_steps
    notes: list[str] = []
    passive = tuple(_passive_ends(robot)) if mode == "ideal" else ()
    raised = tuple(_end_raised(robot, gait.states[k]) for k in range(n))
    if passive:
        notes.append(
            f"ideal anchoring: the {' and '.join(passive)} end segment is passive, so the "
            "paper's rule (the side whose end actuator is raised holds) cannot decide; "
            "both feet move symmetrically instead"
        )
    # the weight's pull down the slope, W sin(theta); ``weight`` is already W cos(theta)
    # because the equilibria carry the normal component of gravity only
    push = rest.weight * math.tan(theta)
    beyond_static = False
    if mode == "ideal" and theta != 0:
        mu_s_mean = float(
            np.sum(friction_at(mu_static, robot, s_rest, "mu_static") * n_rest) / np.sum(n_rest)
        )
        beyond_static = abs(math.tan(theta)) > mu_s_mean
        if beyond_static:
            notes.append(
                f"the robot would slide down the {incline_deg:g} deg incline: static "
                f"friction cannot hold it at rest (tan {incline_deg:g} deg = "
                f"{abs(math.tan(theta)):.3g} > mu_static = {mu_s_mean:.3g}); ideal "
                "anchoring assumes it holds"
            )
    share = None if tolerance is None else tolerance / n
    event_tolerance = 0.25 * (DEFAULT_TOLERANCE if tolerance is None else tolerance) / n
    ctx = _Context(
        robot, mode, mu, mu_static, push, g_normal, masses, raised, passive, event_tolerance
    )

    state = _State(0.0, rest, None, None, True)
    times, centre = [0.0], [0.0]

    def record(st: _State, feet: tuple[float, float]):
        h = st.eq.horizontal_position(np.array([lo, hi, *feet]))
        tips_l.append(st.u + h[0])
        tips_r.append(st.u + h[1])
        feet_l.append(st.u + h[2])
        feet_r.append(st.u + h[3])
        centre.append(st.u)

    tips_l, tips_r, feet_l, feet_r = [], [], [], []
    record(state, (outermost_contact(rest, "left"), outermost_contact(rest, "right")))
    centre.pop()  # ``record`` appends the centre; the first one is already there
    first_cycle, eqs = [], []
    slides = False
    errors: list[float] = []
    starts: list[_State] = []
    simulated = 0
    caches: list[dict] = [{} for _ in range(n)]
    bar = tqdm(total=cycles * n, unit="step", desc=gait.name, disable=not progress, leave=False)
    try:
        for cyc in range(cycles):
            if starts and _same_start(state, starts[-1], robot.total_length):
                break
            starts.append(state)
            cycle_error = 0.0
            for k in range(n):
                a, b = gait.states[k - 1], gait.states[k]
                run, change = _converged_step(
                    ctx, k, state, a, b, substeps, share, max_substeps, caches[k]
                )
                if run.slides:
                    slides = True
                    break
                state = run.end
                cycle_error += change
                times.append(times[-1] + step_time)
                record(state, run.feet_at)
                if cyc == 0:
                    note = ""
                    if passive:
                        note = "ideal rule undecided: passive end segment"
                    elif mode == "ideal" and raised[k][0] == raised[k][1]:
                        note = (
                            "ideal rule: both ends raised"
                            if raised[k][0]
                            else "ideal rule: neither end raised"
                        ) + ", the feet move symmetrically"
                    first_cycle.append(
                        _step_motion(gait.labels[k], run, change, note, 4 * event_tolerance)
                    )
                    eqs.append(state.eq)
                bar.update(1)
            if slides:
                break
            errors.append(cycle_error)
            simulated += 1
        if not slides and simulated < cycles:
            # the cycles left repeat the last one simulated, shifted by its motion
            for series in (centre, tips_l, tips_r, feet_l, feet_r):
                last = np.array(series[-n - 1 :])
                for c in range(cycles - simulated):
                    series.extend((last[1:] + (c + 1) * (last[-1] - last[0])).tolist())
            t_last = times[-1]
            times.extend((t_last + step_time * np.arange(1, n * (cycles - simulated) + 1)).tolist())
            bar.update(n * (cycles - simulated))
    finally:
        bar.close()
    if slides:
        mu_k_txt = _coefficient_text(mu)
        mu_s_txt = _coefficient_text(mu_static)
        notes.append(
            f"the robot slides down the {incline_deg:g} deg incline: friction cannot hold "
            f"it (tan {incline_deg:g} deg = {abs(math.tan(theta)):.3g}; a robot at rest "
            f"starts sliding above mu_static = {mu_s_txt}, and once it slips it keeps "
            f"sliding above mu = {mu_k_txt})"
        )
    reached = max(errors) if errors else math.nan
    if tolerance is not None and errors and not reached <= tolerance:
        notes.append(
            f"substeps: the motion per cycle did not converge to {tolerance * 1e6:g} um "
            f"within {max_substeps} substeps per step (last change {reached * 1e6:.3g} um)"
        )
    f_nat = natural_frequencies(robot, masses=masses)
    step_rate = 1.0 / step_time
    f_min = min(f_nat.values())
    if step_rate > 0.1 * f_min:
        notes.append(
            f"step rate {step_rate:.3g} Hz is more than a tenth of the lowest natural "
            f"frequency ({f_min:.3g} Hz): the quasi-static model may not hold (the paper "
            "saw dynamics above ~1 Hz cycling)"
        )
    caps = capacitances
    if caps is None:
        caps = [robot.actuator_type(k).capacitance for k in range(robot.n_actuators)]
    energy = None
    if all(c is not None for c in caps):
        energy = supply_energy_per_cycle(caps, gait.states)
    per_cycle = (centre[-1] - centre[0]) / cycles if not slides else math.nan
    for w_ in dict.fromkeys(notes):
        warnings.warn(w_, RuntimeWarning, stacklevel=2)
    return GaitResult(
        gait=gait,
        mode=mode,
        cycles=cycles,
        step_time=float(step_time),
        steps=tuple(first_cycle),
        per_cycle=float(per_cycle),
        trajectory_time=np.array(times),
        trajectory_left_tip=np.array(tips_l),
        trajectory_centre=np.array(centre),
        trajectory_right_tip=np.array(tips_r),
        trajectory_left_foot=np.array(feet_l),
        trajectory_right_foot=np.array(feet_r),
        energy_per_cycle=energy,
        natural_frequencies=f_nat,
        warnings=tuple(dict.fromkeys(notes)),
        equilibria=tuple(eqs),
        slides_down=slides,
        substep_tolerance=math.nan if tolerance is None else float(tolerance),
        substep_error=float(reached) if tolerance is not None else math.nan,
        simulated_cycles=simulated,
        robot_name=robot.name,
        incline_deg=float(incline_deg),
        beyond_static_friction=beyond_static,
    )


def _coefficient_text(mu: FrictionSpec) -> str:
    if callable(mu):
        return "mu(s)"
    if np.ndim(mu) == 0:
        return f"{float(mu):g}"
    return "(" + ", ".join(f"{float(v):g}" for v in mu) + ")"
