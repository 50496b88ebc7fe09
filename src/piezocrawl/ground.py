"""What the robot stands on: grounds beyond the rigid flat one.

The solver's default is the rigid flat ground ``y = 0`` (``ground=None``). The types
here describe the others a user may put back (issue: why does the real robot
anchor?):

- :class:`Platforms`: rigid flat platforms with gaps between them and nothing
  outside them, each optionally on a spring (a scale: ``stiffness`` in N/m, the
  platform sinks by its total force over the stiffness). The paper's force rig is
  five 9 cm platforms, one under each 10 cm actuator (:func:`paper_rig`).
- :class:`Profile`: a piecewise-linear height ``h(x)`` (slopes, steps, kinks) given
  by its vertices; a vertical step is two vertices at the same ``x``.
- :class:`Foundation`: a compliant (Winkler) ground at ``y = 0``: a pressure
  ``modulus * penetration`` (N/m^3) where the strip is below it, none where above.

All lengths are SI (m, positions from the robot's centre, like everything else);
the command line's millimetres are converted at its edge (:func:`parse_platforms`,
:func:`load_profile`). Every value is checked when the object is made, and a bad
one raises :class:`~piezocrawl.errors.ConfigError` naming the field and its range.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ConfigError

__all__ = [
    "Foundation",
    "Platform",
    "Platforms",
    "Profile",
    "load_profile",
    "paper_rig",
    "parse_platforms",
]

MM = 1e-3


def _finite(field: str, value) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{field}: expected a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ConfigError(f"{field}: must be finite, got {number!r}")
    return number


@dataclass(frozen=True)
class Platform:
    """One rigid flat platform: its top at ``height`` over ``[start, end]`` (m).

    ``stiffness`` (N/m, > 0) mounts it on a spring, as a scale is: it then sinks by
    F / stiffness under the total force F on it. ``None`` is a rigid support.
    """

    start: float
    end: float
    stiffness: float | None = None
    height: float = 0.0

    def __post_init__(self):
        start = _finite("platform start", self.start)
        end = _finite("platform end", self.end)
        if not end > start:
            raise ConfigError(
                f"platform end: must be greater than its start ({start!r} m), got {end!r} m"
            )
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "end", end)
        object.__setattr__(self, "height", _finite("platform height", self.height))
        if self.stiffness is not None:
            stiffness = _finite("platform stiffness", self.stiffness)
            if not stiffness > 0:
                raise ConfigError(
                    f"platform stiffness: must be > 0 N/m (or none for a rigid platform), "
                    f"got {stiffness!r}"
                )
            object.__setattr__(self, "stiffness", stiffness)


@dataclass(frozen=True)
class Platforms:
    """Rigid (or spring-mounted) flat platforms, left to right, that do not overlap.

    Between and outside them there is no ground: the strip spans the gaps.
    """

    platforms: tuple[Platform, ...]

    def __post_init__(self):
        items = tuple(self.platforms)
        if not items:
            raise ConfigError("platforms: at least one platform is needed")
        for k, item in enumerate(items):
            if not isinstance(item, Platform):
                raise ConfigError(f"platforms[{k}]: expected a Platform, got {item!r}")
        for k in range(1, len(items)):
            if not items[k].start >= items[k - 1].end:
                raise ConfigError(
                    f"platforms[{k}]: starts at {items[k].start!r} m, before "
                    f"platforms[{k - 1}] ends ({items[k - 1].end!r} m): platforms are "
                    "given left to right and must not overlap"
                )
        object.__setattr__(self, "platforms", items)

    def __len__(self) -> int:
        return len(self.platforms)

    def __iter__(self):
        return iter(self.platforms)

    @property
    def rigid(self) -> bool:
        """True when no platform is on a spring."""
        return all(p.stiffness is None for p in self.platforms)


@dataclass(frozen=True)
class Profile:
    """A piecewise-linear ground height through the vertices ``(x[k], height[k])`` (m).

    ``x`` must be non-decreasing; two equal ``x`` in a row make a vertical step (the
    height jumps from the first value to the second), three are not allowed. The
    profile must cover the strip (:meth:`check_covers`, called by the solver).
    """

    x: tuple[float, ...]
    height: tuple[float, ...]

    def __post_init__(self):
        xs = tuple(_finite(f"profile x[{k}]", v) for k, v in enumerate(self.x))
        hs = tuple(_finite(f"profile height[{k}]", v) for k, v in enumerate(self.height))
        if len(xs) != len(hs):
            raise ConfigError(
                f"profile: {len(xs)} positions but {len(hs)} heights (one height per x)"
            )
        if len(xs) < 2:
            raise ConfigError("profile: at least two vertices are needed")
        for k in range(1, len(xs)):
            if xs[k] < xs[k - 1]:
                raise ConfigError(
                    f"profile x[{k}]: {xs[k]!r} m is left of x[{k - 1}] = {xs[k - 1]!r} m "
                    "(positions must not decrease)"
                )
            if k >= 2 and xs[k] == xs[k - 1] == xs[k - 2]:
                raise ConfigError(
                    f"profile x[{k}]: three vertices at {xs[k]!r} m (a step is two)"
                )
        if xs[0] == xs[1] or xs[-1] == xs[-2]:
            raise ConfigError("profile: a step cannot be the first or last vertex pair")
        object.__setattr__(self, "x", xs)
        object.__setattr__(self, "height", hs)

    def check_covers(self, x0: float, x1: float) -> None:
        """Raise :class:`ConfigError` unless the profile spans ``[x0, x1]``."""
        if self.x[0] > x0 or self.x[-1] < x1:
            raise ConfigError(
                f"profile: covers {self.x[0] / MM:g} .. {self.x[-1] / MM:g} mm, but the "
                f"strip runs from {x0 / MM:g} to {x1 / MM:g} mm (extend it past both ends)"
            )

    def __call__(self, x) -> np.ndarray:
        """Heights at ``x`` (at a step, the higher of its two values)."""
        xs = np.asarray(self.x)
        hs = np.asarray(self.height)
        x = np.asarray(x, dtype=float)
        last = len(xs) - 2

        def on_segment(i):
            i = np.clip(i, 0, last)
            run = xs[i + 1] - xs[i]
            t = np.divide(x - xs[i], run, out=np.zeros_like(x), where=run > 0)
            return hs[i] + t * (hs[i + 1] - hs[i])

        left = on_segment(np.searchsorted(xs, x, side="left") - 1)
        right = on_segment(np.searchsorted(xs, x, side="right") - 1)
        return np.maximum(left, right)

    @property
    def flat(self) -> bool:
        """True when every height is 0 (the rigid flat ground)."""
        return all(h == 0.0 for h in self.height)


@dataclass(frozen=True)
class Foundation:
    """A tensionless Winkler foundation at ``y = 0``: pressure ``modulus`` times the
    penetration where the strip is below it (N/m^3; the force per length is this times
    the robot's width), no force where it is above."""

    modulus: float

    def __post_init__(self):
        modulus = _finite("ground modulus", self.modulus)
        if not modulus > 0:
            raise ConfigError(f"ground modulus: must be > 0 N/m^3, got {modulus!r}")
        object.__setattr__(self, "modulus", modulus)


def parse_platforms(text: str) -> Platforms:
    """``"START_MM:END_MM[:STIFFNESS_N_PER_M],..."`` (the command line's form) as
    :class:`Platforms`; positions in mm from the robot's centre."""
    items = []
    for k, part in enumerate(p.strip() for p in text.split(",")):
        fields = part.split(":")
        if len(fields) not in (2, 3):
            raise ConfigError(
                f"--platforms item {k + 1} ({part!r}): expected START_MM:END_MM or "
                "START_MM:END_MM:STIFFNESS_N_PER_M"
            )
        start, end = (_finite(f"--platforms item {k + 1}", v) * MM for v in fields[:2])
        stiffness = _finite(f"--platforms item {k + 1} stiffness", fields[2]) if len(
            fields
        ) == 3 else None
        items.append(Platform(start, end, stiffness))
    return Platforms(tuple(items))


def parse_profile(text: str) -> Profile:
    """``"X_MM:HEIGHT_MM,..."`` (the explorer's form, vertices left to right) as a
    :class:`Profile`; positions in mm from the robot's centre.

    >>> parse_profile("-300:0, 0:0, 0:0.5, 300:0.5").height[2]
    0.0005
    """
    xs, hs = [], []
    for k, part in enumerate(p.strip() for p in text.split(",")):
        fields = part.split(":")
        if len(fields) != 2:
            raise ConfigError(f"profile vertex {k + 1} ({part!r}): expected X_MM:HEIGHT_MM")
        xs.append(_finite(f"profile vertex {k + 1} x", fields[0]) * MM)
        hs.append(_finite(f"profile vertex {k + 1} height", fields[1]) * MM)
    return Profile(tuple(xs), tuple(hs))


def load_profile(path) -> Profile:
    """A CSV file with the columns ``x_mm,height_mm`` (a header row, then one vertex per
    row) as a :class:`Profile`."""
    path = Path(path)
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        missing = {"x_mm", "height_mm"} - set(reader.fieldnames or ())
        if missing:
            raise ConfigError(
                f"{path}: missing column(s) {', '.join(sorted(missing))} "
                "(expected the header x_mm,height_mm)"
            )
        xs, hs = [], []
        for row_number, row in enumerate(reader, start=2):
            xs.append(_finite(f"{path} line {row_number} x_mm", row["x_mm"]) * MM)
            hs.append(_finite(f"{path} line {row_number} height_mm", row["height_mm"]) * MM)
    return Profile(tuple(xs), tuple(hs))


def paper_rig(
    robot_length: float = 0.5,
    actuator_length: float = 0.1,
    platform_length: float = 0.09,
    stiffness: float | None = None,
) -> Platforms:
    """The paper's force rig: one platform of ``platform_length`` centred under each
    actuator of ``actuator_length`` (five 9 cm scales under 10 cm actuators on the
    paper robot), each on a spring of ``stiffness`` N/m when given."""
    count = round(robot_length / actuator_length)
    if count < 1 or not math.isclose(count * actuator_length, robot_length):
        raise ConfigError(
            f"paper_rig: robot_length {robot_length!r} m is not a whole number of "
            f"actuator lengths ({actuator_length!r} m)"
        )
    if not 0 < platform_length <= actuator_length:
        raise ConfigError(
            f"paper_rig: platform_length must be in (0, {actuator_length!r}] m, got "
            f"{platform_length!r}"
        )
    half = robot_length / 2
    centres = [-half + actuator_length * (k + 0.5) for k in range(count)]
    return Platforms(
        tuple(
            Platform(c - platform_length / 2, c + platform_length / 2, stiffness)
            for c in centres
        )
    )
