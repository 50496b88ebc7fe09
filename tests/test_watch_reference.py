"""The compiled path and the pure-Python reference (``PIEZOCRAWL_PURE_PYTHON=1``,
``_beam.set_compiled(False)``) give the same equilibria to 1e-12 on warm starts near a
merge (issue #10's constraint). The merge watch (``_lean.WATCH``, :mod:`piezocrawl._watch`)
lives in the lean warm path, which is compiled only; the reference runs the full path,
whose Newton is not watched and creeps to a flat 45 nm short of the strip's end. The two
agree because such a flat is CLOSE (a contact a hair short of a free end,
``_topology.check_solved``) and its repair puts it on the end, where the watch's merged
layout puts it at once. Found by the review of 2026-12-24: with the watch and without
that check the right flat's end was 0.25 compiled against 0.25 - 4.3e-8 reference, and
the regression set's 8 gaits failed on the reference by 0.7-2.5e-10 m.

The expected value is the reference path's, computed here, never the compiled path's.
"""

from __future__ import annotations

import numpy as np
import pytest

from piezocrawl import _beam, load_robot, solve
from piezocrawl.gait import paper_gait, simulate_gait

pytestmark = pytest.mark.skipif(not _beam.compiled(), reason="compares compiled with reference")

ROBOT = load_robot("paper")
LO = np.array([ROBOT.actuator_type(k).voltage_min for k in range(ROBOT.n_actuators)])
HI = np.array([ROBOT.actuator_type(k).voltage_max for k in range(ROBOT.n_actuators)])
END_MERGE = np.array([118.0, 288.0, 318.0, 0.0, 0.0])
"""tests/test_watch.py's set: its near start (1 % of the ratings up) has the right flat
end 23.8 mm short of the strip's end; at the set itself the flat reaches the end."""


def _reference(fn):
    previous = _beam.set_compiled(False)
    try:
        return fn()
    finally:
        _beam.set_compiled(previous)


def test_a_warm_start_near_a_merge_gives_the_references_contacts():
    """END_MERGE warm-started from its near start: the compiled solve and the
    reference's, the same contact kinds and edges to 1e-12 m (the issue's tolerance)."""
    near = solve(ROBOT, np.clip(END_MERGE + 0.01 * (HI - LO), LO, HI))
    fast = solve(ROBOT, END_MERGE, initial=near)
    ref = _reference(lambda: solve(ROBOT, END_MERGE, initial=near))
    assert fast.success and ref.success
    assert [c.kind for c in fast.contacts] == [c.kind for c in ref.contacts]
    for c, d in zip(fast.contacts, ref.contacts, strict=True):
        assert abs(c.x_start - d.x_start) <= 1e-12 and abs(c.x_end - d.x_end) <= 1e-12


@pytest.mark.slow
def test_the_paper_gait_is_the_references():
    """The regression set's first gait (paper, forward, ideal anchoring, 2 cycles):
    every step's feet and tips, compiled against the reference, to 1e-12 m (6.9e-11 m
    apart at step 0's left foot with the watch and without the free end's CLOSE)."""

    def feet():
        res = simulate_gait(ROBOT, paper_gait(ROBOT, "forward"), cycles=2, mode="ideal")
        return np.array([[s.left_tip, s.centre, s.right_tip, s.left_foot, s.right_foot]
                         for s in res.steps])

    fast = feet()
    ref = _reference(feet)
    assert fast.shape == ref.shape
    assert np.max(np.abs(fast - ref)) <= 1e-12
