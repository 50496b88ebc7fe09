"""Command-line interface: ``piezocrawl laminate|shape|...``."""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .config import PRESETS, load_robot
from .errors import ConfigError, PiezocrawlError, PlausibilityWarning
from .units import to_si


def _add_robot_args(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--preset", choices=PRESETS, default=None, help="built-in robot (default: paper)"
    )
    g.add_argument("--robot", metavar="FILE", help="robot description (TOML)")


def _add_output_args(p: argparse.ArgumentParser, plot_help: str) -> None:
    """Options shared by the commands that solve: ratings, JSON, a plot file."""
    p.add_argument(
        "--allow-out-of-rating",
        action="store_true",
        help="accept voltages outside the actuator ratings",
    )
    p.add_argument("--json", action="store_true", help="print JSON (SI units)")
    p.add_argument(
        "--plot",
        metavar="FILE",
        help=plot_help + " (format from the extension: png, pdf, svg, ...)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing plot file")


def _robot_from_args(args):
    if args.robot:
        _check_text_file(args.robot, "--robot", "TOML")
    return load_robot(args.robot if args.robot else (args.preset or "paper"))


def _check_text_file(path: str, option: str, kind: str) -> None:
    """Refuse a file that is not UTF-8 text before a parser trips over it.

    tomllib and csv only see decoded text; a binary file (a PNG passed by
    mistake) would otherwise end in a UnicodeDecodeError traceback.
    """
    target = Path(path)
    if not target.is_file():
        return  # the loaders say "neither a preset nor a file" in their own words
    try:
        target.read_bytes().decode("utf-8")
    except OSError as exc:
        raise ConfigError(f"{option}: cannot read {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{option}: {path} is not {kind} text (a binary file?): byte "
            f"0x{exc.object[exc.start]:02x} at offset {exc.start} is not UTF-8"
        ) from None


def _print_json(data) -> None:
    print(json.dumps(data, indent=2, allow_nan=False, default=_json_default))


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj)}")


# ------------------------------------------------------------------------------ tables
def format_number(value: float, decimals: int, round_off: float = 0.0) -> str:
    """``value`` with ``decimals`` decimals, or in scientific notation when that would hide it.

    Fixed point keeps a column easy to read for ordinary magnitudes; a value
    below ``10**-decimals`` (which would print as 0.000) or of 10^7 and more
    switches to ``decimals`` significant decimals in ``e`` notation. A magnitude
    of at most ``round_off`` (in the printed unit) is floating-point noise around
    zero, not a small value: it prints as an unsigned 0 (so does -0.0).
    """
    magnitude = abs(value)
    if magnitude <= round_off or magnitude == 0:
        return f"{0.0:.{decimals}f}"
    if not np.isfinite(value) or 10.0**-decimals <= magnitude < 1e7:
        return f"{value:.{decimals}f}"
    return f"{value:.{decimals}e}"


# Relative size below which a printed result is round-off of a zero: measured
# against the problem's own scale (the strip length, the largest force), 1e-12 is
# ten times the solver's height tolerance (1e-13 of the length) and far below its
# force-balance tolerance (1e-9 of the weight), so nothing the solver resolves is
# hidden; an end clearance of 2e-20 m on a 0.5 m strip is not a clearance. A value
# small in absolute terms (a 1 nm wide strip's 7e-9 N) is kept: its scale is small too.
ROUND_OFF = 1e-12


def format_table(headers: Sequence[str], rows: Sequence[Sequence[str]], indent: str = "  ") -> str:
    """Text table whose column widths come from the content.

    Columns are separated by at least two spaces whatever the magnitudes, so
    cells never run together; text columns are left-aligned, the others
    (numbers) right-aligned. The first column is always text; another
    column is numeric when every cell but the placeholders "" and "-" parses
    as a number.
    """
    n = len(headers)
    for r in rows:
        if len(r) != n:
            raise ValueError(f"table row has {len(r)} cells, header has {n}")
    widths = [max([len(headers[j])] + [len(r[j]) for r in rows]) for j in range(n)]

    def numeric(j: int) -> bool:
        cells = [r[j] for r in rows if r[j] not in ("", "-")]
        try:
            [float(c) for c in cells]
        except ValueError:
            return False
        return bool(cells)

    right = [j > 0 and numeric(j) for j in range(n)]

    def line(cells: Sequence[str]) -> str:
        parts = [
            c.rjust(w) if r else c.ljust(w) for c, w, r in zip(cells, widths, right, strict=True)
        ]
        return (indent + "  ".join(parts)).rstrip()

    return "\n".join([line(headers)] + [line(r) for r in rows])


# ------------------------------------------------------------------------------ laminate
def laminate_report(robot) -> dict:
    """The numbers ``piezocrawl laminate`` prints (SI).

    A robot made only of passive strips has no actuators: its actuator lists
    are empty and the main laminate is the first segment's.
    """
    first = robot.segments[robot.actuator_indices[0] if robot.n_actuators else 0]
    main = robot.laminates[first.laminate].properties
    laminates = {}
    for name, lam in robot.laminates.items():
        p = lam.properties
        laminates[name] = {
            "EI_per_width_Nm": p.EI_per_width,
            "mass_per_area_kg_m2": p.mass_per_area,
            "neutral_axis_m": p.neutral_axis,
            "total_thickness_m": p.total_thickness,
            "modulus_model": lam.modulus_model,
        }
    # the model-voltage factor needs the reference actuator type, which a
    # passive-only robot need not define
    per_volt = (
        robot.physical_to_model(np.ones(robot.n_actuators)).tolist() if robot.n_actuators else []
    )
    return {
        "robot": robot.name,
        "laminate": first.laminate,
        "EI_per_width_Nm": main.EI_per_width,
        "mass_per_area_kg_m2": main.mass_per_area,
        "neutral_axis_m": main.neutral_axis,
        "gamma_per_V_m": robot.actuator_gammas().tolist(),
        "actuator_mass_kg": robot.actuator_masses().tolist(),
        "actuator_labels": robot.actuator_labels,
        "actuator_types": [robot.segments[i].type for i in robot.actuator_indices],
        "model_voltage_per_volt": per_volt,
        "width_m": robot.width,
        "total_mass_kg": robot.total_mass,
        "laminates": laminates,
    }


def cmd_laminate(args) -> int:
    robot = _robot_from_args(args)
    rep = laminate_report(robot)
    if args.json:
        _print_json(rep)
        return 0
    print(f"robot {robot.name}" + (f": {robot.description}" if robot.description else ""))
    print(f"laminate {rep['laminate']!r} ({robot.laminates[rep['laminate']].modulus_model})")
    print(f"  EI per width      {format_number(rep['EI_per_width_Nm'], 5)} N*m")
    print(f"  mass per area     {format_number(rep['mass_per_area_kg_m2'], 5)} kg/m^2")
    print(
        f"  neutral axis      {format_number(rep['neutral_axis_m'] * 1e6, 2)} um "
        "above the bottom face"
    )
    print(
        f"  width             {robot.width * 1e3:g} mm, total mass "
        f"{format_number(robot.total_mass * 1e3, 2)} g"
    )
    if len(rep["laminates"]) > 1:
        print("laminates")
        rows = [
            [
                name,
                # significant digits: a bare foil's EI is 200 times the stack's
                f"{d['EI_per_width_Nm']:.5g}",
                f"{d['mass_per_area_kg_m2']:.5g}",
                format_number(d["neutral_axis_m"] * 1e6, 2),
                format_number(d["total_thickness_m"] * 1e6, 2),
            ]
            for name, d in rep["laminates"].items()
        ]
        headers = ["name", "EI per width (N*m)", "mass per area (kg/m^2)", "neutral axis (um)"]
        print(format_table([*headers, "thickness (um)"], rows))
    if not robot.n_actuators:
        print("no actuators: the robot is passive strips only")
        return 0
    print("actuators")
    rows = [
        [lab, typ, f"{g:.5e}", format_number(m * 1e3, 3), format_number(f, 4)]
        for lab, typ, g, m, f in zip(
            rep["actuator_labels"],
            rep["actuator_types"],
            rep["gamma_per_V_m"],
            rep["actuator_mass_kg"],
            rep["model_voltage_per_volt"],
            strict=True,
        )
    ]
    print(format_table(["actuator", "type", "gamma (1/(m V))", "mass (g)", "model V per V"], rows))
    return 0


# ------------------------------------------------------------------------------ outputs
def _plot_formats() -> list[str]:
    """File extensions matplotlib's Agg canvas can write (png, pdf, svg, ...)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    return sorted(FigureCanvasAgg.get_supported_filetypes())


def _probe_writable_dir(directory: Path, option: str, path: str, verb: str = "write") -> None:
    """Create and remove a scratch file in ``directory``.

    ``os.access`` says yes to root even on read-only or virtual file systems
    (``/proc``), so only an actual write tells the truth.
    """
    try:
        fd, scratch = tempfile.mkstemp(dir=directory, prefix=".piezocrawl-probe-")
    except OSError as exc:
        raise PiezocrawlError(
            f"{option}: cannot {verb} {path}: directory {directory} is not writable "
            f"({exc.strerror})"
        ) from None
    os.close(fd)
    os.unlink(scratch)


def check_plot_path(path: str, force: bool) -> None:
    """Raise :class:`PiezocrawlError` if ``--plot path`` cannot be written.

    Checked before any computation: the extension must be one matplotlib
    writes, the directory must exist and be writable, and an existing file is
    only replaced with ``--force``.
    """
    target = Path(path)
    suffix = target.suffix.lower().lstrip(".")
    formats = _plot_formats()
    if suffix not in formats:
        raise PiezocrawlError(
            f"--plot: unsupported file type {target.suffix or '(none)'!r} in {path}; "
            f"allowed: {', '.join('.' + f for f in formats)}"
        )
    if target.is_dir():
        raise PiezocrawlError(f"--plot: {path} is a directory, not a file")
    directory = target.parent
    if not directory.is_dir():
        raise PiezocrawlError(f"--plot: cannot write {path}: directory {directory} does not exist")
    if target.exists() and not force:
        raise PiezocrawlError(f"--plot: {path} exists; pass --force to overwrite it")
    _probe_writable_dir(directory, "--plot", path)


def check_out_dir(path: str) -> None:
    """Raise :class:`PiezocrawlError` if the directory ``--out path`` cannot be created.

    The nearest existing ancestor must be a writable directory; an existing
    ``path`` must be a directory (whether it may be overwritten is the
    command's own rule).
    """
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise PiezocrawlError(f"--out: {path} is a file, not a directory")
    ancestor = target
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise PiezocrawlError(f"--out: cannot create {path}: {ancestor} is not a directory")
    _probe_writable_dir(ancestor, "--out", path, verb="create")


def _check_paths(args) -> None:
    """Every input and output path of the command, checked before it computes anything."""
    gait = getattr(args, "gait", None)
    if gait:
        _check_text_file(gait, "--gait", "TOML or CSV")
    if getattr(args, "plot", None):
        check_plot_path(args.plot, getattr(args, "force", False))
    if getattr(args, "out", None):
        check_out_dir(args.out)


# ------------------------------------------------------------------------------ shape
def _save_figure(path: str, make, force: bool) -> None:
    """Write a figure (format from its extension); replace a file only with --force."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    target = Path(path)
    if target.exists() and not force:
        raise PiezocrawlError(f"--plot: {path} exists; pass --force to overwrite it")
    fig = make()
    fig.savefig(target, dpi=150)
    plt.close(fig)


def _volt_list(text: str, option: str) -> list[float]:
    """Comma-separated voltages in V, each a plain number or with a unit (``300 V``, ``1kV``),
    as robot and gait files take them; an empty string is the empty list (a robot
    without actuators)."""
    if not text.strip():
        return []
    volts = []
    for k, item in enumerate(text.split(",")):
        try:
            volts.append(float(item))
            continue
        except ValueError:
            pass
        try:
            volts.append(to_si(item, "V"))
        except ValueError as exc:
            raise PiezocrawlError(
                f"{option}: value {k + 1} ({item.strip()!r}): expected volts, a plain number "
                f"(300) or with a unit (300V, 1kV), comma-separated; {exc}"
            ) from None
    return volts


def _mass(text: str) -> tuple[float, float]:
    try:
        x_mm, grams = text.split(":")
        return float(x_mm) * 1e-3, float(grams) * 1e-3
    except ValueError:
        raise PiezocrawlError(f"--mass: expected X_MM:GRAMS, got {text!r}") from None


def _check_masses(robot, texts: Sequence[str]) -> list[tuple[float, float]]:
    """The ``--mass`` options as (m, kg), checked in the units they were typed in (mm, g).

    The solver checks the same rule (on the strip within 1e-9 of its length, mass >= 0),
    but in SI and under the API's name ``masses[k]``, which a CLI user never typed.
    """
    edges = robot.table.edges
    lo, hi = float(edges[0]), float(edges[-1])
    tol = 1e-9 * (hi - lo)
    out = []
    for text in texts:
        position, mass = _mass(text)
        if not (np.isfinite(position) and lo - tol <= position <= hi + tol):
            raise PiezocrawlError(
                f"--mass {text}: position out of range: allowed {lo * 1e3:g} .. "
                f"{hi * 1e3:g} mm (along the strip, from its centre), got {position * 1e3:g} mm"
            )
        if not (np.isfinite(mass) and mass >= 0):
            raise PiezocrawlError(
                f"--mass {text}: mass out of range: allowed >= 0 g, got {mass * 1e3:g} g"
            )
        out.append((position, mass))
    return out


def cmd_shape(args) -> int:
    from .asymmetry import asymmetry_of
    from .solver import solve

    robot = _robot_from_args(args)
    volts, model_volts = args.volts, args.model_volts
    if robot.n_actuators == 0:
        # nothing to drive: physical and model voltages are the same empty list
        # (and a passive-only robot need not define the model voltages' reference type)
        given = [v for v in (volts, model_volts) if v is not None and v.strip()]
        if given:
            option = "--volts" if volts is not None and volts.strip() else "--model-volts"
            raise PiezocrawlError(
                f"{option}: robot {robot.name!r} has no actuators (passive strips only); "
                "give no voltages"
            )
        volts, model_volts = "", None
    if (volts is None) == (model_volts is None):
        raise PiezocrawlError(
            f"shape: give --volts (physical) or --model-volts, {robot.n_actuators} values"
        )
    eq = solve(
        robot,
        _volt_list(volts, "--volts") if volts is not None else None,
        model_voltages=(
            _volt_list(model_volts, "--model-volts") if model_volts is not None else None
        ),
        masses=_check_masses(robot, args.mass),
        g=0.0 if args.no_gravity else args.g,
        clamp=args.clamp,
        allow_out_of_rating=args.allow_out_of_rating,
    )
    summary = eq.summary()
    # the seesaw formula needs actuators (and its reference type); the exact
    # halves are in the summary either way
    asym = asymmetry_of(eq) if eq.g > 0 and robot.n_actuators else None
    summary["asymmetry"] = asym.summary() if asym is not None else None
    if args.plot:
        _save_figure(
            args.plot,
            lambda: __import__("piezocrawl.plotting", fromlist=["x"]).plot_equilibrium(eq),
            args.force,
        )
    if args.json:
        _print_json(summary)
        return 0
    mm = 1e3  # printed lengths in mm, forces in mN
    print(f"robot {robot.name}: {eq.message}")
    # round-off thresholds in the printed units: lengths against the strip, forces
    # against the largest force the result holds (the weight is 0 at g = 0, where a
    # clamp's couple over the length is the scale)
    length = robot.total_length
    clamps = eq.clamp_reactions
    force_scale = max(
        [eq.weight]
        + [abs(c.force) for c in eq.contacts]
        + [abs(r.force) for r in clamps]
        + [abs(r.moment) / length for r in clamps]
    )
    length_noise = ROUND_OFF * length * mm
    force_noise = ROUND_OFF * force_scale * mm
    moment_noise = ROUND_OFF * force_scale * length * mm

    def mm_text(value: float, decimals: int) -> str:
        return format_number(value * mm, decimals, length_noise)

    def mn_text(value: float, decimals: int) -> str:
        return format_number(value * mm, decimals, force_noise)

    rows = [
        [
            c.kind,
            mm_text(c.x_start, 3),
            mm_text(c.x_end, 3) if c.kind == "flat" else "-",
            mn_text(c.force, 4),
        ]
        for c in eq.contacts
    ]
    print(format_table(["contact", "from (mm)", "to (mm)", "force (mN)"], rows))
    if robot.n_actuators:
        forces = ", ".join(mn_text(f, 3) for f in eq.actuator_contact_force)
        print(f"  contact force per actuator (mN): {forces}")
    for r in clamps:
        print(
            f"  clamp {r.side}: force {mn_text(r.force, 4)} mN (up), couple "
            f"{format_number(r.moment * mm, 4, moment_noise)} mN m "
            "(counterclockwise on the strip)"
        )
    print(
        f"  max height {mm_text(eq.max_height, 3)} mm at {mm_text(eq.max_height_position, 2)} mm"
    )
    left, right = eq.end_clearance
    print(
        f"  end clearance {mm_text(left, 4)} / {mm_text(right, 4)} mm, "
        f"contraction {mm_text(eq.contraction, 4)} mm"
    )
    if asym is not None:
        lh, rh = asym.left_half, asym.right_half
        line = f"  ground force left / right half: {mn_text(lh, 3)} / {mn_text(rh, 3)} mN"
        if asym.formula_ratio_paper is not None and asym.raised_end is not None:
            exact = 100 * asym.exact_ratio
            line += (
                f"; {asym.raised_end} end raised: exact asymmetry {exact:.2f} %, "
                f"seesaw formula {100 * asym.formula_ratio_paper:.2f} % (paper's "
                f"F_g,R) / {100 * asym.formula_ratio_right_half:.2f} % (far half)"
            )
        print(line)
    return 0


# ------------------------------------------------------------------------------ gait
def cmd_gait(args) -> int:
    import sys
    import warnings

    from .gait import load_gait, simulate_gait

    robot = _robot_from_args(args)
    gait = load_gait(robot, args.gait, allow_out_of_rating=args.allow_out_of_rating)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # they are in the result
        res = simulate_gait(
            robot,
            gait,
            cycles=args.cycles,
            mode=args.mode,
            mu=args.mu,
            mu_static=args.mu_static,
            incline_deg=args.incline_deg,
            step_time=args.step_time,
            substeps=args.substeps,
            tolerance=None if args.fixed_substeps else args.tolerance_um * 1e-6,
            allow_out_of_rating=args.allow_out_of_rating,
            progress=not args.no_progress and sys.stderr.isatty(),
        )
    if args.plot:
        from .plotting import plot_gait

        _save_figure(args.plot, lambda: plot_gait(res), args.force)
    summary = res.summary()
    if args.json:
        _print_json(summary)
        return 0

    def mm(value: float, digits: int = 4) -> str:
        # round first: round-off below the printed digits prints as 0, never -0.0000
        return f"{round(value * 1e3, digits) + 0.0:.{digits}f}"

    incline = f", {res.incline_deg:g} deg incline" if res.incline_deg else ""
    print(
        f"robot {robot.name}, gait {gait.name}, {res.mode} mode, {res.cycles} cycle(s), "
        f"{res.step_time:g} s per step{incline}"
    )
    if res.steps:
        print(
            "  displacement in each step of the first cycle (mm, +x forward), starting at "
            f"rest in the gait's last state ({gait.labels[-1]}); tips = strip ends, feet = "
            "the outermost ground contact on each side"
        )
        print(
            f"  {'step':<22}{'left tip':>10}{'left foot':>11}{'centre':>10}{'right foot':>11}"
            f"{'right tip':>10}  {'holds':<6}{'its slip':>9}{'max slip':>9}"
        )
    for s in res.steps:
        held = "-" if s.anchor_slip is None else mm(s.anchor_slip)
        print(
            f"  {s.label:<22}{mm(s.left_tip):>10}{mm(s.left_foot):>11}"
            f"{mm(s.centre):>10}{mm(s.right_foot):>11}{mm(s.right_tip):>10}"
            f"  {s.anchor:<6}{held:>9}{mm(s.max_slip):>9}" + (f"  ({s.note})" if s.note else "")
        )
    if res.slides_down:
        where = (
            f"step {len(res.steps) + 1} of the first cycle"
            if res.simulated_cycles == 0
            else f"cycle {res.simulated_cycles + 1}"
        )
        print(f"  the robot slides down the incline in {where}")
    else:
        steady = (
            f"repeats from cycle {res.simulated_cycles}"
            if res.repeats
            else f"the last of {res.cycles} cycle(s) run; not yet seen to repeat"
        )
        print(
            f"  per cycle {mm(res.steady_per_cycle)} mm, speed {mm(res.speed)} mm/s "
            f"(the steady cycle: {steady}); mean over the {res.cycles} cycle(s) run (the "
            f"first starts at rest): {mm(res.per_cycle)} mm per cycle"
        )
    if res.beyond_static_friction:
        # next to the number it qualifies, not only among the warnings at the end
        print(
            "  (ideal anchoring assumes a foot holds, but static friction cannot hold the "
            f"robot at rest on this {res.incline_deg:g} deg incline: see the warning below)"
        )
    tol = summary["substep_tolerance_m"]
    if tol is not None:
        print(
            f"  substeps per step {', '.join(str(s.substeps) for s in res.steps)}: per cycle "
            f"converged to {tol * 1e6:.3g} um (asked {res.substep_tolerance * 1e6:g} um)"
        )
    if res.simulated_cycles < res.cycles and not res.slides_down:
        print(
            f"  simulated {res.simulated_cycles} cycle(s); the others repeat the last one "
            "(same shape and friction state at its start)"
        )
    e = summary["energy_per_cycle_J"]
    if e is None:
        lacking = sorted(
            {
                robot.segments[robot.actuator_indices[k]].type
                for k in range(robot.n_actuators)
                if robot.actuator_type(k).capacitance is None
            }
        )
        tables = " and ".join(f"[actuator_types.{name}]" for name in lacking)
        print(
            f"  energy per cycle: unknown (actuator type {', '.join(lacking)} has no "
            f"capacitance: give capacitance, or capacitance_per_area and active_area, in "
            f"{tables} of the robot file)"
        )
    else:
        print(f"  energy per cycle: {e * 1e3:.3f} mJ")
    f = res.natural_frequencies
    print(
        f"  natural frequencies: one actuator cantilever "
        f"{f['single_actuator_cantilever']:.1f} Hz, robot free-free "
        f"{f['robot_free_free']:.2f} Hz"
    )
    for w in res.warnings:
        print(f"  warning: {w}")
    return 0


# ------------------------------------------------------------------------------ reproduce
def cmd_reproduce(args) -> int:
    from .reproduce import run

    data = run(
        args.out,
        preset=args.preset or "paper",
        quick=args.quick,
        force=args.force,
        progress=not args.no_progress,
    )
    print(
        f"wrote {len(data['figures'])} figures, report.html, report.md and report.json "
        f"to {args.out}"
    )
    print(data["summary"])
    return 0


# ------------------------------------------------------------------------------ main
class _DefaultsHelpFormatter(argparse.HelpFormatter):
    """Append ``(default: ...)`` to an option's help when the default says something.

    Unlike argparse.ArgumentDefaultsHelpFormatter it leaves out defaults that
    carry no information (None, False, an empty list) and help texts that
    already state their default in words.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.option_strings and "default" not in text and _informative(action.default):
            text += " (default: %(default)s)"
        return text


def _informative(default) -> bool:
    # identity, not equality: 0 and 0.0 are real defaults, False (a flag) is not
    return not (
        default is None or default is False or default is argparse.SUPPRESS or default == []
    )


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose help shows defaults and whose usage errors are one line;
    sub-command parsers inherit the class."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _DefaultsHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        """Print ``piezocrawl: error: ...`` and a pointer to the help, then exit with 2.

        argparse's own version prints the whole usage block first, which buries
        the one line that says what was wrong; ``--help`` shows the usage.
        """
        self.exit(2, f"piezocrawl: error: {message} (see '{self.prog} --help')\n")

    def add_argument(self, *args, **kwargs):
        action = super().add_argument(*args, **kwargs)
        # argparse prints no line at all for an option without help, so its
        # default would stay hidden
        if action.help is None and action.option_strings and _informative(action.default):
            action.help = "(default: %(default)s)"
        return action


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(
        prog="piezocrawl",
        description="Quasi-static model of piezoelectric inchworm robots (Zheng et al.).",
        epilog="Documentation: docs/cli.md, docs/robot-file.md and docs/gait-file.md "
        "in the source repository.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("laminate", help="section properties: EI, q, gamma, neutral axis")
    _add_robot_args(p)
    p.add_argument("--json", action="store_true", help="print JSON (SI units)")
    p.set_defaults(func=cmd_laminate)

    p = sub.add_parser("shape", help="exact equilibrium shape and contact forces")
    _add_robot_args(p)
    p.add_argument(
        "--volts",
        help="physical voltages, comma-separated, in V unless a unit is given, e.g. "
        "300,300,1000,300,300 or 300V,300V,1kV,300V,300V",
    )
    p.add_argument(
        "--model-volts", help="the paper's P2-equivalent model voltages instead (same form)"
    )
    p.add_argument(
        "--mass",
        action="append",
        default=[],
        metavar="X_MM:GRAMS",
        help="extra point mass at X_MM from the centre, e.g. --mass -250:5 (repeatable)",
    )
    gravity = p.add_mutually_exclusive_group()
    gravity.add_argument(
        "--no-gravity", action="store_true", help="rest position in the limit of vanishing gravity"
    )
    gravity.add_argument(
        "--g",
        type=float,
        metavar="M_S2",
        help="gravitational acceleration in m/s^2, not a factor (default: the robot's, "
        "9.8 in the presets)",
    )
    p.add_argument(
        "--clamp",
        choices=["left", "right", "both"],
        help="hold that end flat at y = 0 (the paper's clamped-actuator set-ups); the clamp's "
        "force and couple are reported",
    )
    _add_output_args(p, "save the shape and contact forces")
    p.set_defaults(func=cmd_shape)

    p = sub.add_parser("gait", help="quasi-static inchworm motion per step and cycle")
    _add_robot_args(p)
    p.add_argument(
        "--gait",
        default="forward",
        help="forward, backward (the paper's cycle) or a TOML/CSV gait file",
    )
    p.add_argument("--cycles", type=int, default=5)
    p.add_argument(
        "--step-time",
        type=float,
        default=None,
        help="seconds per step (default: the robot's drive.step_time)",
    )
    p.add_argument("--mu", type=float, default=0.3, help="kinetic friction coefficient")
    p.add_argument(
        "--mu-static",
        type=float,
        default=None,
        help="static friction coefficient, >= --mu (default: same as --mu)",
    )
    p.add_argument(
        "--incline-deg", type=float, default=0.0, help="ground slope, degrees; +x points uphill"
    )
    p.add_argument(
        "--mode",
        choices=("coulomb", "ideal"),
        default="coulomb",
        help="Coulomb friction on the exact contact forces, or the paper's "
        "ideal anchoring (the raised side's outermost ground contact holds)",
    )
    p.add_argument(
        "--substeps",
        type=int,
        default=12,
        help="voltage ramp substeps per step, refined from there (exactly these with "
        "--fixed-substeps)",
    )
    p.add_argument(
        "--tolerance-um",
        type=float,
        default=0.5,
        help="refine the substeps until the motion per cycle changes by less than this (um)",
    )
    p.add_argument(
        "--fixed-substeps", action="store_true", help="use --substeps as given, no refinement"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    _add_output_args(p, "trajectory and the shape at each step")
    p.set_defaults(func=cmd_gait)

    p = sub.add_parser(
        "reproduce",
        help="every model figure and number of the paper, beside ours, as PNGs and an HTML report",
    )
    p.add_argument(
        "--out", required=True, metavar="DIR", help="directory for the figures and reports"
    )
    p.add_argument(
        "--preset",
        choices=PRESETS,
        default="paper",
        help="robot of the figures (the claims table shows both presets)",
    )
    p.add_argument("--quick", action="store_true", help="coarser sweeps (under 20 s)")
    p.add_argument("--force", action="store_true", help="overwrite a non-empty DIR")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_reproduce)
    return parser


# A value as users type it that argparse would take for an option: a negative
# number, or a list or pair starting with one (-100,300,...  -250:5  -1e3).
_NEGATIVE_VALUE = re.compile(r"-(\d|\.\d|inf\b|nan\b)", re.IGNORECASE)


def _value_options(parser: argparse.ArgumentParser) -> dict[str, list[str]]:
    """Option strings that take a value, per sub-command ('' for the top level)."""

    def taking(p: argparse.ArgumentParser) -> list[str]:
        return [
            opt for a in p._actions if a.nargs != 0 and a.option_strings for opt in a.option_strings
        ]

    out = {"": taking(parser)}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out[name] = taking(sub)
    return out


def join_negative_values(argv: Sequence[str], parser: argparse.ArgumentParser) -> list[str]:
    """Rewrite ``--opt -100,300`` as ``--opt=-100,300`` for every value-taking option.

    argparse treats a token starting with ``-`` as an option unless it is a
    plain negative number, so ``--volts -100,300,0,0,0`` and ``--mass -250:5``
    failed with "expected one argument". Abbreviated options (``--vol``) are
    resolved as argparse would: a unique prefix of a value-taking option.
    """
    options = _value_options(parser)
    current = options[""]
    out: list[str] = []
    tokens = list(argv)
    i = 0
    while i < len(tokens):
        token = tokens[i]
        out.append(token)
        if token == "--":
            out.extend(tokens[i + 1 :])
            break
        if token in options and token != "" and current is options[""]:
            current = options[token]
        elif (
            token.startswith("--")
            and "=" not in token
            and i + 1 < len(tokens)
            and _NEGATIVE_VALUE.match(tokens[i + 1])
        ):
            matches = [o for o in current if o == token] or [
                o for o in current if o.startswith(token)
            ]
            if len(matches) == 1:
                out[-1] = f"{token}={tokens[i + 1]}"
                i += 1
        i += 1
    return out


def _one_line_warnings(previous):
    """A ``warnings.showwarning`` for the CLI: the package's own warnings as ``warning: ...``.

    Python's default format shows the module path and source line that raised the
    warning, which says nothing to someone who only wrote a robot file. Other
    categories (a library's DeprecationWarning) go to ``previous`` as before.
    """

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, PlausibilityWarning):
            print(f"warning: {message}", file=sys.stderr if file is None else file)
        else:
            previous(message, category, filename, lineno, file, line)

    return show


def _subparser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices[command]
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    # catch_warnings restores showwarning on the way out: a Python caller of
    # main() (or of anything else) keeps the normal warnings
    with warnings.catch_warnings():
        warnings.showwarning = _one_line_warnings(warnings.showwarning)
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    raw = sys.argv[1:] if argv is None else argv
    args, unknown = parser.parse_known_args(join_negative_values(raw, parser))
    if unknown:
        # the top-level parser would report them and point at its own --help; the
        # options that do exist are the sub-command's
        _subparser(parser, args.command).error(f"unrecognized arguments: {' '.join(unknown)}")
    try:
        _check_paths(args)
        code = args.func(args)
        sys.stdout.flush()
        return code
    except PiezocrawlError as exc:
        print(f"piezocrawl: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader went away (``piezocrawl ... | head``): stop quietly, and keep
        # the interpreter's final flush from complaining on stderr
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
