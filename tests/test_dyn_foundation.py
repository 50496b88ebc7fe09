"""The dynamics on a Winkler foundation (issue #12 with the grounds of #11): closed forms.

- the spring-dashpot restitution and its inverse (:func:`contact_damping_ratio`);
- a straight uniform strip (the paper robot at 0 V: no residual curvature, one mass per
  length) rests at the uniform sinking ``delta = m' g / (k0 b)`` and, dropped from
  ``y = 0`` at rest onto undamped springs, oscillates as ``y = -delta (1 - cos w t)``,
  ``w = sqrt(k0 b / m')`` (it never leaves the springs, so the motion is linear); the
  theta = 1/2 scheme converges to it at second order;
- at rest under voltages the strip stays still (no flicker between contact sets, the
  end-of-step gap condition's failure on the rigid ground) and on ``solve``'s
  foundation shape;
- a drop onto the critically damped foundation loses its energy and rests.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from piezocrawl import load_robot, solve
from piezocrawl._dyn_foundation import contact_damping_ratio
from piezocrawl.damping import Damping
from piezocrawl.dynamics import model_nodes, simulate_voltages
from piezocrawl.errors import ConfigError
from piezocrawl.ground import Foundation

NO_DAMPING = Damping(model="rayleigh", alpha=0.0, beta=0.0)


@pytest.fixture(scope="module")
def paper():
    return load_robot("paper")


def _line(robot):
    """(mass per length, spring per length) of the uniform paper strip on 1e9 N/m^3."""
    m = np.asarray(robot.table.mass_per_length, dtype=float)
    assert np.ptp(m) == 0.0  # the closed forms need one mass per length
    return float(m[0]), 1e9 * robot.width


@pytest.mark.parametrize("e", [0.05, 0.3, 0.5, 0.9])
def test_contact_damping_ratio_inverts_the_restitution(e):
    """e = exp(-zeta pi / sqrt(1 - zeta^2)) of the linear oscillator, inverted."""
    z = contact_damping_ratio(e)
    assert math.exp(-z * math.pi / math.sqrt(1 - z * z)) == pytest.approx(e, rel=1e-12)
    assert contact_damping_ratio(0.0) == 1.0
    assert contact_damping_ratio(1.0) == 0.0


def test_straight_strip_rests_at_the_uniform_sinking(paper):
    """At 0 V the paper strip is straight: it sinks by m' g / (k0 b) = 14.4 nm."""
    m_line, k_line = _line(paper)
    delta = m_line * paper.gravity / k_line
    r = simulate_voltages(paper, np.zeros(5), 0.002, 1e-4, ground=Foundation(1e9), frames=4)
    assert np.all(np.abs(r.heights + delta) <= 1e-3 * delta)
    assert r.contact_forces[-1].sum() == pytest.approx(m_line * paper.total_length
                                                       * paper.gravity, rel=1e-9)


def _oscillation_error(robot, dt):
    m_line, k_line = _line(robot)
    w = math.sqrt(k_line / m_line)
    delta = m_line * robot.gravity / k_line
    ndof = 2 * model_nodes(robot, max_element_length=2e-3, ground=Foundation(1e9)).size
    T = 2 * math.pi / w
    r = simulate_voltages(robot, np.zeros(5), 2 * T, dt, ground=Foundation(1e9),
                          initial=(np.zeros(ndof), np.zeros(ndof)), damping=NO_DAMPING,
                          restitution=1.0, theta=0.5, frames=10_000,
                          max_element_length=2e-3)
    exact = -delta * (1 - np.cos(w * r.times))
    return np.max(np.abs(r.heights.mean(axis=1) - exact)) / delta, r


@pytest.mark.slow  # 40-100 s on the 2-core machine: a dense LCP over ~470 slots
def test_undamped_bounce_on_the_springs_is_the_closed_form_at_second_order(paper):
    """y = -delta (1 - cos w t): w = 26,100 rad/s (period 0.24 ms) for the paper strip on
    1e9 N/m^3. Errors at T/40 and T/80 (two periods) fall by 4 (second order)."""
    m_line, k_line = _line(paper)
    T = 2 * math.pi / math.sqrt(k_line / m_line)
    e1, r = _oscillation_error(paper, T / 40)
    e2, _ = _oscillation_error(paper, T / 80)
    assert e1 < 0.05
    assert 1.8 <= math.log2(e1 / e2) <= 2.2
    # never off the springs: the motion is linear, and its energy is conserved
    assert np.max(r.heights) <= 0.0
    assert r.energy_balance_residual < 1e-9


@pytest.mark.slow  # 40-100 s on the 2-core machine: a dense LCP over ~470 slots
def test_at_rest_under_voltages_it_stays_on_solves_shape(paper):
    """(300, 300, 1000, 300, 300) V on 1e9 N/m^3, 1.25 mm elements: the run starts on the
    mesh's own equilibrium on its springs, within 0.5 um of ``solve``'s foundation shape
    (the shape's tips, 0.1 m beyond the feet, amplify the feet's slope error), and stays
    there: heights within 1 nm and no kinetic energy after 20 ms (the rigid ground's
    end-of-step gap condition flickered here)."""
    volts = [300, 300, 1000, 300, 300]
    ground = Foundation(1e9)
    r = simulate_voltages(paper, volts, 0.02, 2e-4, ground=ground, frames=20,
                          max_element_length=1.25e-3)
    eq = solve(paper, volts, ground=ground)
    nodes = model_nodes(paper, max_element_length=1.25e-3, ground=ground)
    assert np.max(np.abs(r.heights[0] - eq.height(nodes))) < 0.5e-6
    assert np.max(np.abs(r.heights[-1] - r.heights[0])) < 1e-9
    assert r.energy["kinetic"][-1] < 1e-15
    assert r.contact_forces[-1].sum() == pytest.approx(
        paper.table.mass_per_length[0] * paper.total_length * paper.gravity, rel=1e-7)


@pytest.mark.slow  # 40-100 s on the 2-core machine: a dense LCP over ~470 slots
def test_drop_onto_the_damped_foundation_rests(paper):
    """A straight strip dropped from 1 mm at rest, restitution 0 (critical dashpots):
    free fall to the springs (t0 = sqrt(2 h0 / g)), then at rest at the sinking delta;
    what it lost is m g h0 to 0.1 % (the springs' final energy is 1e-5 of it), and the
    balance closes (theta = 1/2)."""
    m_line, k_line = _line(paper)
    delta = m_line * paper.gravity / k_line
    nodes = model_nodes(paper, ground=Foundation(1e9))
    q0 = np.zeros(2 * nodes.size)
    q0[0::2] = 1e-3
    r = simulate_voltages(paper, np.zeros(5), 0.03, 2e-5, ground=Foundation(1e9),
                          initial=(q0, np.zeros_like(q0)), damping=NO_DAMPING, theta=0.5,
                          frames=300)
    mass = m_line * paper.total_length
    assert r.energy["impact_loss"][-1] == pytest.approx(mass * paper.gravity * 1e-3, rel=1e-3)
    assert np.all(np.abs(r.heights[-1] + delta) < 0.05 * delta)
    assert r.energy["kinetic"][-1] < 1e-9 * mass * paper.gravity * 1e-3
    assert r.energy_balance_residual < 1e-6


def test_foundation_is_checked(paper):
    with pytest.raises(ConfigError, match="ground"):
        simulate_voltages(paper, np.zeros(5), 0.001, 1e-4, ground=1e9)


@pytest.mark.slow
def test_10hz_motion_converges_in_the_step_on_the_foundation(paper):
    """Issue #12's step check, on ``Foundation(1e9)``: the paper robot's forward gait at
    10 Hz with the defaults (ramp waveform, modal damping 0.02, mu = 0.3). On the rigid
    ground its cycles scatter by 10-15 % at every step; on the foundation with the
    automatic step (38 us, :func:`foundation_step`) they settle to a periodic response
    and halving the step moves the motion per cycle by well under 2 % (0.3 % measured
    between 31 and 16 us; the study's figures and order in docs/model.md)."""
    from piezocrawl.dynamics import simulate_dynamics

    ground = Foundation(1e9)
    runs = []
    for div in (1, 2):
        dt = None if div == 1 else runs[0].dt / 2
        runs.append(simulate_dynamics(paper, "forward", 10.0, cycles=10, settle_cycles=6,
                                      ground=ground, dt=dt, frames_per_cycle=10))
    a, b = (np.asarray(r.per_cycle_each_m) for r in runs)
    m_line, k_line = _line(paper)
    step = 1 / math.sqrt(k_line / m_line)  # 1 / omega_c, 38 us
    assert runs[0].dt == pytest.approx(1 / 10 / 4 / math.ceil(0.025 / step))
    for each in (a, b):
        assert np.std(each) < 0.01 * abs(np.mean(each))  # settled, periodic
    assert abs(b.mean() - a.mean()) < 0.02 * abs(b.mean())
    assert min(r.min_gap_m for r in runs) > -5e-6  # the springs' own sinking, a few um


def test_candidate_growth_does_not_stop_before_the_lcp_is_solved():
    """A chain of 12 slots whose Delassus matrix couples each to the next with a negative
    entry: the first slot's impulse pushes the second below the ground, and so on, one
    slot per round. The step's LCP must still come out solved (complementarity checked
    on every slot, in or out of the set), not stop after a fixed number of rounds."""
    from piezocrawl._dyn_foundation import foundation_impulses, foundation_precompute

    n = 12
    D = np.eye(n) - 0.45 * (np.eye(n, k=1) + np.eye(n, k=-1))  # positive definite
    ndof = 2 * (n + 1)
    Winv = np.eye(ndof)
    ydof = 2 * np.arange(n)
    Winv[np.ix_(ydof, ydof)] = D
    nodes = np.arange(n + 1) * 1e-3
    c_e, c_t = np.arange(n, dtype=np.int64), np.zeros(n)
    c_slot, c_gap = np.arange(n, dtype=np.int64), np.zeros(n)
    fk, fc = np.full(n, 1e-30), np.full(n, 1e6)  # a stiff dashpot only: b = u_free
    v_free = np.zeros(ndof)
    v_free[ydof] = 0.001
    v_free[0] = -1.0
    h, theta = 1e-3, 1.0
    pre = foundation_precompute(Winv, c_e, c_t, fk, fc, nodes, h, theta)
    v_new, sel, _, z, status, _ = foundation_impulses(
        pre, h, theta, fk, fc, v_free.copy(), v_free, (c_e, c_t, c_slot, c_gap, nodes), n,
        np.zeros(n, dtype=np.bool_), 500)
    lam = np.zeros(n)
    lam[sel] = z
    w = (D + np.eye(n) / (h * theta * (fk * theta * h + fc))) @ lam + v_free[ydof]
    assert status == 0
    assert sel.size > 8  # the cascade reaches past the old cap of 8 rounds
    assert np.all(lam >= 0) and np.all(w >= -1e-12) and np.all(np.abs(lam * w) < 1e-12)


def test_foundation_lcp_reuses_its_factor_and_stays_solved():
    """The per-run Delassus matrix and the cached Cholesky factor: a random positive
    definite slot matrix, solved from a cold start, then again from its own final set
    (the factor reused: no pivot) and with a changed right side (new pivots, a new
    factor). Each solution is checked against complementarity and against a direct
    solve on its loaded set (numpy's LU, not the routine's Cholesky)."""
    from piezocrawl._dyn_foundation import _lcp_spd, foundation_precompute

    rng = np.random.default_rng(7)
    n = 9
    nodes = np.arange(n + 1) * 1e-3
    A = rng.normal(size=(2 * (n + 1), 2 * (n + 1)))
    Winv = A @ A.T / A.shape[0] + 0.1 * np.eye(A.shape[0])
    fe, ft = np.arange(n, dtype=np.int64), np.full(n, 0.3)
    fk, fc = np.full(n, 2e3), np.full(n, 5.0)
    h, theta = 1e-4, 0.5
    pre = foundation_precompute(Winv, fe, ft, fk, fc, nodes, h, theta)
    D = pre[2] + np.diag(pre[3])
    slots = np.arange(n, dtype=np.int64)

    def solved(b, basic):
        z, status, piv = _lcp_spd(pre, slots, b, basic, 500)
        w = D @ z + b
        assert status == 0
        assert np.all(z >= 0) and np.all(w >= -1e-12) and np.all(np.abs(z * w) < 1e-12)
        S = z > 0
        assert S.any()
        assert np.allclose(z[S], np.linalg.solve(D[np.ix_(S, S)], -b[S]), rtol=1e-10)
        return z, piv

    b1 = rng.normal(size=n)
    basic = np.zeros(n, dtype=bool)
    z1, piv1 = solved(b1, basic)
    assert piv1 > 0 and np.array_equal(basic, z1 > 0)  # the final set is the loaded one
    z2, piv2 = solved(b1, basic.copy())  # from its own final set: the factor reused
    assert piv2 == 0
    assert np.allclose(z2, z1, rtol=1e-12, atol=0)
    solved(rng.normal(size=n), basic.copy())  # a changed right side: new pivots
