"""The value each claim judges, one named function per quantity, and the computed reasons.

Every function takes a preset name and returns SI (a ratio for a factor or a
fraction), from the cached :mod:`.scenarios`; the claims table names them. The
voltages are the preset's drive (the experiment's 300/300/1000/300/300 V) unless
the paper states another for its figure; the paper's own numbers (its printed
model voltage, the Fig. 14 point, the worked example) are named constants here.
"""

from __future__ import annotations

from .. import closed_forms as cf
from . import scenarios as sc
from .paper_numbers import eq, fig

PRESETS = ("paper", "datasheet")

PRINTED_MODEL_V3 = -580.0
"""The model voltage on #3 the paper prints for 1000 V (Fig. 12's caption), V."""
FIG14_V3_MODEL = 600.0
"""|V3| (model volts) at which the paper reads Fig. 14's numbers."""
MASS_FACTOR = 4.0
"""The paper's heavier robot in Figs. 8, 10 and 14."""
FIG10_SIDE_RATIO = 0.3
"""Fig. 10's set-up: V2 = V4 = 0.3 V3."""
WORKED_EXAMPLE = {"left_lifted": 0.10, "suspended_middle": 0.30, "actuator_length": 0.10}
"""Eq. 32's worked example (Sec. IV-B): L_left = 10 cm, L_mid = 30 cm, L = 10 cm, m."""
INCLINE_FRICTION = 0.7
"""The friction coefficient of the paper's 35 degree incline (Sec. VI-C)."""
SCALING = {"length": 0.1, "thickness": 0.1**1.5}
"""Sec. VI-A's example: S_L = 0.1 and S_t = S_L^1.5."""
FREE_CANTILEVER_MEASURED = {"P1": (1000.0, -20e-3), "P2": (300.0, 10e-3)}
"""Appendix C: volts and the measured tip height (m) of a free 10 cm cantilever."""


def _p2_on(preset: str) -> float:
    """The drive's voltage on a P2 actuator (#1), V."""
    return sc.on_voltages(preset)[0]


# ------------------------------------------------------------------ five-actuator shape
def contact_point(preset: str) -> float:
    return sc.contact_point(preset)


def contact_point_printed_v3(preset: str) -> float:
    return sc.contact_point(preset, model_v3=PRINTED_MODEL_V3)


def contact_point_no_gravity(preset: str) -> float:
    return sc.contact_point(preset, g=0.0)


def contact_inside_junction(preset: str) -> float:
    return sc.right_junction(preset) - sc.contact_point(preset)


def drive_model_v3(preset: str) -> float:
    return float(sc.model_voltages(preset, sc.on_voltages(preset))[2])


# ------------------------------------------------------------------ 4x mass factors
def single_tip_ratio_closed_form(preset: str) -> float:
    """Tip height of a clamped actuator at 1x over 4x mass (closed form, Eq. 2/4)."""
    p1, p4 = sc.params(preset), sc.params(preset, MASS_FACTOR)
    k = p1.gamma * _p2_on(preset)
    return cf.clamped_tip_height(k, p1.w, p1.actuator_length) / cf.clamped_tip_height(
        k, p4.w, p4.actuator_length
    )


def single_tip_ratio_exact(preset: str) -> float:
    volts = _p2_on(preset)
    return (
        sc.clamped_single(preset, volts).end_clearance[1]
        / sc.clamped_single(preset, volts, MASS_FACTOR).end_clearance[1]
    )


def hump_ratio_closed_form(preset: str) -> float:
    """Three-actuator centre height at 1x over 4x mass, V2 = V4 = 0.3 V3 (Eq. 11)."""
    v3 = sc.on_voltages(preset)[2]
    vm = sc.model_voltages(preset, (0, FIG10_SIDE_RATIO * v3, v3, FIG10_SIDE_RATIO * v3, 0))
    p1, p4 = sc.params(preset), sc.params(preset, MASS_FACTOR)
    ks = p1.gamma * (abs(vm[2]) + abs(vm[3]))
    return cf.hump_centre_height(ks, p1.w, p1.actuator_length) / cf.hump_centre_height(
        ks, p4.w, p4.actuator_length
    )


def hump_ratio_exact(preset: str) -> float:
    v3 = sc.on_voltages(preset)[2]
    return float(
        sc.clamped_three(preset, v3).height(0.0)
        / sc.clamped_three(preset, v3, MASS_FACTOR).height(0.0)
    )


# ------------------------------------------------------------------ Fig. 14
def gravity_loss_closed_form(preset: str) -> float:
    f = sc.contraction_closed_form
    return 1 - f(preset, FIG14_V3_MODEL) / f(preset, FIG14_V3_MODEL, gravity=False)


def gravity_loss_exact(preset: str) -> float:
    f = sc.contraction_exact
    return 1 - f(preset, FIG14_V3_MODEL) / f(preset, FIG14_V3_MODEL, gravity=False)


def mass_motion_factor_closed_form(preset: str) -> float:
    f = sc.contraction_closed_form
    return f(preset, FIG14_V3_MODEL) / f(preset, FIG14_V3_MODEL, mass_factor=MASS_FACTOR)


def mass_motion_factor_exact(preset: str) -> float:
    f = sc.contraction_exact
    return f(preset, FIG14_V3_MODEL) / f(preset, FIG14_V3_MODEL, mass_factor=MASS_FACTOR)


def fig14_motion_closed_form(preset: str) -> float:
    return sc.contraction_closed_form(preset, FIG14_V3_MODEL)


def fig14_motion_exact(preset: str) -> float:
    return sc.contraction_exact(preset, FIG14_V3_MODEL)


# ------------------------------------------------------------------ asymmetry
def worked_example_ratio(preset: str) -> float:
    w = WORKED_EXAMPLE
    return cf.asymmetry_ratio_paper(w["left_lifted"], w["suspended_middle"], w["actuator_length"])


def asymmetry_formula(preset: str) -> float:
    return sc.asymmetry(preset, "ii", _p2_on(preset)).formula_ratio_paper


def asymmetry_exact(preset: str) -> float:
    return sc.asymmetry(preset, "ii", _p2_on(preset)).exact_ratio_left


def asymmetry_end_masses_formula(preset: str) -> float:
    return sc.asymmetry(preset, "ii", _p2_on(preset), sc.END_MASS).formula_ratio_paper


def asymmetry_end_masses_exact(preset: str) -> float:
    return sc.asymmetry(preset, "ii", _p2_on(preset), sc.END_MASS).exact_ratio_left


# ------------------------------------------------------------------ free cantilevers
def free_tip_height(preset: str, actuator_type: str, volts: float) -> float:
    """Tip height of one actuator clamped horizontally in air (Appendix C), m.

    Positive volts curl a P2 up and a P1 down; gravity always pulls down.
    """
    p = sc.params(preset)
    curl = 1.0 if sc.robot(preset).actuator_types[actuator_type].curl == "up" else -1.0
    kappa = curl * sc.type_curvature_per_volt(preset, actuator_type) * volts
    return cf.free_cantilever_tip_height(kappa, p.w, p.actuator_length)


def free_alpha_needed(preset: str, actuator_type: str, volts: float, tip_height: float) -> float:
    """The free strain per volt that would give ``tip_height`` in the same stack, 1/V."""
    p = sc.params(preset)
    r = sc.robot(preset)
    kappa = cf.free_cantilever_curvature_for_tip(tip_height, p.w, p.actuator_length)
    alpha = r.actuator_types[actuator_type].free_strain_per_volt
    return abs(kappa) / volts * alpha / sc.type_curvature_per_volt(preset, actuator_type)


def free_tip_p1(preset: str) -> float:
    return free_tip_height(preset, "P1", FREE_CANTILEVER_MEASURED["P1"][0])


def free_tip_p2(preset: str) -> float:
    return free_tip_height(preset, "P2", FREE_CANTILEVER_MEASURED["P2"][0])


# ------------------------------------------------------------------ Fig. 18 and the gait
def half_contraction_closed_form(preset: str) -> float:
    return sc.on_contraction_closed_form(preset) / 2


def half_cycle_travel(preset: str) -> float:
    return sc.central_cycle_travel(preset, left_raised=False) / 2


def left_raised_travel(preset: str) -> float:
    return sc.central_cycle_travel(preset, left_raised=True)


def forward_ideal_per_cycle(preset: str) -> float:
    return sc.gait_run(preset, "forward", "ideal").per_cycle


def forward_coulomb_per_cycle(preset: str) -> float:
    return sc.gait_run(preset, "forward", "coulomb").per_cycle


def backward_coulomb_per_cycle(preset: str) -> float:
    """Backward motion per cycle as a positive distance."""
    return -1.0 * sc.gait_run(preset, "backward", "coulomb").per_cycle


# ------------------------------------------------------------------ the rest
def incline_limit(preset: str) -> float:
    return cf.incline_limit_deg(INCLINE_FRICTION)


def scaled_motion_ratio(preset: str) -> float:
    return cf.scaled_motion(1.0, SCALING["length"], SCALING["thickness"])


# --------------------------------------------------------------- computed reasons
def reason_contact_points() -> str:
    v3 = sc.on_voltages("paper")[2]
    return (
        f"the paper solves this case numerically; {v3:.0f} V on P1 is the model voltage "
        f"{drive_model_v3('paper'):.1f} V for the paper preset"
    )


def reason_printed_v3() -> str:
    return (
        f"the printed {PRINTED_MODEL_V3:.0f} V does not give the printed contact points; "
        f"alpha_P1 = alpha_P2/1.7 (the text's factor, {drive_model_v3('paper'):.1f} V) does"
    )


def reason_per_cycle() -> str:
    doubled = 2 * sc.on_contraction_closed_form("datasheet") * 1e3
    loss_paper = 100 * gravity_loss_closed_form("paper")
    loss_ds = 100 * gravity_loss_closed_form("datasheet")
    return (
        "exact model with the paper's ideal anchoring (the raised side's outermost ground "
        "contact holds). A hypothesis for the paper's 1.2 mm: the closed-form hump "
        "contraction with alpha = 1.3 ppm/V, "
        f"doubled ({doubled:.3f} mm for the datasheet preset; docs/model.md, erratum 7). "
        "Against it: the "
        f"paper's own ~22 % gravity loss (Fig. 14) is what alpha = 0.75 ppm/V gives "
        f"({loss_paper:.1f} % paper preset, {loss_ds:.1f} % datasheet, closed form). Beside "
        f"it: {fig('pull_in_push_out')} measures about 1.2 mm of contraction, and the free "
        f"cantilevers of {fig('free_cantilever')} bend 2-3x more than either preset "
        "predicts (stronger actuators than Table I). Not tuned to."
    )


def _reason_free(actuator_type: str) -> str:
    volts, tip = FREE_CANTILEVER_MEASURED[actuator_type]
    a = free_alpha_needed("paper", actuator_type, volts, tip)
    presets = ", ".join(
        f"{p} {sc.robot(p).actuator_types[actuator_type].free_strain_per_volt * 1e6:.3g}"
        for p in PRESETS
    )
    return (
        f"closed form for a free cantilever in air ({eq('no_ground')}, y_no_ground; "
        f"{eq('single_capped')} with L_SUS = L; the exact solver always has a ground). "
        f"The measured tip needs alpha_{actuator_type} = {a * 1e6:.2f} ppm/V in "
        f"the Table I stack (presets: {presets} ppm/V); the small-slope model is itself "
        "stretched at these slopes"
    )


def reason_free_p1() -> str:
    return _reason_free("P1")


def reason_free_p2() -> str:
    return _reason_free("P2")


PAPER_ENERGY = 17e-3
"""The paper's energy per cycle, J (Eq. 36)."""


def reason_energy() -> str:
    c = {p: PAPER_ENERGY / sc.switched_voltage_squares(p) for p in PRESETS}
    have = [p for p in PRESETS if sc.energy_per_cycle(p) is not None]
    text = f"{eq('energy')}, sum C_i V_i^2 over the actuators the gait switches once per cycle"
    if len(have) < len(PRESETS):
        return text + (
            "; a preset without actuator capacitances cannot compute it (erratum 9): 17 mJ "
            f"would need {c['paper'] * 1e9:.1f} nF on every actuator"
        )
    e = sc.energy_per_cycle("paper")
    return text + (
        f" with the datasheet capacitances of the M8514 (erratum 9): {e * 1e3:.1f} mJ, what a "
        "fixed-voltage supply spends charging them (a lower bound: the datasheet's "
        "capacitance is the small-signal one); the paper's 17 mJ is close to half of it, "
        f"1/2 sum C_i V_i^2 = {e * 0.5e3:.1f} mJ, the energy stored in the charged "
        "actuators, which suggests (but does not prove) that the paper evaluated that"
    )


def reason_substrate() -> str:
    ne = sc.substrate_optimum("paper", drop_epoxy=True) * 1e6
    return (
        f"the Appendix B formula ({eq('curvature')}) peaks lower; without the epoxy layer it "
        f"would peak at {ne:.1f} um; the peak is flat"
    )
