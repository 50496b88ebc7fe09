"""piezocrawl.dynamics_sweep: the frequency sweep's rows, order, failures and reference lines.

The runs are short and coarse (high frequencies, two cycles, 2 cm elements): what is
tested is the sweep around the simulation, whose own accuracy tests/test_dynamics.py
checks.
"""

import json
import math

import numpy as np
import pytest

from piezocrawl import load_robot
from piezocrawl.dynamics_sweep import (
    checked_damping_factors,
    checked_frequencies,
    frequency_sweep,
)
from piezocrawl.errors import ConfigError

SHORT = dict(cycles=2, settle_cycles=1, max_element_length=2e-2, frames_per_cycle=10)
FAIL_AT = 33.0


def simulate_or_fail(robot, gait, frequency, **kwargs):
    """simulate_dynamics, except at FAIL_AT Hz (module level: it must pickle)."""
    from piezocrawl.dynamics import simulate_dynamics

    if frequency == FAIL_AT:
        raise RuntimeError(f"made to fail at {frequency} Hz")
    return simulate_dynamics(robot, gait, frequency, **kwargs)


@pytest.fixture(scope="module")
def dynamics():
    return pytest.importorskip("piezocrawl.dynamics")


@pytest.fixture(scope="module")
def robot():
    return load_robot("paper")


# ------------------------------------------------------------------ inputs
def test_frequencies_sorted_unique():
    assert checked_frequencies([40, 0.05, 40.0, 1]).tolist() == [0.05, 1.0, 40.0]


@pytest.mark.parametrize("bad, k", [([1, -1], 1), ([math.nan], 0), ([0.0], 0), (["x"], 0),
                                    ([1, 2, math.inf], 2)])
def test_bad_frequencies_name_the_index(bad, k):
    with pytest.raises(ConfigError, match=rf"frequencies\[{k}\]: allowed a finite frequency > 0"):
        checked_frequencies(bad)


def test_no_frequencies():
    with pytest.raises(ConfigError, match="frequencies: allowed one or more"):
        checked_frequencies([])


def test_damping_factors_keep_order():
    assert checked_damping_factors([2, 0.5, 2, 0]) == (2.0, 0.5, 0.0)
    with pytest.raises(ConfigError, match=r"damping_factors\[1\]: allowed a finite number >= 0"):
        checked_damping_factors([1, -0.1])


def test_workers_checked(robot, dynamics):
    with pytest.raises(ConfigError, match="workers: allowed an integer >= 1, got 0"):
        frequency_sweep(robot, [40.0], workers=0, progress=False, **SHORT)


# -------------------------------------------------------------- the sweep
def test_rows_are_the_simulations_own_numbers(robot, dynamics):
    """workers=1: each row is simulate_dynamics at that frequency and damping factor."""
    sweep = frequency_sweep(
        robot, [40.0, 25.0], workers=1, progress=False, damping_factors=(1.0, 2.0), **SHORT
    )
    assert [(r.damping_factor, r.frequency_Hz) for r in sweep.runs] == [
        (1.0, 25.0), (1.0, 40.0), (2.0, 25.0), (2.0, 40.0)
    ]
    for r in sweep.runs:
        res = dynamics.simulate_dynamics(
            robot, "forward", r.frequency_Hz, damping=robot.damping.scaled(r.damping_factor),
            **SHORT,
        )
        assert r.success and r.per_cycle_m == res.per_cycle_m
        assert r.speed_m_s == res.speed_m_s and r.max_height_m == res.max_height_m
    # a damping factor changes the motion (else the band would be empty by mistake)
    c1, c2 = sweep.curve(1.0), sweep.curve(2.0)
    assert not np.array_equal(c1["per_cycle_m"], c2["per_cycle_m"])


def test_parallel_equals_serial_and_a_failure_is_a_row(robot, dynamics):
    """workers=2 (spawned processes) gives the same rows, bit for bit, as workers=1; the
    frequency made to fail is a row with its message, the others are unaffected."""
    freqs = [40.0, FAIL_AT]
    kw = dict(progress=False, simulate=simulate_or_fail, **SHORT)
    serial = frequency_sweep(robot, freqs, workers=1, **kw)
    parallel = frequency_sweep(robot, freqs, workers=2, **kw)
    assert parallel.settings["workers"] == 2
    assert [r.frequency_Hz for r in parallel.runs] == [FAIL_AT, 40.0]
    for a, b in zip(serial.runs, parallel.runs, strict=True):
        assert (a.success, a.message) == (b.success, b.message)
        if a.success:
            assert (a.per_cycle_m, a.speed_m_s, a.airborne_fraction, a.max_height_m) == (
                b.per_cycle_m, b.speed_m_s, b.airborne_fraction, b.max_height_m
            )
    failed = parallel.runs[0]
    assert not failed.success and failed.message == f"RuntimeError: made to fail at {FAIL_AT} Hz"
    assert math.isnan(failed.per_cycle_m) and not parallel.success
    assert parallel.summary()["runs"][0]["per_cycle_m"] is None
    assert parallel.runs[1].success


def test_a_setting_refused_for_every_frequency_is_an_error(robot, dynamics):
    with pytest.raises(ConfigError, match="settle_cycles"):
        frequency_sweep(robot, [40.0, 25.0], workers=1, progress=False, cycles=2,
                        settle_cycles=5)


def test_reference_lines(robot, dynamics):
    """The quasi-static line is the Coulomb gait's steady cycle with the same friction
    (here mu_static 0.4, so a default-friction gait would differ); the clamped modes are
    a uniform cantilever's, beta L = 1.8751 and 4.6941, within 0.5 %."""
    from piezocrawl.gait import load_gait, simulate_gait

    sweep = frequency_sweep(robot, [40.0], workers=1, progress=False, mu=0.3, mu_static=0.4,
                            **SHORT)
    gait = simulate_gait(robot, load_gait(robot, "forward"), mode="coulomb", cycles=3,
                         mu=0.3, mu_static=0.4)
    assert sweep.quasi_static_per_cycle_m == gait.steady_per_cycle
    # a uniform 10 cm cantilever of the bare laminate, EI = 0.41641 N m and
    # q = 1.46362 kg/m^2 per width (docs/model.md, section 3): f = (beta L)^2 /
    # (2 pi L^2) sqrt(EI / q)
    length, ei, q = 0.1, 0.41641, 1.46362
    closed = [b**2 / (2 * math.pi * length**2) * math.sqrt(ei / q) for b in (1.8751, 4.6941)]
    assert sweep.clamped_actuator_modes_Hz == pytest.approx(closed, rel=5e-3)
    json.dumps(sweep.summary(), allow_nan=False)
    # on the rigid ground issue #12's step-convergence check is not met: the motion is
    # marked unverified in the JSON (and in the text and the plot)
    assert sweep.summary()["motion_verified"] is False


def test_the_standard_error_of_the_motion_per_cycle_is_the_cycles_sd_over_root_n():
    """By hand: cycles 1, 2, 3 um have sample sd 1 um, so the standard error of their
    mean is 1/sqrt(3) um; one cycle (or none) has no standard error."""
    import math

    from piezocrawl._dynamics_runs import DynamicsRun

    run = DynamicsRun(10.0, 1.0, True, "", per_cycle_m=2e-6, per_cycle_each_m=(1e-6, 2e-6, 3e-6))
    assert run.per_cycle_se_m == pytest.approx(1e-6 / math.sqrt(3), rel=1e-12)
    assert run.summary()["per_cycle_se_m"] == pytest.approx(1e-6 / math.sqrt(3), rel=1e-12)
    one = DynamicsRun(10.0, 1.0, True, "", per_cycle_m=2e-6, per_cycle_each_m=(2e-6,))
    assert math.isnan(one.per_cycle_se_m) and one.summary()["per_cycle_se_m"] is None
    assert math.isnan(DynamicsRun(10.0, 1.0, False, "failed").per_cycle_se_m)


def test_motion_is_verified_on_a_foundation_at_its_automatic_step_only():
    """Which note a gait run gets: the rigid ground's "unverified" one; on a foundation
    the checked one at its automatic step ``1 / omega_c`` or a shorter one (where issue
    #12's checks are met, tests/test_dyn_foundation.py, tests/test_dyn_lowfreq.py), an
    "unverified" one above it. And a sweep is verified only when every run is."""
    from piezocrawl._dynamics_runs import DynamicsRun
    from piezocrawl.dynamics import (
        CHECKED_ON_FOUNDATION,
        UNVERIFIED_MOTION,
        UNVERIFIED_STEP_ON_FOUNDATION,
        _motion_note,
        foundation_step,
        motion_verified,
    )
    from piezocrawl.dynamics_sweep import DynamicsSweep
    from piezocrawl.ground import Foundation

    robot, ground = load_robot("paper"), Foundation(1e9)
    # by hand: omega_c = sqrt(k0 b / m') with the lightest piece's m'
    m_line = min(robot.table.mass_per_length)
    step = 1 / math.sqrt(1e9 * robot.width / m_line)
    assert foundation_step(robot, ground) == pytest.approx(step, rel=1e-12)
    assert _motion_note(robot, None, 1e-4, False) == UNVERIFIED_MOTION
    assert _motion_note(robot, ground, step, True) == CHECKED_ON_FOUNDATION
    assert _motion_note(robot, ground, step / 2, True) == CHECKED_ON_FOUNDATION
    assert _motion_note(robot, ground, 1.01 * step, True) == UNVERIFIED_STEP_ON_FOUNDATION
    assert motion_verified(["time step ...", CHECKED_ON_FOUNDATION])
    assert not motion_verified(["time step ...", UNVERIFIED_MOTION])

    def sweep(*notes):
        runs = tuple(DynamicsRun(10.0, 1.0, True, "", notes=n) for n in notes)
        return DynamicsSweep("paper", "forward", np.array([10.0] * len(runs)), (1.0,), runs,
                             None, "", (23.0, 140.0))

    assert sweep((CHECKED_ON_FOUNDATION,), (CHECKED_ON_FOUNDATION,)).motion_verified
    mixed = sweep((CHECKED_ON_FOUNDATION,), (UNVERIFIED_STEP_ON_FOUNDATION,),
                  (UNVERIFIED_STEP_ON_FOUNDATION,))
    assert not mixed.motion_verified
    assert mixed.unverified_notes == [UNVERIFIED_STEP_ON_FOUNDATION]
