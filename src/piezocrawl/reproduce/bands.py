"""Uncertainty bands on the report's main predictions (``reproduce --bands N``).

The inputs' distributions are :func:`distributions` (data with their sources: the
``measured`` fit's standard errors, the paper's two printed epoxy thicknesses, an
assumption for mu, each said as such); :func:`monte_carlo` of
:mod:`piezocrawl.uncertainty` samples them and :func:`predict` evaluates, for each
sample, the predictions the report sets beside the paper's measurements (SI):

- ``max_height_m``: the highest point with the central three actuators on
  (0/300/1000/300/0 V; the claim of the 2.5 cm hump);
- ``scales_N[set S][k]``: the five scales' readings (Fig. 17's voltage sets S = i, ii
  at V1 = 300 V, V5 = 0, no end masses; :func:`~.hypotheses.scale_forces` on the rigid
  ground: each scale reads the ground force on its 10 cm);
- ``asymmetry[set S]``, ``asymmetry[set S, 5 g]``: the left/right asymmetry
  (left - right) / right of the exact half forces, the claims table's (on the rigid
  ground the scales' own ratio, the middle scale counted half each side, is the same:
  the middle scale reads nothing in these states), without and with 5 g at each end;
- ``free_tip_m[P1]``, ``free_tip_m[P2]``: Appendix C's free cantilevers in air (closed
  form, 1000 V and 300 V);
- ``forward_per_cycle_m``, ``backward_per_cycle_m``: the Coulomb gait's motion per
  cycle (the backward one as a distance in its own direction), with the sample's mu.

What is *not* varied: the idealisations of the hypotheses section (residual
curvature, the force rig, a compliant ground): they are model changes over ranges
fixed beforehand, not measured inputs with a spread (that section shows their effect).
"""

from __future__ import annotations

import functools
import math
import warnings

from .. import closed_forms as cf
from ..asymmetry import asymmetry_of
from ..errors import PiezocrawlError
from ..gait import paper_gait, simulate_gait
from ..solver import solve
from ..uncertainty import Distribution, MonteCarlo, PartialFailure, monte_carlo
from .hypotheses import platform_edges, scale_forces
from .paper_numbers import fig
from .quantities import FREE_CANTILEVER_MEASURED, INCLINE_FRICTION
from .scenarios import END_MASS, FIG17_SET_II, GAIT_CYCLES, GAIT_SUBSTEPS

DEFAULT_SAMPLES = 0
"""``reproduce --bands``'s default: off (see docs/uncertainty.md for the time a band
costs: about 1 s of CPU per sample, the two gaits most of it)."""
EPOXY = "laminates.mfc.layers[2].thickness"
EPOXY_PRINTED = (93e-6, 100e-6)
"""The epoxy thickness as the paper prints it: Table I (measured) and Sec. II's text, m."""
MU_RANGE = (0.2, INCLINE_FRICTION)
"""The assumed range of the kinetic friction coefficient on the level ground: from a
smooth polymer on steel to the coefficient of the paper's incline."""
FIT_PARAMETERS = {
    "alpha_P1": "actuator_types.P1.free_strain_per_volt",
    "alpha_P2": "actuator_types.P2.free_strain_per_volt",
    "mass_factor": "mass_factor",
}
"""The fitted parameters of ``piezocrawl fit`` whose standard errors give spreads."""


@functools.lru_cache(maxsize=1)
def _fit():
    from ..config import load_robot
    from ..fit import MEASURED_DATA, fit_measurements, read_measurements

    return fit_measurements(load_robot("paper"), read_measurements(MEASURED_DATA),
                            fit_mass=True, n_bootstrap=0)


def distributions() -> tuple[Distribution, ...]:
    """The stated input distributions, each with its source (relative spreads apply
    about the run's preset's own value)."""
    fit = _fit()
    out = []
    for key, parameter in FIT_PARAMETERS.items():
        value, std = float(fit.values[key]), float(fit.std[key])
        shown = (f"{value * 1e6:.3f} +- {std * 1e6:.3f} ppm/V" if key.startswith("alpha")
                 else f"{value:.3f} +- {std:.3f}")
        out.append(Distribution(
            parameter, "normal", std / abs(value), relative=True,
            unit="1/V" if key.startswith("alpha") else "",
            source=f"fit standard error: piezocrawl fit of {key} to the paper's own "
            f"cantilever measurements (fit.MEASURED_DATA, {fig('free_cantilever')} and "
            f"Appendix C; presets/measured.toml) gives {shown} (1 std, "
            f"{100 * std / abs(value):.1f} %), taken as a relative spread about the "
            "preset's value; the fit's correlations are below 0.01, so independent",
        ))
    lo, hi = EPOXY_PRINTED
    out.append(Distribution(
        EPOXY, "normal", hi - lo, unit="m",
        source=f"the paper's two epoxy thicknesses: Table I's measured {lo * 1e6:.0f} um and "
        f"Sec. II's '{hi * 1e6:.0f} um of epoxy'; their difference taken as 1 std about "
        "the preset's value (an assumption: no tolerance is given; Sec. V names the "
        "epoxy thickness among the uncertain material parameters)",
    ))
    lo, hi = MU_RANGE
    out.append(Distribution(
        "mu", "uniform", (hi - lo) / 2, centre=(hi + lo) / 2,
        source=f"assumption: no coefficient is measured on the level ground; uniform from "
        f"{lo} (smooth polymer on steel) to the paper's {hi} (its incline, Sec. VI-C); "
        "the library's default is 0.3",
    ))
    return tuple(out)


VOLTAGE_SETS = ("i", "ii")
V1 = 300.0
"""V1 of the asymmetry states, V: the drive's, where the seesaw is largest."""
CENTRE_ON = (0.0, 300.0, 1000.0, 300.0, 0.0)


def _set_voltages(robot, v_set: str) -> list[float]:
    middle = robot.drive.on_voltages[1:-1] if v_set == "i" else FIG17_SET_II
    return [V1, *(float(v) for v in middle), 0.0]


def _solve(robot, voltages, masses, memory: dict, key):
    """A solve warm-started from the previous sample's equilibrium of the same state."""
    eq = solve(robot, voltages, masses=masses, allow_out_of_rating=True,
               initial=memory.get(key))
    memory[key] = eq
    return eq


def _gait(case, direction: str) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the report states the limits
        res = simulate_gait(case.robot, paper_gait(case.robot, direction), cycles=GAIT_CYCLES,
                            substeps=GAIT_SUBSTEPS, mu=case.mu)
    return float(res.steady_per_cycle)


def free_tip(robot, actuator_type: str) -> float:
    """Appendix C: the tip of one actuator clamped level in air (closed form), m."""
    volts = FREE_CANTILEVER_MEASURED[actuator_type][0]
    p = cf.UniformParameters.from_robot(robot)
    k = next(i for i in range(robot.n_actuators)
             if robot.segments[robot.actuator_indices[i]].type == actuator_type)
    gamma = abs(float(robot.table.curvature_per_volt[robot.table.actuator_segments][k]))
    curl = 1.0 if robot.actuator_types[actuator_type].curl == "up" else -1.0
    return cf.free_cantilever_tip_height(curl * gamma * volts, p.w, p.actuator_length)


def predict(case, memory: dict) -> dict[str, float]:
    """Every banded prediction of one sample (module docstring), SI."""
    robot = case.robot
    out = {"max_height_m": float(_solve(robot, list(CENTRE_ON), [], memory, "hump").max_height)}
    edges = platform_edges(robot)
    end = robot.total_length / 2
    for mass in (0.0, END_MASS):
        masses = [(-end, mass), (end, mass)] if mass else []
        for v_set in VOLTAGE_SETS:
            tag = f"set {v_set}" + (f", {mass * 1e3:g} g" if mass else "")
            eq = _solve(robot, _set_voltages(robot, v_set), masses, memory, tag)
            if not mass:
                forces = scale_forces(eq, None, edges)
                for k, f in enumerate(forces):
                    out[f"scales_N[{tag}][{k + 1}]"] = float(f)
            a = asymmetry_of(eq, end_mass=mass)
            out[f"asymmetry[{tag}]"] = a.exact_ratio_left if a.right_half > 0 else math.nan
    for t in FREE_CANTILEVER_MEASURED:
        out[f"free_tip_m[{t}]"] = free_tip(robot, t)
    failed = {}
    for name, direction, sign in (("forward_per_cycle_m", "forward", 1.0),
                                  ("backward_per_cycle_m", "backward", -1.0)):
        try:  # a gait that finds no certified equilibrium costs only its own number
            out[name] = sign * _gait(case, direction)
        except PiezocrawlError as error:
            failed[name] = str(error)
    if failed:
        raise PartialFailure(out, failed)
    return out


def bands(preset: str, samples: int, seed: int = 0, progress=None) -> MonteCarlo:
    """The Monte Carlo of the main predictions for ``preset`` (``progress(k)`` after
    sample k)."""
    return monte_carlo(predict, distributions(), robot=preset, n=samples, seed=seed,
                       progress=progress)


CLAIM_BANDS = {
    "hump_height_2_5cm": "max_height_m",
    "asym_30": "asymmetry[set ii]",
    "asym_70": "asymmetry[set ii, 5 g]",
    "free_p1_2cm": "free_tip_m[P1]",
    "free_p2_1cm": "free_tip_m[P2]",
    "measured_forward": "forward_per_cycle_m",
    "measured_backward": "backward_per_cycle_m",
    "speed_0_8": "forward_per_cycle_m",
}
"""The claims that get a band, and the prediction it is (the speed at 1 cycle/s is the
motion per cycle)."""


def label(name: str) -> tuple[str, str, float]:
    """What a prediction is, the unit the report shows it in and the factor from SI."""
    if name.startswith("scales_N["):
        state, k = name[len("scales_N["):-1].split("][")
        return f"scale {k} reading, {state} (V1 = {V1:g} V)", "mN", 1e3
    if name.startswith("asymmetry["):
        state = name[len("asymmetry["):-1]
        return f"asymmetry (left - right) / right, {state} (V1 = {V1:g} V)", "%", 100.0
    return {
        "max_height_m": ("highest point, central three actuators on (0/300/1000/300/0 V)",
                         "mm", 1e3),
        "free_tip_m[P1]": ("free P1 cantilever in air at 1000 V: tip height", "mm", 1e3),
        "free_tip_m[P2]": ("free P2 cantilever in air at 300 V: tip height", "mm", 1e3),
        "forward_per_cycle_m": ("motion per cycle, forward gait (Coulomb)", "mm", 1e3),
        "backward_per_cycle_m": ("motion per cycle, backward gait (Coulomb), in its "
                                 "direction", "mm", 1e3),
    }[name]


def summary(mc: MonteCarlo, preset: str) -> dict:
    """report.json's ``bands``: the run, the distributions, every prediction's band (SI,
    with its label and the unit the report shows) and the failed samples."""
    out = {"preset": preset, **mc.summary()}
    for name, band in out["bands"].items():
        text, unit, scale = label(name)
        band.update(label=text, shown_unit=unit, shown_scale=scale,
                    shown=mc.band(name).text(scale))
    return out
