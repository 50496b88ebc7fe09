"""Tests of piezocrawl._dips: every dip below the ground, and the topology repairing all."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import PPoly

from piezocrawl import _beam, _dips, load_robot, solve
from piezocrawl._beam import FLAT, POINT, TIP, Feature, PieceTable, solve_span, spans_of
from piezocrawl._dips import dips, every_dip
from piezocrawl._tolerances import Tolerances

EI = 0.41641 * 0.025  # N m^2, whole width
Q = 1.46362 * 0.025  # kg/m
G = 9.8
L = 0.1


def straight_strip() -> PieceTable:
    """A stress-free strip of length L in two pieces: lying on the ground it is flat."""
    return PieceTable.build([-L / 2, 0.0, L / 2], [EI] * 2, [0.0, 0.0], [Q] * 2, [], G)


def test_dips_are_the_lowest_points_of_each_stretch():
    """A straight strip held on two touch points at -+L/5 sags below the ground in all
    three stretches: the middle one deepest at x = 0 (symmetry), each overhang at its
    free end (y' there has the overhang's sign all along). The dips agree with the
    minima of each stretch on a dense grid of the same polynomials (to a sample
    spacing in x; y no lower than the grid's minimum, and close to it)."""
    tab = straight_strip()
    feats = [Feature(POINT, -L / 5, -L / 5), Feature(POINT, L / 5, L / 5)]
    spans = [solve_span(tab, *s) for s in spans_of(tab, feats)]
    pieces = _beam.shape_pieces(tab, feats, spans)
    tol = Tolerances.for_table(tab, Q * G * L)
    found = dips(pieces, feats, tol)
    assert len(found) == 3
    assert [y for _, y in found] == sorted(y for _, y in found)  # deepest first
    shape = PPoly(pieces[1], pieces[0])
    xs = np.linspace(-L / 2, L / 2, 200001)
    ys = shape(xs)
    spacing = (L / 2) / 15  # a piece is L/2 (feature edges add breaks), 16 samples
    for lo, hi, where in ((-L / 2, -L / 5, -L / 2), (-L / 5, L / 5, 0.0), (L / 5, L / 2, L / 2)):
        inside = (xs >= lo) & (xs <= hi)
        y_min = ys[inside].min()
        (x, y), = [d for d in found if lo <= d[0] <= hi]
        assert abs(x - where) <= spacing
        assert y >= y_min - 1e-18
        assert y == pytest.approx(y_min, rel=0.05)


def test_no_dips_on_a_solution_that_passes():
    """The straight strip lying flat over its whole length has y = 0: no dip."""
    tab = straight_strip()
    feats = [Feature(FLAT, -L / 2, L / 2)]
    spans = [solve_span(tab, *s) for s in spans_of(tab, feats)]
    pieces = _beam.shape_pieces(tab, feats, spans)
    assert dips(pieces, feats, Tolerances.for_table(tab, Q * G * L)) == []


def test_every_dip_widens_one_touch_point_to_both_dips():
    """Dips 1.5 mm right and 1 mm left of one touch point (both within the 2 mm
    neighbourhood, 0.02 L): the deeper one widens the point into a flat from the point
    to it (padded by flat_pad = 0.1 mm, 1e-3 L), the other widens that flat to itself:
    one flat from -1.1 to 1.6 mm. A single dip is no combination (None); dips at both
    free ends become tips."""
    tab = straight_strip()
    tol = Tolerances.for_table(tab, Q * G * L)
    point = [Feature(POINT, 0.0, 0.0)]
    out = every_dip(point, [(0.0015, -2e-9), (-0.001, -1e-9)], tab, tol)
    assert out is not None and len(out) == 1 and out[0].kind == FLAT
    assert out[0].a == pytest.approx(-0.0011, abs=1e-15)
    assert out[0].b == pytest.approx(0.0016, abs=1e-15)
    assert every_dip(point, [(0.0015, -2e-9)], tab, tol) is None
    ends = every_dip(point, [(-L / 2, -1e-6), (L / 2, -1e-6)], tab, tol)
    assert ends == [Feature(TIP, -L / 2, -L / 2), *point, Feature(TIP, L / 2, L / 2)]


@pytest.mark.slow
def test_forty_actuators_same_equilibria_with_and_without_every_dip(monkeypatch):
    """The topology that repairs every dip at once changes the path of the search, not
    its answer: 40 actuators (the paper's segments repeated) at random voltages over
    the ratings give the same contacts and forces to 1e-12 with it and with the
    search repairing one dip per topology (COMBO_FAILURES = 0), in fewer topologies.
    Positions to 1e-12 m + 1e-12 relative, as the regression set compares them: two
    certified solutions of one topology reached along different paths agree to Newton's
    last digits, 1.3e-12 m at x = -1.38 m on this 4 m strip (3e-13 of its length)."""
    paper = load_robot("paper")
    robot = paper.with_segments([i % 5 for i in range(40)], name="paper-40")
    rng = np.random.default_rng(3)
    lo = np.array([robot.actuator_type(i).voltage_min for i in range(40)])
    hi = np.array([robot.actuator_type(i).voltage_max for i in range(40)])
    sets = lo + (hi - lo) * rng.random((4, 40))
    with_combo = [solve(robot, v) for v in sets]
    monkeypatch.setattr(_dips, "COMBO_FAILURES", 0)
    without = [solve(robot, v) for v in sets]
    weight = robot.total_mass * robot.gravity
    for a, b in zip(with_combo, without, strict=True):
        assert [c.kind for c in a.contacts] == [c.kind for c in b.contacts]
        for ca, cb in zip(a.contacts, b.contacts, strict=True):
            assert ca.x_start == pytest.approx(cb.x_start, abs=1e-12, rel=1e-12)
            assert ca.x_end == pytest.approx(cb.x_end, abs=1e-12, rel=1e-12)
        assert np.allclose(a.actuator_contact_force, b.actuator_contact_force, rtol=0,
                           atol=1e-12 * weight)
    assert sum(e.topologies_tried for e in with_combo) < sum(e.topologies_tried for e in without)
