"""Energy per cycle, scaling and the incline limit (paper Secs. V-VI).

Conventions as in :mod:`piezocrawl.closed_forms`.
"""

from __future__ import annotations

import math

import numpy as np


def energy_per_cycle(capacitances, voltages) -> float:
    """epsilon = sum_i C_i V_i^2 over the actuators switched once per cycle (Eq. 36).

    This is what a fixed-voltage supply spends per charge/discharge cycle (half is stored
    in the actuator, half lost charging it, and the stored half lost on discharge), the
    physically right supply energy. The paper's "17 mJ" needs capacitances it does not
    give (erratum 9). Eq. 36 with the datasheet per-area capacitances (M8514 active area)
    gives 37.0 mJ for the paper's gait, 2.2 x the printed 17 mJ; 17 mJ is close to the
    stored energy 1/2 sum C V^2 = 18.5 mJ, which suggests (but does not prove) the paper
    evaluated the stored energy: it is as close to 1/2 sum C V^2 of the four P2s alone
    (16.7 mJ) or to capacitances half the per-area estimate. The datasheet's capacitance
    is the small-signal value at 1 kHz; at 300 V and 1000 V the large-signal capacitance
    is typically higher, so 37.0 mJ is a lower bound.
    """
    c = np.asarray(capacitances, dtype=float)
    v = np.asarray(voltages, dtype=float)
    if c.shape != v.shape:
        raise ValueError("capacitances and voltages must have the same length")
    return float(np.sum(c * v**2))


def scaled_motion(motion: float, length_scale: float, thickness_scale: float) -> float:
    """Motion per cycle after scaling lengths by S_L and thicknesses by S_t: x S_L^3/S_t^2.

    (Sec. VI-A: gamma ~ 1/S_t, L_x = S^2 gamma^2 L^3/18.)
    """
    return motion * length_scale**3 / thickness_scale**2


def incline_limit_deg(friction_coefficient: float) -> float:
    """Steepest slope without sliding, atan(mu) in degrees (Sec. VI-C; 35 deg at mu = 0.7)."""
    return math.degrees(math.atan(friction_coefficient))
