"""The beam figures: one clamped actuator (paper Figs. 6, 7, 8, 15) and three (Fig. 10).

Each ``draw_*(figure, data, preset)`` draws :mod:`.figure_data`'s numbers into an
empty matplotlib figure; nothing here computes a shape or imports matplotlib.
"""

from __future__ import annotations

import numpy as np

from .figures_common import draw_twin_sweep, title
from .paper_numbers import eq, fig

TRIAL_COLOURS = ("C0", "C1", "C2")
"""The first colours of matplotlib's default cycle, one per trial of Fig. 7."""


def draw_trial_shapes(figure, data, preset: str) -> None:
    """Paper Fig. 6: Eq. 1 for trial suspended lengths; the largest with y >= 0 is L_SUS."""
    ax = figure.subplots()
    ls = data.suspended_length
    for lt, x, y in zip(data.trial_lengths, data.x, data.height, strict=True):
        is_lsus = np.isclose(lt, ls)
        ax.plot(
            x * 1e3,
            y * 1e3,
            "k-" if is_lsus else "--",
            lw=2 if is_lsus else 1.2,
            label=f"trial L = {lt * 1e3:.1f} mm"
            + (" = L_SUS (Eq. 2)" if is_lsus else " (y < 0)" if lt > ls else ""),
        )
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("distance from the trial lift-off point (mm)")
    ax.set_ylabel("height y (mm)")
    title(
        ax,
        f"Trial suspended lengths, {data.volts:.1f} V ({fig('trial_shapes')}, "
        f"{eq('single_shape')})",
        preset,
    )
    ax.legend(fontsize=7, frameon=False)
    ax.grid(alpha=0.3)
    figure.tight_layout()


def draw_derivatives(figure, data, preset: str) -> None:
    """Paper Fig. 7: y'' and y' of Eq. 1 split into piezo, gravity and their sum."""
    axes = figure.subplots(1, 2)
    k, ls = data.curvature, data.suspended_length
    for d, c in zip(data.derivatives, TRIAL_COLOURS, strict=True):
        lt = d.x[-1]
        tag = f"L = {lt * 1e3:.0f} mm" + (" (L_SUS)" if np.isclose(lt, ls) else "")
        axes[0].plot(d.x * 1e3, d.curvature_gravity, ":", color=c)
        axes[0].plot(d.x * 1e3, d.curvature, "-", color=c, label=f"sum, {tag}")
        axes[1].plot(d.x * 1e3, d.slope_gravity, ":", color=c)
        axes[1].plot(d.x * 1e3, d.slope, "-", color=c, label=f"sum, {tag}")
    x = np.linspace(0, data.trial_lengths.max(), 300)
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
    figure.suptitle(
        f"Derivative components for trial lengths, {data.volts:.1f} V ({fig('derivatives')}"
        f"): y''(0) = 0 at L_SUS [preset '{preset}']",
        fontsize=9,
    )
    figure.tight_layout()


def draw_single_actuator(figure, data, preset: str) -> None:
    """Paper Fig. 8: L_SUS and tip height vs voltage, 1x and 4x mass, one clamped actuator."""
    heading = f"One clamped actuator ({fig('single_actuator')})"
    draw_twin_sweep(figure, data, preset, "voltage on the actuator (V, P2)", "tip height", heading)


def draw_three_actuators(figure, data, preset: str) -> None:
    """Paper Fig. 10: L_SUS and centre height vs V3 (exp.), V2 = V4 = 0.3 V3, 1x and 4x."""
    xlabel = "experimental V3 on the P1 actuator (V); V2 = V4 = 0.3 V3"
    heading = f"Three actuators, edges flat ({fig('three_actuators')})"
    draw_twin_sweep(figure, data, preset, xlabel, "centre height", heading)


POINT_FORCE_COLOUR = "#d62728"


def draw_single_contact_force(figure, data, preset: str) -> None:
    """Paper Fig. 15: ground force on one clamped actuator and y_no_ground / y_ground.

    The voltage is the one that lifts half the actuator in this robot (Eq. 2): a fixed
    voltage can lift the whole actuator of a stronger preset, and then there is no
    ground force to show.
    """
    eq_, s = data.equilibrium, data.distance
    half = s[-1] / 2  # the clamp is at x = -L/2
    axes = figure.subplots(4, 1, sharex=True)
    top = max(data.density.max(), data.weight_per_length)
    axes[0].fill_between(s * 1e3, data.density, color="#9ecae1", label="q g on the flat part")
    for xp, f in eq_.point_forces():
        axes[0].annotate(
            "",
            xy=((xp + half) * 1e3, 0),
            xytext=((xp + half) * 1e3, top * 2),
            arrowprops=dict(arrowstyle="<-", color=POINT_FORCE_COLOUR, lw=2),
        )
        # the label sits clear of the arrow head
        axes[0].text(
            (xp + half) * 1e3,
            top * 2.3,
            f"point force {f * 1e3:.2f} mN "
            f"(q g L_SUS = {data.weight_per_length * eq_.suspended_length * 1e3:.2f} mN)",
            color=POINT_FORCE_COLOUR,
            fontsize=8,
            ha="center",
        )
    axes[0].set_ylim(0, top * 2.8)
    axes[0].set_ylabel("ground force\n(N/m; arrow: point force)")
    axes[0].set_title(
        f"(a) ground force at {data.volts:.1f} V (lifts L/2, {eq('single_lsus')}; "
        "clamp reaction not shown)",
        fontsize=9,
    )
    axes[1].plot(s * 1e3, data.height * 1e3, "k")
    axes[1].set_title("(b) y_sum: piezo + gravity + ground (exact solver)", fontsize=9)
    axes[2].plot(s * 1e3, data.without_ground * 1e3, "tab:blue")
    axes[2].set_title(
        f"(c) y_no_ground: the cantilever without the ground ({eq('no_ground')})", fontsize=9
    )
    axes[3].plot(s * 1e3, data.from_ground * 1e3, "tab:red")
    axes[3].set_title("(d) y_ground = y_sum - y_no_ground", fontsize=9)
    for ax in axes[1:]:
        ax.set_ylabel("height (mm)")
        ax.axhline(0, color="0.6", lw=0.6)
    axes[-1].set_xlabel("distance from the clamp (mm)")
    figure.suptitle(
        f"One clamped actuator: contact force and its decomposition "
        f"({fig('single_contact_force')}) [preset '{preset}']",
        fontsize=10,
    )
    figure.tight_layout()
