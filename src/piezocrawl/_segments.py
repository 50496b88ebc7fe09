"""The pieces a robot is made of: actuator types, segments, payloads, the drive, and
the per-piece table the solvers read (whole width, SI).

:class:`~piezocrawl.robot.Robot` puts them together; :func:`segment_table` lays its
segments end to end, from the left, centred on ``x = 0``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, model_validator

from .errors import ConfigError
from .laminate import Laminate
from .units import (
    PLAUSIBLE_AREA,
    PLAUSIBLE_AREAL_MASS,
    PLAUSIBLE_CAPACITANCE,
    PLAUSIBLE_CAPACITANCE_PER_AREA,
    PLAUSIBLE_FREE_STRAIN,
    PLAUSIBLE_LENGTH,
    PLAUSIBLE_MASS,
    Plausible,
    Quantity,
    to_si,
)

PLAUSIBLE_RESIDUAL_CURVATURE = Plausible(0.0, 100.0, "1/m", "a residual curvature")
"""Beyond 100 1/m (a 1 cm radius) a fabrication curl is a slip of units or sign of
the radius, not a strip: a warning, never an error."""


class ActuatorType(BaseModel):
    """A kind of actuator, e.g. the MFC types P1 and P2."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    free_strain_per_volt: Quantity("1/V", gt=0, plausible=PLAUSIBLE_FREE_STRAIN)
    curl: Literal["up", "down"]
    """Direction of curvature for a positive voltage with the active layer on top of the
    substrate: ``up`` = concave up (ends rise, MFC P2), ``down`` = concave down (MFC P1)."""
    voltage_min: Quantity("V")
    voltage_max: Quantity("V")
    capacitance: Quantity("F", gt=0, plausible=PLAUSIBLE_CAPACITANCE) | None = None
    """Capacitance of one actuator, F (energy per cycle sum C V^2). Give it, or give
    ``capacitance_per_area`` and ``active_area`` and it is their product."""
    capacitance_per_area: (
        Quantity("F/m^2", gt=0, plausible=PLAUSIBLE_CAPACITANCE_PER_AREA) | None
    ) = None
    """Capacitance per active (electroded) area, F/m^2, as the MFC datasheet gives it."""
    active_area: Quantity("m^2", gt=0, plausible=PLAUSIBLE_AREA) | None = None
    """Active (electroded) area of one actuator, m^2 (M8514: 85 mm x 14 mm)."""
    description: str = ""
    source: str = ""
    """Where the numbers come from (datasheet, measurement, paper)."""

    @model_validator(mode="before")
    @classmethod
    def _derive_capacitance(cls, data: Any) -> Any:
        # Derived before field validation so that ``capacitance`` stays the one field the
        # energy code reads; a unit error is left for the field validators to report.
        if not isinstance(data, dict) or data.get("capacitance") is not None:
            return data
        per_area, area = data.get("capacitance_per_area"), data.get("active_area")
        if per_area is None or area is None:
            return data
        try:
            c = to_si(per_area, "F/m^2") * to_si(area, "m^2")
        except ValueError:
            return data
        return {**data, "capacitance": c} if c > 0 else data

    @model_validator(mode="after")
    def _check(self) -> ActuatorType:
        if not self.voltage_min < self.voltage_max:
            raise ValueError(
                f"voltage_min must be below voltage_max (got {self.voltage_min:g} V "
                f"and {self.voltage_max:g} V)"
            )
        if (self.capacitance_per_area is None) != (self.active_area is None):
            raise ValueError(
                "capacitance_per_area and active_area: give both (capacitance = their "
                "product) or neither"
            )
        if self.capacitance_per_area is not None:
            derived = self.capacitance_per_area * self.active_area
            if not math.isclose(self.capacitance, derived, rel_tol=1e-9):
                raise ValueError(
                    f"capacitance: {self.capacitance:g} F disagrees with "
                    f"capacitance_per_area x active_area = {derived:g} F; give one or the other"
                )
        return self

    @property
    def curl_sign(self) -> float:
        return 1.0 if self.curl == "up" else -1.0


class Segment(BaseModel):
    """One piece of the strip: an actuator (with a type) or a passive segment.

    ``length`` is the overall length. A real actuator is piezoelectric over only part
    of it (MFC M8514: ~85 %): ``inactive_left`` and ``inactive_right`` are the lengths
    at its two ends that carry no piezo curvature. They have the laminate
    ``inactive_laminate`` (default: the segment's own, i.e. the same stiffness) and the
    added areal mass ``inactive_package_mass_per_area`` (default: the segment's
    ``package_mass_per_area``). ``package_mass_per_area`` is mass per strip area that
    the laminate's layers do not describe (an MFC's electrodes, Kapton and epoxy),
    added to the laminate's own; it adds no stiffness.

    ``residual_curvature`` (1/m, positive = concave up like a positive P2 voltage) is
    the curvature the unpowered segment has off the ground, e.g. from the bonding
    cure: it is added to the natural curvature kappa0 of every piece of the segment,
    inactive margins included (the cure curls the whole bonded laminate; a segment
    whose margins curl otherwise is two segments).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    kind: Literal["actuator", "passive"] = "actuator"
    length: Quantity("m", gt=0, plausible=PLAUSIBLE_LENGTH)
    laminate: str
    type: str | None = None
    label: str | None = None
    package_mass_per_area: Quantity("kg/m^2", ge=0, plausible=PLAUSIBLE_AREAL_MASS) = 0.0
    inactive_left: Quantity("m", ge=0, plausible=PLAUSIBLE_LENGTH) = 0.0
    inactive_right: Quantity("m", ge=0, plausible=PLAUSIBLE_LENGTH) = 0.0
    inactive_laminate: str | None = None
    inactive_package_mass_per_area: (
        Quantity("kg/m^2", ge=0, plausible=PLAUSIBLE_AREAL_MASS) | None
    ) = None
    residual_curvature: Quantity("1/m", plausible=PLAUSIBLE_RESIDUAL_CURVATURE) = 0.0

    @property
    def active_length(self) -> float:
        """Length carrying piezo curvature, m (0 for a passive segment)."""
        if self.kind != "actuator":
            return 0.0
        return self.length - self.inactive_left - self.inactive_right

    @property
    def has_margins(self) -> bool:
        return self.inactive_left > 0 or self.inactive_right > 0


class Payload(BaseModel):
    """A point mass fixed to the strip at ``position`` (m from the robot centre)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    position: Quantity("m")
    mass: Quantity("kg", ge=0, plausible=PLAUSIBLE_MASS)
    label: str = ""


class Drive(BaseModel):
    """Voltages the robot is driven with when an actuator is switched on."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    on_voltages: list[Quantity("V")]
    step_time: Quantity("s", gt=0) = 5.0


@dataclass(frozen=True)
class SegmentTable:
    """Per-piece arrays used by the solvers (whole width, SI).

    A piece is a stretch of uniform section: a segment, or, for an actuator with
    inactive margins, its left margin, its active part and its right margin (pieces
    of zero length are left out). Without margins pieces and segments coincide.
    """

    edges: np.ndarray
    """Piece boundaries, m from the centre (n_pieces + 1 values)."""
    EI: np.ndarray
    """Flexural rigidity of the whole width, N m^2."""
    mass_per_length: np.ndarray
    """Mass per unit length of the whole width, kg/m (laminate plus package mass)."""
    curvature_per_volt: np.ndarray
    """Signed natural curvature per physical volt, 1/(m V) (0 for passive pieces and
    inactive margins)."""
    actuator_segments: np.ndarray
    """Piece index of each actuator's active part (where its voltage acts), in actuator
    order."""
    piece_segment: np.ndarray
    """Segment index of every piece."""
    segment_edges: np.ndarray
    """Segment boundaries, m from the centre (n_segments + 1 values, overall lengths)."""
    residual_curvature: np.ndarray | None = None
    """Natural curvature of every piece at zero voltage, 1/m (its segment's
    ``residual_curvature``); None when every segment has none, so that a perfect strip's
    curvatures are the products of voltages alone, bit for bit (signs of zeros
    included)."""

    @cached_property
    def piece_spans(self) -> tuple[tuple[float, float, float], ...]:
        """(mass per length, left edge, right edge) of every piece as plain floats: the
        hot loops over pieces (weights, contact forces) cost more in numpy scalars
        than in their arithmetic."""
        edges = self.edges.tolist()
        return tuple(zip(self.mass_per_length.tolist(), edges[:-1], edges[1:], strict=True))

    @property
    def piece_masses(self) -> np.ndarray:
        """Mass of every piece, kg: mass per length times length (the one place the
        strip's mass is integrated; :attr:`Robot.strip_mass` sums it)."""
        return self.mass_per_length * np.diff(self.edges)

    def sum_by_segment(self, per_piece) -> np.ndarray:
        """Sum a per-piece quantity (a mass, a force) over the pieces of each segment."""
        return np.bincount(
            self.piece_segment,
            weights=np.asarray(per_piece, dtype=float),
            minlength=len(self.segment_edges) - 1,
        )


def segment_table(
    segments: Sequence[Segment],
    laminates: Mapping[str, Laminate],
    actuator_types: Mapping[str, ActuatorType],
    width: float,
) -> SegmentTable:
    """The per-piece table of ``segments`` laid end to end on a strip ``width`` wide."""
    lengths = np.array([seg.length for seg in segments])
    seg_edges = np.concatenate([[0.0], np.cumsum(lengths)]) - lengths.sum() / 2
    edges, ei, mass, gam, owner, active = [seg_edges[0]], [], [], [], [], []

    def add(end: float, lam: Laminate, package: float, gamma: float, i: int) -> None:
        props = lam.properties
        edges.append(end)
        ei.append(props.EI_per_width * width)
        mass.append((props.mass_per_area + package) * width)
        gam.append(gamma)
        owner.append(i)

    for i, seg in enumerate(segments):
        lam = laminates[seg.laminate]
        a, b = seg_edges[i], seg_edges[i + 1]
        if seg.kind != "actuator":
            add(b, lam, seg.package_mass_per_area, 0.0, i)
            continue
        at = actuator_types[seg.type]
        gamma = at.curl_sign * lam.curvature_per_volt(at.free_strain_per_volt)
        margin_lam = laminates[seg.inactive_laminate or seg.laminate]
        margin_package = seg.inactive_package_mass_per_area
        if margin_package is None:
            margin_package = seg.package_mass_per_area
        # boundaries placed inside [a, b] so that segment edges stay exact
        if seg.inactive_left > 0:
            add(a + seg.inactive_left, margin_lam, margin_package, 0.0, i)
        active.append(len(ei))
        add(
            b - seg.inactive_right if seg.inactive_right > 0 else b,
            lam,
            seg.package_mass_per_area,
            gamma,
            i,
        )
        if seg.inactive_right > 0:
            add(b, margin_lam, margin_package, 0.0, i)
    residual = [segments[i].residual_curvature for i in owner]
    return SegmentTable(
        edges=np.array(edges),
        EI=np.array(ei),
        mass_per_length=np.array(mass),
        curvature_per_volt=np.array(gam),
        actuator_segments=np.array(active, dtype=int),
        piece_segment=np.array(owner, dtype=int),
        segment_edges=seg_edges,
        residual_curvature=np.array(residual) if any(residual) else None,
    )


def check_segment(
    seg: Segment,
    where: str,
    laminates: Mapping[str, Laminate],
    actuator_types: Mapping[str, ActuatorType],
) -> None:
    """Raise ValueError (starting with ``where``, the segment's field path) if ``seg``
    names a laminate or type that is not defined, or its margins cannot be."""
    names_l = ", ".join(sorted(laminates)) or "none"
    names_t = ", ".join(sorted(actuator_types)) or "none"
    if seg.laminate not in laminates:
        raise ValueError(
            f"{where}.laminate: unknown laminate {seg.laminate!r} (defined: {names_l})"
        )
    if seg.kind == "actuator":
        if seg.type is None:
            raise ValueError(f"{where}.type: required for an actuator (defined types: {names_t})")
        if seg.type not in actuator_types:
            raise ValueError(
                f"{where}.type: unknown actuator type {seg.type!r} (defined: {names_t})"
            )
        if laminates[seg.laminate].active_index is None:
            raise ValueError(
                f"{where}.laminate: laminate {seg.laminate!r} has no active layer, "
                "so it cannot form an actuator"
            )
    elif seg.type is not None:
        raise ValueError(f"{where}.type: a passive segment has no actuator type")
    margin_fields = (seg.inactive_laminate, seg.inactive_package_mass_per_area)
    if seg.kind == "passive" and (seg.has_margins or margin_fields != (None, None)):
        raise ValueError(
            f"{where}.inactive_left/inactive_right/inactive_laminate/"
            "inactive_package_mass_per_area: only an actuator has inactive margins "
            "(a passive segment is inactive throughout; give it package_mass_per_area)"
        )
    if seg.inactive_left + seg.inactive_right >= seg.length:
        raise ValueError(
            f"{where}.inactive_left + inactive_right: out of range: allowed < the "
            f"segment's length {seg.length:g} m (some of it must be active), got "
            f"{seg.inactive_left:g} m + {seg.inactive_right:g} m"
        )
    if seg.inactive_laminate is not None and seg.inactive_laminate not in laminates:
        raise ValueError(
            f"{where}.inactive_laminate: unknown laminate {seg.inactive_laminate!r} "
            f"(defined: {names_l})"
        )


def pick_segments(choices: Sequence, available: Sequence[Segment]) -> list:
    """:meth:`Robot.with_segments`'s ``segments``: each an index into ``available``
    (an integer, not a bool), a :class:`Segment` or a dict of a segment's fields."""
    chosen = []
    for k, seg in enumerate(choices):
        if isinstance(seg, Segment | Mapping):
            chosen.append(seg)
        elif (
            isinstance(seg, int | np.integer)
            and not isinstance(seg, bool | np.bool_)
            and 0 <= seg < len(available)
        ):
            chosen.append(available[int(seg)])
        else:
            raise ConfigError(
                f"segments[{k}]: allowed a Segment, a dict or an index 0 .. "
                f"{len(available) - 1}, got {seg!r}"
            )
    return chosen


def residual_curvatures(values, segments: Sequence[Segment]) -> list[float]:
    """:meth:`Robot.with_residual_curvature`'s ``curvatures`` checked: one finite number
    (1/m, or a string with a unit) per segment, else :class:`ConfigError` naming the
    entry and what is allowed."""
    if isinstance(values, str | bytes) or not isinstance(values, Sequence | np.ndarray):
        raise ConfigError(
            f"residual_curvature: expected {len(segments)} numbers in 1/m (one per "
            f"segment), got {values!r}"
        )
    if len(values) != len(segments):
        raise ConfigError(
            f"residual_curvature: expected {len(segments)} values (one per segment, "
            f"left to right), got {len(values)}"
        )
    out = []
    for k, value in enumerate(values):
        where = f"residual_curvature[{k}]"
        if isinstance(value, bool | np.bool_):
            raise ConfigError(f"{where}: expected a number in 1/m, got {value!r}")
        if isinstance(value, np.integer | np.floating):
            value = float(value)
        try:
            k_si = to_si(value, "1/m")
        except ValueError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        if not math.isfinite(k_si):
            raise ConfigError(f"{where}: must be a finite number in 1/m, got {k_si!r}")
        out.append(k_si)
    return out


def implausible_curvatures(values: Sequence[float]) -> list[str]:
    """``residual_curvature[k]: ...`` for every value outside
    :data:`PLAUSIBLE_RESIDUAL_CURVATURE`."""
    out = []
    for k, value in enumerate(values):
        text = PLAUSIBLE_RESIDUAL_CURVATURE.message(value, False)
        if text:
            out.append(f"residual_curvature[{k}]: {text}")
    return out
