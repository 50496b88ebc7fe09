"""The voltage side of a :class:`~piezocrawl.robot.Robot`: ratings, the paper's
model voltages and the natural curvature they give.

A mix-in of :class:`~piezocrawl.robot.Robot` (its methods use the robot's segments,
laminates, actuator types and segment table), kept apart so each module reads as
one idea: :mod:`piezocrawl.robot` describes the strip, this converts and checks what
drives it. The conversions are on every solve's path, so what depends only on the
(frozen) robot is computed once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ._cache import ObjectCache
from .errors import ConfigError, VoltageRatingError


class VoltageMethods:
    """Voltage checks and conversions of a robot (mixed into :class:`Robot`)."""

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
        return self.reference_curvature_per_volt_array.copy()

    @cached_property
    def reference_curvature_per_volt_array(self) -> np.ndarray:
        """:meth:`reference_curvature_per_volt`, computed once (read-only)."""
        if not self.n_actuators:  # a strip of passive segments converts no voltages
            return np.zeros(0)
        ref = self.actuator_types[self.reference_type]
        out = []
        for i in self.actuator_indices:
            lam = self.laminates[self.segments[i].laminate]
            out.append(ref.curl_sign * lam.curvature_per_volt(ref.free_strain_per_volt))
        arr = np.array(out)
        arr.setflags(write=False)
        return arr

    def raised_ends(self, voltages) -> tuple[bool, bool]:
        """Which end actuators are raised at the physical ``voltages``: (left, right).

        An end is raised when the segment at that end is an actuator whose natural
        curvature is concave up (``kappa0 > 0``: its free end curls off the ground);
        a passive end segment is raised only by a positive residual curvature. The
        paper's seesaw rule (Sec. IV-B) and its ideal anchoring decide by this, not by
        the solved shape. Ratings are not checked (this asks about the geometry of any
        state).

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

    def voltage_array(self, voltages, field: str) -> np.ndarray:
        try:
            v = np.asarray(voltages, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ConfigError(
                f"{field}: expected {self.n_actuators} numbers in volts, got {voltages!r}"
            ) from None
        if v.size == self.n_actuators and np.isfinite(v).all():
            return v  # the common case, without the per-element loop below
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

    def rating_violation(self, volts: np.ndarray, field: str) -> str | None:
        """What the first physical voltage outside its rating is, or None if all are within."""
        lo, hi = self.voltage_ratings
        if np.all((lo <= volts) & (volts <= hi)):
            return None  # the common case, without building a message per actuator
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
        v = self.voltage_array(voltages, field)
        problem = self.rating_violation(v, field)
        if problem is not None:
            raise VoltageRatingError(
                f"{problem}; pass allow_out_of_rating=True (CLI: --allow-out-of-rating) to override"
            )
        return v

    def model_to_physical(self, model_voltages) -> np.ndarray:
        """Physical voltages that give the paper's P2-equivalent model voltages."""
        v = self.voltage_array(model_voltages, "model_voltages")
        gam = self.table.curvature_per_volt[self.table.actuator_segments]
        return v * self.reference_curvature_per_volt_array / gam

    def physical_to_model(self, voltages) -> np.ndarray:
        """P2-equivalent model voltages (paper: 1000 V on P1 #3 -> -588.2 V, paper preset)."""
        v = self.voltage_array(voltages, "voltages")
        gam = self.table.curvature_per_volt[self.table.actuator_segments]
        return v * gam / self.reference_curvature_per_volt_array

    def natural_curvature(
        self, voltages=None, *, model_voltages=None, allow_out_of_rating: bool = False
    ) -> np.ndarray:
        """Natural curvature kappa0 of every piece of :attr:`table` (1/m; positive = concave
        up): the segments, unless an actuator has inactive margins (then 0 on them),
        plus every segment's ``residual_curvature`` on all its pieces.

        Give either physical ``voltages`` (checked against the ratings unless
        ``allow_out_of_rating``) or the paper's ``model_voltages``.
        """
        if (voltages is None) == (model_voltages is None):
            raise ConfigError("give exactly one of voltages (physical) or model_voltages")
        if model_voltages is not None:
            v = self.model_to_physical(model_voltages)
            field = "model_voltages"
        else:
            v = self.voltage_array(voltages, "voltages")
            field = "voltages"
        if not allow_out_of_rating:
            self.check_ratings(
                v,
                field=field if model_voltages is None else "model_voltages (as physical voltages)",
            )
        kappa = np.zeros(len(self.table.EI))
        seg = self.table.actuator_segments
        kappa[seg] = self.table.curvature_per_volt[seg] * v
        residual = self.table.residual_curvature
        if residual is not None:  # VoltageMap.convert adds it in the same order
            kappa = kappa + residual
        return kappa

    def segment_natural_curvature(
        self, voltages=None, *, model_voltages=None, allow_out_of_rating: bool = False
    ) -> np.ndarray:
        """Natural curvature of every segment's active part (1/m; a passive segment's
        is its residual curvature, 0 unless it has one).

        One value per segment, margins or not: the test for "is the end actuator
        curled up" (``[0] > 0``) that :meth:`natural_curvature` answers only without
        margins.
        """
        kappa = self.natural_curvature(
            voltages, model_voltages=model_voltages, allow_out_of_rating=allow_out_of_rating
        )
        out = np.zeros(len(self.segments))
        residual = self.table.residual_curvature
        if residual is not None:
            out = np.array([seg.residual_curvature for seg in self.segments])
        out[self.actuator_indices] = kappa[self.table.actuator_segments]
        return out


@dataclass(frozen=True, slots=True)
class VoltageMap:
    """A robot's voltage conversions as plain floats, for the common case of
    :func:`setup`: physical voltages, one finite number per actuator, within the
    ratings (or out of them when allowed). The same products in the same order as
    :meth:`Robot.natural_curvature` and :meth:`Robot.physical_to_model`, so the same
    bits (tests/test_problem.py); ~35 us less than their numpy calls in a solve. Any
    other input takes the robot's methods, which raise the messages."""

    lo: tuple[float, ...]
    """Rated minimum of every actuator, V."""
    hi: tuple[float, ...]
    """Rated maximum, V."""
    piece: tuple[int, ...]
    """Piece (of the segment table) where each actuator's voltage acts."""
    gamma: tuple[float, ...]
    """Natural curvature per physical volt of each actuator, 1/(m V)."""
    reference: tuple[float, ...]
    """The reference (P2) type's curvature per volt on each actuator's laminate."""
    n_pieces: int
    span: tuple[float, ...]
    """Rated span (maximum - minimum) of every actuator, V."""
    residual: tuple[float, ...] | None = None
    """Residual curvature of every piece, 1/m, added after the products (None: the
    strip has none, and nothing is added)."""

    @classmethod
    def build(cls, robot) -> VoltageMap:
        t = robot.table
        lo, hi = robot.voltage_ratings
        piece = t.actuator_segments.tolist()
        return cls(
            tuple(lo.tolist()), tuple(hi.tolist()), tuple(piece),
            tuple(t.curvature_per_volt[t.actuator_segments].tolist()),
            tuple(robot.reference_curvature_per_volt_array.tolist()), len(t.EI),
            tuple((hi - lo).tolist()),
            None if t.residual_curvature is None else tuple(t.residual_curvature.tolist()),
        )

    def convert(self, volts: list[float], allow_out_of_rating: bool):
        """(kappa of every piece, model voltages) as lists, or None when ``volts`` are
        not the common case (wrong count, not finite, out of rating and not allowed)."""
        lo, hi = self.lo, self.hi
        if len(volts) != len(lo):
            return None
        if allow_out_of_rating:
            if not all(map(math.isfinite, volts)):
                return None
        else:
            for a, v, b in zip(lo, volts, hi, strict=True):  # all() over a generator: more
                if not a <= v <= b:
                    return None  # NaN fails both comparisons, so it takes the robot's message
        gamma = self.gamma
        kappa = [0.0] * self.n_pieces
        for k, gam, v in zip(self.piece, gamma, volts, strict=True):
            kappa[k] = gam * v
        if self.residual is not None:
            kappa = [k + r for k, r in zip(kappa, self.residual, strict=True)]
        model = [v * gam / ref for v, gam, ref in zip(volts, gamma, self.reference, strict=True)]
        return kappa, model


    def convert_rows(self, rows: np.ndarray, allow_out_of_rating: bool):
        """:meth:`convert` of every row of an (n, n_actuators) float array at once:
        ``(common, kappa, model)``, ``common[i]`` False where row i is not the common
        case (its solve takes the robot's checks), and the (n, n_pieces) and (n,
        n_actuators) arrays whose row i holds the same numbers as ``convert(rows[i])``
        (the same products and quotients, elementwise: the same bits); None if the rows
        are not n_actuators wide."""
        if rows.ndim != 2 or rows.shape[1] != len(self.lo):
            return None
        if allow_out_of_rating:
            common = np.isfinite(rows).all(axis=1)
        else:  # NaN fails both comparisons
            common = ((np.array(self.lo) <= rows) & (rows <= np.array(self.hi))).all(axis=1)
        gamma = np.array(self.gamma)
        kappa = np.zeros((rows.shape[0], self.n_pieces))
        kappa[:, list(self.piece)] = rows * gamma
        if self.residual is not None:
            kappa += np.array(self.residual)
        return common, kappa, rows * gamma / np.array(self.reference)


VOLTAGE_MAP_CACHE_SIZE = 256
"""Voltage maps kept (robots)."""
_VOLTAGE_MAPS = ObjectCache(VOLTAGE_MAP_CACHE_SIZE)


def voltage_map(robot) -> VoltageMap:
    """The robot's :class:`VoltageMap` (cached: a robot is frozen)."""
    return _VOLTAGE_MAPS.get(robot, None, lambda: VoltageMap.build(robot))


def converted(robot, voltages, model_voltages, allow_out_of_rating: bool):
    """(kappa of every piece, an array or a list, physical voltages, model voltages),
    the voltages checked (:class:`~piezocrawl.errors.ConfigError` naming what is wrong)."""
    if voltages is not None and model_voltages is None:
        try:
            # a copy: the result keeps it, and the caller may refill their array
            v_phys = np.array(voltages, dtype=float)
        except (TypeError, ValueError):
            v_phys = None  # the robot's method says what is wrong with it
        if v_phys is not None and v_phys.ndim == 1:
            fast = voltage_map(robot).convert(v_phys.tolist(), allow_out_of_rating)
            if fast is not None:
                return fast[0], v_phys, np.array(fast[1])  # kappa as floats: table() wants them
    kappa = robot.natural_curvature(
        voltages, model_voltages=model_voltages, allow_out_of_rating=allow_out_of_rating
    )
    if model_voltages is not None:
        v_phys = robot.model_to_physical(model_voltages)
    else:
        v_phys = np.array(voltages, dtype=float)  # a copy, as above
    v_model = robot.physical_to_model(v_phys) if robot.n_actuators else np.zeros(0)
    return kappa, v_phys, v_model
