"""Repairs: the topology changes that remove one complementarity violation.

Private module. :func:`repairs` maps a :class:`~piezocrawl._topology.Violation`
to candidate topologies, the likeliest first; :mod:`piezocrawl._search` tries
them depth first.

Why this module is long: each repair is one violation's or one failure's rule, with
the stress cases that chose it beside it (2026-12-24: :func:`midway_point`, the
clamped strips without gravity, five of issue #10's failures; :func:`seated_beside`,
three (#8008, #42652, #93956); :func:`pinned_reach`, four (#96173, #24349, #26302,
#42206), each case failing again with its repair removed; :func:`off_junctions`, a flat ending on a
junction's node, stress #77322 67 -> 3 topologies); the search reads them as one table
(``_REPAIRS``), and apart, a rule's cases would lie away from the rules it is tried
beside.
"""

from __future__ import annotations

import numpy as np

from . import _beam
from ._beam import CLAMPED, END_KINDS, FLAT, POINT, TIP, Feature, PieceTable
from ._topology import (
    BUMP_FLAT_SHARE,
    Tolerances,
    Violation,
    ViolationKind,
    bump_edges,
    detach_free_end,
    junction_between,
    normalize,
    with_feature,
)


def repairs(
    features: list[Feature], problem: Violation, tab: PieceTable, tol: Tolerances
) -> list[list[Feature]]:
    """Topology changes that remove a complementarity violation, the likeliest first
    (empty: no repair is known)."""
    return _REPAIRS[problem.kind](list(features), problem.x, tab, tol)


CHAIN_POINTS = 3
"""Consecutive touch points around a penetration read as a flat being approximated
one point at a time (:func:`speculative_repairs`)."""


def speculative_repairs(
    features: list[Feature], problem: Violation, tab: PieceTable, tol: Tolerances
) -> list[list[Feature]]:
    """Topologies worth one Newton solve before the repairs of :func:`repairs`, but
    not worth the search's alternatives when Newton fails on them (empty: none).

    A penetration between two of :data:`CHAIN_POINTS` or more consecutive touch
    points: a strip lying flat over a stretch, approached one touch point at a time,
    dips between every two points by less each time (each new point about halves the
    spacing; on the paper robot a flat of 9 cm took a chain of 20 points, one topology
    each, 1.4 s). The chain and the penetration as one flat region, cut at each
    junction inside it at the bump's exact edges (:func:`flat_with_bumps`), is the
    flat that chain converges to.
    """
    if problem.kind != ViolationKind.BELOW:
        return []
    x = problem.x
    i = next((k for k, f in enumerate(features) if f.a > x), None)
    if i is None or i == 0 or features[i].kind != POINT or features[i - 1].kind != POINT:
        return []
    lo, hi = i - 1, i
    while lo > 0 and features[lo - 1].kind == POINT:
        lo -= 1
    while hi + 1 < len(features) and features[hi + 1].kind == POINT:
        hi += 1
    if hi - lo + 1 < CHAIN_POINTS:
        return []
    flat = Feature(FLAT, features[lo].a, features[hi].a)
    merged = [*features[:lo], flat, *features[hi + 1 :]]
    cut = flat_with_bumps(tab, merged, tol)
    clamped = any(f.kind == CLAMPED for f in features)
    if cut is None and not clamped and junction_between(tab, flat.a, flat.b, tol.moment):
        # a flat over a junction never passes: a bump did not fit (40 actuators: a
        # chain of every touch point of the strip, one Newton solve lost per search;
        # clamped strips keep the guess: tests/test_limit.py's #4132 else ends with a
        # flat 0.2 um short of its clamp, certified but not the recorded answer)
        return []
    return [cut if cut is not None else merged]


def _close(feats, x, tab, tol):
    """Contacts a hair apart merge; a contact a hair short of a free end (``x`` the end,
    no clamp there: ``_topology._short_of_free_end``) reaches it, a flat as a flat, a
    touch point as a tip."""
    out = normalize(tab, feats, tol.close_repair_gap)
    if (x == tab.x0 or x == tab.x1) and not any(f.a == x and f.kind == CLAMPED for f in out):
        for i, f in enumerate(out):
            gap = f.a - x if x == tab.x0 else x - f.b
            if f.kind in END_KINDS or not 0.0 < gap < tol.close_repair_gap:
                continue
            if f.kind == FLAT:
                out[i] = Feature(FLAT, x, f.b) if x == tab.x0 else Feature(FLAT, f.a, x)
            else:
                del out[i]
                out = [f for f in out if not (f.kind == TIP and f.a == x)]
                out = normalize(tab, [*out, Feature(TIP, x, x)], tol.close_repair_gap)
            break
    return [out]


def _pull(feats, x, tab, tol):
    """A pulling touch point or tip lets go; a flat region pulling at an edge shrinks
    to a touch point at its middle."""
    for i, f in enumerate(feats):
        if f.kind in (POINT, TIP) and abs(f.a - x) < tol.same_position:
            del feats[i]
            return [feats]
        if f.kind == FLAT and (
            abs(f.a - x) < tol.same_position or abs(f.b - x) < tol.same_position
        ):
            mid = 0.5 * (f.a + f.b)
            feats[i] = Feature(POINT, mid, mid)
            return [feats]
    return []


def _below(feats, x, tab, tol):
    """A penetration becomes a contact: a tip at an end, a wider touch point next to
    one, or a new touch point."""
    if x <= tab.x0 + tol.at_end:
        return [with_feature(feats, TIP, tab.x0)]
    if x >= tab.x1 - tol.at_end:
        return [with_feature(feats, TIP, tab.x1)]
    # next to an existing touch point: the touch point becomes a flat region,
    # unless a junction lies between them (a flat region cannot hold one)
    for i, f in enumerate(feats):
        if (
            f.kind == POINT
            and abs(f.a - x) < tol.neighbourhood
            and not junction_between(tab, min(f.a, x), max(f.a, x), tol.moment)
        ):
            return _below_near_point(feats, i, x, tab, tol)
    first = with_feature(feats, POINT, x)
    midway = midway_point(feats, x, tab)
    last = [] if midway is None else [midway]
    across = across_overhang_junction(tab, feats, tol)
    if across is not None:
        # tried second: the outermost touch point cannot stay where the overhang
        # beside it curls into the ground
        return [first, with_feature(across, POINT, x), *last]
    if any(f.kind == CLAMPED for f in feats) and all(f.kind in END_KINDS for f in feats):
        # the first touch point of a clamped strip: its moment-continuity residual
        # can be stationary at the deepest penetration (a strip clamped flat and
        # curled down over l touches at 1.5 l, dips deepest at 3 l, where the
        # residual's slope vanishes), so Newton started there wanders off; the
        # roots of the one-point residual, found by a scan, start it at the answer
        roots = single_contact_roots(tab, feats, x, tol)
        return [with_feature(feats, POINT, r) for r in roots] + [first]
    return [first, *last]


def midway_point(feats: list[Feature], x: float, tab: PieceTable) -> list[Feature] | None:
    """Without gravity (so clamped: an unclamped strip rests), a penetration at ``x``
    repaired by a new touch point midway between ``x`` and the nearest touch point;
    None with gravity or without a touch point. Tried last: a last resort.

    Without gravity nothing but the contacts and the clamps loads the strip, and where
    a touch point holds a straight or nearly straight stretch (kappa0 zero or
    sub-volt), the strip beyond it runs straight to a junction and dips a few tenths of
    a micrometre just past it, where the next piece curls up (stress #24191, #30294,
    #30408, #73535 at seed 0, clamped right), or dips inside a straight piece next to
    a clamp (#54712, clamped both). A touch point at the dip, or across the junction,
    makes Newton run the two points together (StepRejected, ContactsCollide) or not
    converge; the exact second contact lies tens of mm from the dip, and Newton
    started midway converges in 4-8 iterations (0.01-0.1 mm from where it started)."""
    if tab.g != 0.0:
        return None
    points = [f.a for f in feats if f.kind == POINT]
    if not points:
        return None
    near = min(points, key=lambda p: abs(p - x))
    return with_feature(feats, POINT, 0.5 * (x + near))


def _below_near_point(feats, i: int, x: float, tab, tol):
    """Penetration at ``x`` near touch point ``i``: widen it into a flat region, or add
    a second touch point (beside it, or with it moved across a junction)."""
    f = feats[i]
    lo, hi = min(f.a, x), max(f.a, x)
    a = max(lo - tol.flat_pad, tab.x0)
    b = min(hi + tol.flat_pad, tab.x1)
    if junction_between(tab, a, lo, tol.moment):  # never pad across a junction
        a = lo
    if junction_between(tab, hi, b, tol.moment):
        b = hi
    as_flat = list(feats)
    as_flat[i] = Feature(FLAT, a, b)
    out = [as_flat, with_feature(feats, POINT, x)]
    # the touch point may belong just across a junction beyond it (where the
    # strip curls up): two touch points a few um either side of a junction
    # when gravity is weak or zero, and Newton does not cross the junction
    side = 1.0 if f.a > x else -1.0
    for k in range(1, len(tab.EI)):
        xj = tab.x[k]
        if 0 < side * (xj - f.a) < tol.neighbourhood and tab.moment_jumps[k] > tol.moment:
            across = list(feats)
            p = xj + side * tol.across_junction
            across[i] = Feature(POINT, p, p)
            out.append(with_feature(across, POINT, x))
            break
    return out


def _junction(feats, x, tab, tol):
    """A flat region over a junction is cut: first every junction at once, at the
    bumps' exact edges (:func:`~piezocrawl._topology.flat_with_bumps`), then this
    one: a bump at the junction, each side kept as a flat region if long enough, else
    dropped or kept as a touch point."""
    every = flat_with_bumps(tab, feats, tol)
    first = [every] if every is not None else []
    for i, f in enumerate(feats):
        if f.kind == FLAT and f.a < x < f.b:
            reach = bump_reach(tab, x)
            pinned = pinned_reach(tab, x, reach)
            if pinned is not None and f.a < x - pinned[0] and x + pinned[1] < f.b:
                cut = [Feature(FLAT, f.a, x - pinned[0]), Feature(FLAT, x + pinned[1], f.b)]
                first.insert(0, feats[:i] + cut + feats[i + 1 :])
            # the bump's exact reach either side (where the sections agree), capped
            # so each side keeps a tenth of the flat
            share = BUMP_FLAT_SHARE * (f.b - f.a)
            lo, hi = (min(r, share) for r in reach)
            left_ok = x - lo - f.a > lo
            right_ok = f.b - x - hi > hi
            end_l = Feature(TIP, tab.x0, tab.x0) if f.a <= tab.x0 else Feature(POINT, f.a, f.a)
            end_r = Feature(TIP, tab.x1, tab.x1) if f.b >= tab.x1 else Feature(POINT, f.b, f.b)
            flat_l = Feature(FLAT, f.a, x - lo)
            flat_r = Feature(FLAT, x + hi, f.b)
            # a side too short for a flat region is either left to the bump or kept
            # as a touch point at the flat's end: both are tried
            dropped = [g for g, ok in ((flat_l, left_ok), (flat_r, right_ok)) if ok]
            kept = [flat_l if left_ok else end_l, flat_r if right_ok else end_r]
            out = first
            for new in (*seated_beside(f, x, (left_ok, right_ok), (flat_l, flat_r), tol),
                        dropped or [end_l, end_r], kept):
                cand = feats[:i] + new + feats[i + 1 :]
                if cand not in out:
                    out.append(cand)
            return out
    return first


def seated_beside(f: Feature, x: float, ok: tuple, flats: tuple, tol) -> list:
    """A flat ``f`` over the junction at ``x`` with exactly one side too short to keep
    (``ok``): that side as a touch point seated just beside the junction
    (``tol.across_junction`` off it, where the lifted piece beyond comes down onto the
    bump), the other side's flat from ``flats``; [] otherwise. Tried before the short
    side dropped or kept at the flat's end: from those, Newton does not converge on a
    strip clamped both ends whose flat ran 0.5 mm past a junction (stress #8008 at
    seed 0: the exact touch point lies 16 um left of the junction, the flat 7.6 mm
    right of it; Newton from this start converges in 10 iterations)."""
    left_ok, right_ok = ok
    if left_ok == right_ok:
        return []
    if not left_ok and f.a < x - tol.across_junction:
        p = x - tol.across_junction
        return [[Feature(POINT, p, p), flats[1]]]
    if not right_ok and x + tol.across_junction < f.b:
        p = x + tol.across_junction
        return [[flats[0], Feature(POINT, p, p)]]
    return []


def _flat_end(feats, x, tab, tol):
    """A flat region reaching a free end with a moment detaches from it."""
    side = "left" if x <= tab.x0 else "right"
    for i, f in enumerate(feats):
        if f.kind == FLAT and (f.a <= tab.x0 if side == "left" else f.b >= tab.x1):
            feats[i : i + 1] = detach_free_end(tab, f, side)
            return [sorted(feats, key=lambda g: (g.a, g.b))]
    return []


_REPAIRS = {
    ViolationKind.CLOSE: _close,
    ViolationKind.PULL: _pull,
    ViolationKind.BELOW: _below,
    ViolationKind.JUNCTION: _junction,
    ViolationKind.FLAT_END: _flat_end,
}


def across_overhang_junction(
    tab: PieceTable, features: list[Feature], tol: Tolerances
) -> list[Feature] | None:
    """The features with an outermost touch point moved across a junction, if needed.

    Beyond the outermost touch point nothing but the free overhang's own weight acts,
    so without gravity M = 0 and y'' = kappa0 there: where kappa0 < 0 beside the point
    the overhang curls into the ground at once, and the point belongs just across the
    nearest junction on the overhang's side beyond which kappa0 >= 0 (a clamped strip
    with #4 and #5 curled down and #3 curled up touches 0.5 mm inside #3).
    """
    if tab.g != 0.0:
        return None
    body = [i for i, f in enumerate(features) if f.kind not in END_KINDS]
    ends = {f.a for f in features if f.kind in END_KINDS}
    if not body:
        return None
    curls_down = [m > tol.moment for m in tab.flat_moments]  # EI kappa0 < -m_tol
    for i, side, x_end in ((body[0], -1.0, tab.x0), (body[-1], 1.0, tab.x1)):
        f = features[i]
        if f.kind != POINT or x_end in ends:
            continue
        j = tab.piece_at(f.a + side * tol.beside)
        if not curls_down[j]:
            continue
        step = -1 if side < 0 else 1
        k = j
        while 0 <= k + step < len(tab.EI) and curls_down[k + step]:
            k += step
        if not 0 <= k + step < len(tab.EI):
            continue
        xj = tab.x[k] if side < 0 else tab.x[k + 1]
        p = xj + side * tol.across_junction
        out = list(features)
        out[i] = Feature(POINT, p, p)
        return out
    return None


def single_contact_roots(
    tab: PieceTable,
    ends: list[Feature],
    near: float,
    tol: Tolerances,
    n_grid: int = 200,
    most: int = 3,
) -> list[float]:
    """Positions p where ``ends`` plus one touch point at p satisfies moment continuity.

    The residual M(p-) - M(p+) is continuous in p: a scan over a grid (every piece
    boundary included) brackets its sign changes, Brent refines them. The ``most``
    roots nearest to ``near`` are returned, nearest first.
    """
    from scipy.optimize import brentq

    x0, x1 = tab.x0, tab.x1
    grid = np.unique(
        np.concatenate(
            [np.linspace(x0 + tol.scan_gap, x1 - tol.scan_gap, n_grid), list(tab.x[1:-1])]
        )
    )

    def residual(p: float) -> float:
        return _beam.residuals(tab, with_feature(ends, POINT, p))[0][0]

    values = [residual(float(p)) for p in grid]
    roots = []
    for a, b, ra, rb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True):
        if ra == 0.0:
            roots.append(float(a))
        elif ra * rb < 0:
            roots.append(brentq(residual, float(a), float(b), xtol=1e-15, rtol=1e-15))
    return sorted(roots, key=lambda r: abs(r - near))[:most]


def reseat_bumps(tab: PieceTable, features: list[Feature], tol: Tolerances,
                 edges: bool = False):
    """The features with every junction bump between two contacts moved to its exact
    edges (:func:`bump_reach`), or None if none moves by more than ``tol.merge_gap``.

    A bump is the gap between two neighbouring body features with exactly one
    junction in it (``edges``: or on the edge of one of them, where a coarse QP's flat
    ends at the junction's node); an edge is moved only where the feature keeps a
    positive extent (a touch point beside a bump is not widened).
    """
    out = list(features)
    moved = False
    body = [i for i, f in enumerate(out) if f.kind not in END_KINDS]
    for i, j in zip(body[:-1], body[1:], strict=True):
        f, g = out[i], out[j]
        inside = [
            k
            for k in range(1, len(tab.EI))
            if (f.b <= tab.x[k] <= g.a if edges else f.b < tab.x[k] < g.a)
            and tab.moment_jumps[k] > tol.moment
        ]
        if len(inside) != 1:
            continue
        xj = tab.x[inside[0]]
        left, right = bump_reach(tab, xj)
        if f.kind == FLAT and f.a < xj - left and abs(f.b - (xj - left)) > tol.merge_gap:
            out[i] = f = Feature(FLAT, f.a, xj - left)
            moved = True
        if g.kind == FLAT and xj + right < g.b and abs(g.a - (xj + right)) > tol.merge_gap:
            out[j] = Feature(FLAT, xj + right, g.b)
            moved = True
    return out if moved else None


OFF_JUNCTION_SHARE = 0.1
"""Share of its length by which :func:`off_junctions` moves a flat's edge off a
junction's node into the flat (stress #77322 at seed 0: Newton fails on a flat
[-5.1, 50.0] mm ending on the junction at 50 mm, where the moment jumps, and
converges from any edge 1-12 mm inside it to the certified 42.07 mm; the search
otherwise chained touch points for 60 topologies). Not a flat with both edges on nodes
(a QP's flat over whole pieces): moved in at both ends, stress #12484 took 108
topologies instead of 36."""


def off_junctions(tab: PieceTable, features: list[Feature], tol: Tolerances):
    """The features with every flat edge that lies on a junction's node (within
    ``tol.merge_gap``, where the moment jumps by more than ``tol.moment``, not on a
    strip's end) moved into the flat by :data:`OFF_JUNCTION_SHARE` of its length, unless
    the flat's other edge lies on one too; None if no edge moves. A coarse QP's flat
    ends at a node, and an edge exactly where the curvature jumps leaves Newton a
    residual with a kink under it."""
    nodes = [tab.x[k] for k in range(1, len(tab.EI)) if tab.moment_jumps[k] > tol.moment]

    def on_node(x: float) -> bool:
        return x not in (tab.x0, tab.x1) and any(abs(x - xj) <= tol.merge_gap for xj in nodes)

    out, moved = [], False
    for f in features:
        if f.kind == FLAT and f.b > f.a:
            step = OFF_JUNCTION_SHARE * (f.b - f.a)
            if on_node(f.a) and on_node(f.b):
                out.append(f)
                continue
            a = f.a + step if on_node(f.a) else f.a
            b = f.b - step if on_node(f.b) else f.b
            if (a, b) != (f.a, f.b):
                f, moved = Feature(FLAT, a, b), True
        out.append(f)
    return out if moved else None


def flat_with_bumps(tab: PieceTable, features: list[Feature], tol: Tolerances):
    """The topology of a strip lying flat but for a bump at each junction: neighbouring
    contacts with no junction between them merged into one flat region, every flat cut
    at each junction inside it at the bump's exact edges (:func:`bump_reach`), a flat
    reaching a free end with a moment detached from it (:func:`detach_free_end`).

    The answer when the voltages are small (sub-volt: bumps a tenth of a millimetre
    wide, far apart), where repairing one junction at a time leaves the others, and
    the spurious gaps a coarse start left, to Newton, which converges on a flat over a
    junction. Only gaps shorter than ``tol.neighbourhood`` are merged (a longer one is
    a lifted stretch, not a start's artefact). None if that is the topology already,
    or a bump does not fit.
    """
    ends = [f for f in features if f.kind in END_KINDS]
    body = [f for f in features if f.kind not in END_KINDS]
    if not body:
        return None
    merged = [body[0]]
    for g in body[1:]:
        f = merged[-1]
        if g.a - f.b < tol.neighbourhood and not junction_between(tab, f.b, g.a, tol.moment):
            merged[-1] = Feature(FLAT, f.a, g.b)
        else:
            merged.append(g)
    cut: list[Feature] = []
    for f in merged:
        a = f.a
        for k in range(1, len(tab.EI)):
            xj = tab.x[k]
            if f.kind == FLAT and a < xj < f.b and tab.moment_jumps[k] > tol.moment:
                left, right = bump_reach(tab, xj)
                if xj - left <= a or xj + right >= f.b:
                    return None  # the bump is wider than the flat it cuts
                cut.append(Feature(FLAT, a, xj - left))
                a = xj + right
        cut.append(Feature(f.kind, a, f.b) if f.kind == FLAT else f)
    fixed = {e.a for e in ends if e.kind == CLAMPED}
    for side, x_end in (("left", tab.x0), ("right", tab.x1)):
        i = 0 if side == "left" else len(cut) - 1
        f = cut[i]
        reaches = f.a <= x_end if side == "left" else f.b >= x_end
        if f.kind == FLAT and reaches and x_end not in fixed:
            j = tab.piece_at(x_end) if side == "left" else tab.piece_left_of(x_end)
            if abs(tab.flat_moments[j]) > tol.moment:
                cut[i : i + 1] = detach_free_end(tab, f, side)
    # an end the detached flat gives a tip keeps one feature there (normalize keeps
    # the first of each end)
    out = normalize(tab, cut + ends, tol.merge_gap)
    return None if out == features else out


PAYLOAD_EDGE_SHARE = 0.01
"""A payload inside a junction bump's reach pins the bump's edge just outside it
(:func:`bump_reach`): the edge starts this share of the way from the payload to
where it would be without it."""


def pinned_reach(tab: PieceTable, x: float, reach: tuple[float, float]
                 ) -> tuple[float, float] | None:
    """``reach``, :func:`bump_reach` of the junction at ``x``, where a payload pins one
    side of its bump and not the other, with the free side cut back to the pinned side's
    reach; None otherwise.

    Pinned, the bump is shorter on both sides: stress #96173 at seed 0 (clamped both
    ends, 19.8 g 0.32 mm right of a junction whose bump would reach 0.74 mm left and
    0.34 mm right): the exact bump runs from 0.16 mm left of the junction to 1.6 um
    beyond the payload, and Newton started at the unpinned 0.74 mm does not converge,
    the search then spending its budget (132 topologies, NoEquilibriumError); started
    at 0.32 mm it converges in 8 iterations. Tried first by the junction's repair, where
    it applies (a flat over a junction with one side of its bump pinned)."""
    free = bump_edges(tab, x)
    pinned = [r < e for r, e in zip(reach, free, strict=True)]
    if pinned[0] == pinned[1]:
        return None
    if pinned[1]:
        return min(reach[0], reach[1]), reach[1]
    return reach[0], min(reach[0], reach[1])


def bump_reach(tab: PieceTable, x: float) -> tuple[float, float]:
    """How far the bump at a junction at ``x`` reaches to its left and its right:
    :func:`~piezocrawl._topology.bump_edges`, each side cut back to just beyond the
    nearest payload inside it.

    A payload near a junction pins the strip: the bump cannot end beyond it (the
    payload's weight, far above the bump's own ground forces, would push the strip
    below the ground there), so the flat region's edge sits a few um beyond the payload
    (stress #7757 at seed 0: 10 g 0.51 mm left of a junction whose bump reaches 0.88 mm;
    the exact edge 4.9 um beyond the payload, where a start at the bump's own edges
    cycled over touch points until the limit case took over)."""
    out = []
    for side, reach in zip((-1.0, 1.0), bump_edges(tab, x), strict=True):
        near = [
            abs(xk - x)
            for xk, m in zip(tab.x, tab.mass, strict=True)
            if m > 0.0 and 0.0 < side * (xk - x) < reach
        ]
        d = min(near, default=reach)
        out.append(d + PAYLOAD_EDGE_SHARE * (reach - d))
    return out[0], out[1]
