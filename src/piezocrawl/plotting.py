"""Figures. Kept apart from the numerics: nothing else in the package imports matplotlib.

>>> import matplotlib
>>> matplotlib.use("Agg")
>>> from piezocrawl import load_robot, solve
>>> from piezocrawl.plotting import plot_equilibrium
>>> fig = plot_equilibrium(solve(load_robot("paper"), [300, 300, 1000, 300, 300]))
"""

from __future__ import annotations

import numpy as np

# the first seven of ColorBrewer's "Dark2" and a blue
ACTUATOR_COLOURS = "#1b9e77 #d95f02 #7570b3 #e7298a #66a61e #e6ab02 #a6761d #1f78b4".split()
PASSIVE_COLOUR = "#7f7f7f"


def _per_segment(robot, actuator_values, passive) -> list:
    """One value per segment: the actuators' in turn, ``passive(segment)`` for the rest."""
    values = iter(actuator_values)
    return [next(values) if s.kind == "actuator" else passive(s) for s in robot.segments]


def _segment_colours(robot) -> list[str]:
    cycle = (ACTUATOR_COLOURS[k % len(ACTUATOR_COLOURS)] for k in range(robot.n_actuators))
    return _per_segment(robot, cycle, lambda s: PASSIVE_COLOUR)


CLAMP_COLOUR = "#6a3d9a"
POINT_FORCE_COLOUR = "#d62728"
ROUND_OFF = 1e-9
"""Relative size (of the weight, or of clamp couple / length) below which a clamp
force is round-off."""
X_MARGIN = 0.05
"""Room beside the strip's ends, as a fraction of its length: the clamps are drawn
there, and an arrow at an end is not cut in half by the axes."""


def _mm(value: float, digits: int = 3) -> str:
    """``value`` to ``digits`` significant digits; round-off that prints as zero has no
    minus sign."""
    text = f"{value:.{digits}g}"
    return text.lstrip("-") if float(text) == 0.0 else text


def strip_limits_mm(eq) -> tuple[float, float]:
    """x limits (mm) of a plot of ``eq``: the strip plus :data:`X_MARGIN` on each side."""
    lo, hi = eq.x_range
    pad = X_MARGIN * (hi - lo)
    return (lo - pad) * 1e3, (hi + pad) * 1e3


def draw_shape(ax, eq, *, label_segments: bool = True, lw: float = 2.0):
    """The strip's shape in mm (x along the strip from the centre), one colour per segment.

    Payloads are black squares (with their mass and a legend entry when
    ``label_segments``); a clamped end is a hatched block beside it.
    """
    robot = eq.robot
    edges = robot.table.segment_edges
    colours = _segment_colours(robot)
    labels = _per_segment(robot, robot.actuator_labels, lambda s: s.label or "passive")
    for i, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        x = np.linspace(a, b, 400)
        ax.plot(
            x * 1e3,
            eq.height(x) * 1e3,
            color=colours[i],
            lw=lw,
            label=labels[i] if label_segments else None,
        )
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_ylim(bottom=min(-0.05 * max(eq.max_height * 1e3, 1e-3), 0))
    for i, (x, mass) in enumerate(eq.payloads):
        y = float(eq.height(x)) * 1e3
        first = label_segments and i == 0
        ax.plot([x * 1e3], [y], "ks", ms=5, label="point mass" if first else None)
        if label_segments:
            ax.annotate(
                f"{mass * 1e3:.3g} g",
                (x * 1e3, y),
                textcoords="offset points",
                xytext=(0, 6),
                ha=_end_alignment(eq, x),
                fontsize=7,
            )
    for k, r in enumerate(eq.clamp_reactions):
        _draw_clamp(ax, eq, r, label="clamp" if label_segments and k == 0 else None)
    return ax


def _end_alignment(eq, x: float) -> str:
    """Text alignment for a label at ``x``: inward near an end so it stays in the axes."""
    lo, hi = eq.x_range
    near = 0.06 * (hi - lo)
    return "left" if x < lo + near else "right" if x > hi - near else "center"


def _draw_clamp(ax, eq, reaction, *, label=None) -> None:
    """A hatched block just outside the clamped end (the clamp holds y = y' = 0 there)."""
    from matplotlib.patches import Rectangle

    lo, hi = eq.x_range
    width = 0.7 * X_MARGIN * (hi - lo) * 1e3
    x0 = reaction.position * 1e3 - (width if reaction.side == "left" else 0.0)
    ax.add_patch(
        Rectangle(
            (x0, 0.0),
            width,
            0.12,
            transform=ax.get_xaxis_transform(),
            facecolor="none",
            edgecolor=CLAMP_COLOUR,
            hatch="////",
            lw=1.2,
            label=label,
        )
    )


def draw_contacts(ax, eq, *, contacts=None, label: str | None = "ground contact", **style):
    """Mark ground contacts at y = 0 (``contacts``, default all of ``eq``'s), those that
    carry no force too (at g = 0 the strip touches the ground without pressing on it):
    triangles at touch points, tips and the edges of flat regions, a thick bar along
    flat regions."""
    style = {"color": "k", "ms": 6, "mfc": "k", **style}
    xs = []
    for c in eq.contacts if contacts is None else contacts:
        if c.kind == "flat":
            ax.plot([c.x_start * 1e3, c.x_end * 1e3], [0.0, 0.0], "-", color=style["color"], lw=3)
            xs += [c.x_start, c.x_end]
        else:
            xs.append(c.x_start)
    if xs:
        ax.plot(np.array(xs) * 1e3, np.zeros(len(xs)), "^", ls="none", label=label, **style)
    return ax


def _label_levels(xs_mm: np.ndarray, span_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """Stacking level and cluster of each force label: a label closer than 9 % of the
    plot's width to the one before it (left to right) joins its cluster one line higher,
    so labels do not overlap."""
    levels = np.zeros(len(xs_mm), dtype=int)
    clusters = np.arange(len(xs_mm))
    order = np.argsort(xs_mm)
    for prev, cur in zip(order[:-1], order[1:], strict=True):
        if xs_mm[cur] - xs_mm[prev] < 0.09 * span_mm:
            levels[cur] = levels[prev] + 1
            clusters[cur] = clusters[prev]
    return levels, clusters


def _force_arrows(eq) -> list[tuple[float, float, str, str]]:
    """(x, force in mN, colour, label) of every point force and clamp force of ``eq``."""
    arrows = [(x, f * 1e3, POINT_FORCE_COLOUR, f"{_mm(f * 1e3)} mN") for x, f in eq.point_forces()]
    # a clamp force of round-off size (1e-14 mN at g = 0) is drawn as the zero it is
    lo, hi = eq.x_range
    scale = max([eq.weight] + [abs(r.moment) / (hi - lo) for r in eq.clamp_reactions] + [0.0])
    for r in eq.clamp_reactions:
        force_mN = r.force * 1e3 if abs(r.force) > ROUND_OFF * scale else 0.0
        turn = "\u21ba" if r.moment >= 0 else "\u21bb"  # counterclockwise / clockwise
        arrows.append(
            (
                r.position,
                force_mN,
                CLAMP_COLOUR,
                f"clamp {_mm(force_mN)} mN, {turn} {_mm(abs(r.moment) * 1e3)} mN m",
            )
        )
    return arrows


def _draw_arrows(ax2, eq, arrows, span_mm: float) -> np.ndarray:
    """Each force as a vertical arrow with its label; labels of nearby arrows stack.
    Returns the labels' stacking levels."""
    levels, clusters = _label_levels(np.array([a[0] * 1e3 for a in arrows]), span_mm)
    heights = np.array([a[1] for a in arrows])
    for (xi, fi, colour, text), level, cluster in zip(arrows, levels, clusters, strict=True):
        xi_mm = xi * 1e3
        ax2.vlines([xi_mm], 0, [fi], color=colour, lw=2)
        ax2.plot([xi_mm], [fi], "^" if fi >= 0 else "v", color=colour, ms=7)
        # a cluster's labels stack above its tallest arrow (below its deepest)
        mates = heights[clusters == cluster]
        anchor = mates.max() if fi >= 0 else mates.min()
        ax2.annotate(
            text,
            (xi_mm, anchor),
            textcoords="offset points",
            xytext=(0, (6 + 11 * level) * (1 if fi >= 0 else -1)),
            va="bottom" if fi >= 0 else "top",
            ha=_end_alignment(eq, xi),
            fontsize=8,
            color=colour,
        )
    return levels


def _point_force_limits(ax2, arrows, levels: np.ndarray) -> None:
    """Room above (below) the arrows for their stacked labels; no scale without forces."""
    forces = np.array([a[1] for a in arrows] + [0.0])
    headroom = 1.3 + 0.25 * (int(levels.max()) if len(levels) else 0)
    top, bottom = headroom * forces.max(), headroom * forces.min()
    if top - bottom > 0:
        ax2.set_ylim(bottom, top if top > 0 else -0.1 * bottom)
    else:
        ax2.set_ylim(0.0, 1.0)
        ax2.set_yticks([])


def draw_contact_forces(ax, eq):
    """Ground force: the distribution (N/m) as a filled curve, point forces as arrows
    (mN), the clamps' forces (mN) and couples (mN m) in purple; contacts that carry no
    force are marked on the axis. Returns (ax, ax2), ax2 the point-force axis."""
    x = eq.grid(3001)
    dens = eq.force_density(x)
    ax.fill_between(x * 1e3, dens, step=None, color="#9ecae1", alpha=0.8, label="distributed (N/m)")
    ax.set_ylabel("distributed force (N/m)")
    ax.set_xlim(*strip_limits_mm(eq))
    ax2 = ax.twinx()
    arrows = _force_arrows(eq)
    levels = _draw_arrows(ax2, eq, arrows, np.ptp(ax.get_xlim()))
    _point_force_limits(ax2, arrows, levels)
    ax2.set_ylabel("point force (mN)", color=POINT_FORCE_COLOUR)
    ax2.tick_params(axis="y", colors=POINT_FORCE_COLOUR)
    unloaded = [c for c in eq.contacts if c.force == 0.0]
    if unloaded:
        draw_contacts(
            ax2,
            eq,
            contacts=unloaded,
            label="contact, no force",
            color="0.3",
            mfc="none",
            clip_on=False,
        )
        ax2.legend(loc="upper right", fontsize=7, frameon=False)
    if dens.max() > 0:
        ax.set_ylim(0, float(dens.max()) * 1.3)
    else:
        # nothing distributed: no axis scale (it would read 1e-9)
        ax.set_ylim(0.0, 1.0)
        ax.set_yticks([])
    if not eq.point_forces() and not eq.clamp_reactions:
        why = " (g = 0)" if eq.g == 0 else ""
        ax.text(0.5, 0.6, f"no ground force{why}", transform=ax.transAxes, ha="center", color="0.3")
    return ax, ax2


def equilibrium_title(eq) -> str:
    """The default title of :func:`plot_equilibrium`: robot, voltages, g, and the clamp
    and point masses when there are any."""
    volts = ", ".join(f"{v:g}" for v in eq.voltages)
    parts = [f"{eq.robot.name}: V = ({volts}) V", f"g = {eq.g:g} m/s$^2$"]
    if eq.clamp_reactions:
        parts.append("clamped " + " and ".join(r.side for r in eq.clamp_reactions))
    if eq.payloads:
        parts.append(
            "masses "
            + ", ".join(f"{m * 1e3:.3g} g at {_mm(x * 1e3, 4)} mm" for x, m in eq.payloads)
        )
    return ", ".join(parts)


def plot_equilibrium(eq, *, title: str | None = None):
    """Shape (top, mm, vertical scale exaggerated) and ground contact forces (bottom).

    Contacts are marked on the shape (those without force too), point masses and
    clamps drawn and explained in the legend, the clamps' forces and couples drawn
    with the ground's point forces.
    """
    import matplotlib.pyplot as plt

    fig, (ax, axf) = plt.subplots(
        2, 1, figsize=(8.0, 5.4), sharex=True, gridspec_kw={"height_ratios": [2.2, 1.0]}
    )
    draw_shape(ax, eq)
    draw_contacts(ax, eq, ms=5)
    lo, hi = eq.x_range
    length_mm = (hi - lo) * 1e3
    height_mm = max(eq.max_height * 1e3, 1e-6)
    exaggeration = (length_mm / 8.0) / (height_mm / 2.2 * 1.15)
    ax.set_ylabel(f"height (mm)\nvertical scale x{exaggeration:.0f}")
    n_entries = len(eq.robot.segments) + 1 + bool(eq.payloads) + bool(eq.clamp_reactions)
    ax.legend(loc="upper center", ncol=min(n_entries, 5), fontsize=8, frameon=False)
    ax.set_ylim(top=height_mm * 1.5)
    for c in eq.contacts:
        if c.kind == "flat":
            ax.axvspan(c.x_start * 1e3, c.x_end * 1e3, color="0.92", zorder=0, lw=0)
    draw_contact_forces(axf, eq)
    axf.set_xlabel("position along the strip from the centre (mm)")
    fig.suptitle(title or equilibrium_title(eq), fontsize=10)
    fig.tight_layout()
    return fig


def _signed_mm(value: float) -> str:
    # round first: round-off below the printed digits shows as 0, never -0.000
    return f"{round(value * 1e3, 3) + 0.0:+.3f}"


def _gait_title(result) -> str:
    """Robot, gait, mode and incline, and the steady cycle's motion (or that it slides)."""
    if result.slides_down:
        per_txt = "slides down the incline"
    else:
        # the steady (repeating) cycle is the walking motion; the first starts at rest
        per_txt = (
            f"{_signed_mm(result.steady_per_cycle)} mm/cycle steady "
            f"(mean over {result.cycles}: {_signed_mm(result.per_cycle)})"
        )
    where = f"robot {result.robot_name}, " if result.robot_name else ""
    slope = f", {result.incline_deg:g} deg incline" if result.incline_deg else ""
    if result.beyond_static_friction:
        per_txt += "; friction cannot hold it at rest, ideal anchoring assumes it does"
    return f"{where}{result.gait.name}, {result.mode} mode{slope}:\n{per_txt}"


GAIT_CURVES = (
    ("trajectory_left_tip", "o-", "#1f77b4", 1.6, "left tip (after each step)"),
    ("trajectory_right_tip", "o-", "#d62728", 1.2, "right tip"),
    ("trajectory_centre", "s--", "0.45", 1.0, "centre"),
)
"""What the top panel of :func:`plot_gait` follows: result field, style, colour,
line width, legend label."""


def _draw_trajectories(ax, result, title: str | None) -> None:
    t = result.trajectory_time
    for field, style, colour, width, label in GAIT_CURVES:
        series = getattr(result, field)
        ax.plot(t, (series - series[0]) * 1e3, style, color=colour, ms=2.5, lw=width, label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("displacement (mm)")
    ax.set_title(title or _gait_title(result), fontsize=9, pad=16)
    # one row between the title and the axes: inside them it sat on the curves
    ax.legend(
        fontsize=7,
        frameon=False,
        ncol=3,
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        borderaxespad=0.1,
    )
    ax.grid(alpha=0.3)


def _draw_step(axk, result, k: int) -> None:
    """Step ``k``'s shape, its feet (triangles), their displacement and who holds."""
    eq, step = result.equilibria[k], result.steps[k]
    draw_shape(axk, eq, label_segments=False, lw=1.5)
    feet = np.array([step.left_foot_position, step.right_foot_position]) * 1e3
    axk.plot(feet, [0.0, 0.0], "^", color="k", ms=4)
    axk.set_ylim(-0.3, max(eq.max_height * 1e3 * 1.25, 0.5))
    axk.set_ylabel("mm", fontsize=8)
    axk.tick_params(labelsize=7)
    axk.text(0.01, 0.95, result.gait.labels[k], transform=axk.transAxes, va="top", fontsize=8)
    axk.text(
        0.99,
        0.95,
        f"feet {_signed_mm(step.left_foot)} / {_signed_mm(step.right_foot)} mm, "
        f"holds: {step.anchor}",
        transform=axk.transAxes,
        va="top",
        ha="right",
        fontsize=7,
    )
    if k < len(result.equilibria) - 1:
        axk.set_xticklabels([])
    else:
        axk.set_xlabel("position along the strip (mm); heights exaggerated")


def plot_gait(result, *, title: str | None = None):
    """Tips and centre over the cycles (paper Fig. 15 style) and the shape at each
    step with its feet and what they did.

    Tips are the strip's ends (what a camera tracks; in the air when raised), feet
    the outermost ground contacts (triangles), each step's panel giving the feet's
    displacement and the side that holds. The title gives the robot, the incline and
    the steady (repeating) cycle's motion, with the mean over the cycles run beside it.
    """
    import matplotlib.pyplot as plt

    n = len(result.equilibria)
    height = 3.0 + 1.1 * n
    # fixed margins in inches (title, legend row; x label), whatever the step count
    fig = plt.figure(figsize=(8.0, height))
    gs = fig.add_gridspec(
        1 + n,
        1,
        height_ratios=[2.4] + [1.0] * n,
        hspace=0.55,
        top=1 - 0.95 / height,
        bottom=0.55 / height,
    )
    _draw_trajectories(fig.add_subplot(gs[0]), result, title)
    for k in range(n):
        _draw_step(fig.add_subplot(gs[1 + k]), result, k)
    return fig
