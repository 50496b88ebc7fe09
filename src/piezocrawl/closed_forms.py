"""The paper's closed forms, one function each, with the errata corrected (docs/model.md).

Conventions: ``w = q g / EI`` is the load per stiffness (1/m^3; per unit width
or for the whole width, it is the same number); ``kappa = gamma V`` is a
natural curvature (1/m, magnitude). Lengths in m, forces in N (or N per unit
width when the weights passed in are per width). Each function cites the
paper's equation it implements, numbered as the shipped .tex numbers them (equations
in order of appearance); "erratum N" refers to the numbered errata of docs/model.md.

>>> round(clamped_suspended_length(kappa=2.3294e-3 * 300, w=34.446) * 1e3, 1)
201.4
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class UniformParameters:
    """What the paper's closed forms need from a robot of identical, equal-length actuators."""

    w: float
    """q g / EI, 1/m^3."""
    actuator_length: float
    """L, m."""
    gamma: float
    """|gamma| of the reference type (P2): model volts -> curvature, 1/(m V)."""
    weight_per_length: float
    """q g of the whole width, N/m."""
    mass_per_length: float
    """q of the whole width, kg/m."""
    g: float
    """Gravitational acceleration, m/s^2."""

    @classmethod
    def from_robot(cls, robot, g: float | None = None) -> UniformParameters:
        t = robot.table
        lengths = np.diff(t.edges)
        if not (
            np.allclose(t.EI, t.EI[0])
            and np.allclose(t.mass_per_length, t.mass_per_length[0])
            and np.allclose(lengths, lengths[0])
        ):
            raise ValueError(
                "the closed forms need equal segments with one laminate; use "
                "the exact solver (piezocrawl.solve) for this robot"
            )
        g = robot.gravity if g is None else g
        ref = np.abs(robot.reference_curvature_per_volt())
        return cls(
            w=float(t.mass_per_length[0] * g / t.EI[0]),
            actuator_length=float(lengths[0]),
            gamma=float(ref[0]),
            weight_per_length=float(t.mass_per_length[0] * g),
            mass_per_length=float(t.mass_per_length[0]),
            g=float(g),
        )


# ----------------------------------------------------------------------------------
# Single actuator clamped at one end, lying on the ground (Sec. III-B-2, Eqs. 1-4)
# ----------------------------------------------------------------------------------


def clamped_suspended_length(kappa: float, w: float, length: float | None = None) -> float:
    """L_SUS = sqrt(2 EI gamma V / (q g)) (paper Eq. 2), capped at ``length``."""
    if kappa <= 0:
        return 0.0
    if w <= 0:
        return math.inf if length is None else float(length)
    ls = math.sqrt(2.0 * kappa / w)
    return ls if length is None else min(ls, float(length))


def clamped_shape(x, kappa: float, w: float, length: float | None = None):
    """Height of the lifted part, x measured from the lift-off point (paper Eqs. 1, 3 and 4).

    y(x) = kappa x^2/2 - (w/24) x^2 (x^2 - 4 L_SUS x + 6 L_SUS^2), with L_SUS from
    :func:`clamped_suspended_length` (capped: then x is measured from the clamp).
    Zero outside 0 <= x <= L_SUS.
    """
    x = np.asarray(x, dtype=float)
    ls = clamped_suspended_length(kappa, w, length)
    y = 0.5 * kappa * x**2 - w / 24.0 * x**2 * (x**2 - 4 * ls * x + 6 * ls**2)
    return np.where((x >= 0) & (x <= ls), y, 0.0)


def clamped_tip_height(kappa: float, w: float, length: float) -> float:
    """Height of the free end of a clamped actuator of ``length`` (paper Fig. 8).

    Below full lift-off the tip is L_SUS from the lift-off point: y_tip = w L_SUS^4 / 8;
    above it, Eq. 4 at x = L: kappa L^2/2 - w L^4/8.
    """
    ls = clamped_suspended_length(kappa, w, length)
    return float(clamped_shape(ls, kappa, w, length))


@dataclass(frozen=True)
class ClampedContactForce:
    """Ground force on a clamped actuator, clamp reaction excluded (paper Eq. 22)."""

    flat_length: float
    """L_FLAT = L - L_SUS, m."""
    suspended_length: float
    density: float
    """Force per length on the flat part, q g (N/m)."""
    point_force: float
    """Point force at the lift-off point, q g L_SUS (N)."""

    @property
    def total(self) -> float:
        return self.density * self.flat_length + self.point_force


def clamped_contact_force(
    kappa: float, w: float, weight_per_length: float, length: float
) -> ClampedContactForce:
    """f_ground = q g on the flat part plus q g L_SUS delta(x - L_FLAT) (paper, Sec. IV-A).

    When the whole actuator lifts (L_SUS capped at L) there is no ground contact: the
    clamp carries everything and both terms are zero.
    """
    ls = clamped_suspended_length(kappa, w, length)
    if ls >= length:
        return ClampedContactForce(0.0, float(length), weight_per_length, 0.0)
    return ClampedContactForce(length - ls, ls, weight_per_length, weight_per_length * ls)


def clamped_shape_without_ground(x, kappa: float, w: float, length: float):
    """y_no_ground: the same actuator as a cantilever with no ground (paper Eq. 18, Fig. 15(c))."""
    x = np.asarray(x, dtype=float)
    return -w / 24 * x**4 + w * length / 6 * x**3 + (kappa / 2 - w * length**2 / 4) * x**2


def clamped_shape_from_ground(x, kappa: float, w: float, length: float):
    """y_ground = y_sum - y_no_ground, the part of the shape due to the ground (Eq. 19, Fig. 15(d)).

    x is measured from the clamp; y_sum is zero on the flat part and Eq. 4 beyond it.
    """
    x = np.asarray(x, dtype=float)
    ls = clamped_suspended_length(kappa, w, length)
    flat = length - ls
    y_sum = np.where(x > flat, clamped_shape(x - flat, kappa, w, length), 0.0)
    return y_sum - clamped_shape_without_ground(x, kappa, w, length)


def clamped_trial_shape(x, kappa: float, w: float, trial_length: float):
    """Eq. 1 with a trial suspended length: the self-consistency test of paper Fig. 6.

    y(x) = kappa x^2/2 - (w/24) x^2 (x^2 - 4 L_t x + 6 L_t^2) for 0 <= x <= L_t, x from
    the trial lift-off point. Only L_t <= L_SUS (Eq. 2) keeps y >= 0 near x = 0.
    """
    x = np.asarray(x, dtype=float)
    y = 0.5 * kappa * x**2 - w / 24.0 * x**2 * (x**2 - 4 * trial_length * x + 6 * trial_length**2)
    return np.where((x >= 0) & (x <= trial_length), y, np.nan)


@dataclass(frozen=True)
class TrialDerivatives:
    """The piezo and gravity parts of y' and y'' of Eq. 1 (paper Fig. 7), on the grid x."""

    x: np.ndarray
    slope_piezo: np.ndarray
    slope_gravity: np.ndarray
    curvature_piezo: np.ndarray
    curvature_gravity: np.ndarray

    @property
    def slope(self) -> np.ndarray:
        return self.slope_piezo + self.slope_gravity

    @property
    def curvature(self) -> np.ndarray:
        return self.curvature_piezo + self.curvature_gravity


def clamped_trial_derivatives(x, kappa: float, w: float, trial_length: float) -> TrialDerivatives:
    """First and second derivatives of Eq. 1 split into piezo and gravity (paper Fig. 7).

    y''_piezo = kappa, y''_gravity = -(w/2)(L_t - x)^2; y'_piezo = kappa x,
    y'_gravity = -(w/6)(L_t^3 - (L_t - x)^3). The sum's y''(0) = kappa - w L_t^2/2
    vanishes at L_t = L_SUS of Eq. 2.
    """
    x = np.asarray(x, dtype=float)
    r = trial_length - x
    return TrialDerivatives(
        x=x,
        slope_piezo=kappa * x,
        slope_gravity=-w / 6.0 * (trial_length**3 - r**3),
        curvature_piezo=np.full_like(x, kappa),
        curvature_gravity=-0.5 * w * r**2,
    )


# ----------------------------------------------------------------------------------
# One actuator clamped horizontally in air (Appendix C, Fig. 23)
# ----------------------------------------------------------------------------------


def free_cantilever_shape(x, kappa: float, w: float, length: float):
    """Height of a cantilever clamped at x = 0 in air, natural curvature ``kappa`` (signed).

    y(x) = kappa x^2/2 - (w/24) x^2 (x^2 - 4 L x + 6 L^2): paper Eq. 18 (y_no_ground),
    the same as Eq. 4 with L_SUS = L. From EI (y'' - kappa) = M(x) = -q g (L - x)^2/2
    with y(0) = y'(0) = 0.
    """
    x = np.asarray(x, dtype=float)
    return 0.5 * kappa * x**2 - w / 24.0 * x**2 * (x**2 - 4 * length * x + 6 * length**2)


def free_cantilever_tip_height(kappa: float, w: float, length: float) -> float:
    """y(L) = kappa L^2/2 - w L^4/8 of :func:`free_cantilever_shape` (Eq. 18 at x = L)."""
    return 0.5 * kappa * length**2 - w * length**4 / 8.0


def free_cantilever_curvature_for_tip(tip_height: float, w: float, length: float) -> float:
    """The natural curvature that puts the free tip at ``tip_height``: Eq. 18 inverted."""
    return 2.0 * (tip_height + w * length**4 / 8.0) / length**2


# ----------------------------------------------------------------------------------
# Three central actuators forming a hump (Sec. III-B-3, Eqs. 5-11)
# ----------------------------------------------------------------------------------


def hump_y_piezo(x, kappa3: float, kappa4: float, length: float):
    """y_piezo of the three-actuator hump (paper Eqs. 6-7), x from the centre of #3.

    ``kappa3`` = gamma|V3| (concave down in the middle), ``kappa4`` = gamma|V4| = gamma|V2|.
    """
    x = np.abs(np.asarray(x, dtype=float))
    ks = kappa3 + kappa4
    inner = -0.5 * kappa3 * x**2
    outer = 0.5 * kappa4 * x**2 - 0.5 * ks * length * x + ks * length**2 / 8
    return np.where(x <= length / 2, inner, outer)


def _hump_y_piezo_slope(x: float, kappa3: float, kappa4: float, length: float) -> float:
    sign = 1.0 if x >= 0 else -1.0
    x = abs(x)
    if x <= length / 2:
        return sign * -kappa3 * x
    return sign * (kappa4 * x - 0.5 * (kappa3 + kappa4) * length)


def hump_suspended_length(kappa_sum: float, w: float, length: float) -> float:
    """L_SUS = cbrt(12 gamma (|V3|+|V4|) L EI/(q g)) (paper Eq. 10), capped at 3L.

    Valid for L <= L_SUS <= 3L; a hump exists only for L_SUS >= 4L/3 (erratum 4).
    """
    if kappa_sum <= 0:
        return 0.0
    if w <= 0:
        return 3.0 * length
    return min(math.cbrt(12.0 * kappa_sum * length / w), 3.0 * length)


def hump_coefficients(kappa3: float, kappa4: float, w: float, length: float) -> tuple[float, float]:
    """(a0, a2) of Eq. 5 from y = y' = 0 at x = L_SUS/2 (Eqs. 8-9).

    a0 carries erratum 3: a0 = -(1/384) w L_SUS^4 + (L_SUS/4) y_piezo'(L_SUS/2)
    - y_piezo(L_SUS/2) (the paper prints +1/384).
    """
    ls = hump_suspended_length(kappa3 + kappa4, w, length)
    s = ls / 2
    slope = _hump_y_piezo_slope(s, kappa3, kappa4, length)
    a2 = w * ls**2 / 24 - 2 * slope / ls
    a0 = -w * ls**4 / 384 + ls / 4 * slope - float(hump_y_piezo(s, kappa3, kappa4, length))
    return a0, a2


def hump_shape(x, kappa3: float, kappa4: float, w: float, length: float):
    """y(x) of the hump (Eq. 5), zero outside |x| <= L_SUS/2."""
    x = np.asarray(x, dtype=float)
    ls = hump_suspended_length(kappa3 + kappa4, w, length)
    a0, a2 = hump_coefficients(kappa3, kappa4, w, length)
    y = -w / 24 * x**4 + 0.5 * a2 * x**2 + hump_y_piezo(x, kappa3, kappa4, length) + a0
    return np.where(np.abs(x) <= ls / 2, y, 0.0)


def hump_slope(x, kappa3: float, kappa4: float, w: float, length: float):
    """y'(x) of the hump, zero outside |x| <= L_SUS/2."""
    x = np.asarray(x, dtype=float)
    ls = hump_suspended_length(kappa3 + kappa4, w, length)
    _, a2 = hump_coefficients(kappa3, kappa4, w, length)
    ax = np.abs(x)
    piezo = np.where(ax <= length / 2, -kappa3 * ax, kappa4 * ax - 0.5 * (kappa3 + kappa4) * length)
    yp = -w / 6 * x**3 + a2 * x + np.sign(x) * piezo
    return np.where(ax <= ls / 2, yp, 0.0)


def hump_centre_height(kappa_sum: float, w: float, length: float) -> float:
    """y(0) = -(1/384) w L_SUS^4 + (1/8) gamma S L (L_SUS - L) (paper Eq. 11).

    Equivalently (w L_SUS^3/384)(3 L_SUS - 4 L) below the 3L cap (erratum 4). Negative
    values mean the hump assumption fails (no hump).
    """
    ls = hump_suspended_length(kappa_sum, w, length)
    return -w * ls**4 / 384 + kappa_sum * length * (ls - length) / 8


def hump_threshold_curvature(w: float, length: float) -> float:
    """Smallest gamma (|V3|+|V4|) with a hump: 16 w L^2 / 81 (erratum 4; paper: "~30 V")."""
    return 16.0 * w * length**2 / 81.0


# ----------------------------------------------------------------------------------
# Contact-force asymmetry, the "seesaw" (Sec. IV-B, Eqs. 23-35)
# ----------------------------------------------------------------------------------


def end_lifted_length(kappa1: float, w: float, length: float, mass_ratio: float = 0.0) -> float:
    """Lifted length of an end actuator, capped at ``length``.

    Without an end mass, Eq. 2; with an end mass m (``mass_ratio`` = m/q, m), the moment
    balance q g L^2/2 + m g L = EI kappa gives L = -m/q + sqrt((m/q)^2 + 2 kappa / w)
    (erratum 8: the paper uses this without stating it).
    """
    if kappa1 <= 0:
        return 0.0
    if w <= 0:
        return float(length)
    ls = -mass_ratio + math.sqrt(mass_ratio**2 + 2.0 * kappa1 / w)
    return min(ls, float(length))


def asymmetry_force(
    lifted_length: float, hump_length: float, weight_per_length: float, end_weight: float = 0.0
) -> float:
    """F_Asymm = (q g L_left^2 + 2 m g L_left) / L_mid (paper Eqs. 31 and 34)."""
    if hump_length <= 0:
        return math.nan
    return (weight_per_length * lifted_length**2 + 2 * end_weight * lifted_length) / hump_length


def asymmetry_ratio_paper(
    lifted_length: float, hump_length: float, length: float, mass_ratio: float = 0.0
) -> float:
    """F_Asymm / (F_g4C + actuator #5 [+ its end mass]): the paper's Eqs. 32 and 35.

    2(L_left^2 + 2 mu L_left) / (L_mid^2 + 2 L L_mid + 2 mu L_mid - L_left^2 - 2 mu L_left),
    mu = m/q. The paper calls the denominator F_g,R, but it is not the whole right half
    (erratum 5, :func:`asymmetry_ratio_right_half`).
    """
    a, m, mu = lifted_length, hump_length, mass_ratio
    return 2 * (a**2 + 2 * mu * a) / (m**2 + 2 * length * m + 2 * mu * m - a**2 - 2 * mu * a)


def asymmetry_ratio_right_half(
    lifted_length: float, hump_length: float, length: float, mass_ratio: float = 0.0
) -> float:
    """F_Asymm / (total contact force on the right half) for the five-actuator robot.

    2(L_left^2 + 2 mu L_left) / (5 L L_mid - L_left^2 - 2 mu L_left + 2 mu L_mid)
    (erratum 5; re-derived from the same torque balance). Equals the paper's form
    when L_mid = 3L.
    """
    a, m, mu = lifted_length, hump_length, mass_ratio
    return 2 * (a**2 + 2 * mu * a) / (5 * length * m - a**2 - 2 * mu * a + 2 * mu * m)


def asymmetry_ratio_from_curvatures(kappa1: float, kappa_sum: float, w: float, length: float):
    """Eq. 33: Eq. 32 with L_left and L_mid substituted (erratum 6 corrected).

    2 kappa1 / (cbrt(18 w (kappa_S L)^2) + L cbrt(12 kappa_S L w^2) - kappa1) with
    kappa_S = gamma(|V3|+|V4|); the paper writes V2+V3 and sqrt(2 w kappa1) L.
    Valid while L_left <= L and L <= L_mid <= 3L.
    """
    return (
        2
        * kappa1
        / (
            math.cbrt(18 * w * (kappa_sum * length) ** 2)
            + length * math.cbrt(12 * kappa_sum * length * w**2)
            - kappa1
        )
    )


def asymmetry_ratio_from_curvatures_printed(
    kappa1: float, kappa_v2_v3: float, w: float, length: float
) -> float:
    """The voltage-substituted ratio exactly as printed (for the errata table only)."""
    return (
        2
        * kappa1
        / (
            math.cbrt(18 * w * (kappa_v2_v3 * length) ** 2)
            + math.sqrt(2 * w * kappa1) * length
            - kappa1
        )
    )


# ----------------------------------------------------------------------------------
# Lateral contraction per cycle (Sec. III-B-6, Eqs. 14-17)
# ----------------------------------------------------------------------------------


def hump_contraction_integral(kappa3: float, kappa4: float, w: float, length: float) -> float:
    """L_x,contract ~ int_0^{L_SUS/2} y'^2 dx of the closed-form hump (Eq. 15), by quadrature."""
    from scipy.integrate import quad

    ls = hump_suspended_length(kappa3 + kappa4, w, length)
    if ls <= 0:
        return 0.0
    points = [length / 2] if ls / 2 > length / 2 else None
    value, _ = quad(
        lambda x: float(hump_slope(x, kappa3, kappa4, w, length)) ** 2,
        0.0,
        ls / 2,
        points=points,
        epsabs=0.0,
        epsrel=1e-12,
        limit=200,
    )
    return value


def hump_contraction(kappa_sum: float, w: float, length: float) -> float:
    """Closed-form contraction per cycle, Eq. 16 with erratum 7 corrected, or Eq. 17.

    For 4L/3 <= L_SUS < 3L: (cbrt(18)/96) S L^3 cbrt(w S^2 L^2) + (33 cbrt(12)/1120)
    S^2 L^2 cbrt(S L / w) - S^2 L^3 / 12 - w S L^5 / 1920 with S = gamma(|V3|+|V4|) (the
    paper prints 1 for the first coefficient). At the 3L cap, Eq. 17:
    S^2 L^3/18 - S w L^5/12 + 81 w^2 L^7/2240. Zero without a hump.
    """
    s, L = kappa_sum, length
    if s <= 0 or s < hump_threshold_curvature(w, L):
        return 0.0
    if w <= 0 or math.cbrt(12 * s * L / w) >= 3 * L:
        return s**2 * L**3 / 18 - s * w * L**5 / 12 + 81 * w**2 * L**7 / 2240
    return (
        math.cbrt(18) / 96 * s * L**3 * math.cbrt(w * s**2 * L**2)
        + 33 * math.cbrt(12) / 1120 * s**2 * L**2 * math.cbrt(s * L / w)
        - s**2 * L**3 / 12
        - w * s * L**5 / 1920
    )


def hump_contraction_printed(kappa_sum: float, w: float, length: float) -> float:
    """Eq. 16 exactly as printed (first coefficient 1), for the errata table only."""
    s, L = kappa_sum, length
    return (
        s * L**3 * math.cbrt(w * s**2 * L**2)
        + 33 * math.cbrt(12) / 1120 * s**2 * L**2 * math.cbrt(s * L / w)
        - s**2 * L**3 / 12
        - w * s * L**5 / 1920
    )


def contraction_large_voltage(kappa_sum: float, length: float) -> float:
    """Eq. 37: L_x = (1/18) S^2 L^3, the piezo-dominated limit used for scaling."""
    return kappa_sum**2 * length**3 / 18


# ----------------------------------------------------------------------------------
# Energy, scaling, incline (Secs. V-VI)
# ----------------------------------------------------------------------------------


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
