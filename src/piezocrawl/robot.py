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

from collections.abc import Mapping, Sequence
from functools import cached_property

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ._segments import (
    ActuatorType,
    Drive,
    Payload,
    Segment,
    SegmentTable,
    check_segment,
    pick_segments,
    segment_table,
)
from ._validation import format_validation_error
from .errors import ConfigError, VoltageRatingError
from .laminate import Laminate
from .units import PLAUSIBLE_LENGTH, Quantity

# the parts of a robot live in piezocrawl._segments; they stay importable from here
__all__ = ["ActuatorType", "Drive", "Payload", "Robot", "Segment", "SegmentTable"]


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
        names_t = ", ".join(sorted(self.actuator_types)) or "none"
        for i, seg in enumerate(self.segments):
            check_segment(seg, f"segments[{i}]", self.laminates, self.actuator_types)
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
        return segment_table(self.segments, self.laminates, self.actuator_types, self.width)

    @property
    def strip_mass(self) -> float:
        t = self.table
        return float(np.sum(t.piece_masses))

    @property
    def payload_mass(self) -> float:
        return float(sum(p.mass for p in self.payloads))

    @property
    def total_mass(self) -> float:
        return self.strip_mass + self.payload_mass

    def segment_masses(self) -> np.ndarray:
        """Mass of every segment (all its pieces, margins included), kg."""
        t = self.table
        return t.sum_by_segment(t.piece_masses)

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
    def reference_curvature_per_volt(self) -> np.ndarray:
        """Signed natural curvature per *model* volt of every actuator, 1/(m V).

        The paper's model voltages are P2-equivalent: each actuator is taken as the
        reference type (``reference_type``, P2 in the presets) on its own laminate.
        So this is ``curl_sign * alpha * z_1 E_1 h_1 / EI`` (Appendix B) with the
        reference type's free strain per volt ``alpha`` and curl, one value per
        actuator; what converts model volts to curvature, and what
        :meth:`model_to_physical` divides by each actuator's own.

        Returns
        -------
        numpy.ndarray
            One value per actuator (empty for a robot without actuators).

        Examples
        --------
        >>> from piezocrawl import load_robot
        >>> round(float(load_robot("paper").reference_curvature_per_volt()[0]), 7)
        0.0023294
        """
        if not self.n_actuators:  # a strip of passive segments converts no voltages
            return np.zeros(0)
        ref = self.actuator_types[self.reference_type]
        out = []
        for i in self.actuator_indices:
            lam = self.laminates[self.segments[i].laminate]
            out.append(ref.curl_sign * lam.curvature_per_volt(ref.free_strain_per_volt))
        return np.array(out)

    def raised_ends(self, voltages) -> tuple[bool, bool]:
        """Which end actuators are raised at the physical ``voltages``: (left, right).

        An end is raised when the segment at that end is an actuator whose natural
        curvature is concave up (``kappa0 > 0``: its free end curls off the ground);
        a passive end segment is never raised. The paper's seesaw rule (Sec. IV-B)
        and its ideal anchoring decide by this, not by the solved shape. Ratings
        are not checked (this asks about the geometry of any state).

        Parameters
        ----------
        voltages
            Physical voltages, one per actuator, V.

        Returns
        -------
        tuple of bool
            ``(left raised, right raised)``.

        Examples
        --------
        >>> from piezocrawl import load_robot
        >>> load_robot("paper").raised_ends([300, 0, 0, 0, 0])
        (True, False)
        """
        # per segment, not per piece: an end actuator's inactive margin does not curl
        kappa = self.segment_natural_curvature(voltages, allow_out_of_rating=True)
        return bool(kappa[0] > 0), bool(kappa[-1] > 0)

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
                f"{problem}; pass allow_out_of_rating=True (CLI: --allow-out-of-rating) to override"
            )
        return v

    def model_to_physical(self, model_voltages) -> np.ndarray:
        """Physical voltages that give the paper's P2-equivalent model voltages."""
        v = self._as_voltage_array(model_voltages, "model_voltages")
        gam = self.table.curvature_per_volt[self.table.actuator_segments]
        return v * self.reference_curvature_per_volt() / gam

    def physical_to_model(self, voltages) -> np.ndarray:
        """P2-equivalent model voltages (paper: 1000 V on P1 #3 -> -588.2 V, paper preset)."""
        v = self._as_voltage_array(voltages, "voltages")
        gam = self.table.curvature_per_volt[self.table.actuator_segments]
        return v * gam / self.reference_curvature_per_volt()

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

    def with_segments(
        self,
        segments: Sequence[int | Segment | Mapping],
        *,
        laminates: Mapping[str, Laminate | Mapping] | None = None,
        name: str | None = None,
    ) -> Robot:
        """A robot made of some of this robot's segments, or of replacements, in order.

        The width, gravity, laminates, actuator types and reference type are kept;
        payloads and the ``[drive]`` are not (their positions and voltages belong to
        this strip), so the paper's 1- and 3-actuator set-ups are
        ``robot.with_segments([0])`` and ``robot.with_segments([1, 2, 3])``.

        Parameters
        ----------
        segments
            For each segment of the new robot, left to right: an index into
            :attr:`segments`, a :class:`Segment`, or a dict of a segment's fields.
        laminates
            Laminates to add or replace, by name (the others are kept).
        name
            Name of the new robot (default: this robot's).

        Returns
        -------
        Robot
            Validated like a robot file.

        Raises
        ------
        ConfigError
            If an index is out of range (or not an integer), naming it and the allowed
            range, or if a new segment or laminate is invalid, naming its field.

        Examples
        --------
        >>> from piezocrawl import load_robot
        >>> middle = load_robot("paper").with_segments([1, 2, 3])
        >>> middle.n_actuators, round(middle.total_length, 6)
        (3, 0.3)
        """
        update = {"segments": pick_segments(segments, self.segments), "payloads": [], "drive": None}
        if laminates is not None:
            update["laminates"] = {**self.laminates, **laminates}
        if name is not None:
            update["name"] = name
        data = {field: getattr(self, field) for field in type(self).model_fields}
        try:
            return Robot.model_validate({**data, **update})
        except ValidationError as exc:
            raise ConfigError(
                format_validation_error(exc, Robot, f"{self.name}.with_segments(...)")
            ) from None
