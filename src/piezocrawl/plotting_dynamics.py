"""Figures of the dynamics (issue #12): the paper's Fig. 21b and the strip's animation.

Drawing only, on figures the caller made (``matplotlib.pyplot.figure()``; the command
line makes them): nothing here imports matplotlib, as in the report's figure modules.

- :func:`draw_frequency_sweep`: motion per cycle (mm) and speed (mm/s) against the
  driving frequency on a log axis, one curve per damping factor and the band between
  them, the quasi-static Coulomb gait's motion per cycle as the low-frequency line
  (and its speed, frequency times per cycle), the paper's two measured speeds marked
  as measurements, failed frequencies as crosses on the zero line, and the first
  mode of one actuator clamped at one end as a vertical line.
- :class:`StripAnimation`: the strip over the last measured cycle of one
  :class:`~piezocrawl.dynamics.DynamicsResult`, at true scale and with the heights
  exaggerated, the contact forces as bars; ``update(k)`` draws frame ``k`` (for
  ``matplotlib.animation.FuncAnimation``).
"""

from __future__ import annotations

import math

import numpy as np

MEASURED_SPEEDS = (
    (1.0, 0.8e-3, "0.8 mm/s at 1 Hz"),
    (14.0, 5.0e-3, "5 mm/s at 14 Hz"),
)
"""(frequency in Hz, speed in m/s, label): the prototype's measured speeds (paper
Sec. V, 'a speed of 0.8 mm/s was achieved at 1 Hz', Figs. 21a-b; Sec. VI, 'higher
speeds (e.g., 5 mm/s at 14 Hz)'). Measurements to set the model beside, never
fitted."""

MEASURED_LABEL = "measured (paper Secs. V-VI; per cycle = speed / frequency)"
CURVE_COLOURS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02")
QUASI_STATIC_COLOUR = "0.35"
MEASURED_COLOUR = "k"
FAILED_COLOUR = "#d62728"
MODE_COLOUR = "#6a3d9a"
FORCE_COLOUR = "#d62728"
FORCE_PERCENTILE = 90
"""The force axis of the animation reaches this percentile of the frames' largest
nodal force (times 1.1)."""
MAX_ANIMATION_FRAMES = 40
"""Most frames an animation draws (frames are picked evenly from the cycle)."""


def _centre_factor(factors) -> float:
    """The damping factor drawn as the main curve: 1 if swept, else the middle one."""
    return 1.0 if 1.0 in factors else sorted(factors)[len(factors) // 2]


def cycles_caption(settings: dict) -> str:
    """How many cycles were run and measured."""
    cycles, settle = settings.get("cycles"), settings.get("settle_cycles")
    if not (isinstance(cycles, int) and isinstance(settle, int)):
        return f"{cycles} cycle(s), {settle} settling"
    return f"{cycles - settle} of {cycles} cycle(s) measured (the first {settle} settle)"


def _title(sweep) -> str:
    s = sweep.settings
    incline = f", {s['incline_deg']:g} deg incline" if s.get("incline_deg") else ""
    from .dynamics import UNVERIFIED_MOTION, UNVERIFIED_STEP_ON_FOUNDATION

    notes = sweep.unverified_notes
    if sweep.motion_verified:
        unverified = ""
    elif UNVERIFIED_MOTION in notes:
        unverified = ("\nmotion per cycle unverified: on the rigid ground it does not "
                      "converge with the time step at 10 Hz (docs/model.md, Dynamics); "
                      "bars: standard error over the cycles")
    elif UNVERIFIED_STEP_ON_FOUNDATION in notes:
        unverified = ("\nmotion per cycle unverified: the step is longer than the "
                      "foundation's 1 / omega_c")
    else:  # no run succeeded, or a given simulation's own note
        failed = not any(r.success for r in sweep.runs)
        unverified = "\nmotion per cycle unverified" + (": no run succeeded" if failed else "")
    return (
        f"robot {sweep.robot_name}, {sweep.gait} gait, {s.get('waveform', '?')} waveform, "
        f"mu {s.get('mu', float('nan')):g}{incline}\n{cycles_caption(s)}{unverified}"
    )


def _draw_curves(ax, sweep, key: str, scale: float) -> None:
    """One curve per damping factor (the main one thicker) and the band between them."""
    centre = _centre_factor(sweep.damping_factors)
    curves = [sweep.curve(f) for f in sweep.damping_factors]
    if len(curves) > 1:
        values = np.array([np.where(c["success"], c[key], np.nan) for c in curves]) * scale
        ok = np.all(np.isfinite(values), axis=0)
        if ok.sum() >= 2:
            label = (
                f"damping x{min(sweep.damping_factors):g} .. x{max(sweep.damping_factors):g}"
            )
            # the band only where every factor's run succeeded (a failed run is a
            # marker, not a gap to bridge)
            low = np.where(ok, np.min(np.where(ok, values, 0.0), axis=0), np.nan)
            high = np.where(ok, np.max(np.where(ok, values, 0.0), axis=0), np.nan)
            ax.fill_between(
                sweep.frequencies_Hz, low, high, where=ok, color=CURVE_COLOURS[0],
                alpha=0.15, lw=0, label=label,
            )
    for k, (factor, c) in enumerate(zip(sweep.damping_factors, curves, strict=True)):
        main = factor == centre
        y = np.where(c["success"], c[key], np.nan) * scale
        ax.plot(
            c["frequency_Hz"], y, "o-" if main else ".--",
            color=CURVE_COLOURS[k % len(CURVE_COLOURS)], lw=1.8 if main else 1.0,
            ms=4 if main else 3, label=f"dynamics, damping x{factor:g}", zorder=3 if main else 2,
        )
        if main and key in ("per_cycle_m", "speed_m_s"):
            # the cycles scatter (10-15 % at 10 Hz): the standard error of their mean
            se = c["per_cycle_se_m"] * (c["frequency_Hz"] if key == "speed_m_s" else 1.0)
            shown = c["success"] & np.isfinite(se)
            if shown.any():
                ax.errorbar(c["frequency_Hz"][shown], y[shown], yerr=se[shown] * scale,
                            fmt="none", ecolor=CURVE_COLOURS[k % len(CURVE_COLOURS)],
                            capsize=2, lw=1.0, zorder=3)


def _draw_failed(ax, sweep) -> None:
    failed = sweep.failed
    if failed:
        f = [r.frequency_Hz for r in failed]
        ax.plot(
            f, np.zeros(len(f)), "x", color=FAILED_COLOUR, ms=8, mew=2, ls="none",
            label=f"run failed ({len(failed)})", zorder=4,
        )


def _draw_mode(ax, sweep, label: bool) -> None:
    if sweep.clamped_actuator_modes_Hz:
        f1 = sweep.clamped_actuator_modes_Hz[0]
        ax.axvline(
            f1, color=MODE_COLOUR, ls=":", lw=1.4,
            label=f"one clamped actuator, 1st mode {f1:.1f} Hz (model)" if label else None,
        )


def _draw_per_cycle(ax, sweep) -> None:
    _draw_curves(ax, sweep, "per_cycle_m", 1e3)
    qs = sweep.quasi_static_per_cycle_m
    if qs is not None:
        ax.axhline(
            qs * 1e3, color=QUASI_STATIC_COLOUR, ls="--", lw=1.2,
            label=f"quasi-static Coulomb gait, {qs * 1e3:.3f} mm/cycle",
        )
    for f, v, _ in MEASURED_SPEEDS:
        ax.plot(
            f, v / f * 1e3, "*", color=MEASURED_COLOUR, ms=11, ls="none", zorder=5,
            # the same label as the speed panel's: one legend entry (here speed / frequency)
            label=MEASURED_LABEL if f == MEASURED_SPEEDS[0][0] else None,
        )
    _draw_failed(ax, sweep)
    _draw_mode(ax, sweep, label=True)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_ylabel("motion per cycle (mm)")


def _draw_speed(ax, sweep) -> None:
    _draw_curves(ax, sweep, "speed_m_s", 1e3)
    qs = sweep.quasi_static_per_cycle_m
    f = sweep.frequencies_Hz
    if qs is not None:
        ax.autoscale(False)  # the line f x per cycle grows without bound: not the y range
        ax.plot(
            f, f * qs * 1e3, "--", color=QUASI_STATIC_COLOUR, lw=1.2,
            label="quasi-static: frequency x per cycle",
        )
        ax.autoscale(True, axis="x")
    for freq, v, text in MEASURED_SPEEDS:
        ax.plot(freq, v * 1e3, "*", color=MEASURED_COLOUR, ms=11, ls="none", zorder=5,
                label=MEASURED_LABEL if freq == MEASURED_SPEEDS[0][0] else None)
        ax.annotate(text, (freq, v * 1e3), textcoords="offset points", xytext=(6, 6),
                    fontsize=7)
    _draw_failed(ax, sweep)
    _draw_mode(ax, sweep, label=False)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_ylabel("speed (mm/s)")
    ax.set_xlabel("driving frequency (Hz, log scale)")


def _y_range(sweep, key: str, measured: list[float], extra: list[float]) -> tuple[float, float]:
    """A y range (mm or mm/s) holding every curve, the measurements and ``extra``."""
    values = [v * 1e3 for r in sweep.runs if r.success for v in [getattr(r, key)]]
    values = [v for v in values + measured + extra + [0.0] if math.isfinite(v)]
    lo, hi = min(values), max(values)
    pad = 0.08 * (hi - lo or 1.0)
    return lo - pad, hi + pad


def draw_frequency_sweep(fig, sweep) -> None:
    """The paper's Fig. 21b for a :class:`~piezocrawl.dynamics_sweep.DynamicsSweep`:
    per cycle (top) and speed (bottom) against frequency, log axis (see the module
    docstring)."""
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    _draw_per_cycle(ax1, sweep)
    qs = sweep.quasi_static_per_cycle_m
    ax1.set_ylim(*_y_range(
        sweep, "per_cycle_m", [v / f * 1e3 for f, v, _ in MEASURED_SPEEDS],
        [qs * 1e3] if qs is not None else [],
    ))
    ax2.set_ylim(*_y_range(
        sweep, "speed_m_s", [v * 1e3 for _, v, _ in MEASURED_SPEEDS],
        # the quasi-static speed where the dynamics starts to matter (the measured 1 Hz)
        [qs * 1e3 * min(sweep.frequencies_Hz[-1], MEASURED_SPEEDS[0][0])] if qs is not None
        else [],
    ))
    _draw_speed(ax2, sweep)
    f = sweep.frequencies_Hz
    lo, hi = float(min(f[0], MEASURED_SPEEDS[0][0])), float(max(f[-1], MEASURED_SPEEDS[-1][0]))
    ax2.set_xscale("log")
    ax2.set_xlim(lo / 1.3, hi * 1.3)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, which="both")
    ax1.set_title(_title(sweep), fontsize=9)
    # one legend for both panels, below them: inside, it hid the measured points
    entries: dict[str, object] = {}
    for ax in (ax1, ax2):
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            entries.setdefault(label, handle)
    rows = math.ceil(len(entries) / 2)
    bottom = min(0.45, (0.2 + 0.17 * rows) / fig.get_figheight())
    fig.tight_layout(rect=(0, bottom, 1, 1))
    fig.legend(
        list(entries.values()), list(entries), loc="lower center", ncol=2, fontsize=7,
        frameon=False, bbox_to_anchor=(0.5, 0.0),
    )


# ------------------------------------------------------------------ animation
def cycle_frames(times: np.ndarray, frequency: float, max_frames: int) -> np.ndarray:
    """Indices of the frames of the last cycle (the last ``1/frequency`` s of
    ``times``), at most ``max_frames`` of them, evenly spread.

    >>> cycle_frames(np.linspace(0, 2, 21), 1.0, 5).tolist()
    [10, 12, 15, 18, 20]
    """
    times = np.asarray(times, dtype=float)
    start = times[-1] - 1.0 / frequency
    inside = np.flatnonzero(times >= start - 1e-9 * max(1.0, abs(times[-1])))
    if len(inside) > max_frames:
        inside = inside[np.round(np.linspace(0, len(inside) - 1, max_frames)).astype(int)]
    return inside


class StripAnimation:
    """The strip of a dynamics result over its last cycle, on ``fig``'s three panels:
    true scale, heights exaggerated, contact force per node (bars).

    Attributes
    ----------
    frames : ndarray of int
        The result's frames drawn, in order (:func:`cycle_frames`).
    """

    def __init__(self, fig, result, *, max_frames: int = MAX_ANIMATION_FRAMES) -> None:
        self.result = result
        self.fig = fig
        self.frames = cycle_frames(result.times, result.frequency_Hz, max_frames)
        k = self.frames
        x = np.asarray(result.x)[k] * 1e3
        y = np.asarray(result.heights)[k] * 1e3
        force = np.asarray(result.contact_forces)[k] * 1e3
        self._x, self._y, self._force = x, y, force
        self._x0 = float(np.asarray(result.centre_x)[k[0]])
        axes = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [1.0, 2.2, 1.4]})
        self.true_ax, self.exaggerated_ax, self.force_ax = axes
        pad = 0.04 * (x.max() - x.min())
        xlim = (x.min() - pad, x.max() + pad)
        y_top = max(float(y.max()) * 1.15, 1e-3)
        self._true = self._strip_panel(self.true_ax, xlim, "true scale (mm)")
        self.true_ax.set_aspect("equal", adjustable="datalim")
        self._exaggerated = self._strip_panel(
            self.exaggerated_ax, xlim, "height (mm), exaggerated"
        )
        self.exaggerated_ax.set_ylim(-0.04 * y_top, y_top)
        spacing = np.median(np.abs(np.diff(x[0]))) if x.shape[1] > 1 else 1.0
        self._bars = self.force_ax.bar(
            x[0], force[0], width=0.8 * spacing, color=FORCE_COLOUR, label="contact force"
        )
        # impacts are spikes many times the weight: scaled to them, the resting forces
        # would not show; the bars of the few frames above the limit are cut off
        frame_max = force.max(axis=1)
        top = float(np.percentile(frame_max, FORCE_PERCENTILE))
        clipped = bool(frame_max.max() > 1.1 * top)
        self.force_ax.set_ylim(0.0, max(top * 1.1, 1e-3))
        self.force_ax.set_ylabel(
            "contact force (mN)" + (f"\n(cut at {1.1 * top:.3g})" if clipped else ""), fontsize=8
        )
        self.force_ax.set_xlabel("horizontal position (mm)")
        for ax in axes:
            ax.grid(alpha=0.3)
        self._title = fig.suptitle("", fontsize=9)
        fig.tight_layout(rect=(0, 0, 1, 0.95))
        # what changes from frame to frame: left out of a plain draw (a background to
        # blit the frames onto), drawn when the figure is saved
        for artist in self.update(0):
            artist.set_animated(True)

    @staticmethod
    def _strip_panel(ax, xlim, ylabel):
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlim(*xlim)
        ax.set_ylabel(ylabel, fontsize=8)
        (line,) = ax.plot([], [], "-", color=CURVE_COLOURS[2], lw=2.0)
        return line

    def update(self, k: int):
        """Draw frame ``k`` of :attr:`frames`; returns the artists changed."""
        self._true.set_data(self._x[k], self._y[k])
        self._exaggerated.set_data(self._x[k], self._y[k])
        for bar, x, f in zip(self._bars, self._x[k], self._force[k], strict=True):
            bar.set_x(x - 0.5 * bar.get_width())
            bar.set_height(max(float(f), 0.0))
        frame = self.frames[k]
        res = self.result
        t = float(res.times[frame] - res.times[self.frames[0]])
        shift = (float(np.asarray(res.centre_x)[frame]) - self._x0) * 1e3
        self._title.set_text(
            f"{res.frequency_Hz:g} Hz, last measured cycle: t = {t:.4f} s of "
            f"{1.0 / res.frequency_Hz:.4g} s, centre moved {shift:+.3f} mm"
        )
        return [self._true, self._exaggerated, *self._bars, self._title]
