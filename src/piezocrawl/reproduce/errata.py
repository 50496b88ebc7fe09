"""The paper's errata as the report lists them (docs/model.md, "Closed forms and their errata").

Each erratum: its number, where the paper prints it, what it prints and the corrected
form; a corrected form may quote computed numbers (the substrate optimum), filled in
by :func:`errata_rows` from the scenarios.
"""

from __future__ import annotations

from . import scenarios
from .paper_numbers import eq, fig

ERRATA = [
    (
        1,
        "Table I: free strain per volt",
        "1.3 ppm/V for P1, 0.75 ppm/V for P2",
        "0.75 ppm/V for P1, 1.3 ppm/V for P2 (body text and datasheet)",
    ),
    (
        2,
        f"Appendix B, {fig('substrate')}: substrate optimum",
        "65 um",
        "{opt:.1f} um from the same formula ({opt_ne:.1f} um without the epoxy layer); a flat peak",
    ),
    (
        3,
        f"{eq('hump_a0')}: three-actuator a0",
        "+(1/384)(qg/EI) L_SUS^4 + ...",
        "a0 = -(1/384)(qg/EI) L_SUS^4 + (L_SUS/4) y_piezo'(L_SUS/2) - y_piezo(L_SUS/2)",
    ),
    (
        4,
        f"{eq('hump_y0')} and text: hump existence",
        "~30 V minimum (no condition given)",
        "y(0) = (qg L_SUS^3/384EI)(3 L_SUS - 4L) >= 0: L_SUS >= 4L/3, gamma S >= 16 qg L^2/(81 EI)",
    ),
    (
        5,
        f"{eq('asymmetry_ratio')}: F_Asymm/F_gR",
        "divides by 'the right half'",
        "the printed form divides by F_g4C + actuator #5; the whole right half gives "
        "2 L_left^2 / (5 L L_mid - L_left^2)",
    ),
    (
        6,
        f"{eq('asymmetry_ratio_volts')}: the ratio with voltages",
        "(V2 + V3) and sqrt(2 qg/EI gamma V1) L",
        "(|V3| + |V4|) and L cbrt(12 gamma L S (qg/EI)^2)",
    ),
    (
        7,
        f"{eq('contraction_four_term')}: four-term contraction",
        "first coefficient 1",
        "first coefficient cbrt(18)/96; valid for 4L/3 <= L_SUS <= 3L",
    ),
    (
        8,
        f"{eq('asymmetry_end_masses')}: end-mass lifted length",
        "not stated",
        "L_left = -m/q + sqrt((m/q)^2 + 2 EI gamma V1/(q g))",
    ),
    (
        9,
        f"{eq('energy')}: 17 mJ per cycle",
        "capacitances from the datasheet, not given",
        "take C_i from the M8514 datasheet (P2 ~7.8, P1 ~0.30 nF/cm^2 x 85 x 14 mm, in "
        "the presets): sum C_i V_i^2 is then about twice 17 mJ; 17 mJ is close to "
        "1/2 sum C_i V_i^2, the stored energy, which suggests but does not prove that the "
        "paper evaluated that (energy claim)",
    ),
]


def errata_rows(preset: str = "paper") -> list[dict]:
    values = {
        "opt": scenarios.substrate_optimum(preset) * 1e6,
        "opt_ne": scenarios.substrate_optimum(preset, drop_epoxy=True) * 1e6,
    }
    return [
        {"number": n, "where": w, "printed": p, "corrected": c.format(**values)}
        for n, w, p, c in ERRATA
    ]
