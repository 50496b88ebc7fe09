"""Contact topologies: their proposal from the QP, their checks, repairs and the search.

Private module. A *topology* is a list of :class:`Feature` (touch points, flat
regions, tips, clamps), left to right. :func:`topology_from_qp` proposes one from
the discretised solution; :func:`_exact` solves its exact conditions
(:mod:`piezocrawl._beam`), checks complementarity on the exact solution and
repairs the topology until the checks pass.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import PPoly

from . import _beam
from ._beam import Feature, NewtonFailure, PieceTable
from ._qp import QPResult

__all__ = ["Feature"]


def bump_half_width(tab: PieceTable, x: float) -> float:
    """Estimated half-width of the bump at a junction at ``x`` where -EI kappa0 jumps.

    Gravity must build up the moment jump dM over the bump: l ~ sqrt(2 dM / (q g)).
    """
    k = tab.piece_at(x + 1e-12)
    dm = abs(tab.EI[k] * tab.kappa[k] - tab.EI[k - 1] * tab.kappa[k - 1])
    qg = max(tab.g * min(tab.q[k], tab.q[k - 1]), 1e-300)
    return 0.25 * math.sqrt(2 * dm / qg)


def detach_free_end(tab: PieceTable, flat: Feature, side: str | None = None) -> list[Feature]:
    """Features replacing a flat region that runs into a free end where kappa0 != 0.

    A flat region has M = -EI kappa0, a free end M = 0, so the end cannot lie flat: a
    concave-up end lifts off over about sqrt(2 |M| / (q g)) (the clamped-actuator
    formula); a concave-down end presses its tip down and lifts behind it.
    """
    at_left = flat.a <= tab.x0 if side is None else side == "left"
    x_end = tab.x0 if at_left else tab.x1
    j = tab.piece_at(x_end if at_left else x_end - 1e-12)
    m = tab.EI[j] * tab.kappa[j]
    q = max(tab.q[j], 1e-300)
    # overhang that gravity needs to build |m| up: q g d^2/2 + m_end g d = |m| (erratum 8)
    mu = (tab.mass[0] if at_left else tab.mass[-1]) / q
    d = -mu + math.sqrt(mu * mu + 2 * abs(m) / max(tab.g * q, 1e-300))
    extent = flat.b - flat.a
    out: list[Feature] = []
    if m < 0 and at_left:  # concave down at the left end: the tip touches
        out.append(Feature("tip", tab.x0, tab.x0))
    if d < 0.8 * extent:
        out.append(
            Feature("flat", flat.a + d, flat.b) if at_left else Feature("flat", flat.a, flat.b - d)
        )
    else:
        mid = flat.b if at_left else flat.a
        out.append(Feature("point", mid, mid))
    if m < 0 and not at_left:
        out.append(Feature("tip", tab.x1, tab.x1))
    return out


def normalize(tab: PieceTable, features: list[Feature], merge_gap: float) -> list[Feature]:
    """Sort features and merge those that overlap or nearly touch into flat regions."""
    ends = [f for f in features if f.kind in ("tip", "clamp")]
    body = sorted((f for f in features if f.kind not in ("tip", "clamp")), key=lambda f: f.a)
    merged: list[Feature] = []
    for f in body:
        if merged and f.a - merged[-1].b < merge_gap:
            prev = merged.pop()
            f = Feature("flat", min(prev.a, f.a), max(prev.b, f.b))
        merged.append(f)
    out = []
    for e in ends:
        x = e.a
        near = [m for m in merged if abs(m.a - x) < merge_gap or abs(m.b - x) < merge_gap]
        if e.kind == "tip" and near:
            # the tip is part of a contact that reaches the end: extend it there
            m = near[0]
            merged[merged.index(m)] = Feature("flat", min(m.a, x), max(m.b, x))
            continue
        if e.kind == "clamp":
            for m in near:
                merged[merged.index(m)] = Feature("flat", min(m.a, x), max(m.b, x))
        out.append(e)
    feats = merged + out
    left = [f for f in feats if f.kind in ("tip", "clamp") and f.a == tab.x0]
    right = [f for f in feats if f.kind in ("tip", "clamp") and f.a == tab.x1]
    mid = [f for f in feats if f not in left and f not in right]
    return left[:1] + sorted(mid, key=lambda f: f.a) + right[:1]


def topology_from_qp(
    tab: PieceTable, qp: QPResult, clamp_left: bool, clamp_right: bool, force_scale: float
) -> list[Feature]:
    """Contact features suggested by the discretised solution.

    ``force_scale`` is the force below which a nodal force is noise (relative 1e-6):
    the weight, or without gravity a force the natural curvature can produce.
    """
    nodes, f = qp.nodes, qp.force
    n = nodes.size
    scale = max(force_scale, float(np.max(f)) if f.size else 0.0, 1e-300)
    # a node is on the ground if it carries force or sits within a hair of the ground
    # (nodal heights of a few nm between contacts are discretisation noise)
    y_tol = max(1e-5 * float(np.max(qp.y)), 1e-12)
    contact = (f > 1e-6 * scale) | (qp.y < y_tol)
    if clamp_left:
        contact[0] = True
    if clamp_right:
        contact[-1] = True
    moments = np.abs(np.asarray(tab.EI) * np.asarray(tab.kappa))
    m_tol = 1e-9 * max(float(moments.max()), force_scale * (tab.x1 - tab.x0), 1e-12)
    junction_x = []
    for k in range(1, len(tab.EI)):
        dm = abs(tab.EI[k] * tab.kappa[k] - tab.EI[k - 1] * tab.kappa[k - 1])
        if dm > m_tol:
            junction_x.append(tab.x[k])
    features: list[Feature] = []
    runs = []
    i = 0
    while i < n:
        if contact[i]:
            j = i
            while j + 1 < n and contact[j + 1]:
                j += 1
            runs.append((i, j))
            i = j + 1
        else:
            i += 1
    for i, j in runs:
        # split a run at every junction where the flat moment -EI kappa0 would jump
        cuts = [x for x in junction_x if nodes[i] < x < nodes[j]]
        sub = []
        start = i
        for xj in cuts:
            # leave out the bump the junction needs (at least one node each side)
            pad = max(bump_half_width(tab, xj), 1e-9)
            lo_k = int(np.searchsorted(nodes, xj - pad, side="right")) - 1
            hi_k = int(np.searchsorted(nodes, xj + pad, side="left"))
            k = int(np.argmin(np.abs(nodes - xj)))
            lo_k, hi_k = min(lo_k, k - 1), max(hi_k, k + 1)
            if lo_k >= start:
                sub.append((start, lo_k))
            start = hi_k
        if start <= j:
            sub.append((start, j))
        for a, b in sub:
            at_left = a == 0
            at_right = b == n - 1
            if at_left and clamp_left:
                features.append(Feature("clamp", tab.x0, tab.x0))
                if b > a:
                    features.append(Feature("flat", tab.x0, float(nodes[b])))
                continue
            if at_right and clamp_right:
                if b > a:
                    features.append(Feature("flat", float(nodes[a]), tab.x1))
                features.append(Feature("clamp", tab.x1, tab.x1))
                continue
            if at_left and b == a:
                features.append(Feature("tip", tab.x0, tab.x0))
                continue
            if at_right and b == a:
                features.append(Feature("tip", tab.x1, tab.x1))
                continue
            if at_left or at_right:
                flat = Feature("flat", float(nodes[a]), float(nodes[b]))
                j = tab.piece_at(tab.x0 if at_left else tab.x1 - 1e-12)
                m_end = abs(tab.EI[j] * tab.kappa[j])
                # a free end cannot lie flat unless kappa0 = 0 there
                if m_end > m_tol:
                    features.extend(detach_free_end(tab, flat))
                else:
                    features.append(flat)
            elif b - a >= 2:
                features.append(Feature("flat", float(nodes[a]), float(nodes[b])))
            else:
                w = f[a : b + 1]
                x = (
                    float(np.sum(w * nodes[a : b + 1]) / np.sum(w))
                    if np.sum(w) > 0
                    else float(np.mean(nodes[a : b + 1]))
                )
                features.append(Feature("point", x, x))
    # a clamp holds its end whatever the QP's contact runs say (a run cut at a
    # junction next to the end would otherwise drop it)
    if clamp_left and not any(g.kind == "clamp" and g.a == tab.x0 for g in features):
        features.insert(0, Feature("clamp", tab.x0, tab.x0))
    if clamp_right and not any(g.kind == "clamp" and g.a == tab.x1 for g in features):
        features.append(Feature("clamp", tab.x1, tab.x1))
    return features


def _check(
    tab: PieceTable,
    features,
    spans,
    weight: float,
    length: float,
    y_tol: float,
    m_tol: float = 1e-12,
):
    """Complementarity problems of an exact solution, a list of (kind, x, value), and the
    solution's polynomials (:func:`_beam.shape_pieces`), which the result reuses."""
    problems = []
    solution = _beam.shape_pieces(tab, features, spans)
    breaks, yc, _ = solution
    poly = PPoly(yc, breaks, extrapolate=False)
    crit = poly.derivative().roots(extrapolate=False)
    crit = crit[np.isfinite(crit)]
    cand = np.concatenate([crit, breaks])
    yv = poly(cand)
    k = int(np.nanargmin(yv))
    if yv[k] < -y_tol:
        problems.append(("below", float(cand[k]), float(yv[k])))
    body = [f for f in features if f.kind not in ("tip", "clamp")]
    for f, g in zip(body[:-1], body[1:], strict=True):
        if g.a - f.b < 1e-6 * length:  # two contacts a hair apart are one contact
            problems.append(("close", float(f.b), float(g.a - f.b)))
    forces, _ = _beam.point_forces(tab, features, spans)
    f_tol = 1e-10 * max(weight, 1e-300)
    for x, f in forces:
        if f < -f_tol:
            problems.append(("pull", float(x), float(f)))
    for f in features:
        if f.kind == "flat":
            # every piece under a flat region must have the same -EI kappa0, and one
            # that reaches a free end must have none
            pieces = [k for k in range(len(tab.EI)) if tab.x[k] < f.b and tab.x[k + 1] > f.a]
            moments = [-tab.EI[k] * tab.kappa[k] for k in pieces]
            for k1, m0, m1 in zip(pieces[1:], moments[:-1], moments[1:], strict=True):
                if abs(m1 - m0) > m_tol:
                    problems.append(("junction", float(tab.x[k1]), 0.0))
                    break
            clamped = {g.a for g in features if g.kind == "clamp"}
            if f.a <= tab.x0 and tab.x0 not in clamped and abs(moments[0]) > m_tol:
                problems.append(("flat_end", tab.x0, moments[0]))
            if f.b >= tab.x1 and tab.x1 not in clamped and abs(moments[-1]) > m_tol:
                problems.append(("flat_end", tab.x1, moments[-1]))
    return problems, solution


def _repairs(
    features: list[Feature], problem, tab: PieceTable, length: float, m_tol: float = 0.0
) -> list[list[Feature]]:
    """Topology changes that remove a complementarity violation, the likeliest first."""
    kind, x, _ = problem
    feats = list(features)
    if kind == "close":
        return [normalize(tab, feats, 2e-6 * length)]
    if kind == "pull":
        for i, f in enumerate(feats):
            if f.kind in ("point", "tip") and abs(f.a - x) < 1e-12:
                del feats[i]
                return [feats]
            if f.kind == "flat" and (abs(f.a - x) < 1e-12 or abs(f.b - x) < 1e-12):
                mid = 0.5 * (f.a + f.b)
                feats[i] = Feature("point", mid, mid)
                return [feats]
        return []
    if kind == "below":
        if x <= tab.x0 + 1e-12 * length:
            return [sorted(feats + [Feature("tip", tab.x0, tab.x0)], key=lambda f: f.a)]
        if x >= tab.x1 - 1e-12 * length:
            return [sorted(feats + [Feature("tip", tab.x1, tab.x1)], key=lambda f: f.a)]
        # next to an existing touch point: the touch point becomes a flat region,
        # unless a junction lies between them (a flat region cannot hold one)
        for i, f in enumerate(feats):
            if (
                f.kind == "point"
                and abs(f.a - x) < 0.02 * length
                and not _junction_between(tab, min(f.a, x), max(f.a, x), m_tol)
            ):
                lo, hi = min(f.a, x), max(f.a, x)
                pad = 1e-3 * length
                a = max(lo - pad, tab.x0)
                b = min(hi + pad, tab.x1)
                if _junction_between(tab, a, lo, m_tol):  # never pad across a junction
                    a = lo
                if _junction_between(tab, hi, b, m_tol):
                    b = hi
                as_flat = list(feats)
                as_flat[i] = Feature("flat", a, b)
                out = [as_flat, sorted(feats + [Feature("point", x, x)], key=lambda f: f.a)]
                # the touch point may belong just across a junction beyond it (where the
                # strip curls up): two touch points a few um either side of a junction
                # when gravity is weak or zero, and Newton does not cross the junction
                side = 1.0 if f.a > x else -1.0
                for k in range(1, len(tab.EI)):
                    xj = tab.x[k]
                    if 0 < side * (xj - f.a) < 0.02 * length and _junction_between(
                        tab, xj - 1e-12, xj + 1e-12, m_tol
                    ):
                        across = list(feats)
                        p = xj + side * 1e-4 * length
                        across[i] = Feature("point", p, p)
                        out.append(sorted(across + [Feature("point", x, x)], key=lambda f: f.a))
                        break
                return out
        first = sorted(feats + [Feature("point", x, x)], key=lambda f: f.a)
        across = _across_overhang_junction(tab, feats, length, m_tol)
        if across is not None:
            # tried second: the outermost touch point cannot stay where the overhang
            # beside it curls into the ground
            return [first, sorted(across + [Feature("point", x, x)], key=lambda f: f.a)]
        if any(f.kind == "clamp" for f in feats) and all(f.kind in ("tip", "clamp") for f in feats):
            # the first touch point of a clamped strip: its moment-continuity residual
            # can be stationary at the deepest penetration (a strip clamped flat and
            # curled down over l touches at 1.5 l, dips deepest at 3 l, where the
            # residual's slope vanishes), so Newton started there wanders off; the
            # roots of the one-point residual, found by a scan, start it at the answer
            roots = _single_contact_roots(tab, feats, x)
            return [sorted(feats + [Feature("point", r, r)], key=lambda f: f.a) for r in roots] + [
                first
            ]
        return [first]
    if kind == "junction":
        for i, f in enumerate(feats):
            if f.kind == "flat" and f.a < x < f.b:
                pad = min(bump_half_width(tab, x), 0.45 * (f.b - f.a))
                left_ok = x - pad - f.a > pad
                right_ok = f.b - x - pad > pad
                end_l = (
                    Feature("tip", tab.x0, tab.x0) if f.a <= tab.x0 else Feature("point", f.a, f.a)
                )
                end_r = (
                    Feature("tip", tab.x1, tab.x1) if f.b >= tab.x1 else Feature("point", f.b, f.b)
                )
                flat_l = Feature("flat", f.a, x - pad)
                flat_r = Feature("flat", x + pad, f.b)
                # a side too short for a flat region is either left to the bump or kept
                # as a touch point at the flat's end: both are tried
                dropped = [g for g, ok in ((flat_l, left_ok), (flat_r, right_ok)) if ok]
                kept = [flat_l if left_ok else end_l, flat_r if right_ok else end_r]
                out = []
                for new in (dropped or [end_l, end_r], kept):
                    cand = feats[:i] + new + feats[i + 1 :]
                    if cand not in out:
                        out.append(cand)
                return out
        return []
    if kind == "flat_end":
        side = "left" if x <= tab.x0 else "right"
        for i, f in enumerate(feats):
            if f.kind == "flat" and (f.a <= tab.x0 if side == "left" else f.b >= tab.x1):
                feats[i : i + 1] = detach_free_end(tab, f, side)
                return [sorted(feats, key=lambda g: (g.a, g.b))]
    return []


def _exact(
    tab: PieceTable,
    features: list[Feature],
    weight: float,
    length: float,
    moment_scale: float,
    max_rounds: int = 40,
):
    """Newton + complementarity repair from a starting topology. Returns a tuple
    (features, spans, pieces, iterations) or raises NewtonFailure; ``pieces`` are the
    checked solution's polynomials (:func:`_beam.shape_pieces`)."""
    y_tol = 1e-13 * length
    merge_gap = 1e-6 * length
    # moments below 1e-9 of the problem's scale count as zero (a flat end with a
    # nanovolt on its actuator lies flat)
    m_tol = 1e-9 * moment_scale
    total_it = 0
    seen = set()
    # depth-first search over topologies: each exact solution that fails a check
    # proposes its repairs, the likeliest tried first; a budget bounds the search
    stack = [normalize(tab, features, merge_gap)]
    attempts = 0
    last_error = "no topology to try"
    while stack and attempts < max_rounds:
        features = stack.pop()
        sig = tuple((f.kind, round(f.a, 7), round(f.b, 7)) for f in features)
        if sig in seen:
            last_error = "topology repair cycles"
            continue
        seen.add(sig)
        attempts += 1
        try:
            try:
                feats, spans, it = _beam.newton(tab, features, scale=moment_scale)
            except (NewtonFailure, ZeroDivisionError, KeyError, ValueError) as exc:
                # two contacts running together: merge them rather than retry, unless
                # none is close (then Newton overshot and the robust solver may cope)
                last = getattr(exc, "features", None) or features
                if str(exc) == "contacts merge" and _merge_closest(tab, last, 2e-3 * length, m_tol):
                    raise
                feats, spans, it = _beam.solve_bounded(tab, features, scale=moment_scale)
        except (NewtonFailure, ZeroDivisionError, KeyError, ValueError) as exc:
            last = getattr(exc, "features", None) or features
            alts = [
                a
                for a in (_merge_closest(tab, last, 2e-3 * length, m_tol), _collapse_flat(last))
                if a is not None
            ]
            last_error = f"{type(exc).__name__}: {exc}"
            stack.extend(normalize(tab, a, merge_gap) for a in reversed(alts))
            continue
        total_it += it
        problems, pieces = _check(tab, feats, spans, weight, length, y_tol, m_tol)
        if not problems:
            return feats, spans, pieces, total_it
        # the deepest penetration or strongest pull first, junctions and ends after
        worst = min(problems, key=lambda p: p[2] if p[0] in ("below", "pull") else 0.0)
        closes = [p for p in problems if p[0] == "close"]
        if closes:
            worst = closes[0]
        elif worst[0] == "pull":
            # a pull at the edge of a flat region that contains a junction is a symptom:
            # the flat region itself is wrong
            for p in problems:
                if p[0] == "junction" and any(
                    g.kind == "flat" and g.a < p[1] < g.b and worst[1] in (g.a, g.b) for g in feats
                ):
                    worst = p
                    break
        fixes = _repairs(feats, worst, tab, length, m_tol)
        if not fixes:
            last_error = f"cannot repair {worst[0]} at x = {worst[1]:.6g} m"
        stack.extend(normalize(tab, f, merge_gap) for f in reversed(fixes))
    raise NewtonFailure(last_error if stack == [] else "topology search budget exhausted")


def _across_overhang_junction(
    tab: PieceTable, features: list[Feature], length: float, m_tol: float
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
    body = [i for i, f in enumerate(features) if f.kind not in ("tip", "clamp")]
    ends = {f.a for f in features if f.kind in ("tip", "clamp")}
    if not body:
        return None
    for i, side, x_end in ((body[0], -1.0, tab.x0), (body[-1], 1.0, tab.x1)):
        f = features[i]
        if f.kind != "point" or x_end in ends:
            continue
        j = tab.piece_at(f.a + side * 1e-12 * length)
        if tab.EI[j] * tab.kappa[j] >= -m_tol:
            continue
        step = -1 if side < 0 else 1
        k = j
        while 0 <= k + step < len(tab.EI) and tab.EI[k + step] * tab.kappa[k + step] < -m_tol:
            k += step
        if not 0 <= k + step < len(tab.EI):
            continue
        xj = tab.x[k] if side < 0 else tab.x[k + 1]
        p = xj + side * 1e-4 * length
        out = list(features)
        out[i] = Feature("point", p, p)
        return out
    return None


def _single_contact_roots(
    tab: PieceTable, ends: list[Feature], near: float, n_grid: int = 200, most: int = 3
) -> list[float]:
    """Positions p where ``ends`` plus one touch point at p satisfies moment continuity.

    The residual M(p-) - M(p+) is continuous in p: a scan over a grid (every piece
    boundary included) brackets its sign changes, Brent refines them. The ``most``
    roots nearest to ``near`` are returned, nearest first.
    """
    from scipy.optimize import brentq

    x0, x1 = tab.x0, tab.x1
    gap = 1e-6 * (x1 - x0)
    grid = np.unique(
        np.concatenate([np.linspace(x0 + gap, x1 - gap, n_grid), [b for b in tab.x[1:-1]]])
    )

    def residual(p: float) -> float:
        feats = sorted([*ends, Feature("point", p, p)], key=lambda f: f.a)
        return _beam.residuals(tab, feats)[0][0]

    values = [residual(float(p)) for p in grid]
    roots = []
    for a, b, ra, rb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True):
        if ra == 0.0:
            roots.append(float(a))
        elif ra * rb < 0:
            roots.append(brentq(residual, float(a), float(b), xtol=1e-15, rtol=1e-15))
    return sorted(roots, key=lambda r: abs(r - near))[:most]


def _junction_between(tab: PieceTable, lo: float, hi: float, m_tol: float) -> bool:
    """Whether the flat-region moment -EI kappa0 jumps somewhere in (lo, hi)."""
    for k in range(1, len(tab.EI)):
        if (
            lo < tab.x[k] < hi
            and abs(tab.EI[k] * tab.kappa[k] - tab.EI[k - 1] * tab.kappa[k - 1]) > m_tol
        ):
            return True
    return False


def _merge_closest(tab: PieceTable, features: list[Feature], within: float, m_tol: float = 0.0):
    """Merge the two neighbouring contacts closest together (if closer than ``within``).

    Two contacts either side of a junction are never merged: a flat region cannot
    contain a junction (they keep the bump between them).
    """
    body = [(i, f) for i, f in enumerate(features) if f.kind not in ("tip", "clamp")]
    best, gap = None, within
    for (i, f), (j, g) in zip(body[:-1], body[1:], strict=True):
        if g.a - f.b < gap and not _junction_between(tab, f.b, g.a, m_tol):
            best, gap = (i, j), g.a - f.b
    drop = None
    for i, f in enumerate(features):  # a contact running into a tip or clamp at an end
        if f.kind in ("tip", "clamp"):
            for j, g in body:
                d = g.a - tab.x0 if f.a == tab.x0 else tab.x1 - g.b
                if d <= 0.0 and f.kind == "clamp":
                    # a flat region held by the clamp that shrinks towards it: the
                    # clamp alone holds that end
                    d, drop = g.b - g.a, j
                if d < gap:
                    best, gap = (i, j), d
    if drop is not None and best is not None and best[1] == drop:
        return [h for k, h in enumerate(features) if k != drop]
    ends = {f.a for f in features if f.kind in ("tip", "clamp")}
    for j, g in body:  # a contact running into a free end becomes a tip there
        for x_end, d in ((tab.x0, g.a - tab.x0), (tab.x1, tab.x1 - g.b)):
            if x_end not in ends and 0 < d < gap:
                out = [h for k, h in enumerate(features) if k != j]
                lo, hi = (tab.x0, g.b) if x_end == tab.x0 else (g.a, tab.x1)
                out.append(
                    Feature("tip", x_end, x_end)
                    if g.kind == "point" or g.b - g.a < 1e-3 * (tab.x1 - tab.x0)
                    else Feature("flat", lo, hi)
                )
                return out
    if best is None:
        return None
    i, j = best
    f, g = features[i], features[j]
    lo, hi = min(f.a, g.a), max(f.b, g.b)
    if f.kind == "clamp" or g.kind == "clamp":
        keep = [f if f.kind == "clamp" else g]
    else:
        keep = []
    out = [h for k, h in enumerate(features) if k not in (i, j)] + keep
    out.append(Feature("flat", lo, hi))
    return out


def _collapse_flat(features: list[Feature]):
    flats = [i for i, f in enumerate(features) if f.kind == "flat"]
    if not flats:
        return None
    i = min(flats, key=lambda k: features[k].b - features[k].a)
    f = features[i]
    mid = 0.5 * (f.a + f.b)
    out = list(features)
    out[i] = Feature("point", mid, mid)
    return out
