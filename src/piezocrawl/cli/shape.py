"""``piezocrawl shape``: the exact equilibrium shape and its contact forces."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, PiezocrawlError
from ..units import to_si
from .files import check_text_file, save_figure
from .format import ROUND_OFF, format_number, format_table, print_json
from .options import add_output_args, add_robot_args, robot_from_args
from .parser import Parser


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


def _residual_curvature(robot, text: str):
    """``robot`` with ``--residual-curvature K1,...,Kn`` (1/m, one per segment)."""
    option = "--residual-curvature"
    items = [item.strip() for item in text.split(",")] if text.strip() else []
    n = len(robot.segments)
    if len(items) != n:
        raise PiezocrawlError(
            f"{option}: expected {n} values in 1/m (one per segment of {robot.name!r}, "
            f"left to right), got {len(items)}"
        )
    values = []
    for k, item in enumerate(items):
        try:
            values.append(float(item))
        except ValueError:
            raise PiezocrawlError(
                f"{option}: value {k + 1} ({item!r}): expected a number in 1/m "
                "(positive = concave up), comma-separated"
            ) from None
    try:
        return robot.with_residual_curvature(values)
    except PiezocrawlError as exc:
        raise PiezocrawlError(f"{option}: {exc}") from None


def _mass(text: str) -> tuple[float, float]:
    """``X_MM:GRAMS`` as (position in m, mass in kg)."""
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
    """Solve the equilibrium of ``args`` and print its shape and contact forces."""
    from ..asymmetry import asymmetry_of

    robot = robot_from_args(args)
    if args.residual_curvature is not None:
        robot = _residual_curvature(robot, args.residual_curvature)
    eq = _solve(robot, args)
    summary = eq.summary()
    # the seesaw formula needs actuators (and its reference type); the exact
    # halves are in the summary either way
    asym = asymmetry_of(eq) if eq.g > 0 and robot.n_actuators else None
    summary["asymmetry"] = asym.summary() if asym is not None else None
    sens = _sensitivity(robot, eq, args) if args.sensitivity else None
    if sens is not None:
        summary["sensitivity"] = sens.summary()
    if args.plot:
        from ..plotting import plot_equilibrium

        save_figure(args.plot, lambda: plot_equilibrium(eq), args.force)
    if args.json:
        print_json(summary)
        return 0
    _print_shape(robot, eq, asym)
    if sens is not None:
        _print_sensitivity(sens)
    return 0


def _sensitivity(robot, eq, args):
    """:func:`piezocrawl.sensitivity.sensitivity` of the state ``eq`` was solved for."""
    from ..sensitivity import sensitivity

    return sensitivity(
        robot, eq.voltages, masses=_check_masses(robot, args.mass), clamp=args.clamp,
        g=eq.g, allow_out_of_rating=args.allow_out_of_rating, ground=_ground(args),
    )


def _print_sensitivity(result) -> None:
    """One row per parameter: the half forces' derivatives (mN per unit), their error
    estimate and kind, and the anchoring margin."""
    print(f"sensitivity ({result.solves} solves; heavier end: {result.heavier_end}):")
    rows = []
    for p, d, m in zip(result.perturbations, result.derivatives, result.margins, strict=True):
        dl, dr = d.half_forces if d.half_forces is not None else ("-", "-")
        cells = [f"{1e3 * v:.5g}" if v != "-" else v for v in (dl, dr)]
        error = f"{1e3 * d.error:.2g}" if d.error is not None else "-"
        margin = f"{m.value:.6g}" if m is not None and m.value is not None else "-"
        rows.append([p.name, p.unit, *cells, error, d.kind, margin, m.kind if m else "-"])
    headers = [
        "parameter", "unit", "d left (mN/unit)", "d right (mN/unit)", "+- (mN/unit)",
        "derivative", "anchoring margin", "margin",
    ]
    print(format_table(headers, rows))
    for p, m in zip(result.perturbations, result.margins, strict=True):
        if m is not None and m.kind == "none":
            lo, hi = m.searched
            print(f"  {p.name}: no reversal within {lo:g} .. {hi:g} {p.unit}")


def _solve(robot, args):
    """:func:`piezocrawl.solver.solve` with the command's voltages, masses, gravity and
    clamp (looked up at call time, so that a test may replace it)."""
    from ..solver import solve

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
    return solve(
        robot,
        _volt_list(volts, "--volts") if volts is not None else None,
        model_voltages=(
            _volt_list(model_volts, "--model-volts") if model_volts is not None else None
        ),
        masses=_check_masses(robot, args.mass),
        g=0.0 if args.no_gravity else args.g,
        clamp=args.clamp,
        allow_out_of_rating=args.allow_out_of_rating,
        ground=_ground(args),
    )


def foundation_arg(modulus):
    """``--ground-modulus K`` as a :class:`~piezocrawl.ground.Foundation`; a bad ``K``
    is an error that names the flag."""
    from ..ground import Foundation

    try:
        return Foundation(modulus)
    except ConfigError as exc:
        raise ConfigError(f"--ground-modulus {modulus}: {exc}") from None


def _ground(args):
    """``--platforms``, ``--ground FILE`` or ``--ground-modulus`` as the solver's ground
    (None: flat)."""
    from ..ground import load_profile, parse_platforms

    if getattr(args, "ground_modulus", None) is not None:
        return foundation_arg(args.ground_modulus)
    if getattr(args, "platforms", None) is not None:
        try:
            return parse_platforms(args.platforms)
        except ConfigError as exc:
            message = str(exc)
            if not message.startswith("--platforms"):
                message = f"--platforms {args.platforms}: {message}"
            raise ConfigError(message) from None
    path = getattr(args, "ground", None)
    if path is None:
        return None
    if not Path(path).is_file():
        raise ConfigError(f"--ground: no such file: {path} (a CSV of x_mm,height_mm)")
    check_text_file(path, "--ground", "CSV")
    return load_profile(path)


@dataclass(frozen=True)
class _Printed:
    """Lengths in mm and forces in mN as printed, with round-off of zero shown as 0.

    The round-off thresholds are in the printed units: lengths against the strip,
    forces against the largest force the result holds (the weight is 0 at g = 0,
    where a clamp's couple over the length is the scale).
    """

    length_noise_mm: float
    force_noise_mN: float
    moment_noise_mNm: float

    @classmethod
    def of(cls, robot, eq) -> _Printed:
        """The thresholds for the equilibrium ``eq`` of ``robot``."""
        length = robot.total_length
        clamps = eq.clamp_reactions
        force_scale = max(
            [eq.weight]
            + [abs(c.force) for c in eq.contacts]
            + [abs(r.force) for r in clamps]
            + [abs(r.moment) / length for r in clamps]
        )
        return cls(
            ROUND_OFF * length * 1e3,
            ROUND_OFF * force_scale * 1e3,
            ROUND_OFF * force_scale * length * 1e3,
        )

    def mm(self, value: float, decimals: int) -> str:
        """A length in m, printed in mm."""
        return format_number(value * 1e3, decimals, self.length_noise_mm)

    def mn(self, value: float, decimals: int) -> str:
        """A force in N, printed in mN."""
        return format_number(value * 1e3, decimals, self.force_noise_mN)

    def mnm(self, value: float, decimals: int) -> str:
        """A moment in N m, printed in mN m."""
        return format_number(value * 1e3, decimals, self.moment_noise_mNm)


def _print_shape(robot, eq, asym) -> None:
    """The text report: contacts, forces per actuator and clamp, height, clearances."""
    print(f"robot {robot.name}: {eq.message}")
    p = _Printed.of(robot, eq)
    rows = [
        [
            c.kind,
            p.mm(c.x_start, 3),
            p.mm(c.x_end, 3) if c.kind == "flat" else "-",
            p.mn(c.force, 4),
        ]
        for c in eq.contacts
    ]
    print(format_table(["contact", "from (mm)", "to (mm)", "force (mN)"], rows))
    if robot.n_actuators:
        forces = ", ".join(p.mn(f, 3) for f in eq.actuator_contact_force)
        print(f"  contact force per actuator (mN): {forces}")
    if eq.platform_forces is not None:
        print(f"  force on each platform (mN): {', '.join(p.mn(f, 3) for f in eq.platform_forces)}")
    for r in eq.clamp_reactions:
        print(
            f"  clamp {r.side}: force {p.mn(r.force, 4)} mN (up), couple "
            f"{p.mnm(r.moment, 4)} mN m (counterclockwise on the strip)"
        )
    print(f"  max height {p.mm(eq.max_height, 3)} mm at {p.mm(eq.max_height_position, 2)} mm")
    left, right = eq.end_clearance
    print(
        f"  end clearance {p.mm(left, 4)} / {p.mm(right, 4)} mm, "
        f"contraction {p.mm(eq.contraction, 4)} mm"
    )
    if asym is not None:
        print(_asymmetry_line(asym, p))


def _asymmetry_line(asym, p: _Printed) -> str:
    """The ground force on each half, and beside it the seesaw formula's asymmetry."""
    lh, rh = asym.left_half, asym.right_half
    line = f"  ground force left / right half: {p.mn(lh, 3)} / {p.mn(rh, 3)} mN"
    if asym.formula_ratio_paper is not None and asym.raised_end is not None:
        exact = 100 * asym.exact_ratio
        line += (
            f"; {asym.raised_end} end raised: exact asymmetry {exact:.2f} %, "
            f"seesaw formula {100 * asym.formula_ratio_paper:.2f} % (paper's "
            f"F_g,R) / {100 * asym.formula_ratio_right_half:.2f} % (far half)"
        )
    return line


def add_command(parser: Parser) -> None:
    """The ``piezocrawl shape`` sub-command and its options."""
    p = parser.add_command("shape", help="exact equilibrium shape and contact forces")
    add_robot_args(p)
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
    p.add_argument(
        "--residual-curvature",
        metavar="K1,...,KN",
        help="residual (fabrication) curvature of each segment in 1/m, comma-separated, "
        "positive = concave up like a positive P2 voltage (replaces the robot file's)",
    )
    p.add_argument(
        "--sensitivity",
        action="store_true",
        help="derivatives of the ground forces with respect to each imperfection "
        "(residual curvature, mass placement, a ground step at the centre or the "
        "foundation modulus) and the smallest change that reverses "
        "which end carries more (piezocrawl.sensitivity); JSON key 'sensitivity'",
    )
    ground = p.add_mutually_exclusive_group()
    ground.add_argument(
        "--platforms",
        metavar="START_MM:END_MM[:STIFFNESS_N_PER_M],...",
        help="rigid flat platforms (or scales on springs) from the centre, gaps between "
        "them, e.g. -245:-155,-145:-55,-45:45,55:145,155:245 (the paper's rig)",
    )
    ground.add_argument(
        "--ground",
        metavar="FILE",
        help="a piecewise-linear ground: a CSV of x_mm,height_mm (steps: two rows at one x)",
    )
    ground.add_argument(
        "--ground-modulus",
        type=float,
        metavar="K",
        help="a compliant (tensionless Winkler) ground of modulus K in N/m^3 (pressure per "
        "penetration), solved on a mesh with a reported error bound",
    )
    add_output_args(p, "save the shape and contact forces")
    p.set_defaults(func=cmd_shape)
