"""The friction rules a gait runs on (docs/model.md, section 6).

A gait applies one *friction rule* (:class:`FrictionRule`) between consecutive
equilibria: :class:`IdealAnchoring` (the paper's rule: one side's outermost ground
contact holds) or :class:`CoulombStickSlip` (static and kinetic Coulomb friction,
:func:`piezocrawl.friction.stick_slip_shift`). Given the previous and the next
equilibrium it returns a :class:`FrictionIncrement`: the rigid shift and the slip of
every contact sample.

Why this module is long: it is one idea, what a rule makes of one increment (the
contact points, the shape slips, the held points, the decision and what the gait keeps
of it), stage by stage and, for the Coulomb rule, in one compiled call
(:mod:`piezocrawl._increment_kernel`) that must give the same fields.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import _beam
from .equilibrium import ON_BOUNDARY, Equilibrium, horizontal_displacement, new_frozen
from .friction import (
    TIE_TOLERANCE,
    FrictionSpec,
    StickSlip,
    friction_at,
    outermost_contact,
    packed_contacts,
    piece_spans,
    pressed,
    sample_points,
    stick_slip_shift,
)
from .robot import Robot

# a contact is the same one in the next substep if it moved along the strip by less
# than this fraction of the strip's length (contacts are >~ 10 cm apart)
SAME_CONTACT_FRACTION = 0.05
# pieces a flat contact region is sampled in for friction
PIECES_PER_FLAT = 8
NAMED_BY_ORDER = math.inf
"""First entry of a ``held_at`` tuple whose representative was named by order, not by
the forces (:attr:`piezocrawl.friction.StickSlip.chosen`)."""


@dataclass(frozen=True)
class ContactPoints:
    """The material points friction acts on, from :func:`~piezocrawl.friction.contact_samples`."""

    positions: np.ndarray
    """Strip positions s, m from the centre."""
    normal: np.ndarray
    """Normal force on each, N."""
    owner: np.ndarray
    """Index of each one's contact in ``eq.contacts``."""
    inner: np.ndarray
    """True for points inside a flat region (not at its edges) and for point contacts."""

    @classmethod
    def of(cls, eq: Equilibrium) -> ContactPoints:
        return cls(*sample_points(eq, per_flat=PIECES_PER_FLAT))


@dataclass(frozen=True)
class FrictionIncrement:
    """What a friction rule decides for one quasi-static increment."""

    shift: float
    """Rigid shift u of the strip, m (+-inf: friction cannot hold it on the slope)."""
    shape_slips: np.ndarray
    """``d_i``: displacement of each contact point from the shape change alone, m."""
    points: ContactPoints
    """The contact points of the new equilibrium."""
    held_at: float | tuple[float, ...] | None = None
    """Strip position of the contact that sticks now (None: none, or ideal rule); a
    tuple of positions, the representative's first, where several contacts stick
    together (both feet of a symmetric state whose shape change moves neither), led by
    :data:`NAMED_BY_ORDER` if the forces did not name the representative: if they later
    separate and tie, that decides (:func:`~piezocrawl.friction.stick_slip_shift`)."""
    lets_go: bool = False
    """True if the contact that stuck before lets go (a friction event)."""
    kept_shift: float = math.nan
    """The shift had the contact that stuck before kept sticking, m (the motion at
    stake in a friction event is ``|shift - kept_shift|``)."""
    tie: bool = False
    """True if the friction forces tied and the tie rule decided the increment
    (:attr:`piezocrawl.friction.StickSlip.tie`)."""
    tracked: tuple | None = None
    """What the step table's contact tracks take of the increment, where the fused
    increment computed it: ``([(middle, largest slip)] per contact of the new shape, the
    slip of the leftmost point, of the rightmost point)``, m (the largest slip the first
    of equal sizes; the outermost points the first of equal positions); None: the
    gait computes it from the fields (:func:`piezocrawl._ramp.StepRun.slips`)."""

    @property
    def slips(self) -> np.ndarray:
        """Slip of every contact point, ``u + d_i``, m (+x)."""
        return self.shift + self.shape_slips

    @property
    def slides(self) -> bool:
        """True if the robot slides down the incline (no finite shift holds it)."""
        return not math.isfinite(self.shift)


class FrictionRule(ABC):
    """How the strip moves rigidly between two nearby equilibria of a gait step."""

    @abstractmethod
    def increment(
        self,
        step: int,
        prev: Equilibrium,
        eq: Equilibrium,
        held_at: float | None = None,
        at_rest: bool = False,
    ) -> FrictionIncrement:
        """The rigid shift from ``prev`` to ``eq`` during gait step ``step``.

        ``held_at`` is the strip position of the contact that stuck in the increment
        before (None: none) and ``at_rest`` says the body has not moved yet.
        """


def _points_and_shape_slips(prev: Equilibrium, eq: Equilibrium):
    points = ContactPoints.of(eq)
    return points, shape_slips(prev, eq, points.positions)


# ============================================================================ shape slips
_GAUSS16 = np.polynomial.legendre.leggauss(16)
_UNIT_NODES, _UNIT_WEIGHTS = 0.5 * (_GAUSS16[0] + 1), 0.5 * _GAUSS16[1]
"""16 Gauss-Legendre nodes and weights on [0, 1]: the rule of
:attr:`Equilibrium.projection_table` (the integrand is smooth and nearly y'^2/2)."""
_KERNEL = None
""":mod:`piezocrawl._projection_kernel`, once imported."""


def _kernel():
    """The compiled projection kernels where the solver runs compiled
    (:func:`piezocrawl._beam.compiled`), else None: the numpy twins."""
    global _KERNEL
    if not _beam.compiled():
        return None
    if _KERNEL is None:  # imported on first use: numba only where the solver compiles
        from . import _projection_kernel as _KERNEL
    return _KERNEL


def shape_slips(before: Equilibrium, after: Equilibrium, s) -> np.ndarray:
    """How far the material points at strip positions ``s`` move horizontally from shape
    ``before`` to ``after``, m: :func:`piezocrawl.equilibrium.horizontal_displacement`,
    bit for bit, from the two shapes' :attr:`~Equilibrium.projection_table` (each kept
    on its shape for the next increment), in one compiled call where the solver runs
    compiled (:func:`piezocrawl._projection_kernel.slips`: a gait asks at every
    substep, where the array calls cost more than their arithmetic).

    Each position is measured from its shape's centre; the piece of a point is the one
    whose left breakpoint is at or below it, the end pieces continued beyond the ends.
    """
    kernel = _kernel()
    if kernel is None:
        return horizontal_displacement(before, after, s)
    s = np.ascontiguousarray(np.atleast_1d(np.asarray(s, dtype=float)))
    old_breaks, old_deficit, old_slope = before.projection_table
    new_breaks, new_deficit, new_slope = after.projection_table
    return kernel.slips(s, new_breaks, new_slope, new_deficit, old_breaks, old_slope,
                        old_deficit, _UNIT_NODES, _UNIT_WEIGHTS)


def ideal_held_sides(raised_ends: tuple[bool, bool], passive: bool) -> tuple[str, ...]:
    """The sides whose outermost contacts hold under the paper's rule.

    The raised side holds; with neither or both ends raised, or an end segment that
    is passive (the rule cannot judge it), both feet move symmetrically.
    """
    raised_l, raised_r = raised_ends
    if raised_l != raised_r and not passive:
        return ("left" if raised_l else "right",)
    return ("left", "right")


@dataclass(frozen=True)
class IdealAnchoring(FrictionRule):
    """The paper's rule: the raised side's outermost ground contact holds.

    ``held_sides[k]`` are the sides that hold in step ``k``
    (:func:`ideal_held_sides`); with two, their mean displacement is cancelled.
    """

    held_sides: tuple[tuple[str, ...], ...]

    def increment(self, step, prev, eq, held_at=None, at_rest=False) -> FrictionIncrement:
        points, d = _points_and_shape_slips(prev, eq)
        s = np.array([outermost_contact(eq, side) for side in self.held_sides[step]])
        feet = shape_slips(prev, eq, s)  # the kept projection tables, not each shape's own
        shift = -float(np.mean(feet))
        return FrictionIncrement(shift, d, points, kept_shift=shift)


def held_point(points: ContactPoints, held_at: float | None, length: float) -> int | None:
    """The point standing for the contact that stuck before, if it still touches.

    A flat region's inner points stand for it: they lie on the ground before and
    after, so they share one displacement; an edge may just have touched down.
    In floats (numpy's argmin: the first of equal distances): a gait asks at every
    substep, for a dozen points, where each numpy call costs more than its arithmetic.
    """
    if held_at is None or points.positions.size == 0:
        return None
    dist = [abs(x - held_at) for x in points.positions.tolist()]
    i = min(range(len(dist)), key=dist.__getitem__)
    if dist[i] > SAME_CONTACT_FRACTION * length:
        return None  # that contact lifted off
    owner, inner = points.owner.tolist(), points.inner.tolist()
    same = [j for j, (o, m) in enumerate(zip(owner, inner, strict=True)) if m and o == owner[i]]
    # an inner point of i's own contact always exists (a flat has inner pieces, a point
    # is inner); numpy's argmin over all-inf distances would give 0
    return min(same, key=dist.__getitem__) if same else 0


@dataclass(frozen=True)
class CoulombStickSlip(FrictionRule):
    """Coulomb stick-slip on the exact contact forces (:func:`stick_slip_shift`).

    ``push`` is the weight's pull down the slope, ``W sin(theta)``, N (+x uphill).
    """

    robot: Robot
    mu: FrictionSpec
    mu_static: FrictionSpec
    push: float = 0.0
    kept: dict = field(default_factory=dict, compare=False, repr=False)
    """The coefficient arrays of a one-number ``mu`` or ``mu_static``, per name and number
    of contact points (:meth:`coefficients`)."""

    @cached_property
    def length(self) -> float:
        """The strip's length, m (``robot.total_length`` sums the segments at each read)."""
        return self.robot.total_length

    def coefficients(self, mu: FrictionSpec, s: np.ndarray, name: str) -> np.ndarray:
        """``friction_at(mu, robot, s, name)``; for one number (a float or an int), the
        array of the first call with as many points, kept: it holds that number at every
        point, wherever they are (a gait asks at every substep, and the checks and the
        array cost more than the rest of the rule's Python)."""
        if type(mu) not in (float, int):
            return friction_at(mu, self.robot, s, name)
        key = (name, s.size)
        out = self.kept.get(key)
        if out is None:
            out = self.kept[key] = friction_at(mu, self.robot, s, name)
        return out

    @cached_property
    def spans(self) -> np.ndarray:
        """The robot's :func:`~piezocrawl.friction.piece_spans`, kept on the rule."""
        return piece_spans(self.robot)

    @cached_property
    def same_distance(self) -> float:
        """How near (m) a point must lie to a remembered contact to stand for it
        (:data:`SAME_CONTACT_FRACTION` of the strip's length; :func:`held_point`)."""
        return SAME_CONTACT_FRACTION * self.length

    @cached_property
    def plain_coefficients(self) -> tuple[float, float] | None:
        """(mu, mu_static) where both are one valid number (a float or an int, finite and
        > 0, as :meth:`coefficients` takes them): the fused increment's case; else None."""
        pair = []
        for mu in (self.mu, self.mu_static):
            if type(mu) not in (float, int) or not (math.isfinite(mu) and mu > 0):
                return None
            pair.append(float(mu))
        return pair[0], pair[1]

    def increment(self, step, prev, eq, held_at=None, at_rest=False) -> FrictionIncrement:
        if _FUSED and not at_rest and self.plain_coefficients is not None:
            inc = _fused_increment(self, prev, eq, held_at)
            if inc is not None:
                return inc
        return self.reference_increment(step, prev, eq, held_at, at_rest)

    def reference_increment(self, step, prev, eq, held_at=None, at_rest=False):
        """:meth:`increment` stage by stage: the contact samples, the shape slips, the
        held points, the decision (:func:`stick_slip_shift`, compiled where the solver
        runs compiled) and what the gait keeps of it. The reference of the fused
        increment (:mod:`piezocrawl._increment_kernel`), and the path of a body at rest,
        of friction fields and of a Winkler foundation's pressure."""
        points, d = _points_and_shape_slips(prev, eq)
        s, owner, inner = points.positions, points.owner, points.inner
        length = self.length
        named = True
        if held_at is None or isinstance(held_at, float):
            held = held_point(points, held_at, length)
            rows = held
        else:  # a group of contacts stuck together: one point for each still touching
            named = held_at[0] != NAMED_BY_ORDER
            found = [held_point(points, x, length) for x in held_at[1 - named :]]
            rows = list(dict.fromkeys(r for r in found if r is not None)) or None
            held = rows[0] if rows else None
            if rows is not None and len(rows) == 1:
                rows = rows[0]
        r = _stick_slip(
            d,
            points.normal,
            self.coefficients(self.mu, s, "mu"),
            self.coefficients(self.mu_static, s, "mu_static"),
            self.push,
            rows,
            at_rest,
            named,
        )
        now_held_at = None
        owners = owner.tolist()
        if r.held is not None:
            now_held_at = _sticking_positions(s, owners, inner.tolist(), r)
        moved_on = held is None or r.held is None or owners[r.held] != owners[held]
        lets_go = held_at is not None and not r.kept and moved_on
        kept_shift = -float(d[held]) if held is not None else r.shift
        return FrictionIncrement(r.shift, d, points, now_held_at, lets_go, kept_shift, r.tie)


_DECIDE = None
""":func:`piezocrawl._stick_slip_kernel.decide`, once imported."""
_FUSED = True
"""Whether :meth:`CoulombStickSlip.increment` runs in one compiled call where it can
(:func:`set_fused_increment`)."""
_INCREMENT = None
""":func:`piezocrawl._increment_kernel.increment`, once imported."""
_NO_POSITIONS = np.empty(0)
_HEAD = 10
"""``_increment_kernel.HEAD``: the leading entries of the fused increment's array."""


def set_fused_increment(enabled: bool) -> bool:
    """Run a Coulomb increment in one compiled call (True, the default) where the solver
    runs compiled, the body has moved, both coefficients are one number and the ground
    is rigid; else (False) stage by stage (:meth:`CoulombStickSlip.reference_increment`,
    the reference). Returns the previous setting. Both give the same bits
    (``tests/test_increment_kernel.py``)."""
    global _FUSED
    previous = _FUSED
    _FUSED = bool(enabled)
    return previous


def _fused_increment(rule: CoulombStickSlip, prev: Equilibrium, eq: Equilibrium, held_at):
    """:meth:`CoulombStickSlip.reference_increment` of a body that has moved, in one
    compiled call (:func:`piezocrawl._increment_kernel.increment`: both shapes'
    projection tables built there from their pieces, the contacts read from the lean
    result's own rows, one array back); None where that call does not apply (the solver
    in pure Python, a foundation's pressure, a shape whose pieces are not the solver's
    quartics, more than ``_stick_slip_kernel.MAX_POINTS`` points): the caller takes the
    reference."""
    global _INCREMENT
    if not _beam.compiled() or pressed(eq):
        return None
    new, old = eq.pieces, prev.pieces
    if new[1].shape[0] != 5 or old[1].shape[0] != 5:  # not the solver's quartics
        return None
    if _INCREMENT is None:  # imported on first use: numba only where the solver compiles
        from ._increment_kernel import increment as _INCREMENT
    grouped, named = False, True
    if held_at is None:
        where = _NO_POSITIONS
    elif isinstance(held_at, float):
        where = np.array((held_at,))
    else:  # a group: its positions, after the mark of a representative named by order
        grouped, named = True, held_at[0] != NAMED_BY_ORDER
        where = np.array(held_at[1 - named :], dtype=float)
    mu_k, mu_s = rule.plain_coefficients
    spans = rule.spans if eq.robot is rule.robot else piece_spans(eq.robot)
    # (any other layout of the pieces' arrays is a numba specialisation of its own)
    out = _INCREMENT(new[0], new[1], old[0], old[1], *packed_contacts(eq), spans, float(eq.g),
                     ON_BOUNDARY, PIECES_PER_FLAT, _UNIT_NODES, _UNIT_WEIGHTS, mu_k, mu_s,
                     float(rule.push), where, grouped, named, rule.same_distance, TIE_TOLERANCE)
    status, m, shift, row, tie, lets_go, kept_shift, chosen, p, k = out[:_HEAD].tolist()
    if status != 0:
        return None
    m, at, k = int(m), _HEAD + int(p), int(k)
    now_held_at = None
    if row >= 0:
        kept = out[_HEAD:at].tolist()
        if len(kept) == 1:
            now_held_at = kept[0]
        else:
            now_held_at = tuple(kept) if chosen else (NAMED_BY_ORDER, *kept)
    flags = out[at + 3 * m : at + 5 * m].astype(np.int64)  # owner, then inner
    tracked = out[at + 5 * m :].tolist()  # the contacts' middles, largest slips, feet
    # the frozen records built at once (their __init__ sets each field through
    # object.__setattr__: a tenth of this function's Python)
    points = new_frozen(ContactPoints, positions=out[at : at + m],
                        normal=out[at + m : at + 2 * m], owner=flags[:m],
                        inner=flags[m:].astype(bool))
    return new_frozen(FrictionIncrement, shift=shift, shape_slips=out[at + 2 * m : at + 3 * m],
                      points=points, held_at=now_held_at, lets_go=lets_go != 0.0,
                      kept_shift=kept_shift, tie=tie != 0.0,
                      tracked=(list(zip(tracked[:k], tracked[k : 2 * k], strict=True)),
                               tracked[2 * k], tracked[2 * k + 1]))


def _stick_slip(d, normal, mu_k, mu_s, push: float, held, at_rest: bool, representative: bool):
    """:func:`~piezocrawl.friction.stick_slip_shift` of one increment (``held``: None, a
    row or rows): in one compiled call (:mod:`piezocrawl._stick_slip_kernel`, the same
    bits) where the solver runs compiled and the body has moved, else in Python (a body
    at rest is the first increment of a run only)."""
    global _DECIDE
    if at_rest or not _beam.compiled() or d.size > 128:  # _stick_slip_kernel.MAX_POINTS
        return stick_slip_shift(d, normal, mu_k, mu_s, push, held=held, at_rest=at_rest,
                                representative=representative)
    if _DECIDE is None:  # imported on first use: numba only where the solver compiles
        from ._stick_slip_kernel import decide as _DECIDE
    rows = np.array([] if held is None else np.atleast_1d(held), dtype=np.int64)
    shift, sticking, row, kept, tie, chosen = _DECIDE(
        d, normal, mu_k, mu_s, float(push), rows, bool(representative), TIE_TOLERANCE
    )
    return StickSlip(shift, sticking, None if row < 0 else int(row), kept, tie, chosen)


def _sticking_positions(s, owners: list, inner: list, r) -> float | tuple[float, ...]:
    """What to remember of the sticking group (see :func:`held_point`): the first inner,
    sticking point of the representative's contact, and where the group spans several
    contacts, the same of each other one (in their order along the strip) after it."""
    sticking = r.sticking.tolist()
    first: dict[int, int] = {}
    for j, (o, m, st) in enumerate(zip(owners, inner, sticking, strict=True)):
        if m and st:
            first.setdefault(o, j)
    rep = owners[r.held]
    positions = [float(s[first.get(rep, r.held)])]
    positions += [float(s[j]) for o, j in first.items() if o != rep]
    if len(positions) == 1:
        return positions[0]
    return tuple(positions) if r.chosen else (NAMED_BY_ORDER, *positions)
