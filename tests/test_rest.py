"""The zero-gravity rest position (:mod:`piezocrawl._rest`).

Its free shape is evaluated in Python floats as ``PPoly`` evaluates it; the checks
here are that it gives PPoly's bits (the reference: scipy itself), and that the rest
position is the supporting line of the lower convex hull beneath the centre of mass,
checked by brute force on a dense grid (nothing below the line, contacts either side
of the centre of mass or one at it)."""

import numpy as np
import pytest
from scipy.interpolate import PPoly

from piezocrawl._beam import PieceTable
from piezocrawl._rest import _FreeShape, rest_position


def _table(rng, n: int) -> PieceTable:
    edges = np.cumsum(np.r_[0.0, rng.uniform(0.02, 0.12, n)])
    edges -= edges[-1] / 2
    kappa = rng.choice([-1.0, 1.0], n) * 10 ** rng.uniform(-4, 0.5, n)
    kappa[rng.random(n) < 0.2] = 0.0
    return PieceTable.build(edges, [1e-3] * n, kappa, [0.1] * n, [], 0.0)


@pytest.mark.parametrize("seed", range(6))
def test_free_shape_has_ppoly_bits(seed):
    rng = np.random.default_rng(seed)
    tab = _table(rng, int(rng.integers(1, 10)))
    shape = _FreeShape(tab)
    free = PPoly(np.array(shape.coef).T, np.array(tab.x))
    x = np.concatenate([rng.uniform(tab.x0, tab.x1, 200), tab.x])
    assert [shape.value(float(v)) for v in x] == [float(v) for v in free(x)]


@pytest.mark.parametrize("seed", range(12))
def test_rest_position_is_the_supporting_line_under_the_centre_of_mass(seed):
    rng = np.random.default_rng(100 + seed)
    tab = _table(rng, int(rng.integers(1, 10)))
    com = float(rng.uniform(0.8 * tab.x0, 0.8 * tab.x1))
    poly, contacts = rest_position(tab, com)
    x = np.linspace(tab.x0, tab.x1, 20001)
    scale = float(np.ptp(poly(x))) + 1e-12
    assert np.min(poly(x)) >= -1e-9 * scale  # nothing below the line
    assert np.abs(poly(np.array(contacts))).max() <= 1e-12 * scale  # it touches there
    # a supporting line touching either side of the centre of mass (or at it) is the
    # lower hull's line there
    assert contacts[0] <= com + 1e-12 and contacts[-1] >= com - 1e-12
