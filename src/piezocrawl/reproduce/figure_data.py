"""What each figure draws, computed once per run from the cached scenarios.

One function per figure, ``(preset, quick) -> data``; the figure modules only
draw what these return. A sweep's grid is coarser in a quick run; the points a
claim quotes are always on it (:func:`with_points`). The paper's voltages for a
figure (its sweep ranges) are named here; the robot's come from the preset.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import closed_forms as cf
from ..equilibrium import Equilibrium
from ..gait import paper_gait
from ..laminate import Laminate, ThicknessSweep, substrate_sweep
from . import quantities as q
from . import scenarios as sc
from .paper_numbers import GAIT_STEP_TABLE

SMALL_SLOPE_LIMIT = 0.3
"""Largest slope (rad, ~17 deg) up to which the report trusts the small-slope beam
model: there the slope-squared contraction integral is off by ~theta^2/4 ~ 2 %."""
MASS_FACTORS = (1.0, q.MASS_FACTOR)
"""The robot as built and the paper's heavier one (Figs. 8, 10)."""
PRESETS = q.PRESETS


def sweep_points(n_full: int, quick: bool) -> int:
    return max(6, n_full // 4) if quick else n_full


def with_points(grid: np.ndarray, *values: float) -> np.ndarray:
    """The grid plus the claims' own points, so the figure shows the claimed numbers."""
    return np.union1d(grid, np.asarray(values, dtype=float))


# ------------------------------------------------------------------ single actuator
@dataclass(frozen=True)
class TrialShapes:
    """Eq. 1 for trial suspended lengths at a voltage that lifts 60 % of an actuator."""

    volts: float
    curvature: float
    """Natural curvature at ``volts``, 1/m."""
    suspended_length: float
    """L_SUS of Eq. 2, m."""
    trial_lengths: np.ndarray
    x: tuple[np.ndarray, ...]
    """Distance from each trial's lift-off point, m."""
    height: tuple[np.ndarray, ...]
    """Eq. 1's y for each trial, m."""
    derivatives: tuple[cf.TrialDerivatives, ...]
    """y'' and y' of Eq. 1 for the trials Fig. 7 shows (the 2nd, 3rd = L_SUS and 5th)."""


FIG7_TRIALS = [1, 2, 4]
"""Which trials Fig. 7 draws: one shorter than L_SUS, L_SUS, one longer."""


@sc.cached
def trial_shapes(preset: str, quick: bool = False) -> TrialShapes:
    p = sc.params(preset)
    volts = sc.single_lift_voltage(preset, 0.6)
    ls = cf.clamped_suspended_length(p.gamma * volts, p.w)
    trials = ls * np.array([0.6, 0.8, 1.0, 1.15, 1.3])
    k = p.gamma * volts
    xs = tuple(np.linspace(0, lt, 300) for lt in trials)
    return TrialShapes(
        volts=volts,
        curvature=k,
        suspended_length=ls,
        trial_lengths=trials,
        x=xs,
        height=tuple(
            cf.clamped_trial_shape(x, k, p.w, lt) for x, lt in zip(xs, trials, strict=True)
        ),
        derivatives=tuple(
            cf.clamped_trial_derivatives(xs[i], k, p.w, trials[i]) for i in FIG7_TRIALS
        ),
    )


@dataclass(frozen=True)
class TwinSweep:
    """Two quantities against a voltage for one mass factor: closed-form lines on a grid
    and exact-solver markers on a coarser one, SI (the left and the right axis)."""

    mass_factor: float
    volts: np.ndarray
    left: np.ndarray
    right: np.ndarray
    marker_volts: np.ndarray
    left_exact: np.ndarray
    right_exact: np.ndarray


def _with_exact(factor, volts, left, right, marker_volts, equilibria, height) -> TwinSweep:
    """Closed-form curves and, at ``marker_volts``, the exact solver's L_SUS and
    ``height(equilibrium)``."""
    return TwinSweep(
        mass_factor=factor,
        volts=volts,
        left=left,
        right=right,
        marker_volts=marker_volts,
        left_exact=np.array([e.suspended_length for e in equilibria]),
        right_exact=np.array([height(e) for e in equilibria]),
    )


@sc.cached
def single_actuator(preset: str, quick: bool = False) -> tuple[TwinSweep, ...]:
    """Fig. 8: L_SUS (left) and tip height (right) of one clamped P2 actuator over its
    rated range, 1x and 4x mass."""
    r = sc.robot(preset)
    volts = np.linspace(0, r.actuator_types["P2"].voltage_max, sweep_points(37, quick))
    out = []
    for factor in MASS_FACTORS:
        p = sc.params(preset, factor)
        L = p.actuator_length
        vv = with_points(volts[1::3], sc.on_voltages(preset)[0])
        ex = [sc.clamped_single(preset, float(v), factor) for v in vv]
        lsus = np.array([cf.clamped_suspended_length(p.gamma * v, p.w, L) for v in volts])
        tip = np.array([cf.clamped_tip_height(p.gamma * v, p.w, L) for v in volts])
        out.append(_with_exact(factor, volts, lsus, tip, vv, ex, lambda e: e.end_clearance[1]))
    return tuple(out)


@sc.cached
def three_actuators(preset: str, quick: bool = False) -> tuple[TwinSweep, ...]:
    """Fig. 10: L_SUS (left) and centre height (right) of #2-#4, edges flat, against the
    experimental V3 up to the drive's, V2 = V4 = 0.3 V3; NaN where there is no hump
    (below the threshold, erratum 4)."""
    v3 = np.linspace(0, sc.on_voltages(preset)[2], sweep_points(41, quick))
    ratio = q.FIG10_SIDE_RATIO
    out = []
    for factor in MASS_FACTORS:
        p = sc.params(preset, factor)
        L = p.actuator_length
        vm = np.array([sc.model_voltages(preset, (0, ratio * v, v, ratio * v, 0)) for v in v3])
        ks = p.gamma * (np.abs(vm[:, 2]) + np.abs(vm[:, 3]))
        lsus = np.array([cf.hump_suspended_length(k, p.w, L) for k in ks])
        h0 = np.array([cf.hump_centre_height(k, p.w, L) for k in ks])
        valid = (h0 >= 0) & (ks > 0)
        vv = with_points(v3[2::4], sc.on_voltages(preset)[2])
        ex = [sc.clamped_three(preset, float(v), factor) for v in vv]
        # no hump below the threshold (erratum 4): nothing to draw there
        lsus, h0 = np.where(valid, lsus, np.nan), np.where(valid, h0, np.nan)
        out.append(_with_exact(factor, v3, lsus, h0, vv, ex, lambda e: float(e.height(0.0))))
    return tuple(out)


@dataclass(frozen=True)
class SingleContactForce:
    """Fig. 15: one clamped actuator at the voltage that lifts half of it (Eq. 2)."""

    volts: float
    equilibrium: Equilibrium
    """The exact solution (its force density, point forces and shape)."""
    weight_per_length: float
    """q g times the width, N/m."""
    distance: np.ndarray
    """From the clamp, m."""
    density: np.ndarray
    height: np.ndarray
    without_ground: np.ndarray
    from_ground: np.ndarray


@sc.cached
def single_contact_force(preset: str, quick: bool = False) -> SingleContactForce:
    p = sc.params(preset)
    L = p.actuator_length
    volts = sc.single_lift_voltage(preset, 0.5)
    k = p.gamma * volts
    eq_ = sc.clamped_single(preset, volts)
    s = np.linspace(0, L, 401)
    x = s - L / 2
    return SingleContactForce(
        volts=volts,
        equilibrium=eq_,
        weight_per_length=p.weight_per_length,
        distance=s,
        density=eq_.force_density(x),
        height=eq_.height(x),
        without_ground=cf.clamped_shape_without_ground(s, k, p.w, L),
        from_ground=cf.clamped_shape_from_ground(s, k, p.w, L),
    )


# ------------------------------------------------------------------ five actuators
@dataclass(frozen=True)
class FiveShape:
    """Fig. 12: the robot at the drive's voltages with and without gravity."""

    voltages: str
    """The drive's voltages as the title gives them ('300/300/1000/300/300')."""
    with_gravity: Equilibrium
    without_gravity: Equilibrium
    contact_with_gravity: float
    contact_without_gravity: float


@sc.cached
def five_shape(preset: str, quick: bool = False) -> FiveShape:
    on = sc.on_voltages(preset)
    return FiveShape(
        voltages="/".join(f"{v:g}" for v in on),
        with_gravity=sc.equilibrium(preset, on),
        without_gravity=sc.equilibrium(preset, on, g=0.0),
        contact_with_gravity=sc.contact_point(preset),
        contact_without_gravity=sc.contact_point(preset, g=0.0),
    )


@sc.cached
def gait_shapes(preset: str, quick: bool = False) -> tuple[tuple[str, tuple, Equilibrium], ...]:
    """Fig. 19(a): (label, physical voltages, equilibrium) of each step of the gait."""
    g = paper_gait(sc.robot(preset))
    out = []
    for state, label in zip(g.states, g.labels, strict=True):
        volts = tuple(float(v) for v in state)
        out.append((label, volts, sc.equilibrium(preset, volts)))
    return tuple(out)


@dataclass(frozen=True)
class MotionCurve:
    label: str
    v3: np.ndarray
    closed_form: np.ndarray
    marker_v3: np.ndarray
    exact: np.ndarray


@sc.cached
def motion_vs_v3(preset: str, quick: bool = False) -> tuple[MotionCurve, ...]:
    """Fig. 14: motion per cycle against |V3| (model) with gravity, 4x mass, without."""
    v3 = np.linspace(0, q.FIG14_V3_MODEL, sweep_points(31, quick))
    out = []
    for label, kw in (
        ("with gravity", {}),
        ("4x mass", {"mass_factor": q.MASS_FACTOR}),
        ("no gravity", {"gravity": False}),
    ):
        vv = with_points(v3[::3], q.FIG14_V3_MODEL)
        out.append(
            MotionCurve(
                label=label,
                v3=v3,
                closed_form=np.array(
                    [sc.contraction_closed_form(preset, float(v), **kw) for v in v3]
                ),
                marker_v3=vv,
                exact=np.array([sc.contraction_exact(preset, float(v), **kw) for v in vv]),
            )
        )
    return tuple(out)


ASYMMETRY_QUANTITIES = (
    ("formula_force", "exact_force_left"),
    ("formula_ratio_paper", "exact_ratio_left"),
)
"""Fig. 17's two rows: F_Asymm (N) and F_Asymm / F_g,R, formula and exact."""


@sc.cached
def asymmetry(preset: str, quick: bool = False) -> tuple[np.ndarray, dict]:
    """Fig. 17: V1 and {(end mass, voltage set, quantity): values} (SI)."""
    v1 = with_points(
        np.linspace(0, sc.robot(preset).actuator_types["P2"].voltage_max, sweep_points(25, quick)),
        sc.on_voltages(preset)[0],
    )
    values = {}
    for m in (0.0, sc.END_MASS):
        for v_set in ("i", "ii"):
            states = [sc.asymmetry(preset, v_set, float(v), m) for v in v1]
            for pair in ASYMMETRY_QUANTITIES:
                for name in pair:
                    values[m, v_set, name] = np.array([getattr(a, name) for a in states])
    return v1, values


# ------------------------------------------------------------------ gait
@sc.cached
def step_table(preset: str, quick: bool = False) -> tuple[tuple[str, sc.StepRow, tuple], ...]:
    """Fig. 19(c): (mode, our step, the paper's (model, measured) L/C/R) per step."""
    paper = {step: (model, measured) for step, model, measured in GAIT_STEP_TABLE}
    return tuple(
        (mode, s, paper[k])
        for mode in ("ideal", "coulomb")
        for k, s in enumerate(sc.gait_run(preset, "forward", mode).steps, start=1)
    )


@sc.cached
def trajectories(preset: str, quick: bool = False) -> dict[tuple[str, str], sc.GaitRun]:
    """Fig. 20: the gait runs by (direction, mode)."""
    return {
        (d, m): sc.gait_run(preset, d, m)
        for d in ("forward", "backward")
        for m in ("ideal", "coulomb")
    }


# ------------------------------------------------------------------ appendix
@dataclass(frozen=True)
class FreeCantilever:
    preset: str
    actuator_type: str
    volts: float
    x: np.ndarray
    height: np.ndarray
    tip: float


@sc.cached
def free_cantilevers(preset: str, quick: bool = False) -> tuple[FreeCantilever, ...]:
    """Fig. 23: both actuator types in air for every preset, ``preset`` first."""
    out = []
    for name in (preset, *(p for p in PRESETS if p != preset)):
        p = sc.params(name)
        x = np.linspace(0, p.actuator_length, 200)
        for typ, (volts, _) in q.FREE_CANTILEVER_MEASURED.items():
            curl = 1.0 if sc.robot(name).actuator_types[typ].curl == "up" else -1.0
            k = curl * sc.type_curvature_per_volt(name, typ) * volts
            out.append(
                FreeCantilever(
                    preset=name,
                    actuator_type=typ,
                    volts=volts,
                    x=x,
                    height=cf.free_cantilever_shape(x, k, p.w, p.actuator_length),
                    tip=q.free_tip_height(name, typ, volts),
                )
            )
    return tuple(out)


@sc.cached
def substrate(preset: str, quick: bool = False) -> tuple[ThicknessSweep, ThicknessSweep]:
    """Fig. 25: curvature per volt against the substrate's thickness, the Table I stack
    and the same without its epoxy layer."""
    r = sc.robot(preset)
    lam = sc.actuator_laminate(preset)
    alpha = r.actuator_types[r.reference_type].free_strain_per_volt
    h = np.linspace(5e-6, 200e-6, 196)
    return (
        substrate_sweep(lam, alpha, h),
        substrate_sweep(Laminate(layers=[lam.layers[0], lam.layers[2]]), alpha, h),
    )


def scaling_validity(preset: str, length_scale, thickness_scale):
    """Largest hump slope after scaling (it goes as S_L/S_t) and whether it is small."""
    slope = sc.on_hump_max_slope(preset) * np.asarray(length_scale) / np.asarray(thickness_scale)
    return slope, slope <= SMALL_SLOPE_LIMIT


THICKNESS_SCALES = (0.03, 0.1, 0.3, 1.0)


@dataclass(frozen=True)
class Scaling:
    """Sec. VI-A: motion per cycle (m) against S_L for each S_t, and for S_t = S_L^1.5."""

    base: float
    length_scale: np.ndarray
    motion: dict[float, np.ndarray]
    valid: dict[float, np.ndarray]
    unchanged: np.ndarray
    unchanged_valid: np.ndarray


@sc.cached
def scaling(preset: str, quick: bool = False) -> Scaling:
    s_l = np.logspace(-1.5, 0.5, 81)
    base = sc.on_contraction_closed_form(preset)
    return Scaling(
        base=base,
        length_scale=s_l,
        motion={
            s_t: np.array([cf.scaled_motion(base, a, s_t) for a in s_l]) for s_t in THICKNESS_SCALES
        },
        valid={s_t: scaling_validity(preset, s_l, s_t)[1] for s_t in THICKNESS_SCALES},
        unchanged=np.array([cf.scaled_motion(base, a, a**1.5) for a in s_l]),
        unchanged_valid=scaling_validity(preset, s_l, s_l**1.5)[1],
    )
