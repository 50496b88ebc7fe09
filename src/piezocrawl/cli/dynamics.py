"""``piezocrawl dynamics``: motion per cycle and speed against driving frequency (#12).

The sweep is :func:`piezocrawl.dynamics_sweep.frequency_sweep`; the figure and the
animation are drawn by :mod:`piezocrawl.plotting_dynamics` on figures made here
(only the command line and the figure modules import matplotlib).
"""

from __future__ import annotations

import math
import sys
import warnings
from pathlib import Path

import numpy as np

from ..damping import DAMPING_RANGE, DEFAULT_MODAL_RATIO
from ..errors import ConfigError
from ..plotting_dynamics import cycles_caption
from .dynamics_files import check_animation_path, sweep_figure, write_animation
from .files import check_text_file, save_figure
from .format import format_table, print_json
from .options import add_friction_args, add_output_args, add_robot_args, robot_from_args
from .parser import Parser

WAVEFORMS = ("ramp", "trapezoid", "square", "sine")
MAX_RANGE_POINTS = 1000
"""Most frequencies one range item may ask for (a typo such as 0.05:40:20000 would
otherwise start a sweep of days)."""
DEFAULT_FREQUENCIES = "0.05:40:12log"
# the factors that take the default ratio over damping.DAMPING_RANGE (0.005 .. 0.05 on
# 0.02: 0.25, 1, 2.5), the assumed plausible span
_LOW, _HIGH = (r / DEFAULT_MODAL_RATIO for r in DAMPING_RANGE)
DEFAULT_DAMPING_RANGE = f"{_LOW:g},1,{_HIGH:g}"
DEFAULT_ANIMATE_FREQUENCY = 14.0
"""Hz: the paper's fast measured point (5 mm/s at 14 Hz)."""

_FREQ_FORMS = (
    "a frequency in Hz (a number > 0), or a range START:STOP:N (N evenly spaced "
    "values) or START:STOP:Nlog (N log-spaced values), comma-separated"
)


def _positive(text: str, option: str, k: int, what: str) -> float:
    """``text`` as a finite number > 0, or an error naming the option and the value."""
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(
            f"{option}: value {k} ({text.strip()!r}): expected {_FREQ_FORMS}"
        ) from None
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(
            f"{option}: value {k}: allowed a finite {what} > 0 Hz, got {text.strip()}"
        )
    return value


def _range(item: str, option: str, k: int) -> np.ndarray:
    """``START:STOP:N`` or ``START:STOP:Nlog`` as its frequencies."""
    parts = [p.strip() for p in item.split(":")]
    if len(parts) != 3:
        raise ConfigError(f"{option}: value {k} ({item.strip()!r}): expected {_FREQ_FORMS}")
    start = _positive(parts[0], option, k, "START")
    stop = _positive(parts[1], option, k, "STOP")
    count, log = parts[2], parts[2].lower().endswith("log")
    count = count[:-3] if log else count
    if not count.isdigit() or not 2 <= int(count) <= MAX_RANGE_POINTS:
        raise ConfigError(
            f"{option}: value {k} ({item.strip()!r}): N allowed an integer 2 .. "
            f"{MAX_RANGE_POINTS} (optionally followed by 'log'), got {parts[2]!r}"
        )
    if not start < stop:
        raise ConfigError(
            f"{option}: value {k} ({item.strip()!r}): allowed START < STOP, got {start:g} "
            f">= {stop:g}"
        )
    n = int(count)
    return np.geomspace(start, stop, n) if log else np.linspace(start, stop, n)


def parse_frequencies(text: str, option: str = "--freq") -> np.ndarray:
    """``--freq`` as sorted frequencies in Hz without repeats: comma-separated numbers
    and ranges (``0.05:40:20log`` is 20 log-spaced values from 0.05 to 40 Hz).

    >>> parse_frequencies("14,1,0.1:0.3:3").tolist()
    [0.1, 0.2, 0.3, 1.0, 14.0]
    >>> parse_frequencies("1:100:3log").round(9).tolist()
    [1.0, 10.0, 100.0]
    """
    items = [item for item in text.split(",")]
    if not text.strip():
        raise ConfigError(f"{option}: expected {_FREQ_FORMS}, got nothing")
    values: list[float] = []
    for k, item in enumerate(items, start=1):
        if item.strip() in ("...", "…"):
            raise ConfigError(
                f"{option}: value {k} is '...': write the frequencies out or as a range, "
                "e.g. 0.05:40:20log (20 log-spaced values from 0.05 to 40 Hz)"
            )
        if ":" in item:
            values.extend(_range(item, option, k).tolist())
        else:
            values.append(_positive(item, option, k, "frequency"))
    return np.unique(np.array(values))


def parse_damping_range(text: str, option: str = "--damping-range") -> tuple[float, ...]:
    """``--damping-range`` as factors on the robot's damping, in the order given.

    >>> parse_damping_range("0.5, 1,2")
    (0.5, 1.0, 2.0)
    """
    if not text.strip():
        raise ConfigError(f"{option}: expected comma-separated factors >= 0, got nothing")
    out: list[float] = []
    for k, item in enumerate(text.split(","), start=1):
        try:
            value = float(item)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value >= 0):
            raise ConfigError(
                f"{option}: value {k} ({item.strip()!r}): allowed a finite factor >= 0 "
                "(on every coefficient of the robot's [damping]), comma-separated"
            )
        if value not in out:
            out.append(value)
    return tuple(out)


def _checked_args(args):
    """The command's numbers, checked before anything runs: frequencies, damping
    factors, cycles, workers, the animation's frequency and file."""
    freqs = parse_frequencies(args.freq)
    factors = parse_damping_range(args.damping_range)
    if args.cycles < 1:
        raise ConfigError(f"--cycles: allowed an integer >= 1, got {args.cycles}")
    if not 0 <= args.settle < args.cycles:
        raise ConfigError(
            f"--settle: allowed 0 .. --cycles - 1 = {args.cycles - 1}, got {args.settle}"
        )
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers: allowed an integer >= 1, got {args.workers}")
    if args.animate_freq is not None and args.animate is None:
        raise ConfigError("--animate-freq: give --animate FILE.gif|.mp4 too")
    if args.animate_freq is not None:
        _positive(str(args.animate_freq), "--animate-freq", 1, "frequency")
    if args.animate is not None:
        check_animation_path(args.animate, args.force)
    return freqs, factors


def _simulate_kwargs(args) -> dict:
    """The keywords every simulation of the command gets."""
    out = dict(
        cycles=args.cycles,
        settle_cycles=args.settle,
        waveform=args.waveform,
        ramp_fraction=args.ramp_fraction,
        mu=args.mu,
        mu_static=args.mu_static,
        incline_deg=args.incline_deg,
        allow_out_of_rating=args.allow_out_of_rating,
    )
    if args.dt is not None:
        out["dt"] = args.dt
    if args.ground is not None and args.ground_modulus is not None:
        raise ConfigError("--ground and --ground-modulus: give one ground, not both")
    if args.ground is not None:
        out["ground"] = _profile(args.ground)
    if args.ground_modulus is not None:
        from .shape import foundation_arg

        out["ground"] = foundation_arg(args.ground_modulus)
    return out


def _profile(path: str):
    """``--ground FILE`` as a :class:`~piezocrawl.ground.Profile`."""
    from ..ground import load_profile

    if not Path(path).is_file():
        raise ConfigError(f"--ground: no such file: {path} (a CSV of x_mm,height_mm)")
    check_text_file(path, "--ground", "CSV")
    try:
        return load_profile(path)
    except ConfigError as exc:
        raise ConfigError(f"--ground: {exc}") from None


def cmd_dynamics(args) -> int:
    """Run the sweep of ``args`` and print (or write) what it found."""
    from .. import dynamics_sweep
    from ..gait import load_gait

    freqs, factors = _checked_args(args)
    robot = robot_from_args(args)
    # the gait read once, its errors before any run (every run would fail alike)
    gait = load_gait(robot, args.gait, allow_out_of_rating=args.allow_out_of_rating)
    kwargs = _simulate_kwargs(args)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # they are in the rows' notes
        sweep = dynamics_sweep.frequency_sweep(
            robot, freqs, gait=gait, workers=args.workers, damping_factors=factors,
            progress=not args.no_progress and sys.stderr.isatty(), **kwargs,
        )
    if args.plot:
        save_figure(args.plot, lambda: sweep_figure(sweep), args.force)
    animated = _animate(robot, gait, sweep, args, kwargs) if args.animate else None
    if args.json:
        summary = sweep.summary()
        summary["animation"] = animated
        print_json(summary)
        return 0
    _print_sweep(sweep)
    if animated is not None:
        print(
            f"  animation: {animated['file']}, {animated['frequency_Hz']:g} Hz, "
            f"{animated['frames']} frames of the last measured cycle"
        )
    return 0


def _animation_frequency(sweep, requested: float | None) -> float:
    """``--animate-freq``, or the swept frequency nearest 14 Hz on a log scale."""
    if requested is not None:
        return float(requested)
    f = sweep.frequencies_Hz
    return float(f[np.argmin(np.abs(np.log(f / DEFAULT_ANIMATE_FREQUENCY)))])


def _animate(robot, gait, sweep, args, kwargs) -> dict:
    """Simulate the animation's frequency (damping factor 1) and write ``--animate``."""
    from ..dynamics import simulate_dynamics

    frequency = _animation_frequency(sweep, args.animate_freq)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = simulate_dynamics(robot, gait, frequency, **kwargs)
    frames = write_animation(res, args.animate, args.force)
    return {"file": args.animate, "frequency_Hz": frequency, "frames": frames}


def _mm(value: float, digits: int = 4) -> str:
    """A length in m as mm with ``digits`` decimals ("-" for NaN)."""
    if not math.isfinite(value):
        return "-"
    return f"{round(value * 1e3, digits) + 0.0:.{digits}f}"


def _header(sweep) -> str:
    s = sweep.settings
    damping = s.get("damping") or {}
    model = damping.get("model", "?")
    coefficients = (
        f"ratio {damping.get('ratio', 0):g}"
        if model == "modal"
        else f"alpha {damping.get('alpha', 0):g} 1/s, beta {damping.get('beta', 0):g} s"
    )
    incline = f", {s['incline_deg']:g} deg incline" if s.get("incline_deg") else ""
    mu_static = f", mu_static {s['mu_static']:g}" if s.get("mu_static") is not None else ""
    return (
        f"robot {sweep.robot_name}, gait {sweep.gait}, {s.get('waveform')} waveform, "
        f"{cycles_caption(s)}, "
        f"mu {s.get('mu'):g}{mu_static}{incline}; damping {model} {coefficients} times "
        f"{', '.join(f'{f:g}' for f in sweep.damping_factors)}"
    )


def _print_sweep(sweep) -> None:
    """The table (one row per damping factor and frequency), the failures, the
    quasi-static line and the clamped actuator's modes."""
    print(_header(sweep))
    rows = []
    for r in sweep.runs:
        airborne = "-" if not r.success else f"{100 * r.airborne_fraction:.1f}"
        rows.append([
            f"{r.frequency_Hz:.4g}", f"x{r.damping_factor:g}", _mm(r.per_cycle_m),
            "-" if not math.isfinite(r.per_cycle_se_m) else _mm(r.per_cycle_se_m),
            _mm(r.speed_m_s, 3), airborne, _mm(r.max_height_m, 3),
            "ok" if r.success else "FAILED",
        ])
    headers = [
        "frequency (Hz)", "damping", "per cycle (mm)", "+- se (mm)", "speed (mm/s)", "airborne (%)",
        "max height (mm)", "run",
    ]
    print(format_table(headers, rows))
    for r in sweep.failed:
        print(f"  failed: {r.frequency_Hz:g} Hz, damping x{r.damping_factor:g}: {r.message}")
    qs = sweep.quasi_static_per_cycle_m
    if qs is None:
        print(f"  quasi-static: none ({sweep.quasi_static_message})")
    else:
        print(
            f"  quasi-static (Coulomb gait, same friction and ground): {_mm(qs)} mm per cycle, "
            f"speed = frequency x per cycle ({_mm(qs, 3)} mm/s at 1 Hz)"
        )
    for note in sweep.unverified_notes:
        print(f"  {note}")
    modes = ", ".join(f"{m:.1f}" for m in sweep.clamped_actuator_modes_Hz)
    print(
        f"  one actuator clamped at one end: first modes {modes} Hz (the quasi-static "
        "model holds well below the first)"
    )
    print(
        f"  {len(sweep.runs)} run(s) in {sweep.wall_s:.1f} s on "
        f"{sweep.settings.get('workers')} worker(s)"
    )


def add_command(parser: Parser) -> None:
    """The ``piezocrawl dynamics`` sub-command and its options."""
    p = parser.add_command(
        "dynamics", help="dynamic motion per cycle and speed vs driving frequency"
    )
    add_robot_args(p)
    p.add_argument(
        "--gait",
        default="forward",
        help="forward, backward (the paper's cycle) or a TOML/CSV gait file",
    )
    p.add_argument(
        "--freq",
        default=DEFAULT_FREQUENCIES,
        metavar="F1,F2,...|START:STOP:N[log]",
        help="driving frequencies in Hz, comma-separated; a range START:STOP:N gives N "
        "evenly spaced, START:STOP:Nlog N log-spaced values",
    )
    p.add_argument(
        "--cycles", type=int, default=4, help="cycles run, the settling ones included"
    )
    p.add_argument(
        "--settle", type=int, default=2, help="the first cycles, not measured (< --cycles)"
    )
    p.add_argument("--waveform", choices=WAVEFORMS, default="ramp", help="voltage waveform")
    p.add_argument(
        "--ramp-fraction",
        type=float,
        default=0.25,
        help="fraction of a step the ramp or trapezoid edge takes",
    )
    add_friction_args(p)
    p.add_argument(
        "--ground",
        metavar="FILE",
        help="a piecewise-linear ground: a CSV of x_mm,height_mm (default: rigid and flat)",
    )
    p.add_argument(
        "--ground-modulus",
        type=float,
        metavar="K",
        help="a compliant ground: a tensionless Winkler foundation of modulus K in N/m^3 "
        "(pressure per penetration), its bounce critically damped (restitution 0); the "
        "automatic step resolves the bounce (38 us on 1e9 for the paper robot)",
    )
    p.add_argument(
        "--damping-range",
        default=DEFAULT_DAMPING_RANGE,
        metavar="F1,F2,...",
        help="factors on the robot's [damping]: one curve each, the band of the plot",
    )
    p.add_argument(
        "--dt", type=float, default=None, help="time step, s (default: the simulation's)"
    )
    p.add_argument(
        "--workers", type=int, default=None, help="processes (default: min(2, CPU count))"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument(
        "--animate",
        metavar="FILE",
        help="the strip over the last measured cycle at --animate-freq (.gif, or .mp4 "
        "with ffmpeg)",
    )
    p.add_argument(
        "--animate-freq",
        type=float,
        default=None,
        metavar="F",
        help="frequency of the animation, Hz (default: the swept frequency nearest 14 Hz)",
    )
    add_output_args(p, "per cycle and speed vs frequency (the paper's Fig. 21b)")
    p.set_defaults(func=cmd_dynamics)
