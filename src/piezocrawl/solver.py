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

>>> from piezocrawl import load_robot, solve
>>> eq = solve(load_robot("paper"), [300, 300, 1000, 300, 300])
>>> [round(c.x_start * 1e3, 2) for c in eq.contacts]
[-141.92, 141.92]
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Sequence

import numpy as np
from scipy.interpolate import PPoly

from . import _beam
from ._beam import Feature, NewtonFailure, PieceTable
from ._qp import solve_qp, topology_from_qp
from .equilibrium import (
    BALANCE_TOLERANCE,
    ClampReaction,
    ClampSpec,
    Contact,
    Equilibrium,
    _balance_errors,
)
from .errors import ConfigError, NoEquilibriumError
from .robot import Payload, Robot


def _clamp_flags(clamp: ClampSpec) -> tuple[bool, bool]:
    if clamp is None:
        return False, False
    if clamp not in ("left", "right", "both"):
        raise ConfigError(f"clamp: allowed None, 'left', 'right' or 'both', got {clamp!r}")
    return clamp in ("left", "both"), clamp in ("right", "both")


def _point_masses(robot: Robot, masses) -> list[tuple[float, float]]:
    """The robot's payloads and the extra ``masses``, checked against the strip's ends.

    The ends are the segment table's edges (what the solver uses), compared with a
    tolerance of 1e-9 of the length: summed segment lengths and the table's centred
    edges differ in the last bits (a 9-actuator strip: 0.44999999999999996 vs
    0.4499999999999999). A mass within the tolerance of an end is put on that end.
    """
    edges = robot.table.edges
    lo, hi = float(edges[0]), float(edges[-1])
    tol = 1e-9 * (hi - lo)

    def on_strip(pos: float) -> float:
        if abs(pos - lo) <= tol:
            return lo
        if abs(pos - hi) <= tol:
            return hi
        return pos

    out = [(on_strip(p.position), p.mass) for p in robot.payloads]
    for k, m in enumerate(masses):
        if isinstance(m, Payload):
            pos, kg = m.position, m.mass
        else:
            try:
                pos, kg = (float(v) for v in m)
            except (TypeError, ValueError):
                raise ConfigError(
                    f"masses[{k}]: expected (position_m, mass_kg), got {m!r}"
                ) from None
        if not (math.isfinite(pos) and lo - tol <= pos <= hi + tol):
            raise ConfigError(
                f"masses[{k}].position: out of range: allowed {lo:.6g} m .. "
                f"{hi:.6g} m (from the centre), got {pos:.6g} m"
            )
        if not (math.isfinite(kg) and kg >= 0):
            raise ConfigError(f"masses[{k}].mass: out of range: allowed >= 0 kg, got {kg} kg")
        out.append((on_strip(pos), kg))
    return out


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
        return [_beam.normalize(tab, feats, 2e-6 * length)]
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
                pad = min(_beam.bump_half_width(tab, x), 0.45 * (f.b - f.a))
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
                feats[i : i + 1] = _beam.detach_free_end(tab, f, side)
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
    stack = [_beam.normalize(tab, features, merge_gap)]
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
            stack.extend(_beam.normalize(tab, a, merge_gap) for a in reversed(alts))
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
        stack.extend(_beam.normalize(tab, f, merge_gap) for f in reversed(fixes))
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


def _centre_of_mass(table, point_masses, total_mass: float) -> float:
    strip = float(np.sum(table.mass_per_length * 0.5 * np.diff(table.edges**2)))
    return (strip + sum(m * p for p, m in point_masses)) / total_mass


def _rest_features(tab: PieceTable, points) -> list[Feature]:
    """Contact features of the zero-gravity rest position: tips at the ends, else points."""
    return [
        Feature("tip", p, p) if p in (tab.x0, tab.x1) else Feature("point", p, p) for p in points
    ]


def _rest_position(tab: PieceTable, com: float):
    """Zero gravity: the free shape resting on the ground as g -> 0.

    As g -> 0 the elastic sag vanishes and the strip keeps its free shape
    y'' = kappa0; it rests on the supporting line of that shape's lower convex
    hull that passes under the centre of mass (the placement of least potential
    energy). Returns (poly, contact positions).
    """
    # free shape with y = y' = 0 at the left end
    breaks = list(tab.x)
    coef = []
    y = yp = 0.0
    for j in range(len(tab.EI)):
        h = tab.x[j + 1] - tab.x[j]
        k = tab.kappa[j]
        coef.append((0.0, 0.0, k / 2, yp, y))
        y += yp * h + k * h * h / 2
        yp += k * h
    free = PPoly(np.array(coef).T, np.array(breaks))
    dfree = free.derivative()

    def best(s: float, lo: float, hi: float) -> tuple[float, float]:
        """argmin and min of y(x) - s x on [lo, hi]."""
        cand = [lo, hi]
        for j in range(len(tab.EI)):
            a, b = tab.x[j], tab.x[j + 1]
            if tab.kappa[j] > 0 and b > lo and a < hi:
                x = a + (s - float(dfree(a))) / tab.kappa[j]
                if max(a, lo) <= x <= min(b, hi):
                    cand.append(x)
        cand = np.array(cand)
        v = free(cand) - s * cand
        k = int(np.argmin(v))
        return float(cand[k]), float(v[k])

    x0, x1 = tab.x0, tab.x1
    smax = float(np.max(np.abs(dfree(np.linspace(x0, x1, 201))))) + 1.0

    def gap(s: float) -> float:
        return best(s, x0, com)[1] - best(s, com, x1)[1]

    from scipy.optimize import brentq

    if gap(-smax) * gap(smax) < 0:
        s = brentq(gap, -smax, smax, xtol=1e-15, rtol=1e-15, maxiter=200)
        p1, p2 = best(s, x0, com)[0], best(s, com, x1)[0]
    else:  # the centre of mass sits over a single touch point: the tangent there
        s = float(dfree(com))
        p1 = p2 = com
    line_c = float(free(p1)) - s * p1
    c = np.array(coef).T.copy()
    # subtract the line a + s x, expressed in each piece's local coordinate
    for j in range(len(tab.EI)):
        c[4, j] -= line_c + s * tab.x[j]
        c[3, j] -= s
    poly = PPoly(c, np.array(breaks))
    contacts = sorted({p1, p2})
    return poly, contacts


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
        ``gravity`` field (9.8 m/s^2 in both presets, the paper's value). ``g=0`` gives
        the rest position without gravity: with no clamp, the limit of vanishing
        gravity (the free shape on the supporting line of its lower convex hull beneath
        the centre of mass, all contact forces zero); with a clamp, the free shape held
        flat at the clamp, pressed onto the ground where it would pass below it (the
        clamp then pulls and the ground pushes).
    initial
        A nearby equilibrium whose contact topology starts the search (warm start), or
        a list of them (or of predicted topologies, lists of ``Feature``), tried in turn.
    mesh_size
        Element size of the QP that proposes the topology (default length/50; finer
        meshes are tried if the exact solution cannot be certified from it).
    raise_on_failure
        If False, a solution that could not be certified is returned with
        ``success=False`` instead of raising :class:`NoEquilibriumError`. Certified
        means: y >= 0, every contact force >= 0, and both
        :attr:`Equilibrium.force_balance_error` and
        :attr:`Equilibrium.moment_balance_error` at most :data:`BALANCE_TOLERANCE`.

    Examples
    --------
    >>> from piezocrawl import load_robot, solve
    >>> eq = solve(load_robot("paper"), [300, 300, 1000, 300, 300], g=0)
    >>> round(eq.contacts[1].x_start * 1e3, 2)
    148.04
    """
    if g is None:
        g = robot.gravity
    elif not (isinstance(g, int | float) and math.isfinite(g) and 0 <= g <= 100):
        raise ConfigError(
            f"g: out of range: allowed 0 .. 100 m/s^2 (gravitational acceleration, "
            f"not a factor; Earth 9.8), got {g!r}"
        )
    g = float(g)
    kappa = robot.natural_curvature(
        voltages, model_voltages=model_voltages, allow_out_of_rating=allow_out_of_rating
    )
    if model_voltages is not None:
        v_phys = robot.model_to_physical(model_voltages)
    else:
        v_phys = np.asarray(voltages, dtype=float)
    v_model = robot.physical_to_model(v_phys) if robot.n_actuators else np.zeros(0)
    cl, cr = _clamp_flags(clamp)
    pm = _point_masses(robot, masses)
    t = robot.table
    tab = PieceTable.build(t.edges, t.EI, kappa, t.mass_per_length, pm, g)
    # report every mass where the beam carries it (build merges those a hair apart)
    pm = [(tab.x[int(np.argmin([abs(p - e) for e in tab.x]))], m) for p, m in pm]
    length = tab.x1 - tab.x0
    total_mass = float(np.sum(t.mass_per_length * np.diff(t.edges))) + sum(m for _, m in pm)
    weight = g * total_mass
    common = dict(
        robot=robot,
        voltages=v_phys,
        model_voltages=v_model,
        g=g,
        clamp=clamp,
        payloads=tuple(pm),
    )

    if not (cl or cr):
        if total_mass <= 0:
            raise NoEquilibriumError(
                "no equilibrium: the robot has no mass, so nothing holds it on the ground "
                "(give it mass or clamp an end)"
            )
        if g == 0:
            poly, pts = _rest_position(tab, _centre_of_mass(t, pm, total_mass))
            topology = _rest_features(tab, pts)
            contacts = tuple(Contact(f.kind, f.a, f.b, 0.0) for f in topology)
            mpoly = PPoly(np.zeros((1, len(tab.EI))), np.array(tab.x))
            return Equilibrium(
                contacts=contacts,
                clamp_reactions=(),
                shape=poly,
                moment_poly=mpoly,
                success=True,
                message="no gravity: rest position taken as the limit of vanishing gravity "
                "(free shape on the supporting line under the centre of mass)",
                topology=tuple(topology),
                **common,
            )

    moment_scale = max(
        float(np.max(np.abs(np.asarray(tab.EI) * np.asarray(tab.kappa)))), weight * length, 1e-12
    )
    # what counts as a negligible contact force: a part of the weight, or without
    # gravity (a clamped strip pressed on the ground by its own curl) of the forces
    # the natural curvature can produce over the length
    force_scale = weight if weight > 0 else moment_scale / length
    candidates = []
    starts = initial if isinstance(initial, list | tuple) else [initial]
    for start in starts:
        if isinstance(start, Equilibrium):
            if start.topology and start.clamp == clamp:
                candidates.append(("warm", list(start.topology)))
        elif start:  # a contact topology (a list of features), e.g. an extrapolation
            candidates.append(("warm", list(start)))
    # a coarse QP (1 cm elements on the paper robot) nearly always gets the topology
    # close enough for the repair loop; finer meshes are the fallbacks
    h = mesh_size or length / 50
    candidates += [("qp", h), ("rest", None), ("qp", h / 4), ("qp", h / 16)]
    failures = []
    for how, start in candidates:
        if how == "qp":
            qp = solve_qp(tab, cl, cr, start)
            feats = topology_from_qp(tab, qp, cl, cr, force_scale)
        elif how == "rest":
            # where the free shape would rest: a good start when gravity is weak; when
            # clamped, the clamps alone (the free shape held at the clamped end)
            if cl or cr:
                feats = [Feature("clamp", x, x) for x, on in ((tab.x0, cl), (tab.x1, cr)) if on]
            else:
                _, pts = _rest_position(tab, _centre_of_mass(t, pm, total_mass))
                feats = _rest_features(tab, pts)
        else:
            feats = start
        try:
            feats, spans, pieces, iters = _exact(tab, feats, force_scale, length, moment_scale)
        except NewtonFailure as exc:
            failures.append(f"{how}: {exc}")
            continue
        eq = _build(tab, feats, spans, pieces, iters, common, robot.width)
        # the certificate: complementarity was checked by _exact; the balance of every
        # load, clamp reactions included, is checked here from the reported forces
        errors = _balance_errors(*eq._balance())
        if max(errors) <= BALANCE_TOLERANCE:
            return eq
        failures.append(
            f"{how}: force/moment balance errors {errors[0]:.2e}/{errors[1]:.2e} above "
            f"the tolerance {BALANCE_TOLERANCE:g}"
        )
    msg = "solver could not certify an equilibrium: " + "; ".join(failures)
    if raise_on_failure:
        raise NoEquilibriumError(msg)
    warnings.warn(msg, RuntimeWarning, stacklevel=2)
    return Equilibrium(
        contacts=(),
        clamp_reactions=(),
        shape=PPoly(np.zeros((1, 1)), np.array([tab.x0, tab.x1])),
        moment_poly=PPoly(np.zeros((1, 1)), np.array([tab.x0, tab.x1])),
        success=False,
        message=msg,
        **common,
    )


def _build(tab, feats, spans, pieces, iters, common, width) -> Equilibrium:
    """The result object of a checked exact solution (``pieces`` from :func:`_check`)."""
    breaks, yc, mc = pieces
    shape = PPoly(yc, breaks)
    mpoly = PPoly(mc, breaks)
    forces, clamps = _beam.point_forces(tab, feats, spans)
    fmap = {}
    for x, f in forces:
        fmap[x] = fmap.get(x, 0.0) + f
    contacts = []
    for f in feats:
        if f.kind in ("point", "tip"):
            F = float(fmap.get(f.a, 0.0))
            contacts.append(Contact(f.kind, float(f.a), float(f.a), F, force_per_width=F / width))
        elif f.kind == "flat":
            dist = 0.0
            for j in range(len(tab.EI)):
                a, b = max(f.a, tab.x[j]), min(f.b, tab.x[j + 1])
                if b > a:
                    dist += tab.g * tab.q[j] * (b - a)
            dist += sum(tab.g * m for xm, m in zip(tab.x, tab.mass, strict=True) if f.a < xm < f.b)
            left = fmap.get(f.a, 0.0) if f.a > tab.x0 else 0.0
            right = fmap.get(f.b, 0.0) if f.b < tab.x1 else 0.0
            # a payload sitting exactly on a free-end flat adds to the distributed part
            # (on a clamped end the clamp carries it: see ClampReaction)
            clamped = {g.a for g in feats if g.kind == "clamp"}
            if f.a <= tab.x0 and tab.x0 not in clamped:
                dist += tab.g * tab.mass[0]
            if f.b >= tab.x1 and tab.x1 not in clamped:
                dist += tab.g * tab.mass[-1]
            total = dist + left + right
            total = float(total)
            contacts.append(
                Contact(
                    "flat",
                    float(f.a),
                    float(f.b),
                    total,
                    float(dist),
                    (float(left), float(right)),
                    total / width,
                )
            )
    reactions = tuple(
        ClampReaction(
            "left" if side == 0 else "right",
            float(F),
            float(C),
            float(M),
            float(tab.x0 if side == 0 else tab.x1),
        )
        for side, F, C, M in clamps
    )
    return Equilibrium(
        contacts=tuple(contacts),
        clamp_reactions=reactions,
        shape=shape,
        moment_poly=mpoly,
        success=True,
        message="exact piecewise-polynomial solution; complementarity and balance verified",
        iterations=iters,
        topology=tuple(feats),
        **common,
    )


def solve_many(robot: Robot, voltage_sets, *, model: bool = False, **kwargs) -> list[Equilibrium]:
    """Equilibria for many voltage sets, each warm-started from the one before.

    ``voltage_sets`` is an (n, n_actuators) array of physical voltages (or model
    voltages with ``model=True``); other keywords go to :func:`solve`. Failures are
    returned with ``success=False`` rather than raised.
    """
    out: list[Equilibrium] = []
    prev = older = None
    kwargs.setdefault("raise_on_failure", False)
    for v in np.atleast_2d(np.asarray(voltage_sets, dtype=float)):
        key = {"model_voltages": v} if model else {"voltages": v}
        eq = solve(robot, **key, initial=warm_start(older, prev), **kwargs)
        out.append(eq)
        older, prev = (prev, eq) if eq.success else (None, None)
    return out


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
        a = f1.a if f1.kind in ("tip", "clamp") else 2 * f1.a - f0.a
        b = f1.b if f1.kind in ("tip", "clamp") else 2 * f1.b - f0.b
        if f1.kind == "flat":  # an end a flat region shares with the strip stays there
            lo, hi = prev.x_range
            a = lo if f1.a <= lo else a
            b = hi if f1.b >= hi else b
        out.append(f1.moved(a, b))
    return out
