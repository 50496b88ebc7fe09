"""Robot description: segments (actuators and passive strips), payloads, voltages.

A robot is an ordered list of segments laid end to end from left to right,
with ``x`` measured along the strip from its centre. Each actuator segment has
a type (free strain per volt ``alpha``, the direction it curls for positive
voltage, its rated voltage range) and a laminate. Voltages given to the
physics are the physical voltages applied to each actuator; the paper's
P2-equivalent "model voltages" are derived from them (and accepted as an
explicit alternative).

An actuator segment may also carry inactive margins at its ends (no piezo
curvature, their own laminate and added mass), a package mass per strip area
that adds mass but no stiffness, and laminates whose layers cover only part of
the strip's width (``width_fraction``); docs/model.md, section 3, says how each
enters the model.

Robots are data: the built-in presets are TOML files shipped with the package
(see :mod:`piezocrawl.config`): ``paper`` (the free strain per volt the paper's
model numbers need), ``datasheet`` (the physically consistent reading) and
``paper-packaged`` (``paper`` with the MFC's inactive margins and package mass).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from .errors import ConfigError, VoltageRatingError
from .laminate import Laminate
from .units import (
    PLAUSIBLE_AREA,
    PLAUSIBLE_AREAL_MASS,
    PLAUSIBLE_CAPACITANCE,
    PLAUSIBLE_CAPACITANCE_PER_AREA,
    PLAUSIBLE_FREE_STRAIN,
    PLAUSIBLE_LENGTH,
    PLAUSIBLE_MASS,
    Quantity,
    to_si,
)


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

    def sum_by_segment(self, per_piece) -> np.ndarray:
        """Sum a per-piece quantity (a mass, a force) over the pieces of each segment."""
        return np.bincount(
            self.piece_segment,
            weights=np.asarray(per_piece, dtype=float),
            minlength=len(self.segment_edges) - 1,
        )


class Robot(BaseModel):
    """A laminated crawling robot. See the presets for complete examples."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = "robot"
    description: str = ""
    width: Quantity("m", gt=0, plausible=PLAUSIBLE_LENGTH)
    gravity: Quantity("m/s^2", ge=0) = 9.80665
    reference_type: str = "P2"
    laminates: dict[str, Laminate] = Field(min_length=1)
    actuator_types: dict[str, ActuatorType] = Field(default_factory=dict)
    segments: list[Segment] = Field(min_length=1)
    payloads: list[Payload] = Field(default_factory=list)
    drive: Drive | None = None

    @model_validator(mode="after")
    def _check(self) -> Robot:
        names_l = ", ".join(sorted(self.laminates)) or "none"
        names_t = ", ".join(sorted(self.actuator_types)) or "none"
        for i, seg in enumerate(self.segments):
            where = f"segments[{i}]"
            if seg.laminate not in self.laminates:
                raise ValueError(
                    f"{where}.laminate: unknown laminate {seg.laminate!r} (defined: {names_l})"
                )
            if seg.kind == "actuator":
                if seg.type is None:
                    raise ValueError(
                        f"{where}.type: required for an actuator (defined types: {names_t})"
                    )
                if seg.type not in self.actuator_types:
                    raise ValueError(
                        f"{where}.type: unknown actuator type {seg.type!r} (defined: {names_t})"
                    )
                if self.laminates[seg.laminate].active_index is None:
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
            if seg.inactive_laminate is not None and seg.inactive_laminate not in self.laminates:
                raise ValueError(
                    f"{where}.inactive_laminate: unknown laminate {seg.inactive_laminate!r} "
                    f"(defined: {names_l})"
                )
        if self.n_actuators and self.reference_type not in self.actuator_types:
            raise ValueError(
                f"reference_type: unknown actuator type {self.reference_type!r} "
                f"(defined: {names_t})"
            )
        half = self.total_length / 2
        # a payload written at the end in other units ("17.5 cm" = 0.17500000000000002 m
        # on a 35 cm strip) differs from the summed half-length in the last bits
        slack = 1e-9 * self.total_length
        for i, p in enumerate(self.payloads):
            if not -half - slack <= p.position <= half + slack:
                raise ValueError(
                    f"payloads[{i}].position: out of range: allowed {-half:g} m .. {half:g} m "
                    f"(the strip, measured from its centre), got {p.position:g} m"
                )
        if self.drive is not None:
            if len(self.drive.on_voltages) != self.n_actuators:
                raise ValueError(
                    f"drive.on_voltages: expected {self.n_actuators} values (one per actuator), "
                    f"got {len(self.drive.on_voltages)}"
                )
            # a robot file's drive voltages must lie within the ratings (no override:
            # the override is for one solve or gait, not for the robot's own drive)
            problem = self._rating_violation(
                self._as_voltage_array(self.drive.on_voltages, "drive.on_voltages"),
                "drive.on_voltages",
            )
            if problem is not None:
                raise ValueError(
                    f"{problem}; a robot file's drive voltages must lie within the ratings: "
                    "change the value (or the type's voltage_min / voltage_max if the "
                    "actuator is rated otherwise)"
                )
        return self

    # ----- geometry and section properties -------------------------------------------
    @property
    def total_length(self) -> float:
        return float(sum(seg.length for seg in self.segments))

    @property
    def actuator_indices(self) -> list[int]:
        return [i for i, seg in enumerate(self.segments) if seg.kind == "actuator"]

    @property
    def n_actuators(self) -> int:
        return len(self.actuator_indices)

    @property
    def actuator_labels(self) -> list[str]:
        labels = []
        for k, i in enumerate(self.actuator_indices):
            labels.append(self.segments[i].label or f"#{k + 1}")
        return labels

    def actuator_type(self, k: int) -> ActuatorType:
        return self.actuator_types[self.segments[self.actuator_indices[k]].type]

    @cached_property
    def table(self) -> SegmentTable:
        lengths = np.array([seg.length for seg in self.segments])
        seg_edges = np.concatenate([[0.0], np.cumsum(lengths)]) - lengths.sum() / 2
        edges, ei, mass, gam, owner, active = [seg_edges[0]], [], [], [], [], []

        def add(end: float, lam: Laminate, package: float, gamma: float, i: int) -> None:
            props = lam.properties
            edges.append(end)
            ei.append(props.EI_per_width * self.width)
            mass.append((props.mass_per_area + package) * self.width)
            gam.append(gamma)
            owner.append(i)

        for i, seg in enumerate(self.segments):
            lam = self.laminates[seg.laminate]
            a, b = seg_edges[i], seg_edges[i + 1]
            if seg.kind != "actuator":
                add(b, lam, seg.package_mass_per_area, 0.0, i)
                continue
            at = self.actuator_types[seg.type]
            gamma = at.curl_sign * lam.curvature_per_volt(at.free_strain_per_volt)
            margin_lam = self.laminates[seg.inactive_laminate or seg.laminate]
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
        return SegmentTable(
            edges=np.array(edges),
            EI=np.array(ei),
            mass_per_length=np.array(mass),
            curvature_per_volt=np.array(gam),
            actuator_segments=np.array(active, dtype=int),
            piece_segment=np.array(owner, dtype=int),
            segment_edges=seg_edges,
        )

    @property
    def strip_mass(self) -> float:
        t = self.table
        return float(np.sum(t.mass_per_length * np.diff(t.edges)))

    @property
    def payload_mass(self) -> float:
        return float(sum(p.mass for p in self.payloads))

    @property
    def total_mass(self) -> float:
        return self.strip_mass + self.payload_mass

    def segment_masses(self) -> np.ndarray:
        """Mass of every segment (all its pieces, margins included), kg."""
        t = self.table
        return t.sum_by_segment(t.mass_per_length * np.diff(t.edges))

    def actuator_masses(self) -> np.ndarray:
        """Mass of every actuator (margins included), kg."""
        return self.segment_masses()[self.actuator_indices]

    def actuator_capacitances(self) -> np.ndarray | None:
        """Capacitance of every actuator, F (None if a type does not give one): the C_i
        of the energy per cycle sum C_i V_i^2 (paper Eq. 36)."""
        caps = [self.actuator_type(k).capacitance for k in range(self.n_actuators)]
        if any(c is None for c in caps):
            return None
        return np.array(caps, dtype=float)

    def actuator_gammas(self) -> np.ndarray:
        """|gamma| of each actuator for its own type, 1/(m V)."""
        return np.abs(self.table.curvature_per_volt[self.table.actuator_segments])

    # ----- voltages -------------------------------------------------------------------
    def _reference_curvature_per_volt(self) -> np.ndarray:
        if not self.n_actuators:  # a strip of passive segments converts no voltages
            return np.zeros(0)
        ref = self.actuator_types[self.reference_type]
        out = []
        for i in self.actuator_indices:
            lam = self.laminates[self.segments[i].laminate]
            out.append(ref.curl_sign * lam.curvature_per_volt(ref.free_strain_per_volt))
        return np.array(out)

    def _as_voltage_array(self, voltages, field: str) -> np.ndarray:
        try:
            v = np.asarray(voltages, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ConfigError(
                f"{field}: expected {self.n_actuators} numbers in volts, got {voltages!r}"
            ) from None
        if v.size != self.n_actuators:
            raise ConfigError(
                f"{field}: expected {self.n_actuators} values (one per actuator "
                f"{', '.join(self.actuator_labels)}), got {v.size}"
            )
        for k, x in enumerate(v):
            if not np.isfinite(x):
                raise ConfigError(
                    f"{field}[{k}] (actuator {self.actuator_labels[k]}): "
                    f"must be a finite number of volts, got {x}"
                )
        return v

    def _rating_violation(self, volts: np.ndarray, field: str) -> str | None:
        """What the first physical voltage outside its rating is, or None if all are within."""
        for k, x in enumerate(volts):
            at = self.actuator_type(k)
            if not at.voltage_min <= x <= at.voltage_max:
                return (
                    f"{field}[{k}] (actuator {self.actuator_labels[k]}, type "
                    f"{self.segments[self.actuator_indices[k]].type}): {x:g} V is outside the "
                    f"rated range {at.voltage_min:g} V .. {at.voltage_max:g} V"
                )
        return None

    def check_ratings(self, voltages, field: str = "voltages") -> np.ndarray:
        """Raise :class:`VoltageRatingError` if a physical voltage is outside its rating."""
        v = self._as_voltage_array(voltages, field)
        problem = self._rating_violation(v, field)
        if problem is not None:
            raise VoltageRatingError(
                f"{problem}; pass allow_out_of_rating=True (CLI: --allow-out-of-rating) "
                "to override"
            )
        return v

    def model_to_physical(self, model_voltages) -> np.ndarray:
        """Physical voltages that give the paper's P2-equivalent model voltages."""
        v = self._as_voltage_array(model_voltages, "model_voltages")
        gam = self.table.curvature_per_volt[self.table.actuator_segments]
        return v * self._reference_curvature_per_volt() / gam

    def physical_to_model(self, voltages) -> np.ndarray:
        """P2-equivalent model voltages (paper: 1000 V on P1 #3 -> -588.2 V, paper preset)."""
        v = self._as_voltage_array(voltages, "voltages")
        gam = self.table.curvature_per_volt[self.table.actuator_segments]
        return v * gam / self._reference_curvature_per_volt()

    def natural_curvature(
        self, voltages=None, *, model_voltages=None, allow_out_of_rating: bool = False
    ) -> np.ndarray:
        """Natural curvature kappa0 of every piece of :attr:`table` (1/m; positive = concave
        up): the segments, unless an actuator has inactive margins (then 0 on them).

        Give either physical ``voltages`` (checked against the ratings unless
        ``allow_out_of_rating``) or the paper's ``model_voltages``.
        """
        if (voltages is None) == (model_voltages is None):
            raise ConfigError("give exactly one of voltages (physical) or model_voltages")
        if model_voltages is not None:
            v = self.model_to_physical(model_voltages)
            field = "model_voltages"
        else:
            v = self._as_voltage_array(voltages, "voltages")
            field = "voltages"
        if not allow_out_of_rating:
            self.check_ratings(
                v,
                field=field if model_voltages is None else "model_voltages (as physical voltages)",
            )
        kappa = np.zeros(len(self.table.EI))
        seg = self.table.actuator_segments
        kappa[seg] = self.table.curvature_per_volt[seg] * v
        return kappa

    def segment_natural_curvature(
        self, voltages=None, *, model_voltages=None, allow_out_of_rating: bool = False
    ) -> np.ndarray:
        """Natural curvature of every segment's active part (1/m; 0 for passive segments).

        One value per segment, margins or not: the test for "is the end actuator
        curled up" (``[0] > 0``) that :meth:`natural_curvature` answers only without
        margins.
        """
        kappa = self.natural_curvature(
            voltages, model_voltages=model_voltages, allow_out_of_rating=allow_out_of_rating
        )
        out = np.zeros(len(self.segments))
        out[self.actuator_indices] = kappa[self.table.actuator_segments]
        return out

    def scaled(self, *, mass_factor: float = 1.0) -> Robot:
        """A copy with every layer density and package mass multiplied by ``mass_factor``.

        This is the paper's "mass increased by a factor of 4, uniformly distributed"
        (onboard electronics); payload point masses are left as they are.
        """
        data = self.model_dump()
        for lam in data["laminates"].values():
            for layer in lam["layers"]:
                layer["density"] *= mass_factor
        for seg in data["segments"]:
            seg["package_mass_per_area"] *= mass_factor
            if seg["inactive_package_mass_per_area"] is not None:
                seg["inactive_package_mass_per_area"] *= mass_factor
        return Robot.model_validate(data)
