"""The exact span kernel (``piezocrawl._beam``) on its own, one physical situation per test.

Each test builds a small :class:`~piezocrawl._beam.PieceTable` by hand, solves one span
with :func:`~piezocrawl._beam.solve_span` and compares the span's end moments and shears
(and, through :func:`deflection`, its shape) with the value a beam table gives, derived
in the test's docstring.

Conventions of the kernel (module docstring of ``_beam``): y up, bending moment
M = EI (y'' - kappa0), M' = V, M'' = -q g + f; a point force F up makes V jump by +F.
End conditions of a span: ``"clamp"`` y = y' = 0 (a clamp, or the edge of a ground
contact), ``"pin"`` y = 0 and M = 0 (a tip resting on the ground), ``"free"`` M = 0 and
V = the end's point load. A span carries the point masses at boundaries strictly inside
it and, at a free end of the strip, the end mass ``tab.end_mass``.

:func:`deflection` integrates y'' = kappa0 + M/EI numerically (Gauss-Legendre
between the table's boundaries) from the span's solved (M_a, V_a, y_a, y'_a) and the
loads written out in the test, so the shape checks do not go through the kernel's own
exact integrals.
"""

import math

import numpy as np
import pytest

from piezocrawl._beam import PieceTable, Span, solve_span

# the kernel's end conditions, as the plain strings solve_span takes
CLAMP, FREE, PIN = "clamp", "free", "pin"

# A plain strip: round numbers, not a preset (the kernel is linear in each of them)
L = 0.1  # m
EI = 0.01  # N m^2
Q = 0.04  # kg/m
G = 9.8  # m/s^2
W = Q * G  # N/m, the weight per length


def uniform(length=L, ei=EI, q=Q, kappa=0.0, g=G, point_masses=()):
    return PieceTable.build([0.0, length], [ei], [kappa], [q], list(point_masses), g)


def moment(tab: PieceTable, span: Span, x: float) -> float:
    """M(x) = M_a + V_a (x - a) - g int_a^x (x - s) q(s) ds - g sum m_k (x - x_k)
    over the masses strictly inside (a, x), written out from the statics of the span."""
    a = span.a
    m = span.Ma + span.Va * (x - a)
    for j in range(len(tab.EI)):
        lo, hi = max(tab.x[j], a), min(tab.x[j + 1], x)
        if hi > lo:
            # int_lo^hi (x - s) ds = ((x - lo)^2 - (x - hi)^2) / 2
            m -= tab.g * tab.q[j] * ((x - lo) ** 2 - (x - hi) ** 2) / 2
    for xk, mk in zip(tab.x, tab.mass, strict=True):
        if a < xk < x:
            m -= tab.g * mk * (x - xk)
    return m


def curvature(tab: PieceTable, span: Span, x: float) -> float:
    j = tab.piece_at(x)
    return tab.kappa[j] + moment(tab, span, x) / tab.EI[j]


def gauss(f, lo: float, hi: float, breaks=()) -> float:
    """int_lo^hi f by 8-point Gauss-Legendre on each stretch between ``breaks``: exact
    (to round-off) for the piecewise polynomials of degree <= 15 integrated here."""
    nodes, weights = np.polynomial.legendre.leggauss(8)
    cuts = [lo, *sorted(x for x in breaks if lo < x < hi), hi]
    total = 0.0
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        xs = 0.5 * (b - a) * nodes + 0.5 * (a + b)
        total += 0.5 * (b - a) * sum(w * f(float(x)) for w, x in zip(weights, xs, strict=True))
    return total


def deflection(tab: PieceTable, span: Span, x: float) -> float:
    """y(x) = y_a + y'_a (x - a) + int_a^x (x - s) y''(s) ds."""
    val = gauss(lambda s: (x - s) * curvature(tab, span, s), span.a, x, tab.x)
    return span.ya + span.ypa * (x - span.a) + val


def slope(tab: PieceTable, span: Span, x: float) -> float:
    """y'(x) = y'_a + int_a^x y''(s) ds."""
    return span.ypa + gauss(lambda s: curvature(tab, span, s), span.a, x, tab.x)


# --------------------------------------------------------------------------- self-weight
def test_clamped_clamped_self_weight():
    """Both ends built in, uniform load w = q g down.

    Beam tables: y = -w x^2 (L - x)^2 / (24 EI), so y(L/2) = -w L^4 / (384 EI); the
    end moments are hogging, M(0) = M(L) = EI y''(0) = -w L^2 / 12; by symmetry each end
    carries w L / 2, so V(0+) = M'(0) = +w L / 2 and V(L-) = -w L / 2.
    """
    tab = uniform()
    sp = solve_span(tab, 0.0, L, CLAMP, CLAMP)
    F = W * L
    assert sp.Ma == pytest.approx(-W * L**2 / 12, rel=1e-12)
    assert sp.Mb == pytest.approx(-W * L**2 / 12, rel=1e-12)
    assert sp.Va == pytest.approx(F / 2, rel=1e-12)
    assert sp.Vb == pytest.approx(-F / 2, rel=1e-12)
    assert (sp.ya, sp.ypa) == (0.0, 0.0)
    assert deflection(tab, sp, L / 2) == pytest.approx(-W * L**4 / (384 * EI), rel=1e-10)
    # the far clamp holds: y(L) = y'(L) = 0 (to round-off of the moment scale)
    assert abs(deflection(tab, sp, L)) < 1e-12 * W * L**4 / EI
    assert abs(slope(tab, sp, L)) < 1e-12 * W * L**3 / EI


def test_cantilever_clamped_left_self_weight():
    """Clamped at the left, free at the right: the cantilever of the beam tables.

    Statics alone: the free end has M = V = 0, so V(x) = w (L - x) and
    M(x) = -w (L - x)^2 / 2: M_a = -w L^2 / 2, V_a = w L. Tip deflection
    -w L^4 / (8 EI), tip slope -w L^3 / (6 EI).
    """
    tab = uniform()
    sp = solve_span(tab, 0.0, L, CLAMP, FREE)
    assert sp.Ma == pytest.approx(-W * L**2 / 2, rel=1e-12)
    assert sp.Va == pytest.approx(W * L, rel=1e-12)
    assert abs(sp.Mb) < 1e-12 * W * L**2
    assert abs(sp.Vb) < 1e-12 * W * L
    assert deflection(tab, sp, L) == pytest.approx(-W * L**4 / (8 * EI), rel=1e-10)
    assert slope(tab, sp, L) == pytest.approx(-W * L**3 / (6 * EI), rel=1e-10)


def test_cantilever_clamped_right_self_weight():
    """The mirror image: free at the left, clamped at the right. The span then starts at
    its free end, so the kernel returns that end's height and slope: the tip hangs
    w L^4 / (8 EI) below the clamp and rises towards it with slope +w L^3 / (6 EI);
    M_a = 0, V_a = 0 (no end mass), and at the clamp M_b = -w L^2 / 2, V_b = -w L."""
    tab = uniform()
    sp = solve_span(tab, 0.0, L, FREE, CLAMP)
    assert sp.ya == pytest.approx(-W * L**4 / (8 * EI), rel=1e-12)
    assert sp.ypa == pytest.approx(W * L**3 / (6 * EI), rel=1e-12)
    assert (sp.Ma, sp.Va) == (0.0, 0.0)
    assert sp.Mb == pytest.approx(-W * L**2 / 2, rel=1e-12)
    assert sp.Vb == pytest.approx(-W * L, rel=1e-12)
    assert abs(deflection(tab, sp, L)) < 1e-12 * W * L**4 / EI
    assert abs(slope(tab, sp, L)) < 1e-12 * W * L**3 / EI


def test_simply_supported_self_weight():
    """Both tips on the ground (pin/pin): y = 0, M = 0 at each end.

    Each support carries w L / 2, so V(0+) = w L / 2; the sagging moment at midspan is
    w L^2 / 8, the midspan deflection -5 w L^4 / (384 EI) and the end slope
    y'(0) = -w L^3 / (24 EI).
    """
    tab = uniform()
    sp = solve_span(tab, 0.0, L, PIN, PIN)
    assert sp.Ma == 0.0
    assert sp.Va == pytest.approx(W * L / 2, rel=1e-12)
    assert abs(sp.Mb) < 1e-12 * W * L**2
    assert sp.Vb == pytest.approx(-W * L / 2, rel=1e-12)
    assert sp.ypa == pytest.approx(-W * L**3 / (24 * EI), rel=1e-12)
    assert moment(tab, sp, L / 2) == pytest.approx(W * L**2 / 8, rel=1e-12)
    assert deflection(tab, sp, L / 2) == pytest.approx(-5 * W * L**4 / (384 * EI), rel=1e-10)
    assert abs(deflection(tab, sp, L)) < 1e-12 * W * L**4 / EI


def test_propped_cantilever_self_weight():
    """A tip on the ground at the left (pin), a clamp at the right.

    Beam tables (propped cantilever, uniform load): the prop carries 3 w L / 8, the
    clamp 5 w L / 8 and the fixed-end moment is -w L^2 / 8 (hogging). The deflection is
    y = -w (L^3 x - 3 L x^3 + 2 x^4) / (48 EI): slope -w L^3 / (48 EI) at the prop, and
    y' = 0 where 8 t^3 - 9 t^2 + 1 = (t - 1)(8 t^2 - t - 1) = 0, t = x / L, i.e. at
    t = (1 + sqrt(33)) / 16 ~= 0.4215, where |y| ~= 0.005416 w L^4 / EI (the tables' value).
    """
    tab = uniform()
    sp = solve_span(tab, 0.0, L, PIN, CLAMP)
    assert sp.Ma == 0.0
    assert sp.Va == pytest.approx(3 * W * L / 8, rel=1e-12)
    assert sp.Vb == pytest.approx(-5 * W * L / 8, rel=1e-12)
    assert sp.Mb == pytest.approx(-W * L**2 / 8, rel=1e-12)
    assert sp.ypa == pytest.approx(-W * L**3 / (48 * EI), rel=1e-12)
    t = (1 + math.sqrt(33)) / 16
    x_max = t * L
    y_max = (t - 3 * t**3 + 2 * t**4) / 48 * W * L**4 / EI
    assert y_max == pytest.approx(0.005416 * W * L**4 / EI, rel=1e-3)
    assert deflection(tab, sp, x_max) == pytest.approx(-y_max, rel=1e-10)
    assert abs(slope(tab, sp, x_max)) < 1e-10 * W * L**3 / EI


def test_propped_cantilever_mirrored():
    """Clamp at the left, tip on the ground at the right: the mirror of the propped
    cantilever, so M_a = -w L^2 / 8, V_a = 5 w L / 8, M_b = 0, V_b = -3 w L / 8."""
    tab = uniform()
    sp = solve_span(tab, 0.0, L, CLAMP, PIN)
    assert sp.Ma == pytest.approx(-W * L**2 / 8, rel=1e-12)
    assert sp.Va == pytest.approx(5 * W * L / 8, rel=1e-12)
    assert abs(sp.Mb) < 1e-12 * W * L**2
    assert sp.Vb == pytest.approx(-3 * W * L / 8, rel=1e-12)
    assert abs(deflection(tab, sp, L)) < 1e-12 * W * L**4 / EI


def test_span_inside_the_strip_uses_its_own_length():
    """A span [a, b] inside a longer strip is the same beam as [0, b - a]: a clamped-
    clamped span of length l = 0.04 m from x = 0.03 m has end moments -w l^2 / 12."""
    tab = uniform()
    a, b = 0.03, 0.07
    ell = b - a
    sp = solve_span(tab, a, b, CLAMP, CLAMP)
    assert sp.Ma == pytest.approx(-W * ell**2 / 12, rel=1e-12)
    assert sp.Va == pytest.approx(W * ell / 2, rel=1e-12)
    assert deflection(tab, sp, 0.5 * (a + b)) == pytest.approx(-W * ell**4 / (384 * EI), rel=1e-10)


@pytest.mark.parametrize("ends", [(FREE, FREE), (FREE, PIN), (PIN, FREE)])
def test_unsupported_span_is_rejected(ends):
    """A span with neither end able to take a moment and a shear together cannot carry
    its weight (a mechanism): the kernel refuses it rather than divide by zero."""
    with pytest.raises(ValueError, match="cannot be in equilibrium"):
        solve_span(uniform(), 0.0, L, *ends)


# --------------------------------------------------------------------------- natural curvature
def test_natural_curvature_free_shape_is_the_circle_arc():
    """No gravity, uniform kappa0, clamped at one end, free at the other: nothing loads
    the beam, so M = 0 everywhere and the shape is the free arc y = kappa0 x^2 / 2 (a
    circle of radius 1/kappa0 in the small-slope limit): tip height kappa0 L^2 / 2."""
    kappa = 0.5  # 1/m
    tab = uniform(kappa=kappa, g=0.0)
    sp = solve_span(tab, 0.0, L, CLAMP, FREE)
    assert (sp.Ma, sp.Va, sp.Mb, sp.Vb) == (0.0, 0.0, 0.0, 0.0)
    for x in (0.25 * L, 0.5 * L, L):
        assert deflection(tab, sp, x) == pytest.approx(kappa * x**2 / 2, rel=1e-12)


def test_natural_curvature_held_straight_by_two_clamps():
    """No gravity, two clamps: y = 0 is compatible with both, so y'' = 0 and the clamps
    hold the constant moment M = EI (0 - kappa0) = -EI kappa0, with no shear."""
    kappa = 0.5
    tab = uniform(kappa=kappa, g=0.0)
    sp = solve_span(tab, 0.0, L, CLAMP, CLAMP)
    assert sp.Ma == pytest.approx(-EI * kappa, rel=1e-12)
    assert sp.Mb == pytest.approx(-EI * kappa, rel=1e-12)
    assert abs(sp.Va) < 1e-12 * EI * kappa / L


def test_natural_curvature_on_two_tips():
    """No gravity, both tips on the ground: M = 0 at both ends and no load, so M = 0
    and the free arc through both tips, y = kappa0 x (x - L) / 2: y'(0) = -kappa0 L / 2,
    and the lowest point -kappa0 L^2 / 8 at midspan."""
    kappa = 0.5
    tab = uniform(kappa=kappa, g=0.0)
    sp = solve_span(tab, 0.0, L, PIN, PIN)
    assert (sp.Ma, sp.Va) == (0.0, 0.0)
    assert sp.ypa == pytest.approx(-kappa * L / 2, rel=1e-12)
    assert deflection(tab, sp, L / 2) == pytest.approx(-kappa * L**2 / 8, rel=1e-12)


def test_curvature_and_gravity_superpose():
    """The span problem is linear: kappa0 and gravity together give the sum of the two
    cases. Cantilever clamped at the left: tip y = kappa0 L^2 / 2 - w L^4 / (8 EI)."""
    kappa = 0.5
    tab = uniform(kappa=kappa)
    sp = solve_span(tab, 0.0, L, CLAMP, FREE)
    expected = kappa * L**2 / 2 - W * L**4 / (8 * EI)
    assert deflection(tab, sp, L) == pytest.approx(expected, rel=1e-10)
    # M does not see kappa0 at all when the span is statically determinate
    assert sp.Ma == pytest.approx(-W * L**2 / 2, rel=1e-12)


# --------------------------------------------------------------------------- point masses
def test_cantilever_with_tip_mass():
    """A mass m at the free end (the strip's end mass): superposition of the self-weight
    cantilever and a tip load P = m g, whose tip deflection is P L^3 / (3 EI):
    y(L) = -w L^4 / (8 EI) - P L^3 / (3 EI); V_a = w L + P, M_a = -w L^2/2 - P L;
    at the free end the shear just inside balances the mass, V_b = P."""
    m = 0.002
    P = m * G
    tab = uniform(point_masses=[(L, m)])
    assert tab.end_mass(1) == m and tab.end_mass(0) == 0.0
    sp = solve_span(tab, 0.0, L, CLAMP, FREE)
    assert sp.Va == pytest.approx(W * L + P, rel=1e-12)
    assert sp.Ma == pytest.approx(-W * L**2 / 2 - P * L, rel=1e-12)
    assert sp.Vb == pytest.approx(P, rel=1e-12)
    assert abs(sp.Mb) < 1e-12 * (W * L + P) * L
    expected = -W * L**4 / (8 * EI) - P * L**3 / (3 * EI)
    assert deflection(tab, sp, L) == pytest.approx(expected, rel=1e-10)


def test_left_tip_mass_on_a_right_clamped_cantilever():
    """The end mass at the left free end enters as V_a = -m g (the shear just inside
    the end balances the mass) and the tip hangs by P L^3 / (3 EI) more, its slope
    rising by P L^2 / (2 EI)."""
    m = 0.002
    P = m * G
    tab = uniform(point_masses=[(0.0, m)])
    sp = solve_span(tab, 0.0, L, FREE, CLAMP)
    assert sp.Va == pytest.approx(-P, rel=1e-12)
    assert sp.ya == pytest.approx(-W * L**4 / (8 * EI) - P * L**3 / (3 * EI), rel=1e-12)
    assert sp.ypa == pytest.approx(W * L**3 / (6 * EI) + P * L**2 / (2 * EI), rel=1e-12)


def test_clamped_clamped_with_central_point_mass():
    """A mass m at midspan of a built-in beam: beam tables give fixed-end moments
    -P L / 8 and a central deflection P L^3 / (192 EI); with the self-weight, by
    superposition, M_a = -w L^2 / 12 - P L / 8 and
    y(L/2) = -w L^4 / (384 EI) - P L^3 / (192 EI). The shear drops by P at the mass."""
    m = 0.002
    P = m * G
    tab = uniform(point_masses=[(L / 2, m)])
    assert tab.x == (0.0, L / 2, L)
    sp = solve_span(tab, 0.0, L, CLAMP, CLAMP)
    assert sp.Ma == pytest.approx(-W * L**2 / 12 - P * L / 8, rel=1e-12)
    assert sp.Va == pytest.approx((W * L + P) / 2, rel=1e-12)
    assert sp.Vb == pytest.approx(-(W * L + P) / 2, rel=1e-12)
    expected = -W * L**4 / (384 * EI) - P * L**3 / (192 * EI)
    assert deflection(tab, sp, L / 2) == pytest.approx(expected, rel=1e-10)


def test_off_centre_point_mass_on_a_simply_supported_beam():
    """q = 0, a mass at x = c on tips at 0 and L: the reactions are P (L - c)/L and
    P c / L (lever rule), and the deflection under the load is
    -P c^2 (L - c)^2 / (3 EI L)."""
    m, c = 0.002, 0.03
    P = m * G
    tab = uniform(q=0.0, point_masses=[(c, m)])
    sp = solve_span(tab, 0.0, L, PIN, PIN)
    assert sp.Va == pytest.approx(P * (L - c) / L, rel=1e-12)
    assert sp.Vb == pytest.approx(-P * c / L, rel=1e-12)
    expected = -P * c**2 * (L - c) ** 2 / (3 * EI * L)
    assert deflection(tab, sp, c) == pytest.approx(expected, rel=1e-10)


def test_mass_at_the_span_start_belongs_to_the_neighbour():
    """A span [a, b] carries the masses strictly inside it: a mass exactly at a is
    carried by the contact at a (it enters that contact's force, not this span), so a
    clamped-clamped span starting there is loaded by its own weight only."""
    tab = uniform(point_masses=[(0.04, 0.01)])
    sp = solve_span(tab, 0.04, L, CLAMP, CLAMP)
    ell = L - 0.04
    assert sp.Ma == pytest.approx(-W * ell**2 / 12, rel=1e-12)
    assert sp.Va == pytest.approx(W * ell / 2, rel=1e-12)


# --------------------------------------------------------------------------- pieces
def test_stiffness_jump_free_clamp_tip_load():
    """Two pieces of different EI (EI1 on [0, L1], EI2 on [L1, L]), free at the left
    with an end mass m, clamped at the right, q = 0. Statics: M(x) = -P x (x from the
    free end). Unit-load method: the tip deflection is
    int_0^L P x^2 / EI(x) dx = P L1^3 / (3 EI1) + P (L^3 - L1^3) / (3 EI2), and the tip
    slope int_0^L P x / EI(x) dx = P L1^2 / (2 EI1) + P (L^2 - L1^2) / (2 EI2)."""
    m, L1, EI1, EI2 = 0.002, 0.04, 0.004, 0.02
    P = m * G
    tab = PieceTable.build([0.0, L1, L], [EI1, EI2], [0.0, 0.0], [0.0, 0.0], [(0.0, m)], G)
    sp = solve_span(tab, 0.0, L, FREE, CLAMP)
    tip = P * L1**3 / (3 * EI1) + P * (L**3 - L1**3) / (3 * EI2)
    tip_slope = P * L1**2 / (2 * EI1) + P * (L**2 - L1**2) / (2 * EI2)
    assert sp.ya == pytest.approx(-tip, rel=1e-12)
    assert sp.ypa == pytest.approx(tip_slope, rel=1e-12)


def test_stiffness_jump_clamped_clamped_compatibility():
    """Two clamps, a stiffness jump at L1 and a curvature jump with it (kappa0 on the
    first piece only), gravity on: statically indeterminate. M(x) = M_a + V_a x - w x^2/2
    follows from the two compatibility conditions of the clamps,
    y'(L) = int y'' = 0 and y(L) - L y'(L) = -int x y'' = 0 with y'' = kappa0 + M/EI:
    a 2x2 linear system whose coefficients we integrate here by quadrature. The shape is
    C1 across the jump (y' continuous) while y'' jumps by the change of kappa0 + M/EI;
    M itself is continuous (no point couple acts there)."""
    L1, EI1, EI2, k1 = 0.04, 0.004, 0.02, 0.8
    tab = PieceTable.build([0.0, L1, L], [EI1, EI2], [k1, 0.0], [Q, Q], [], G)

    def integral(f):
        return gauss(f, 0.0, L, [L1])

    def inv(x):
        return 1 / EI1 if x < L1 else 1 / EI2

    def kap(x):
        return k1 if x < L1 else 0.0

    # int (kappa0 + (Ma + Va x - w x^2/2) / EI) x^p dx = 0 for p = 0, 1
    A = np.array(
        [
            [integral(lambda x: inv(x)), integral(lambda x: x * inv(x))],
            [integral(lambda x: x * inv(x)), integral(lambda x: x * x * inv(x))],
        ]
    )
    rhs = -np.array(
        [
            integral(lambda x: kap(x) - W * x**2 / 2 * inv(x)),
            integral(lambda x: x * (kap(x) - W * x**2 / 2 * inv(x))),
        ]
    )
    Ma, Va = np.linalg.solve(A, rhs)
    sp = solve_span(tab, 0.0, L, CLAMP, CLAMP)
    assert sp.Ma == pytest.approx(Ma, rel=1e-10)
    assert sp.Va == pytest.approx(Va, rel=1e-10)
    # equilibrium of the whole span: the end shears carry the weight
    assert sp.Va - sp.Vb == pytest.approx(W * L, rel=1e-12)
    # the far clamp holds, and the slope is continuous across the jump (the two sides
    # integrated separately agree at L1)
    scale = abs(k1) * L
    assert abs(slope(tab, sp, L)) < 1e-10 * scale
    assert abs(deflection(tab, sp, L)) < 1e-10 * scale * L
    left = slope(tab, sp, L1 - 1e-9)
    right = slope(tab, sp, L1 + 1e-9)
    assert abs(left - right) < 1e-8 * scale
    jump = curvature(tab, sp, L1 + 1e-12) - curvature(tab, sp, L1 - 1e-12)
    m1 = moment(tab, sp, L1)
    assert jump == pytest.approx((0.0 + m1 / EI2) - (k1 + m1 / EI1), rel=1e-6)


def test_moment_and_shear_continue_across_a_stiffness_jump():
    """A piece boundary with no mass on it is not a load: M and V carry straight across
    it, so whatever the stiffness ratio, the statics of the whole span hold,
    M_b = M_a + V_a L - w L^2 / 2 and V_b = V_a - w L."""
    L1 = 0.03
    tab = PieceTable.build([0.0, L1, L], [EI, 3 * EI], [0.0, 0.0], [Q, Q], [], G)
    sp = solve_span(tab, 0.0, L, CLAMP, CLAMP)
    assert sp.Mb == pytest.approx(sp.Ma + sp.Va * L - W * L**2 / 2, rel=1e-12)
    assert sp.Vb == pytest.approx(sp.Va - W * L, rel=1e-12)


# --------------------------------------------------------------------------- bookkeeping
def test_piece_table_inserts_a_boundary_at_an_inner_mass():
    """A mass between segment edges becomes a piece boundary; both new pieces keep the
    segment's EI, kappa0 and q, and the mass sits at that boundary."""
    tab = PieceTable.build(
        [-0.1, 0.0, 0.1], [1.0, 2.0], [0.1, -0.2], [0.03, 0.05], [(0.04, 0.003)], 9.8
    )
    assert tab.x == (-0.1, 0.0, 0.04, 0.1)
    assert tab.EI == (1.0, 2.0, 2.0)
    assert tab.kappa == (0.1, -0.2, -0.2)
    assert tab.q == (0.03, 0.05, 0.05)
    assert tab.mass == (0.0, 0.0, 0.003, 0.0)
    assert (tab.x0, tab.x1) == (-0.1, 0.1)
    assert tab.piece_at(0.02) == 1 and tab.piece_at(0.05) == 2
    assert tab.piece_at(-1.0) == 0 and tab.piece_at(1.0) == 2  # clipped to the strip
    assert tab.mass_at(0.04) == 0.003 and tab.mass_at(0.05) == 0.0


def test_piece_table_masses_at_one_place_add_up():
    """Two masses at the same place, and one within 1e-9 of the length of an edge,
    land on one boundary: total mass is conserved and no sub-nanometre piece appears."""
    length = 0.2
    near_edge = 1e-9 * length * 0.5
    tab = PieceTable.build(
        [-0.1, 0.0, 0.1],
        [1.0, 1.0],
        [0.0, 0.0],
        [0.03, 0.03],
        [(0.05, 0.001), (0.05, 0.002), (near_edge, 0.004), (0.1, 0.005)],
        9.8,
    )
    assert tab.x == (-0.1, 0.0, 0.05, 0.1)
    assert tab.mass == pytest.approx((0.0, 0.004, 0.003, 0.005), abs=1e-18)
    assert tab.end_mass(1) == 0.005 and tab.end_mass(0) == 0.0
    strip = sum(q * (b - a) for q, a, b in zip(tab.q, tab.x[:-1], tab.x[1:], strict=True))
    assert strip + sum(tab.mass) == pytest.approx(0.03 * 0.2 + 0.012, rel=1e-14)


def test_piece_table_data_are_plain_floats():
    """The kernel's scalar loops run on Python floats (numpy scalars are several times
    slower there), whatever array type the caller passes."""
    tab = PieceTable.build(
        np.array([0.0, 0.1]), np.array([EI]), np.array([0.0]), np.array([Q]), [], G
    )
    for seq in (tab.x, tab.EI, tab.kappa, tab.q, tab.mass):
        assert all(type(v) is float for v in seq)
    assert type(tab.g) is float


@pytest.mark.parametrize("left", [True, False])
def test_clamp_forces_of_a_cantilever_are_a_named_record(left):
    """A plain strip clamped at one end and free at the other (kappa0 = 0), from the
    free body by hand: the clamp carries the whole weight, F = W L up; the weight acts
    L/2 from the clamp, a moment of -+ W L^2 / 2 about it (clockwise on a left clamp),
    so the clamp's couple is +- W L^2 / 2; the strip hogs at the clamp, M = -W L^2 / 2
    on either side (left M(x0+) = -C, right M(x1-) = +C)."""
    from piezocrawl._beam import CLAMPED, ClampForces, Feature, point_forces

    tab = uniform()
    end = 0.0 if left else L
    span = solve_span(tab, 0.0, L, CLAMP, FREE) if left else solve_span(tab, 0.0, L, FREE, CLAMP)
    forces, clamps = point_forces(tab, [Feature(CLAMPED, end, end)], [span])
    assert forces == []
    (c,) = clamps
    assert isinstance(c, ClampForces)
    assert c.left is left and c.position == end
    assert c.force == pytest.approx(W * L, rel=1e-12)
    assert c.couple == pytest.approx((1 if left else -1) * W * L**2 / 2, rel=1e-12)
    assert c.bending_moment == pytest.approx(-W * L**2 / 2, rel=1e-12)


# --------------------------------------------------------------------------- bounded fallback
def _lift_off(start):
    """A curled uniform strip flat from its left end to b, lifted beyond: the overhang
    x1 - b is a cantilever whose clamp moment -w (x1 - b)^2 / 2 must be the flat's
    -EI kappa0, so the edge is b* = x1 - sqrt(2 EI kappa0 / w) (the paper's L_SUS).
    solve_bounded confines b to the midpoints to its neighbours (the strip's ends):
    [(x0 + start) / 2, (start + x1) / 2]."""
    from piezocrawl._beam import FLAT, Feature

    half, kappa = 0.25, 0.8
    tab = PieceTable.build([-half, half], [EI], [kappa], [Q], [], G)
    return tab, [Feature(FLAT, -half, start)], half - math.sqrt(2 * EI * kappa / W), EI * kappa


@pytest.mark.parametrize("compiled", [True, False])
def test_the_bounded_fallback_finds_the_lift_off_edge(compiled, monkeypatch):
    """From 4.8 cm off (start 0, box [-0.125, 0.125] m) both paths return b* to 1e-12 m;
    the compiled one never calls scipy (it did before the kernel: this failed there)."""
    import scipy.optimize

    from piezocrawl import _beam

    tab, feats, b_star, scale = _lift_off(0.0)
    assert -0.125 < b_star < 0.125
    calls = []
    real = scipy.optimize.least_squares
    monkeypatch.setattr(
        scipy.optimize, "least_squares", lambda *a, **k: calls.append(1) or real(*a, **k)
    )
    previous = _beam.set_compiled(compiled)
    try:
        feats, _, _ = _beam.solve_bounded(tab, feats, scale=scale)
    finally:
        _beam.set_compiled(previous)
    assert feats[0].b == pytest.approx(b_star, abs=1e-12)
    assert len(calls) == (0 if compiled else 1)


@pytest.mark.parametrize("compiled", [True, False])
def test_the_bounded_fallback_reports_a_bound_it_ends_on(compiled):
    """Started at -0.2 m the box is [-0.225, 0.025] m and b* (48 mm) lies above it: the
    least squares of the monotone residual end on the upper bound, BoundReached, with
    the same last iterate on both paths."""
    from piezocrawl import _beam

    tab, feats, b_star, scale = _lift_off(-0.2)
    assert b_star > 0.025
    previous = _beam.set_compiled(compiled)
    try:
        with pytest.raises(_beam.BoundReached) as info:
            _beam.solve_bounded(tab, feats, scale=scale)
    finally:
        _beam.set_compiled(previous)
    b = info.value.features[0].b
    assert 0.025 - _beam.ON_BOUND * 0.25 < b <= 0.025


@pytest.mark.parametrize("last_resort", [True, False])
def test_scipy_runs_only_where_the_kernel_cannot_go_on(last_resort, monkeypatch):
    """A kernel that reports TRF_FAILED hands over to scipy's least squares (one call,
    b* found) when SCIPY_LAST_RESORT is set, and is NoConvergence otherwise."""
    import scipy.optimize

    from piezocrawl import _beam, _kernel

    tab, feats, b_star, scale = _lift_off(0.0)
    real = _kernel.bounded_trf
    monkeypatch.setattr(_kernel, "bounded_trf", lambda *a: (_kernel.TRF_FAILED, *real(*a)[1:]))
    calls = []
    real_ls = scipy.optimize.least_squares
    monkeypatch.setattr(
        scipy.optimize, "least_squares", lambda *a, **k: calls.append(1) or real_ls(*a, **k)
    )
    monkeypatch.setattr(_beam, "SCIPY_LAST_RESORT", last_resort)
    previous = _beam.set_compiled(True)
    try:
        if last_resort:
            feats, _, _ = _beam.solve_bounded(tab, feats, scale=scale)
            assert feats[0].b == pytest.approx(b_star, abs=1e-12) and calls == [1]
        else:
            with pytest.raises(_beam.NoConvergence):
                _beam.solve_bounded(tab, feats, scale=scale)
            assert calls == []
    finally:
        _beam.set_compiled(previous)
