"""Which hypothesis explains the experiment? (issue #11 item 5): the predictions.

For each preset of :data:`HYPOTHESIS_PRESETS` and each idealisation of
:data:`IDEALISATIONS` (a ground or an imperfection put back, over a range of its
parameter fixed beforehand), the held-out measurements of
:data:`~.paper_numbers.MEASUREMENTS` are predicted side by side:

- what the paper's five scales would read (Fig. 17's two voltage sets, V1 swept,
  V5 = 0, with and without 5 g at each end) and the left/right asymmetry
  ``(left - right) / right``, the halves being scales 1-2 and 4-5 plus half of the
  middle scale (it straddles the centre). On the force rig the readings are
  ``eq.platform_forces``. On any other ground the scales are not there, so each reads
  the ground force on its platform's extent widened to the middle of the gaps
  (:func:`scale_cells`: the actuator's 10 cm): on the rigid flat ground the
  right-hand contact sits at the #4/#5 junction, x = 150 mm, inside a gap, and the
  9 cm extents alone would drop it (right = 0, the ratio infinite);
- the motion per cycle of the paper's forward and backward gaits (Coulomb friction on
  the exact contact forces, mu = 0.3: the library's default; on a level ground only
  which contact sticks matters, not mu's value);
- the motion per cycle of the forward gait uphill at a few slopes (predictions only:
  the paper measured none, :data:`~.paper_numbers.INCLINE_NOTE`).

Nothing here is tuned to the measurements: every range is stated with its reason in
:class:`Idealisation`, and :mod:`.evidence` only counts which predictions fall in the
measured bands. Each prediction is computed once per run (:func:`predict`, cached
with the other scenarios). ``level`` is the grid: ``"quick"``, ``"coarse"`` or ``"full"``
(``reproduce --hypotheses LEVEL``; without it the report leaves the section out).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..config import load_robot
from ..errors import NoEquilibriumError
from ..gait import paper_gait, simulate_gait
from ..ground import Foundation, Platforms, paper_rig
from ..solver import solve
from .scenarios import END_MASS, FIG17_SET_II, GAIT_CYCLES, GAIT_SUBSTEPS, cached

HYPOTHESIS_PRESETS = ("paper", "datasheet", "measured")
"""The presets the section compares: the paper's model numbers, the datasheet's, and
``measured`` (alpha and the areal mass fitted by ``piezocrawl fit`` to the paper's
cantilever numbers alone, none of the held-out measurements below)."""

LEVELS = ("quick", "coarse", "full")
V1_SWEEP = {
    "quick": (300.0,),
    "coarse": (100.0, 200.0, 300.0),
    "full": (0.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0),
}
"""V1 (physical, V) of the asymmetry sweep; 300 V is the drive's, where the seesaw is
largest (the 'as much as' of the measurement)."""
SLOPES_DEG = {"quick": (0.1,), "coarse": (0.03, 0.1, 0.3), "full": (0.01, 0.03, 0.1, 0.3, 1.0)}
"""Uphill slopes of the climbing runs, deg: log-spaced around the 0.1 deg at which the
rigid flat ground's Coulomb gait already goes backwards (issue #11)."""
VOLTAGE_SETS = ("i", "ii")
END_MASSES = (0.0, END_MASS)


@dataclass(frozen=True)
class Idealisation:
    """One hypothesis about what the idealised model leaves out, over a parameter range.

    ``make(robot, value)`` gives the robot and the ground (None: rigid flat) to solve;
    ``values[level]`` the parameter values (``(None,)`` for none), fixed before looking
    at any measurement, with the reason in ``why``.
    """

    key: str
    label: str
    parameter: str
    unit: str
    values: dict
    log: bool
    why: str
    make: Callable


def _rigid(robot, value):
    return robot, None


def _rig(robot, value):
    n = len(robot.segments)
    return robot, paper_rig(robot.total_length, robot.total_length / n)


def _foundation(robot, value):
    return robot, Foundation(value)


def _residual(robot, value):
    return robot.with_residual_curvature([value] * len(robot.segments)), None


_NONE = {level: (None,) for level in LEVELS}
RIGID_FLAT = Idealisation(
    "rigid_flat", "rigid flat ground", "", "", _NONE, False,
    "the model as the paper solves it: a rigid plane y = 0", _rigid,
)  # fmt: skip
FORCE_RIG = Idealisation(
    "force_rig", "five-platform force rig", "", "", _NONE, False,
    "the paper's five scales, 9 cm platforms under the 10 cm actuators with 1 cm gaps "
    "(Sec. IV-B, 'Experiments'), rigid", _rig,
)  # fmt: skip
FOUNDATION = Idealisation(
    "foundation", "compliant ground", "Winkler modulus", "N/m^3",
    {
        "quick": (1e6, 1e10),
        "coarse": (1e6, 1e8, 1e10),
        "full": tuple(10.0 ** (6 + k / 2) for k in range(9)),
    },
    True,
    "a layer of modulus E and thickness h bedding the strip has k ~ E/h: soft foam "
    "(E ~ 0.1 MPa, h ~ 10 cm) 1e6, a rubber mat (E ~ 10 MPa, h ~ 1 cm) 1e9, hard "
    "rubber or cork on wood 1e10 N/m^3; stiffer is the rigid ground", _foundation,
)  # fmt: skip
RESIDUAL_CURVATURE = Idealisation(
    "residual_curvature", "residual curvature", "residual curvature", "1/m",
    {
        "quick": (-0.5, 0.0, 0.5),
        "coarse": (-0.5, -0.25, -0.1, 0.0, 0.1, 0.25, 0.5),
        "full": tuple(float(v) for v in np.round(np.linspace(-0.5, 0.5, 21), 3)),
    },
    False,
    "the same value on every segment: one bonding and cure process makes all five "
    "actuators, so one fabrication curl (a single parameter, no freedom to fit the "
    "ends apart); +-0.5 1/m is paper-imperfect.toml's stated order of magnitude for a "
    "warm-cured MFC on thin foil (a 2 m radius), of either sign", _residual,
)  # fmt: skip

IDEALISATIONS = (RIGID_FLAT, FORCE_RIG, FOUNDATION, RESIDUAL_CURVATURE)
"""The idealisations the section runs, in the order of its table."""


def idealisation(key: str) -> Idealisation:
    return next(i for i in IDEALISATIONS if i.key == key)


# ------------------------------------------------------------------ the predictions
@dataclass(frozen=True)
class ScaleReading:
    """What the five scales read in one state, N, and the left/right asymmetry."""

    v_set: str
    end_mass: float
    v1: float
    forces: tuple[float, ...]
    asymmetry: float
    """(left - right) / right; nan if the solve failed."""


@dataclass(frozen=True)
class Prediction:
    """One (preset, idealisation, parameter value): every held-out quantity predicted."""

    preset: str
    idealisation: str
    value: float | None
    readings: tuple[ScaleReading, ...]
    forward: float
    """Motion per cycle of the forward gait in its direction, m (nan: no equilibrium)."""
    backward: float
    """The same for the backward gait, in its own direction (+ = it goes backwards)."""
    climb: tuple[tuple[float, float], ...]
    """(slope deg, motion per cycle uphill m; nan: slides down or no equilibrium)."""
    failures: tuple[str, ...] = ()

    def asymmetry(self, end_mass: float = 0.0) -> float:
        """The largest asymmetry over V1 and both voltage sets at ``end_mass`` (nan if
        any state of them failed)."""
        values = [r.asymmetry for r in self.readings if r.end_mass == end_mass]
        return float(max(values)) if values and not np.isnan(values).any() else math.nan

    def asymmetry_of(self, v_set: str, end_mass: float) -> float:
        values = [r.asymmetry for r in self.readings if (r.v_set, r.end_mass) == (v_set, end_mass)]
        return float(max(values)) if values and not np.isnan(values).any() else math.nan

    @property
    def steepest_climbed(self) -> float | None:
        """The steepest slope of the grid the forward gait still climbs (moves uphill),
        deg; 0 if it climbs none of them (None if the level ground fails too)."""
        up = [s for s, m in self.climb if m > 0]
        return max(up) if up else (0.0 if math.isfinite(self.forward) else None)

    def quantity(self, key: str) -> float:
        """The prediction of the measurement ``key`` of :data:`MEASUREMENTS`."""
        return {
            "asymmetry": lambda: self.asymmetry(0.0),
            "asymmetry_5g": lambda: self.asymmetry(END_MASS),
            "forward": lambda: self.forward,
            "backward": lambda: self.backward,
        }[key]()


@cached
def preset_robot(preset: str):
    return load_robot(preset)


def voltages(robot, v_set: str, v1: float) -> list[float]:
    """Fig. 17's sets (physical volts): (i) the drive's #2-#4, (ii) 50/120/50; V5 = 0."""
    middle = robot.drive.on_voltages[1:-1] if v_set == "i" else FIG17_SET_II
    return [float(v1), *(float(v) for v in middle), 0.0]


def platform_edges(robot) -> list[tuple[float, float]]:
    """The force rig's platforms, (start, end) m: where the five scales are."""
    return [(p.start, p.end) for p in _rig(robot, None)[1]]


def scale_cells(robot, edges) -> list[float]:
    """The stretches the scales stand for off the rig, an increasing partition of the
    strip, m: each platform's extent widened to the middle of its gaps and, at the
    outer ones, to the strip's ends."""
    half = robot.total_length / 2
    middles = [(a[1] + b[0]) / 2 for a, b in zip(edges, edges[1:], strict=False)]
    return [-half, *middles, half]


def scale_forces(eq, ground, edges) -> np.ndarray:
    """The five scales' readings, N: the rig's own platform forces on the rig, else the
    ground force on each scale's cell (:func:`scale_cells`)."""
    if isinstance(ground, Platforms):
        return np.asarray(eq.platform_forces, dtype=float)
    return np.asarray(eq.forces_on(scale_cells(eq.robot, edges)), dtype=float)


def left_right_asymmetry(forces) -> float:
    """(left - right) / right of five readings; the middle one counts half each side."""
    f = np.asarray(forces, dtype=float)
    left, right = f[0] + f[1] + f[2] / 2, f[3] + f[4] + f[2] / 2
    return float((left - right) / right) if right > 0 else math.inf


def _solve_keywords(ground) -> dict:
    return {} if ground is None else {"ground": ground}


def _reading(robot, ground, edges, v_set, end_mass, v1) -> ScaleReading:
    end = robot.total_length / 2
    masses = [(-end, end_mass), (end, end_mass)] if end_mass else []
    eq = solve(
        robot,
        voltages(robot, v_set, v1),
        masses=masses,
        allow_out_of_rating=True,
        **_solve_keywords(ground),
    )
    forces = scale_forces(eq, ground, edges)
    return ScaleReading(v_set, end_mass, v1, tuple(float(f) for f in forces),
                        left_right_asymmetry(forces))  # fmt: skip


def _gait(robot, ground, direction: str, incline_deg: float = 0.0) -> float:
    with warnings.catch_warnings():
        # 5 s steps far from resonance, sliding down: the section reports these itself
        warnings.simplefilter("ignore", RuntimeWarning)
        res = simulate_gait(
            robot,
            paper_gait(robot, direction),
            cycles=GAIT_CYCLES,
            substeps=GAIT_SUBSTEPS,
            incline_deg=incline_deg,
            **_solve_keywords(ground),
        )
    return float(res.steady_per_cycle)


@cached
def predict(preset: str, key: str, value: float | None, level: str) -> Prediction:
    """Every held-out quantity for one preset, idealisation and parameter value."""
    if key == RESIDUAL_CURVATURE.key and value == 0.0:
        # no residual curvature is the rigid flat ground: the same solves, computed once
        return dataclasses.replace(predict(preset, RIGID_FLAT.key, None, level), idealisation=key,
                                   value=value)  # fmt: skip
    base = preset_robot(preset)
    robot, ground = idealisation(key).make(base, value)
    edges = platform_edges(robot)
    failures: list[str] = []

    def attempt(what, fn, *args):
        try:
            return fn(*args)
        except NoEquilibriumError as error:
            failures.append(f"{what}: {error}")
            return None

    readings = []
    for end_mass in END_MASSES:
        for v_set in VOLTAGE_SETS:
            for v1 in V1_SWEEP[level]:
                r = attempt(f"set ({v_set}) V1 = {v1:g} V", _reading, robot, ground, edges,
                            v_set, end_mass, v1)  # fmt: skip
                readings.append(r or ScaleReading(v_set, end_mass, v1, (), math.nan))
    motion = {}
    for direction in ("forward", "backward"):
        got = attempt(f"{direction} gait", _gait, robot, ground, direction)
        motion[direction] = math.nan if got is None else got
    climb = []
    for slope in SLOPES_DEG[level]:
        got = attempt(f"forward gait at {slope:g} deg", _gait, robot, ground, "forward", slope)
        climb.append((slope, math.nan if got is None else got))
    return Prediction(
        preset, key, value, tuple(readings), motion["forward"], -motion["backward"],
        tuple(climb), tuple(failures),
    )  # fmt: skip


def predictions(level: str = "coarse", idealisations=None) -> tuple[Prediction, ...]:
    """Every (preset, idealisation, value) of ``level``, presets outermost."""
    chosen = IDEALISATIONS if idealisations is None else idealisations
    return tuple(
        predict(preset, i.key, value, level)
        for preset in HYPOTHESIS_PRESETS
        for i in chosen
        for value in i.values[level]
    )
