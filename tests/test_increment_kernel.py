"""The fused Coulomb increment (piezocrawl._increment_kernel, one compiled call) against
the reference path, stage by stage (CoulombStickSlip.reference_increment: the samples,
the shape slips, the held points, the decision and what the gait keeps of it): the
same shift, shape slips, contact points, held positions, event and tie flags, to
1e-12 (m, N; they come out bit for bit, and the test says how many), on every
increment of the four Coulomb regression gaits and on random pairs of shapes drawn
from the regression configurations, with random friction histories (a held point,
groups led by the forces or named by order) and an incline."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from beam_checks import regression_recorder
from piezocrawl import _beam, _ramp, friction_rules, load_robot
from piezocrawl.friction_rules import NAMED_BY_ORDER, CoulombStickSlip
from piezocrawl.gait import paper_gait, simulate_gait

pytestmark = pytest.mark.skipif(not _beam.compiled(), reason="the solver runs in pure Python")

TOL = 1e-12
REC = regression_recorder()


def _positions(held_at) -> list:
    if held_at is None:
        return []
    return [held_at] if isinstance(held_at, float) else list(held_at)


def _compare(fused, ref) -> bool:
    """Assert the two increments agree to :data:`TOL`; True if they are bit for bit."""
    assert fused is not None
    pf, pr = fused.points, ref.points
    assert pf.owner.tolist() == pr.owner.tolist() and pf.inner.tolist() == pr.inner.tolist()
    np.testing.assert_allclose(pf.positions, pr.positions, rtol=0, atol=TOL)
    np.testing.assert_allclose(pf.normal, pr.normal, rtol=0, atol=TOL)
    np.testing.assert_allclose(fused.shape_slips, ref.shape_slips, rtol=0, atol=TOL)
    for a, b in ((fused.shift, ref.shift), (fused.kept_shift, ref.kept_shift)):
        assert (a == b) or abs(a - b) <= TOL  # +-inf when it slides: equal
    assert (fused.lets_go, fused.tie) == (ref.lets_go, ref.tie)
    hf, hr = _positions(fused.held_at), _positions(ref.held_at)
    assert type(fused.held_at) is type(ref.held_at) and len(hf) == len(hr)
    assert all(a == b or abs(a - b) <= TOL for a, b in zip(hf, hr, strict=True))
    arrays = (pf.positions, pf.normal, fused.shape_slips)
    exact = all(a.tobytes() == b.tobytes() for a, b in
                zip(arrays, (pr.positions, pr.normal, ref.shape_slips), strict=True))
    return exact and fused.shift == ref.shift and hf == hr


@pytest.fixture(scope="module")
def regression_gait_increments():
    """Every friction increment of the regression set's four Coulomb gaits (its robots
    and directions; 8 substeps, 2 cycles, to keep the default run short)."""
    seen = []
    real = _ramp.Ramp.increment

    def kept(self, k, prev, eq, held_at, at_rest):
        seen.append((self.rule, k, prev, eq, held_at, at_rest))
        return real(self, k, prev, eq, held_at, at_rest)

    _ramp.Ramp.increment = kept
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            for rec in REC_GAITS:
                robot = load_robot(rec[0])
                simulate_gait(robot, paper_gait(robot, rec[1]), mode="coulomb", mu=0.3,
                              cycles=2, substeps=8, tolerance=None)
    finally:
        _ramp.Ramp.increment = real
    return seen


REC_GAITS = [("paper", "forward"), ("paper", "backward"), ("datasheet", "forward"),
             ("datasheet", "backward")]


def test_every_increment_of_the_regression_gaits_is_the_reference_one(
        regression_gait_increments):
    moved = [c for c in regression_gait_increments if not c[-1]]
    assert len(moved) > 200
    exact = groups = events = ties = 0
    for rule, k, prev, eq, held_at, at_rest in moved:
        fused = friction_rules._fused_increment(rule, prev, eq, held_at)
        ref = rule.reference_increment(k, prev, eq, held_at, at_rest)
        exact += _compare(fused, ref)
        groups += isinstance(held_at, tuple)
        events += ref.lets_go
        ties += ref.tie
    # the branches were met: groups stuck together, friction events, exact ties
    assert groups > 0 and events > 0 and ties > 0
    assert exact == len(moved)  # to 1e-12 above; in fact bit for bit


def _regression_shapes(rng, per_robot: int) -> dict:
    """Solved equilibria of regression configurations on the ground under gravity
    (no clamp), ``per_robot`` drawn per robot."""
    import json
    from pathlib import Path

    record = json.loads((Path(__file__).parent / "data" / "regression.json").read_text())
    by_robot: dict = {}
    for cfg in record["configurations"]:
        if cfg["clamp"] is None and cfg["g"] > 0 and cfg["result"]["success"]:
            by_robot.setdefault(cfg["robot"], []).append(cfg)
    shapes = {}
    for name, cfgs in by_robot.items():
        robot = REC.robot_for(name, record["custom_robots"])
        picked = rng.choice(len(cfgs), size=min(per_robot, len(cfgs)), replace=False)
        eqs = [REC.solve_configuration(robot, cfgs[i]) for i in picked]
        shapes[name] = (robot, [eq for eq in eqs if eq.success and eq.contacts])
    return shapes


def _histories(rng, eq, length: float) -> list:
    """Friction histories to try on ``eq``: none, a point near one of its samples (or
    one that has lifted off), a group of two led by the forces and one named by order."""
    s = friction_rules.ContactPoints.of(eq).positions
    near = float(s[rng.integers(s.size)] + rng.normal(0, 1e-4))
    far = float(rng.uniform(-0.5, 0.5) * length)
    pair = [float(x) for x in rng.choice(s, size=2, replace=s.size < 2)]
    return [None, near, far, tuple(pair), (NAMED_BY_ORDER, *pair)]


def test_random_increments_between_regression_shapes_are_the_reference_ones():
    rng = np.random.default_rng(20261224)
    shapes = _regression_shapes(rng, per_robot=6)
    assert len(shapes) >= 4
    count = exact = 0
    for robot, eqs in shapes.values():
        for _ in range(12):
            i, j = rng.choice(len(eqs), size=2, replace=len(eqs) < 2)
            prev, eq = eqs[i], eqs[j]
            theta = float(rng.choice([0.0, 0.05, -0.2]))
            mu_s = float(rng.choice([0.3, 0.45]))
            rule = CoulombStickSlip(robot, 0.3, mu_s, push=eq.weight * math.tan(theta))
            for held_at in _histories(rng, eq, robot.total_length):
                fused = friction_rules._fused_increment(rule, prev, eq, held_at)
                ref = rule.reference_increment(0, prev, eq, held_at, False)
                exact += _compare(fused, ref)
                count += 1
    assert count >= 200
    assert exact == count


def test_fused_increment_is_the_default_and_can_be_switched_off():
    robot = load_robot("paper")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        kw = dict(mode="coulomb", mu=0.3, cycles=1, substeps=6, tolerance=None)
        fused = simulate_gait(robot, paper_gait(robot, "forward"), **kw)
        previous = friction_rules.set_fused_increment(False)
        try:
            staged = simulate_gait(robot, paper_gait(robot, "forward"), **kw)
        finally:
            friction_rules.set_fused_increment(previous)
    assert previous is True
    assert fused.per_cycle == staged.per_cycle and fused.tie_decisions == staged.tie_decisions
    # the step table (contact tracks and foot slips from the fused increments' own
    # record, FrictionIncrement.tracked, or from the fields) the same floats
    assert [s.summary() for s in fused.steps] == [s.summary() for s in staged.steps]


def test_what_the_tracks_take_of_a_fused_increment(regression_gait_increments):
    """FrictionIncrement.tracked against numpy on the increment's own fields: each
    contact's middle (its Contact's x_start, x_end), its points' largest slip u + d
    (np.argmax of |slip| over its points: the first of equal sizes) and the slips of the
    leftmost and rightmost points (np.argmin, np.argmax of the positions)."""
    from piezocrawl.friction import contact_arrays

    count = 0
    for rule, _k, prev, eq, held_at, at_rest in regression_gait_increments:
        if at_rest:
            continue
        inc = friction_rules._fused_increment(rule, prev, eq, held_at)
        pieces, left, right = inc.tracked
        slip = inc.shift + inc.shape_slips
        owner, s = inc.points.owner, inc.points.positions
        expected = []
        # the contacts' rows without building a lean result's contacts (the packed test
        # below wants some unbuilt; it checks these rows against them)
        for c, row in enumerate(contact_arrays(eq)[0].tolist()):
            mine = np.flatnonzero(owner == c)
            largest = slip[mine[np.argmax(np.abs(slip[mine]))]]
            expected.append((0.5 * (row[1] + row[2]), float(largest)))
        assert pieces == expected
        assert (left, right) == (slip[np.argmin(s)], slip[np.argmax(s)])
        count += 1
    assert count > 200


def test_friction_fields_and_too_many_points_take_the_reference_path():
    """A coefficient per segment is not the fused case (the rule says so, and
    ``increment`` falls back); more points than the decision kernel takes are refused by
    the kernel (status TOO_MANY: 13 flats of 10 samples each)."""
    from piezocrawl import _increment_kernel as K
    from piezocrawl._stick_slip_kernel import MAX_POINTS

    robot = load_robot("paper")
    assert CoulombStickSlip(robot, [0.3] * 5, 0.3).plain_coefficients is None
    assert CoulombStickSlip(robot, 0.3, 0.4).plain_coefficients == (0.3, 0.4)
    flats = 13
    assert flats * (friction_rules.PIECES_PER_FLAT + 2) > MAX_POINTS
    edges = np.linspace(-0.25, 0.25, 2 * flats + 1)
    contacts = np.array([[1.0, edges[2 * c], edges[2 * c + 1], 1.0, 0.8, 0.1, 0.1, 1.0]
                         for c in range(flats)])
    shape = (np.array([-0.25, 0.25]), np.zeros((5, 1)))
    packed = np.concatenate([contacts.ravel(), np.zeros(0)])
    out = K.increment(*shape, *shape, packed, 0, flats, 8, contacts.size, 0,
                      np.array([[1.0, -0.25, 0.25]]), 9.8, 1e-12, friction_rules.PIECES_PER_FLAT,
                      friction_rules._UNIT_NODES, friction_rules._UNIT_WEIGHTS, 0.3, 0.3,
                      0.0, np.empty(0), False, True, 0.025, 1e-9)
    assert out[0] == K.TOO_MANY and out[1] == flats * 10 and out.size == K.HEAD


def test_packed_contacts_are_the_contact_arrays():
    """The flat array the fused increment reads its contacts from holds the rows and
    point forces of :func:`~piezocrawl.friction.contact_arrays`, for a lean result (the
    kernel's certificate array, read in place) and for one whose contacts are built
    (rows from the ``Contact`` objects)."""
    from piezocrawl.friction import contact_arrays, packed_contacts

    robot = load_robot("paper")
    seen = []
    real = _ramp.Ramp.increment

    def kept(self, k, prev, eq, held_at, at_rest):  # packed before the rule reads them
        seen.append((packed_contacts(eq), "_lazy" in eq.__dict__, eq))
        return real(self, k, prev, eq, held_at, at_rest)

    _ramp.Ramp.increment = kept
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            simulate_gait(robot, paper_gait(robot, "forward"), mode="coulomb", mu=0.3,
                          cycles=1, substeps=4, tolerance=None)
    finally:
        _ramp.Ramp.increment = real
    lazy = built = 0
    for (packed, rows_at, n, width, ground_at, n_ground), is_lazy, eq in seen:
        rows, forces = contact_arrays(eq)
        assert rows.shape == (n, width) and forces.shape == (n_ground, 2)
        mine = packed[rows_at : rows_at + n * width].reshape(n, width)
        # a lean row's kind is the kernel's code, a built one's 1.0 for a flat, else 0.0:
        # the samples read only whether it is a flat
        assert (mine[:, 0] == 1.0).tolist() == (rows[:, 0] == 1.0).tolist()
        assert mine[:, 1:].tolist() == rows[:, 1:].tolist()
        assert packed[ground_at : ground_at + 2 * n_ground].tolist() == forces.ravel().tolist()
        lazy += is_lazy
        built += not is_lazy
    assert lazy > 0 and built > 0
