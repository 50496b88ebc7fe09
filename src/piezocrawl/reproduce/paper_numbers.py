"""The published paper's figure and equation numbers, as IEEEtran numbers its .tex.

IEEEtran numbers figures in the order of their ``figure``/``figure*`` environments
and equations in order of appearance of the numbered ``equation`` environments.
Every number the report cites comes from here, so that users without the .tex get
the same numbers; ``tests/test_reproduce.py`` recounts them from the .tex when it
is available. Each entry carries a ``tex_signature``: a ``\\label`` or a LaTeX
fragment (whitespace ignored) found only in that environment, which is what the
test checks against the counting.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperFigure:
    number: int
    caption: str
    """The paper's caption, shortened."""
    tex_signature: str

    def cite(self, panel: str = "") -> str:
        return f"Fig. {self.number}{f'({panel})' if panel else ''}"


@dataclass(frozen=True)
class PaperEquation:
    number: int
    what: str
    tex_signature: str
    last: int | None = None
    """For a range of equations cited together (Eqs. 34-35)."""

    def cite(self) -> str:
        if self.last is not None:
            return f"Eqs. {self.number}-{self.last}"
        return f"Eq. {self.number}"


F, E = PaperFigure, PaperEquation

FIGURES: dict[str, PaperFigure] = {
    "robot_setup": F(4, "Robot setup: (a) top view; (b) side view", "fig:robot-setup"),
    "trial_shapes": F(
        6,
        "Shape of an actuator curling up, clamped; L_SUS is the largest trial L that keeps "
        "y(x) > 0",
        "fig:single-actuator:self-consistent",
    ),
    "derivatives": F(
        7,
        "Second and first derivatives of the shape caused by piezoelectricity, gravity and "
        "their sum for different suspended lengths",
        "fig:single-actuator:second-derivative",
    ),
    "single_actuator": F(
        8,
        "Suspended length L_SUS and free-end displacement vs voltage, single clamped "
        "actuator (dashed: 4x mass)",
        "fig:single-suspended-length-model-experiment",
    ),
    "three_actuators": F(
        10,
        "Suspended length L_SUS and centre elevation vs voltage, three actuators",
        "fig:three-suspended-length-model-experiment",
    ),
    "five_shape": F(
        12,
        "Numerical solution for the robot shape at 300/300/-580(model)/300/300 V, with and "
        "without gravity",
        "fig:robot-numerical-solution",
    ),
    "shapes_vs_experiment": F(
        13,
        "Robot shapes: five-actuator model vs experiment (steps of a movement cycle)",
        "fig:experiment:robot-shape-model-vs-experiment",
    ),
    "motion_vs_v3": F(
        14,
        "Modelled lateral motion per inchworm cycle vs |V3|",
        "fig:model:move-in-amount-vs-V3",
    ),
    "single_contact_force": F(
        15,
        "Ground contact force of a single clamped actuator and the shape separated into the "
        "effect of the contact force",
        "fig:single-actuator:ground-force-effect",
    ),
    "seesaw": F(
        16,
        "Mechanism of the contact force asymmetry between the two ends (seesaw effect)",
        "fig: five-actuator-robot-model:friction-asymmetry",
    ),
    "asymmetry": F(
        17,
        "Contact force asymmetry F_Asymm and the ratio F_Asymm/F_g,R vs V1, (a) no end "
        "masses, (b) 5 g at each end",
        "fig:model:ground-force-difference-5g-load",
    ),
    "pull_in_push_out": F(
        18,
        "Validation of the motion mechanism: the central section shrinks and expands",
        "fig:experiment:robot-pull-in-push-out",
    ),
    "gait": F(
        19,
        "(a) Motion design of one four-step forward cycle; (c) lateral movement of left end, "
        "centre and right end in each step, experiment and model",
        "fig:movement-model-experiment",
    ),
    "motion_experiment": F(
        20,
        "Inchworm motion: lateral position of the left end, forward and backward",
        "fig:robot-motion-experiment",
    ),
    "frequency": F(
        21,
        "Movement per cycle and speed vs driving frequency",
        "fig:log-movement-frequency",
    ),
    "free_cantilever": F(
        23,
        "Height vs distance of P1 and P2 actuators clamped horizontally at the left end, "
        "in air (Appendix C)",
        "fig:experiment:model-validation-single-actuator-cantilever",
    ),
    "frequency_response": F(
        24,
        "Single-actuator cantilever: oscillation amplitude vs frequency",
        "fig:single-actuator-frequency-response-experiment",
    ),
    "substrate": F(
        25,
        "Bending curvature as a function of substrate thickness",
        "fig:experiment:bending-curvature-vs-substrate-thickness",
    ),
}

EQUATIONS: dict[str, PaperEquation] = {
    "single_shape": E(
        1, "clamped actuator y(x) by superposition", "eq:single-actuator:ysum-formula"
    ),
    "single_lsus": E(
        2, "L_SUS = sqrt(2 EI gamma V/(q g))", "eq:single-actuator:effective-length-formula"
    ),
    "single_capped": E(
        4, "y(x) with L_SUS capped at L", "eq:single-actuator:ysum-result-lsus-limit"
    ),
    "hump_a0": E(8, "three-actuator a0", "eq:three-actuator:a0"),
    "hump_lsus": E(10, "three-actuator L_SUS", "eq:three-actuator:suspended-length"),
    "hump_y0": E(11, "centre height y(0)", "eq:three-actuator:origin-displacement"),
    "contraction_integral": E(
        15, "L_x,contract ~ int_0^{L_SUS/2} y'^2 dx", r"\approx\int_{0}^{L_{\text{SUS}}/2}"
    ),
    "contraction_four_term": E(
        16,
        "four-term contraction",
        r"L_{x,\text{contract}}=&\left(|V_{3}|+|V_{4}|\right)\gamma L^{3}\sqrt[3]",
    ),
    "contraction_3L": E(17, "contraction at L_SUS = 3L", "eq:movement-per-cycle-large-voltage"),
    "no_ground": E(
        18, "y_no_ground, the cantilever without the ground", r"y_{\text{no\_ground}}(x)="
    ),
    "ground_force": E(22, "f_ground of a clamped actuator", r"f_{\text{ground}}(x)="),
    "asymmetry_force": E(31, "F_Asymm = q g L_left^2/L_mid", r"F_{\text{Asymm}}&=2\Delta"),
    "asymmetry_ratio": E(32, "F_Asymm/F_g,R", "eq:model:difference-ratio-ground-force"),
    "asymmetry_ratio_volts": E(
        33, "F_Asymm/F_g,R with voltages substituted", r"=\frac{2\gamma V_{1}}"
    ),
    "asymmetry_end_masses": E(
        34, "F_Asymm and F_Asymm/F_g,R with end masses", r"2m_{\text{load}}gL_{\text{SUS,LEFT}}", 35
    ),
    "energy": E(36, "energy per cycle sum C_i V_i^2", r"\varepsilon=\sum_{i=1}^{5}"),
    "simple_motion": E(37, "L_x = (V3+V4)^2 gamma^2 L^3/18", "eq:movement-per-cycle-simple"),
    "curvature": E(38, "kappa = alpha V z_1 E_1 h_1/EI = gamma V", "eq:curvature"),
}


def fig(key: str, panel: str = "") -> str:
    """``"Fig. N"`` (or ``"Fig. N(c)"``) for a figure key of :data:`FIGURES`."""
    return FIGURES[key].cite(panel)


def eq(key: str) -> str:
    """``"Eq. N"`` for an equation key of :data:`EQUATIONS`."""
    return EQUATIONS[key].cite()


GAIT_STEP_TABLE = (
    # (step, model (left end, centre, right end), experiment (same)), mm, as printed in
    # Fig. 19(c); the experiment's error is 0.2 mm for all movements
    (1, ("0", "0", "0"), ("0", "0", "0")),
    (2, ("1.2", "0.6", "0"), ("1.0", "0.5", "0")),
    (3, ("0", "0", "0"), ("0", "0", "0")),
    (4, ("0", "0.6", "1.2"), ("0", "0.5", "1.0")),
)
"""The paper's Fig. 19(c) table: lateral movement in each step of the forward cycle."""


# ------------------------------------------------------- held-out measurements
@dataclass(frozen=True)
class Measurement:
    """A number the paper reports, set beside the hypotheses' predictions (never fitted).

    ``kind`` says what the paper's text makes of it: ``"experiment"`` (measured on the
    prototype: it scores the hypotheses) or ``"model"`` (the paper's own model number:
    shown beside the predictions, never scored). The band is ``value +- band``; the
    paper gives no error bars as numbers for the force asymmetry, so its band is a
    reading uncertainty chosen here and said so in ``band_source``.
    """

    key: str
    what: str
    value: float
    unit: str
    band: float
    band_source: str
    kind: str
    cites: str
    quote: str

    @property
    def low(self) -> float:
        return self.value - self.band

    @property
    def high(self) -> float:
        return self.value + self.band

    def holds(self, predicted: float) -> bool:
        """Whether ``predicted`` falls within the band (nan never does)."""
        return bool(self.low <= predicted <= self.high)


M = Measurement
MEASUREMENTS: dict[str, Measurement] = {
    m.key: m
    for m in (
        M(
            "asymmetry",
            "five-scale force asymmetry, no end masses: (left - right) / right, the largest "
            "over V1 and the two voltage sets",
            0.30,
            "",
            0.10,
            "chosen reading uncertainty: the paper plots standard-deviation error bars "
            "without giving them as numbers and states the value as 'as much as 30 %'; "
            "+-10 percentage points (a third of the value) is taken as the reading "
            "uncertainty of that statement",
            "experiment",
            f"{fig('asymmetry', 'a')}; Sec. IV-B, 'Experiments'",
            "Model and experiments match well. For our parameters with real-world "
            "actuators, the ground contact force is as much as 30% higher on the left end "
            "than on the right end.",
        ),
        M(
            "asymmetry_5g",
            "force asymmetry with 5 g at each end (the paper's model number)",
            0.70,
            "",
            0.10,
            "the same reading uncertainty as without masses",
            "model",
            f"{fig('asymmetry', 'b')}; Sec. IV-B, 'Discrete masses'; Sec. VI, 'Surface "
            "variability or incline'",
            "The difference is boosted to 70% from an earlier value of 30%. (Sec. VI: "
            "'Without an extra payload, the difference reaches 14% and with an extra 5 "
            "grams on both ends, it reaches 70%': beside the 14 % of the seesaw's worked "
            f"example, a model number; the seesaw formula, {eq('asymmetry_end_masses')}, "
            "gives 68 % at set (ii), V1 = 300 V; the figure's measured points are not "
            "given as numbers)",
        ),
        M(
            "forward",
            "motion per cycle, forward gait",
            0.78e-3,
            "m",
            0.2e-3,
            f"the paper's stated experimental error of every movement ({fig('gait', 'c')})",
            "experiment",
            f"{fig('motion_experiment')}; Sec. V",
            "The robot moves 0.78 mm on average for each cycle of forward motion",
        ),
        M(
            "backward",
            "motion per cycle, backward gait (in its own direction)",
            0.66e-3,
            "m",
            0.2e-3,
            f"the paper's stated experimental error of every movement ({fig('gait', 'c')})",
            "experiment",
            f"{fig('motion_experiment')}; Sec. V",
            "and 0.66 mm/cycle for backward motion",
        ),
    )
}
"""The held-out measurements of issue #11 item 5, with where each comes from."""

INCLINE_NOTE = (
    "The paper measured no motion on an incline: Sec. VI, 'Surface variability or "
    "incline', gives only the no-slide condition theta_slope < arctan(mu) (35 deg for "
    "mu = 0.7). The incline columns are predictions only."
)
