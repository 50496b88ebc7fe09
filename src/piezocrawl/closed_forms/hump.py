"""The three central actuators: the hump (paper Sec. III-B-3, Eqs. 5-11) and the
lateral contraction per cycle it makes (Sec. III-B-6, Eqs. 14-17).

Conventions as in :mod:`piezocrawl.closed_forms`.
"""

from __future__ import annotations

import math

import numpy as np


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
