"""The gait ramp's exact ramp fractions and the contact tracks' matching.

The ramp fractions (:func:`piezocrawl._ramp.ratio`, ``midpoint``, ``before``) are
checked against Python's own exact rationals (``fractions.Fraction``); the tracks'
matching (:func:`piezocrawl._motion.update_tracks`) against the greedy matching of
every (contact, track) pair nearest first, written out here.
"""

from __future__ import annotations

import copy
from fractions import Fraction
from types import SimpleNamespace

from hypothesis import given, settings
from hypothesis import strategies as st

from piezocrawl._motion import ContactTrack, update_tracks
from piezocrawl._ramp import before, midpoint, ratio

sizes = st.integers(min_value=1, max_value=10**6)
fractions = st.tuples(st.integers(min_value=0, max_value=10**6), sizes)


@given(fractions, fractions)
@settings(max_examples=300, deadline=None)
def test_ramp_fractions_are_exact_rationals(x, y):
    fx, fy = Fraction(*x), Fraction(*y)
    rx, ry = ratio(*x), ratio(*y)
    assert rx == (fx.numerator, fx.denominator)  # lowest terms: equal values, equal keys
    assert before(rx, ry) == (fx < fy)
    mid = midpoint(rx, ry)
    assert Fraction(*mid) == (fx + fy) / 2
    assert mid == ratio(*mid)
    assert rx[0] / rx[1] == float(fx)  # the voltages of the same float


def test_bisection_points_meet_finer_substeps():
    """A coarse ramp's bisection midpoint is the same key as a finer ramp's substep."""
    lo, hi = ratio(3, 10), ratio(4, 10)
    assert midpoint(lo, hi) == ratio(7, 20)
    assert midpoint(midpoint(lo, hi), hi) == ratio(15, 40)


def _reference_tracks(tracks, middles, slip, owner, reach):
    """Every (contact, track) pair sorted by distance, taken greedily (the matching's
    definition)."""
    alive = [t for t in tracks if not t.lifted]
    pieces = []
    for k, x in enumerate(middles):
        mine = [v for o, v in zip(owner, slip, strict=True) if o == k]
        pieces.append((x, max(mine, key=abs)))
    pairs = sorted((abs(p[0] - t.position), i, j) for i, p in enumerate(pieces)
                   for j, t in enumerate(alive))
    used_p, used_t = set(), set()
    for dist, i, j in pairs:
        if dist > reach or i in used_p or j in used_t:
            continue
        used_p.add(i)
        used_t.add(j)
        t = alive[j]
        t.position, t.net, t.path = pieces[i][0], t.net + pieces[i][1], t.path + abs(pieces[i][1])
    for j, t in enumerate(alive):
        if j not in used_t:
            t.lifted = True
    for i, (pos, v) in enumerate(pieces):
        if i not in used_p:
            tracks.append(ContactTrack(pos, v, abs(v)))
    return tracks


positions = st.floats(min_value=-0.2, max_value=0.2)


@given(
    st.lists(st.tuples(positions, st.booleans()), max_size=5),
    st.lists(st.tuples(positions, st.lists(st.floats(-1e-5, 1e-5), min_size=1, max_size=4)),
             min_size=1, max_size=5),
)
@settings(max_examples=300, deadline=None)
def test_tracks_match_as_the_greedy_pairing(old, contacts):
    """Near and crowded contacts alike (positions within a few reaches of each other)."""
    length = 0.3
    reach = 0.05 * length  # friction_rules.SAME_CONTACT_FRACTION
    tracks = [ContactTrack(x, 1e-6, 2e-6, lifted) for x, lifted in old]
    middles = [x for x, _ in contacts]
    owner = [k for k, (_, s) in enumerate(contacts) for _ in s]
    slip = [v for _, s in contacts for v in s]
    eq = SimpleNamespace(contacts=[SimpleNamespace(x_start=x, x_end=x) for x in middles])
    expected = _reference_tracks(copy.deepcopy(tracks), middles, slip, owner, reach)
    update_tracks(tracks, eq, slip, owner, length)
    assert tracks == expected
