"""The compiled contact samples (piezocrawl._friction_kernel) against the Python
reference (friction.python_samples and the owner/inner rule of ContactPoints): the
same bits on every equilibrium a gait meets, and on states whose point forces sit on
a flat (payloads, end masses) or at its edges."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from piezocrawl import _beam, _ramp, load_robot, solve
from piezocrawl.friction import contact_samples, python_samples, sample_points
from piezocrawl.gait import paper_gait, simulate_gait

pytestmark = pytest.mark.skipif(not _beam.compiled(), reason="the solver runs in pure Python")

PER_FLAT = 8


def _gait_equilibria(robot, direction: str, masses=()) -> list:
    """Every equilibrium one short Coulomb cycle solves (4 x 6 substeps, bisections)."""
    seen = []
    real = _ramp.solve_state

    def kept(ramp, v, initial):
        eq = real(ramp, v, initial)
        seen.append(eq)
        return eq

    _ramp.solve_state = kept
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            gait = paper_gait(robot, direction)
            simulate_gait(robot, gait, substeps=6, tolerance=None, mu=0.3, masses=masses)
    finally:
        _ramp.solve_state = real
    return seen


def _reference(eq, per_flat: int):
    """The Python samples, and each sample's contact and inner flag as the flats are cut:
    per_flat pieces (inner), then the two edges (not inner); a point or tip is inner."""
    s, n = python_samples(eq, per_flat)
    owner, inner = [], []
    for k, c in enumerate(eq.contacts):
        if c.kind == "flat":
            owner += [k] * (per_flat + 2)
            inner += [True] * per_flat + [False, False]
        else:
            owner.append(k)
            inner.append(True)
    return s, n, np.array(owner, dtype=np.int64), np.array(inner, dtype=bool)


def _assert_same(eq, per_flat: int = PER_FLAT) -> None:
    got = sample_points(eq, per_flat)
    want = _reference(eq, per_flat)
    for a, b in zip(got, want, strict=True):
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
    s, n = contact_samples(eq, per_flat)
    assert s.tobytes() == want[0].tobytes() and n.tobytes() == want[1].tobytes()


@pytest.mark.parametrize("direction", ["forward", "backward"])
def test_samples_of_a_gaits_equilibria_are_the_python_ones_bit_for_bit(direction):
    robot = load_robot("paper")
    eqs = _gait_equilibria(robot, direction)
    assert len(eqs) > 20
    flats = 0
    for eq in eqs:
        _assert_same(eq)
        flats += sum(c.kind == "flat" for c in eq.contacts)
    assert flats > 0  # the flat branch was exercised


def test_samples_with_masses_on_flats_and_other_cuts():
    """Payloads resting on flat contacts put point forces inside a flat's pieces and on
    its ends (the strip's ends): both branches of the piece force; other cuts (1, 3)."""
    robot = load_robot("paper")
    masses = [(-0.25, 0.004), (0.0, 0.003), (0.25, 0.002)]
    states = ([300, 300, 1000, 300, 300], [0] * 5, [300, 0, 1000, 0, 300], [2] * 5)
    inside = 0
    for v in states:
        eq = solve(robot, v, masses=masses)
        for per_flat in (1, 3, PER_FLAT):
            _assert_same(eq, per_flat)
        inside += sum(
            c.x_start < x < c.x_end for c in eq.contacts if c.kind == "flat"
            for x, _ in eq.point_forces()
        )
    assert inside > 0
    for eq in _gait_equilibria(robot, "forward", masses=[(-0.25, 0.004), (0.25, 0.002)])[::3]:
        _assert_same(eq)


def test_the_python_path_gives_the_same_points():
    """With the solver in pure Python (``_beam.set_compiled(False)``) the samples come
    from the Python twin: the same arrays, dtypes included."""
    robot = load_robot("paper")
    eqs = _gait_equilibria(robot, "forward")[::4]
    compiled = [sample_points(eq) for eq in eqs]
    previous = _beam.set_compiled(False)
    try:
        python = [sample_points(eq) for eq in eqs]
    finally:
        _beam.set_compiled(previous)
    for got, want in zip(compiled, python, strict=True):
        for a, b in zip(got, want, strict=True):
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes()



def test_samples_on_a_winkler_foundation_carry_its_pressure():
    """On a Winkler foundation the ground pushes with its pressure k (-y)^+, not with
    the strip's weight q g over each pressed interval: the friction samples (compiled
    and Python) carry the whole weight m g between them (vertical balance, no
    payloads), and on the symmetric hump half of it on each side (mirror symmetry).
    Before, they carried q g over the pressed intervals: 2 % of the weight on the hump."""
    from piezocrawl.ground import Foundation

    robot = load_robot("paper")
    weight = robot.total_mass * robot.gravity
    for volts in ([300, 300, 1000, 300, 300], [0, 0, 0, 0, 300]):
        eq = solve(robot, volts, ground=Foundation(1e9))
        for s, n in (sample_points(eq)[:2], python_samples(eq), contact_samples(eq)):
            assert n.sum() == pytest.approx(weight, rel=1e-9)
            if volts[0]:
                assert n[s < 0].sum() == pytest.approx(weight / 2, rel=1e-6)


@pytest.mark.parametrize("direction", ["forward", "backward"])
def test_lean_rows_are_the_contacts_they_build(direction):
    """friction.contact_arrays and contact_middles read a lean result's kernel rows
    without building its contacts: the same floats as the Contact objects and point
    forces built from them afterwards (each middle 0.5 (x_start + x_end) of those)."""
    from piezocrawl.friction import contact_arrays, contact_middles

    lean = 0
    for eq in _gait_equilibria(load_robot("paper"), direction):
        was_lean = "_lazy" in vars(eq)
        rows, forces = contact_arrays(eq)
        middles = contact_middles(eq)
        assert ("_lazy" in vars(eq)) == was_lean  # reading them built nothing
        lean += was_lean
        built = [[c.kind == "flat", c.x_start, c.x_end, c.force, c.distributed_force,
                  *c.edge_forces, c.force_per_width] for c in eq.contacts]
        # the kind code: 1.0 a flat (a lean row's 0.0 / 2.0 a point / a tip)
        assert [[r[0] == 1.0, *r[1:]] for r in rows.tolist()] == built
        assert forces.tolist() == [list(f) for f in eq.point_forces()]
        assert middles == [0.5 * (c.x_start + c.x_end) for c in eq.contacts]
    assert lean > 20
