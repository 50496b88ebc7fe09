"""Contact-force asymmetry between the two ends: the exact solver beside the seesaw formula.

The paper's "seesaw" (Sec. IV-B) predicts that raising one end actuator moves
ground force to that end: F_Asymm = (q g L_left^2 + 2 m g L_left) / L_mid. The
exact solver gives the whole distribution; :func:`contact_asymmetry` reports
both so the difference is visible.

>>> from piezocrawl import load_robot
>>> a = contact_asymmetry(load_robot("paper"), [300, 50, 120, 50, 0],
...                       masses=[(-0.25, 0.005), (0.25, 0.005)])
>>> round(a.formula_ratio_paper * 100)
68
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import closed_forms as cf
from .equilibrium import Equilibrium
from .robot import Robot
from .solver import solve


@dataclass(frozen=True)
class Asymmetry:
    equilibrium: Equilibrium
    raised_end: str | None
    """'left' or 'right' (the end whose end actuator curls up), None if neither or both."""
    left_half: float
    right_half: float
    """Exact ground force on each half, N."""
    per_actuator: np.ndarray
    """Exact ground force on each actuator (the paper's five scales), N."""
    formula_force: float | None
    """The seesaw F_Asymm (paper Eqs. 31/34), N; None where the formula does not apply."""
    formula_ratio_paper: float | None
    """F_Asymm / (F_g4C + actuator #5 [+ mass]): the paper's printed ratio (Eqs. 32/35)."""
    formula_ratio_right_half: float | None
    """F_Asymm / (whole far half): the corrected ratio (erratum 5)."""

    @property
    def exact_force(self) -> float:
        """Ground force on the raised half minus the other half, N (the exact F_Asymm)."""
        if self.raised_end == "right":
            return self.right_half - self.left_half
        return self.left_half - self.right_half

    @property
    def exact_force_left(self) -> float:
        """Left half minus right half, N (the paper's sign convention, left end raised)."""
        return self.left_half - self.right_half

    @property
    def exact_ratio_left(self) -> float:
        """(left - right) / right, the paper's F_Asymm / F_g,R from the exact forces."""
        return self.exact_force_left / self.right_half

    def summary(self) -> dict:
        return {
            "raised_end": self.raised_end,
            "left_half_N": self.left_half,
            "right_half_N": self.right_half,
            "exact_ratio_left": self.exact_ratio_left if self.right_half > 0 else None,
            "formula_force_N": self.formula_force,
            "formula_ratio_paper": self.formula_ratio_paper,
            "formula_ratio_right_half": self.formula_ratio_right_half,
        }

    @property
    def exact_ratio(self) -> float:
        """Exact F_Asymm divided by the force on the far half."""
        far = self.left_half if self.raised_end == "right" else self.right_half
        return self.exact_force / far


def contact_asymmetry(
    robot: Robot,
    voltages=None,
    *,
    model_voltages=None,
    masses=(),
    end_mass: float | None = None,
    **solve_kwargs,
) -> Asymmetry:
    """Exact and seesaw-formula asymmetry for one state of a five-actuator-like robot.

    ``end_mass`` (kg) is the mass at each end used by the formula; by default it is
    taken from ``masses`` if they sit at the two ends with equal mass.
    """
    eq = solve(robot, voltages, model_voltages=model_voltages, masses=masses, **solve_kwargs)
    return asymmetry_of(eq, end_mass=end_mass)


def asymmetry_of(eq: Equilibrium, *, end_mass: float | None = None) -> Asymmetry:
    """:func:`contact_asymmetry` for an equilibrium already solved."""
    robot = eq.robot
    left, right = eq.half_contact_force
    left_up, right_up = robot.raised_ends(eq.voltages)
    raised = None
    if left_up and not right_up:
        raised = "left"
    elif right_up and not left_up:
        raised = "right"
    f_force = f_paper = f_half = None
    try:
        p = cf.UniformParameters.from_robot(robot, g=eq.g)
        applicable = robot.n_actuators == 5 and not (left_up and right_up)
    except ValueError:
        applicable = False
    if applicable and raised is None:  # neither end raised: the seesaw is level
        f_force = f_paper = f_half = 0.0
    elif applicable:
        if end_mass is None:
            lo, hi = eq.x_range
            at_ends = [(x, m) for x, m in eq.payloads if x in (lo, hi)]
            ms = {round(m, 12) for _, m in at_ends}
            end_mass = at_ends[0][1] if len(at_ends) == 2 and len(ms) == 1 else 0.0
        L = p.actuator_length
        vm = eq.model_voltages
        k_end = p.gamma * abs(vm[0] if raised == "left" else vm[-1])
        ks = p.gamma * (abs(vm[2]) + abs(vm[3] if raised == "left" else vm[1]))
        mu = end_mass / p.mass_per_length
        a = cf.end_lifted_length(k_end, p.w, L, mass_ratio=mu)
        mid = cf.hump_suspended_length(ks, p.w, L)
        if mid > 0:
            f_force = cf.asymmetry_force(a, mid, p.weight_per_length, end_mass * eq.g)
            f_paper = cf.asymmetry_ratio_paper(a, mid, L, mu)
            f_half = cf.asymmetry_ratio_right_half(a, mid, L, mu)
    return Asymmetry(eq, raised, left, right, eq.actuator_contact_force, f_force, f_paper, f_half)
