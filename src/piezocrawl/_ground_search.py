"""The exact contact search on platforms and profiles, and its certified result.

Private module: :func:`piezocrawl.solve` with ``ground=`` a
:class:`~piezocrawl.ground.Platforms` or :class:`~piezocrawl.ground.Profile` runs
:func:`solve_on_ground`. The QP of :mod:`piezocrawl._ground_qp` proposes a topology;
Newton (:mod:`piezocrawl._grounded`) solves its exact conditions; :func:`check` tests
complementarity on the exact polynomials (the strip above every support, every point
force >= 0, contacts apart, no flat region across a junction or at a free end with a
moment); a violation is repaired (a contact added where the strip passes below a
support, one that pulls removed, a touch point that runs off its platform's edge
made a corner contact there, a flat region that does so ends short of it with a
corner contact at the edge, a flat across a junction cut at its bump's edges) and
the search goes on, depth first, until a topology is certified or the budget is
spent. The result is the same :class:`~piezocrawl.equilibrium.Equilibrium`, its
balance checked by :func:`~piezocrawl.equilibrium.checked_result`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _beam
from ._beam import FLAT, POINT, TIP, PieceTable
from ._ground_qp import corner_owner, solve_qp, supports, topology_from_qp
from ._grounded import (
    CORNER,
    EdgeReached,
    GroundFailure,
    Touch,
    beam_features,
    newton,
    pieces,
)
from ._lowest import lowest_of_quartics
from ._topology import CheckResult, Violation, ViolationKind, bump_edges, detach_free_end

MESHES = (50, 200, 800)
"""Elements over the strip length of the QPs tried in turn."""
BUDGET = 60
"""Topologies one start may try."""
PAD = 1e-3
"""Relative to the length: a flat region that runs into a corner ends this far short
of it; a touch point added beside a corner starts this far inside."""


@dataclass
class GroundSolution:
    touches: list
    spans: list
    check: CheckResult
    iterations: int


def check(tab: PieceTable, sups, touches, spans, tol) -> CheckResult:
    """Complementarity of an exact solution on a ground (module docstring)."""
    pcs = pieces(tab, sups, touches, spans)
    breaks, yc, _ = pcs
    problems = []
    x_low, y_low = _lowest_above(breaks, yc, sups)
    if y_low < -tol.below:
        problems.append(Violation(ViolationKind.BELOW, x_low, y_low))
    body = [t for t in touches if t.kind != TIP]
    for f, g in zip(body[:-1], body[1:], strict=True):
        if g.a - f.b < tol.close:
            problems.append(Violation(ViolationKind.CLOSE, float(f.b), float(g.a - f.b)))
    feats = beam_features(touches)
    forces, clamps = _beam.point_forces(tab, feats, spans)
    least = None
    for x, f in forces:
        least = f if least is None or f < least else least
        if f < -tol.pull:
            problems.append(Violation(ViolationKind.PULL, float(x), float(f)))
    for t in touches:
        if t.kind == FLAT:
            problems += _flat_violations(tab, t, tol)
    return CheckResult(problems, pcs, y_low, least, (forces, clamps))


def _flat_violations(tab, t, tol):
    out = []
    inside = [k for k in range(1, len(tab.EI)) if t.a < tab.x[k] < t.b]
    for k in inside:
        if tab.moment_jumps[k] > tol.moment:
            out.append(Violation(ViolationKind.JUNCTION, float(tab.x[k]), 0.0))
    mf = _beam.flat_moment(tab, t.a, t.b)
    for end, at in ((tab.x0, t.a <= tab.x0), (tab.x1, t.b >= tab.x1)):
        m = tab.flat_moments[tab.piece_at(end) if end == tab.x0 else tab.piece_left_of(end)]
        if at and abs(m) > tol.moment:
            out.append(Violation(ViolationKind.FLAT_END, end, mf))
    return out


def _lowest_above(breaks, yc, sups) -> tuple[float, float]:
    """(x, y - h) where the strip comes lowest above a support (its height over the
    ground, the certificate's ``min_height_m``)."""
    best = (float(breaks[0]), np.inf)
    for s in sups:
        cuts = [s.lo] + [b for b in breaks if s.lo < b < s.hi] + [s.hi]
        coef = np.empty((5, len(cuts) - 1))
        for j, (u, v) in enumerate(zip(cuts[:-1], cuts[1:], strict=True)):
            k = min(max(int(np.searchsorted(breaks, 0.5 * (u + v))) - 1, 0), len(breaks) - 2)
            c = np.polyder
            p = yc[:, k]
            d = u - breaks[k]
            shifted = [np.polyval(p, d)]
            q = p
            for n in range(1, 5):
                q = c(q)
                shifted.append(np.polyval(q, d) / float(np.prod(range(1, n + 1))))
            shifted[0] -= s.height(u)
            shifted[1] -= s.slope
            coef[:, j] = shifted[::-1]
        x, y = lowest_of_quartics(np.array(cuts), coef)
        if y < best[1]:
            best = (x, y)
    return best


# --------------------------------------------------------------------------- repairs
def _near(sups, k: int, x: float, pad: float) -> Touch:
    """A contact at ``x`` on support ``k``: a corner if within ``pad`` of one."""
    s = sups[k]
    if s.corner_lo and x - s.lo < pad:
        return Touch(CORNER, s.lo, s.lo, k, s.slope)
    if s.corner_hi and s.hi - x < pad:
        return Touch(CORNER, s.hi, s.hi, k, s.slope)
    x = min(max(x, s.lo + pad), s.hi - pad) if s.hi - s.lo > 2 * pad else 0.5 * (s.lo + s.hi)
    return Touch(POINT, x, x, k, s.slope)


def _support_of(sups, x: float) -> int | None:
    hits = [k for k, s in enumerate(sups) if s.lo - 1e-12 <= x <= s.hi + 1e-12]
    return max(hits, key=lambda k: sups[k].height(x)) if hits else None


def _insert(touches, t: Touch) -> list[Touch]:
    out = [u for u in touches if not (u.kind == t.kind == CORNER and u.a == t.a)] + [t]
    return sorted(out, key=lambda u: (u.a, u.b))


def repairs(tab, sups, touches, violation: Violation, tol) -> list[list[Touch]]:
    """Topologies that may remove ``violation``, likeliest first."""
    pad = PAD * tol.length
    x, kind = violation.x, violation.kind
    if kind == ViolationKind.BELOW:
        k = _support_of(sups, x)
        if k is None:
            return []
        point = _near(sups, k, x, pad)
        if min(x - tab.x0, tab.x1 - x) <= pad:  # at an end: the tip touches there
            end = tab.x0 if x - tab.x0 <= pad else tab.x1
            tip = Touch(TIP, end, end, k, sups[k].slope)
            if not any(t.kind == TIP and t.a == end for t in touches):
                return [_insert(touches, tip), _insert(touches, point)]
        added = [_insert(touches, point)]
        # beside a corner on this support: the strip dips into the support next to it
        # (the corner's one-sided slope condition fails), so the contact moves inside
        corners = [i for i, t in enumerate(touches) if t.kind == CORNER and t.support == k
                   and abs(t.a - x) < tol.neighbourhood]
        s = sups[k]
        inside = min(max(x, s.lo + tol.close), s.hi - tol.close)
        beside = Touch(POINT, inside, inside, k, s.slope)
        moved = [_insert(touches[:i] + touches[i + 1 :], beside) for i in corners]
        return moved + _widened(sups, touches, k, x, tol) + added
    i = _index_at(touches, x)
    if i is None:
        return []
    t = touches[i]
    rest = touches[:i] + touches[i + 1 :]
    if kind == ViolationKind.PULL:
        if t.kind == FLAT:
            mid = 0.5 * (t.a + t.b)
            return [_insert(rest, Touch(POINT, mid, mid, t.support, t.slope)), rest]
        return [rest]
    if kind == ViolationKind.CLOSE:
        return [_merged(touches, i, sups)]
    if kind == ViolationKind.JUNCTION:
        return [_cut_flat(tab, rest, t)]
    if kind == ViolationKind.FLAT_END:
        feats = _topology_detach(tab, t)
        return [sorted(rest + feats, key=lambda u: (u.a, u.b))]
    return []


def _widened(sups, touches, k: int, x: float, tol) -> list[list[Touch]]:
    """A penetration near a touch point or flat region on the same support (within
    ``tol.neighbourhood``): that contact widened into a flat region over it, padded."""
    s = sups[k]
    pad = tol.flat_pad
    near = [
        (min(abs(t.a - x), abs(t.b - x)), i)
        for i, t in enumerate(touches)
        if t.support == k and t.kind in (POINT, FLAT)
        and min(abs(t.a - x), abs(t.b - x)) < tol.neighbourhood
    ]
    if not near:
        return []
    i = min(near)[1]
    t = touches[i]
    lo_ok = s.lo if s.lo <= sups[k].lo and not s.corner_lo else s.lo + pad
    hi_ok = s.hi if not s.corner_hi else s.hi - pad
    a = max(min(t.a, x) - pad, lo_ok)
    b = min(max(t.b, x) + pad, hi_ok)
    if not b > a:
        return []
    rest = [u for j, u in enumerate(touches) if j != i and not (a <= u.a <= b and u.kind != CORNER)]
    return [_insert(rest, Touch(FLAT, a, b, k, s.slope))]


def _index_at(touches, x: float) -> int | None:
    for i, t in enumerate(touches):
        if t.a - 1e-12 <= x <= t.b + 1e-12:
            return i
    return None


def _merged(touches, i: int, sups) -> list[Touch]:
    """Contact ``i`` merged with the next one into a flat region (a corner dropped)."""
    t, u = touches[i], touches[i + 1]
    if CORNER in (t.kind, u.kind) or t.support != u.support:
        keep = u if t.kind == CORNER else t
        return _insert([v for j, v in enumerate(touches) if j not in (i, i + 1)], keep)
    flat = Touch(FLAT, min(t.a, u.a), max(t.b, u.b), t.support, sups[t.support].slope)
    return touches[:i] + [flat] + touches[i + 2 :]


def _cut_flat(tab, rest, t: Touch) -> list[Touch]:
    """Flat ``t`` cut at every junction inside it, each bump at its exact edges."""
    cuts = [t.a]
    for k in range(1, len(tab.EI)):
        xj = tab.x[k]
        if t.a < xj < t.b and tab.moment_jumps[k] > 0:
            left, right = bump_edges(tab, xj)
            cuts += [max(xj - left, cuts[-1]), min(xj + right, t.b)]
    cuts.append(t.b)
    out = list(rest)
    for lo, hi in zip(cuts[0::2], cuts[1::2], strict=True):
        if hi - lo > 0:
            kind = FLAT if hi - lo > 1e-9 * (tab.x1 - tab.x0) else POINT
            out.append(Touch(kind, lo, hi if kind == FLAT else lo, t.support, t.slope))
    return sorted(out, key=lambda u: (u.a, u.b))


def _topology_detach(tab, t: Touch) -> list[Touch]:
    side = "left" if t.a <= tab.x0 else "right"
    out = []
    for f in detach_free_end(tab, _beam.Feature(FLAT, t.a, t.b), side):
        out.append(Touch(f.kind, f.a, f.b, t.support, t.slope))
    return out


def edge_repairs(sups, failure: EdgeReached, pad: float) -> list[list[Touch]]:
    """A contact that Newton runs off its support: a touch point becomes a corner
    contact at the edge; a flat region ends ``pad`` short of it with a corner there."""
    touches, i, edge = failure.touches, failure.index, failure.edge
    t = touches[i]
    s = sups[t.support]
    # a ridge's corner belongs to the support left of it: look at every support
    owner = corner_owner(sups, edge)
    is_corner = owner is not None
    rest = touches[:i] + touches[i + 1 :]
    corner = Touch(CORNER, edge, edge, t.support if owner is None else owner, s.slope)
    if t.kind == POINT:
        return [_insert(rest, corner)] if is_corner else [rest]
    a, b = (edge + pad, t.b) if edge == s.lo else (t.a, edge - pad)
    out = []
    if b - a > pad:
        shorter = _insert(rest, Touch(FLAT, a, b, t.support, t.slope))
        if is_corner:
            out.append(_insert(shorter, corner))
        out.append([u for u in shorter if not (u.kind == CORNER and u.a == edge)])
    if is_corner:
        out.append(_insert(rest, corner))
    return out


def failure_repairs(sups, touches) -> list[list[Touch]]:
    """After Newton failed on ``touches``: the closest two contacts merged, then each
    contact dropped in turn (corners first)."""
    out = []
    body = [i for i, t in enumerate(touches) if t.kind != TIP]
    if len(body) >= 2:
        gaps = [(touches[j].a - touches[i].b, i) for i, j in zip(body[:-1], body[1:], strict=True)]
        out.append(_merged(touches, min(gaps)[1], sups))
    order = sorted(range(len(touches)), key=lambda i: touches[i].kind != CORNER)
    out += [touches[:i] + touches[i + 1 :] for i in order]
    return [o for o in out if o]


def key(touches) -> tuple:
    """What makes two topologies the same: their kinds and positions to 10 um (near
    copies are skipped, as the flat ground's search does)."""
    return tuple((t.kind, round(t.a, 5), round(t.b, 5)) for t in touches)


def search(tab, sups, start, tol, run: dict) -> GroundSolution | None:
    """Depth-first search from ``start`` (module docstring); ``run`` counts what it
    tried (``tried``, ``nit``) and keeps what failed (``failures``, ``seen``)."""
    stack = [start]
    budget = BUDGET
    pad = PAD * tol.length
    while stack and budget > 0:
        touches = stack.pop()
        k = key(touches)
        if k in run["seen"]:
            continue
        run["seen"].add(k)
        budget -= 1
        run["tried"] += 1
        try:
            touches, spans, it = newton(tab, sups, touches, tol.moment_scale)
        except EdgeReached as e:
            stack += edge_repairs(sups, e, pad)[::-1]
            continue
        except GroundFailure as e:
            run["last"] = str(e)
            stack += failure_repairs(sups, touches)[::-1]
            continue
        run["nit"] += it
        checked = check(tab, sups, touches, spans, tol)
        if not checked.violations:
            return _lying_merged(tab, sups, GroundSolution(touches, spans, checked, it), tol)
        worst = _worst(checked.violations)
        run["last"] = f"{worst.kind} at {worst.x * 1e3:.4g} mm"
        stack += repairs(tab, sups, touches, worst, tol)[::-1]
    return None


def _lying_merged(tab, sups, sol: GroundSolution, tol) -> GroundSolution:
    """The certified ``sol`` with neighbouring contacts on one support merged into one
    flat region wherever the strip lies on the ground between them (to ``tol.below``):
    the same solution, as the flat ground's search would report it."""
    while True:
        touches = sol.touches
        breaks, yc, _ = sol.check.pieces
        merged = None
        for i in range(len(touches) - 1):
            t, u = touches[i], touches[i + 1]
            if t.support != u.support or CORNER in (t.kind, u.kind) or TIP in (t.kind, u.kind):
                continue
            s = sups[t.support]
            x = np.linspace(t.b, u.a, 9)
            gap = _heights(breaks, yc, x) - (s.y_lo + s.slope * (x - s.lo))
            if np.max(np.abs(gap)) <= tol.below:
                flat = Touch(FLAT, t.a, u.b, t.support, s.slope)
                merged = touches[:i] + [flat] + touches[i + 2 :]
                break
        if merged is None:
            return sol
        try:
            found, spans, it = newton(tab, sups, merged, tol.moment_scale)
        except GroundFailure:
            return sol
        checked = check(tab, sups, found, spans, tol)
        if checked.violations:
            return sol
        sol = GroundSolution(found, spans, checked, sol.iterations + it)


def _heights(breaks, yc, x):
    k = np.clip(np.searchsorted(breaks, x, side="right") - 1, 0, len(breaks) - 2)
    t = x - breaks[k]
    return (((yc[0, k] * t + yc[1, k]) * t + yc[2, k]) * t + yc[3, k]) * t + yc[4, k]


def _worst(violations):
    order = {ViolationKind.JUNCTION: 0, ViolationKind.FLAT_END: 1, ViolationKind.CLOSE: 2,
             ViolationKind.BELOW: 3, ViolationKind.PULL: 4}
    below = [v for v in violations if v.kind == ViolationKind.BELOW]
    pulls = sorted((v for v in violations if v.kind == ViolationKind.PULL),
                   key=lambda v: v.value)
    first = sorted(violations, key=lambda v: order[v.kind])[0]
    if first.kind == ViolationKind.BELOW:
        return below[0]
    if first.kind == ViolationKind.PULL:
        return pulls[0]
    return first


def solve_on_ground(problem, ground, heights=None, mesh_size=None):
    """(solution or None, run record) of ``problem`` on ``ground`` (platform tops at
    ``heights`` if given)."""
    tab, tol = problem.tab, problem.tol
    sups = supports(ground, tab.x0, tab.x1, heights)
    run = {"tried": 0, "nit": 0, "seen": set(), "last": "", "sups": sups}
    length = tab.x1 - tab.x0
    sizes = [mesh_size] if mesh_size else []
    sizes += [length / n for n in MESHES]
    for h in sizes:
        qp = solve_qp(tab, sups, h)
        start = topology_from_qp(tab, sups, qp, problem.g * problem.total_mass)
        sol = search(tab, sups, start, tol, run)
        if sol is not None:
            return sol, run
    return None, run
