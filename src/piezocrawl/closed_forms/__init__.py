"""The paper's closed forms, one function each, with the errata corrected (docs/model.md).

Conventions: ``w = q g / EI`` is the load per stiffness (1/m^3; per unit width
or for the whole width, it is the same number); ``kappa = gamma V`` is a
natural curvature (1/m, magnitude). Lengths in m, forces in N (or N per unit
width when the weights passed in are per width). Each function cites the
paper's equation it implements, numbered as the shipped .tex numbers them (equations
in order of appearance); "erratum N" refers to the numbered errata of docs/model.md.

One module per part of the paper, every name importable from here:
:mod:`~piezocrawl.closed_forms.clamped` (one actuator, clamped on the ground or in
air), :mod:`~piezocrawl.closed_forms.hump` (the three-actuator hump and its
contraction), :mod:`~piezocrawl.closed_forms.seesaw` (the contact-force asymmetry),
:mod:`~piezocrawl.closed_forms.cycle` (energy, scaling, incline);
:class:`UniformParameters` reads what they need from a robot.

>>> round(clamped_suspended_length(kappa=2.3294e-3 * 300, w=34.446) * 1e3, 1)
201.4
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .clamped import (
    ClampedContactForce,
    TrialDerivatives,
    clamped_contact_force,
    clamped_shape,
    clamped_shape_from_ground,
    clamped_shape_without_ground,
    clamped_suspended_length,
    clamped_tip_height,
    clamped_trial_derivatives,
    clamped_trial_shape,
    free_cantilever_curvature_for_tip,
    free_cantilever_shape,
    free_cantilever_tip_height,
)
from .cycle import (
    energy_per_cycle,
    incline_limit_deg,
    scaled_motion,
)
from .hump import (
    contraction_large_voltage,
    hump_centre_height,
    hump_coefficients,
    hump_contraction,
    hump_contraction_integral,
    hump_contraction_printed,
    hump_shape,
    hump_slope,
    hump_suspended_length,
    hump_threshold_curvature,
    hump_y_piezo,
)
from .seesaw import (
    asymmetry_force,
    asymmetry_ratio_from_curvatures,
    asymmetry_ratio_from_curvatures_printed,
    asymmetry_ratio_paper,
    asymmetry_ratio_right_half,
    end_lifted_length,
)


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


__all__ = [
    "ClampedContactForce",
    "TrialDerivatives",
    "UniformParameters",
    "asymmetry_force",
    "asymmetry_ratio_from_curvatures",
    "asymmetry_ratio_from_curvatures_printed",
    "asymmetry_ratio_paper",
    "asymmetry_ratio_right_half",
    "clamped_contact_force",
    "clamped_shape",
    "clamped_shape_from_ground",
    "clamped_shape_without_ground",
    "clamped_suspended_length",
    "clamped_tip_height",
    "clamped_trial_derivatives",
    "clamped_trial_shape",
    "contraction_large_voltage",
    "end_lifted_length",
    "energy_per_cycle",
    "free_cantilever_curvature_for_tip",
    "free_cantilever_shape",
    "free_cantilever_tip_height",
    "hump_centre_height",
    "hump_coefficients",
    "hump_contraction",
    "hump_contraction_integral",
    "hump_contraction_printed",
    "hump_shape",
    "hump_slope",
    "hump_suspended_length",
    "hump_threshold_curvature",
    "hump_y_piezo",
    "incline_limit_deg",
    "scaled_motion",
]
