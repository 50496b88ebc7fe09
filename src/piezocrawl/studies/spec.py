"""A study's spec: the TOML file ``piezocrawl sweep`` reads (issue #14), validated.

A spec names the base robot, the fixed settings every configuration shares, the
parameters to vary with their ranges, the design that picks the configurations and
the outputs wanted (docs/studies.md has the format and every name)::

    robot = "paper"                       # a preset, or a robot file (relative to the spec)
    design = "grid"                       # grid | random | lhs | sobol
    outputs = ["max_height_m", "asymmetry", "per_cycle_m"]
    [vary]
    "voltages[3]" = { values = [0, 500, 1000] }   # physical volts of actuator #3
    mu = { min = 0.2, max = 0.6, n = 3 }

Every mistake is a :class:`~piezocrawl.errors.ConfigError` naming the field and what
is allowed. The names a parameter may have are :mod:`piezocrawl.studies.parameters`';
the outputs are :mod:`piezocrawl.studies.outputs`'.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..config import PRESETS, preset_path
from ..errors import ConfigError
from .count import check_count
from .outputs import OUTPUTS, check_outputs
from .parameters import FIXED_DEFAULTS, check_fixed, check_indices, parameter_kind

DESIGNS = ("grid", "random", "lhs", "sobol", "saltelli")
TOP_KEYS = ("robot", "design", "samples", "seed", "outputs", "chunk", "fixed", "vary")
RANGE_KEYS = ("values", "min", "max", "n", "log", "unit")
DEFAULT_CHUNK = 1000
"""Configurations per chunk: a chunk is the unit of work, of writing and of resuming."""


@dataclass(frozen=True)
class Parameter:
    """One varied parameter: its name as given, and either a list of values or a range
    (``n`` points for a grid; a continuous range for the random designs)."""

    name: str
    kind: str
    """What it changes (:func:`~piezocrawl.studies.parameters.parameter_kind`)."""
    values: tuple[float, ...] | None = None
    low: float | None = None
    high: float | None = None
    n: int | None = None
    log: bool = False
    unit: str | None = None
    """Robot-file fields only: the unit the values are in (None: SI)."""


@dataclass(frozen=True)
class Spec:
    """A validated spec. ``robot_data`` is the base robot file's parsed TOML (it is what
    robot-file parameters are written into), ``robot_label`` where it came from."""

    robot_label: str
    robot_data: dict
    design: str
    parameters: tuple[Parameter, ...]
    outputs: tuple[str, ...]
    fixed: dict = field(default_factory=dict)
    samples: int | None = None
    seed: int = 0
    chunk: int = DEFAULT_CHUNK
    base_dir: str = "."
    """The spec's directory: relative paths in it (robot, gait) are from there."""

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def digest(self) -> str:
        """What fixes the table: a sweep resumes only into parts of the same digest."""
        text = json.dumps(
            [self.robot_data, self.design, [vars(p) for p in self.parameters], self.outputs,
             self.fixed, self.samples, self.seed, self.chunk],
            sort_keys=True, default=str,
        )
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_spec(path: str | Path) -> Spec:
    """Read and validate a spec file (see the module docstring)."""
    data, base_dir = read_spec_file(path)
    return spec_from_dict(data, base_dir=base_dir)


def read_spec_file(path: str | Path) -> tuple[dict, Path]:
    """A spec file parsed (``SPEC`` not a file, or not TOML: a ``ConfigError``) and its
    directory, which relative paths in it are read from (a sweep's or an optimize spec)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"SPEC: {str(path)!r} is not a file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    return data, path.parent


def spec_from_dict(data: dict, base_dir: str | Path = ".") -> Spec:
    """:func:`load_spec` of a parsed spec."""
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        raise ConfigError(f"spec: unknown field(s) {unknown}; allowed: {', '.join(TOP_KEYS)}")
    label, robot_data = _robot(data.get("robot", "paper"), Path(base_dir))
    design = data.get("design", "grid")
    if design not in DESIGNS:
        raise ConfigError(f"design: allowed {' | '.join(DESIGNS)}, got {design!r}")
    samples = data.get("samples")
    if design == "grid":
        if samples is not None:
            raise ConfigError("samples: only for the random designs (random, lhs, sobol, saltelli)")
    elif not (isinstance(samples, int) and not isinstance(samples, bool) and samples >= 1):
        raise ConfigError(f"samples: design {design!r} needs an integer >= 1, got {samples!r}")
    if design == "saltelli" and samples & (samples - 1):
        raise ConfigError(f"samples: design 'saltelli' needs a power of two (base points), "
                          f"got {samples}")
    seed = _integer(data.get("seed", 0), "seed", 0)
    chunk = _integer(data.get("chunk", DEFAULT_CHUNK), "chunk", 1)
    outputs = check_outputs(data.get("outputs", []))
    fixed = check_fixed(data.get("fixed", {}), base_dir)
    vary = data.get("vary", {})
    if not isinstance(vary, dict) or not vary:
        raise ConfigError("vary: needs at least one parameter, e.g. mu = { min = 0.2, max = 0.6 }")
    params = tuple(_parameter(name, spec, design) for name, spec in vary.items())
    spec = Spec(label, robot_data, design, params, outputs, fixed, samples, seed, chunk,
                str(base_dir))
    check_indices(spec)
    return spec


def _integer(value, name: str, low: int) -> int:
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= low):
        raise ConfigError(f"{name}: allowed an integer >= {low}, got {value!r}")
    return value


def _robot(source, base_dir: Path) -> tuple[str, dict]:
    if not isinstance(source, str):
        raise ConfigError(f"robot: a preset name ({', '.join(PRESETS)}) or a file, got {source!r}")
    if source in PRESETS:
        return f"preset {source!r}", tomllib.loads(preset_path(source).read_text("utf-8"))
    path = Path(source) if Path(source).is_absolute() else base_dir / source
    if not path.is_file():
        raise ConfigError(
            f"robot: {source!r} is neither a preset ({', '.join(PRESETS)}) nor a file"
        )
    try:
        return str(path), tomllib.loads(path.read_text("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"robot: {path}: not valid TOML: {exc}") from None


def _number(value, where: str) -> float:
    try:
        # math.isfinite raises OverflowError on an integer past float's range
        finite = not isinstance(value, bool) and isinstance(value, int | float) and (
            math.isfinite(value)
        )
    except OverflowError:
        finite = False
    if not finite:
        shown = f"an integer of {len(str(value))} digits" if isinstance(value, int) else repr(value)
        raise ConfigError(f"{where}: expected a finite number, got {shown}")
    return float(value)


def _parameter(name: str, spec, design: str) -> Parameter:
    where = f"vary.{name!r}"
    kind = parameter_kind(name)
    if not isinstance(spec, dict):
        raise ConfigError(f"{where}: expected a table such as {{ min = 0, max = 1, n = 5 }}")
    unknown = sorted(set(spec) - set(RANGE_KEYS))
    if unknown:
        raise ConfigError(f"{where}: unknown field(s) {unknown}; allowed: {', '.join(RANGE_KEYS)}")
    unit = spec.get("unit")
    if unit is not None and (kind != "robot" or not isinstance(unit, str)):
        raise ConfigError(f"{where}.unit: only robot-file fields take a unit (a string)")
    log = spec.get("log", False)
    if not isinstance(log, bool):
        raise ConfigError(f"{where}.log: allowed true or false, got {log!r}")
    if kind == "count":
        return _count_parameter(name, spec, where)
    if "values" in spec:
        extra = sorted({"min", "max", "n", "log"} & set(spec))
        if extra:
            raise ConfigError(f"{where}: give either values or min/max, not both ({extra})")
        values = spec["values"]
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{where}.values: expected a non-empty list of numbers")
        vals = tuple(_number(v, f"{where}.values[{k + 1}]") for k, v in enumerate(values))
        return Parameter(name, kind, values=vals, unit=unit)
    if "min" not in spec or "max" not in spec:
        raise ConfigError(f"{where}: needs values = [...] or min and max")
    low, high = _number(spec["min"], f"{where}.min"), _number(spec["max"], f"{where}.max")
    if not low <= high:
        raise ConfigError(f"{where}: min ({low:g}) must not exceed max ({high:g})")
    if log and not low > 0:
        raise ConfigError(f"{where}: log = true needs min > 0, got {low:g}")
    n = spec.get("n")
    if design == "grid":
        n = _integer(n, f"{where}.n (points of the grid)", 1)
    elif n is not None:
        raise ConfigError(f"{where}.n: only for design = 'grid' (samples = N sets the size)")
    return Parameter(name, kind, low=low, high=high, n=n, log=log, unit=unit)


def _count_parameter(name: str, spec: dict, where: str) -> Parameter:
    """``n_actuators``: ``values = [3, 5, 7]`` or ``{ min = 3, max = 9 }``, every integer
    of the range (a grid's points and the random designs' choices; an optimiser's integer
    range), each 1 .. MAX_ACTUATORS."""
    extra = sorted({"n", "log", "unit"} & set(spec))
    if extra:
        raise ConfigError(f"{where}: {extra} not for the actuator count (its values are every "
                          "integer of min .. max, or the listed values)")
    if "values" in spec:
        if {"min", "max"} & set(spec):
            raise ConfigError(f"{where}: give either values or min/max, not both")
        values = spec["values"]
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{where}.values: expected a non-empty list of integers")
        vals = tuple(check_count(v, f"{where}.values[{k + 1}]") for k, v in enumerate(values))
        return Parameter(name, "count", values=tuple(dict.fromkeys(vals)))
    if "min" not in spec or "max" not in spec:
        raise ConfigError(f"{where}: needs values = [...] or min and max (integers)")
    low, high = check_count(spec["min"], f"{where}.min"), check_count(spec["max"], f"{where}.max")
    if not low <= high:
        raise ConfigError(f"{where}: min ({low}) must not exceed max ({high})")
    return Parameter(name, "count", values=tuple(range(low, high + 1)), low=low, high=high)


__all__ = ["DESIGNS", "DEFAULT_CHUNK", "FIXED_DEFAULTS", "OUTPUTS", "Parameter", "Spec",
           "load_spec", "read_spec_file", "spec_from_dict"]
