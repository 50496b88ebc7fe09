"""The two things the page asks for, as checked, frozen, picklable requests:
:class:`StateRequest` (one equilibrium) and :class:`GaitRequest` (a gait run), read
from JSON by :func:`state_request` and :func:`gait_request`.

Everything is SI, as in the package: positions in m from the centre, masses in kg,
voltages in V (physical unless ``model`` is set). Voltages are checked against the
robot's ratings here, before a worker sees them: the page has no out-of-rating
override.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass

import numpy as np
from pydantic import ValidationError

from ..errors import ConfigError
from ..gait import Gait, GaitSpec, paper_gait
from ..ground import Foundation, paper_rig, parse_platforms, parse_profile
from . import limits as lim
from .inputs import (
    CLAMPS,
    GROUND_KINDS,
    MODES,
    RobotSource,
    choice,
    known_keys,
    load_source,
    number,
    number_list,
    robot_source,
)
from .limits import RequestError

STATE_KEYS = ("robot", "voltages", "model_voltages", "masses", "clamp", "g", "incline_deg",
              "ground", "samples")
GAIT_KEYS = ("robot", "gait", "mode", "mu", "mu_static", "incline_deg", "cycles", "masses",
             "ground", "step_time", "substeps")


@dataclass(frozen=True)
class StateRequest:
    robot: RobotSource
    voltages: tuple[float, ...]
    """Physical voltages, V (converted from model voltages if those were given)."""
    masses: tuple[tuple[float, float], ...]
    clamp: str | None
    g: float
    """Gravity's component normal to the ground, m/s^2 (g cos(incline))."""
    ground: tuple
    """("flat",), ("rig", stiffness or None), ("platforms", text), ("foundation", K)."""
    samples: int


@dataclass(frozen=True)
class GaitRequest:
    robot: RobotSource
    gait_name: str
    states: tuple[tuple[float, ...], ...]
    labels: tuple[str, ...]
    mode: str
    mu: float
    mu_static: float | None
    incline_deg: float
    cycles: int
    masses: tuple[tuple[float, float], ...]
    ground: tuple
    step_time: float | None
    substeps: int

    def gait(self) -> Gait:
        return Gait(self.gait_name, np.array(self.states, dtype=float), self.labels)


def state_request(data: dict) -> StateRequest:
    """A ``POST /api/state`` body, checked."""
    known_keys(data, STATE_KEYS)
    source = robot_source(data)
    robot, _ = load_source(source)
    volts = _voltages(robot, data)
    g = number(data, "g", *lim.GRAVITY_RANGE, "m/s^2", default=robot.gravity)
    incline = number(data, "incline_deg", *lim.INCLINE_RANGE_DEG, "deg", default=0.0)
    samples = number(data, "samples", *lim.SAMPLE_RANGE, "samples", default=lim.DEFAULT_SAMPLES)
    if samples != int(samples):
        raise RequestError(f"samples: expected a whole number, got {samples:g}", "samples")
    return StateRequest(
        robot=source,
        voltages=volts,
        masses=masses_of(robot, data),
        clamp=choice(data, "clamp", CLAMPS, None),
        g=g * float(np.cos(np.radians(incline))),
        ground=ground_spec(robot, data),
        samples=int(samples),
    )


def _voltages(robot, data: dict) -> tuple[float, ...]:
    """Physical voltages from ``voltages`` or ``model_voltages``, within the ratings."""
    n = robot.n_actuators
    if ("voltages" in data) == ("model_voltages" in data) and n:
        raise RequestError(f"voltages: give voltages (physical) or model_voltages, {n} values",
                           "voltages")
    key = "voltages" if "voltages" in data or not n else "model_voltages"
    given = number_list(data.get(key, []), key, lim.MAX_SEGMENTS)
    if len(given) != n:
        raise RequestError(f"{key}: expected {n} values (one per actuator "
                           f"{', '.join(robot.actuator_labels)}), got {len(given)}", key)
    try:
        volts = robot.model_to_physical(given) if key == "model_voltages" else np.array(given)
        problem = robot.rating_violation(np.asarray(volts, dtype=float), key)
    except ConfigError as exc:
        raise RequestError(str(exc), key) from None
    if problem is not None:
        field = problem.split(" ", 1)[0]
        raise RequestError(problem, field)
    return tuple(float(v) for v in volts)


def masses_of(robot, data: dict) -> tuple[tuple[float, float], ...]:
    """``masses``: ``[[position_m, mass_kg], ...]`` on the strip, at most MAX_MASSES."""
    value = data.get("masses", [])
    if not isinstance(value, list):
        raise RequestError("masses: expected a list of [position_m, mass_kg] pairs", "masses")
    if len(value) > lim.MAX_MASSES:
        raise RequestError(f"masses: at most {lim.MAX_MASSES} masses allowed, got {len(value)}",
                           "masses")
    half = robot.total_length / 2
    out = []
    for k, item in enumerate(value):
        name = f"masses[{k}]"
        if isinstance(item, dict):
            known_keys(item, ("position", "mass"), name + ".")
            pair = [item.get("position"), item.get("mass")]
        else:
            pair = item
        if not isinstance(pair, list) or len(pair) != 2:
            raise RequestError(f"{name}: expected [position_m, mass_kg]", name)
        x = number({"position": pair[0]}, "position", -half, half, "m", where=name + ".")
        m = number({"mass": pair[1]}, "mass", 0.0, lim.MAX_PAYLOAD_KG, "kg", where=name + ".")
        out.append((x, m))
    return tuple(out)


def ground_spec(robot, data: dict) -> tuple:
    """``ground``: ``{"kind": "flat"}``, ``{"kind": "rig", "stiffness": N/m or null}``,
    ``{"kind": "platforms", "text": "START_MM:END_MM[:K],..."}``, ``{"kind":
    "profile", "text": "X_MM:HEIGHT_MM,..."}`` (a rigid piecewise-linear floor, which
    must span the strip) or ``{"kind": "foundation", "modulus": N/m^3}``; checked by
    building it once."""
    spec = data.get("ground", {"kind": "flat"})
    if not isinstance(spec, dict):
        raise RequestError("ground: expected an object with a kind", "ground")
    kind = choice(spec, "kind", GROUND_KINDS, "flat")
    if kind == "flat":
        known_keys(spec, ("kind",), "ground.")
        out: tuple = ("flat",)
    elif kind == "rig":
        known_keys(spec, ("kind", "stiffness"), "ground.")
        out = ("rig", number(spec, "stiffness", *lim.STIFFNESS_RANGE, "N/m", where="ground.",
                             optional=True))
    elif kind in ("platforms", "profile"):
        known_keys(spec, ("kind", "text"), "ground.")
        text = spec.get("text")
        if not isinstance(text, str) or len(text) > 2000:
            form = "START_MM:END_MM[:STIFFNESS]" if kind == "platforms" else "X_MM:HEIGHT_MM"
            raise RequestError(f"ground.text: expected {form},... (at most 2000 "
                               "characters)", "ground.text")
        out = (kind, text)
    else:
        known_keys(spec, ("kind", "modulus"), "ground.")
        out = ("foundation", number(spec, "modulus", *lim.MODULUS_RANGE, "N/m^3",
                                    where="ground."))
    try:
        ground = make_ground(robot, out)
        if kind == "profile":
            ground.check_covers(-robot.total_length / 2, robot.total_length / 2)
            worst = max(abs(h) for h in ground.height)
            if worst > lim.PROFILE_HEIGHT_LIMIT:
                raise ConfigError(f"profile: a height of {worst * 1e3:g} mm is past the "
                                  f"allowed +-{lim.PROFILE_HEIGHT_LIMIT * 1e3:g} mm")
    except ConfigError as exc:
        raise RequestError(f"ground: {exc}", "ground") from None
    return out


def make_ground(robot, spec: tuple):
    """The solver's ``ground`` for a :func:`ground_spec` (None: the rigid flat one)."""
    kind = spec[0]
    if kind == "flat":
        return None
    if kind == "rig":
        actuator = robot.segments[robot.actuator_indices[0]].length if robot.n_actuators else 0
        actuator = actuator or robot.total_length
        # the paper's rig: a 9 cm scale under each 10 cm actuator
        return paper_rig(robot.total_length, actuator, round(0.9 * actuator, 12),
                         stiffness=spec[1])
    if kind == "platforms":
        return parse_platforms(spec[1])
    if kind == "profile":
        return parse_profile(spec[1])
    return Foundation(spec[1])


def gait_request(data: dict) -> GaitRequest:
    """A ``POST /api/gait`` body, checked (a custom gait validated as a gait file is)."""
    known_keys(data, GAIT_KEYS)
    source = robot_source(data)
    robot, _ = load_source(source)
    name, states, labels = _gait(robot, data.get("gait", "forward"))
    mu = number(data, "mu", *lim.MU_RANGE, "", default=0.3)
    mu_static = number(data, "mu_static", mu, lim.MU_RANGE[1], "(>= mu)", optional=True)
    cycles = number(data, "cycles", 1, lim.MAX_CYCLES, "cycles", default=2)
    substeps = number(data, "substeps", 2, 64, "substeps", default=12)
    if cycles != int(cycles) or substeps != int(substeps):
        raise RequestError("cycles, substeps: expected whole numbers", "cycles")
    return GaitRequest(
        robot=source, gait_name=name, states=states, labels=labels,
        mode=choice(data, "mode", MODES, "coulomb"), mu=mu, mu_static=mu_static,
        incline_deg=number(data, "incline_deg", *lim.INCLINE_RANGE_DEG, "deg", default=0.0),
        cycles=int(cycles), masses=masses_of(robot, data), ground=ground_spec(robot, data),
        step_time=number(data, "step_time", *lim.STEP_TIME_RANGE, "s", optional=True),
        substeps=int(substeps),
    )


def _gait(robot, spec) -> tuple[str, tuple, tuple]:
    """``"forward"``, ``"backward"``, ``{"steps": [{"label", "voltages"}, ...]}`` or
    ``{"toml": TEXT}`` / ``{"csv": TEXT}`` (an uploaded gait file)."""
    if spec in ("forward", "backward"):
        try:
            gait = paper_gait(robot, spec)
        except ConfigError as exc:
            raise RequestError(f"gait: {exc}", "gait") from None
        return gait.name, tuple(map(tuple, gait.states.tolist())), gait.labels
    if not isinstance(spec, dict):
        raise RequestError("gait: allowed 'forward', 'backward' or {\"steps\": [...]}", "gait")
    known_keys(spec, ("name", "steps", "toml", "csv"), "gait.")
    data = _gait_file_data(robot, spec) if "steps" not in spec else spec
    if isinstance(data.get("steps"), list) and len(data["steps"]) > lim.MAX_GAIT_STEPS:
        raise RequestError(f"gait.steps: at most {lim.MAX_GAIT_STEPS} steps allowed", "gait.steps")
    try:
        parsed = GaitSpec.model_validate({"name": "custom", **data})
    except ValidationError as exc:  # one line per problem
        lines = [f"{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in exc.errors()]
        raise RequestError("invalid gait:\n  " + "\n  ".join(lines), "gait") from None
    states, labels, problems = [], [], []
    for k, step in enumerate(parsed.steps):
        key = "voltages" if step.voltages is not None else "model_voltages"
        try:
            v = _voltages(robot, {key: [float(x) for x in getattr(step, key)]})
        except RequestError as exc:
            problems.append(f"steps[{k}].{exc}")
            continue
        states.append(v)
        labels.append(step.label or f"step {k + 1}")
    if problems:
        raise RequestError("invalid gait:\n  " + "\n  ".join(problems), "gait")
    return parsed.name, tuple(states), tuple(labels)


def _gait_file_data(robot, spec: dict) -> dict:
    """An uploaded gait file's text as the dict a gait file holds (TOML or CSV)."""
    text = spec.get("toml", spec.get("csv"))
    if not isinstance(text, str) or len(text) > lim.MAX_TOML_CHARS:
        raise RequestError(f"gait: a gait file's text of at most {lim.MAX_TOML_CHARS} "
                           "characters", "gait")
    if "toml" in spec:
        try:
            return tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise RequestError(f"gait: not valid TOML: {exc}", "gait") from None
    rows = [[c.strip() for c in line.split(",")] for line in text.splitlines() if line.strip()]
    expected = [f"V{k + 1}" for k in range(robot.n_actuators)]
    if not rows or rows[0][-len(expected):] != expected or len(rows[0]) > len(expected) + 1:
        raise RequestError(f"gait: CSV header: expected label,{','.join(expected)}", "gait")
    labelled = len(rows[0]) == len(expected) + 1
    steps = []
    for i, row in enumerate(rows[1:], start=2):
        values = row[1:] if labelled else row
        try:
            steps.append({"label": row[0] if labelled else "",
                          "voltages": [float(v) for v in values]})
        except ValueError:
            raise RequestError(f"gait: CSV line {i}: expected numbers in V", "gait") from None
    return {"name": spec.get("name", "uploaded"), "steps": steps}
