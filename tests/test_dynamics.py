"""piezocrawl.dynamics: the checks of issue #12 that run in seconds.

Expected values come from closed forms (uniform beams' beta L, rigid-body mechanics),
never from the integrator itself.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from piezocrawl import load_robot
from piezocrawl.damping import Damping
from piezocrawl.dynamics import (
    DynamicsResult,
    clamped_actuator_modes,
    model_nodes,
    simulate_dynamics,
    simulate_voltages,
)
from piezocrawl.errors import ConfigError

UNDAMPED = Damping(ratio=0.0)


@pytest.fixture(scope="module")
def paper():
    return load_robot("paper")


def _peak_frequencies(t, y, guesses):
    """FFT peaks (Hann window, parabolic interpolation of the log magnitude) near each
    guess, Hz."""
    y = y - y.mean()
    F = np.abs(np.fft.rfft(y * np.hanning(y.size)))
    fr = np.fft.rfftfreq(y.size, t[1] - t[0])
    df = fr[1]
    out = []
    for g in guesses:
        lo, hi = int(0.8 * g / df), int(1.2 * g / df) + 2
        i = lo + int(np.argmax(F[lo:hi]))
        a, b, c = np.log(F[i - 1 : i + 2])
        out.append((i + 0.5 * (a - c) / (a - 2 * b + c)) * df)
    return np.array(out)


def _uniform_frequencies(beta_l, length, ei, m):
    return np.asarray(beta_l) ** 2 / (2 * math.pi * length**2) * math.sqrt(ei / m)


def test_clamped_actuator_free_vibration(paper):
    """One 10 cm actuator clamped at its right end, released straight under 300 V
    (the step in natural curvature excites its modes): the tip's spectrum peaks at
    beta L = 1.8751, 4.6941 within 0.5 %, and energy is conserved (theta = 1/2)."""
    one = paper.with_segments([0])
    ei, m = one.table.EI[0], one.table.mass_per_length[0]
    expect = _uniform_frequencies([1.8751, 4.6941], 0.1, ei, m)
    res = simulate_voltages(one, [300.0], 2.0, 1e-4, ground="none", clamp="right",
                            damping=UNDAMPED, theta=0.5, frames=20000)
    got = _peak_frequencies(res.times, res.heights[:, 0], expect)
    np.testing.assert_allclose(got, expect, rtol=5e-3)
    np.testing.assert_allclose(clamped_actuator_modes(one), expect, rtol=1e-4)
    assert res.energy_balance_residual < 1e-8
    e = res.energy
    total = e["kinetic"] + e["elastic"] + e["gravity"]
    # no damping, no contact: the only work is the actuator's, zero after the step
    assert np.ptp(total) < 1e-8 * np.max(e["kinetic"])


@pytest.mark.slow
def test_free_free_strip(paper):
    """The whole strip in free flight, released straight under voltages: the two
    lowest elastic modes at beta L = 4.7300, 7.8532 (the symmetric drive excites the
    first; an asymmetric one the second). Gravity only translates it."""
    ei, m = paper.table.EI[0], paper.table.mass_per_length[0]
    expect = _uniform_frequencies([4.7300, 7.8532], 0.5, ei, m)
    res = simulate_voltages(paper, [300.0, 0.0, 0.0, 0.0, 0.0], 4.0, 2e-4, ground="none",
                            damping=UNDAMPED, theta=0.5, frames=20000)
    # the rigid motion (fall and rocking) taken out: deflection relative to the chord
    y = res.heights
    s = res.s
    fit = np.polynomial.polynomial.polyfit(s, y.T, 1)
    rel = y - (fit[0][:, None] + fit[1][:, None] * s[None, :])
    got = _peak_frequencies(res.times, rel[:, 0], expect)
    np.testing.assert_allclose(got, expect, rtol=5e-3)
    # relative to the 78 m fall's energy; the floor is the solve with W^-1 (cond ~1e5)
    assert res.energy_balance_residual < 1e-5


def test_energy_balance_on_the_ground(paper):
    """With theta = 1/2 every joule is accounted for: the balance residual is round-off
    (the works are those of the scheme's own forces); contact forces are >= 0 and the
    centre of mass moves by the friction impulses alone (flat ground)."""
    res = simulate_dynamics(paper, "forward", 10.0, cycles=1, settle_cycles=0, theta=0.5)
    assert res.energy_balance_residual < 1e-8
    assert np.all(res.contact_forces >= 0)
    e = res.energy
    assert np.all(np.diff(e["damping_loss"]) >= -1e-15)
    # a contact impulse may do positive work within one step (a node moving up that
    # the weight pulls back within the step), but impacts dissipate over the cycle;
    # friction works on the centre of mass alone (no feedback on the shape), its sign
    # per cycle is not fixed
    assert e["impact_loss"][-1] > 0
    assert res.min_gap_m > -2e-5  # Moreau-Jean's O(h v) penetration at impacts


def test_api_fields(paper):
    res = simulate_dynamics(paper, "backward", 20.0, cycles=2, settle_cycles=1)
    assert isinstance(res, DynamicsResult)
    n_f, n_s = res.heights.shape
    assert res.times.shape == (n_f,) and res.s.shape == (n_s,)
    for a in (res.x, res.contact_forces, res.slip_velocity):
        assert a.shape == (n_f, n_s)
    assert res.centre_x.shape == (n_f,)
    assert res.per_cycle_each_m.shape == (1,)
    assert res.speed_m_s == pytest.approx(res.per_cycle_m * 20.0)
    summary = res.summary()
    for key in ("frequency_Hz", "per_cycle_m", "speed_m_s", "airborne_fraction",
                "max_height_m", "max_clearance_m", "per_cycle_each_m", "dt_s", "n_steps",
                "energy_balance_residual", "notes"):
        assert key in summary
    # one measured cycle: no standard error, and JSON null for it, not NaN
    assert math.isnan(res.per_cycle_se_m) and summary["per_cycle_se_m"] is None
    json.dumps(summary, allow_nan=False, default=lambda a: a.tolist())
    assert set(res.energy) == {"kinetic", "elastic", "gravity", "actuator_work",
                               "damping_loss", "friction_loss", "impact_loss",
                               "balance_residual"}
    assert np.all(np.isnan(res.slip_velocity[res.contact_forces == 0]))
    np.testing.assert_allclose(model_nodes(paper), res.s)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"frequency": -1.0}, "frequency"),
        ({"frequency": float("nan")}, "frequency"),
        ({"cycles": 0}, "cycles"),
        ({"settle_cycles": 4}, "settle_cycles"),
        ({"waveform": "saw"}, "waveform"),
        ({"ramp_fraction": 0.0}, "ramp_fraction"),
        ({"restitution": 1.5}, "restitution"),
        ({"dt": -1e-4}, "dt"),
        ({"max_element_length": 0.0}, "max_element_length"),
        ({"ground": 3}, "ground"),
        ({"mu": -0.1}, "mu"),
        ({"mu_static": 0.1}, "mu_static"),
        ({"theta": 0.3}, "theta"),
        ({"incline_deg": 60.0}, "incline_deg"),
        ({"damping": "high"}, "damping"),
    ],
)
def test_bad_input_names_the_field(paper, kwargs, field):
    args = {"frequency": 10.0, "cycles": 3, **kwargs}
    f = args.pop("frequency")
    with pytest.raises(ConfigError, match=field):
        simulate_dynamics(paper, "forward", f, **args)


def _flat(robot, height=0.0):
    nodes = model_nodes(robot)
    q = np.zeros(2 * nodes.size)
    q[0::2] = height
    return q, np.zeros_like(q)


@pytest.mark.slow
def test_rigid_drop_with_restitution_zero(paper):
    """A straight strip dropped from 1 mm: it falls freely (y = h0 - g t^2 / 2, uniform:
    the consistent gravity load drives the rigid mode only), the impact absorbs the
    kinetic energy m g h0 (restitution 0) and the strip rests on the ground."""
    h0 = 1e-3
    g = paper.gravity
    weight = paper.strip_mass * g
    t_hit = math.sqrt(2 * h0 / g)
    res = simulate_voltages(paper, np.zeros(5), 0.05, 1e-5, initial=_flat(paper, h0),
                            damping=UNDAMPED, theta=0.5, frames=5000)
    before = res.times < t_hit - 2e-5
    np.testing.assert_allclose(res.heights[before], (h0 - 0.5 * g * res.times[before] ** 2)
                               [:, None] * np.ones(res.s.size), atol=1e-12)
    e = res.energy
    assert e["impact_loss"][-1] == pytest.approx(weight * h0, rel=2e-3)
    # what is left rings in the bending modes the impulses excite (undamped here)
    assert e["kinetic"][-1] < 1e-3 * weight * h0
    assert np.max(np.abs(res.heights[-1])) < 1e-6  # Moreau-Jean: O(h v) below y = 0
    assert res.energy_balance_residual < 1e-8


@pytest.mark.parametrize("incline_deg, slides", [(20.0, False), (25.0, True)])
def test_friction_on_a_slope(paper, incline_deg, slides):
    """A strip lying flat on a slope (mu_s = 0.4, mu = 0.3): held below atan(0.4) =
    21.8 deg, sliding down above it with a = g (sin - mu cos), +x uphill."""
    res = simulate_voltages(paper, np.zeros(5), 0.2, 1e-4, incline_deg=incline_deg, mu=0.3,
                            mu_static=0.4, frames=200)
    th = math.radians(incline_deg)
    if not slides:
        assert np.max(np.abs(res.centre_x)) < 1e-12
        return
    a = paper.gravity * (math.sin(th) - 0.3 * math.cos(th))
    np.testing.assert_allclose(res.centre_x, -0.5 * a * res.times**2,
                               atol=2e-3 * 0.5 * a * 0.2**2)


def _loaded_points(res, frame=-1):
    """(positions, forces) of every loaded contact in a frame: the nodes' own (the
    split shares of the points inside elements taken back out) and those points."""
    s = res.s
    pts_s, pts_f = res.point_s[frame], res.point_forces[frame]
    inside = np.isfinite(pts_s)
    own = res.contact_forces[frame].copy()
    for e in np.flatnonzero(inside):
        t = (pts_s[e] - s[e]) / (s[e + 1] - s[e])
        own[e] -= (1 - t) * pts_f[e]
        own[e + 1] -= t * pts_f[e]
    keep = own > 1e-12 * max(1.0, float(np.max(own, initial=0.0)))
    xs = np.concatenate([s[keep], pts_s[inside]])
    fs = np.concatenate([own[keep], pts_f[inside]])
    order = np.argsort(xs)
    return xs[order], fs[order]


def _per_actuator(robot, xs, fs):
    """Ground force per actuator; a point on an actuator edge split half and half."""
    edges = robot.table.segment_edges
    per = np.zeros(len(edges) - 1)
    last = per.size - 1
    for x, f in zip(xs, fs, strict=True):
        j = int(np.searchsorted(edges, x, side="right")) - 1
        if np.isclose(x, edges).any() and 0 < j <= last:
            per[j - 1] += f / 2
            per[j] += f / 2
        else:
            per[min(max(j, 0), last)] += f
    return per


def test_static_limit(paper):
    """Voltages ramped over 2 s to the gait's first state (right end up), held 2 s with
    strong damping (Rayleigh alpha = 30 /s): the strip settles on ``solve``'s shape.

    Node contacts resolve a contact only to a node, so the mesh gets a node at the exact
    point contact (a massless point mass); the heights then agree within 1 um (0.09 um
    measured; 2.4 um with the contact 0.11 mm from the nearest node), the ground force
    per actuator within 1 % of the weight (0.07 % measured, nodes on an actuator edge
    split half and half), and the flat's edge (22.26 mm) lies within an element of the
    last loaded node: its position is not resolved below the 4.8 mm element. On one
    BLAS thread (as every run is, :func:`piezocrawl._dyn_setup.one_blas_thread`) the
    node after the edge (26.19 mm) and a point inside its element carry 0.13 % of the
    weight; with threaded BLAS they were unloaded: which of two nearly equivalent
    contact sets the ill-conditioned flat LCP picks is round-off. What lies beyond the
    exact edge must carry under 0.5 % of the weight."""
    target = np.array([0, 0, 0, 0, 300.0])
    from piezocrawl import solve

    eq = solve(paper, target)
    flat, point = eq.contacts
    res = simulate_voltages(paper, lambda t: target * min(t / 2.0, 1.0), 4.0, 1e-3,
                            damping=Damping(model="rayleigh", alpha=30.0),
                            masses=[(point.x_start, 0.0)], frames=40)
    s, y = res.s, res.heights[-1]
    assert np.max(np.abs(y - eq.height(s))) < 1e-6
    xs, fs = _loaded_points(res)
    np.testing.assert_allclose(_per_actuator(paper, xs, fs), eq.actuator_contact_force,
                               atol=1e-2 * eq.weight)
    assert xs.max() == pytest.approx(point.x_start, abs=1e-12)
    last_flat = s[np.isin(s, xs) & (s < 0.1)].max()  # the last loaded node of the flat
    element = np.diff(s)[np.searchsorted(s, last_flat) - 1]
    assert abs(last_flat - flat.x_end) <= element
    beyond = (xs > flat.x_end) & (xs < 0.1)
    assert np.sum(fs[beyond]) < 5e-3 * eq.weight
    assert res.energy["kinetic"][-1] < 1e-6 * res.energy["elastic"][-1]  # at rest


def test_static_limit_without_a_node_at_the_contact(paper):
    """The same slow ramp and hold on the plain mesh (the point contact 0.11 mm from
    the nearest node, at 155.11 mm): the lowest points inside the elements hold it
    where it is. Against ``solve``: heights within 1 um everywhere along the strip
    (0.33 um measured; 2.4 um with node contacts only), the ground force per actuator
    within 1 % of each (0.03 % measured), and the point contact's force, wherever
    the mesh carries it (a point inside the element, and the node 0.11 mm before it
    that touched first during the ramp), centred within 0.1 mm of the exact point
    (6 um measured). Not met: the flat's edge (22.26 mm), which the 4.8 mm elements
    there place at their last loaded node (21.43 mm) with a 0.06 mN point 1.7 mm
    beyond: the cubic cannot leave the ground tangentially with continuous
    curvature, so the edge is not resolved below about an element."""
    from piezocrawl import solve

    target = np.array([0, 0, 0, 0, 300.0])
    eq = solve(paper, target)
    flat, point = eq.contacts
    s_all = model_nodes(paper)
    assert np.min(np.abs(s_all - point.x_start)) > 1e-4  # no node at the contact
    res = simulate_voltages(paper, lambda t: target * min(t / 2.0, 1.0), 4.0, 1e-3,
                            damping=Damping(model="rayleigh", alpha=30.0), frames=40)
    s, y = res.s, res.heights[-1]
    assert np.max(np.abs(y - eq.height(s))) < 1e-6
    xs, fs = _loaded_points(res)
    # where the mesh touches inside an element, the exact strip is on the ground too
    inside = ~np.isin(xs, s)
    assert inside.any() and np.max(eq.height(xs[inside])) < 1e-6
    # the strip still creeps at 4 s: the last three frames' sums are 1.7e-8, 6.0e-9 and
    # 1.6e-9 of the weight off it (on one BLAS thread; threaded, the last was < 1e-9)
    assert np.sum(fs) == pytest.approx(eq.weight, rel=1e-8)
    near = np.abs(xs - point.x_start) < 2e-3
    centre = np.sum(xs[near] * fs[near]) / np.sum(fs[near])
    assert abs(centre - point.x_start) < 1e-4
    per = _per_actuator(paper, xs, fs)
    exact = eq.actuator_contact_force
    np.testing.assert_allclose(per, exact, rtol=1e-2, atol=1e-9 * eq.weight)
    assert flat.x_start <= xs[xs < 0.1].max() <= flat.x_end + 5e-3  # within an element
