"""What a study's parameter names mean, and one configuration built from them.

A name in a spec's ``[vary]`` (or a key of its ``[fixed]`` table) is one of:

- ``voltages[N]``: the physical voltage of actuator N (1-based, as the labels #1..#n)
  in the state whose equilibrium is solved, V;
- ``gait[K][N]``: the physical voltage of actuator N in step K of the gait, V;
- ``n_actuators``: the actuator count (an integer 1 .. 40), the robot built from the
  base robot by the rule of :mod:`.count`; with it every actuator index (``voltages[N]``,
  ``gait[K][N]``, ``fixed.voltages``, a gait file's columns) names a *base* actuator,
  and every copy of it takes the voltage;
- a setting (:data:`SETTINGS`): ``mu``, ``mu_static``, ``incline_deg``, ``end_mass``
  (kg at each end), ``mass_factor`` (areal mass factor, :meth:`Robot.scaled`),
  ``residual_curvature`` (1/m on every segment), ``ground_modulus`` (N/m^3, a Winkler
  foundation), ``ground_step`` (m, a step at the centre, right side up);
- any robot-file field by its path, e.g. ``laminates.mfc.layers[3].thickness``,
  ``actuator_types.P2.free_strain_per_volt``, ``segments[2].length``,
  ``drive.on_voltages[3]`` (list indices 1-based; values SI, or in the parameter's
  ``unit``). The robot is validated like a robot file, so a value out of its range
  is the row's error, naming the field.

:func:`build_case` turns the settings of one configuration into a :class:`Case`:
what :func:`~piezocrawl.solver.solve` and :func:`~piezocrawl.gait.simulate_gait` are
given.
"""

from __future__ import annotations

import copy
import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import robot_from_dict
from ..errors import ConfigError
from ..gait import Gait, load_gait, paper_gait
from ..robot import Robot
from .count import (
    COUNT,
    check_count,
    check_counts,
    check_holds,
    expand_columns,
    row_sources,
    with_count,
)
from .grounds import settings_ground

SETTINGS = {
    "mu": (0.0, math.inf, "kinetic friction coefficient, > 0"),
    "mu_static": (0.0, math.inf, "static friction coefficient, >= mu (default: mu)"),
    "incline_deg": (-90.0, 90.0, "ground slope, degrees, > 0: +x uphill"),
    "end_mass": (0.0, math.inf, "point mass at each end, kg, >= 0"),
    "mass_factor": (0.0, math.inf, "factor on every areal mass, > 0"),
    "residual_curvature": (-math.inf, math.inf, "residual curvature of every segment, 1/m"),
    "ground_modulus": (0.0, math.inf, "Winkler foundation modulus, N/m^3, > 0 (0: rigid)"),
    "ground_step": (-math.inf, math.inf, "a step in the ground at the centre, m"),
}
"""Scalar settings: (lowest, highest, what it is). The bounds are open where the
description says > (checked in :func:`build_case`)."""
FIXED_DEFAULTS = {
    "voltages": None,  # zeros
    "masses": (),
    "mu": 0.3,
    "mu_static": None,
    "incline_deg": 0.0,
    "end_mass": 0.0,
    "mass_factor": 1.0,
    "residual_curvature": None,
    "ground": "flat",
    "ground_modulus": 0.0,
    "ground_step": 0.0,
    "gait": "forward",
    "cycles": 2,
    "allow_out_of_rating": False,
    COUNT: None,  # the base robot's
    "count_holds": "actuator_length",
}
"""The ``[fixed]`` keys and their defaults."""
GROUNDS = ("flat", "rig")
ROBOT_FIELDS = frozenset(Robot.model_fields)
_VOLTAGE = re.compile(r"^voltages\[(\d+)\]$")
_GAIT = re.compile(r"^gait\[(\d+)\]\[(\d+)\]$")
_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def parameter_kind(name: str) -> str:
    """``voltage``, ``gait``, ``setting`` or ``robot`` (a robot-file path); else an error."""
    if _VOLTAGE.match(name):
        return "voltage"
    if _GAIT.match(name):
        return "gait"
    if name == COUNT:
        return "count"
    if name in SETTINGS:
        return "setting"
    head = re.split(r"[.\[]", name, maxsplit=1)[0]
    if head in ROBOT_FIELDS and name != head or head in ("width", "gravity"):
        path_tokens(name)
        return "robot"
    raise ConfigError(
        f"vary: unknown parameter {name!r}; allowed: voltages[N], gait[K][N], {COUNT}, "
        f"{', '.join(SETTINGS)}, or a robot-file field path such as "
        "laminates.mfc.layers[3].thickness (fields: " + ", ".join(sorted(ROBOT_FIELDS)) + ")"
    )


def path_tokens(name: str) -> list:
    """``a.b[3].c`` as ``["a", "b", 3, "c"]`` (list indices 1-based as written)."""
    tokens, pos = [], 0
    for m in _TOKEN.finditer(name):
        if m.start() != pos and name[pos:m.start()] != ".":
            break
        tokens.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        pos = m.end()
    if pos != len(name) or not tokens or any(t == 0 for t in tokens if isinstance(t, int)):
        raise ConfigError(f"vary: {name!r} is not a field path like a.b[1].c (indices from 1)")
    return tokens


def set_path(data: dict, name: str, value) -> None:
    """Write ``value`` at the robot-file path ``name`` into ``data`` (parsed TOML)."""
    tokens = path_tokens(name)
    node = data
    for k, token in enumerate(tokens):
        last = k == len(tokens) - 1
        where = name if last else "".join(
            f"[{t}]" if isinstance(t, int) else f".{t}" for t in tokens[: k + 1]
        ).lstrip(".")
        if isinstance(token, int):
            if not isinstance(node, list) or not 1 <= token <= len(node):
                size = len(node) if isinstance(node, list) else 0
                raise ConfigError(f"{where}: index out of range (allowed 1..{size})")
            if last:
                node[token - 1] = value
            else:
                node = node[token - 1]
        elif not isinstance(node, dict):
            raise ConfigError(f"{where}: {tokens[k - 1]!r} is not a table")
        elif last:
            node[token] = value
        else:
            node = node.setdefault(token, {})


def check_fixed(fixed, base_dir) -> dict:
    """The ``[fixed]`` table checked and completed with :data:`FIXED_DEFAULTS`."""
    if not isinstance(fixed, dict):
        raise ConfigError("fixed: expected a table of settings")
    unknown = sorted(set(fixed) - set(FIXED_DEFAULTS))
    if unknown:
        raise ConfigError(
            f"fixed: unknown field(s) {unknown}; allowed: {', '.join(FIXED_DEFAULTS)}"
        )
    out = {**FIXED_DEFAULTS, **fixed}
    if out["ground"] not in GROUNDS:
        raise ConfigError(f"fixed.ground: allowed {' | '.join(GROUNDS)}, got {out['ground']!r}")
    gait = out["gait"]
    if not isinstance(gait, str):
        raise ConfigError("fixed.gait: 'forward', 'backward' or a gait file (TOML or CSV)")
    if gait not in ("forward", "backward"):
        path = Path(gait) if Path(gait).is_absolute() else Path(base_dir) / gait
        if not path.is_file():
            raise ConfigError(f"fixed.gait: {gait!r} is neither forward, backward nor a file")
        out["gait"] = str(path)
    cycles = out["cycles"]
    if not (isinstance(cycles, int) and not isinstance(cycles, bool) and cycles >= 2):
        raise ConfigError(f"fixed.cycles: allowed an integer >= 2 (the last is the steady "
                          f"one), got {cycles!r}")
    if not isinstance(out["allow_out_of_rating"], bool):
        raise ConfigError("fixed.allow_out_of_rating: allowed true or false")
    try:
        out["masses"] = tuple((float(x), float(m)) for x, m in out["masses"])
    except (TypeError, ValueError):
        raise ConfigError("fixed.masses: expected [[position_m, mass_kg], ...]") from None
    if out["voltages"] is not None:
        try:
            out["voltages"] = tuple(float(v) for v in out["voltages"])
        except (TypeError, ValueError):
            raise ConfigError("fixed.voltages: expected a list of physical volts") from None
    for key in SETTINGS:
        if out[key] is not None:
            out[key] = check_setting(key, out[key], f"fixed.{key}")
    if out[COUNT] is not None:
        out[COUNT] = check_count(out[COUNT], f"fixed.{COUNT}")
    check_holds(out["count_holds"])
    return out


def check_setting(key: str, value, where: str) -> float:
    """A setting's value checked against :data:`SETTINGS`."""
    low, high, what = SETTINGS[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{where}: expected a finite number ({what}), got {value!r}")
    strict = key in ("mu", "mass_factor", "mu_static")
    if value < low or value > high or (strict and value <= low):
        raise ConfigError(f"{where}: {value!r} is outside the allowed range ({what})")
    return float(value)


@dataclass(frozen=True)
class Case:
    """One configuration, as the solver and the gait are given it (SI)."""

    robot: Robot
    voltages: np.ndarray
    masses: tuple[tuple[float, float], ...]
    g: float
    """Gravity's normal part on the incline."""
    ground: object | None
    gait: Gait
    mu: float
    mu_static: float | None
    incline_deg: float
    cycles: int
    allow_out_of_rating: bool


def case_settings(fixed: dict, names, values) -> tuple[dict, dict, dict, dict]:
    """The fixed settings with one row's values in: (settings, robot paths, voltages by
    actuator, gait voltages by (step, actuator))."""
    settings, robot_paths, volts, gait = dict(fixed), {}, {}, {}
    for name, value in zip(names, values, strict=True):
        value = float(value)
        if m := _VOLTAGE.match(name):
            volts[int(m.group(1))] = value
        elif m := _GAIT.match(name):
            gait[(int(m.group(1)), int(m.group(2)))] = value
        elif name in SETTINGS:
            settings[name] = check_setting(name, value, name)
        elif name == COUNT:
            settings[COUNT] = check_count(value, name)
        else:
            robot_paths[name] = value
    return settings, robot_paths, volts, gait


ROBOT_CACHE_SIZE = 16
"""Robots :func:`build_robot` keeps per process: building one from its TOML data takes
~25 ms (validation), a chunk of 1000 warm-started solves ~1 s, and every chunk of a
voltage sweep has the same robot."""
_ROBOTS: dict = {}


def build_robot(spec, robot_paths: dict, settings: dict) -> Robot:
    """The base robot with the row's robot-file fields, mass factor and curvature
    (remembered: robots are frozen, so the same inputs give an equal robot)."""
    key = (spec.digest(), tuple(sorted(robot_paths.items())), settings["mass_factor"],
           settings["residual_curvature"], settings[COUNT], settings["count_holds"])
    if key not in _ROBOTS:
        if len(_ROBOTS) >= ROBOT_CACHE_SIZE:
            _ROBOTS.pop(next(iter(_ROBOTS)))
        _ROBOTS[key] = _built_robot(spec, robot_paths, settings)
    return _ROBOTS[key]


def _built_robot(spec, robot_paths: dict, settings: dict) -> Robot:
    data = copy.deepcopy(spec.robot_data)
    units = {p.name: p.unit for p in spec.parameters}
    for name, value in robot_paths.items():
        unit = units.get(name)
        set_path(data, name, value if unit is None else f"{value!r} {unit}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a sweep reaches implausible corners on purpose
        robot = robot_from_dict(data, spec.robot_label)
        if settings[COUNT] is not None:
            robot = with_count(robot, settings[COUNT], settings["count_holds"])
        if settings["mass_factor"] != 1.0:
            robot = robot.scaled(mass_factor=settings["mass_factor"])
        if settings["residual_curvature"] is not None:
            k = settings["residual_curvature"]
            robot = robot.with_residual_curvature([k] * len(robot.segments))
    return robot


def check_indices(spec) -> None:
    """Refuse, when the spec is read, a ``voltages[N]`` or ``gait[K][N]`` whose actuator
    N the base robot does not have, and fixed voltages of the wrong length: every row
    would fail the same way. No ``[vary]`` value can change the actuator count (it is
    the number of actuator segments, and a varied value is a number), so the base robot
    decides for every row; with ``n_actuators`` the indices name the base robot's
    actuators (:mod:`.count`), so the base decides too. The counts are tried on the
    base robot here (a passive segment, no middle to repeat), and per-actuator output
    columns, which the table sizes by the base robot, are refused for another count."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = robot_from_dict(copy.deepcopy(spec.robot_data), spec.robot_label)
    n = robot.n_actuators
    check_counts(spec, robot)
    for p in spec.parameters:
        m = _VOLTAGE.match(p.name) or _GAIT.match(p.name)
        if m:
            _indexed(f"vary.{p.name!r}", int(m.groups()[-1]), n)
    base = spec.fixed["voltages"]
    if base is not None and len(base) != n:
        raise ConfigError(f"fixed.voltages: expected {n} values (one per actuator of "
                          f"{spec.robot_label}), got {len(base)}")


def _indexed(where: str, index: int, size: int) -> int:
    if not 1 <= index <= size:
        raise ConfigError(f"{where}: index {index} out of range (allowed 1..{size})")
    return index - 1


def build_case(spec, names, values) -> Case:
    """The :class:`Case` of one row of the design (``values`` in the order of ``names``)."""
    settings, robot_paths, volts, gait_volts = case_settings(spec.fixed, names, values)
    robot = build_robot(spec, robot_paths, settings)
    src = row_sources(spec, settings)
    n = robot.n_actuators if src is None else len(spec.robot_data["segments"])
    base = settings["voltages"]
    v = np.zeros(n) if base is None else np.array(base, dtype=float)
    if len(v) != n:
        raise ConfigError(f"fixed.voltages: expected {n} values (one per actuator), got {len(v)}")
    for k, value in volts.items():
        v[_indexed(f"voltages[{k}]", k, n)] = value
    if src is not None:
        v = expand_columns(v, src)
    # with a count, the gait is the base robot's, its columns copied (:mod:`.count`)
    gait_robot = robot if src is None else build_robot(spec, robot_paths,
                                                       {**settings, COUNT: None})
    gait = _gait(gait_robot, settings, gait_volts)
    if src is not None and gait is not None:
        gait = Gait(gait.name, expand_columns(gait.states, src), gait.labels)
    lo, hi = -robot.total_length / 2, robot.total_length / 2
    masses = tuple(settings["masses"])
    if src is not None:  # the base robot's positions, kept as fractions of its length
        stretch = robot.total_length / gait_robot.total_length
        masses = tuple((x * stretch, m) for x, m in masses)
    if settings["end_mass"] > 0:
        masses += ((lo, settings["end_mass"]), (hi, settings["end_mass"]))
    ground = settings_ground(settings, robot)
    mu, mu_static = settings["mu"], settings["mu_static"]
    if mu_static is not None and mu_static < mu:
        raise ConfigError(f"mu_static: must be >= mu ({mu:g}), got {mu_static:g}")
    g = robot.gravity * math.cos(math.radians(settings["incline_deg"]))
    return Case(robot, v, masses, g, ground, gait, mu, mu_static, settings["incline_deg"],
                settings["cycles"], settings["allow_out_of_rating"])


def row_voltages(spec, n_actuators: int, values: np.ndarray) -> np.ndarray:
    """(rows, n_actuators) voltages of the rows of ``values`` (one group: the same
    everything else, the count too): the fixed voltages with each row's ``voltages[N]``
    in (with a count: the base robot's, copied to the counted robot's actuators)."""
    count = spec.fixed[COUNT]
    for j, p in enumerate(spec.parameters):
        if p.kind == "count" and len(values):
            count = int(values[0, j])
    src = row_sources(spec, {COUNT: count})
    if src is not None:  # the indices name the base robot's actuators
        n_actuators = len(spec.robot_data["segments"])
    base = spec.fixed["voltages"]
    v = np.zeros(n_actuators) if base is None else np.array(base, dtype=float)
    out = np.tile(v, (len(values), 1))
    for j, name in enumerate(spec.names):
        if m := _VOLTAGE.match(name):
            k = int(m.group(1))
            out[:, _indexed(name, k, n_actuators)] = values[:, j]
    return out if src is None else expand_columns(out, src)


def _gait(robot: Robot, settings: dict, gait_volts: dict) -> Gait | None:
    """The gait with the row's step voltages; None when the robot has none (the gait
    outputs then fail with the reason, the equilibrium ones do not need it)."""
    source = settings["gait"]
    if source not in ("forward", "backward"):  # a gait file: its own errors are the row's
        gait = load_gait(robot, source, allow_out_of_rating=True)
    else:
        try:
            gait = paper_gait(robot, source)
        except ConfigError:
            if gait_volts:
                raise
            return None
    if not gait_volts:
        return gait
    states = gait.states.copy()
    for (k, a), value in gait_volts.items():
        states[_indexed(f"gait[{k}]", k, len(states)), _indexed(f"gait[{k}][{a}]", a,
                                                               robot.n_actuators)] = value
    return Gait(gait.name, states, gait.labels)
