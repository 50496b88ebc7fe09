"""Gaits and quasi-static inchworm motion (paper Sec. V; docs/model.md, section 6).

A gait is a cyclic sequence of voltage states. Between two states the voltages
are ramped through substeps; at each substep the exact equilibrium gives the
shape and the contact forces, and a friction rule (:mod:`piezocrawl.friction`)
gives the rigid shift of the strip on top of its shape change:

- ``mode="coulomb"``: Coulomb stick-slip on the exact contact forces (static and
  kinetic coefficients, per segment or as a function of the position along the
  strip, and an incline). The moment the sticking contact lets go is located by
  bisection within its substep.
- ``mode="ideal"``: the paper's rule. The side whose end actuator is raised in the
  step's target state holds the material point of its outermost *ground contact*
  (the raised tip is in the air); with neither or both ends raised the two feet
  move symmetrically.

Every step's ramp is refined (substeps doubled) until the step's motion changes by
less than its share of a stated tolerance on the motion per cycle. The step table
(:class:`StepMotion`) gives the displacement of the tips (the strip's ends), the
feet (material points at the outermost contact on each side), the centre, the slip
of every contact, and the side that holds, derived from which foot did not slip.
"""

from __future__ import annotations

import csv
import math
import tomllib
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from tqdm.auto import tqdm

from .config import format_validation_error
from .energy import supply_energy_per_cycle
from .equilibrium import Equilibrium
from .errors import ConfigError
from .friction import (
    FrictionSpec,
    check_friction,
    contact_samples,
    coulomb_shift,  # noqa: F401  (re-exported: it lived here)
    friction_at,
    outermost_contact,
    stick_slip_shift,
)
from .robot import Robot
from .solver import solve, warm_start
from .units import Quantity
from .vibration import natural_frequencies


# ============================================================================ gaits
class GaitStep(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    label: str = ""
    voltages: list[Quantity("V")] | None = None
    model_voltages: list[Quantity("V")] | None = None

    @model_validator(mode="after")
    def _one(self) -> GaitStep:
        if (self.voltages is None) == (self.model_voltages is None):
            raise ValueError("give exactly one of voltages (physical) or model_voltages")
        return self


class GaitSpec(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = "gait"
    description: str = ""
    steps: list[GaitStep] = Field(min_length=2)


@dataclass(frozen=True)
class Gait:
    """A cyclic sequence of physical voltage states (one row per step)."""

    name: str
    states: np.ndarray
    labels: tuple[str, ...]

    @property
    def n_steps(self) -> int:
        return len(self.states)

    def switched(self) -> np.ndarray:
        """Per actuator: the largest |V| it is switched to in the cycle (0 if never)."""
        v = np.abs(self.states)
        changes = np.abs(np.diff(np.vstack([self.states, self.states[:1]]), axis=0))
        return np.where(changes.max(axis=0) > 0, v.max(axis=0), 0.0)


def paper_gait(
    robot: Robot, direction: str = "forward", on_voltages: Sequence[float] | None = None
) -> Gait:
    """The paper's four-step cycle (Fig. 14a) for a five-actuator robot, or its reverse.

    Forward, step 1: #1 off, #5 on (right end up); 2: #2-#4 on (middle on); 3: #5 off,
    #1 on (left end up); 4: #2-#4 off (middle off). Forward moves towards +x (the
    right). Backward runs the same states in reverse order, so its steps are: middle
    off, left end up, middle on, right end up. A label names what its step switches.
    """
    if robot.n_actuators != 5:
        raise ConfigError("the paper's gait needs a five-actuator robot; give a gait file")
    if on_voltages is None:
        if robot.drive is None:
            raise ConfigError(
                f"robot {robot.name!r} has no [drive] table, so the paper's gait has no "
                "on-voltages: add to the robot file\n  [drive]\n  on_voltages = [...]  "
                f"# {robot.n_actuators} physical voltages, one per actuator, e.g. "
                '"300 V"\nor pass a gait file (--gait FILE; in Python '
                "paper_gait(robot, on_voltages=[...]))"
            )
        on_voltages = robot.drive.on_voltages
    v1, v2, v3, v4, v5 = (float(v) for v in on_voltages)
    s1 = [0, 0, 0, 0, v5]
    s2 = [0, v2, v3, v4, v5]
    s3 = [v1, v2, v3, v4, 0]
    s4 = [v1, 0, 0, 0, 0]
    labels = ["1: right end up", "2: middle on", "3: left end up", "4: middle off"]
    states = [s1, s2, s3, s4]
    if direction == "backward":
        # the steps switch s2 -> s1, s1 -> s4, s4 -> s3, s3 -> s2
        states = [s1, s4, s3, s2]
        labels = ["1: middle off", "2: left end up", "3: middle on", "4: right end up"]
    elif direction != "forward":
        raise ConfigError(f"gait: allowed 'forward', 'backward' or a file, got {direction!r}")
    return Gait(f"paper {direction}", np.array(states, dtype=float), tuple(labels))


def _gait_file_error(source: str, problems: Sequence[str]) -> ConfigError:
    """One error listing every problem of a gait file, one ``field: what`` per line."""
    return ConfigError(f"invalid gait file {source}:\n" + "\n".join(f"  {p}" for p in problems))


def _validation_problems(
    exc: ValidationError, data, robot: Robot, allow_out_of_rating: bool
) -> list[str]:
    """The schema's problems, plus those it cannot see once a step has one.

    Pydantic stops checking a step at its first field error, so a misspelt
    ``voltage`` hides that the step then has no voltages at all; and the number of
    voltages needs the robot. Both are added here so that one run lists every mistake.
    """
    schema = format_validation_error(exc, GaitSpec, "").splitlines()[1:]  # minus its header
    problems = [line.strip() for line in schema]
    steps = data.get("steps") if isinstance(data, dict) else None
    if not isinstance(steps, list):
        return problems
    for k, step in enumerate(steps):
        if not isinstance(step, dict):
            continue
        given = [key for key in ("voltages", "model_voltages") if key in step]
        if not given and not any(p.startswith(f"steps[{k}]: ") for p in problems):
            problems.append(f"steps[{k}]: no voltages: give voltages (physical) or model_voltages")
        for key in given:
            where = f"steps[{k}].{key}"
            values = step[key]
            if isinstance(values, list) and len(values) != robot.n_actuators:
                if not any(p.startswith(where + ":") for p in problems):
                    problems.append(_count_problem(robot, where, len(values)))
        if any(p.startswith(f"steps[{k}]") for p in problems):
            continue
        try:  # a step the schema accepts may still be outside the ratings
            parsed = GaitStep.model_validate(step)
        except ValidationError:
            continue
        problem = _step_voltages(robot, parsed, k, allow_out_of_rating)[1]
        if problem is not None:
            problems.append(problem)
    return problems


def _count_problem(robot: Robot, where: str, count: int) -> str:
    return (
        f"{where}: expected {robot.n_actuators} values (one per actuator "
        f"{', '.join(robot.actuator_labels)}), got {count}"
    )


def _step_voltages(
    robot: Robot, step: GaitStep, k: int, allow_out_of_rating: bool
) -> tuple[np.ndarray | None, str | None]:
    """A step's physical voltages, or what is wrong with them."""
    field_name = f"steps[{k}]." + ("voltages" if step.voltages is not None else "model_voltages")
    given = step.voltages if step.voltages is not None else step.model_voltages
    if len(given) != robot.n_actuators:
        return None, _count_problem(robot, field_name, len(given))
    try:
        if step.voltages is not None:
            v = np.asarray(step.voltages, dtype=float)
            if not allow_out_of_rating:
                robot.check_ratings(v, field=field_name)
        else:
            v = robot.model_to_physical(step.model_voltages)
            if not allow_out_of_rating:
                robot.check_ratings(v, field=field_name + " (as physical voltages)")
    except ConfigError as exc:
        return None, str(exc)
    return v, None


def _gait_from_spec(
    spec: GaitSpec, robot: Robot, source: str, allow_out_of_rating: bool = False
) -> Gait:
    states, labels, problems = [], [], []
    for k, step in enumerate(spec.steps):
        # every step is checked, so that one run reports all of them
        v, problem = _step_voltages(robot, step, k, allow_out_of_rating)
        if problem is not None:
            problems.append(problem)
            continue
        states.append(v)
        labels.append(step.label or f"step {k + 1}")
    if problems:
        raise _gait_file_error(source, problems)
    return Gait(spec.name, np.array(states), tuple(labels))


def load_gait(robot: Robot, source: str | Path, *, allow_out_of_rating: bool = False) -> Gait:
    """``forward`` / ``backward`` (the paper's cycle) or a TOML or CSV gait file.

    Every problem of a file is reported at once, one ``field: what`` per line; a
    voltage outside its actuator's rating is one unless ``allow_out_of_rating``.

    The robot comes first, as in :func:`paper_gait` and :func:`simulate_gait` (the
    old order ``load_gait(source, robot)`` still works, with a DeprecationWarning).
    TOML: ``name = "..."`` and ``[[steps]]`` tables with ``label`` and ``voltages``
    (physical, units allowed) or ``model_voltages``. CSV: a header ``label,V1,...,Vn``
    (label optional), one row per step, physical volts.
    """
    if isinstance(source, Robot) and not isinstance(robot, Robot):
        warnings.warn(
            "load_gait(source, robot) is deprecated: use load_gait(robot, source)",
            DeprecationWarning,
            stacklevel=2,
        )
        robot, source = source, robot
    if isinstance(source, str) and source in ("forward", "backward"):
        return paper_gait(robot, source)
    path = Path(source)
    if not path.is_file():
        raise ConfigError(f"gait: {str(source)!r} is neither 'forward', 'backward' nor a file")
    if path.suffix.lower() == ".csv":
        return _load_csv(path, robot, allow_out_of_rating)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    try:
        spec = GaitSpec.model_validate(data)
    except ValidationError as exc:
        problems = _validation_problems(exc, data, robot, allow_out_of_rating)
        raise _gait_file_error(str(path), problems) from None
    return _gait_from_spec(spec, robot, str(path), allow_out_of_rating)


def _load_csv(path: Path, robot: Robot, allow_out_of_rating: bool = False) -> Gait:
    with path.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    rows = [r for r in rows if any(c.strip() for c in r)]
    if len(rows) < 3:
        raise ConfigError(f"{path}: need a header and at least two steps")
    header = [h.strip() for h in rows[0]]
    n = robot.n_actuators
    expected = [f"V{k + 1}" for k in range(n)]
    has_label = header[:1] == ["label"]
    cols = header[1:] if has_label else header
    if cols != expected:
        want = ",".join((["label"] if has_label else []) + expected)
        raise ConfigError(f"{path}: header: expected {want}, got {','.join(header)}")
    steps = []
    for i, row in enumerate(rows[1:], start=2):
        cells = [c.strip() for c in row]
        label = cells[0] if has_label else ""
        values = cells[1:] if has_label else cells
        if len(values) != n:
            raise ConfigError(f"{path}: line {i}: expected {n} voltages, got {len(values)}")
        steps.append(
            {"label": label, "voltages": [float(v) if _is_number(v) else v for v in values]}
        )
    data = {"name": path.stem, "steps": steps}
    try:
        spec = GaitSpec.model_validate(data)
    except ValidationError as exc:
        problems = _validation_problems(exc, data, robot, allow_out_of_rating)
        raise _gait_file_error(str(path), problems) from None
    return _gait_from_spec(spec, robot, str(path), allow_out_of_rating)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# ============================================================================ motion
@dataclass(frozen=True)
class ContactSlip:
    """How far one ground contact slid during a step."""

    position: float
    """Strip position of the contact (its middle), m from the centre, at the end of the
    step or when it lifted off."""
    side: str
    """'left' or 'right' of the centre."""
    slip: float
    """Net horizontal slip of the contact's material point over the step, m (+x)."""
    path: float
    """Sliding distance, the sum of |slip| over the substeps, m."""
    lifted: bool
    """True if the contact lifted off during the step."""


@dataclass(frozen=True)
class StepMotion:
    """Motion during one step of the gait (m, +x forward), from the start of the step.

    Tips are the strip's ends (in the air when raised); feet are the material points
    at the outermost ground contact on each side at the end of the step.
    """

    label: str
    left_tip: float
    centre: float
    right_tip: float
    left_foot: float
    right_foot: float
    left_foot_position: float
    """Strip position of the left foot, m from the centre."""
    right_foot_position: float
    left_foot_slip: float
    """Sliding distance of the outermost left contact over the step, m."""
    right_foot_slip: float
    contact_slips: tuple[ContactSlip, ...]
    anchor: str
    """The side whose outermost contact does not slip: 'left', 'right', 'both' (no
    contact slips) or 'none'."""
    anchor_slip: float | None
    """Largest sliding distance of a contact on the anchored side, m (None: no anchor)."""
    max_slip: float
    """Largest sliding distance of any contact, m."""
    substeps: int
    """Voltage-ramp substeps the step converged with."""
    substep_change: float
    """Change of the step's motion from half as many substeps, m (nan: not refined)."""
    note: str = ""
    """Why the friction rule could not decide the anchor, if it could not."""

    @property
    def left_end(self) -> float:
        """Deprecated alias of :attr:`left_tip` (the tip, not the foot)."""
        return self.left_tip

    @property
    def right_end(self) -> float:
        """Deprecated alias of :attr:`right_tip`."""
        return self.right_tip

    def summary(self) -> dict:
        return {
            "label": self.label,
            "tips_m": [self.left_tip, self.right_tip],
            "feet_m": [self.left_foot, self.right_foot],
            "centre_m": self.centre,
            "foot_positions_m": [self.left_foot_position, self.right_foot_position],
            "foot_slips_m": [self.left_foot_slip, self.right_foot_slip],
            "anchor": self.anchor,
            "anchor_slip_m": self.anchor_slip,
            "max_slip_m": self.max_slip,
            "contact_slips": [
                {
                    "position_m": c.position,
                    "side": c.side,
                    "slip_m": c.slip,
                    "sliding_distance_m": c.path,
                    "lifted": c.lifted,
                }
                for c in self.contact_slips
            ],
            "substeps": self.substeps,
            "note": self.note,
        }


@dataclass(frozen=True)
class GaitResult:
    """What :func:`simulate_gait` found: the step table of the first cycle, the motion
    per cycle, trajectories after every step, and the run's warnings.

    The walking motion is the steady cycle's, :attr:`steady_per_cycle` and
    :attr:`speed`; :attr:`per_cycle` is the mean over the cycles run, which includes
    the first cycle's start from rest.
    """

    gait: Gait
    mode: str
    cycles: int
    step_time: float
    steps: tuple[StepMotion, ...]
    """Motion of every step of the first cycle."""
    per_cycle: float
    """Displacement of the centre per cycle, mean over the cycles run (the first one,
    which starts at rest, included), m. The walking motion per cycle is
    :attr:`steady_per_cycle`."""
    trajectory_time: np.ndarray
    trajectory_left_tip: np.ndarray
    trajectory_centre: np.ndarray
    trajectory_right_tip: np.ndarray
    trajectory_left_foot: np.ndarray
    """Horizontal position of the outermost left contact after each step, m. It jumps
    (by centimetres) when that contact moves to another place on the strip, e.g. a
    tip landing; the steps' ``left_foot`` say how its material point moved."""
    trajectory_right_foot: np.ndarray
    energy_per_cycle: float | None
    natural_frequencies: dict
    warnings: tuple[str, ...]
    equilibria: tuple[Equilibrium, ...] = field(repr=False, default=())
    """The equilibrium at the end of each step of the first cycle."""
    slides_down: bool = False
    substep_tolerance: float = math.nan
    """Requested bound on the substep error of the per-cycle motion, m (nan: fixed
    substeps)."""
    substep_error: float = math.nan
    """Reached: the change of the per-cycle motion at the last substep refinement, m."""
    simulated_cycles: int = 0
    """Cycles actually simulated; the rest repeat the last one (same shape and
    friction state at its start)."""
    robot_name: str = ""
    """Name of the robot (its preset or file's ``name``), for titles and reports."""
    incline_deg: float = 0.0
    """Ground slope the gait ran on, degrees (> 0: +x uphill)."""
    beyond_static_friction: bool = False
    """Ideal mode: the incline is steeper than static friction can hold the robot at
    rest (tan theta > the contact-force-weighted mu_static), which ideal anchoring
    assumes away (Coulomb mode slides down instead: :attr:`slides_down`)."""

    @property
    def cycle_time(self) -> float:
        """Duration of one cycle, s."""
        return self.gait.n_steps * self.step_time

    @property
    def steady_per_cycle(self) -> float:
        """Displacement of the centre in the last cycle, m (nan if the robot slides down).

        After the first cycle (which starts at rest) the cycles repeat, so this is the
        walking motion per cycle; :attr:`repeats` says whether the run saw a cycle
        repeat. :attr:`per_cycle` is the mean over the cycles run, first included.
        """
        if self.slides_down:
            return math.nan
        n = self.gait.n_steps
        return float(self.trajectory_centre[-1] - self.trajectory_centre[-1 - n])

    @property
    def repeats(self) -> bool:
        """Whether the last cycle is known to repeat: a cycle started in the same shape
        and friction state as the one before it, so every later cycle is the same."""
        return not self.slides_down and self.simulated_cycles < self.cycles

    @property
    def speed(self) -> float:
        """Walking speed, m/s: the steady (last) cycle's motion over the cycle time.

        The mean over the cycles run would mix in the first cycle's start from rest;
        it is ``per_cycle / cycle_time``.
        """
        return self.steady_per_cycle / self.cycle_time

    @property
    def trajectory_left_end(self) -> np.ndarray:
        """Deprecated alias of :attr:`trajectory_left_tip`."""
        return self.trajectory_left_tip

    @property
    def trajectory_right_end(self) -> np.ndarray:
        """Deprecated alias of :attr:`trajectory_right_tip`."""
        return self.trajectory_right_tip

    def summary(self) -> dict:
        def finite(x):
            return None if x is None or not math.isfinite(x) else float(x)

        return {
            "gait": self.gait.name,
            "mode": self.mode,
            "cycles": self.cycles,
            "simulated_cycles": self.simulated_cycles,
            "step_time_s": self.step_time,
            "steps": [s.summary() for s in self.steps],
            "robot": self.robot_name,
            "incline_deg": self.incline_deg,
            "per_cycle_m": None if self.slides_down else self.per_cycle,
            "steady_per_cycle_m": None if self.slides_down else self.steady_per_cycle,
            "steady_cycle_repeats": self.repeats,
            "speed_m_s": None if self.slides_down else self.speed,
            "substep_tolerance_m": finite(self.substep_error),
            "substep_tolerance_requested_m": finite(self.substep_tolerance),
            "energy_per_cycle_J": self.energy_per_cycle,
            "natural_frequency_Hz": self.natural_frequencies,
            "slides_down": self.slides_down,
            "beyond_static_friction": self.beyond_static_friction,
            "warnings": list(self.warnings),
        }


def _end_raised(robot: Robot, state: np.ndarray) -> tuple[bool, bool]:
    # per segment, not per piece: an end actuator's inactive margin does not curl
    kappa = robot.segment_natural_curvature(state, allow_out_of_rating=True)
    return bool(kappa[0] > 0), bool(kappa[-1] > 0)


def _passive_ends(robot: Robot) -> list[str]:
    seg = set(int(k) for k in robot.table.actuator_segments)
    return [side for side, k in (("left", 0), ("right", len(robot.segments) - 1)) if k not in seg]


# the default ramp: substeps per step to start from, and the most refinement allowed
DEFAULT_SUBSTEPS = 12
MAX_SUBSTEPS = 768
DEFAULT_TOLERANCE = 0.5e-6
# a contact is the same one in the next substep if it moved along the strip by less
# than this fraction of the strip's length (contacts are >~ 10 cm apart)
_MATCH_FRACTION = 0.05
# a foot holds if it slid less than this fraction of the step's largest slip
_HOLD_FRACTION = 0.05
# pieces a flat contact region is sampled in for friction
_PER_FLAT = 8


@dataclass
class _State:
    """What one substep hands to the next: position, shape and friction history."""

    u: float
    eq: Equilibrium
    older: Equilibrium | None
    held_at: float | None
    at_rest: bool


@dataclass
class _StepRun:
    end: _State
    motion: np.ndarray
    """centre, left tip, right tip, left foot, right foot (m)."""
    feet_at: tuple[float, float]
    foot_slip: tuple[float, float]
    tracks: list
    substeps: int
    slides: bool = False


@dataclass(frozen=True)
class _Context:
    robot: Robot
    mode: str
    mu: FrictionSpec
    mu_static: FrictionSpec
    push: float
    g_normal: float
    masses: object
    raised: tuple[tuple[bool, bool], ...]
    passive: tuple[str, ...]
    event_tolerance: float
    """A friction event is located when it changes a step's motion by more than this
    (m, shared among the substeps)."""


def _samples(eq: Equilibrium):
    """Contact samples, the index of each one's contact in ``eq.contacts``, and which
    samples lie inside a flat region (not at its edges)."""
    s, n = contact_samples(eq, per_flat=_PER_FLAT)
    owner, inner = [], []
    for k, c in enumerate(eq.contacts):
        flat = c.kind == "flat"  # contact_samples: the inner pieces, then the 2 edges
        owner += [k] * (_PER_FLAT + 2 if flat else 1)
        inner += [True] * _PER_FLAT + [False] * 2 if flat else [True]
    return s, n, np.array(owner, dtype=int), np.array(inner, dtype=bool)


def _ideal_shift(ctx: _Context, k: int, prev: Equilibrium, eq: Equilibrium) -> float:
    """The paper's rule: the raised side's outermost ground contact holds.

    With neither or both ends raised (or an end the rule cannot judge) the two feet
    move symmetrically.
    """
    raised_l, raised_r = ctx.raised[k]
    sides = []
    if raised_l != raised_r and not ctx.passive:
        sides = ["left" if raised_l else "right"]
    else:
        sides = ["left", "right"]
    s = np.array([outermost_contact(eq, side) for side in sides])
    d = eq.horizontal_position(s) - prev.horizontal_position(s)
    return -float(np.mean(d))


def _held_index(s, owner, inner, held_at, length) -> int | None:
    """The sample standing for the contact that stuck before, if it still touches.

    A flat region's inner samples stand for it: they lie on the ground before and
    after, so they share one displacement; an edge may just have touched down.
    """
    if held_at is None or s.size == 0:
        return None
    i = int(np.argmin(np.abs(s - held_at)))
    if abs(s[i] - held_at) > _MATCH_FRACTION * length:
        return None  # that contact lifted off
    same = (owner == owner[i]) & inner
    return int(np.argmin(np.where(same, np.abs(s - held_at), np.inf)))


def _update_tracks(tracks, eq, slip, owner, length):
    """Add one substep's slip of every contact to the contact it continues."""
    alive = [t for t in tracks if not t["lifted"]]
    pieces = []
    for k, c in enumerate(eq.contacts):
        v = slip[owner == k]
        pieces.append((0.5 * (c.x_start + c.x_end), float(v[np.argmax(np.abs(v))])))
    pairs = sorted(
        (abs(p[0] - t["s"]), i, j) for i, p in enumerate(pieces) for j, t in enumerate(alive)
    )
    used_p, used_t = set(), set()
    for dist, i, j in pairs:
        if dist > _MATCH_FRACTION * length or i in used_p or j in used_t:
            continue
        used_p.add(i)
        used_t.add(j)
        t = alive[j]
        t["s"], t["net"], t["path"] = (
            pieces[i][0],
            t["net"] + pieces[i][1],
            t["path"] + abs(pieces[i][1]),
        )
    for j, t in enumerate(alive):
        if j not in used_t:
            t["lifted"] = True
    for i, (pos, v) in enumerate(pieces):
        if i not in used_p:
            tracks.append({"s": pos, "net": v, "path": abs(v), "lifted": False})


def _equilibrium_at(ctx: _Context, f: Fraction, a, b, prev, older, cache) -> Equilibrium:
    eq = cache.get(f)
    if eq is None:
        eq = solve(
            ctx.robot,
            a + (b - a) * float(f),
            masses=ctx.masses,
            g=ctx.g_normal,
            initial=warm_start(older, prev),
            allow_out_of_rating=True,
        )
        cache[f] = eq
    return eq


def _increment(ctx: _Context, k: int, state: _State, eq: Equilibrium):
    """One quasi-static increment from ``state`` to the shape ``eq``.

    Returns the shift, the contact samples' slips and owners, the new friction
    history, and whether a friction event happened (the group that stuck lets go or
    lifts off), which the caller locates by bisection.
    """
    prev = state.eq
    s, N, owner, inner = _samples(eq)
    d = eq.horizontal_position(s) - prev.horizontal_position(s)
    if ctx.mode == "ideal":
        du = _ideal_shift(ctx, k, prev, eq)
        return du, d, owner, s, None, False, False, du
    held = _held_index(s, owner, inner, state.held_at, ctx.robot.total_length)
    r = stick_slip_shift(
        d,
        N,
        friction_at(ctx.mu, ctx.robot, s, "mu"),
        friction_at(ctx.mu_static, ctx.robot, s, "mu_static"),
        ctx.push,
        held=held,
        at_rest=state.at_rest,
    )
    held_at = None
    if r.held is not None:
        # remember an inner sample of the contact that sticks (see _held_index)
        same = (owner == owner[r.held]) & inner & r.sticking
        held_at = float(s[int(np.argmax(same))] if np.any(same) else s[r.held])
    moved_on = held is None or r.held is None or owner[r.held] != owner[held]
    event = state.held_at is not None and not r.kept and moved_on
    kept_shift = -float(d[held]) if held is not None else r.shift
    return r.shift, d, owner, s, held_at, event, not math.isfinite(r.shift), kept_shift


# a friction event (the sticking contact lets go) is located to within this fraction
# of a substep: it is what limits the accuracy of the motion, not the substeps
_EVENT_BISECTIONS = 8


def _run_step(ctx: _Context, k: int, start: _State, a, b, n: int, cache: dict) -> _StepRun:
    """Ramp the voltages from ``a`` to ``b`` in ``n`` substeps from ``start``.

    A substep in which the sticking contact lets go is bisected until the moment it
    does is known to 1/2^_EVENT_BISECTIONS of a substep. ``cache`` maps ramp
    fractions to equilibria, so refining reuses every solve.
    """
    length = ctx.robot.total_length
    state = start
    tracks = [
        {"s": 0.5 * (c.x_start + c.x_end), "net": 0.0, "path": 0.0, "lifted": False}
        for c in start.eq.contacts
    ]
    foot_slip = [0.0, 0.0]
    f0 = Fraction(0)
    finest = Fraction(1, n * 2**_EVENT_BISECTIONS)
    for j in range(1, n + 1):
        target = Fraction(j, n)
        while f0 < target:
            f1 = target
            eq = _equilibrium_at(ctx, f1, a, b, state.eq, state.older, cache)
            out = _increment(ctx, k, state, eq)
            at_stake = abs(out[0] - out[7]) if out[5] else 0.0
            if at_stake > ctx.event_tolerance / n or out[6]:
                # the contact that stuck lets go (or the robot slides) in (f0, f1]:
                # bisect for the moment until placing it wrongly within the bracket
                # could cost no more than the event tolerance (the motion at stake
                # scales with the bracket)
                lo_f, hi_f = f0, f1
                width = f1 - f0
                precise = ctx.event_tolerance
                while hi_f - lo_f > finest and (
                    out[6] or at_stake * float((hi_f - lo_f) / width) > precise
                ):
                    mid = lo_f + (hi_f - lo_f) / 2
                    trial = _increment(
                        ctx, k, state, _equilibrium_at(ctx, mid, a, b, state.eq, None, cache)
                    )
                    if trial[5] or trial[6]:
                        hi_f = mid
                    else:
                        lo_f = mid
                f1 = lo_f if lo_f > f0 else hi_f
                eq = _equilibrium_at(ctx, f1, a, b, state.eq, state.older, cache)
                out = _increment(ctx, k, state, eq)
            du, d, owner, s, held_at, event, slides, _ = out
            if slides:
                return _StepRun(state, np.full(5, np.nan), (0.0, 0.0), (0.0, 0.0), [], n, True)
            slip = du + d
            _update_tracks(tracks, eq, slip, owner, length)
            foot_slip[0] += abs(float(slip[np.argmin(s)]))
            foot_slip[1] += abs(float(slip[np.argmax(s)]))
            state = _State(state.u + du, eq, state.eq, held_at, False)
            f0 = f1
    prev, u = state.eq, state.u
    lo, hi = prev.x_range
    feet = (outermost_contact(prev, "left"), outermost_contact(prev, "right"))
    pts = np.array([lo, hi, *feet])
    moved = (u + prev.horizontal_position(pts)) - (start.u + start.eq.horizontal_position(pts))
    motion = np.array([u - start.u, moved[0], moved[1], moved[2], moved[3]])
    return _StepRun(state, motion, feet, tuple(foot_slip), tracks, n)


def _converged_step(ctx, k, start, a, b, substeps, share, max_substeps, cache):
    """Refine a step's ramp until its motion changes by no more than ``share`` (the
    step's part of the tolerance) from half as many substeps.

    The first comparison is ``substeps`` against ``substeps // 2`` (the coarse run's
    equilibria are among the fine run's, so it costs no solves); then the substeps
    double. Returns the run and the last change (nan if ``share`` is None: no
    refinement, ``substeps`` as given). ``cache`` holds the step's equilibria by ramp
    fraction (the same in every cycle).
    """
    if share is None:
        return _run_step(ctx, k, start, a, b, substeps, cache), math.nan
    n = max(substeps // 2, 1)
    run = _run_step(ctx, k, start, a, b, n, cache)
    change = math.inf
    while n < max_substeps:
        n = substeps if n < substeps else 2 * n
        fine = _run_step(ctx, k, start, a, b, n, cache)
        if run.slides and fine.slides:
            change = 0.0
        elif run.slides or fine.slides:
            change = math.inf
        else:
            change = float(np.max(np.abs(fine.motion - run.motion)))
        run = fine
        if change <= share:
            break
    return run, change


def _anchor(run: _StepRun, still: float) -> tuple[str, float | None, float]:
    """The side whose foot did not slip, the largest slip on that side, the largest slip.

    A foot holds if it slid less than ``still`` (m) or than a small fraction of the
    other foot's slip; a foot that rolls on or off the ground does not slip.
    """
    paths = [t["path"] for t in run.tracks]
    largest = max(paths, default=0.0)
    left, right = run.foot_slip
    bound = max(still, _HOLD_FRACTION * max(left, right))
    hold_l, hold_r = left <= bound, right <= bound
    name = "both" if hold_l and hold_r else "left" if hold_l else "right" if hold_r else "none"
    if name in ("left", "right"):
        side = [t["path"] for t in run.tracks if (t["s"] < 0) == (name == "left")]
        return name, max(side, default=0.0), largest
    return name, (largest if name == "both" else None), largest


def _step_motion(label: str, run: _StepRun, change: float, note: str, still: float) -> StepMotion:
    anchor, anchor_slip, largest = _anchor(run, still)
    centre, lt, rt, lf, rf = (float(v) for v in run.motion)
    slips = tuple(
        ContactSlip(
            position=float(t["s"]),
            side="left" if t["s"] < 0 else "right",
            slip=float(t["net"]),
            path=float(t["path"]),
            lifted=bool(t["lifted"]),
        )
        for t in sorted(run.tracks, key=lambda t: t["s"])
    )
    return StepMotion(
        label=label,
        left_tip=lt,
        centre=centre,
        right_tip=rt,
        left_foot=lf,
        right_foot=rf,
        left_foot_position=float(run.feet_at[0]),
        right_foot_position=float(run.feet_at[1]),
        left_foot_slip=float(run.foot_slip[0]),
        right_foot_slip=float(run.foot_slip[1]),
        contact_slips=slips,
        anchor=anchor,
        anchor_slip=anchor_slip,
        max_slip=float(largest),
        substeps=run.substeps,
        substep_change=float(change),
        note=note,
    )


def _same_start(x: _State, y: _State, length: float) -> bool:
    """Whether two cycle starts evolve alike: the shape is the gait's last state in
    both, so only the friction history can differ."""
    if x.at_rest != y.at_rest or (x.held_at is None) != (y.held_at is None):
        return False
    return x.held_at is None or abs(x.held_at - y.held_at) <= 1e-9 * length


def simulate_gait(
    robot: Robot,
    gait: Gait,
    *,
    cycles: int = 1,
    mode: str = "coulomb",
    mu: FrictionSpec = 0.3,
    mu_static: FrictionSpec | None = None,
    incline_deg: float = 0.0,
    step_time: float | None = None,
    substeps: int = DEFAULT_SUBSTEPS,
    tolerance: float | None = DEFAULT_TOLERANCE,
    max_substeps: int = MAX_SUBSTEPS,
    masses=(),
    allow_out_of_rating: bool = False,
    capacitances: Sequence[float] | None = None,
    progress: bool = False,
) -> GaitResult:
    """Run ``cycles`` of ``gait`` quasi-statically. See the module docstring.

    Parameters
    ----------
    mode
        ``"coulomb"``: stick-slip friction on the exact contact forces
        (:mod:`piezocrawl.friction`); ``"ideal"``: the paper's anchoring (the raised
        side's outermost ground contact holds).
    mu, mu_static
        Kinetic and static friction coefficients (> 0, ``mu_static >= mu``; None: the
        kinetic one): numbers, one value per segment, or callables of the position
        along the strip.
    incline_deg
        Ground slope; > 0 means +x points uphill.
    substeps
        Voltage-ramp substeps per step: the first refinement compares them with half
        as many (with ``tolerance=None``, exactly these).
    tolerance
        Bound on the substep error of the motion per cycle, m: every step's ramp is
        refined (substeps doubled, up to ``max_substeps``) until the step's motion
        changes by at most ``tolerance / n_steps``. None: ``substeps`` as given.
    progress
        Show a progress bar (stderr) over the steps simulated.

    Notes
    -----
    A cycle whose start has the same shape (the gait's last state) and the same
    friction state (the same contact sticking, or none) as the previous cycle's start
    repeats that cycle exactly, since friction coefficients move with the strip and
    the incline is uniform: it is not simulated again but reused, shifted by one
    cycle's motion. In ideal mode every cycle repeats the first; in Coulomb mode the
    first cycle starts at rest and the second usually repeats from then on.
    """
    if mode not in ("coulomb", "ideal"):
        raise ConfigError(f"mode: allowed 'coulomb' or 'ideal', got {mode!r}")
    if not (isinstance(cycles, int) and cycles >= 1):
        raise ConfigError(f"cycles: allowed a whole number >= 1, got {cycles!r}")
    if not (math.isfinite(incline_deg) and -90 < incline_deg < 90):
        raise ConfigError(f"incline_deg: allowed -90 < angle < 90, got {incline_deg}")
    if not (isinstance(substeps, int) and substeps >= 1):
        raise ConfigError(f"substeps: allowed a whole number >= 1, got {substeps!r}")
    if not (isinstance(max_substeps, int) and max_substeps >= substeps):
        raise ConfigError(
            f"max_substeps: allowed a whole number >= substeps ({substeps}), got {max_substeps!r}"
        )
    if tolerance is not None and not (math.isfinite(tolerance) and tolerance > 0):
        raise ConfigError(f"tolerance: allowed > 0 m per cycle or None, got {tolerance}")
    if step_time is None:
        step_time = robot.drive.step_time if robot.drive is not None else 5.0
    if not (math.isfinite(step_time) and step_time > 0):
        raise ConfigError(f"step_time: allowed > 0 s, got {step_time}")
    if not allow_out_of_rating:
        for k, st in enumerate(gait.states):
            robot.check_ratings(st, field=f"gait.states[{k}]")
    if mu_static is None:
        mu_static = mu
    theta = math.radians(incline_deg)
    g_normal = robot.gravity * math.cos(theta)  # the equilibria carry gravity's normal part
    lo, hi = -robot.total_length / 2, robot.total_length / 2
    rest = solve(robot, gait.states[-1], masses=masses, g=g_normal, allow_out_of_rating=True)
    s_rest, n_rest = contact_samples(rest)
    check_friction(robot, mu, mu_static, np.concatenate([s_rest, np.linspace(lo, hi, 101)]))
    n = gait.n_steps
    notes: list[str] = []
    passive = tuple(_passive_ends(robot)) if mode == "ideal" else ()
    raised = tuple(_end_raised(robot, gait.states[k]) for k in range(n))
    if passive:
        notes.append(
            f"ideal anchoring: the {' and '.join(passive)} end segment is passive, so the "
            "paper's rule (the side whose end actuator is raised holds) cannot decide; "
            "both feet move symmetrically instead"
        )
    # the weight's pull down the slope, W sin(theta); ``weight`` is already W cos(theta)
    # because the equilibria carry the normal component of gravity only
    push = rest.weight * math.tan(theta)
    beyond_static = False
    if mode == "ideal" and theta != 0:
        mu_s_mean = float(
            np.sum(friction_at(mu_static, robot, s_rest, "mu_static") * n_rest) / np.sum(n_rest)
        )
        beyond_static = abs(math.tan(theta)) > mu_s_mean
        if beyond_static:
            notes.append(
                f"the robot would slide down the {incline_deg:g} deg incline: static "
                f"friction cannot hold it at rest (tan {incline_deg:g} deg = "
                f"{abs(math.tan(theta)):.3g} > mu_static = {mu_s_mean:.3g}); ideal "
                "anchoring assumes it holds"
            )
    share = None if tolerance is None else tolerance / n
    event_tolerance = 0.25 * (DEFAULT_TOLERANCE if tolerance is None else tolerance) / n
    ctx = _Context(
        robot, mode, mu, mu_static, push, g_normal, masses, raised, passive, event_tolerance
    )

    state = _State(0.0, rest, None, None, True)
    times, centre = [0.0], [0.0]

    def record(st: _State, feet: tuple[float, float]):
        h = st.eq.horizontal_position(np.array([lo, hi, *feet]))
        tips_l.append(st.u + h[0])
        tips_r.append(st.u + h[1])
        feet_l.append(st.u + h[2])
        feet_r.append(st.u + h[3])
        centre.append(st.u)

    tips_l, tips_r, feet_l, feet_r = [], [], [], []
    record(state, (outermost_contact(rest, "left"), outermost_contact(rest, "right")))
    centre.pop()  # ``record`` appends the centre; the first one is already there
    first_cycle, eqs = [], []
    slides = False
    errors: list[float] = []
    starts: list[_State] = []
    simulated = 0
    caches: list[dict] = [{} for _ in range(n)]
    bar = tqdm(total=cycles * n, unit="step", desc=gait.name, disable=not progress, leave=False)
    try:
        for cyc in range(cycles):
            if starts and _same_start(state, starts[-1], robot.total_length):
                break
            starts.append(state)
            cycle_error = 0.0
            for k in range(n):
                a, b = gait.states[k - 1], gait.states[k]
                run, change = _converged_step(
                    ctx, k, state, a, b, substeps, share, max_substeps, caches[k]
                )
                if run.slides:
                    slides = True
                    break
                state = run.end
                cycle_error += change
                times.append(times[-1] + step_time)
                record(state, run.feet_at)
                if cyc == 0:
                    note = ""
                    if passive:
                        note = "ideal rule undecided: passive end segment"
                    elif mode == "ideal" and raised[k][0] == raised[k][1]:
                        note = (
                            "ideal rule: both ends raised"
                            if raised[k][0]
                            else "ideal rule: neither end raised"
                        ) + ", the feet move symmetrically"
                    first_cycle.append(
                        _step_motion(gait.labels[k], run, change, note, 4 * event_tolerance)
                    )
                    eqs.append(state.eq)
                bar.update(1)
            if slides:
                break
            errors.append(cycle_error)
            simulated += 1
        if not slides and simulated < cycles:
            # the cycles left repeat the last one simulated, shifted by its motion
            for series in (centre, tips_l, tips_r, feet_l, feet_r):
                last = np.array(series[-n - 1 :])
                for c in range(cycles - simulated):
                    series.extend((last[1:] + (c + 1) * (last[-1] - last[0])).tolist())
            t_last = times[-1]
            times.extend((t_last + step_time * np.arange(1, n * (cycles - simulated) + 1)).tolist())
            bar.update(n * (cycles - simulated))
    finally:
        bar.close()
    if slides:
        mu_k_txt = _coefficient_text(mu)
        mu_s_txt = _coefficient_text(mu_static)
        notes.append(
            f"the robot slides down the {incline_deg:g} deg incline: friction cannot hold "
            f"it (tan {incline_deg:g} deg = {abs(math.tan(theta)):.3g}; a robot at rest "
            f"starts sliding above mu_static = {mu_s_txt}, and once it slips it keeps "
            f"sliding above mu = {mu_k_txt})"
        )
    reached = max(errors) if errors else math.nan
    if tolerance is not None and errors and not reached <= tolerance:
        notes.append(
            f"substeps: the motion per cycle did not converge to {tolerance * 1e6:g} um "
            f"within {max_substeps} substeps per step (last change {reached * 1e6:.3g} um)"
        )
    f_nat = natural_frequencies(robot, masses=masses)
    step_rate = 1.0 / step_time
    f_min = min(f_nat.values())
    if step_rate > 0.1 * f_min:
        notes.append(
            f"step rate {step_rate:.3g} Hz is more than a tenth of the lowest natural "
            f"frequency ({f_min:.3g} Hz): the quasi-static model may not hold (the paper "
            "saw dynamics above ~1 Hz cycling)"
        )
    caps = capacitances
    if caps is None:
        caps = [robot.actuator_type(k).capacitance for k in range(robot.n_actuators)]
    energy = None
    if all(c is not None for c in caps):
        energy = supply_energy_per_cycle(caps, gait.states)
    per_cycle = (centre[-1] - centre[0]) / cycles if not slides else math.nan
    for w_ in dict.fromkeys(notes):
        warnings.warn(w_, RuntimeWarning, stacklevel=2)
    return GaitResult(
        gait=gait,
        mode=mode,
        cycles=cycles,
        step_time=float(step_time),
        steps=tuple(first_cycle),
        per_cycle=float(per_cycle),
        trajectory_time=np.array(times),
        trajectory_left_tip=np.array(tips_l),
        trajectory_centre=np.array(centre),
        trajectory_right_tip=np.array(tips_r),
        trajectory_left_foot=np.array(feet_l),
        trajectory_right_foot=np.array(feet_r),
        energy_per_cycle=energy,
        natural_frequencies=f_nat,
        warnings=tuple(dict.fromkeys(notes)),
        equilibria=tuple(eqs),
        slides_down=slides,
        substep_tolerance=math.nan if tolerance is None else float(tolerance),
        substep_error=float(reached) if tolerance is not None else math.nan,
        simulated_cycles=simulated,
        robot_name=robot.name,
        incline_deg=float(incline_deg),
        beyond_static_friction=beyond_static,
    )


def _coefficient_text(mu: FrictionSpec) -> str:
    if callable(mu):
        return "mu(s)"
    if np.ndim(mu) == 0:
        return f"{float(mu):g}"
    return "(" + ", ".join(f"{float(v):g}" for v in mu) + ")"
