"""Repairs and exact bump starts (piezocrawl._repair)."""

from __future__ import annotations

import math

import pytest

from piezocrawl._beam import FLAT, POINT, Feature, PieceTable
from piezocrawl._repair import OFF_JUNCTION_SHARE, PAYLOAD_EDGE_SHARE, bump_reach, off_junctions
from piezocrawl._topology import Tolerances

EI = 0.41641 * 0.025  # N m^2, whole width (the paper laminate)
Q = 1.46362 * 0.025  # kg/m
G = 9.8
K = 1e-3  # 1/m: the right piece's natural curvature, dM = EI K


def _table(masses):
    return PieceTable.build([-0.1, 0.0, 0.1], [EI, EI], [0.0, K], [Q, Q], masses, G)


def test_bump_reach_is_the_exact_bump_without_payloads():
    """l = sqrt(2 EI K / (q g)) = 7.6 mm: the bump reaches 1.038 l into the uncurled
    left piece (kappa0 = 0 < K) and 0.278 l into the curled one (test_topology)."""
    ell = math.sqrt(2 * EI * K / (Q * G))
    left, right = bump_reach(_table([]), 0.0)
    assert left == pytest.approx(1.03795485 * ell, rel=1e-9)
    assert right == pytest.approx(0.27811916 * ell, rel=1e-9)
    # a payload beyond the reach changes nothing
    assert bump_reach(_table([(-0.01, 0.01)]), 0.0) == (left, right)


def test_a_payload_inside_the_reach_pins_the_edge_just_beyond_it():
    """A 10 g payload 1 mm left of the junction, inside the 7.9 mm the bump would reach:
    the flat's edge starts 1 % of the way from the payload to the bump's own edge; the
    other side is unchanged."""
    ell = math.sqrt(2 * EI * K / (Q * G))
    left, right = bump_reach(_table([(-0.001, 0.01)]), 0.0)
    assert left == pytest.approx(0.001 + PAYLOAD_EDGE_SHARE * (1.03795485 * ell - 0.001))
    assert 0.001 < left < 0.0011
    assert right == pytest.approx(0.27811916 * ell, rel=1e-9)


def test_reseat_bumps_with_edges_moves_a_flat_ending_on_the_junction():
    """A coarse QP's flat may end exactly on a junction's node: the plain re-seat only
    moves bumps strictly between two contacts and leaves it; with ``edges`` the flat
    that ends at the junction is cut back to the bump's exact left edge and the next
    one starts at its right edge, x_j - left and x_j + right of bump_reach."""
    from piezocrawl._beam import FLAT, Feature
    from piezocrawl._repair import reseat_bumps
    from piezocrawl._tolerances import Tolerances

    g = 9.8
    # EI 0.4 N m^2, kappa0 0 | 0.01 1/m: a moment jump of 0.004 N m at 0
    tab = PieceTable.build([-0.2, 0.0, 0.2], [0.4, 0.4], [0.0, 0.01], [1.5, 1.5], [], g)
    tol = Tolerances.for_table(tab, 1.5 * g * 0.4)
    feats = [Feature(FLAT, -0.15, 0.0), Feature(FLAT, 0.01, 0.15)]
    assert reseat_bumps(tab, feats, tol) is None
    left, right = bump_reach(tab, 0.0)
    assert reseat_bumps(tab, feats, tol, edges=True) == [
        Feature(FLAT, -0.15, -left), Feature(FLAT, right, 0.15)]


@pytest.mark.parametrize("volts", [[2.19, 0.6, 4.25, 0.0, 1.25], [1.16, 0.0, 3.36, 0.91, 0.0]])
def test_a_near_flat_strip_needs_no_bounded_fallback(volts, monkeypatch):
    """A strip of a few volts lying within a micrometre of the ground: Newton fails on the
    first QP's flats (ending on the junctions' nodes, bumps a mesh cell wide) and, before
    this, the bounded least-squares fallback solved them. Re-seated at the exact bump
    edges (RESEAT_FIRST), Newton certifies the same equilibrium without the fallback:
    the same contacts, forces and heights to 1e-12 as the fallback's path."""
    import numpy as np

    import piezocrawl._search as search_module
    from piezocrawl import _beam, load_robot, solve

    robot = load_robot("paper")
    calls = []
    real = _beam.solve_bounded

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(_beam, "solve_bounded", counted)
    now = solve(robot, volts)
    assert now.success and not calls
    monkeypatch.setattr(search_module, "RESEAT_FIRST", False)
    before = solve(robot, volts)
    assert before.success and calls
    assert [c.kind for c in now.contacts] == [c.kind for c in before.contacts]
    for a, b in zip(now.contacts, before.contacts, strict=True):
        assert a.x_start == pytest.approx(b.x_start, abs=1e-12)
        assert a.x_end == pytest.approx(b.x_end, abs=1e-12)
        assert a.force == pytest.approx(b.force, abs=1e-12)
    x = now.grid(201)
    np.testing.assert_allclose(now.height(x), before.height(x), rtol=0, atol=1e-12)


def test_off_junctions_moves_only_a_flat_edge_on_a_junction_node():
    """The strip [-0.1, 0.1] m with its junction at 0 (a moment jump EI K): a flat
    [-0.08, 0] ending on it gets its edge 10 % of its 80 mm, 8 mm, inside (by hand:
    [-0.08, -0.008]); its edge on the strip's end and a touch point stay; a flat ending
    2 mm off the node, a flat whose both edges lie on nodes, or a junction without a
    moment jump, is left alone (None)."""
    assert OFF_JUNCTION_SHARE == 0.1
    tol = Tolerances.for_table(_table([]), 0.2 * Q * G)
    feats = [Feature(FLAT, -0.1, 0.0), Feature(POINT, 0.05, 0.05)]
    moved = off_junctions(_table([]), feats, tol)
    assert moved[1] == feats[1]
    assert moved[0].a == -0.1 and moved[0].b == pytest.approx(-0.01, abs=1e-15)
    feats = [Feature(FLAT, -0.08, 0.0)]
    assert off_junctions(_table([]), feats, tol)[0].b == pytest.approx(-0.008, abs=1e-15)
    assert off_junctions(_table([]), [Feature(FLAT, -0.08, -0.002)], tol) is None
    # both edges on nodes (junctions at -0.05 and 0): left alone
    two = PieceTable.build([-0.1, -0.05, 0.0, 0.1], [EI] * 3, [0.0, K, 0.0], [Q] * 3, [], G)
    assert off_junctions(two, [Feature(FLAT, -0.05, 0.0)], tol) is None
    assert off_junctions(two, [Feature(FLAT, -0.07, 0.0)], tol)[0].b == pytest.approx(-0.007)
    flat_table = PieceTable.build([-0.1, 0.0, 0.1], [EI, EI], [0.0, 0.0], [Q, Q], [], G)
    assert off_junctions(flat_table, [Feature(FLAT, -0.08, 0.0)], tol) is None
