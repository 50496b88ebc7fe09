"""The spec of ``piezocrawl optimize``: a sweep spec with an objective, a robustness set
and an optimiser's budget (issue #14), validated.

It extends the sweep spec (:mod:`.spec`, docs/studies.md): the same ``robot``,
``[fixed]`` and ``[vary]`` (ranges ``{ min, max }``, optionally ``log = true`` and a
robot-file field's ``unit``; or ``values = [...]``, a categorical choice), plus::

    objective = "per_cycle_m"     # per_cycle_m | curvature_per_volt
    optimizer = "tpe"             # tpe | nsga2 | random
    pareto = "margin"             # the second axis: margin | energy_per_cycle_J
    trials = 40
    seed = 0
    [robust]
    residual_curvature = { min = -0.2, max = 0.2 }   # every corner is evaluated
    mu = { values = [0.2, 0.6] }
    min_fraction = 0.0            # motion >= min_fraction * nominal at every point, and > 0

``[vary]`` takes the design parameters only: gait voltages (``gait[K][N]``), robot-file
fields (``drive.on_voltages[N]``, ``laminates.mfc.layers[3].thickness``,
``segments[N].length``, ``payloads[N].mass``, ...), ``end_mass`` and the actuator count
``n_actuators`` (``{ min = 3, max = 9 }``: Optuna's integer range; with it the actuator
indices name the base robot's actuators, :mod:`.count`); the environment
(``mu``, ``incline_deg``, the floor's imperfections) belongs in ``[fixed]`` and
``[robust]``. A voltage's range must lie within its actuator's rating (unless
``fixed.allow_out_of_rating``). Every mistake is a :class:`ConfigError` naming the field
and what is allowed.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from ..units import to_si
from .count import COUNT
from .parameters import SETTINGS, build_case, build_robot, check_setting
from .spec import Spec, read_spec_file, spec_from_dict

OBJECTIVES = {
    "per_cycle_m": "steady motion per cycle of the Coulomb gait at the nominal point, m",
    "curvature_per_volt": "|natural curvature per volt| of the reference actuator type on "
                          "the actuators' laminates (their mean), 1/(m V): no gait",
}
OPTIMIZERS = ("tpe", "nsga2", "random")
PARETO = ("margin", "energy_per_cycle_J")
TOP_KEYS = ("robot", "objective", "optimizer", "pareto", "trials", "seed", "population",
            "fixed", "vary", "robust")
DESIGN_KINDS = ("gait", "robot", "count")
ROBUST_SETTINGS = tuple(k for k in SETTINGS if k != "end_mass")
MAX_ROBUST_POINTS = 64
MAX_TRIALS = 100_000
DEFAULT_TRIALS = 50
DEFAULT_POPULATION = 16
_ON_VOLTAGE = re.compile(r"^drive\.on_voltages\[(\d+)\]$")
_GAIT = re.compile(r"^gait\[(\d+)\]\[(\d+)\]$")


@dataclass(frozen=True)
class Robust:
    """The robustness set: every combination of each setting's corner values (min and
    max, or its listed values), and the fraction of the nominal motion each must keep."""

    names: tuple[str, ...]
    points: tuple[tuple[float, ...], ...]
    min_fraction: float = 0.0

    def label(self, point) -> str:
        return ", ".join(f"{n}={v:g}" for n, v in zip(self.names, point, strict=True))


@dataclass(frozen=True)
class OptimizeSpec:
    """A validated optimize spec. ``study`` is the sweep :class:`Spec` its parameters
    live in (what :func:`~piezocrawl.studies.parameters.build_case` is given)."""

    study: Spec
    objective: str
    optimizer: str
    pareto: str
    trials: int
    seed: int
    population: int
    robust: Robust

    @property
    def names(self) -> tuple[str, ...]:
        return self.study.names

    @property
    def gait_objective(self) -> bool:
        return self.objective == "per_cycle_m"

    def settings(self) -> dict:
        """What :func:`piezocrawl.studies.optimize.optimize` reports as its settings."""
        return {"objective": self.objective, "optimizer": self.optimizer,
                "pareto": self.pareto, "trials": self.trials, "seed": self.seed,
                "population": self.population if self.optimizer == "nsga2" else None,
                "robust": {"names": list(self.robust.names),
                           "points": [list(p) for p in self.robust.points],
                           "min_fraction": self.robust.min_fraction}}


def load_optimize_spec(path: str | Path) -> OptimizeSpec:
    """Read and validate an optimize spec file (see the module docstring)."""
    data, base_dir = read_spec_file(path)
    return optimize_spec_from_dict(data, base_dir=base_dir)


def optimize_spec_from_dict(data: dict, base_dir: str | Path = ".") -> OptimizeSpec:
    """:func:`load_optimize_spec` of a parsed spec."""
    if not isinstance(data, dict):
        raise ConfigError("spec: expected a table")
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        raise ConfigError(f"spec: unknown field(s) {unknown}; allowed: {', '.join(TOP_KEYS)}")
    objective = _choice(data.get("objective", "per_cycle_m"), "objective", tuple(OBJECTIVES))
    optimizer = _choice(data.get("optimizer", "tpe"), "optimizer", OPTIMIZERS)
    pareto = _choice(data.get("pareto", "margin"), "pareto", PARETO)
    trials = _integer(data.get("trials", DEFAULT_TRIALS), "trials", 1, MAX_TRIALS)
    seed = _integer(data.get("seed", 0), "seed", 0, 2**32 - 1)
    population = _integer(data.get("population", DEFAULT_POPULATION), "population", 2, 10_000)
    if "population" in data and optimizer != "nsga2":
        raise ConfigError("population: only for optimizer = 'nsga2'")
    fixed = data.get("fixed", {})
    if isinstance(fixed, dict) and fixed.get("mass_factor", 1.0) != 1.0:
        raise ConfigError("fixed.mass_factor: not a robot-file field, so the best robot could "
                          "not be written with it; scale the robot file's densities instead "
                          "(a mass factor may be a [robust] range)")
    vary = data.get("vary", {})
    if not isinstance(vary, dict) or not vary:
        raise ConfigError('vary: needs at least one design parameter, e.g. '
                          '"drive.on_voltages[3]" = { min = 0, max = 1500 }')
    for name, rng in vary.items():
        if isinstance(rng, dict) and "n" in rng:
            raise ConfigError(f"vary.{name!r}.n: an optimizer picks the points; give min and "
                              "max (or values)")
    outputs = ["per_cycle_m", "energy_per_cycle_J"] if objective == "per_cycle_m" else [
        "max_height_m"]
    study = spec_from_dict(
        {"robot": data.get("robot", "paper"), "design": "random", "samples": 1, "seed": seed,
         "outputs": outputs, "fixed": fixed, "vary": vary}, base_dir)
    _check_design(study, objective)
    robust = _robust(data.get("robust", {}), objective)
    for point in robust.points:  # a corner the fixed settings cannot take (a foundation on
        try:                     # the rig, mu_static below mu) is the spec's error, not 64 trials'
            build_case(study, robust.names, point)
        except ConfigError as exc:
            raise ConfigError(f"robust: the point {robust.label(point)}: {exc}") from None
    if objective == "curvature_per_volt" and optimizer == "nsga2":
        raise ConfigError("optimizer: 'nsga2' needs a second objective (the gait's margin or "
                          "energy); objective 'curvature_per_volt' allows tpe | random")
    return OptimizeSpec(study, objective, optimizer, pareto, trials, seed, population, robust)


def _choice(value, name: str, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise ConfigError(f"{name}: allowed {' | '.join(allowed)}, got {value!r}")
    return value


def _integer(value, name: str, low: int, high: int) -> int:
    if not (isinstance(value, int) and not isinstance(value, bool) and low <= value <= high):
        raise ConfigError(f"{name}: allowed an integer {low} .. {high}, got {value!r}")
    return value


def _check_design(study: Spec, objective: str) -> None:
    """Design parameters only, voltages within their ratings."""
    for p in study.parameters:
        where = f"vary.{p.name!r}"
        if p.name != "end_mass" and p.kind not in DESIGN_KINDS:
            raise ConfigError(
                f"{where}: not a design parameter; allowed: gait[K][N], end_mass, n_actuators, "
                "or a robot-file field (drive.on_voltages[N], laminates.mfc.layers[3].thickness, "
                "segments[N].length, ...); mu, incline and the floor go in [fixed] or [robust]")
        if objective == "curvature_per_volt" and p.kind != "robot":
            raise ConfigError(f"{where}: objective 'curvature_per_volt' varies robot-file "
                              "fields only (it runs no gait)")
    base = build_case(study, (), ())
    # the indices and ratings are the base robot's (with a count too: its copies share them)
    robot = build_robot(study, {}, {**study.fixed, COUNT: None})
    lo, hi = robot.voltage_ratings
    for p in study.parameters:
        m = _GAIT.match(p.name) or _ON_VOLTAGE.match(p.name)
        if not m:
            continue
        if m.re is _GAIT:
            if base.gait is None:
                raise ConfigError(f"vary.{p.name!r}: the robot has no gait (no [drive] "
                                  "on_voltages and no fixed.gait file)")
            if not 1 <= int(m.group(1)) <= base.gait.n_steps:
                raise ConfigError(f"vary.{p.name!r}: step {m.group(1)} out of range "
                                  f"(allowed 1..{base.gait.n_steps})")
        k = int(m.groups()[-1])
        if not 1 <= k <= robot.n_actuators:
            raise ConfigError(f"vary.{p.name!r}: actuator {k} out of range (allowed "
                              f"1..{robot.n_actuators})")
        if study.fixed["allow_out_of_rating"]:
            continue
        values = p.values if p.values is not None else (p.low, p.high)
        if p.unit is not None:  # e.g. { min = 0, max = 0.4, unit = "kV" }: checked in volts
            try:
                values = [to_si(f"{v!r} {p.unit}", "V") for v in values]
            except ValueError as exc:
                raise ConfigError(f"vary.{p.name!r}.unit: {exc}") from None
        if min(values) < lo[k - 1] or max(values) > hi[k - 1]:
            raise ConfigError(
                f"vary.{p.name!r}: {min(values):g} .. {max(values):g} V leaves the rating of "
                f"actuator {robot.actuator_labels[k - 1]} (allowed {lo[k - 1]:g} .. "
                f"{hi[k - 1]:g} V; fixed.allow_out_of_rating = true overrides)")


def _robust(table, objective: str) -> Robust:
    if not isinstance(table, dict):
        raise ConfigError("robust: expected a table such as residual_curvature = "
                          "{ min = -0.2, max = 0.2 }")
    table = dict(table)
    fraction = table.pop("min_fraction", 0.0)
    if isinstance(fraction, bool) or not isinstance(fraction, int | float) or not (
            0.0 <= fraction <= 1.0):
        raise ConfigError(f"robust.min_fraction: allowed a number 0 .. 1 (of the nominal "
                          f"motion), got {fraction!r}")
    if table and objective != "per_cycle_m":
        raise ConfigError(f"robust: only for objective 'per_cycle_m' (the gait's motion), "
                          f"not {objective!r}")
    names, axes = [], []
    for name, rng in table.items():
        where = f"robust.{name}"
        if name not in ROBUST_SETTINGS:
            raise ConfigError(f"{where}: unknown; allowed: {', '.join(ROBUST_SETTINGS)}, "
                              "min_fraction")
        axes.append(_corners(rng, name, where))
        names.append(name)
    points = tuple(itertools.product(*axes)) if names else ()
    if len(points) > MAX_ROBUST_POINTS:
        raise ConfigError(f"robust: {len(points)} points (every combination of the corners); "
                          f"allowed at most {MAX_ROBUST_POINTS}")
    return Robust(tuple(names), points, float(fraction))


def _corners(rng, name: str, where: str) -> tuple[float, ...]:
    if not isinstance(rng, dict) or not (set(rng) == {"min", "max"} or set(rng) == {"values"}):
        raise ConfigError(f"{where}: expected {{ min = A, max = B }} or {{ values = [...] }}")
    values = rng.get("values", [rng.get("min"), rng.get("max")])
    if not isinstance(values, list) or not values:
        raise ConfigError(f"{where}.values: expected a non-empty list of numbers")
    out = []
    for v in values:
        try:
            out.append(check_setting(name, v, where))
        except OverflowError:  # math.isfinite of an integer past float's range
            raise ConfigError(f"{where}: expected a finite number, got an integer of "
                              f"{len(str(v))} digits") from None
    if "min" in rng and not out[0] <= out[1]:
        raise ConfigError(f"{where}: min ({out[0]:g}) must not exceed max ({out[1]:g})")
    return tuple(dict.fromkeys(out))


__all__ = ["OBJECTIVES", "OPTIMIZERS", "PARETO", "OptimizeSpec", "Robust",
           "load_optimize_spec", "optimize_spec_from_dict"]
