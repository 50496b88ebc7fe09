"""The compiled stick-slip decision (piezocrawl._stick_slip_kernel.decide) against its
Python twin, friction.stick_slip_shift: the same shift, sticking mask, held row, kept,
tie and chosen flags, bit for bit, on every friction increment of the four paper
Coulomb gaits (both presets; their exact ties among them) and on random increments
drawn from a few slips and forces, so that groups, even splits and ties are common."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from piezocrawl import _beam, friction_rules, load_robot
from piezocrawl.friction import TIE_TOLERANCE, stick_slip_shift
from piezocrawl.gait import paper_gait, simulate_gait

pytestmark = pytest.mark.skipif(not _beam.compiled(), reason="the solver runs in pure Python")


def _decide(d, n, mu_k, mu_s, push, held, representative):
    from piezocrawl._stick_slip_kernel import decide

    rows = np.array([] if held is None else np.atleast_1d(held), dtype=np.int64)
    return decide(d, n, mu_k, mu_s, float(push), rows, representative, TIE_TOLERANCE)


def _assert_same(d, n, mu_k, mu_s, push, held, representative):
    shift, sticking, row, kept, tie, chosen = _decide(d, n, mu_k, mu_s, push, held,
                                                      representative)
    want = stick_slip_shift(d, n, mu_k, mu_s, push, held=held, representative=representative)
    assert np.float64(shift).tobytes() == np.float64(want.shift).tobytes()
    assert sticking.dtype == bool and sticking.tolist() == np.asarray(want.sticking).tolist()
    assert (None if row < 0 else row) == want.held
    assert (kept, tie, chosen) == (want.kept, want.tie, want.chosen)
    return want


@pytest.fixture(scope="module")
def gait_increments():
    """The arguments of every stick-slip decision of the four paper gaits (2 cycles)."""
    seen = []
    real = friction_rules._stick_slip

    def kept(d, normal, mu_k, mu_s, push, held, at_rest, representative):
        seen.append((d, normal, mu_k, mu_s, push, held, representative, at_rest))
        return real(d, normal, mu_k, mu_s, push, held, at_rest, representative)

    friction_rules._stick_slip = kept
    fused = friction_rules.set_fused_increment(False)  # the stage by stage path calls it
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            for name in ("paper", "datasheet"):
                robot = load_robot(name)
                for direction in ("forward", "backward"):
                    simulate_gait(robot, paper_gait(robot, direction), mode="coulomb",
                                  mu=0.3, cycles=2, substeps=8, tolerance=None)
    finally:
        friction_rules._stick_slip = real
        friction_rules.set_fused_increment(fused)
    return seen


def test_every_decision_of_the_paper_gaits_is_the_python_one_bit_for_bit(gait_increments):
    moved = [c for c in gait_increments if not c[-1]]
    assert len(moved) > 200
    ties = groups = medians = 0
    for d, n, mu_k, mu_s, push, held, representative, _ in moved:
        want = _assert_same(d, n, mu_k, mu_s, push, held, representative)
        ties += want.tie
        groups += held is not None and np.ndim(held) == 1
        medians += not want.kept
    # the branches were exercised: ties, groups that stuck together, kinetic medians
    assert ties > 0 and groups > 0 and medians > 0


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(st.sampled_from([-2e-6, -1e-6, 0.0, 1e-6, 3e-6]),
                  st.sampled_from([0.0, 0.5, 1.0, 1.0, 2.0, 0.25])),
        min_size=1, max_size=24,
    ),
    st.sampled_from([0.0, 0.1, -0.3, 0.9, 5.0]),
    st.lists(st.integers(0, 23), max_size=3),
    st.booleans(),
    st.sampled_from([0.3, 0.5]),
)
def test_random_decisions_are_the_python_ones_bit_for_bit(contacts, push_frac, held,
                                                          representative, mu_static):
    d = np.array([c[0] for c in contacts])
    n = np.array([c[1] for c in contacts])
    mu_k, mu_s = np.full(d.size, 0.3), np.full(d.size, mu_static)
    push = push_frac * 0.3 * float(n.sum())
    rows = [r for r in dict.fromkeys(held) if r < d.size]
    held_arg = None if not rows else rows[0] if len(rows) == 1 else rows
    _assert_same(d, n, mu_k, mu_s, push, held_arg, representative)
