"""The contact-force asymmetry, the "seesaw" (paper Sec. IV-B, Eqs. 23-35).

Conventions as in :mod:`piezocrawl.closed_forms`.
"""

from __future__ import annotations

import math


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
