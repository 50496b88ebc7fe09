"""The friction rules a gait runs on (docs/model.md, section 6).

A gait applies one *friction rule* (:class:`FrictionRule`) between consecutive
equilibria: :class:`IdealAnchoring` (the paper's rule: one side's outermost ground
contact holds) or :class:`CoulombStickSlip` (static and kinetic Coulomb friction,
:func:`piezocrawl.friction.stick_slip_shift`). Given the previous and the next
equilibrium it returns a :class:`FrictionIncrement`: the rigid shift and the slip of
every contact sample.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from .equilibrium import Equilibrium, horizontal_displacement
from .friction import (
    FrictionSpec,
    contact_samples,
    friction_at,
    outermost_contact,
    stick_slip_shift,
)
from .robot import Robot

# a contact is the same one in the next substep if it moved along the strip by less
# than this fraction of the strip's length (contacts are >~ 10 cm apart)
SAME_CONTACT_FRACTION = 0.05
# pieces a flat contact region is sampled in for friction
PIECES_PER_FLAT = 8


@dataclass(frozen=True)
class ContactPoints:
    """The material points friction acts on, from :func:`contact_samples`."""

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
        s, n = contact_samples(eq, per_flat=PIECES_PER_FLAT)
        owner, inner = [], []
        for k, c in enumerate(eq.contacts):
            flat = c.kind == "flat"  # contact_samples: the inner pieces, then the 2 edges
            owner += [k] * (PIECES_PER_FLAT + 2 if flat else 1)
            inner += [True] * PIECES_PER_FLAT + [False] * 2 if flat else [True]
        return cls(s, n, np.array(owner, dtype=int), np.array(inner, dtype=bool))


@dataclass(frozen=True)
class FrictionIncrement:
    """What a friction rule decides for one quasi-static increment."""

    shift: float
    """Rigid shift u of the strip, m (+-inf: friction cannot hold it on the slope)."""
    shape_slips: np.ndarray
    """``d_i``: displacement of each contact point from the shape change alone, m."""
    points: ContactPoints
    """The contact points of the new equilibrium."""
    held_at: float | None = None
    """Strip position of the contact that sticks now (None: none, or ideal rule)."""
    lets_go: bool = False
    """True if the contact that stuck before lets go (a friction event)."""
    kept_shift: float = math.nan
    """The shift had the contact that stuck before kept sticking, m (the motion at
    stake in a friction event is ``|shift - kept_shift|``)."""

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
    return points, horizontal_displacement(prev, eq, points.positions)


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
        feet = eq.horizontal_position(s) - prev.horizontal_position(s)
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

    def increment(self, step, prev, eq, held_at=None, at_rest=False) -> FrictionIncrement:
        points, d = _points_and_shape_slips(prev, eq)
        s, owner, inner = points.positions, points.owner, points.inner
        held = held_point(points, held_at, self.robot.total_length)
        r = stick_slip_shift(
            d,
            points.normal,
            friction_at(self.mu, self.robot, s, "mu"),
            friction_at(self.mu_static, self.robot, s, "mu_static"),
            self.push,
            held=held,
            at_rest=at_rest,
        )
        now_held_at = None
        owners = owner.tolist()
        if r.held is not None:
            # remember an inner point of the contact that sticks (see held_point): the
            # first inner, sticking point of its contact
            same = zip(owners, inner.tolist(), r.sticking.tolist(), strict=True)
            first = next(
                (j for j, (o, m, st) in enumerate(same) if m and st and o == owners[r.held]), r.held
            )
            now_held_at = float(s[first])
        moved_on = held is None or r.held is None or owners[r.held] != owners[held]
        lets_go = held_at is not None and not r.kept and moved_on
        kept_shift = -float(d[held]) if held is not None else r.shift
        return FrictionIncrement(r.shift, d, points, now_held_at, lets_go, kept_shift)
