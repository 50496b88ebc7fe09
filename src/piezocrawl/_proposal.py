"""The QP's proposal: contact features read off the discretised solution.

Private module. :func:`topology_from_qp` turns the nodal heights and forces of
:func:`piezocrawl._qp.solve_qp` into a first topology for the exact search.

The coarse mesh has some fifty nodes, where numpy's per-call overhead is most of
the cost: past the contact flags the reading runs on Python lists (bisection for
numpy's ``searchsorted``, the same sums in the same order), the same features bit
for bit as on arrays, in a fraction of the time (~150 -> ~60 us on the machine
that measured it, loaded).
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right

from ._beam import CLAMPED, FLAT, POINT, TIP, Feature, PieceTable
from ._qp import NearFlatQP, QPResult
from ._tolerances import Tolerances
from ._topology import bump_half_width, detach_free_end


def topology_from_qp(
    tab: PieceTable,
    qp: QPResult,
    clamp_left: bool,
    clamp_right: bool,
    tol: Tolerances,
    finer: bool = False,
) -> list[Feature]:
    """Contact features suggested by the discretised solution.

    A node is on the ground if its force is above ``tol.qp_force_noise`` of the force
    scale or its height within ``tol.qp_height_noise`` of the highest node's; every run
    of such nodes becomes a contact, cut at junctions (a flat region cannot hold one).
    A nearly flat strip's QP (:class:`~piezocrawl._qp.NearFlatQP`) is read from its
    banded answer, and from Clarabel's only where a touch point is a force-weighted
    mean (the one feature that follows the solver's last digits). ``finer``: the QP is
    one of the solver's fallback meshes (:func:`piezocrawl._qp.finer_mesh`), whose
    touch points on a junction are moved off it (:func:`_off_junctions`).
    """
    if isinstance(qp, NearFlatQP):
        features, weighted = _features(tab, qp.nodes, qp.banded_y, qp.banded_force,
                                       clamp_left, clamp_right, tol, finer)  # fmt: skip
        if not weighted:
            return features
    return _features(tab, qp.nodes, qp.y, qp.force, clamp_left, clamp_right, tol, finer)[0]


def _features(tab, nodes_a, y, f, clamp_left: bool, clamp_right: bool, tol: Tolerances,
              finer: bool = False):
    """:func:`topology_from_qp` of the nodal heights ``y`` and forces ``f`` at
    ``nodes_a``, and whether a touch point was placed by the forces' weights."""
    scale = max(tol.force_scale, float(f.max()) if f.size else 0.0, 1e-300)
    y_tol = max(tol.qp_height_noise * float(y.max()), tol.qp_height_floor)
    contact = ((f > tol.qp_force_noise * scale) | (y < y_tol)).tolist()
    if clamp_left:
        contact[0] = True
    if clamp_right:
        contact[-1] = True
    jumps = tab.moment_jumps
    junction_x = [tab.x[k] for k in range(1, len(tab.EI)) if jumps[k] > tol.moment]
    nodes, force = nodes_a.tolist(), f.tolist()
    features: list[Feature] = []
    weighted, last = False, len(nodes) - 1
    for i, j in _runs(contact):
        cut = _cut_at_junctions(tab, nodes, i, j, junction_x, tol)
        if not cut and tab.g > 0:  # (without gravity a bump's reach is unbounded)
            features += _swallowed(nodes, i, j, junction_x)
        for a, b in cut:
            run = _run_features(tab, nodes, force, a, b, clamp_left, clamp_right, tol)
            features += _off_junctions(run, nodes, force, junction_x, tol) if finer else run
            weighted = weighted or (0 < a and b < last and b - a < 2)  # its last branch
    # a clamp holds its end whatever the QP's contact runs say (a run cut at a
    # junction next to the end would otherwise drop it)
    if clamp_left and not any(g.kind == CLAMPED and g.a == tab.x0 for g in features):
        features.insert(0, Feature(CLAMPED, tab.x0, tab.x0))
    if clamp_right and not any(g.kind == CLAMPED and g.a == tab.x1 for g in features):
        features.append(Feature(CLAMPED, tab.x1, tab.x1))
    return features, weighted


ON_JUNCTION = 1e-12
"""Relative to the strip's length: a proposed touch point this close to a junction where
the flat moment jumps is on it (:func:`_off_junctions`)."""
JUNCTION_OFFSET = 1e-6
"""The fraction of an element by which :func:`_off_junctions` moves a touch point off a
junction."""


def _off_junctions(run: list[Feature], nodes: list[float], force: list[float], junction_x,
                   tol: Tolerances) -> list[Feature]:
    """The features of one contact run of a finer QP (the solver's fallback meshes:
    :func:`piezocrawl._qp.finer_mesh`),
    each touch point that lies on a junction where the flat moment jumps moved
    :data:`JUNCTION_OFFSET` of an element off it, toward the neighbour node that carries
    more of the QP's force (2026-12-24, issue #10).

    Such a point is a single loaded node at the junction whose neighbours' forces are
    noise: their weighted mean rounds onto the junction. The exact touch point beside a
    junction is never on it (kappa0 jumps there, and the ground's bump around it lifts
    the strip), and a Newton started on it sits on the residual's kink, its Jacobian
    one-sided by the start's last bit: stress #88317's finest QP proposals, one on the
    junction (the banded answer's) and one a rounding unit right of it (Clarabel's),
    certified in 16 + 5 + 24 + 9 + 30 topologies and in 4; moved off it, in 37 in all.
    The heavier neighbour is the side the QP's load leans to (#88317: the exact point
    0.12 mm left of the junction, the left neighbour 4.0e-11 N against 2.6e-11), but no
    reliable guide: on the first mesh (10 mm elements) the point moved so took more
    topologies in 117 of the 10^5 stress run's solves and fewer in 51 (#10998 2 -> 63,
    most a first leg spent where the exact point lay on the other side, 1-2 mm off the
    junction), so the first mesh's proposal is left on the junction, where Newton finds
    the side itself."""
    out = []
    last = len(nodes) - 1
    for f in run:
        if f.kind == POINT and any(abs(f.a - xj) <= ON_JUNCTION * tol.length for xj in junction_x):
            k = _nearest(nodes, f.a)
            if 0 < k < last:
                side = k - 1 if force[k - 1] >= force[k + 1] else k + 1
                x = f.a + JUNCTION_OFFSET * (nodes[side] - f.a)
                f = Feature(POINT, x, x)
        out.append(f)
    return out


def _swallowed(nodes: list[float], i: int, j: int, junction_x) -> list[Feature]:
    """The touch points of a contact run of nodes i..j that the bumps of its junctions
    swallow whole (:func:`_cut_at_junctions` leaves nothing of it): one at the node
    either side of its first junction, where the exact solution's two touch points
    straddle the bump. Dropped, the run's contact was found only by the repairs, or
    not at all: a 20-actuator strip's first Newton solve then failed, and the finer
    QPs' starts too (bench_actuators.py, seed 0, set 5: 150 ms against 5)."""
    xj = next(x for x in junction_x if nodes[i] <= x <= nodes[j])
    k = _nearest(nodes, xj)
    return [Feature(POINT, nodes[m], nodes[m]) for m in (k - 1, k + 1) if i <= m <= j]


def _runs(contact: list[bool]) -> list[tuple[int, int]]:
    """(first, last) node index of every run of consecutive True values."""
    # list.index finds each run's two ends at C speed (a loop over the fifty flags was
    # a quarter of the proposal); the sentinel ends the last run and the search
    n = len(contact)
    flags = [*contact, False, True]
    runs, k = [], 0
    while True:
        i = flags.index(True, k)
        if i >= n:
            return runs
        k = flags.index(False, i)
        runs.append((i, k - 1))


def _nearest(nodes: list[float], x: float) -> int:
    """The index of the node nearest ``x``, the first of two as near (numpy's
    ``argmin(abs(nodes - x))`` on the ascending nodes)."""
    k = bisect_left(nodes, x)
    if k == 0:
        return 0
    if k == len(nodes):
        return k - 1
    return k if abs(nodes[k] - x) < abs(nodes[k - 1] - x) else k - 1


def _cut_at_junctions(tab, nodes, i: int, j: int, junction_x, tol: Tolerances):
    """The run of nodes i..j split at every junction inside it, leaving out the bump
    the junction needs (at least one node each side)."""
    sub, start = [], i
    for xj in (x for x in junction_x if nodes[i] < x < nodes[j]):
        pad = max(bump_half_width(tab, xj), tol.bump_floor)
        lo_k = bisect_right(nodes, xj - pad) - 1
        hi_k = bisect_left(nodes, xj + pad)
        k = _nearest(nodes, xj)
        lo_k, hi_k = min(lo_k, k - 1), max(hi_k, k + 1)
        if lo_k >= start:
            sub.append((start, lo_k))
        start = hi_k
    if start <= j:
        sub.append((start, j))
    return sub


def _run_features(tab, nodes, force, a: int, b: int, clamp_left, clamp_right, tol):
    """The features of one contact run of nodes a..b (``nodes`` and their ``force`` as
    lists)."""
    n = len(nodes)
    at_left, at_right = a == 0, b == n - 1
    if at_left and clamp_left:
        flat = [Feature(FLAT, tab.x0, nodes[b])] if b > a else []
        return [Feature(CLAMPED, tab.x0, tab.x0), *flat]
    if at_right and clamp_right:
        flat = [Feature(FLAT, nodes[a], tab.x1)] if b > a else []
        return [*flat, Feature(CLAMPED, tab.x1, tab.x1)]
    if (at_left or at_right) and b == a:
        x_end = tab.x0 if at_left else tab.x1
        return [Feature(TIP, x_end, x_end)]
    if at_left or at_right:
        flat = Feature(FLAT, nodes[a], nodes[b])
        j = tab.piece_at(tab.x0) if at_left else tab.piece_left_of(tab.x1)
        # a free end cannot lie flat unless kappa0 = 0 there
        if tab.flat_moment_magnitudes[j] > tol.moment:
            return detach_free_end(tab, flat)
        return [flat]
    if b - a >= 2:
        return [Feature(FLAT, nodes[a], nodes[b])]
    # one or two nodes: their force-weighted mean, summed as numpy sums them
    w, x = force[a : b + 1], nodes[a : b + 1]
    total = w[0] + w[1] if len(w) == 2 else w[0]
    if total > 0:
        moment = w[0] * x[0] + w[1] * x[1] if len(w) == 2 else w[0] * x[0]
        return [Feature(POINT, moment / total, moment / total)]
    mean = (x[0] + x[1]) / 2 if len(x) == 2 else x[0]
    return [Feature(POINT, mean, mean)]
