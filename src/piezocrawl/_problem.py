"""One solve's inputs, checked and converted: the piece table, clamps, masses, tolerances.

Private module behind :func:`piezocrawl.solve`: bad input raises
:class:`~piezocrawl.errors.ConfigError` naming the field and its allowed range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._beam import PieceTable
from ._tolerances import Tolerances
from .equilibrium import ClampSpec, strip_mass
from .errors import ConfigError
from .robot import Payload, Robot


def clamp_flags(clamp: ClampSpec) -> tuple[bool, bool]:
    """(left clamped, right clamped) of a ``clamp`` argument."""
    if clamp is None:
        return False, False
    if clamp not in ("left", "right", "both"):
        raise ConfigError(f"clamp: allowed None, 'left', 'right' or 'both', got {clamp!r}")
    return clamp in ("left", "both"), clamp in ("right", "both")


def point_masses(robot: Robot, masses) -> list[tuple[float, float]]:
    """The robot's payloads and the extra ``masses``, checked against the strip's ends.

    The ends are the segment table's edges (what the solver uses), compared with a
    tolerance of 1e-9 of the length: summed segment lengths and the table's centred
    edges differ in the last bits (a 9-actuator strip: 0.44999999999999996 vs
    0.4499999999999999). A mass within the tolerance of an end is put on that end.
    """
    edges = robot.table.edges
    lo, hi = float(edges[0]), float(edges[-1])
    tol = 1e-9 * (hi - lo)

    def on_strip(pos: float) -> float:
        if abs(pos - lo) <= tol:
            return lo
        if abs(pos - hi) <= tol:
            return hi
        return pos

    out = [(on_strip(p.position), p.mass) for p in robot.payloads]
    for k, m in enumerate(masses):
        if isinstance(m, Payload):
            pos, kg = m.position, m.mass
        else:
            try:
                pos, kg = (float(v) for v in m)
            except (TypeError, ValueError):
                raise ConfigError(
                    f"masses[{k}]: expected (position_m, mass_kg), got {m!r}"
                ) from None
        if not (math.isfinite(pos) and lo - tol <= pos <= hi + tol):
            raise ConfigError(
                f"masses[{k}].position: out of range: allowed {lo:.6g} m .. "
                f"{hi:.6g} m (from the centre), got {pos:.6g} m"
            )
        if not (math.isfinite(kg) and kg >= 0):
            raise ConfigError(f"masses[{k}].mass: out of range: allowed >= 0 kg, got {kg} kg")
        out.append((on_strip(pos), kg))
    return out


@dataclass(slots=True)
class Problem:
    """One solve's inputs, checked and in SI units, with its tolerances."""

    tab: PieceTable
    clamp_left: bool
    clamp_right: bool
    point_masses: list
    """(position, mass) at the boundaries where the beam carries them."""
    total_mass: float
    tol: Tolerances
    common: dict
    """The :class:`Equilibrium` fields every result of this solve shares."""


def checked_gravity(robot: Robot, g) -> float:
    """``g`` in m/s^2, the robot's own gravity when None."""
    if g is None:
        return float(robot.gravity)
    if not (isinstance(g, int | float) and math.isfinite(g) and 0 <= g <= 100):
        raise ConfigError(
            f"g: out of range: allowed 0 .. 100 m/s^2 (gravitational acceleration, "
            f"not a factor; Earth 9.8), got {g!r}"
        )
    return float(g)


def setup(robot, voltages, model_voltages, masses, clamp, g, allow_out_of_rating) -> Problem:
    """Validate the inputs and build the piece table and the tolerances."""
    g = checked_gravity(robot, g)
    kappa = robot.natural_curvature(
        voltages, model_voltages=model_voltages, allow_out_of_rating=allow_out_of_rating
    )
    if model_voltages is not None:
        v_phys = robot.model_to_physical(model_voltages)
    else:
        v_phys = np.asarray(voltages, dtype=float)
    v_model = robot.physical_to_model(v_phys) if robot.n_actuators else np.zeros(0)
    cl, cr = clamp_flags(clamp)
    pm = point_masses(robot, masses)
    t = robot.table
    tab = PieceTable.build(t.edges, t.EI, kappa, t.mass_per_length, pm, g)
    # report every mass where the beam carries it (build merges those a hair apart)
    pm = [(tab.x[int(np.argmin([abs(p - e) for e in tab.x]))], m) for p, m in pm]
    total_mass = strip_mass(t) + sum(m for _, m in pm)
    common = dict(
        robot=robot,
        voltages=v_phys,
        model_voltages=v_model,
        g=g,
        clamp=clamp,
        payloads=tuple(pm),
    )
    tol = Tolerances.for_table(tab, g * total_mass)
    return Problem(tab, cl, cr, pm, total_mass, tol, common)
