"""The computations behind the report, each done once per run.

Every scenario (a robot, a solve, a gait run) is cached on its arguments, so the
claims table and the figures read the same numbers and nothing is recomputed:
the figures and the claims used to load the preset over a hundred times and ran
the same gait three times. :func:`clear` empties the caches (``run`` calls it
first, so a run sees the preset files as they are now).

Access to the gait simulation's results is in :func:`gait_run` only, and to the
energy per cycle in :func:`energy_per_cycle` only, so that a change of the gait
API touches one function each.
"""

from __future__ import annotations

import functools
import inspect
import math
import tomllib
import warnings
from dataclasses import dataclass

import numpy as np

from .. import closed_forms as cf
from ..asymmetry import contact_asymmetry
from ..config import load_robot, preset_path, robot_from_dict
from ..energy import supply_energy_per_cycle
from ..gait import paper_gait, simulate_gait
from ..laminate import Laminate, substrate_sweep
from ..solver import solve
from ..vibration import natural_frequencies

ON = (300.0, 300.0, 1000.0, 300.0, 300.0)
"""The experiment's physical voltages when every actuator is on (the preset's drive)."""
CENTRE_ON = (0.0, 300.0, 1000.0, 300.0, 0.0)
"""The central three actuators on (the paper's Fig. 4(b) side view)."""
END_MASS = 0.005
"""The paper's 5 g load at each end (Sec. IV-B), kg."""
GAIT_CYCLES = 5  # later cycles reuse the converged one, so 5 cost about 2
GAIT_SUBSTEPS = 12  # where the adaptive refinement starts (the library's default)
"""One gait configuration for the claims and the figures, in quick and full runs alike."""

_caches: list = []


def _cached(fn):
    """lru_cache keyed on the bound arguments, defaults applied: f(p) and f(p, 1.0)
    are one scenario, not two."""
    signature = inspect.signature(fn)
    cache = functools.lru_cache(maxsize=None)(lambda args, kwargs: fn(*args, **dict(kwargs)))
    _caches.append(cache)

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        bound = signature.bind(*args, **kwargs)
        bound.apply_defaults()
        return cache(bound.args, tuple(sorted(bound.kwargs.items())))

    return wrapper


def clear() -> None:
    """Forget every cached scenario."""
    for c in _caches:
        c.cache_clear()


def _quiet(fn, *args, **kw):
    # the gait warns that 5 s steps are far from the 23 Hz resonance etc.; the report
    # states the validity limits itself
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return fn(*args, **kw)


# ------------------------------------------------------------------------- robots
@_cached
def robot(preset: str, mass_factor: float = 1.0):
    if mass_factor != 1.0:
        return robot(preset).scaled(mass_factor=mass_factor)
    return load_robot(preset)


@_cached
def sub_robot(preset: str, segments: tuple[int, ...], mass_factor: float = 1.0):
    """The preset's stack with only some of its segments (the paper's 1- and 3-actuator
    set-ups), optionally with every density scaled."""
    data = tomllib.loads(preset_path(preset).read_text())
    data["segments"] = [data["segments"][i] for i in segments]
    data.pop("drive", None)
    r = robot_from_dict(data, f"preset {preset!r} (segments {list(segments)})")
    return r.scaled(mass_factor=mass_factor) if mass_factor != 1.0 else r


@_cached
def params(preset: str, mass_factor: float = 1.0) -> cf.UniformParameters:
    return cf.UniformParameters.from_robot(robot(preset, mass_factor))


def model_voltages(preset: str, physical) -> np.ndarray:
    return robot(preset).physical_to_model(list(physical))


def type_curvature_per_volt(preset: str, actuator_type: str) -> float:
    """|gamma| of an actuator type (P1 or P2) in the preset's laminate, 1/(m V)."""
    r = robot(preset)
    k = next(
        i for i in range(r.n_actuators) if r.segments[r.actuator_indices[i]].type == actuator_type
    )
    return float(abs(r.table.curvature_per_volt[r.table.actuator_segments][k]))


# ------------------------------------------------------------------------- solves
@_cached
def equilibrium(
    preset: str,
    voltages: tuple[float, ...],
    *,
    model: bool = False,
    g: float | None = None,
    masses: tuple[tuple[float, float], ...] = (),
    mass_factor: float = 1.0,
):
    """The exact equilibrium of the five-actuator preset robot."""
    kw = {"model_voltages": list(voltages)} if model else {"voltages": list(voltages)}
    return solve(
        robot(preset, mass_factor),
        **kw,
        g=g,
        masses=list(masses),
        allow_out_of_rating=True,
    )


@_cached
def clamped_single(preset: str, volts: float, mass_factor: float = 1.0):
    """One P2 actuator clamped at its left end on the ground (Fig. 8's set-up)."""
    return solve(
        sub_robot(preset, (0,), mass_factor), [volts], clamp="left", allow_out_of_rating=True
    )


@_cached
def clamped_three(preset: str, v3: float, mass_factor: float = 1.0):
    """Actuators #2-#4 with both edges held flat, V2 = V4 = 0.3 V3 (Fig. 10's set-up)."""
    return solve(
        sub_robot(preset, (1, 2, 3), mass_factor),
        [0.3 * v3, v3, 0.3 * v3],
        clamp="both",
        allow_out_of_rating=True,
    )


def contact_point(preset: str, g: float | None = None, model_v3: float | None = None) -> float:
    """The right contact point of the robot at the experiment's voltages, m."""
    if model_v3 is None:
        eq = equilibrium(preset, ON, g=g)
    else:
        eq = equilibrium(preset, (300.0, 300.0, model_v3, 300.0, 300.0), model=True, g=g)
    return max(c.x_start for c in eq.contacts)


# ------------------------------------------------------------------ Fig. 14 contraction
def fig14_v(v3_model_abs: float) -> tuple[float, ...]:
    """Fig. 14's voltages (model): V2 = V4 = 0.5 |V3|, V1 = V5 = 0."""
    return (0.0, 0.5 * v3_model_abs, -v3_model_abs, 0.5 * v3_model_abs, 0.0)


def contraction_closed_form(
    preset: str, v3_model_abs: float, mass_factor: float = 1.0, gravity: bool = True
) -> float:
    """Closed-form motion per cycle of Fig. 14 (Eqs. 16/17)."""
    p = params(preset, mass_factor)
    return cf.hump_contraction(
        p.gamma * 1.5 * v3_model_abs, p.w if gravity else 0.0, p.actuator_length
    )


def contraction_exact(
    preset: str, v3_model_abs: float, mass_factor: float = 1.0, gravity: bool = True
) -> float:
    """The same from the exact solver on the five-actuator robot."""
    eq = equilibrium(
        preset,
        fig14_v(v3_model_abs),
        model=True,
        g=None if gravity else 0.0,
        mass_factor=mass_factor,
    )
    return eq.contraction


def on_contraction_closed_form(preset: str) -> float:
    """Closed-form hump contraction at the experiment's voltages (Eqs. 16/17), m."""
    p = params(preset)
    vm = model_voltages(preset, ON)
    return cf.hump_contraction(p.gamma * (abs(vm[2]) + abs(vm[3])), p.w, p.actuator_length)


def central_cycle_travel(preset: str, left_raised: bool) -> float:
    """Change of the projected length when #2-#4 switch on (300/1000/300 V), m.

    The paper's Fig. 18 cycles the middle: with both ends flat each end moves by half
    of it (symmetry); with the left end raised (V1 = 300 V) and held, the right end
    moves by all of it.
    """
    v1 = 300.0 if left_raised else 0.0
    off = equilibrium(preset, (v1, 0.0, 0.0, 0.0, 0.0))
    on = equilibrium(preset, (v1, 300.0, 1000.0, 300.0, 0.0))
    return off.projected_length - on.projected_length


def on_hump_max_slope(preset: str) -> float:
    """Largest slope of the closed-form hump at the experiment's voltages, rad (small)."""
    p = params(preset)
    vm = model_voltages(preset, ON)
    k3, k4 = p.gamma * abs(vm[2]), p.gamma * abs(vm[3])
    x = np.linspace(0.0, 1.5 * p.actuator_length, 601)
    return float(np.max(np.abs(cf.hump_slope(x, k3, k4, p.w, p.actuator_length))))


# ------------------------------------------------------------------------- asymmetry
def asymmetry_voltages(v_set: str, v1: float) -> tuple[float, ...]:
    """The two voltage sets of Fig. 17 (physical volts): (i) 300/1000/300, (ii) 50/120/50."""
    if v_set == "i":
        return (v1, 300.0, 1000.0, 300.0, 0.0)
    return (v1, 50.0, 120.0, 50.0, 0.0)


@_cached
def asymmetry(preset: str, v_set: str, v1: float, end_mass: float = 0.0):
    """The seesaw formula and the exact half forces for one state (one solve)."""
    masses = [(-0.25, end_mass), (0.25, end_mass)] if end_mass else []
    return contact_asymmetry(
        robot(preset), list(asymmetry_voltages(v_set, v1)), masses=masses, end_mass=end_mass
    )


# ------------------------------------------------------------------------- gait
@dataclass(frozen=True)
class StepRow:
    """Displacements in one step, m: the tips (the strip's ends, often in the air), the
    feet (the outermost ground contact on each side, as a material point), the centre,
    and the side whose foot does not slide."""

    label: str
    left_tip: float
    left_foot: float
    centre: float
    right_foot: float
    right_tip: float
    anchor: str


@dataclass(frozen=True)
class GaitRun:
    """What the report reads from one gait simulation."""

    direction: str
    mode: str
    per_cycle: float
    """Motion of the centre in the repeating (steady) cycle, m."""
    substep_tolerance: float
    """Convergence of the motion per cycle in the substeps reached, m."""
    steps: tuple[StepRow, ...]
    """The first cycle's steps."""
    time: np.ndarray
    left_tip: np.ndarray
    """Left tip position over time, m, starting at 0 (the paper tracks the left end)."""


@_cached
def gait_run(preset: str, direction: str, mode: str) -> GaitRun:
    """The paper's gait on the preset robot (the only place that reads gait results)."""
    r = robot(preset)
    res = _quiet(
        simulate_gait,
        r,
        paper_gait(r, direction),
        cycles=GAIT_CYCLES,
        mode=mode,
        substeps=GAIT_SUBSTEPS,
    )
    return GaitRun(
        direction=direction,
        mode=mode,
        per_cycle=float(res.steady_per_cycle),
        substep_tolerance=float(res.substep_tolerance),
        steps=tuple(
            StepRow(
                s.label, s.left_tip, s.left_foot, s.centre, s.right_foot, s.right_tip, s.anchor
            )
            for s in res.steps
        ),
        time=np.asarray(res.trajectory_time),
        left_tip=np.asarray(res.trajectory_left_tip) - res.trajectory_left_tip[0],
    )


@_cached
def energy_per_cycle(preset: str) -> float | None:
    """Energy the paper's gait draws from its supplies per cycle, J (Eq. 36, sum C_i V_i^2
    for its 0 <-> V switching); None if the preset has no capacitances (the only place
    that reads the energy)."""
    r = robot(preset)
    caps = [r.actuator_type(k).capacitance for k in range(r.n_actuators)]
    if any(c is None for c in caps):
        return None
    return supply_energy_per_cycle(caps, paper_gait(r).states)


def switched_voltage_squares(preset: str) -> float:
    """sum V_i^2 over the actuators the paper's gait switches once per cycle, V^2."""
    return float(np.sum(paper_gait(robot(preset)).switched() ** 2))


# ------------------------------------------------------------------------- laminate
def substrate_optimum(preset: str, drop_epoxy: bool = False) -> float:
    r = robot(preset)
    lam = r.laminates["mfc"]
    if drop_epoxy:
        lam = Laminate(layers=[lam.layers[0], lam.layers[2]])
    alpha = r.actuator_types[r.reference_type].free_strain_per_volt
    return substrate_sweep(lam, alpha).optimum_thickness


def cantilever_frequency(preset: str) -> float:
    return natural_frequencies(robot(preset))["single_actuator_cantilever"]


def hump_threshold_volts(preset: str) -> float:
    p = params(preset)
    return cf.hump_threshold_curvature(p.w, p.actuator_length) / p.gamma


# ------------------------------------------------------------------- free cantilever
def free_tip_height(preset: str, actuator_type: str, volts: float) -> float:
    """Tip height of one actuator clamped horizontally in air (Appendix C), m.

    Positive volts curl a P2 up and a P1 down; gravity always pulls down.
    """
    p = params(preset)
    curl = 1.0 if robot(preset).actuator_types[actuator_type].curl == "up" else -1.0
    kappa = curl * type_curvature_per_volt(preset, actuator_type) * volts
    return cf.free_cantilever_tip_height(kappa, p.w, p.actuator_length)


def free_alpha_needed(preset: str, actuator_type: str, volts: float, tip_height: float) -> float:
    """The free strain per volt that would give ``tip_height`` in the same stack, 1/V."""
    p = params(preset)
    r = robot(preset)
    kappa = cf.free_cantilever_curvature_for_tip(tip_height, p.w, p.actuator_length)
    alpha = r.actuator_types[actuator_type].free_strain_per_volt
    return abs(kappa) / volts * alpha / type_curvature_per_volt(preset, actuator_type)


def max_height(preset: str) -> float:
    """Highest point of the robot with the central three actuators on (exact), m."""
    return float(equilibrium(preset, CENTRE_ON).max_height)


def hump_height_closed_form(preset: str) -> float:
    """Centre height of the three-actuator hump, central actuators on (Eq. 11), m."""
    p = params(preset)
    vm = model_voltages(preset, CENTRE_ON)
    ks = p.gamma * (abs(vm[2]) + abs(vm[3]))
    return cf.hump_centre_height(ks, p.w, p.actuator_length)


def single_lift_voltage(preset: str, fraction: float = 0.5) -> float:
    """The voltage at which a clamped actuator lifts ``fraction`` of its length (Eq. 2)."""
    p = params(preset)
    return p.w * (fraction * p.actuator_length) ** 2 / 2 / p.gamma


def is_finite(x) -> bool:
    return x is not None and math.isfinite(x)
