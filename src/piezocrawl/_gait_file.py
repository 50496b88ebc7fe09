"""Gaits: cyclic voltage sequences, the paper's cycle, and gait files (paper Sec. V).

A :class:`Gait` is one row of physical voltages per step. :func:`paper_gait` builds
the paper's four-step cycle (Fig. 14a) from a robot's ``[drive]`` voltages;
:func:`load_gait` reads a TOML or CSV gait file and reports every problem of the file
at once, one ``field: what`` per line. :func:`piezocrawl.gait.simulate_gait` runs them.
"""

from __future__ import annotations

import csv
import tomllib
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ._validation import format_validation_error
from .errors import ConfigError
from .robot import Robot
from .units import Quantity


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
    return _gait_from_data(data, robot, path, allow_out_of_rating)


def _gait_from_data(data: dict, robot: Robot, path: Path, allow_out_of_rating: bool) -> Gait:
    """The gait a parsed file (TOML or CSV, as a dict) describes, validated."""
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
    return _gait_from_data(data, robot, path, allow_out_of_rating)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
