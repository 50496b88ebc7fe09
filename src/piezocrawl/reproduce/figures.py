"""The paper's model figures regenerated: the catalogue, and the shape figures.

:data:`FIGURES` lists every figure of the report: its file name, its caption (the
paper figure it redoes, numbers from :mod:`.paper_numbers`), the function of
:mod:`.figure_data` that computes what it shows, the function that draws it
(here, in :mod:`.figures_beam` or in :mod:`.figures_motion`) and its size.
:func:`render` makes one; the draw functions only draw. This module and
:mod:`piezocrawl.plotting` (whose shape drawing the shape figures here reuse) are
the report's only imports of matplotlib, and they import it inside the functions,
so that importing the package never needs it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from . import figure_data as data
from .figures_beam import (
    draw_derivatives,
    draw_single_actuator,
    draw_single_contact_force,
    draw_three_actuators,
    draw_trial_shapes,
)
from .figures_common import stamp_preset, title
from .figures_motion import (
    band_asymmetry,
    band_free_cantilever,
    band_trajectories,
    draw_asymmetry,
    draw_free_cantilever,
    draw_motion_vs_v3,
    draw_scaling,
    draw_step_table,
    draw_substrate,
    draw_trajectories,
)
from .paper_numbers import FIGURES as PAPER_FIGURES
from .paper_numbers import eq, fig

__all__ = ["FIGURES", "FigureSpec", "render", "use_file_backend", "write_png", "stamp_preset"]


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


# ------------------------------------------------------------------ five actuators
def draw_five_shape(figure, shapes: data.FiveShape, preset: str) -> None:
    """Paper Fig. 12: the five-actuator shape at 300/300/1000/300/300 V, with and without g."""
    from ..plotting import draw_contacts, draw_shape

    ax = figure.subplots()
    without = shapes.without_gravity
    x = without.grid(1001)
    ax.plot(
        x * 1e3,
        without.height(x) * 1e3,
        "--",
        color="0.5",
        label=f"without gravity: contacts at +-{shapes.contact_without_gravity * 1e3:.2f} mm",
    )
    draw_contacts(ax, without, label="contacts without gravity", color="0.5", mfc="white", ms=7)
    # the curve with gravity is drawn in the actuators' colours: its legend entry is a
    # heading above them, not a line of a colour the curve does not have
    ax.plot(
        [],
        [],
        " ",
        label=f"with gravity, one colour per actuator:\ncontacts at "
        f"+-{shapes.contact_with_gravity * 1e3:.2f} mm",
    )
    draw_shape(ax, shapes.with_gravity, lw=3.0)
    draw_contacts(ax, shapes.with_gravity, label="contacts with gravity", ms=5)
    ax.set_xlabel("position along the strip from the centre (mm)")
    ax.set_ylabel("height (mm, exaggerated)")
    title(
        ax,
        f"Five actuators, {shapes.voltages} V ({fig('five_shape')}; paper: +-141.9 and +-148.1 mm)",
        preset,
    )
    ax.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_ylim(-0.5, None)
    figure.tight_layout()


def draw_gait_shapes(figure, steps, preset: str) -> None:
    """The shapes of the four gait steps (paper Fig. 19(a); Fig. 13 compares two of them)."""
    from ..plotting import draw_shape

    axes = figure.subplots(len(steps), 1, sharex=True)
    for k, (ax, (label, volts, equilibrium)) in enumerate(zip(axes, steps, strict=True)):
        draw_shape(ax, equilibrium, label_segments=k == 0)
        ax.text(
            0.01,
            0.9,
            f"{label}: V = {', '.join(f'{v:g}' for v in volts)} V",
            transform=ax.transAxes,
            va="top",
            fontsize=8,
        )
        ax.set_ylabel("height (mm)", fontsize=8)
        ax.set_ylim(-0.3, 5.0)
    axes[-1].set_xlabel("position along the strip from the centre (mm); heights exaggerated")
    figure.suptitle(
        f"Shapes of the four steps of the forward gait ({fig('gait', 'a')}; "
        f"{fig('shapes_vs_experiment')}) [preset '{preset}']",
        fontsize=10,
    )
    handles, labels = axes[0].get_legend_handles_labels()
    figure.legend(
        handles,
        [f"actuator {t}" for t in labels],
        loc="upper center",
        bbox_to_anchor=(0.5, 0.955),
        ncol=len(labels),
        fontsize=8,
        frameon=False,
    )
    figure.tight_layout(rect=(0, 0, 1, 0.94))


# ------------------------------------------------------------------ the catalogue
@dataclass(frozen=True)
class FigureSpec:
    """One figure of the report: where it goes, what it shows and how it is drawn."""

    file_name: str
    caption: str
    data: Callable
    """``(preset, quick) -> data`` (:mod:`.figure_data`, cached)."""
    draw: Callable
    """``(figure, data, preset) -> None``: draws into an empty figure."""
    size: tuple[float, float]
    """Figure size, inches."""
    bands: Callable | None = None
    """``(figure, data, monte_carlo, preset) -> None``: draws the uncertainty bands
    (:mod:`.bands`) over the drawn figure, where it sets a prediction beside a
    measurement; None: the figure has none."""


def render(spec: FigureSpec, preset: str, quick: bool = False, bands=None):
    """The figure ``spec`` for ``preset``, drawn (a matplotlib figure; close it after use),
    with the uncertainty ``bands`` (a :class:`~piezocrawl.uncertainty.MonteCarlo` of
    :func:`.bands.bands`) where the figure has them."""
    import matplotlib.pyplot as plt

    figure = plt.figure(figsize=spec.size)
    data_ = spec.data(preset, quick)
    spec.draw(figure, data_, preset)
    if bands is not None and spec.bands is not None:
        spec.bands(figure, data_, bands, preset)
    return figure


def _caption(key: str, what: str, panel: str = "") -> str:
    f = PAPER_FIGURES[key]
    return f"{what} (paper {f.cite(panel)}: {f.caption})"


S = FigureSpec
FIGURES = [
    S(
        "fig06_trial_shapes.png",
        _caption("trial_shapes", "Trial suspended lengths"),
        data.trial_shapes,
        draw_trial_shapes,
        (6.4, 4.0),
    ),
    S(
        "fig07_derivatives.png",
        _caption("derivatives", "Derivative components"),
        data.trial_shapes,
        draw_derivatives,
        (9.0, 3.8),
    ),
    S(
        "fig08_single_actuator.png",
        _caption("single_actuator", "One clamped actuator: L_SUS and tip height"),
        data.single_actuator,
        draw_single_actuator,
        (6.4, 4.6),
    ),
    S(
        "fig10_three_actuators.png",
        _caption("three_actuators", "Three actuators: L_SUS and centre height"),
        data.three_actuators,
        draw_three_actuators,
        (6.4, 4.6),
    ),
    S(
        "fig12_five_actuator_shape.png",
        _caption("five_shape", "Five-actuator shape"),
        data.five_shape,
        draw_five_shape,
        (10.0, 3.6),
    ),
    S(
        "fig19a_gait_shapes.png",
        _caption("gait", "Shapes of the gait steps", "a"),
        data.gait_shapes,
        draw_gait_shapes,
        (7.0, 6.4),
    ),
    S(
        "fig14_motion_vs_v3.png",
        _caption("motion_vs_v3", "Motion per cycle vs |V3|"),
        data.motion_vs_v3,
        draw_motion_vs_v3,
        (6.4, 4.0),
    ),
    S(
        "fig15_single_contact_force.png",
        _caption("single_contact_force", "Contact force of one clamped actuator"),
        data.single_contact_force,
        draw_single_contact_force,
        (6.4, 7.0),
    ),
    S(
        "fig17_asymmetry.png",
        _caption("asymmetry", "Contact force asymmetry vs V1"),
        data.asymmetry,
        draw_asymmetry,
        (9.0, 6.4),
        band_asymmetry,
    ),
    S(
        "fig19c_step_table.png",
        _caption("gait", "Motion per step", "c"),
        data.step_table,
        draw_step_table,
        (10.4, 2.8),
    ),
    S(
        "fig20_trajectories.png",
        _caption("motion_experiment", "Forward and backward trajectories"),
        data.trajectories,
        draw_trajectories,
        (9.0, 3.6),
        band_trajectories,
    ),
    S(
        "fig23_free_cantilever.png",
        _caption("free_cantilever", "Free cantilevers in air"),
        data.free_cantilevers,
        draw_free_cantilever,
        (6.4, 4.2),
        band_free_cantilever,
    ),
    S(
        "fig25_substrate.png",
        _caption("substrate", "Curvature vs substrate thickness"),
        data.substrate,
        draw_substrate,
        (6.4, 4.0),
    ),
    S(
        "scaling.png",
        f"Motion vs length and thickness scaling (paper Sec. VI-A, {eq('simple_motion')})",
        data.scaling,
        draw_scaling,
        (6.4, 4.2),
    ),
]
