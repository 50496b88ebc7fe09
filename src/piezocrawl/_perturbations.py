"""The imperfections :mod:`piezocrawl.sensitivity` varies, as data.

A :class:`Perturbation` is a name, a unit, a natural scale (the first step of the
derivative and of the margin search), a reach (how far the margin search goes), the
changes that make sense (its domain) and how a change modifies a :class:`State` (what
:func:`~piezocrawl.solver.solve` is given). The factories build the ones of issue #11:
residual curvature per segment, the position of a point mass or payload, a step in the
ground, the foundation modulus; :func:`default_perturbations` lists those that apply
to a state. A new one is a factory of a few lines.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

from .equilibrium import Equilibrium
from .errors import ConfigError
from .ground import Foundation, Platform, Platforms, Profile
from .robot import Robot
from .solver import solve

RESIDUAL_CURVATURE_SCALE = 0.01
"""1/m: 1.4 % of what 300 V gives a P2 actuator of the presets (0.70 1/m)."""
RESIDUAL_CURVATURE_REACH = 1.0
"""1/m: twice the top of the typical range (paper-imperfect.toml)."""
POSITION_SCALE = 1e-3
"""m: a point mass placed a millimetre off."""
STEP_HEIGHT_SCALE = 1e-5
"""m: 10 um, a sheet of paper's tenth."""
STEP_HEIGHT_REACH = 2e-3
"""m: about the end clearances and hump heights of the presets' gaits."""
MODULUS_SCALE = 0.01
"""Of the foundation's modulus."""
MODULUS_REACH = 9.0
"""The margin search goes to 10 times the modulus (and down to its domain edge, 0)."""
BALANCED = 1e-9
"""Ends whose forces differ by less than this fraction of the weight are balanced."""


@dataclass(frozen=True)
class State:
    """What :func:`solve` is given: a robot and its loads (SI; ``ground`` None: the
    rigid flat ground)."""

    robot: Robot
    voltages: tuple[float, ...]
    masses: tuple[tuple[float, float], ...] = ()
    clamp: str | None = None
    g: float | None = None
    ground: object | None = None
    allow_out_of_rating: bool = False

    def solve(self, initial: Equilibrium | None = None) -> Equilibrium:
        """The equilibrium (``success`` False rather than raised)."""
        extra = {} if self.ground is None else {"ground": self.ground}
        return solve(
            self.robot, list(self.voltages), masses=list(self.masses), clamp=self.clamp,
            g=self.g, allow_out_of_rating=self.allow_out_of_rating, initial=initial,
            raise_on_failure=False, **extra,
        )


def _unbounded(state: State) -> tuple[float, float]:
    return -math.inf, math.inf


@dataclass(frozen=True)
class Perturbation:
    """A named imperfection: ``apply(state, delta)`` is the state with it changed by
    ``delta`` (in ``unit``) from its value in ``state``."""

    name: str
    unit: str
    scale: float
    """Natural scale: the derivative's first step and the margin search's first step."""
    reach: float
    """The margin search goes out to +-reach (within the domain)."""
    apply: Callable[[State, float], State]
    domain: Callable[[State], tuple[float, float]] = _unbounded
    """Open interval of the changes that make sense (a mass stays on the strip)."""
    description: str = ""


def residual_curvature(segment: int) -> Perturbation:
    """The residual curvature of ``segment`` (1/m, positive = concave up)."""

    def apply(state: State, delta: float) -> State:
        values = [s.residual_curvature for s in state.robot.segments]
        values[segment] += delta
        return dataclasses.replace(state, robot=state.robot.with_residual_curvature(values))

    return Perturbation(
        f"residual_curvature[{segment}]", "1/m", RESIDUAL_CURVATURE_SCALE,
        RESIDUAL_CURVATURE_REACH, apply,
        description=f"fabrication curl of segment {segment}",
    )


def _room(x: float, robot: Robot) -> tuple[float, float]:
    edges = robot.table.edges
    return float(edges[0]) - x, float(edges[-1]) - x


def mass_position(k: int) -> Perturbation:
    """The position of the state's ``masses[k]`` along the strip (m)."""

    def apply(state: State, delta: float) -> State:
        masses = list(state.masses)
        x, m = masses[k]
        masses[k] = (x + delta, m)
        return dataclasses.replace(state, masses=tuple(masses))

    return Perturbation(
        f"mass_position[{k}]", "m", POSITION_SCALE, math.inf, apply,
        lambda s: _room(s.masses[k][0], s.robot), f"placement of point mass {k}",
    )


def payload_position(k: int) -> Perturbation:
    """The position of the robot's ``payloads[k]`` along the strip (m)."""

    def apply(state: State, delta: float) -> State:
        payloads = list(state.robot.payloads)
        p = payloads[k]
        payloads[k] = p.model_copy(update={"position": p.position + delta})
        robot = state.robot.model_copy(update={"payloads": payloads})
        return dataclasses.replace(state, robot=robot)

    return Perturbation(
        f"payload_position[{k}]", "m", POSITION_SCALE, math.inf, apply,
        lambda s: _room(s.robot.payloads[k].position, s.robot),
        f"placement of the robot's payload {k}",
    )


def stepped_ground(ground, at: float, height: float, strip: tuple[float, float]):
    """``ground`` with everything right of ``at`` raised by ``height`` (m): a flat
    ground (None) becomes a :class:`Profile` with one step, a profile gains a step,
    platforms right of ``at`` rise (``at`` must fall in a gap)."""
    if ground is None:
        lo, hi = strip
        if not lo < at < hi:
            raise ConfigError(f"ground step: at {at!r} m is not under the strip")
        span = hi - lo
        return Profile((lo - span, at, at, hi + span), (0.0, 0.0, height, height))
    if isinstance(ground, Profile):
        if at in ground.x or not ground.x[0] < at < ground.x[-1]:
            raise ConfigError(f"ground step: at {at!r} m must fall inside a profile's piece")
        h_at = float(ground(at))
        left = [(x, h) for x, h in zip(ground.x, ground.height, strict=True) if x < at]
        right = [(x, h + height) for x, h in zip(ground.x, ground.height, strict=True) if x > at]
        vertices = [*left, (at, h_at), (at, h_at + height), *right]
        return Profile(tuple(v[0] for v in vertices), tuple(v[1] for v in vertices))
    if isinstance(ground, Platforms):
        out = []
        for k, p in enumerate(ground):
            if p.start < at < p.end:
                raise ConfigError(f"ground step: at {at!r} m falls on platforms[{k}]")
            up = height if p.start >= at else 0.0
            out.append(Platform(p.start, p.end, p.stiffness, p.height + up))
        return Platforms(tuple(out))
    raise ConfigError(
        f"ground step: not defined on {type(ground).__name__} (a foundation's parameter "
        "is its modulus)"
    )


def ground_step(at: float = 0.0) -> Perturbation:
    """The height of a step in the ground at ``at`` (m from the centre; the right side
    raised by a positive change): needs ``solve(ground=...)``."""

    def apply(state: State, delta: float) -> State:
        edges = state.robot.table.edges
        strip = (float(edges[0]), float(edges[-1]))
        return dataclasses.replace(state, ground=stepped_ground(state.ground, at, delta, strip))

    return Perturbation(
        f"ground_step[{at:g} m]", "m", STEP_HEIGHT_SCALE, STEP_HEIGHT_REACH, apply,
        description=f"a step in the ground at {at:g} m, the right side higher",
    )


def foundation_modulus() -> Perturbation:
    """The modulus of the state's :class:`~piezocrawl.ground.Foundation` (N/m^3)."""

    def apply(state: State, delta: float) -> State:
        return dataclasses.replace(state, ground=Foundation(state.ground.modulus + delta))

    def domain(state: State) -> tuple[float, float]:
        return -state.ground.modulus, math.inf

    return Perturbation(
        "foundation_modulus", "N/m^3", math.nan, math.nan, apply, domain,
        "the Winkler modulus of the ground",
    )


def default_perturbations(state: State) -> list[Perturbation]:
    """Residual curvature of every segment, position of every mass and payload, and the
    ground's: a step at the centre (not on a foundation or a platform there) or the
    foundation's modulus."""
    out = [residual_curvature(i) for i in range(len(state.robot.segments))]
    out += [mass_position(k) for k in range(len(state.masses))]
    out += [payload_position(k) for k in range(len(state.robot.payloads))]
    if isinstance(state.ground, Foundation):
        out.append(foundation_modulus())
    elif not _centre_on_platform(state.ground):
        out.append(ground_step(0.0))
    return out


def _centre_on_platform(ground) -> bool:
    return isinstance(ground, Platforms) and any(p.start < 0 < p.end for p in ground)


