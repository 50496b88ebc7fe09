"""The tolerances of the topology search, every one named, explained and scaled once.

Private module. :meth:`Tolerances.for_table` builds them for one solve from the
piece table and the weight: lengths relative to the strip length, forces to the
weight (or without gravity to what the natural curvature can produce), moments to
the largest |EI kappa0| or weight x length; the few that do not scale say so.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ._beam import PieceTable

__all__ = ["Tolerances"]


@dataclass(frozen=True)
class Tolerances:
    """Every tolerance of the topology search, scaled once per solve.

    Lengths scale with the strip length ``length``, forces with ``force_scale`` (the
    weight, or without gravity the force the natural curvature can produce over the
    length), moments with ``moment_scale`` (the largest |EI kappa0| or weight x
    length). Build it with :meth:`for_table`.
    """

    length: float
    """Strip length, m: the length scale."""
    force_scale: float
    """N: the weight, or without gravity ``moment_scale / length``."""
    moment_scale: float
    """N m: max(max |EI kappa0|, weight x length, 1e-12)."""
    below: float
    """How far an exact solution may dip below the ground (1e-13 length): round-off of
    the quartics, not a penetration."""
    close: float
    """Two contacts closer than this (1e-6 length) are one contact (check ``close``)."""
    merge_gap: float
    """:func:`normalize` merges features closer than this (1e-6 length) into a flat."""
    close_repair_gap: float
    """A ``close`` violation is repaired by merging at twice the detection gap (2e-6
    length), so the merged topology cannot be flagged again."""
    merge_within: float
    """After a Newton failure, neighbours closer than this (2e-3 length) are merged."""
    pull: float
    """A point force above -1e-10 force_scale is no pull (round-off of the shears)."""
    moment: float
    """Moments below 1e-9 moment_scale count as zero: a flat end with a nanovolt on its
    actuator lies flat, a jump smaller than this is no junction."""
    at_end: float
    """A lowest point within 1e-12 length of an end is at that end (a tip touches)."""
    beside: float
    """A point 1e-12 length beside a touch point, towards its free end, is in the
    piece of the overhang (the touch point may sit on a junction): the side nudge of
    :func:`~piezocrawl._repair.across_overhang_junction`."""
    same_position: float
    """Absolute, m (1e-12): a force found at the position of a feature of the same
    iterate belongs to it (the positions agree to round-off)."""
    neighbourhood: float
    """A penetration within 0.02 length of a touch point widens it into a flat region,
    and a junction that near may hold the touch point across it."""
    flat_pad: float
    """A touch point widened into a flat region is padded by 1e-3 length each side."""
    across_junction: float
    """A touch point moved across a junction starts 1e-4 length beyond it."""
    tip_flat: float
    """A flat shorter than 1e-3 length that runs into a free end becomes a tip there."""
    scan_gap: float
    """The one-contact root scan keeps 1e-6 length from the ends."""
    qp_force_noise: float = 1e-6
    """Relative: a nodal QP force below this share of the force scale is noise."""
    qp_height_noise: float = 1e-5
    """Relative: a node lower than this share of the QP's highest node is on the
    ground (nodal heights of a few nm between contacts are discretisation noise)."""
    qp_height_floor: float = 1e-12
    """Absolute, m: the smallest height counted as on the ground in the QP."""
    bump_floor: float = 1e-9
    """Absolute, m: the smallest bump half-width cut out of a QP contact run."""

    @classmethod
    def for_table(cls, tab: PieceTable, weight: float) -> Tolerances:
        """The tolerances of a solve of ``tab`` whose loads weigh ``weight`` newtons."""
        length = tab.x1 - tab.x0
        moment_scale = max(max(tab.flat_moment_magnitudes), weight * length, 1e-12)
        # a negligible contact force: a part of the weight, or without gravity (a
        # clamped strip pressed on the ground by its own curl) of the forces the
        # natural curvature can produce over the length
        force_scale = weight if weight > 0 else moment_scale / length
        # a frozen dataclass's __init__ sets each field through object.__setattr__:
        # 9 us for these fields, over 1 % of a warm-started solve; setting them at
        # once is what __init__ would do, and the instance stays frozen
        tol = object.__new__(cls)
        tol.__dict__.update(
            _DEFAULTS,
            length=length,
            force_scale=force_scale,
            moment_scale=moment_scale,
            below=1e-13 * length,
            close=1e-6 * length,
            merge_gap=1e-6 * length,
            close_repair_gap=2e-6 * length,
            merge_within=2e-3 * length,
            pull=1e-10 * max(force_scale, 1e-300),
            moment=1e-9 * moment_scale,
            at_end=1e-12 * length,
            beside=1e-12 * length,
            same_position=1e-12,
            neighbourhood=0.02 * length,
            flat_pad=1e-3 * length,
            across_junction=1e-4 * length,
            tip_flat=1e-3 * length,
            scan_gap=1e-6 * length,
        )
        return tol


_DEFAULTS = {
    name: f.default
    for name, f in Tolerances.__dataclass_fields__.items()
    if f.default is not dataclasses.MISSING
}
"""The fields of :class:`Tolerances` that do not scale (relative or absolute)."""
