"""The figures of the hypotheses section (issue #11 item 5): they draw only.

Each draws from the section's data (:func:`.evidence.section`, what report.json holds
under ``hypotheses``): one column for the idealisations without a parameter
(categorical: rigid flat ground, force rig), one per idealisation with a parameter
(its range on the x axis), one colour per preset, the measured value as a shaded band
and the paper's model numbers as a dashed line. Nothing here solves or imports the
solver nor matplotlib: :func:`figure_spec` hands each to :mod:`.figures`, which makes
and writes the figure.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .figures import FigureSpec

PRESET_COLOURS = ("tab:blue", "tab:red", "tab:green", "tab:purple")
BAND_COLOUR = "tab:olive"

QUANTITIES = (
    ("asymmetry", "asymmetry, no masses (%)", 100.0),
    ("asymmetry_5g", "asymmetry, 5 g at each end (%)", 100.0),
    ("forward", "forward motion (mm/cycle)", 1e3),
    ("backward", "backward motion (mm/cycle)", 1e3),
)
"""(measurement key, axis label, factor from SI to the axis' unit)."""


def _columns(section: dict) -> list[dict | None]:
    """None for the categorical column (if any idealisation has no parameter), then
    each idealisation with a parameter."""
    fixed = [i for i in section["idealisations"] if not i["parameter"]]
    return ([None] if fixed else []) + [i for i in section["idealisations"] if i["parameter"]]


def _rows_of(section: dict, preset: str, key: str) -> list[dict]:
    return [r for r in section["rows"] if r["preset"] == preset and r["idealisation"] == key]


def _plot_column(ax, section: dict, column, pick: Callable, factor: float) -> None:
    """One panel: every preset's prediction ``pick(row)`` (SI; None skipped)."""
    fixed = [i for i in section["idealisations"] if not i["parameter"]]
    for k, preset in enumerate(section["presets"]):
        colour = PRESET_COLOURS[k % len(PRESET_COLOURS)]
        if column is None:
            for j, i in enumerate(fixed):
                for r in _rows_of(section, preset, i["key"]):
                    v = pick(r)
                    if v is not None:
                        ax.plot(j + 0.12 * (k - 1), v * factor, "o", color=colour, ms=6)
            continue
        rows = _rows_of(section, preset, column["key"])
        x = np.array([r["parameter"] for r in rows], dtype=float)
        y = np.array([np.nan if pick(r) is None else pick(r) * factor for r in rows])
        ax.plot(x, y, "o-", color=colour, ms=4, lw=1.2, label=preset)
    if column is None:
        ax.set_xticks(range(len(fixed)))
        ax.set_xticklabels([i["label"].replace(" ", "\n", 1) for i in fixed], fontsize=7)
        ax.set_xlim(-0.6, len(fixed) - 0.4)
    elif column["log"]:
        ax.set_xscale("log")


def _band(ax, measurement: dict, factor: float) -> None:
    if measurement["kind"] == "experiment":
        ax.axhspan(
            measurement["low"] * factor,
            measurement["high"] * factor,
            color=BAND_COLOUR,
            alpha=0.25,
            lw=0,
            label="measured +- band",
        )
        ax.axhline(measurement["value"] * factor, color=BAND_COLOUR, lw=1.0)
    else:
        ax.axhline(
            measurement["value"] * factor, color="0.3", ls="--", lw=1.0,
            label="paper's model number (not scored)",
        )  # fmt: skip


def _grid(figure, section: dict, n_rows: int):
    columns = _columns(section)
    widths = [0.6 if c is None else 1.0 for c in columns]
    axes = figure.subplots(
        n_rows, len(columns), squeeze=False, sharey="row", gridspec_kw={"width_ratios": widths}
    )
    for j, column in enumerate(columns):
        name = "no parameter" if column is None else column["label"]
        axes[0, j].set_title(name, fontsize=9)
        if column is not None:
            axes[-1, j].set_xlabel(f"{column['parameter']} ({column['unit']})", fontsize=8)
    return axes, columns


def _legend(figure, axes) -> None:
    handles, labels = {}, []
    for ax in axes.flat:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in handles:
                handles[label] = h
                labels.append(label)
    figure.legend(
        [handles[label] for label in labels], labels, loc="upper center", ncol=len(labels),
        fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.955),
    )  # fmt: skip


def draw_measurements(figure, section: dict) -> None:
    """Asymmetry (no masses, 5 g) and forward/backward motion against each hypothesis."""
    measurements = {m["key"]: m for m in section["measurements"]}
    axes, columns = _grid(figure, section, len(QUANTITIES))
    for i, (key, label, factor) in enumerate(QUANTITIES):
        for j, column in enumerate(columns):
            ax = axes[i, j]
            _band(ax, measurements[key], factor)
            _plot_column(ax, section, column, lambda r, k=key: r["values"][k], factor)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
        axes[i, 0].set_ylabel(label, fontsize=8)
    _legend(figure, axes)
    figure.suptitle(
        "Which hypothesis explains the experiment? Predictions (markers) against the\n"
        "measurements (bands; the 5 g line is the paper's model number, not scored)",
        fontsize=10,
        y=0.995,
    )
    figure.tight_layout(rect=(0, 0, 1, 0.935))


def draw_incline(figure, section: dict) -> None:
    """The forward gait's motion uphill per cycle at each slope (predictions only)."""
    slopes = section["slopes_deg"]
    axes, columns = _grid(figure, section, len(slopes))
    for i, slope in enumerate(slopes):

        def pick(r, k=i):
            return r["climb"][k][1]

        for j, column in enumerate(columns):
            ax = axes[i, j]
            ax.axhline(0.0, color="0.4", lw=0.8)
            _plot_column(ax, section, column, pick, 1e3)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
        axes[i, 0].set_ylabel(f"{slope:g} deg:\nmm/cycle", fontsize=7)
    _legend(figure, axes)
    figure.suptitle(
        "Climbing: the forward gait's motion per cycle uphill, one row per slope (> 0 "
        "climbs)\nno measurement in the paper: predictions only",
        fontsize=10,
        y=0.995,
    )
    figure.tight_layout(rect=(0, 0, 1, 0.935))


@dataclass(frozen=True)
class HypothesisFigure:
    file_name: str
    caption: str
    draw: Callable
    """``(figure, section) -> None``: draws into an empty figure."""
    size: tuple[float, float]


HYPOTHESIS_FIGURES = (
    HypothesisFigure(
        "hypotheses_measurements.png",
        "Which hypothesis explains the experiment: five-scale asymmetry and motion per "
        "cycle against each idealisation's parameter, measured values as bands",
        draw_measurements,
        (9.0, 9.0),
    ),
    HypothesisFigure(
        "hypotheses_incline.png",
        "Climbing: the forward gait's motion per cycle uphill at a few slopes "
        "(predictions only: the paper measured none)",
        draw_incline,
        (9.0, 7.5),
    ),
)


def figure_spec(spec: HypothesisFigure, section: dict) -> FigureSpec:
    """``spec`` as one of the report's :class:`~.figures.FigureSpec`, its data the
    section (so :func:`~.figures.render` and :func:`~.figures.write_png` draw and
    write it; the figure's preset stamp is :func:`stamp`)."""
    return FigureSpec(
        spec.file_name,
        spec.caption,
        lambda preset, quick: section,
        lambda figure, data, preset: spec.draw(figure, data),
        spec.size,
    )


def stamp(section: dict) -> str:
    """What the corner of every figure of the section names: all its presets."""
    return ", ".join(section["presets"])
