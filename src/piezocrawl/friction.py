"""Ground friction of a quasi-static crawler (docs/model.md, section 6).

Between two nearby equilibria the strip translates rigidly by ``u`` on top of its
shape change; the material point at contact ``i`` then slips by ``u + d_i``
(``d_i`` from the shape change alone, at a fixed material point). The strip is
inextensible along its length, so contacts whose ``d_i`` differ cannot all stick:
at most one *group* of contacts sharing one ``d`` sticks and every other contact
slides.

Coulomb stick-slip (:func:`stick_slip_shift`): sliding contacts carry ``mu_k N``
against their slip; the sticking group carries whatever the force balance along
the ground needs, and it keeps sticking while that is within ``mu_s N`` of the
group. When it cannot, the body slides with kinetic friction until one group
comes to rest again: that is the kinetic weighted median of :func:`coulomb_shift`
(the ``u`` minimising ``sum mu_k N_i |u + d_i| + W sin(theta) u``). A body at
rest on an incline starts sliding only when ``tan(theta) > mu_s``; once it slides
it keeps sliding while ``tan(theta) > mu_k``.

Ties (:data:`TIE_TOLERANCE`): friction forces closer than the solver's certified
accuracy (1e-9 of ``mu W``) are a tie, met exactly by a symmetric robot on two points
(W/2 each), and decided by a stated rule, never by round-off: at need = capacity the
group that stuck keeps sticking (``|f| <= mu_s N`` is not strict); a group that split
keeps its representative's part, and on a tie in margin still if that is the contact
that held before, none if it was named by order (:attr:`StickSlip.chosen`); an even
kinetic median is its middle, the choice that mirrors with the robot. Why, and the
sources: docs/model.md, section 6 (Ties). :attr:`StickSlip.tie` flags such increments.

Ideal anchoring (:func:`outermost_contact`): the paper's rule holds the material
point of one side's outermost *ground contact* (friction acts only where the
strip touches); the raised tip is in the air and never holds.

The two rules a gait applies between consecutive equilibria, built on these
functions, are in :mod:`piezocrawl.friction_rules`.

Why this module is long: it is one idea, the friction of one quasi-static increment
(the coefficients, the points it acts on, the kinetic median, stick-slip and the rule
that decides its ties), and the tie rule reads the same group arithmetic as stick-slip.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from . import _beam
from ._beam import certified_rows
from ._cache import ObjectCache
from .equilibrium import BALANCE_TOLERANCE, ON_BOUNDARY, Equilibrium, strip_weight
from .errors import ConfigError
from .robot import Robot

TIE_TOLERANCE = BALANCE_TOLERANCE
"""Relative (1e-9): two friction forces that differ by at most this share of the
friction scale (``sum mu N`` over the contacts, i.e. mu W) are a tie. It is the
accuracy the solver certifies the contact forces to (its balance tolerance; exact
solutions reach ~1e-14, so real differences are far above it and round-off far
below): a difference inside it says nothing about the physics."""

FrictionSpec = float | Sequence[float] | Callable[[np.ndarray], np.ndarray]
"""A friction coefficient: one number, one value per segment, or ``mu(s)`` of the
position ``s`` along the strip (m from the centre; it moves with the strip)."""


# ============================================================================ fields
def friction_at(mu: FrictionSpec, robot: Robot, s: np.ndarray, name: str) -> np.ndarray:
    """Friction coefficient at strip positions ``s`` (m from the centre).

    Raises
    ------
    ConfigError
        If a coefficient is not finite and > 0 (a quasi-static gait needs friction),
        or a per-segment list has the wrong length. The message names ``name``.
    """
    s = np.asarray(s, dtype=float)
    if not callable(mu) and np.ndim(mu) == 0:
        # one number: checked once, not once per sample (the gait asks at every substep)
        value = float(mu)
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(
                f"{name}: allowed finite coefficients > 0 (a quasi-static gait needs mu > 0), "
                f"got {value:g}"
            )
        return np.full(s.shape, value)
    if callable(mu):
        out = np.asarray(mu(s), dtype=float) * np.ones_like(s)
    elif np.ndim(mu) == 0:
        out = np.full_like(s, float(mu))
    else:
        values = np.asarray(mu, dtype=float)
        if values.size != len(robot.segments):
            raise ConfigError(
                f"{name}: expected one value per segment ({len(robot.segments)}), got {values.size}"
            )
        seg = np.clip(
            np.searchsorted(robot.table.segment_edges, s, side="right") - 1,
            0,
            len(robot.segments) - 1,
        )
        out = values[seg]
    if np.any(~np.isfinite(out)) or np.any(out <= 0):
        bad = out[~np.isfinite(out) | (out <= 0)]
        raise ConfigError(
            f"{name}: allowed finite coefficients > 0 (a quasi-static gait needs mu > 0), "
            f"got {float(bad[0]):g}"
        )
    return out


def check_friction(
    robot: Robot, mu: FrictionSpec, mu_static: FrictionSpec | None, s: np.ndarray
) -> None:
    """Check ``mu`` (kinetic) and ``mu_static`` on sample positions ``s``.

    Raises
    ------
    ConfigError
        If either is <= 0 or not finite, or ``mu_static < mu`` anywhere (static
        friction is never weaker than kinetic); the message gives both values.
    """
    mu_k = friction_at(mu, robot, s, "mu")
    if mu_static is None:
        return
    mu_s = friction_at(mu_static, robot, s, "mu_static")
    low = mu_s < mu_k * (1 - 1e-12)
    if np.any(low):
        k = int(np.argmax(low))
        where = "" if np.ndim(mu) == np.ndim(mu_static) == 0 else f" at {s[k] * 1e3:.1f} mm"
        raise ConfigError(
            f"mu_static: allowed >= mu (static friction is at least the kinetic one), "
            f"got mu_static = {mu_s[k]:g} < mu = {mu_k[k]:g}{where}"
        )


# ============================================================================ contacts
def contact_samples(eq: Equilibrium, per_flat: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Material points carrying the ground force: positions s (m) and normal forces N.

    Points and tips are one sample each; a flat region is split in ``per_flat``
    pieces (each carries the ground force on it at its middle) plus its two edge
    point forces.
    """
    if _beam.compiled() and not pressed(eq):
        return sample_points(eq, per_flat)[:2]
    return python_samples(eq, per_flat)


def pressed(eq: Equilibrium) -> bool:
    """Whether ``eq``'s ground force is not the rigid ground's (a Winkler foundation's
    pressure k (-y)^+, which its own ``forces_on`` integrates), so that a flat piece
    does not carry its strip weight q g."""
    return type(eq).forces_on is not Equilibrium.forces_on


def python_samples(eq: Equilibrium, per_flat: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """:func:`contact_samples` in Python: the reference of the compiled samples."""
    s, n = [], []
    # the contacts first: a lean result builds them and its point forces from the
    # kernel's rows together, and its point forces read before would be built again
    contacts = eq.contacts
    forces = eq.point_forces()
    table, g, eps = eq.robot.table, eq.g, ON_BOUNDARY
    ends = eq.x_range
    for c in contacts:
        if c.kind == "flat":
            edges = _even_edges(c.x_start, c.x_end, per_flat)
            s += [0.5 * (b + a) for a, b in zip(edges[:-1], edges[1:], strict=True)]
            if pressed(eq):  # the pressure on each piece; no point forces at the edges
                n += [*eq.forces_on(edges).tolist(), *c.edge_forces]
                s += [c.x_start, c.x_end]
                continue
            # the point forces that can fall on this flat's pieces, in force_in's order
            near = [(x, f) for x, f in forces if c.x_start - eps <= x <= c.x_end + eps]
            # the strip pieces under this flat: the others weigh nothing on its pieces,
            # so strip_weight sums the same terms in the same order over these alone
            under = _Spans([p for p in table.piece_spans if p[1] < c.x_end and p[2] > c.x_start])
            for a, b in zip(edges[:-1], edges[1:], strict=True):
                n.append(
                    _piece_force(under, g, a, b, near, ends)
                    - (0.5 * c.edge_forces[0] if a == c.x_start else 0)
                    - (0.5 * c.edge_forces[1] if b == c.x_end else 0)
                )
            s += [c.x_start, c.x_end]
            n += [c.edge_forces[0], c.edge_forces[1]]
        else:
            s.append(c.x_start)
            n.append(c.force)
    return np.array(s), np.maximum(np.array(n), 0.0)


_SPANS = ObjectCache(8)
"""Per robot: its segment table's ``piece_spans`` as an (n, 3) array, for the kernel."""
_KERNEL = None
""":mod:`piezocrawl._friction_kernel`, once imported."""


def sample_points(eq: Equilibrium, per_flat: int = 8):
    """:func:`contact_samples` and, per sample, the index of its contact and whether it
    is inner (a flat's piece or a point, not a flat's edge), as arrays: in one compiled
    call (:mod:`piezocrawl._friction_kernel`, the same bits) where the solver runs
    compiled (:func:`piezocrawl._beam.compiled`), else in Python."""
    contacts = eq.contacts
    rows = [(float(c.kind == "flat"), c.x_start, c.x_end, c.force, *c.edge_forces)
            for c in contacts]
    size = sum(per_flat + 2 if r[0] else 1 for r in rows)
    if not _beam.compiled() or pressed(eq):
        s, n = python_samples(eq, per_flat)
        owner = [k for k, r in enumerate(rows) for _ in range(per_flat + 2 if r[0] else 1)]
        inner = [j < per_flat or not r[0] for r in rows for j in range(per_flat + 2 if r[0] else 1)]
        return s, n, np.array(owner, dtype=np.int64), np.array(inner, dtype=bool)
    global _KERNEL
    if _KERNEL is None:  # imported on first use: numba only where the solver compiles
        from . import _friction_kernel as _KERNEL
    s, n = np.empty(size), np.empty(size)
    owner, inner = np.empty(size, dtype=np.int64), np.empty(size, dtype=bool)
    forces = np.array(eq.point_forces(), dtype=float).reshape(-1, 2)
    lo, hi = eq.x_range
    _KERNEL.samples(np.array(rows, dtype=float).reshape(-1, 6), forces, piece_spans(eq.robot),
                    float(eq.g), lo, hi, ON_BOUNDARY, per_flat, s, n, owner, inner)
    return s, n, owner, inner


def piece_spans(robot: Robot) -> np.ndarray:
    """The robot's segment table's ``piece_spans`` (q, start, end) as an (n, 3) array, kept
    per robot: what the compiled samples weigh the flats' pieces with."""
    table = robot.table
    return _SPANS.get(robot, "spans", lambda: np.array(table.piece_spans, float).reshape(-1, 3))


def contact_middles(eq: Equilibrium) -> list[float]:
    """The middle ``0.5 (x_start + x_end)`` of each of ``eq``'s contacts, m, in their
    order, as floats: from a lean result's kernel rows without building its contacts (a
    gait's contact tracks ask at every substep; :func:`contact_arrays`)."""
    lazy = eq.__dict__.get("_lazy")
    if lazy is None:
        return [0.5 * (c.x_start + c.x_end) for c in eq.contacts]
    rows = certified_rows(*lazy)[0]
    return [0.5 * (a + b) for a, b in zip(rows[:, 1].tolist(), rows[:, 2].tolist(), strict=True)]


def contact_arrays(eq: Equilibrium) -> tuple[np.ndarray, np.ndarray]:
    """``eq``'s contacts as the compiled kernel rows of a lean result, (n, 8): (kind code,
    1.0 a flat, x_start, x_end, force, distributed force, left and right edge forces,
    force per width), and its point forces (x, F), (m, 2).

    A lean result whose contacts are not built yet gives its kernel's rows (the floats
    its ``contacts`` and ``point_forces`` are built from) without building them: a
    gait's friction increment reads no more than this of the shape."""
    lazy = eq.__dict__.get("_lazy")
    if lazy is not None:
        rows, _, ground = certified_rows(*lazy)
        return rows, ground
    rows = [(float(c.kind == "flat"), c.x_start, c.x_end, c.force, c.distributed_force,
             *c.edge_forces, c.force_per_width) for c in eq.contacts]
    forces = np.array(eq.point_forces(), dtype=float).reshape(-1, 2)
    return np.array(rows, dtype=float).reshape(-1, 8), forces


def packed_contacts(eq: Equilibrium) -> tuple[np.ndarray, int, int, int, int, int]:
    """``eq``'s :func:`contact_arrays` as one flat array and where they lie in it:
    ``(packed, rows_at, n_contacts, width, ground_at, n_ground)``, the contact rows
    ``width`` (8) entries each from ``rows_at``, the point forces (x, F) from
    ``ground_at``. A lean result gives the kernel's own certificate array, whose rows
    follow its header and are followed by the point forces (:func:`certified_rows`),
    without a view built: the compiled friction increment reads them in place."""
    lazy = eq.__dict__.get("_lazy")
    if lazy is not None:  # certified_rows' arguments: (..., certified, n_contacts, n_ground)
        certified, n_contacts, n_ground = lazy[3], lazy[4], lazy[5]
        ground_at = certified.size - 2 * n_ground
        return certified, ground_at - 8 * n_contacts, n_contacts, 8, ground_at, n_ground
    rows, forces = contact_arrays(eq)
    packed = np.concatenate([rows.ravel(), forces.ravel()])
    return packed, 0, rows.shape[0], rows.shape[1], rows.size, forces.shape[0]


@dataclass(frozen=True)
class _Spans:
    """Part of a segment table's ``piece_spans``: what :func:`strip_weight` reads."""

    piece_spans: list


def _even_edges(start: float, stop: float, pieces: int) -> list[float]:
    """``np.linspace(start, stop, pieces + 1)`` as floats, bit for bit (numpy's
    ``i * step + start``, the last edge set to ``stop``): a gait cuts every flat in
    pieces at every substep, where the array calls cost more than their arithmetic."""
    step = (stop - start) / pieces
    if step == 0:  # numpy's branch for a step that underflows (gh-5437)
        edges = [i / pieces * (stop - start) + start for i in range(pieces + 1)]
    else:
        edges = [i * step + start for i in range(pieces + 1)]
    edges[-1] = stop
    return edges


def _piece_force(table, g: float, a: float, b: float, forces, ends) -> float:
    """:meth:`Equilibrium.force_in` of a piece [a, b] of one flat region, given the
    point forces near that flat: the same sums in the same order (the other contacts
    add nothing there), without scanning every contact for every piece."""
    total = 0.0 + strip_weight(table, g, a, b)
    eps = ON_BOUNDARY
    for x, f in forces:
        if a + eps < x < b - eps:
            total += f
        elif abs(x - a) <= eps or abs(x - b) <= eps:
            at_end = abs(x - ends[0]) <= eps or abs(x - ends[1]) <= eps
            total += f if at_end else 0.5 * f
    return total


def outermost_contact(eq: Equilibrium, side: str) -> float:
    """Strip position (m) of the outermost ground contact on ``side`` ('left'/'right').

    The outermost contact of the whole strip towards that end, so a side whose half
    is entirely lifted still has one (the contact nearest its end). A lean result's
    contacts are not built for it (a gait asks at the end of every step).
    """
    lazy = eq.__dict__.get("_lazy")
    if lazy is not None:  # a lean result: its kernel rows, the floats its contacts hold
        rows = certified_rows(*lazy)[0]
        starts, ends = rows[:, 1].tolist(), rows[:, 2].tolist()
    else:
        starts, ends = [c.x_start for c in eq.contacts], [c.x_end for c in eq.contacts]
    if not starts:
        raise ValueError("the equilibrium has no ground contact")
    if side == "left":
        return float(min(starts))
    if side == "right":
        return float(max(ends))
    raise ValueError(f"side: allowed 'left' or 'right', got {side!r}")


# ============================================================================ kinetic
def coulomb_shift(slips: np.ndarray, weights: np.ndarray, push: float = 0.0) -> float:
    """The rigid shift u minimising ``sum w_i |u + d_i| + push u`` (weighted median).

    ``slips`` are the ``d_i``; ``weights`` are ``mu_k N_i``; ``push`` is the weight's
    pull down the slope, ``W sin(theta)`` (+x uphill). Returns +-inf when kinetic
    friction cannot hold the robot (``sum w <= |push|``). Where the weight splits
    evenly (to :data:`TIE_TOLERANCE` of ``sum w``) every shift between two of the
    ``-d_i`` dissipates the same: the middle (see the module docstring, Ties).
    """
    return _kinetic_median(slips, weights, push)[0]


def _kinetic_median(slips, weights, push: float = 0.0) -> tuple[float, bool]:
    """:func:`coulomb_shift` and whether it was decided by the tie rule (an even split
    of the weight between two different shifts: the middle is taken)."""
    w_all = np.asarray(weights, dtype=float)
    total = float(np.sum(w_all))  # numpy's pairwise sum: the floats below add in order
    if total <= abs(push):
        return (-math.inf if push > 0 else math.inf), False
    # in floats (a gait asks at every substep, for a dozen contacts): a stable sort,
    # numpy's for these sizes; equal shifts in another order give the same shift
    a_all = [-x for x in np.asarray(slips, dtype=float).tolist()]
    order = sorted(range(len(a_all)), key=a_all.__getitem__)
    a = [a_all[i] for i in order]
    cum = list(itertools.accumulate(w_all[order].tolist()))  # np.cumsum: in order
    half = 0.5 * (total - push)
    k = min(bisect.bisect_left(cum, half - 1e-12 * total), len(a) - 1)  # np.searchsorted
    if abs(cum[k] - half) <= TIE_TOLERANCE * total and k + 1 < len(a):
        # a tie: every shift between a[k] and a[k+1] dissipates the same; take the
        # middle (equal friction at both ends -> the ends move symmetrically). Two
        # shifts of one group (equal to round-off) are no choice, so no tie decision.
        apart = abs(a[k + 1] - a[k]) > 1e-15 + 1e-9 * max(map(abs, a), default=0.0)
        return 0.5 * (a[k] + a[k + 1]), apart
    return a[k], False


# ============================================================================ stick-slip
@dataclass(frozen=True)
class StickSlip:
    """Outcome of one quasi-static friction increment (:func:`stick_slip_shift`)."""

    shift: float
    """Rigid shift u of the strip, m (+-inf: friction cannot hold it)."""
    sticking: np.ndarray
    """Mask of the samples that stick (share the shift's displacement)."""
    held: int | None
    """Index of the sample chosen as the sticking group's representative."""
    kept: bool
    """True if the group that stuck before (or a part of it) keeps sticking."""
    tie: bool = False
    """True if the tie rule decided (see the module docstring, Ties): the force the
    held group needs equals its capacity, two parts of a group that split could hold
    equally well, or the kinetic median split the weight evenly, each to
    :data:`TIE_TOLERANCE` of the friction scale."""
    chosen: bool = True
    """False if :attr:`held` was named by order, not by the forces: a group found by the
    kinetic median whose two largest normal forces tie (both feet carrying W/2)."""


def _group(d: np.ndarray, k: int) -> np.ndarray:
    scale = 1e-15 + 1e-9 * float(np.max(np.abs(d), initial=0.0))
    return np.abs(d - d[k]) <= scale


def _stick_force(d, normal_kinetic, group, push) -> float:
    """Tangential force the sticking ``group`` must carry (along +x) when every other
    contact slides with kinetic friction against its slip ``u + d_i``, ``u = -d_group``.

    Along the ground: sum of friction forces = push (the weight's pull down the slope
    along -x is -push); a sliding contact carries ``-mu_k N sign(slip)``.
    """
    u = -float(np.mean(d[group]))
    others = ~group
    return push + float(np.sum(normal_kinetic[others] * np.sign(u + d[others])))


def _still_sticking(d: np.ndarray, wk: np.ndarray, ws: np.ndarray, held: int, push: float):
    """The group of ``held`` (:func:`_group`) as a list of booleans, the force it needs
    (:func:`_stick_force`) and its static capacity ``sum ws``. The same arithmetic in
    floats: a gait asks it at every substep, for a dozen contacts, where each numpy call
    costs more than its arithmetic."""
    dl = d.tolist()
    scale = 1e-15 + 1e-9 * max(map(abs, dl), default=0.0)
    ref = dl[held]
    mask = [abs(x - ref) <= scale for x in dl]
    members = [x for x, m in zip(dl, mask, strict=True) if m]
    u = -sum(members) / len(members)
    need = push
    capacity = 0.0
    for x, m, k, c in zip(dl, mask, wk.tolist(), ws.tolist(), strict=True):
        if m:
            capacity += c
        else:
            slip = u + x
            need += k * ((slip > 0) - (slip < 0))  # np.sign: -1, 0, +1
    return mask, need, capacity


def _kept_part(d, wk, ws, rows: list[int], push: float, representative: bool = True):
    """Whether the group that stuck before keeps sticking: ``(row, mask, tie)``, or
    ``(None, None, tie)`` if it does not (``tie``: because two of its parts tie).

    ``rows`` stand for the group's contacts, its representative first (the contact that
    held before the others joined it, or the heaviest). Where they still share one shape
    slip, the group keeps sticking while the force it needs is within its capacity, to
    :data:`TIE_TOLERANCE` of the friction scale (equality admits sticking). Where they
    no longer do, the group has split: the representative's part keeps sticking on the
    same terms; if another part could hold with the same margin ``capacity - |need|``
    (to the same tolerance), it still does where it is the contact that held before
    (static friction persists), and no part is preferred where it was named by order
    (``representative`` False).
    """
    tol = TIE_TOLERANCE * sum(ws.tolist())  # mu_s W: the friction scale
    parts = []
    for r in rows:
        if not any(p[1][r] for p in parts):
            mask, need, capacity = _still_sticking(d, wk, ws, r, push)
            parts.append((r, mask, capacity - abs(need), need, capacity))
    r, mask, margin, need, capacity = parts[0]
    # the rule before ties were judged (1e-12 relative), then the tie band beyond it
    if not (abs(need) <= capacity * (1 + 1e-12) or abs(need) <= capacity + tol):
        return None, None, False
    if any(abs(p[2] - margin) <= tol for p in parts[1:]):
        return (r, mask, True) if representative else (None, None, True)
    return r, mask, abs(margin) <= tol


def stick_slip_shift(
    slips: np.ndarray,
    normal: np.ndarray,
    mu_kinetic: np.ndarray,
    mu_static: np.ndarray,
    push: float = 0.0,
    held: int | Sequence[int] | None = None,
    at_rest: bool = False,
    representative: bool = True,
) -> StickSlip:
    """Rigid shift of one quasi-static increment under Coulomb stick-slip friction.

    Parameters
    ----------
    slips
        ``d_i``: displacement of each contact's material point from the shape change
        alone, m.
    normal
        Normal force ``N_i`` on each contact, N.
    mu_kinetic, mu_static
        Coefficients per contact (``mu_static >= mu_kinetic``).
    push
        The weight's pull down the slope, ``W sin(theta)``, N (+x uphill).
    held
        Index of the contact that stuck in the previous increment (its group keeps
        sticking while the force it needs stays within ``mu_s N`` of the group), or
        one index per contact of a group that stuck together, its representative
        first (if their slips now differ, the group has split: the representative's
        part keeps sticking unless another part ties with it in margin), or None.
        Ties are decided by the stated rule (:data:`TIE_TOLERANCE`; the module
        docstring, Ties).
    at_rest
        True if the body is at rest (no increment before): when kinetic friction
        cannot hold it on the slope, any group that static friction can hold
        sticks (the one with the most margin).
    representative
        False if ``held[0]`` was named by order (:attr:`StickSlip.chosen`): where the
        group splits into parts that tie, none is then preferred.

    Returns
    -------
    StickSlip
        ``shift = -d`` of the sticking group, or the kinetic weighted median when the
        group breaks loose, or +-inf when the robot slides down the slope; ``tie``
        says the tie rule decided.

    Examples
    --------
    Two contacts pulled together, the lighter one (N = 1) sticking before; it needs
    mu_k N_A = 0.3 * 2 = 0.6 and holds up to mu_s N_B = 0.7:

    >>> r = stick_slip_shift(np.array([0.1, -0.1]), np.array([2.0, 1.0]),
    ...                      np.array([0.3, 0.3]), np.array([0.7, 0.7]), held=1)
    >>> round(r.shift, 12), r.kept
    (0.1, True)
    """
    d = np.asarray(slips, dtype=float)
    n = np.asarray(normal, dtype=float)
    wk = np.asarray(mu_kinetic, dtype=float) * n
    ws = np.asarray(mu_static, dtype=float) * n
    split_tie = False
    if held is not None:
        rows = [int(held)] if np.ndim(held) == 0 else [int(r) for r in held]
        row, group, tie = _kept_part(d, wk, ws, rows, push, representative)
        if row is not None:
            return StickSlip(-float(d[row]), np.array(group), row, True, tie, representative)
        split_tie = tie
    u, median_tie = _kinetic_median(d, wk, push)
    tie = split_tie or median_tie
    if math.isfinite(u):
        # the kinetic median is an equilibrium of the stick-slip problem too: its group
        # needs at most mu_k N <= mu_s N (a tie in the middle has no sticking contact)
        # (in floats, as _still_sticking; k is numpy's argmax: the first largest force)
        dl = d.tolist()
        scale = 1e-15 + 1e-9 * max(map(abs, dl), default=0.0)
        stick = [abs(u + x) <= scale for x in dl]
        forces = [f if m else -1.0 for f, m in zip(n.tolist(), stick, strict=True)]
        k = max(range(len(forces)), key=forces.__getitem__) if any(stick) else None
        # named by order if another sticking point carries as much, to the tie tolerance
        top = sorted(forces)[-2:]
        chosen = not (len(top) == 2 and top[0] >= top[1] - TIE_TOLERANCE * sum(n.tolist()))
        return StickSlip(u, np.array(stick, dtype=bool), k, False, tie, chosen)
    if at_rest:
        best, best_ratio = None, math.inf
        for k in np.unique(np.round(d, 15), return_index=True)[1]:
            group = _group(d, int(k))
            capacity = float(np.sum(ws[group]))
            need = abs(_stick_force(d, wk, group, push))
            if capacity > 0 and need <= capacity * (1 + 1e-12) and need / capacity < best_ratio:
                best, best_ratio = int(k), need / capacity
        if best is not None:
            group = _group(d, best)
            held_k = int(np.argmax(np.where(group, n, -1.0)))
            return StickSlip(-float(d[held_k]), group, held_k, False, tie)
    return StickSlip(u, np.zeros(d.size, dtype=bool), None, False, tie)
