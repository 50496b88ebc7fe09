"""The paper's model figures regenerated, each from the cached scenarios.

Every figure function takes ``(preset, quick)`` and returns a matplotlib figure;
:data:`FIGURES` lists them with their file names and the paper figure they
redo (numbers from :mod:`.paper_numbers`). matplotlib is imported inside the
functions so that importing the package never needs it.
"""

from __future__ import annotations

import numpy as np

from .. import closed_forms as cf
from ..laminate import Laminate, substrate_sweep
from . import scenarios as sc
from .paper_numbers import FIGURES as PAPER_FIGURES
from .paper_numbers import GAIT_STEP_TABLE, eq, fig

SMALL_SLOPE_LIMIT = 0.3
"""Largest slope (rad, ~17 deg) up to which the report trusts the small-slope beam
model: there the slope-squared contraction integral is off by ~theta^2/4 ~ 2 %."""


def _sweep(n_full: int, quick: bool) -> int:
    return max(6, n_full // 4) if quick else n_full


def _with(grid: np.ndarray, *values: float) -> np.ndarray:
    """The grid plus the claims' own points, so the figure shows the claimed numbers."""
    return np.union1d(grid, np.asarray(values, dtype=float))


def _mm(value_m: float, decimals: int = 3) -> str:
    """Metres as mm with ``decimals`` decimals; round-off below them prints as 0, not -0.000."""
    text = f"{value_m * 1e3:.{decimals}f}"
    return text.lstrip("-") if float(text) == 0.0 else text


def _title(ax, text: str, preset: str) -> None:
    ax.set_title(f"{text} [preset '{preset}']", fontsize=9)


def stamp_preset(figure, preset: str) -> None:
    """Every PNG names its preset (a corner note, besides the title)."""
    figure.text(
        0.995,
        0.003,
        f"piezocrawl, preset '{preset}'",
        ha="right",
        va="bottom",
        fontsize=7,
        color="0.4",
    )


def use_file_backend() -> None:
    """Draw without a display (the report writes PNG files only)."""
    import matplotlib

    matplotlib.use("Agg")


def write_png(figure, path, preset: str) -> None:
    """Stamp the preset on ``figure``, write it to ``path`` as PNG and close it."""
    import matplotlib.pyplot as plt

    stamp_preset(figure, preset)
    figure.savefig(path, dpi=130)
    plt.close(figure)


def _twin_legend(ax, ax2) -> None:
    """One legend for a plot with two y axes, below the axes (inside it sits on curves)."""
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(
        h1 + h2,
        l1 + l2,
        fontsize=8,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.16),
        ncol=2,
        frameon=False,
    )


def _exact_markers(ax, ax2, volts, equilibria, height) -> None:
    """Exact-solver markers over the closed-form curves: L_SUS (left axis) and a height."""
    ax.plot(
        volts,
        [e.suspended_length * 1e3 for e in equilibria],
        "o",
        mfc="none",
        color="tab:blue",
        ms=5,
    )
    ax2.plot(volts, [height(e) * 1e3 for e in equilibria], "s", mfc="none", color="tab:red", ms=5)


# ------------------------------------------------------------------ single actuator
def _trial_lengths(preset: str) -> tuple[float, float, np.ndarray]:
    """A voltage that lifts 60 % of an actuator, its L_SUS, and trial lengths around it."""
    p = sc.params(preset)
    volts = sc.single_lift_voltage(preset, 0.6)
    ls = cf.clamped_suspended_length(p.gamma * volts, p.w)
    return volts, ls, ls * np.array([0.6, 0.8, 1.0, 1.15, 1.3])


def fig_trial_shapes(preset: str, quick: bool):
    """Paper Fig. 6: Eq. 1 for trial suspended lengths; the largest with y >= 0 is L_SUS."""
    import matplotlib.pyplot as plt

    p = sc.params(preset)
    volts, ls, trials = _trial_lengths(preset)
    k = p.gamma * volts
    fig_, ax = plt.subplots(figsize=(6.4, 4.0))
    for lt in trials:
        x = np.linspace(0, lt, 300)
        y = cf.clamped_trial_shape(x, k, p.w, lt)
        style = "k-" if np.isclose(lt, ls) else "--"
        ax.plot(
            x * 1e3,
            y * 1e3,
            style,
            lw=2 if np.isclose(lt, ls) else 1.2,
            label=f"trial L = {lt * 1e3:.1f} mm"
            + (" = L_SUS (Eq. 2)" if np.isclose(lt, ls) else " (y < 0)" if lt > ls else ""),
        )
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("distance from the trial lift-off point (mm)")
    ax.set_ylabel("height y (mm)")
    _title(
        ax,
        f"Trial suspended lengths, {volts:.1f} V ({fig('trial_shapes')}, {eq('single_shape')})",
        preset,
    )
    ax.legend(fontsize=7, frameon=False)
    ax.grid(alpha=0.3)
    fig_.tight_layout()
    return fig_


def fig_derivatives(preset: str, quick: bool):
    """Paper Fig. 7: y'' and y' of Eq. 1 split into piezo, gravity and their sum."""
    import matplotlib.pyplot as plt

    p = sc.params(preset)
    volts, ls, trials = _trial_lengths(preset)
    k = p.gamma * volts
    fig_, axes = plt.subplots(1, 2, figsize=(9.0, 3.8))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for lt, c in zip(trials[[1, 2, 4]], colours, strict=False):
        x = np.linspace(0, lt, 300)
        d = cf.clamped_trial_derivatives(x, k, p.w, lt)
        tag = f"L = {lt * 1e3:.0f} mm" + (" (L_SUS)" if np.isclose(lt, ls) else "")
        axes[0].plot(x * 1e3, d.curvature_gravity, ":", color=c)
        axes[0].plot(x * 1e3, d.curvature, "-", color=c, label=f"sum, {tag}")
        axes[1].plot(x * 1e3, d.slope_gravity, ":", color=c)
        axes[1].plot(x * 1e3, d.slope, "-", color=c, label=f"sum, {tag}")
    x = np.linspace(0, trials.max(), 300)
    axes[0].plot(x * 1e3, np.full_like(x, k), "k--", label="piezo (constant)")
    axes[1].plot(x * 1e3, k * x, "k--", label="piezo")
    axes[0].plot([], [], "k:", label="gravity")
    axes[1].plot([], [], "k:", label="gravity")
    axes[0].set_ylabel("second derivative y'' (1/m)")
    axes[1].set_ylabel("first derivative y'")
    for ax in axes:
        ax.axhline(0, color="0.5", lw=0.8)
        ax.set_xlabel("distance from the trial lift-off point (mm)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, frameon=False)
    fig_.suptitle(
        f"Derivative components for trial lengths, {volts:.1f} V ({fig('derivatives')}"
        f"): y''(0) = 0 at L_SUS [preset '{preset}']",
        fontsize=9,
    )
    fig_.tight_layout()
    return fig_


def fig_single_actuator(preset: str, quick: bool):
    """Paper Fig. 8: L_SUS and tip height vs voltage, 1x and 4x mass, one clamped actuator."""
    import matplotlib.pyplot as plt

    volts = np.linspace(0, 360, _sweep(37, quick))
    fig_, ax = plt.subplots(figsize=(6.4, 4.6))
    ax2 = ax.twinx()
    for factor, ls in ((1.0, "-"), (4.0, "--")):
        p = sc.params(preset, factor)
        L = p.actuator_length
        ax.plot(
            volts,
            [cf.clamped_suspended_length(p.gamma * v, p.w, L) * 1e3 for v in volts],
            ls,
            color="tab:blue",
            label=f"L_SUS, {factor:g}x mass",
        )
        ax2.plot(
            volts,
            [cf.clamped_tip_height(p.gamma * v, p.w, L) * 1e3 for v in volts],
            ls,
            color="tab:red",
            label=f"tip height, {factor:g}x mass",
        )
        vv = _with(volts[1::3], 300.0)
        ex = [sc.clamped_single(preset, float(v), factor) for v in vv]
        _exact_markers(ax, ax2, vv, ex, lambda e: e.end_clearance[1])
    ax.set_xlabel("voltage on the actuator (V, P2)")
    ax.set_ylabel("suspended length L_SUS (mm)", color="tab:blue")
    ax2.set_ylabel("tip height (mm)", color="tab:red")
    _title(
        ax,
        f"One clamped actuator ({fig('single_actuator')}): lines closed form, markers exact",
        preset,
    )
    _twin_legend(ax, ax2)
    fig_.tight_layout()
    return fig_


def fig_three_actuators(preset: str, quick: bool):
    """Paper Fig. 10: L_SUS and centre height vs V3 (exp.), V2 = V4 = 0.3 V3, 1x and 4x."""
    import matplotlib.pyplot as plt

    v3 = np.linspace(0, 1000, _sweep(41, quick))
    fig_, ax = plt.subplots(figsize=(6.4, 4.6))
    ax2 = ax.twinx()
    for factor, ls in ((1.0, "-"), (4.0, "--")):
        p = sc.params(preset, factor)
        L = p.actuator_length
        vm = np.array([sc.model_voltages(preset, (0, 0.3 * v, v, 0.3 * v, 0)) for v in v3])
        ks = p.gamma * (np.abs(vm[:, 2]) + np.abs(vm[:, 3]))
        lsus = np.array([cf.hump_suspended_length(k, p.w, L) for k in ks])
        h0 = np.array([cf.hump_centre_height(k, p.w, L) for k in ks])
        # no hump below the threshold (erratum 4): nothing to draw there
        valid = (h0 >= 0) & (ks > 0)
        ax.plot(
            v3,
            np.where(valid, lsus, np.nan) * 1e3,
            ls,
            color="tab:blue",
            label=f"L_SUS, {factor:g}x mass",
        )
        ax2.plot(
            v3,
            np.where(valid, h0, np.nan) * 1e3,
            ls,
            color="tab:red",
            label=f"centre height, {factor:g}x mass",
        )
        vv = _with(v3[2::4], 1000.0)
        ex = [sc.clamped_three(preset, float(v), factor) for v in vv]
        _exact_markers(ax, ax2, vv, ex, lambda e: float(e.height(0.0)))
    ax.set_xlabel("experimental V3 on the P1 actuator (V); V2 = V4 = 0.3 V3")
    ax.set_ylabel("suspended length L_SUS (mm)", color="tab:blue")
    ax2.set_ylabel("centre height (mm)", color="tab:red")
    _title(
        ax,
        f"Three actuators, edges flat ({fig('three_actuators')}): lines closed form, markers exact",
        preset,
    )
    _twin_legend(ax, ax2)
    fig_.tight_layout()
    return fig_


def fig_single_contact_force(preset: str, quick: bool):
    """Paper Fig. 15: ground force on one clamped actuator and y_no_ground / y_ground.

    The voltage is the one that lifts half the actuator in this robot (Eq. 2): a fixed
    voltage can lift the whole actuator of a stronger preset, and then there is no
    ground force to show.
    """
    import matplotlib.pyplot as plt

    p = sc.params(preset)
    L = p.actuator_length
    volts = sc.single_lift_voltage(preset, 0.5)
    k = p.gamma * volts
    eq_ = sc.clamped_single(preset, volts)
    s = np.linspace(0, L, 401)
    x = s - L / 2
    fig_, axes = plt.subplots(4, 1, figsize=(6.4, 7.0), sharex=True)
    dens = eq_.force_density(x)
    top = max(dens.max(), p.weight_per_length)
    axes[0].fill_between(s * 1e3, dens, color="#9ecae1", label="q g on the flat part")
    for xp, f in eq_.point_forces():
        axes[0].annotate(
            "",
            xy=((xp + L / 2) * 1e3, 0),
            xytext=((xp + L / 2) * 1e3, top * 2),
            arrowprops=dict(arrowstyle="<-", color="#d62728", lw=2),
        )
        # the label sits clear of the arrow head
        axes[0].text(
            (xp + L / 2) * 1e3,
            top * 2.3,
            f"point force {f * 1e3:.2f} mN "
            f"(q g L_SUS = {p.weight_per_length * eq_.suspended_length * 1e3:.2f} mN)",
            color="#d62728",
            fontsize=8,
            ha="center",
        )
    axes[0].set_ylim(0, top * 2.8)
    axes[0].set_ylabel("ground force\n(N/m; arrow: point force)")
    axes[0].set_title(
        f"(a) ground force at {volts:.1f} V (lifts L/2, {eq('single_lsus')}; "
        "clamp reaction not shown)",
        fontsize=9,
    )
    axes[1].plot(s * 1e3, eq_.height(x) * 1e3, "k")
    axes[1].set_title("(b) y_sum: piezo + gravity + ground (exact solver)", fontsize=9)
    axes[2].plot(s * 1e3, cf.clamped_shape_without_ground(s, k, p.w, L) * 1e3, "tab:blue")
    axes[2].set_title(
        f"(c) y_no_ground: the cantilever without the ground ({eq('no_ground')})", fontsize=9
    )
    axes[3].plot(s * 1e3, cf.clamped_shape_from_ground(s, k, p.w, L) * 1e3, "tab:red")
    axes[3].set_title("(d) y_ground = y_sum - y_no_ground", fontsize=9)
    for ax in axes[1:]:
        ax.set_ylabel("height (mm)")
        ax.axhline(0, color="0.6", lw=0.6)
    axes[-1].set_xlabel("distance from the clamp (mm)")
    fig_.suptitle(
        f"One clamped actuator: contact force and its decomposition "
        f"({fig('single_contact_force')}) [preset '{preset}']",
        fontsize=10,
    )
    fig_.tight_layout()
    return fig_


# ------------------------------------------------------------------ five actuators
def fig_five_shape(preset: str, quick: bool):
    """Paper Fig. 12: the five-actuator shape at 300/300/1000/300/300 V, with and without g."""
    import matplotlib.pyplot as plt

    from ..plotting import draw_contacts, draw_shape

    fig_, ax = plt.subplots(figsize=(10.0, 3.6))
    without = sc.equilibrium(preset, sc.on_voltages(preset), g=0.0)
    x = without.grid(1001)
    ax.plot(
        x * 1e3,
        without.height(x) * 1e3,
        "--",
        color="0.5",
        label=f"without gravity: contacts at +-{sc.contact_point(preset, g=0.0) * 1e3:.2f} mm",
    )
    draw_contacts(ax, without, label="contacts without gravity", color="0.5", mfc="white", ms=7)
    # the curve with gravity is drawn in the actuators' colours: its legend entry is a
    # heading above them, not a line of a colour the curve does not have
    ax.plot(
        [],
        [],
        " ",
        label=f"with gravity, one colour per actuator:\ncontacts at "
        f"+-{sc.contact_point(preset) * 1e3:.2f} mm",
    )
    with_g = sc.equilibrium(preset, sc.on_voltages(preset))
    draw_shape(ax, with_g, lw=3.0)
    draw_contacts(ax, with_g, label="contacts with gravity", ms=5)
    ax.set_xlabel("position along the strip from the centre (mm)")
    ax.set_ylabel("height (mm, exaggerated)")
    _title(
        ax,
        f"Five actuators, 300/300/1000/300/300 V ({fig('five_shape')}; paper: +-141.9 "
        "and +-148.1 mm)",
        preset,
    )
    ax.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_ylim(-0.5, None)
    fig_.tight_layout()
    return fig_


def fig_gait_shapes(preset: str, quick: bool):
    """The shapes of the four gait steps (paper Fig. 19(a); Fig. 13 compares two of them)."""
    import matplotlib.pyplot as plt

    from ..gait import paper_gait
    from ..plotting import draw_shape

    g = paper_gait(sc.robot(preset))
    fig_, axes = plt.subplots(4, 1, figsize=(7.0, 6.4), sharex=True)
    for k, (ax, state, label) in enumerate(zip(axes, g.states, g.labels, strict=True)):
        draw_shape(
            ax, sc.equilibrium(preset, tuple(float(v) for v in state)), label_segments=k == 0
        )
        ax.text(
            0.01,
            0.9,
            f"{label}: V = {', '.join(f'{v:g}' for v in state)} V",
            transform=ax.transAxes,
            va="top",
            fontsize=8,
        )
        ax.set_ylabel("height (mm)", fontsize=8)
        ax.set_ylim(-0.3, 5.0)
    axes[-1].set_xlabel("position along the strip from the centre (mm); heights exaggerated")
    fig_.suptitle(
        f"Shapes of the four steps of the forward gait ({fig('gait', 'a')}; "
        f"{fig('shapes_vs_experiment')}) [preset '{preset}']",
        fontsize=10,
    )
    handles, labels = axes[0].get_legend_handles_labels()
    fig_.legend(
        handles,
        [f"actuator {t}" for t in labels],
        loc="upper center",
        bbox_to_anchor=(0.5, 0.955),
        ncol=len(labels),
        fontsize=8,
        frameon=False,
    )
    fig_.tight_layout(rect=(0, 0, 1, 0.94))
    return fig_


def fig_motion_vs_v3(preset: str, quick: bool):
    """Paper Fig. 14: motion per cycle vs |V3| (model), V2 = V4 = 0.5|V3|, g / 4x / no g."""
    import matplotlib.pyplot as plt

    v3 = np.linspace(0, 600, _sweep(31, quick))
    fig_, ax = plt.subplots(figsize=(6.4, 4.0))
    for label, kw, colour in (
        ("with gravity", {}, "tab:blue"),
        ("4x mass", {"mass_factor": 4.0}, "tab:purple"),
        ("no gravity", {"gravity": False}, "tab:green"),
    ):
        ax.plot(
            v3,
            [sc.contraction_closed_form(preset, float(v), **kw) * 1e3 for v in v3],
            "-",
            color=colour,
            label=f"{label}, closed form",
        )
        vv = _with(v3[::3], 600.0)
        ax.plot(
            vv,
            [sc.contraction_exact(preset, float(v), **kw) * 1e3 for v in vv],
            "o",
            mfc="none",
            color=colour,
            label=f"{label}, exact (5 actuators)",
        )
    ax.axhspan(1.1, 1.3, color="0.85", zorder=0, label="paper: 1.1-1.3 mm")
    ax.set_xlabel("|V3| (model volts); V2 = V4 = 0.5 |V3|, V1 = V5 = 0")
    ax.set_ylabel("motion per cycle L_x,contract (mm)")
    _title(ax, f"Lateral motion per cycle ({fig('motion_vs_v3')}, {eq('contraction_3L')})", preset)
    ax.legend(fontsize=7, frameon=False)
    ax.grid(alpha=0.3)
    fig_.tight_layout()
    return fig_


def fig_asymmetry(preset: str, quick: bool):
    """Paper Fig. 17: F_Asymm and F_Asymm/F_gR vs V1, both voltage sets, 0 and 5 g."""
    import matplotlib.pyplot as plt

    v1 = _with(np.linspace(0, 360, _sweep(25, quick)), 300.0)
    fig_, axes = plt.subplots(2, 2, figsize=(9.0, 6.4), sharex=True, sharey="row")
    for col, m in enumerate((0.0, sc.END_MASS)):
        for v_set, colour in (("i", "tab:blue"), ("ii", "tab:orange")):
            states = [sc.asymmetry(preset, v_set, float(v), m) for v in v1]
            rows = (
                ("formula_force", "exact_force_left", 1e3),
                ("formula_ratio_paper", "exact_ratio_left", 100.0),
            )
            for ax, (formula, exact, scale) in zip(axes[:, col], rows, strict=True):
                ax.plot(
                    v1,
                    [getattr(a, formula) * scale for a in states],
                    "-",
                    color=colour,
                    label=f"set ({v_set}) seesaw formula",
                )
                ax.plot(
                    v1,
                    [getattr(a, exact) * scale for a in states],
                    "o",
                    mfc="none",
                    color=colour,
                    label=f"set ({v_set}) exact solver",
                )
        axes[0, col].set_title(
            f"({'ab'[col]}) " + ("no end masses" if m == 0 else "5 g at each end"), fontsize=9
        )
        axes[1, col].set_xlabel("V1 (V)")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("F_Asymm, left - right (mN)")
    axes[1, 0].set_ylabel("F_Asymm / F_g,R (%)")
    axes[0, 1].legend(fontsize=7, frameon=False)
    fig_.suptitle(
        f"Contact force asymmetry vs V1 ({fig('asymmetry')}, {eq('asymmetry_ratio')}, "
        f"{eq('asymmetry_end_masses')}): set (i) 300/1000/300 V, set (ii) 50/120/50 V,"
        f" V5 = 0 [preset '{preset}']",
        fontsize=9,
    )
    fig_.tight_layout()
    return fig_


# ------------------------------------------------------------------ gait
def fig_step_table(preset: str, quick: bool):
    """Paper Fig. 19(c) as a figure: motion of the tips, feet and centre in each step.

    The tips are the strip's ends (often in the air); the feet are the outermost ground
    contact on each side, followed as a material point; "holds" is the side whose foot
    does not slide."""
    import matplotlib.pyplot as plt

    fig_, ax = plt.subplots(figsize=(10.4, 2.8))
    ax.axis("off")
    paper = {step: (model, measured) for step, model, measured in GAIT_STEP_TABLE}
    rows = []
    for mode in ("ideal", "coulomb"):
        for k, s in enumerate(sc.gait_run(preset, "forward", mode).steps, start=1):
            model, measured = paper[k]
            rows.append(
                [mode, s.label]
                + [_mm(v) for v in (s.left_tip, s.left_foot, s.centre, s.right_foot, s.right_tip)]
                + [s.anchor, " / ".join(model), " / ".join(measured)]
            )
    table = ax.table(
        cellText=rows,
        colLabels=[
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
        ],
        cellLoc="center",
        bbox=(0.0, 0.0, 1.0, 1.0),
    )
    table.auto_set_font_size(False)
    table.set_fontsize(7)
    _title(
        ax,
        f"Motion in each step of the forward gait ({fig('gait', 'c')}): ours beside the "
        "paper's model and experiment (left end / centre / right end, +-0.2 mm)",
        preset,
    )
    fig_.tight_layout()
    return fig_


def fig_trajectories(preset: str, quick: bool):
    """Paper Fig. 20: left-end position over the cycles, forward and backward."""
    import matplotlib.pyplot as plt

    fig_, axes = plt.subplots(1, 2, figsize=(9.0, 3.6), sharey=True)
    for ax, direction, measured in zip(
        axes, ("forward", "backward"), ("0.78", "-0.66"), strict=True
    ):
        for mode, colour in (("ideal", "tab:blue"), ("coulomb", "tab:red")):
            r = sc.gait_run(preset, direction, mode)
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
    fig_.suptitle(
        f"Inchworm trajectories ({fig('motion_experiment')}) [preset '{preset}']", fontsize=10
    )
    fig_.tight_layout()
    return fig_


# ------------------------------------------------------------------ appendix
def fig_free_cantilever(preset: str, quick: bool):
    """Paper Fig. 23: P1 (1000 V) and P2 (300 V) cantilevers in air, both presets vs
    the measured tip heights (~2 cm down, ~1 cm up)."""
    import matplotlib.pyplot as plt

    fig_, ax = plt.subplots(figsize=(6.4, 4.2))
    for name, ls in ((preset, "-"), *((p, "--") for p in ("paper", "datasheet") if p != preset)):
        p = sc.params(name)
        x = np.linspace(0, p.actuator_length, 200)
        for typ, volts, colour in (("P1", 1000.0, "tab:purple"), ("P2", 300.0, "tab:green")):
            curl = 1.0 if sc.robot(name).actuator_types[typ].curl == "up" else -1.0
            k = curl * sc.type_curvature_per_volt(name, typ) * volts
            ax.plot(
                x * 1e3,
                cf.free_cantilever_shape(x, k, p.w, p.actuator_length) * 1e3,
                ls,
                color=colour,
                label=f"{typ} {volts:g} V, preset '{name}' "
                f"(tip {sc.free_tip_height(name, typ, volts) * 1e3:.1f} mm)",
            )
    ax.plot([100], [-20], "v", color="tab:purple", ms=9, label="measured P1: ~2 cm down")
    ax.plot([100], [10], "^", color="tab:green", ms=9, label="measured P2: ~1 cm up")
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("distance from the clamp (mm)")
    ax.set_ylabel("height (mm)")
    others = [p for p in ("paper", "datasheet") if p != preset]
    ax.set_title(
        f"Free cantilevers in air ({fig('free_cantilever')}, {eq('no_ground')}): "
        f"preset '{preset}' solid, " + ", ".join(f"'{p}' dashed" for p in others),
        fontsize=9,
    )
    ax.legend(fontsize=7, frameon=False, loc="lower left")
    ax.grid(alpha=0.3)
    fig_.tight_layout()
    return fig_


def fig_substrate(preset: str, quick: bool):
    """Paper Fig. 25: curvature per volt vs substrate thickness."""
    import matplotlib.pyplot as plt

    r = sc.robot(preset)
    lam = sc.actuator_laminate(preset)
    alpha = r.actuator_types[r.reference_type].free_strain_per_volt
    h = np.linspace(5e-6, 200e-6, 196)
    sweep = substrate_sweep(lam, alpha, h)
    no_epoxy = substrate_sweep(Laminate(layers=[lam.layers[0], lam.layers[2]]), alpha, h)
    fig_, ax = plt.subplots(figsize=(6.4, 4.0))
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
    ax.axvline(65, color="k", lw=0.8)
    ax.text(66, ax.get_ylim()[0] + 0.05 * np.ptp(ax.get_ylim()), "paper: 65 \u00b5m", fontsize=8)
    ax.set_xlabel("substrate thickness (\u00b5m)")
    ax.set_ylabel("curvature per volt (m$^{-1}$ kV$^{-1}$)")
    _title(ax, f"Curvature vs substrate thickness ({fig('substrate')}; erratum 2)", preset)
    ax.legend(fontsize=8, frameon=False)
    fig_.tight_layout()
    return fig_


def scaling_validity(preset: str, length_scale, thickness_scale):
    """Largest hump slope after scaling (it goes as S_L/S_t) and whether it is small."""
    slope = sc.on_hump_max_slope(preset) * np.asarray(length_scale) / np.asarray(thickness_scale)
    return slope, slope <= SMALL_SLOPE_LIMIT


def fig_scaling(preset: str, quick: bool):
    """Sec. VI-A: motion per cycle vs length and thickness scaling, L_x ~ S_L^3/S_t^2
    (Eq. 37), solid only where the scaled hump's slope stays small."""
    import matplotlib.pyplot as plt

    s_l = np.logspace(-1.5, 0.5, 81)
    fig_, ax = plt.subplots(figsize=(6.4, 4.2))
    base = sc.on_contraction_closed_form(preset)
    lowest = np.inf
    for s_t, c in zip(
        (0.03, 0.1, 0.3, 1.0), ("tab:blue", "tab:orange", "tab:green", "tab:red"), strict=True
    ):
        motion = np.array([cf.scaled_motion(base, a, s_t) for a in s_l]) * 1e3
        lowest = min(lowest, float(motion.min()))
        _, ok = scaling_validity(preset, s_l, s_t)
        ax.loglog(s_l, np.where(ok, motion, np.nan), "-", color=c, label=f"S_t = {s_t:g}")
        ax.loglog(s_l, np.where(~ok, motion, np.nan), ":", color=c, lw=1)
        if (~ok).any() and ok.any():
            i = np.argmin(ok)
            ax.plot(s_l[i], motion[i], "x", color=c, ms=7)
    unchanged = np.array([cf.scaled_motion(base, a, a**1.5) for a in s_l]) * 1e3
    _, ok = scaling_validity(preset, s_l, s_l**1.5)
    ax.loglog(s_l, np.where(ok, unchanged, np.nan), "k--", label="S_t = S_L^1.5 (motion unchanged)")
    ax.loglog(s_l, np.where(~ok, unchanged, np.nan), "k:", lw=1)
    ax.plot([], [], "k:", lw=1, label=f"slope > {SMALL_SLOPE_LIMIT} rad: small-slope model fails")
    ax.plot([], [], "kx", ms=7, ls="none", label=f"where the slope reaches {SMALL_SLOPE_LIMIT} rad")
    # every curve starts inside the axes (S_t = 1 reaches 5e-6 mm at the smallest S_L)
    ax.set_ylim(10.0 ** np.floor(np.log10(lowest)), 1e3)
    ax.set_xlabel("length scale S_L")
    ax.set_ylabel("motion per cycle (mm)")
    _title(
        ax,
        f"Scaling, L_x ~ S_L^3 / S_t^2 (Sec. VI-A, {eq('simple_motion')})\nunscaled "
        f"(S_L = S_t = 1): {base * 1e3:.3f} mm per cycle",
        preset,
    )
    ax.legend(fontsize=7, frameon=False)
    ax.grid(alpha=0.3, which="both")
    fig_.tight_layout()
    return fig_


def _caption(key: str, what: str, panel: str = "") -> str:
    f = PAPER_FIGURES[key]
    return f"{what} (paper {f.cite(panel)}: {f.caption})"


FIGURES = [
    (
        "fig06_trial_shapes.png",
        _caption("trial_shapes", "Trial suspended lengths"),
        fig_trial_shapes,
    ),
    ("fig07_derivatives.png", _caption("derivatives", "Derivative components"), fig_derivatives),
    (
        "fig08_single_actuator.png",
        _caption("single_actuator", "One clamped actuator: L_SUS and tip height"),
        fig_single_actuator,
    ),
    (
        "fig10_three_actuators.png",
        _caption("three_actuators", "Three actuators: L_SUS and centre height"),
        fig_three_actuators,
    ),
    (
        "fig12_five_actuator_shape.png",
        _caption("five_shape", "Five-actuator shape"),
        fig_five_shape,
    ),
    ("fig19a_gait_shapes.png", _caption("gait", "Shapes of the gait steps", "a"), fig_gait_shapes),
    (
        "fig14_motion_vs_v3.png",
        _caption("motion_vs_v3", "Motion per cycle vs |V3|"),
        fig_motion_vs_v3,
    ),
    (
        "fig15_single_contact_force.png",
        _caption("single_contact_force", "Contact force of one clamped actuator"),
        fig_single_contact_force,
    ),
    ("fig17_asymmetry.png", _caption("asymmetry", "Contact force asymmetry vs V1"), fig_asymmetry),
    ("fig19c_step_table.png", _caption("gait", "Motion per step", "c"), fig_step_table),
    (
        "fig20_trajectories.png",
        _caption("motion_experiment", "Forward and backward trajectories"),
        fig_trajectories,
    ),
    (
        "fig23_free_cantilever.png",
        _caption("free_cantilever", "Free cantilevers in air"),
        fig_free_cantilever,
    ),
    (
        "fig25_substrate.png",
        _caption("substrate", "Curvature vs substrate thickness"),
        fig_substrate,
    ),
    (
        "scaling.png",
        f"Motion vs length and thickness scaling (paper Sec. VI-A, {eq('simple_motion')})",
        fig_scaling,
    ),
]
