"""Repairs and exact bump starts (piezocrawl._repair)."""

from __future__ import annotations

import math

import pytest

from piezocrawl._beam import PieceTable
from piezocrawl._repair import PAYLOAD_EDGE_SHARE, bump_reach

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
