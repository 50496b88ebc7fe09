"""A single actuator: clamped at one end on the ground (paper Sec. III-B-2, Eqs. 1-4;
its contact force, Sec. IV-A, Eqs. 18-22) and clamped in air (Appendix C, Fig. 23).

Conventions as in :mod:`piezocrawl.closed_forms`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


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
