"""Issue #12's low-frequency limit, on a robot whose holding decisions are decisive.

At 0.05-0.2 Hz the dynamics' motion per cycle must equal the quasi-static Coulomb
gait's (same mu, same rigid flat ground) within 5 %. The paper robot's gait cannot
carry that check: its holding decisions are ties or within a few uN of one (the
zero-shear theorem, :mod:`piezocrawl.holding`). The hump-shift gait of the same robot
(``tests/data/hump_shift_gait.toml``) holds with a reserve of >= 9.9 % of mu W in its
stroke steps, and a force error of 6 % of mu W moves at most 5 % of its motion.

Settings, and why (docs/model.md, "Low-frequency limit on a decisive robot"):

- the automatic step (1 ms below 1.25 Hz: what a user gets) at all three
  frequencies, and 0.25 ms at 0.2 Hz: the contacts are enforced on velocities, so a
  snapping node sinks by O(dt v) (-47 um at 1 ms on the paper robot, -6 um at
  0.25 ms), and at 1 ms the paper robot's consecutive cycles differed by up to 4x,
  at 0.125-0.25 ms they agreed. On this robot both steps must pass: its motion must
  not rest on the step.
- 3 cycles, the first one (from rest in the gait's last state, as ``simulate_gait``
  starts) not measured: the quasi-static figure is the steady (repeating) cycle's.

The expected value is ``simulate_gait``'s, computed here at run time.
"""

from pathlib import Path

import pytest

from piezocrawl import load_robot
from piezocrawl.dynamics import simulate_dynamics
from piezocrawl.gait import load_gait, simulate_gait
from piezocrawl.ground import Foundation

MU = 0.3
DT = 0.25e-3
GAIT_FILE = Path(__file__).parent / "data" / "hump_shift_gait.toml"


@pytest.fixture(scope="module")
def case():
    robot = load_robot("paper")
    gait = load_gait(robot, GAIT_FILE)
    quasi = simulate_gait(robot, gait, cycles=3, mode="coulomb", mu=MU)
    assert quasi.tie_decisions == 0 and quasi.repeats
    return robot, gait, quasi.steady_per_cycle


@pytest.mark.slow
@pytest.mark.parametrize("frequency, dt", [(0.2, None), (0.1, None), (0.05, None), (0.2, DT)])
def test_low_frequency_motion_is_the_quasi_static_gait(case, frequency, dt):
    robot, gait, expected = case
    r = simulate_dynamics(robot, gait, frequency, cycles=3, settle_cycles=1, mu=MU, dt=dt)
    assert r.per_cycle_m == pytest.approx(expected, rel=0.05)
    # not an average of scattered cycles: each measured cycle is within the 5 %
    for each in r.per_cycle_each_m:
        assert each == pytest.approx(expected, rel=0.05)


FOUNDATION = 1e9
"""N/m^3: the modulus of the foundation checks (tests/test_dyn_foundation.py)."""


@pytest.mark.slow  # ~50 s of CPU: 60,000 steps over the foundation's 473 slots
def test_low_frequency_motion_on_a_foundation_is_its_quasi_static_gait():
    """The same limit on ``Foundation(1e9)``: 0.2 Hz, 3 cycles, the first not measured,
    against ``simulate_gait`` on the same foundation (its Winkler solve, computed here).

    The step is 0.25 ms, 6.5 times the automatic 1 / omega_c = 38 us, which a 0.2 Hz
    cycle would need 131,000 of (~100 s each): at this frequency the contact's time
    scale is not what the motion rests on. Measured on the paper robot's hump-shift
    gait (24 Dec 2026): +0.358500 mm per cycle at 0.25 ms, +0.35853 mm at the automatic
    step and the same within 0.01 % at 0.125 ms (docs/model.md, "Dynamics on a Winkler
    foundation"), against the quasi-static +0.362678 mm: -1.15 %, each measured cycle
    alike to 3e-6 relative."""
    robot = load_robot("paper")
    gait = load_gait(robot, GAIT_FILE)
    ground = Foundation(FOUNDATION)
    quasi = simulate_gait(robot, gait, cycles=3, mode="coulomb", mu=MU, ground=ground)
    assert quasi.tie_decisions == 0 and quasi.repeats
    expected = quasi.steady_per_cycle
    r = simulate_dynamics(robot, gait, 0.2, cycles=3, settle_cycles=1, mu=MU, dt=DT,
                          ground=ground, frames_per_cycle=10)
    assert r.per_cycle_m == pytest.approx(expected, rel=0.05)
    for each in r.per_cycle_each_m:
        assert each == pytest.approx(expected, rel=0.05)
