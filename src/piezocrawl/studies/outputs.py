"""The outputs a study can ask for, and how one chunk of configurations is evaluated.

Every output has a name (its column, or the stem of its columns), what it needs
(``equilibrium``: the state's solve; ``coulomb`` / ``ideal``: a gait run;
``sensitivity``: :func:`piezocrawl.sensitivity.sensitivity`) and its meaning; see
:data:`OUTPUTS` (and docs/studies.md). A row whose configuration is rejected or
whose solve fails keeps its inputs, NaN outputs, ``success`` False, its ``status``
and ``message``: it is never dropped.

Status codes: the solver's :class:`~piezocrawl.equilibrium.SolveStatus` (0 certified,
1-3 not certified, 4 rest without gravity) and the study's own (:data:`INVALID`,
:data:`GAIT_FAILED`, :data:`SENSITIVITY_FAILED`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from .._readout import Readout
from ..errors import PiezocrawlError

INVALID = 10
"""The configuration was rejected (a value out of its range, a voltage out of rating);
the message names the field."""
GAIT_FAILED = 11
"""The equilibrium was fine but the gait raised (the message says why)."""
SENSITIVITY_FAILED = 12
"""The anchoring margin could not be computed (the message says why)."""


@dataclass(frozen=True)
class Output:
    needs: str
    columns: str
    """``one``; ``actuators`` (one column per actuator, ``name[1]``...); ``ends``
    (``name[left]``, ``name[right]``)."""
    doc: str
    dtype: str = "float"


OUTPUTS = {
    "n_contacts": Output("equilibrium", "one", "ground contacts (touch points, flats, tips)",
                         "int"),
    "topology": Output("equilibrium", "one", "contact kinds and the segments they lie in, "
                       "left to right, e.g. 'tip#1 flat#2-#3 point#5'", "str"),
    "actuator_force_N": Output("equilibrium", "actuators", "ground force on each actuator, N"),
    "half_force_N": Output("equilibrium", "ends", "ground force on each half, N"),
    "asymmetry": Output("equilibrium", "one", "(left - right) / right half force: the "
                        "paper's F_Asymm / F_g,R from the exact forces"),
    "asymmetry_force_N": Output("equilibrium", "one", "left minus right half force, N"),
    "max_height_m": Output("equilibrium", "one", "highest point of the strip, m"),
    "end_clearance_m": Output("equilibrium", "ends", "height of each end above the ground, m"),
    "outer_contacts_m": Output("equilibrium", "ends", "start of the leftmost and end of the "
                               "rightmost contact, m from the centre"),
    "per_cycle_m": Output("coulomb", "one", "steady motion per gait cycle, Coulomb "
                          "stick-slip (mu, incline), m (NaN if it slides down)"),
    "per_cycle_ideal_m": Output("ideal", "one", "motion per gait cycle, the paper's ideal "
                                "anchoring, m"),
    "energy_per_cycle_J": Output("coulomb", "one", "electrical energy per gait cycle, J"),
    "slides_down": Output("coulomb", "one", "the Coulomb gait slides down the incline",
                          "bool"),
    "anchoring_margin_curvature_per_m": Output(
        "sensitivity", "one", "smallest residual-curvature change of one segment that "
        "reverses which end carries more, 1/m (inf: none within the reach searched)"),
    "anchoring_margin_step_m": Output(
        "sensitivity", "one", "smallest ground step at the centre that reverses which end "
        "carries more, m (inf: none within the reach; NaN where no step applies)"),
}
"""Every output, by name."""
NEEDS_ORDER = ("equilibrium", "coulomb", "ideal", "sensitivity")


def check_outputs(outputs) -> tuple[str, ...]:
    from ..errors import ConfigError

    if not isinstance(outputs, list) or not outputs:
        raise ConfigError(f"outputs: a non-empty list; allowed: {', '.join(OUTPUTS)}")
    unknown = [o for o in outputs if o not in OUTPUTS]
    if unknown:
        raise ConfigError(f"outputs: unknown {unknown}; allowed: {', '.join(OUTPUTS)}")
    return tuple(dict.fromkeys(outputs))


def output_columns(name: str, n_actuators: int) -> list[str]:
    kind = OUTPUTS[name].columns
    if kind == "actuators":
        return [f"{name}[{k + 1}]" for k in range(n_actuators)]
    if kind == "ends":
        return [f"{name}[left]", f"{name}[right]"]
    return [name]


def blank_value(dtype: str):
    """What a column holds where a row has no value: NaN, -1, '' or False."""
    return {"float": math.nan, "int": -1, "str": "", "bool": False}[dtype]


def topology(eq) -> str:
    """Contact kinds and the segment labels their ends lie in, left to right."""
    edges = eq.robot.table.segment_edges
    labels = [s.label for s in eq.robot.segments]

    def seg(x: float) -> str:
        k = int(np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(labels) - 1))
        return labels[k]

    parts = []
    for c in eq.contacts:
        a, b = seg(c.x_start), seg(c.x_end)
        parts.append(f"{c.kind}{a}" if a == b else f"{c.kind}{a}-{b}")
    return " ".join(parts)


def equilibrium_values(eq, outputs) -> dict:
    """The equilibrium outputs of a certified ``eq``, by column."""
    out = {}
    left, right = eq.half_contact_force
    for name in outputs:
        if OUTPUTS[name].needs != "equilibrium":
            continue
        if name == "n_contacts":
            out[name] = len(eq.contacts)
        elif name == "topology":
            out[name] = topology(eq)
        elif name == "actuator_force_N":
            for k, f in enumerate(eq.actuator_contact_force):
                out[f"{name}[{k + 1}]"] = float(f)
        elif name == "half_force_N":
            out[f"{name}[left]"], out[f"{name}[right]"] = left, right
        elif name == "asymmetry":
            out[name] = (left - right) / right if right > 0 else math.nan
        elif name == "asymmetry_force_N":
            out[name] = left - right
        elif name == "max_height_m":
            out[name] = eq.max_height
        elif name == "end_clearance_m":
            out[f"{name}[left]"], out[f"{name}[right]"] = eq.end_clearance
        elif name == "outer_contacts_m":
            ends = (eq.contacts[0].x_start, eq.contacts[-1].x_end) if eq.contacts else (
                math.nan, math.nan)
            out[f"{name}[left]"], out[f"{name}[right]"] = ends
    return out


READOUT_HEIGHTS = frozenset({"max_height_m"})
"""Equilibrium outputs computed from the highest point (:mod:`piezocrawl._readout`)."""
READOUT_FORCES = frozenset({"actuator_force_N", "half_force_N", "asymmetry",
                            "asymmetry_force_N"})
"""Equilibrium outputs computed from the ground forces on stretches."""


class EquilibriumColumns:
    """The equilibrium outputs of certified results of one robot, gathered row by row
    (:meth:`add`) and written into a chunk's column arrays at once (:meth:`write`).

    Results of the rigid flat ground are read out together, compiled
    (:class:`piezocrawl._readout.Readout`: the same bits as the result's properties);
    any other (platforms, a profile, a foundation) through :func:`equilibrium_values`.
    Only the outputs asked for are computed, from the fields they need.
    """

    def __init__(self, robot, outputs):
        self.names = [o for o in outputs if OUTPUTS[o].needs == "equilibrium"]
        heights, forces = bool(READOUT_HEIGHTS & set(self.names)), bool(
            READOUT_FORCES & set(self.names))
        self.readout = Readout(robot, heights=heights, forces=forces) if (
            heights or forces or "end_clearance_m" in self.names) else None
        self.actuators = robot.actuator_indices
        self.rows, self.n_contacts, self.outer, self.topology = [], [], [], []
        self.other: list[tuple[int, dict]] = []

    def add(self, row: int, eq) -> None:
        """Gather the certified ``eq`` of table row ``row``."""
        if not self.names:
            return
        if self.readout is not None and not Readout.fits(eq):
            self.other.append((row, equilibrium_values(eq, self.names)))
            return
        self.rows.append(row)
        if self.readout is not None:
            self.readout.add(eq)
        contacts = eq.contacts
        self.n_contacts.append(len(contacts))
        if "outer_contacts_m" in self.names:
            self.outer.append((contacts[0].x_start, contacts[-1].x_end) if contacts else (
                math.nan, math.nan))
        if "topology" in self.names:
            self.topology.append(topology(eq))

    def write(self, table: dict) -> None:
        """Put the gathered rows' outputs into ``table``'s columns (arrays, or lists for
        the text columns), at their rows."""
        rows = np.asarray(self.rows, dtype=np.int64)
        got = self.readout.finish() if self.readout is not None else {}
        half = got.get("half_force")
        for name in self.names:
            if name == "n_contacts":
                table[name][rows] = self.n_contacts
            elif name == "topology":
                for i, text in zip(rows.tolist(), self.topology, strict=True):
                    table[name][i] = text
            elif name == "actuator_force_N":
                for k, j in enumerate(self.actuators):
                    table[f"{name}[{k + 1}]"][rows] = got["segment_force"][:, j]
            elif name == "half_force_N":
                table[f"{name}[left]"][rows], table[f"{name}[right]"][rows] = half.T
            elif name == "asymmetry":
                left, right = half.T
                with np.errstate(all="ignore"):  # as (left - right) / right if right > 0
                    table[name][rows] = np.where(right > 0, (left - right) / right, math.nan)
            elif name == "asymmetry_force_N":
                table[name][rows] = half[:, 0] - half[:, 1]
            elif name == "max_height_m":
                table[name][rows] = got["max_height"]
            elif name == "end_clearance_m":
                ends = got["end_clearance"]
                table[f"{name}[left]"][rows], table[f"{name}[right]"][rows] = ends.T
            elif name == "outer_contacts_m":
                ends = np.array(self.outer, dtype=float).reshape(len(rows), 2)
                table[f"{name}[left]"][rows], table[f"{name}[right]"][rows] = ends.T
        for i, values in self.other:
            for c, v in values.items():
                table[c][i] = v


def gait_values(case, outputs, mode: str) -> dict:
    """The outputs of one gait run (``mode`` coulomb or ideal) of ``case``."""
    from ..gait import simulate_gait

    if case.gait is None:
        raise PiezocrawlError("no gait: the robot has no [drive] on_voltages and no gait file")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_gait(
            case.robot, case.gait, cycles=case.cycles, mode=mode, mu=case.mu,
            mu_static=case.mu_static, incline_deg=case.incline_deg, masses=case.masses,
            ground=case.ground, allow_out_of_rating=True,
        )
    steady = math.nan if res.slides_down else res.steady_per_cycle
    if mode == "ideal":
        return {"per_cycle_ideal_m": steady}
    values = {"per_cycle_m": steady, "slides_down": bool(res.slides_down),
              "energy_per_cycle_J": math.nan if res.energy_per_cycle is None
              else res.energy_per_cycle}
    return {k: v for k, v in values.items() if k in outputs}


def margin_values(case, outputs) -> dict:
    """The anchoring margins of ``case``'s state (:mod:`piezocrawl.sensitivity`)."""
    from ..sensitivity import sensitivity

    res = sensitivity(case.robot, case.voltages, masses=case.masses, g=case.g,
                      ground=case.ground, allow_out_of_rating=case.allow_out_of_rating)
    curv, step = [], []
    for p, m in zip(res.perturbations, res.margins, strict=True):
        value = math.inf if m.kind == "none" else abs(m.value)
        if p.name.startswith("residual_curvature"):
            curv.append(value)
        elif p.name.startswith("ground_step"):
            step.append(value)
    values = {"anchoring_margin_curvature_per_m": min(curv, default=math.nan),
              "anchoring_margin_step_m": min(step, default=math.nan)}
    return {k: v for k, v in values.items() if k in outputs}
