"""The actuator count as a design parameter (``n_actuators``): the N-actuator robot built
from a base robot, and the base robot's gait and voltages carried over to it.

**The rule.** The base robot's two end segments stay the ends; its middle segments
(all but the two ends) are a pattern repeated periodically in both directions from
where it sits, and the N-actuator robot's middle is the N - 2 segments of that
repetition centred on the strip's centre. For the paper robot (ends #1, #5 of type P2;
middle #2 #3 #4 = P2 P1 P2):

====  ==============================  =====================
N     copies of the base's             types
====  ==============================  =====================
1     #1                              P2
2     #1 #5                           P2 P2
3     #1 #3 #5                        P2 P1 P2 (the paper's three-actuator types)
4     #1 #2 #3 #5                     P2 P2 P1 P2
5     #1 #2 #3 #4 #5 (the base)       P2 P2 P1 P2 P2
7     #1 #4 #2 #3 #4 #2 #5            P2 P2 P2 P1 P2 P2 P2
9     #1 #3 #4 #2 #3 #4 #2 #3 #5      P2 P1 P2 P2 P1 P2 P2 P1 P2
====  ==============================  =====================

(:func:`count_sources`: middle segment j of m copies base middle segment
``(j + (M - m) // 2) mod M`` of M.) Each new segment is a copy of its source (laminate,
type, margins, residual curvature), labelled ``#1`` .. ``#N``; the robot is built by
:meth:`~piezocrawl.robot.Robot.with_segments`.

**What is held fixed** (``fixed.count_holds``): ``"actuator_length"`` (the default:
every copy keeps its source's length, so the strip grows with N, 0.1 m per actuator
for the paper robot) or ``"total_length"`` (every length, margins included, scaled by
the base's total over the copies', so the strip keeps its length and the actuators
shrink). Payloads keep their position as a fraction of the strip's length (x / L), so
masses at the ends stay at the ends and a mass at the centre stays there. The
``[drive]`` on-voltages follow the copies (each actuator gets its source's), its step
time is kept.

**Voltages and gaits follow the copies too.** With ``n_actuators`` given, an actuator
index in a spec (``voltages[N]``, ``gait[K][N]``, ``fixed.voltages``, a gait file's
columns, ``drive.on_voltages[N]``) names an actuator of the *base* robot (1 .. its
count), and every copy of it gets that voltage: :func:`expand_columns`. The paper's
forward gait is then a gait of roles (step 1: right end up; 2: the middle on; 3: left
end up, right end down; 4: the middle off), whatever N; for N = 5 it is the base's own
gait, element for element. A base actuator of which an N-actuator robot has no copy
(#2 and #4 for N = 3) drives nothing there.

Only base robots whose segments are all actuators are counted: a passive segment's
place in a repeated pattern is not obvious.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from ..robot import Drive, Payload, Robot

COUNT = "n_actuators"
"""The parameter's name (``[vary]`` or ``[fixed]``)."""
MAX_ACTUATORS = 40
"""The largest count allowed: 40 paper actuators are a 4 m strip, far past any robot built;
the solver's cost grows with the segment count."""
HOLDS = ("actuator_length", "total_length")
"""What ``fixed.count_holds`` may keep fixed when the count changes."""


def check_count(value, where: str) -> int:
    """``value`` as an actuator count 1 .. :data:`MAX_ACTUATORS`; else a ConfigError."""
    ok = not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)
    if not ok or value != int(value) or not 1 <= value <= MAX_ACTUATORS:
        raise ConfigError(f"{where}: allowed an integer 1 .. {MAX_ACTUATORS} (the actuator "
                          f"count), got {value!r}")
    return int(value)


def check_holds(value, where: str = "fixed.count_holds") -> str:
    if value not in HOLDS:
        raise ConfigError(f"{where}: allowed {' | '.join(HOLDS)}, got {value!r}")
    return value


def count_sources(n_base: int, n: int) -> list[int]:
    """For each segment of the ``n``-segment robot, the base segment it copies (0-based;
    see the module docstring)."""
    n = check_count(n, COUNT)
    if n_base == 1:
        return [0] * n
    if n <= 2:
        return [0, n_base - 1][:n]
    middle, m = n_base - 2, n - 2
    if middle == 0:
        raise ConfigError(f"{COUNT}: the base robot has no middle actuators to repeat, so "
                          f"allowed 1 .. 2, got {n}")
    shift = (middle - m) // 2
    return [0, *(1 + (j + shift) % middle for j in range(m)), n_base - 1]


def with_count(robot: Robot, n: int, holds: str = "actuator_length") -> Robot:
    """The ``n``-actuator robot of the rule (module docstring) built from ``robot``."""
    check_holds(holds)
    passive = [s.label or f"segments[{k + 1}]" for k, s in enumerate(robot.segments)
               if s.kind != "actuator"]
    if passive:
        raise ConfigError(f"{COUNT}: the base robot has passive segments ({', '.join(passive)}); "
                          "the count rule repeats actuators only: give a robot file per count")
    src = count_sources(len(robot.segments), n)
    copies = [robot.segments[s].model_dump() for s in src]
    scale = 1.0
    if holds == "total_length":
        scale = robot.total_length / math.fsum(c["length"] for c in copies)
    segments = []
    for j, c in enumerate(copies):
        if scale != 1.0:
            for key in ("length", "inactive_left", "inactive_right"):
                c[key] *= scale
        segments.append({**{k: v for k, v in c.items() if v is not None}, "label": f"#{j + 1}"})
    built = robot.with_segments(segments, name=f"{robot.name} ({n} actuators)")
    stretch = built.total_length / robot.total_length
    update = {"payloads": [Payload(position=p.position * stretch, mass=p.mass, label=p.label)
                           for p in robot.payloads]}
    if robot.drive is not None:
        update["drive"] = Drive(on_voltages=[robot.drive.on_voltages[s] for s in src],
                                step_time=robot.drive.step_time)
    return built.model_copy(update=update)


def expand_columns(values: np.ndarray, sources) -> np.ndarray:
    """Per-actuator ``values`` of the base robot (last axis) as the counted robot's: each
    copy takes its source's."""
    return np.asarray(values, dtype=float)[..., list(sources)]


def spec_counts(spec) -> tuple[int, ...]:
    """The actuator counts a study spec's rows may have (empty: the base robot's only)."""
    for p in spec.parameters:
        if p.kind == "count":
            return tuple(int(v) for v in p.values)
    return () if spec.fixed[COUNT] is None else (spec.fixed[COUNT],)


def row_sources(spec, settings: dict) -> list[int] | None:
    """The base segment each segment of a row's robot copies (None: no count given)."""
    if settings[COUNT] is None:
        return None
    return count_sources(len(spec.robot_data["segments"]), settings[COUNT])


def check_counts(spec, robot: Robot) -> None:
    """The spec's counts tried on its base ``robot`` (a passive segment, no middle to
    repeat); per-actuator output columns, which a table sizes by the base robot, are
    refused for another count."""
    counts = spec_counts(spec)
    if not counts:
        return
    with_count(robot, max(counts), spec.fixed["count_holds"])
    n = robot.n_actuators
    if "actuator_force_N" in spec.outputs and set(counts) != {n}:
        raise ConfigError(f"outputs: 'actuator_force_N' has one column per actuator of the "
                          f"base robot ({n}); not with {COUNT} = {list(counts)}: ask for "
                          "half_force_N, or sweep each count's robot file")


__all__ = ["COUNT", "HOLDS", "MAX_ACTUATORS", "check_count", "check_holds", "count_sources",
           "check_counts", "expand_columns", "row_sources", "spec_counts", "with_count"]
