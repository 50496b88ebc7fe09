"""Newton's stall test (``_beam.STALL_WINDOW``, ``_kernel.STALLED``; issue #10): a Newton
whose residual did not halve in six iterations stops (:class:`~piezocrawl._beam.Stalled`)
instead of creeping on to its budget, and one that converges slowly but surely goes on.

The layouts are built by hand on one uniform strip (length 0.5 m, EI = 0.01 N m^2,
0.04 kg/m, g = 9.8), and what each must do is derived by hand in its docstring, not
from the solver: the compiled kernel and the pure-Python reference are then held to
it, and to each other bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from piezocrawl import _beam, _kernel
from piezocrawl._beam import FLAT, POINT, TIP, Feature, NewtonFailure, PieceTable, Stalled

HALF, EI, Q, G = 0.25, 0.01, 0.04, 9.8
SCALE = Q * G * (2 * HALF) ** 2
"""A moment scale of the strip (its weight times its length), N m."""


def _strip(kappa: float) -> PieceTable:
    return PieceTable.build([-HALF, HALF], [EI], [kappa], [Q], [], G)


@pytest.fixture
def reference():
    """Run the test body on the pure-Python path, then restore the setting."""
    previous = _beam.set_compiled(False)
    yield
    _beam.set_compiled(previous)


def _kernel_newton(tab: PieceTable, feats: list[Feature]):
    """(status, iterations, last iterate) of the compiled Newton on ``feats``."""
    _beam._kernel_module()
    ints, floats, params, slots = _beam.packed_topology(
        feats, tab.x0, tab.x1, _beam.NEWTON_MAX_ITER, SCALE
    )
    out = _kernel.newton_packed(tab.kernel_table, ints, floats, params)
    n = len(slots)
    return int(out[0]), int(out[1]), out[_kernel.N_HEADER : _kernel.N_HEADER + n].tolist()


def _reference_failure(tab: PieceTable, feats: list[Feature], kind: type) -> Exception:
    """The failure (a ``kind``) the pure-Python Newton raises on ``feats``."""
    previous = _beam.set_compiled(False)
    try:
        with pytest.raises(kind) as failed:
            _beam.newton(tab, feats, scale=SCALE)
    finally:
        _beam.set_compiled(previous)
    return failed.value


def test_the_kernel_and_the_reference_share_the_stall_numbers():
    assert (_kernel.STALL_WINDOW, _kernel.STALL_FROM, _kernel.STALL_FACTOR) == (
        _beam.STALL_WINDOW, _beam.STALL_FROM, _beam.STALL_FACTOR
    )
    assert _kernel.STALLED not in (
        _kernel.OK, _kernel.BUDGET, _kernel.REFERENCE, _kernel.STEP_REJECTED, _kernel.COLLIDE
    )


def _overhang(kappa: float) -> float:
    """The free overhang whose weight bends a flat's edge flat: q g l^2 / 2 = EI kappa."""
    return (2 * EI * kappa / (Q * G)) ** 0.5


CANNOT_HOLD = [
    (4.0, [Feature(FLAT, -0.05, 0.05)]),
    (10.0, [Feature(FLAT, -0.05, 0.05)]),
    (10.0, [Feature(FLAT, -0.2, -0.1), Feature(FLAT, 0.1, 0.2)]),
    (4.0, [Feature(FLAT, -HALF, -0.1), Feature(POINT, 0.1, 0.1)]),
]
"""Layouts no equilibrium has. Along a flat contact y = y' = y'' = 0, so the moment is
EI kappa there (0.04 N m at kappa = 4, 0.1 at 10). The first three: the flats' outer
edges are held only by the free overhangs beyond them, whose weight gives
q g l^2 / 2; both outer overhangs would need l = sqrt(2 EI kappa / (q g)) (0.45 m at
kappa = 4, 0.71 m at 10), together more than the strip's 0.5 m. The fourth: its flat
reaches the free left end, where the moment is zero, not EI kappa."""


@pytest.mark.parametrize("kappa, feats", CANNOT_HOLD)
def test_a_flat_the_weight_cannot_press_down_stalls_and_is_stopped(kappa, feats):
    """Newton creeps on a layout of :data:`CANNOT_HOLD`, and stops within the stall
    test's first few chances (by iteration STALL_FROM + 4 = 12, of a budget of 40) on
    both paths, at the same iterate."""
    assert 2 * _overhang(kappa) > 2 * HALF or feats[0].a == -HALF  # the hand argument
    tab = _strip(kappa)
    status, it, z = _kernel_newton(tab, feats)
    assert status == _kernel.STALLED
    assert _beam.STALL_FROM <= it <= _beam.STALL_FROM + 4
    with pytest.raises(Stalled) as compiled:
        _beam.newton(tab, feats, scale=SCALE)
    assert compiled.value.features == _reference_failure(tab, feats, Stalled).features
    moved = [f.a for f in compiled.value.features] + [f.b for f in compiled.value.features]
    assert all(v in moved for v in z)


@pytest.mark.parametrize("kappa, feats", CANNOT_HOLD)
def test_without_the_stall_test_the_same_newton_fails_anyway(kappa, feats, reference,
                                                             monkeypatch):
    """The stop abandons no solution: with the test off (its first iteration past the
    budget), the reference's Newton on the same layouts fails all the same (as the
    hand argument of :data:`CANNOT_HOLD` says it must), later."""
    monkeypatch.setattr(_beam, "STALL_FROM", 10**6)
    with pytest.raises(NewtonFailure) as failed:
        _beam.newton(_strip(kappa), feats, scale=SCALE)
    assert not isinstance(failed.value, Stalled)


def test_a_newton_that_converges_slowly_but_surely_is_not_stopped():
    """A straight uniform strip (kappa = 0) lies flat end to end: from a short flat in
    the middle Newton drives the flat's edges to the strip's ends, the residual falling
    4 x an iteration (a double root: the edges' distance to the ends halves each
    iteration), twenty iterations and more with full steps. It falls 4^6 x in the
    stall test's window and converges, on both paths, to edges within 1 um of the ends."""
    tab = _strip(0.0)
    feats = [Feature(FLAT, -0.05, 0.05)]
    status, it, z = _kernel_newton(tab, feats)
    assert status == _kernel.OK and it >= 2 * _beam.STALL_FROM
    solved, _, it_compiled = _beam.newton(tab, feats, scale=SCALE)
    previous = _beam.set_compiled(False)
    try:
        ref, _, it_reference = _beam.newton(tab, feats, scale=SCALE)
    finally:
        _beam.set_compiled(previous)
    assert solved == ref and it_compiled == it_reference == it
    assert np.allclose([solved[0].a, solved[0].b], [-HALF, HALF], rtol=0, atol=1e-6)


def test_a_tip_and_a_point_on_a_strongly_curled_strip_are_stopped_too():
    """kappa = 10: a contact at the left tip and a point contact 5 cm from the right end.
    The ground pushes up with at most the weight W = q g L = 0.196 N, at arms of at most
    L, so no moment exceeds W L = 0.098 N m, below EI kappa = 0.1 N m: the strip keeps
    the sign of its curvature everywhere, and the span between the two contacts is
    strictly convex or strictly concave. Convex with y = 0 at both ends, it dips below
    the ground between them; concave with y' = 0 at the point, it lies below the
    point's height everywhere else, the tip included. Either way no equilibrium: the
    Newton stalls, and stops well before its budget."""
    assert Q * G * (2 * HALF) ** 2 < EI * 10.0
    tab = _strip(10.0)
    feats = [Feature(TIP, -HALF, -HALF), Feature(POINT, 0.2, 0.2)]
    status, it, _ = _kernel_newton(tab, feats)
    assert status == _kernel.STALLED and it < _beam.NEWTON_MAX_ITER // 2


@pytest.mark.parametrize("kappa, feats", CANNOT_HOLD)
def test_without_stall_turns_the_test_off_on_both_paths(kappa, feats):
    """Inside ``_beam.without_stall`` (the solver's second search of a solve the first
    could not certify) neither path stops on a stall: the compiled Newton on the same
    layout ends in another failure, after more iterations than the stall's, and the
    reference raises a failure that is not Stalled; outside it the stop is back."""
    tab = _strip(kappa)
    stalled_status, stalled_it, _ = _kernel_newton(tab, feats)
    assert stalled_status == _kernel.STALLED
    with _beam.without_stall():
        status, it, _ = _kernel_newton(tab, feats)
        failed = _reference_failure(tab, feats, NewtonFailure)
    assert status not in (_kernel.STALLED, _kernel.OK) and it > stalled_it
    assert not isinstance(failed, Stalled)
    assert _kernel_newton(tab, feats)[0] == _kernel.STALLED
