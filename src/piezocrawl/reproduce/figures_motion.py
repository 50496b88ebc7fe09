"""The motion and appendix figures: paper Figs. 14, 17, 19(c), 20, 23, 25 and Sec. VI-A.

Each ``draw_*(figure, data, preset)`` draws :mod:`.figure_data`'s numbers into an
empty matplotlib figure; nothing here solves or imports matplotlib.
"""

from __future__ import annotations

import numpy as np

from .figure_data import ASYMMETRY_QUANTITIES, SMALL_SLOPE_LIMIT
from .figures_common import band_label, mm, title
from .paper_numbers import MEASUREMENTS, eq, fig
from .quantities import FREE_CANTILEVER_MEASURED
from .scenarios import GAIT_CYCLES

MOTION_COLOURS = {"with gravity": "tab:blue", "4x mass": "tab:purple", "no gravity": "tab:green"}
FIG14_PAPER_BAND_MM = (1.1, 1.3)
"""The paper's motion per cycle at |V3| = 600 V (Fig. 14), mm."""


def draw_motion_vs_v3(figure, data, preset: str) -> None:
    """Paper Fig. 14: motion per cycle vs |V3| (model), V2 = V4 = 0.5|V3|, g / 4x / no g."""
    ax = figure.subplots()
    for curve in data:
        colour = MOTION_COLOURS[curve.label]
        ax.plot(
            curve.v3,
            curve.closed_form * 1e3,
            "-",
            color=colour,
            label=f"{curve.label}, closed form",
        )
        ax.plot(
            curve.marker_v3,
            curve.exact * 1e3,
            "o",
            mfc="none",
            color=colour,
            label=f"{curve.label}, exact (5 actuators)",
        )
    lo, hi = FIG14_PAPER_BAND_MM
    ax.axhspan(lo, hi, color="0.85", zorder=0, label=f"paper: {lo}-{hi} mm")
    ax.set_xlabel("|V3| (model volts); V2 = V4 = 0.5 |V3|, V1 = V5 = 0")
    ax.set_ylabel("motion per cycle L_x,contract (mm)")
    title(ax, f"Lateral motion per cycle ({fig('motion_vs_v3')}, {eq('contraction_3L')})", preset)
    ax.legend(fontsize=7, frameon=False)
    ax.grid(alpha=0.3)
    figure.tight_layout()


ASYMMETRY_LEGEND = {"fontsize": 7, "frameon": False}
SET_COLOURS = (("i", "tab:blue"), ("ii", "tab:orange"))


def draw_asymmetry(figure, data, preset: str) -> None:
    """Paper Fig. 17: F_Asymm and F_Asymm/F_gR vs V1, both voltage sets, 0 and 5 g."""
    v1, values = data
    masses = sorted({m for m, _, _ in values})
    axes = figure.subplots(2, 2, sharex=True, sharey="row")
    for col, m in enumerate(masses):
        for v_set, colour in SET_COLOURS:
            for ax, (formula, exact), scale in zip(
                axes[:, col], ASYMMETRY_QUANTITIES, (1e3, 100.0), strict=True
            ):
                ax.plot(
                    v1,
                    values[m, v_set, formula] * scale,
                    "-",
                    color=colour,
                    label=f"set ({v_set}) seesaw formula",
                )
                ax.plot(
                    v1,
                    values[m, v_set, exact] * scale,
                    "o",
                    mfc="none",
                    color=colour,
                    label=f"set ({v_set}) exact solver",
                )
        axes[0, col].set_title(
            f"({'ab'[col]}) " + ("no end masses" if m == 0 else f"{m * 1e3:g} g at each end"),
            fontsize=9,
        )
        axes[1, col].set_xlabel("V1 (V)")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("F_Asymm, left - right (mN)")
    axes[1, 0].set_ylabel("F_Asymm / F_g,R (%)")
    axes[0, 1].legend(**ASYMMETRY_LEGEND)
    figure.suptitle(
        f"Contact force asymmetry vs V1 ({fig('asymmetry')}, {eq('asymmetry_ratio')}, "
        f"{eq('asymmetry_end_masses')}): set (i) 300/1000/300 V, set (ii) 50/120/50 V,"
        f" V5 = 0 [preset '{preset}']",
        fontsize=9,
    )
    figure.tight_layout()


STEP_TABLE_COLUMNS = [
    "mode",
    "step",
    "left tip (mm)",
    "left foot (mm)",
    "centre (mm)",
    "right foot (mm)",
    "right tip (mm)",
    "holds",
    "paper's model\nL / C / R (mm)",
    "experiment\nL / C / R (mm)",
]


def draw_step_table(figure, data, preset: str) -> None:
    """Paper Fig. 19(c) as a figure: motion of the tips, feet and centre in each step.

    The tips are the strip's ends (often in the air); the feet are the outermost ground
    contact on each side, followed as a material point; "holds" is the side whose foot
    does not slide."""
    ax = figure.subplots()
    ax.axis("off")
    rows = [
        [mode, s.label]
        + [mm(v) for v in (s.left_tip, s.left_foot, s.centre, s.right_foot, s.right_tip)]
        + [s.anchor, " / ".join(model), " / ".join(measured)]
        for mode, s, (model, measured) in data
    ]
    table = ax.table(
        cellText=rows, colLabels=STEP_TABLE_COLUMNS, cellLoc="center", bbox=(0.0, 0.0, 1.0, 1.0)
    )
    table.auto_set_font_size(False)
    table.set_fontsize(7)
    title(
        ax,
        f"Motion in each step of the forward gait ({fig('gait', 'c')}): ours beside the "
        "paper's model and experiment (left end / centre / right end, +-0.2 mm)",
        preset,
    )
    figure.tight_layout()


MEASURED_PER_CYCLE = {"forward": "0.78", "backward": "-0.66"}
"""Fig. 20's measured motion per cycle, mm, as printed."""


def draw_trajectories(figure, data, preset: str) -> None:
    """Paper Fig. 20: left-end position over the cycles, forward and backward."""
    axes = figure.subplots(1, 2, sharey=True)
    for ax, (direction, measured) in zip(axes, MEASURED_PER_CYCLE.items(), strict=True):
        for mode, colour in (("ideal", "tab:blue"), ("coulomb", "tab:red")):
            r = data[direction, mode]
            ax.plot(
                r.time,
                r.left_tip * 1e3,
                "o-",
                ms=3,
                color=colour,
                label=f"{mode}: {r.per_cycle * 1e3:.3f} mm/cycle",
            )
        ax.set_title(
            f"({'ab'[direction == 'backward']}) {direction} (measured {measured} mm/cycle)",
            fontsize=9,
        )
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, frameon=False)
    axes[0].set_ylabel("left tip position (mm)")
    figure.suptitle(
        f"Inchworm trajectories ({fig('motion_experiment')}) [preset '{preset}']", fontsize=10
    )
    figure.tight_layout()


TYPE_COLOURS = {"P1": "tab:purple", "P2": "tab:green"}


def draw_free_cantilever(figure, data, preset: str) -> None:
    """Paper Fig. 23: P1 (1000 V) and P2 (300 V) cantilevers in air, both presets vs
    the measured tip heights (~2 cm down, ~1 cm up)."""
    ax = figure.subplots()
    for c in data:
        ax.plot(
            c.x * 1e3,
            c.height * 1e3,
            "-" if c.preset == preset else "--",
            color=TYPE_COLOURS[c.actuator_type],
            label=f"{c.actuator_type} {c.volts:g} V, preset '{c.preset}' "
            f"(tip {c.tip * 1e3:.1f} mm)",
        )
    length_mm = data[0].x[-1] * 1e3
    for typ, marker, words in (("P1", "v", "~2 cm down"), ("P2", "^", "~1 cm up")):
        tip = FREE_CANTILEVER_MEASURED[typ][1]
        ax.plot(
            [length_mm],
            [tip * 1e3],
            marker,
            color=TYPE_COLOURS[typ],
            ms=9,
            label=f"measured {typ}: {words}",
        )
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("distance from the clamp (mm)")
    ax.set_ylabel("height (mm)")
    others = list(dict.fromkeys(c.preset for c in data if c.preset != preset))
    ax.set_title(
        f"Free cantilevers in air ({fig('free_cantilever')}, {eq('no_ground')}): "
        f"preset '{preset}' solid, " + ", ".join(f"'{p}' dashed" for p in others),
        fontsize=9,
    )
    ax.legend(fontsize=7, frameon=False, loc="lower left")
    ax.grid(alpha=0.3)
    figure.tight_layout()


PAPER_SUBSTRATE_OPTIMUM_UM = 65
"""The substrate thickness of maximum curvature the paper prints (Appendix B), um."""


def draw_substrate(figure, data, preset: str) -> None:
    """Paper Fig. 25: curvature per volt vs substrate thickness."""
    sweep, no_epoxy = data
    ax = figure.subplots()
    # curvature per volt in 1/(m kV): numbers of order 1
    ax.plot(sweep.thickness * 1e6, sweep.curvature_per_volt * 1e3, label="Table I stack")
    ax.plot(
        no_epoxy.thickness * 1e6,
        no_epoxy.curvature_per_volt * 1e3,
        "--",
        label="without the epoxy layer",
    )
    # the optima (49.7, 62.4 um) sit left of the paper's 65 um line: the first label goes
    # left of its own line, the second above the peak and right of the 65 um line, so
    # that no line crosses a label
    for s, c, offset, ha in (
        (sweep, "tab:blue", (-4, -12), "right"),
        (no_epoxy, "tab:orange", (16, 5), "left"),
    ):
        ax.axvline(s.optimum_thickness * 1e6, color=c, lw=0.8, ls=":")
        ax.annotate(
            f"{s.optimum_thickness * 1e6:.1f} \u00b5m",
            (s.optimum_thickness * 1e6, s.optimum_curvature_per_volt * 1e3),
            textcoords="offset points",
            xytext=offset,
            ha=ha,
            fontsize=8,
            color=c,
        )
    bottom, top = ax.get_ylim()
    ax.set_ylim(bottom, top + 0.06 * (top - bottom))
    paper = PAPER_SUBSTRATE_OPTIMUM_UM
    ax.axvline(paper, color="k", lw=0.8)
    ax.text(
        paper + 1,
        ax.get_ylim()[0] + 0.05 * np.ptp(ax.get_ylim()),
        f"paper: {paper} \u00b5m",
        fontsize=8,
    )
    ax.set_xlabel("substrate thickness (\u00b5m)")
    ax.set_ylabel("curvature per volt (m$^{-1}$ kV$^{-1}$)")
    title(ax, f"Curvature vs substrate thickness ({fig('substrate')}; erratum 2)", preset)
    ax.legend(fontsize=8, frameon=False)
    figure.tight_layout()


SCALE_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")


def draw_scaling(figure, data, preset: str) -> None:
    """Sec. VI-A: motion per cycle vs length and thickness scaling, L_x ~ S_L^3/S_t^2
    (Eq. 37), solid only where the scaled hump's slope stays small."""
    s_l = data.length_scale
    ax = figure.subplots()
    lowest = np.inf
    for (s_t, motion_m), c in zip(data.motion.items(), SCALE_COLOURS, strict=True):
        motion = motion_m * 1e3
        lowest = min(lowest, float(motion.min()))
        ok = data.valid[s_t]
        ax.loglog(s_l, np.where(ok, motion, np.nan), "-", color=c, label=f"S_t = {s_t:g}")
        ax.loglog(s_l, np.where(~ok, motion, np.nan), ":", color=c, lw=1)
        if (~ok).any() and ok.any():
            i = np.argmin(ok)
            ax.plot(s_l[i], motion[i], "x", color=c, ms=7)
    unchanged, ok = data.unchanged * 1e3, data.unchanged_valid
    ax.loglog(s_l, np.where(ok, unchanged, np.nan), "k--", label="S_t = S_L^1.5 (motion unchanged)")
    ax.loglog(s_l, np.where(~ok, unchanged, np.nan), "k:", lw=1)
    ax.plot([], [], "k:", lw=1, label=f"slope > {SMALL_SLOPE_LIMIT} rad: small-slope model fails")
    ax.plot([], [], "kx", ms=7, ls="none", label=f"where the slope reaches {SMALL_SLOPE_LIMIT} rad")
    # every curve starts inside the axes (S_t = 1 reaches 5e-6 mm at the smallest S_L)
    ax.set_ylim(10.0 ** np.floor(np.log10(lowest)), 1e3)
    ax.set_xlabel("length scale S_L")
    ax.set_ylabel("motion per cycle (mm)")
    title(
        ax,
        f"Scaling, L_x ~ S_L^3 / S_t^2 (Sec. VI-A, {eq('simple_motion')})\nunscaled "
        f"(S_L = S_t = 1): {data.base * 1e3:.3f} mm per cycle",
        preset,
    )
    ax.legend(fontsize=7, frameon=False)
    ax.grid(alpha=0.3, which="both")
    figure.tight_layout()


# ------------------------------------------------------------------ uncertainty bands
def band_asymmetry(figure, data, mc, preset: str) -> None:
    """Fig. 17's bands: the exact ratio's 5-95 % band at V1 = 300 V (both sets, both
    masses) as error bars on the lower row, the measured 'up to 30 %' beside it."""
    lower = figure.axes[2:4]
    masses = sorted({m for m, _, _ in data[1]})
    for ax, m in zip(lower, masses, strict=True):
        for k, (v_set, colour) in enumerate(SET_COLOURS):
            name = f"asymmetry[set {v_set}" + (f", {m * 1e3:g} g]" if m else "]")
            b = mc.band(name)
            ax.errorbar([300.0 + 6 * (2 * k - 1)], [b.median * 100],
                        yerr=[[(b.median - b.low) * 100], [(b.high - b.median) * 100]],
                        fmt="D", ms=4, color=colour, capsize=3,
                        label=f"set ({v_set}) exact, {band_label(b, 100, '%')}")
    measured = MEASUREMENTS["asymmetry"]
    lower[0].axhspan(measured.low * 100, measured.high * 100, color="0.9", zorder=0,
                     label=f"measured: up to {measured.value * 100:g} % (+-"
                     f"{measured.band * 100:g}, reading)")
    for ax in lower:
        # only the bands' entries: the curves' legend is the upper right panel's
        shown = [(h, t) for h, t in zip(*ax.get_legend_handles_labels(), strict=True)
                 if "5-95" in t or t.startswith("measured")]
        ax.legend(*zip(*shown, strict=True), loc="upper left", **ASYMMETRY_LEGEND)


def band_trajectories(figure, data, mc, preset: str) -> None:
    """Fig. 20's bands: the Coulomb motion per cycle's 5-95 % band as a fan from the
    start, beside the measured motion per cycle (the backward gait's band and its
    legend negative, as its curves are drawn)."""
    for ax, (direction, measured) in zip(figure.axes, MEASURED_PER_CYCLE.items(), strict=True):
        r = data[direction, "coulomb"]
        sign = -1.0 if direction == "backward" else 1.0
        b = mc.band(f"{direction}_per_cycle_m")
        cycles = (r.time - r.time[0]) / ((r.time[-1] - r.time[0]) / GAIT_CYCLES)
        ax.fill_between(r.time, sign * b.low * 1e3 * cycles, sign * b.high * 1e3 * cycles,
                        color="tab:red", alpha=0.15, lw=0,
                        label=f"coulomb, {band_label(b, sign * 1e3, 'mm/cycle')}")
        ax.plot(r.time, float(measured) * cycles, "k:", lw=1.2,
                label=f"measured {measured} mm/cycle")
        ax.legend(fontsize=7, frameon=False)


def band_free_cantilever(figure, data, mc, preset: str) -> None:
    """Fig. 23's bands: each tip's 5-95 % band as an error bar beside the measured tip."""
    ax = figure.axes[0]
    length_mm = data[0].x[-1] * 1e3
    for k, typ in enumerate(sorted(FREE_CANTILEVER_MEASURED)):
        b = mc.band(f"free_tip_m[{typ}]")
        ax.errorbar([length_mm - 3 - 3 * k], [b.median * 1e3],
                    yerr=[[(b.median - b.low) * 1e3], [(b.high - b.median) * 1e3]],
                    fmt="o", ms=4, color=TYPE_COLOURS[typ], capsize=3,
                    label=f"{typ} '{preset}', {band_label(b, 1e3, 'mm')}")
    ax.legend(fontsize=7, frameon=False, loc="lower left")
