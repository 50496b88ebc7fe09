"""Results of the contact solver: :class:`Contact`, :class:`ClampReaction` and
:class:`Equilibrium` (docs/model.md, section 4). :func:`piezocrawl.solver.solve`
computes them; this module only describes and measures a solution.

Why this module is long: :class:`Equilibrium` is one idea, a result with its
derived quantities as properties (SciPy's ``OptimizeResult`` and ``solve_bvp``
result, scikit-fem's one idea per file): the shape, geometry (heights, lift-off,
contraction), forces per contact, actuator and half, the balance sums behind the
certificate and the JSON summary. The status codes and the certificate live beside
it because they are its fields, and the contacts are built here from a solved
topology (:func:`ground_contacts`) because a :class:`Contact` is what they build. The
result keeps its solution as coefficient arrays (:attr:`Equilibrium.pieces`) and
evaluates what sweeps and gaits ask of every result (heights at a few points, the
highest point, horizontal positions) from them directly: the scipy PPoly objects
are built only on first access, since building them cost more than those numbers.

>>> from piezocrawl import load_robot, solve
>>> eq = solve(load_robot("paper"), [300, 300, 1000, 300, 300])
>>> [round(c.x_start * 1e3, 2) for c in eq.contacts]
[-141.92, 141.92]
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from dataclasses import dataclass
from enum import IntEnum, StrEnum
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from scipy.interpolate import PPoly

from ._beam import CLAMPED, FLAT, POINT, TIP, Feature, PieceTable, certified_rows
from .ground import Platforms, Profile
from .robot import Robot

if TYPE_CHECKING:
    from ._limit import LimitCase

ClampSpec = str | None  # None, "left", "right" or "both"

_GAUSS16 = np.polynomial.legendre.leggauss(16)  # computed once: it is not cheap

PRUNE_MARGIN = 1e-9
"""Relative to the heights and slopes of a piece: the highest-point search skips a
piece whose bound on y stays below the highest breakpoint by more than this much of
(|highest breakpoint| + slope bound x width). The bound takes each end's height from
the piece on its right, which the exact solution's continuity makes equal to round-off
(~1e-16 of those scales), so the margin only guards that."""

ON_BOUNDARY = 1e-12
"""Absolute, m: :meth:`Equilibrium.force_in` counts a point force this close to a
boundary of its stretch as on it. Positions of order 0.1 m carry round-off of ~1e-17 m
and a segment edge computed two ways agrees to ~1e-16 m; no two contacts of a certified
solution are that close (their gap is at least 1e-6 of the length)."""

BALANCE_TOLERANCE = 1e-9
"""Largest :attr:`Equilibrium.force_balance_error` and
:attr:`Equilibrium.moment_balance_error` of a certified (``success=True``) solution.
Exact solutions reach ~1e-14; the margin covers ill-conditioned contact layouts."""


class SolveStatus(IntEnum):
    """:attr:`Equilibrium.status` codes (SciPy's ``OptimizeResult`` contract); their
    standard messages are :data:`STATUS_MESSAGES`."""

    CERTIFIED = 0
    BALANCE = 1
    COMPLEMENTARITY = 2
    NO_CONVERGENCE = 3
    REST_WITHOUT_GRAVITY = 4


STATUS_MESSAGES = {
    SolveStatus.CERTIFIED: "exact piecewise-polynomial solution; complementarity and "
    "balance verified",
    SolveStatus.BALANCE: "not certified: an exact solution passed the complementarity "
    "checks but its force or moment balance error is above BALANCE_TOLERANCE",
    SolveStatus.COMPLEMENTARITY: "not certified: exact solutions were found, but none "
    "passed the complementarity checks (y >= 0, contact forces >= 0) within the budget",
    SolveStatus.NO_CONVERGENCE: "not certified: Newton converged on no contact topology",
    SolveStatus.REST_WITHOUT_GRAVITY: "no gravity: rest position taken as the limit of "
    "vanishing gravity (free shape on the supporting line under the centre of mass)",
}
"""The standard message of every :class:`SolveStatus`. ``Equilibrium.message`` starts
with it; a failure's adds in parentheses what failed from each start topology."""

SUCCESS_STATUSES = frozenset({SolveStatus.CERTIFIED, SolveStatus.REST_WITHOUT_GRAVITY})
"""The statuses of a solution (``success=True``); every other status is a failure."""


class ContactKind(StrEnum):
    """Kinds of ground contact; a ``str``, so ``c.kind == "flat"`` and JSON keep working."""

    FLAT = "flat"
    """An interval lying on the ground."""
    POINT = "point"
    """An isolated touch point."""
    TIP = "tip"
    """An end of the strip touching the ground."""


@dataclass(frozen=True)
class Certificate:
    """What :func:`piezocrawl.solve` checked before it called a solution certified.

    ``success`` requires every complementarity check of the exact solution to pass
    and both balance errors to be at most :data:`BALANCE_TOLERANCE`. The checks (their
    tolerances: :class:`piezocrawl._topology.Tolerances`) are:

    * no penetration: ``min_height_m >= -1e-13 length`` (round-off of the quartics);
    * no pull: ``min_point_force_N >= -1e-10`` of the force scale (the weight; without
      gravity the force the natural curvature makes over the length);
    * contacts apart: neighbouring contacts at least 1e-6 length apart;
    * no junction under a flat region: -EI kappa0 is the same (to 1e-9 of the moment
      scale) on every piece a flat region covers (the ground applies no point moment);
    * no moment at a free end: a flat region that reaches an unclamped end has
      -EI kappa0 = 0 there (to the same 1e-9), since a free end carries M = 0.

    The fields below record the two measured margins and the balance errors; the
    other three checks are pass/fail and leave no field (a certified solution passed
    them all).
    """

    force_balance_error: float
    """|sum of vertical forces| / sum of their magnitudes."""
    moment_balance_error: float
    """|sum of moments about the centre| / (force scale x length + couples)."""
    min_height_m: float
    """Lowest height of the exact solution, m (0 where it touches; round-off below); on
    platforms or a profile (``solve(..., ground=)``) the least height above the ground,
    over the stretches that have ground."""
    min_point_force_N: float | None
    """Smallest ground point force (touch points, tips, flat edges), N; None if none."""


@dataclass(frozen=True)
class Contact:
    """One connected piece of the contact set."""

    kind: ContactKind
    """'flat' (an interval lying on the ground), 'point' (an isolated touch point) or
    'tip' (an end of the strip touching the ground): a :class:`ContactKind`."""
    x_start: float
    """Start along the strip, m from the centre (= x_end for points and tips)."""
    x_end: float
    force: float
    """Total ground force on this contact, N (whole width): the distributed part plus
    the point forces at its edges."""
    distributed_force: float = 0.0
    """Part carried as a force density over a flat region (q g plus payloads on it, but
    not one on a clamped end: the clamp carries that), N."""
    edge_forces: tuple[float, float] = (0.0, 0.0)
    """Point forces at the start and end of a flat region (the lift-off points), N."""
    force_per_width: float = 0.0
    """``force`` divided by the robot width, N/m."""

    @property
    def length(self) -> float:
        return self.x_end - self.x_start


@dataclass(frozen=True)
class ClampReaction:
    """What a clamp does to the strip it holds at y = y' = 0 (whole width, SI).

    Free-body of the strip at its end: nothing lies beyond it, so at a left clamp
    ``bending_moment`` = M(x0+) = -``moment``, at a right clamp M(x1-) = +``moment``.
    A flat region reaching the clamp has no shear (the clamp carries no force there
    except a payload sitting on it) and M = -EI kappa0, so the clamp holds the couple
    EI kappa0 on the left (paper Sec. V-A: "not including the force exerted by the
    clamp"). A payload exactly at a clamped end is carried by the clamp.
    """

    side: str
    """'left' or 'right'."""
    force: float
    """Vertical force of the clamp on the strip, N, positive up (negative: it pulls)."""
    moment: float
    """Couple the clamp applies to the strip, N m, positive counterclockwise (x to the
    right, y up): what enters the moment balance."""
    bending_moment: float = 0.0
    """Bending moment M = EI (y'' - kappa0) in the strip at the clamp, N m (the sign of
    :meth:`Equilibrium.moment`: positive when bent more concave up than its natural
    shape)."""
    position: float = 0.0
    """Where it holds the strip, m from the centre (the end)."""


@dataclass(frozen=True, repr=False)
class Equilibrium:
    """Quasi-static equilibrium of a robot on the ground. SI units; x from the centre.

    Follows SciPy's ``OptimizeResult`` contract: ``success``, an integer ``status``
    (:class:`SolveStatus`) with a standard message (:data:`STATUS_MESSAGES`),
    ``message``, what the search did (``iterations`` alias ``nit``,
    ``topologies_tried``) and the ``certificate`` it checked.

    ======  =====================  ========  ==========================================
    status  name                   success   meaning
    ======  =====================  ========  ==========================================
    0       CERTIFIED              True      exact solution, complementarity and balance
                                             verified
    1       BALANCE                False     complementarity holds, balance error above
                                             :data:`BALANCE_TOLERANCE`
    2       COMPLEMENTARITY        False     exact solutions found, none passed the
                                             checks within the search budget
    3       NO_CONVERGENCE         False     Newton converged on no topology
    4       REST_WITHOUT_GRAVITY   True      g = 0, no clamp: rest position as the limit
                                             of vanishing gravity (all forces zero)
    ======  =====================  ========  ==========================================
    """

    robot: Robot
    voltages: np.ndarray
    """Physical voltages, V."""
    model_voltages: np.ndarray
    """The paper's P2-equivalent model voltages, V."""
    g: float
    """Gravitational acceleration used, m/s^2."""
    clamp: ClampSpec
    contacts: tuple[Contact, ...]
    """Ground contacts, left to right (the clamps are not among them)."""
    clamp_reactions: tuple[ClampReaction, ...]
    """One per clamped end, left first; empty without a clamp."""
    pieces: tuple[np.ndarray, np.ndarray, np.ndarray]
    """The exact solution's polynomials as arrays: ``(breaks, y_coefficients,
    moment_coefficients)``, PPoly layout (coefficients highest power first, one column
    per piece, in powers of x - breaks[k]); :attr:`shape` and :attr:`moment_poly` are
    built from them on first access (:func:`piezocrawl._beam.shape_pieces`)."""
    success: bool
    message: str
    iterations: int = 0
    """Newton iterations, summed over every start the search tried (failed starts
    included): those of each topology whose exact conditions were solved; Newton runs
    that failed are not counted. 0 for the rest position without gravity."""
    topology: tuple[Feature, ...] = ()
    """The solved contact topology (what :func:`piezocrawl.solver.warm_start` reuses)."""
    payloads: tuple[tuple[float, float], ...] = ()
    """(position, mass) of every point mass, robot payloads and extra masses, at the
    position the beam carries it (masses within 1e-9 of the length of a segment edge,
    an end or each other share that place)."""
    status: int = SolveStatus.CERTIFIED
    """A :class:`SolveStatus` code (table above); it must agree with ``success``
    (:data:`SUCCESS_STATUSES`), so a failure names its status."""
    topologies_tried: int = 0
    """Contact topologies the search solved or tried, over every start."""
    certificate: Certificate | None = None
    """What was checked. On a status-1 failure, the certificate of the exact solution
    closest to balance (that solution itself is not returned); None for statuses 2
    and 3, where no solution passed the complementarity checks."""
    limit: LimitCase | None = None
    """None for an exact solution of the problem as given. Otherwise the search found
    none and this is the certified solution of the problem's *limit case*
    (:class:`piezocrawl._limit.LimitCase`): the problem with junctions dropped whose
    bumps would be lower than ``limit.height_limit`` (1 nm), at ``limit.junctions``
    (m); ``limit.bump_height`` (m) bounds the shape error where the strip lies flat
    across them and ``limit.force_shift`` (N) estimates the contact-force error either
    side. ``success`` stays True, the certificate is the limit problem's and the
    message says so; it is returned only where the limit's flats cover every piece
    whose curvature it changed and every dropped junction's bump (else the solve
    fails)."""
    ground: object = None
    """The ground it stands on: None for the rigid flat one, else the
    :class:`~piezocrawl.ground.Platforms` or :class:`~piezocrawl.ground.Profile` given."""
    platform_forces: tuple[float, ...] | None = None
    """On :class:`~piezocrawl.ground.Platforms`: the total ground force on each platform,
    N (whole width: what each scale shows), in the platforms' order; None otherwise."""
    platform_heights: tuple[float, ...] | None = None
    """On platforms: the height of each platform's top, m (a spring-mounted one's
    sunk by its force over its stiffness); None otherwise."""
    spring_residual: float | None = None
    """On spring-mounted platforms: max |k (height - h) - F| over them, N, where the
    outer iteration stopped (below 1e-9 of the weight when certified); None otherwise."""

    @cached_property
    def shape(self) -> PPoly:
        """y(x), piecewise quartic (scipy PPoly): the exact solution of the beam model
        (built from :attr:`pieces` on first access)."""
        breaks, ycoef, _ = self.pieces
        return _ppoly(ycoef, breaks)

    @cached_property
    def moment_poly(self) -> PPoly:
        """Bending moment M(x) = EI (y'' - kappa0), N m (scipy PPoly, built from
        :attr:`pieces` on first access)."""
        breaks, _, mcoef = self.pieces
        return _ppoly(mcoef, breaks)

    def __getstate__(self) -> dict:
        """The fields only: what is built on first access (the PPoly objects, the
        horizontal-projection table) is rebuilt after unpickling, so a pickled result
        stays small; the fields a lean result builds on first access are built first."""
        if "_lazy" in self.__dict__:
            self.contacts  # noqa: B018 (builds them)
        return {k: v for k, v in self.__dict__.items() if k not in _BUILT_ON_ACCESS}

    def __post_init__(self):
        if bool(self.success) != (SolveStatus(self.status) in SUCCESS_STATUSES):
            raise ValueError(
                f"Equilibrium: success={self.success} contradicts status={int(self.status)} "
                f"({SolveStatus(self.status).name}); a failure needs status 1, 2 or 3"
            )

    @property
    def nit(self) -> int:
        """Newton iterations (SciPy's name for :attr:`iterations`)."""
        return self.iterations

    def __repr__(self) -> str:
        """One readable line: the inputs, the contacts and reactions, the certificate
        (the fields hold arrays and piecewise polynomials nobody wants dumped)."""
        volts = ", ".join(f"{v:g}" for v in self.voltages)
        parts = [f"success={self.success}", f"voltages=[{volts}] V", f"g={self.g:g} m/s^2"]
        if self.clamp is not None:
            parts.append(f"clamp={self.clamp!r}")
        if self.payloads:
            parts.append(f"payloads={len(self.payloads)}")
        if self.limit is not None:
            parts.append("limit case (Equilibrium.limit)")
        if self.success:

            def contact(c: Contact) -> str:
                where = (
                    f"{c.x_start * 1e3:.2f}..{c.x_end * 1e3:.2f} mm"
                    if c.kind == ContactKind.FLAT
                    else f"{c.x_start * 1e3:.2f} mm"
                )
                return f"{c.kind} {where} {c.force:.4g} N"

            shown = [contact(c) for c in self.contacts[:6]]
            if len(self.contacts) > 6:
                shown.append(f"... {len(self.contacts) - 6} more")
            parts.append(f"contacts=[{'; '.join(shown)}]")
            parts += [
                f"clamp {r.side}: {r.force:.4g} N, {r.moment:.4g} N m" for r in self.clamp_reactions
            ]
            parts.append(f"max_height={self.max_height * 1e3:.3f} mm")
            parts.append(f"balance={max(self.force_balance_error, self.moment_balance_error):.1e}")
        else:
            msg = self.message if len(self.message) <= 120 else self.message[:117] + "..."
            parts.append(f"status={int(self.status)}")
            parts.append(f"message={msg!r}")
        return f"Equilibrium({', '.join(parts)})"

    # ------------------------------------------------------------------ the shape
    def height(self, x) -> np.ndarray:
        """y(x), m."""
        return self.shape(np.asarray(x, dtype=float))

    def slope(self, x) -> np.ndarray:
        return self.shape.derivative(1)(np.asarray(x, dtype=float))

    def curvature(self, x) -> np.ndarray:
        return self.shape.derivative(2)(np.asarray(x, dtype=float))

    def moment(self, x) -> np.ndarray:
        """Bending moment M = EI (y'' - kappa0), N m."""
        return self.moment_poly(np.asarray(x, dtype=float))

    def shear(self, x) -> np.ndarray:
        """Shear force V = dM/dx, N."""
        return self.moment_poly.derivative(1)(np.asarray(x, dtype=float))

    @property
    def x_range(self) -> tuple[float, float]:
        breaks = self.pieces[0]
        return float(breaks[0]), float(breaks[-1])

    def grid(self, n: int = 2001) -> np.ndarray:
        """A dense grid along the strip that contains every breakpoint of the solution."""
        lo, hi = self.x_range
        return np.unique(np.concatenate([np.linspace(lo, hi, n), self.pieces[0]]))

    @property
    def x(self) -> np.ndarray:
        return self.grid()

    @property
    def y(self) -> np.ndarray:
        return self.height(self.x)

    # ------------------------------------------------------------------ geometry
    @property
    def max_height(self) -> float:
        return self._max_height()[1]

    @property
    def max_height_position(self) -> float:
        return self._max_height()[0]

    def _max_height(self) -> tuple[float, float]:
        return self._highest

    @cached_property
    def _highest(self) -> tuple[float, float]:
        """(x, y) of the highest point: where y' = 0 inside a piece, or a breakpoint."""
        br, coefs = self._scalar_pieces
        at_breaks = [self._height_at(x) for x in br]
        top = max(at_breaks)
        crit = []
        for k, c in enumerate(coefs):
            w = br[k + 1] - br[k]
            # |y'| <= slope_bound on the piece, so y <= (y0 + y1 + slope_bound w) / 2
            # there: a piece that cannot reach the highest breakpoint holds no higher point
            slope_bound = abs(c[1]) + w * (2 * abs(c[2]) + w * (3 * abs(c[3]) + w * 4 * abs(c[4])))
            reach = 0.5 * (at_breaks[k] + at_breaks[k + 1] + slope_bound * w)
            if reach < top - PRUNE_MARGIN * (abs(top) + slope_bound * w):
                continue
            crit += [br[k] + t for t in _slope_sign_changes(c, w)]
        cand = crit + br
        yv = [self._height_at(x) for x in crit] + at_breaks
        k = max(range(len(yv)), key=yv.__getitem__)  # the first of equal maxima
        return float(cand[k]), float(yv[k])

    @cached_property
    def _quartic_coefficients(self) -> np.ndarray:
        """The y coefficients as quartics, (5, n), highest power first (a result of lower
        order, such as a failure's zero shape, padded with zeros)."""
        yc = self.pieces[1]
        return np.vstack([np.zeros((max(5 - yc.shape[0], 0), yc.shape[1])), yc])

    @cached_property
    def _scalar_pieces(self) -> tuple[list, list]:
        """Breakpoints and each piece's coefficients, lowest power first, as floats."""
        return self.pieces[0].tolist(), self._quartic_coefficients[::-1].T.tolist()

    def _height_at(self, x: float) -> float:
        """y(x) from the coefficients, as ``shape(x)`` evaluates it: the piece whose left
        breakpoint is at or below x (the last one at the right end and beyond), the
        powers of x - breaks[k] summed from the lowest. In floats: a few points cost
        less so than through numpy or a PPoly."""
        br, coefs = self._scalar_pieces
        k = min(max(bisect.bisect_right(br, x) - 1, 0), len(br) - 2)
        s = x - br[k]
        out, z = 0.0, 1.0
        for c in coefs[k]:
            out += c * z
            z *= s
        return out

    @property
    def end_clearance(self) -> tuple[float, float]:
        """Height of the left and right ends above the ground under them, m (on
        platforms, an end over a gap: above the platforms' datum y = 0)."""
        lo, hi = self.x_range
        on = {c.x_start for c in self.contacts if c.kind == ContactKind.TIP} | {
            x for c in self.contacts if c.kind == ContactKind.FLAT for x in (c.x_start, c.x_end)
        }
        return tuple(
            0.0 if x in on else self._height_at(x) - self._ground_height(x) for x in (lo, hi)
        )

    def _ground_height(self, x: float) -> float:
        """The ground's height under ``x``: 0 on the flat ground (and a foundation), the
        profile's, or the (sunk) top of the platform under ``x`` (0 over a gap)."""
        ground = self.ground
        if isinstance(ground, Profile):
            return float(ground(x))
        if isinstance(ground, Platforms):
            tops = self.platform_heights or tuple(p.height for p in ground)
            for platform, top in zip(ground, tops, strict=True):
                if platform.start <= x <= platform.end:
                    return float(top)
        return 0.0

    @property
    def lift_off_points(self) -> np.ndarray:
        """Where the strip leaves the ground: flat-region edges, touch points and tips."""
        pts = []
        lo, hi = self.x_range
        for c in self.contacts:
            if c.kind == ContactKind.FLAT:
                pts += [p for p in (c.x_start, c.x_end) if lo < p < hi]
            else:
                pts.append(c.x_start)
        return np.array(sorted(pts))

    @property
    def suspended_intervals(self) -> list[tuple[float, float]]:
        """Lifted stretches between contacts (and to free ends), m."""
        lo, hi = self.x_range
        spans, cur = [], lo
        for c in self.contacts:
            if c.x_start > cur:
                spans.append((cur, c.x_start))
            cur = max(cur, c.x_end)
        if cur < hi:
            spans.append((cur, hi))
        return spans

    @property
    def suspended_lengths(self) -> np.ndarray:
        return np.array([b - a for a, b in self.suspended_intervals])

    @property
    def suspended_length(self) -> float:
        """Total length off the ground, m (the paper's L_SUS for a clamped set-up)."""
        return float(self.suspended_lengths.sum()) if self.suspended_intervals else 0.0

    @cached_property
    def projection_table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What horizontal positions are computed from: ``(breaks, deficit, slope)``,
        the breakpoints (m), the cumulative horizontal-projection deficit int (1 -
        cos(atan y')) dx from the left end to each (m), and y' of every piece as a
        cubic in x - breaks[k] ((n, 4), highest power first), from the quartics'
        coefficients (``shape.derivative()``'s, without building it: the gait asks for
        horizontal positions at every substep). Each piece's Gauss sum is added node
        after node and the pieces in order: where the solver runs compiled, in one
        compiled call (:func:`piezocrawl._projection_kernel.table`, the same bits). Built
        on first access: a gait's fused friction increment builds the same table inside
        its own compiled call from :attr:`pieces` (~1 us there against ~20 us here)."""
        from . import _beam  # (the module's import names its parts only)

        br = np.ascontiguousarray(self.pieces[0], dtype=float)
        if _beam.compiled():
            from ._projection_kernel import table

            yc = self.pieces[1]  # quartics as they are (a solve's): no padded copy
            if not (yc.shape[0] == 5 and yc.dtype == float and yc.flags.c_contiguous):
                yc = np.ascontiguousarray(self._quartic_coefficients, dtype=float)
            slope, deficit = table(br, yc, _UNIT_NODES, _UNIT_WEIGHTS)
            return br, deficit, slope
        slope = self._slope_coefficients
        return br, np.concatenate([[0.0], np.cumsum(_deficits(slope, np.diff(br)))]), slope

    @cached_property
    def _slope_coefficients(self) -> np.ndarray:
        """y' of every piece as a cubic in x - breaks[k], (n, 4), highest power first
        (``shape.derivative()``'s coefficients, without building either PPoly)."""
        return (self._quartic_coefficients[:4] * _SLOPE_FACTORS).T

    def _deficit(self, x: np.ndarray) -> np.ndarray:
        br, cum, slope = self.projection_table
        x = np.atleast_1d(np.asarray(x, dtype=float))
        k = _piece_index(br, x)
        # beyond an end the end piece's polynomial continues (PPoly's extrapolation)
        return cum[k] + _deficits(slope[k], x - br[k])

    @property
    def contraction(self) -> float:
        """Length of the strip minus its horizontal projection, m.

        The projection is int cos(atan y') ds with x the position along the strip; the
        paper's int (sqrt(1 + y'^2) - 1) dx (:attr:`contraction_arc`) agrees to the
        fourth order in the slope.
        """
        return float(self.projection_table[1][-1])

    @property
    def contraction_arc(self) -> float:
        """The paper's L_x,contract = int (sqrt(1 + y'^2) - 1) dx, m."""
        nodes, weights = _GAUSS16
        total = 0.0
        br = self.pieces[0]
        for a, b in zip(br[:-1], br[1:], strict=True):
            if b <= a:
                continue
            xg = 0.5 * (b - a) * nodes + 0.5 * (a + b)
            yp = self.slope(xg)
            total += 0.5 * (b - a) * float(np.sum(weights * yp**2 / (np.sqrt(1 + yp**2) + 1)))
        return total

    @property
    def contraction_small_slope(self) -> float:
        """1/2 int y'^2 dx: the small-slope contraction (paper Eq. 27), m."""
        sq = self.shape.derivative()
        c = sq.c
        # square of a piecewise cubic, integrated exactly
        total = 0.0
        br = sq.x
        for k in range(c.shape[1]):
            p = np.poly1d(c[:, k])
            total += float(np.polyint(p * p)(br[k + 1] - br[k]))
        return 0.5 * total

    @property
    def projected_length(self) -> float:
        """Horizontal length of the strip: its length minus the contraction, m."""
        lo, hi = self.x_range
        return (hi - lo) - self.contraction

    def horizontal_position(self, s) -> np.ndarray:
        """Horizontal position of strip coordinate ``s`` relative to the centre, m.

        x in the model is the position along the strip; a point at s sits at
        int_0^s cos(atan y') ds horizontally (what an image of the robot shows). Where
        the solver runs compiled, one call of
        :func:`piezocrawl._projection_kernel.positions` from :attr:`pieces` (the same
        bits as :attr:`projection_table`'s numpy evaluation).
        """
        from . import _beam  # (the module's import names its parts only)

        s = np.atleast_1d(np.asarray(s, dtype=float))
        br, yc = self.pieces[0], self.pieces[1]
        if (_beam.compiled() and s.ndim == 1 and yc.shape[0] == 5 and yc.dtype == float
                and yc.flags.c_contiguous and br.dtype == float and br.flags.c_contiguous):
            # one compiled call, the table built in it (the same bits as below: the
            # compiled table and the numpy twins add the same terms in the same order)
            from ._projection_kernel import positions

            return positions(br, yc, np.ascontiguousarray(s), _UNIT_NODES, _UNIT_WEIGHTS)
        deficit = self._deficit(np.append(s, 0.0))  # the centre's in the same call
        return s - (deficit[:-1] - deficit[-1])

    # ------------------------------------------------------------------ forces
    @property
    def weight(self) -> float:
        """Total weight of strip and payloads, N."""
        return self.g * (strip_mass(self.robot.table) + sum(m for _, m in self.payloads))

    @property
    def total_contact_force(self) -> float:
        return float(sum(c.force for c in self.contacts))

    def point_forces(self) -> list[tuple[float, float]]:
        """(x, F) of every concentrated ground force: touch points, tips, flat edges and
        payloads resting on a flat region."""
        return list(self._point_forces)

    @cached_property
    def _point_forces(self) -> tuple[tuple[float, float], ...]:
        # built once: the friction samples ask force_in for every piece of every flat
        if "_lazy" in self.__dict__:  # a lean result: the kernel's rows hold them
            self.contacts  # noqa: B018 (builds the lazy fields, these among them)
            return self.__dict__["_point_forces"]
        return tuple(
            point_forces(self.contacts, self.payloads, self.clamp_reactions, self.g, self.x_range)
        )

    def force_density(self, x) -> np.ndarray:
        """Distributed ground force per length, N/m (q g on flat regions, 0 elsewhere)."""
        x = np.asarray(x, dtype=float)
        out = np.zeros_like(x)
        t = self.robot.table
        seg = np.clip(np.searchsorted(t.edges, x, side="right") - 1, 0, len(t.EI) - 1)
        qg = t.mass_per_length[seg] * self.g
        for c in self.contacts:
            if c.kind == ContactKind.FLAT:
                inside = (x >= c.x_start) & (x <= c.x_end)
                out[inside] = qg[inside]
        return out

    def force_in(self, lo: float, hi: float) -> float:
        """Ground force on the stretch [lo, hi] of the strip, N (point forces exactly on
        a boundary count half)."""
        total = 0.0
        t = self.robot.table
        for c in self.contacts:
            if c.kind == ContactKind.FLAT:
                total += strip_weight(t, self.g, max(lo, c.x_start), min(hi, c.x_end))
        eps = ON_BOUNDARY
        x0, x1 = self.x_range
        for x, f in self._point_forces:
            if lo + eps < x < hi - eps:
                total += f
            elif abs(x - lo) <= eps or abs(x - hi) <= eps:
                # on a boundary inside the strip it is shared; at an end of the strip
                # nothing lies beyond, so it is all ours
                at_end = abs(x - x0) <= eps or abs(x - x1) <= eps
                total += f if at_end else 0.5 * f
        return total

    def forces_on(self, edges) -> np.ndarray:
        """Ground force on every stretch [edges[k], edges[k + 1]] of an increasing
        partition, N: :meth:`force_in` of each (the same sums in the same order), in
        one pass over the contacts and point forces."""
        edges = [float(e) for e in edges]
        out = [0.0] * (len(edges) - 1)
        t, g, eps = self.robot.table, self.g, ON_BOUNDARY
        for c in self.contacts:
            if c.kind == ContactKind.FLAT:
                for k in range(len(out)):
                    a, b = max(edges[k], c.x_start), min(edges[k + 1], c.x_end)
                    if b > a:  # force_in adds 0 for a flat off the stretch
                        out[k] += strip_weight(t, g, a, b)
        x0, x1 = self.x_range
        for x, f in self._point_forces:
            at_end = abs(x - x0) <= eps or abs(x - x1) <= eps
            for k in range(len(out)):
                lo, hi = edges[k], edges[k + 1]
                if lo + eps < x < hi - eps:
                    out[k] += f
                elif abs(x - lo) <= eps or abs(x - hi) <= eps:
                    out[k] += f if at_end else 0.5 * f
        return np.array(out)

    # --- energy branch (#8 item 12): per segment, margins included ---
    @property
    def segment_contact_force(self) -> np.ndarray:
        """Ground force on every segment (all its pieces, inactive margins included), N."""
        return self.forces_on(self.robot.table.segment_edges)

    @property
    def actuator_contact_force(self) -> np.ndarray:
        """Ground force on every actuator, margins included (the paper's five scales), N."""
        return self.segment_contact_force[self.robot.actuator_indices]

    # --- end of the energy branch's edit ---

    @property
    def half_contact_force(self) -> tuple[float, float]:
        """Ground force on the left (x < 0) and right (x > 0) halves, N."""
        lo, hi = self.x_range
        return self.force_in(lo, 0.0), self.force_in(0.0, hi)

    def balance_sums(self) -> BalanceSums:
        """The sums behind :attr:`force_balance_error` and :attr:`moment_balance_error`
        (:func:`balance_sums`)."""
        return balance_sums(
            self.robot.table,
            self.g,
            self.payloads,
            self.contacts,
            self.clamp_reactions,
            self.point_forces(),
            self.x_range,
        )

    @property
    def force_balance_error(self) -> float:
        """|sum of all vertical forces| / sum of their magnitudes.

        Weights, ground forces and clamp reactions all count. A certified solution
        (``success``) has it at most :data:`BALANCE_TOLERANCE`; 0 when nothing acts.
        """
        return self.balance_sums().errors()[0]

    @property
    def moment_balance_error(self) -> float:
        """|sum of the moments of all loads about the centre| / (force scale x length).

        The loads of :attr:`force_balance_error` plus the clamp couples; the scale is
        the sum of force magnitudes times the length plus the couples' magnitudes.
        Balanced forces make the moment point irrelevant. A certified solution has it
        at most :data:`BALANCE_TOLERANCE`.
        """
        return self.balance_sums().errors()[1]

    def summary(self) -> dict:
        """The numbers a report needs, SI units (JSON-ready)."""
        left, right = self.half_contact_force
        return {
            "success": self.success,
            "message": self.message,
            "voltages_V": self.voltages.tolist(),
            "model_voltages_V": self.model_voltages.tolist(),
            "gravity_m_s2": self.g,
            "contacts": [
                {
                    "kind": c.kind,
                    "x_start_m": c.x_start,
                    "x_end_m": c.x_end,
                    "force_N": c.force,
                    "force_per_width_N_m": c.force_per_width,
                }
                for c in self.contacts
            ],
            "clamp_reactions": [
                {
                    "side": r.side,
                    "position_m": r.position,
                    "force_N": r.force,
                    "moment_Nm": r.moment,
                    "bending_moment_Nm": r.bending_moment,
                }
                for r in self.clamp_reactions
            ],
            "force_balance_error": self.force_balance_error,
            "moment_balance_error": self.moment_balance_error,
            "status": int(self.status),
            "iterations": self.iterations,
            "topologies_tried": self.topologies_tried,
            "limit_case": _limit_summary(self.limit),
            "certificate": None
            if self.certificate is None
            else {
                "force_balance_error": self.certificate.force_balance_error,
                "moment_balance_error": self.certificate.moment_balance_error,
                "min_height_m": self.certificate.min_height_m,
                "min_point_force_N": self.certificate.min_point_force_N,
            },
            "actuator_contact_force_N": self.actuator_contact_force.tolist(),
            "half_contact_force_N": [left, right],
            "total_contact_force_N": self.total_contact_force,
            "weight_N": self.weight,
            "lift_off_points_m": self.lift_off_points.tolist(),
            "suspended_lengths_m": self.suspended_lengths.tolist(),
            "max_height_m": self.max_height,
            "max_height_position_m": self.max_height_position,
            "end_clearance_m": list(self.end_clearance),
            "projected_length_m": self.projected_length,
            "contraction_m": self.contraction,
            **_ground_summary(self),
        }


def _ground_summary(eq: Equilibrium) -> dict:
    """The ground's entries of :meth:`Equilibrium.summary` (none on the flat ground)."""
    if eq.ground is None:
        return {}
    out = {"ground": type(eq.ground).__name__}
    if eq.platform_forces is not None:
        out["platform_forces_N"] = list(eq.platform_forces)
        out["platform_heights_m"] = list(eq.platform_heights or ())
        out["spring_residual_N"] = eq.spring_residual
    return out


def with_ground(eq: Equilibrium, ground, touches, forces, heights, residual) -> Equilibrium:
    """``eq`` (a fresh result) with its ground, its topology ``touches`` (contacts as the
    ground search holds them) and the platforms' forces, heights and spring residual."""
    eq.__dict__.update(
        ground=ground,
        topology=tuple(touches),
        platform_forces=None if forces is None else tuple(float(f) for f in forces),
        platform_heights=None if heights is None else tuple(float(h) for h in heights),
        spring_residual=residual,
    )
    return eq


def _limit_summary(limit: LimitCase | None) -> dict | None:
    """The ``limit_case`` entry of :meth:`Equilibrium.summary` (None: exact)."""
    if limit is None:
        return None
    return {
        "junctions_m": list(limit.junctions),
        "bump_height_m": limit.bump_height,
        "height_limit_m": limit.height_limit,
        "force_shift_N": limit.force_shift,
        "curvature_change_1_m": limit.curvature_change,
    }


def new_frozen(cls, **fields):
    """``cls(**fields)`` for a frozen dataclass without ``__post_init__`` whose every
    field is given: what its ``__init__`` does (each field set through
    ``object.__setattr__``, a microsecond for an :class:`Equilibrium`'s fifteen),
    done at once; the instance stays frozen. The results of a warm-started solve
    build a handful of these (tests/test_warm.py compares them with ``cls(**fields)``)."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


def new_equilibrium(**fields) -> Equilibrium:
    """``Equilibrium(**fields)`` (the defaults where not given, the status checked
    against ``success`` as ``__post_init__`` does) through :func:`new_frozen`."""
    if "status" not in fields:
        fields["status"] = _EQUILIBRIUM_DEFAULTS["status"]
    if bool(fields["success"]) != (fields["status"] in SUCCESS_STATUSES):
        return Equilibrium(**fields)  # its __post_init__ raises the message
    obj = object.__new__(Equilibrium)
    obj.__dict__.update(_EQUILIBRIUM_DEFAULTS)
    obj.__dict__.update(fields)  # the given fields over the defaults
    return obj


_EQUILIBRIUM_DEFAULTS = {
    name: f.default
    for name, f in Equilibrium.__dataclass_fields__.items()
    if f.default is not dataclasses.MISSING
}
"""The fields of :class:`Equilibrium` that have a default."""


def checked_result(
    problem, features, checked, tried: int, nit: int, tolerance: float = BALANCE_TOLERANCE
) -> Equilibrium:
    """The result of an exact solution of ``problem`` (a solve's
    :class:`~piezocrawl._problem.Problem`) on the topology ``features`` that passed the
    complementarity checks (``checked``, its :class:`~piezocrawl._topology.CheckResult`):
    its contacts, clamp reactions and certificate, the balance of every load checked
    from the kernel's forces; ``tried`` and ``nit`` the topologies and Newton
    iterations of the whole solve. Success if both balance errors are at most
    ``tolerance`` (:data:`BALANCE_TOLERANCE`), else status 1."""
    tab, robot = problem.tab, problem.robot
    table = robot.table
    forces, clamps = checked.kernel_forces  # of these features and spans
    contacts = ground_contacts(tab, table, features, forces, robot.width)
    reactions = tuple(map(clamp_reaction, clamps)) if clamps else ()
    g, payloads = problem.g, problem.payloads
    breaks = checked.pieces[0]
    x_range = (float(breaks[0]), float(breaks[-1]))
    ground = point_forces(contacts, payloads, reactions, g, x_range)
    f_err, m_err = balance_errors(
        _load_sums(table, g, payloads, contacts, reactions, ground, x_range, problem.weight_sums)
    )
    certificate = new_frozen(
        Certificate,
        force_balance_error=f_err,
        moment_balance_error=m_err,
        min_height_m=checked.min_height,
        min_point_force_N=checked.min_point_force,
    )
    certified = max(f_err, m_err) <= tolerance
    status = SolveStatus.CERTIFIED if certified else SolveStatus.BALANCE
    return _exact_result(
        problem.result_fields(), features, nit, tried, status, certified, certificate,
        checked.pieces, contacts=contacts, clamp_reactions=reactions,
        # what Equilibrium.point_forces() would compute from the same fields, kept
        _point_forces=tuple(ground),
    )


def _exact_result(out: dict, features, nit, tried, status, success, certificate, pieces,
                  **fields) -> Equilibrium:
    """The :class:`Equilibrium` of an exact solution on the flat ground: ``out`` (the
    problem's fields, ``Problem.result_fields``: updated in place), the solve's numbers
    and ``fields`` (its contacts, or the rows they are built from on first access).
    Every field is given and status and success agree: :func:`new_equilibrium`'s work."""
    out.update(
        pieces=pieces, success=success, message=STATUS_MESSAGES[status], iterations=nit,
        topology=tuple(features), status=status, topologies_tried=tried,
        certificate=certificate, limit=None, ground=None, platform_forces=None,
        platform_heights=None, spring_residual=None,
    )
    out.update(fields)
    eq = object.__new__(Equilibrium)
    eq.__dict__.update(out)
    return eq


def lean_template(inputs: dict) -> dict:
    """The fields no solve changes of a :func:`certified_result` of these ``inputs``."""
    return dict(vars(_exact_result(inputs, (), 0, 1, SolveStatus.CERTIFIED, True, None, None,
                                   _lazy=None)))


def certified_result(template: dict, voltages, model_voltages, features, nit: int,
                     parts: tuple) -> Equilibrium:
    """:func:`checked_result` of a certified lean warm solve (one topology tried) from
    :func:`lean_template` and the compiled certificate's ``parts``: the same fields, bit
    for bit; contacts, clamp reactions and point forces built on first access."""
    pieces, min_height, min_force, f_err, m_err, rows = parts
    certificate = object.__new__(Certificate)  # new_frozen's work, without its call
    certificate.__dict__.update(force_balance_error=f_err, moment_balance_error=m_err,
                                min_height_m=min_height, min_point_force_N=min_force)
    eq = object.__new__(Equilibrium)
    eq.__dict__.update(template)  # the fields in their order, then this solve's
    eq.__dict__.update(voltages=voltages, model_voltages=model_voltages, pieces=pieces,
                       iterations=nit, topology=tuple(features), _lazy=rows,
                       certificate=certificate)
    return eq


class _LazyField:
    """A field of a lean result (:func:`certified_result`) built on first access: a
    non-data descriptor set on the class after the dataclass is made (so it is no
    default), read only where the instance's ``__dict__`` lacks the field. Not
    ``__getattr__``: defining that on a class slows every attribute read of its
    instances (CPython 3.11 stops specialising them: 3.7x on ``eq.g``, measured), and
    the gait and the friction rules read results' fields thousands of times a cycle."""

    def __init__(self, name: str, doc: str):
        self.name = name
        self.__doc__ = doc

    def __get__(self, instance, owner=None):
        if instance is None:
            return self
        lazy = instance.__dict__.get("_lazy")
        if lazy is None:
            raise AttributeError(f"'Equilibrium' object has no attribute {self.name!r}")
        instance.__dict__.update(_lazy_fields(*certified_rows(*lazy)))
        instance.__dict__.pop("_lazy", None)
        return instance.__dict__[self.name]


for _name in ("contacts", "clamp_reactions"):
    setattr(Equilibrium, _name, _LazyField(_name, f"The dataclass field {_name} (built on first "
                                           "access in a lean result)."))


_KERNEL_CONTACT_KINDS = (ContactKind.POINT, ContactKind.FLAT, ContactKind.TIP)
"""Contact kind of the kernel's feature codes 0, 1, 2 (``_kernel.K_POINT`` ...)."""


def _lazy_fields(rows: np.ndarray, clamps: np.ndarray, ground: np.ndarray) -> dict:
    """contacts, clamp_reactions and the point forces of a lean result from the
    kernel's contact rows (kind, start, end, force, distributed force, edge forces,
    force per width), clamp rows (left, position, force, couple, bending moment) and
    ground point forces (x, F): what :func:`ground_contacts`, :func:`clamp_reaction`
    and :func:`point_forces` give from the same solution."""
    contacts = []
    for kind, a, b, force, dist, left, right, per_width in rows.tolist():
        contact = object.__new__(Contact)
        flat = kind == 1.0
        contact.__dict__.update(
            kind=_KERNEL_CONTACT_KINDS[int(kind)],
            x_start=a,
            x_end=b,
            force=force,
            distributed_force=dist if flat else 0.0,
            edge_forces=(left, right) if flat else (0.0, 0.0),
            force_per_width=per_width,
        )
        contacts.append(contact)
    reactions = tuple(
        new_frozen(ClampReaction, side="left" if left == 1.0 else "right", force=force,
                   moment=couple, bending_moment=moment, position=x)
        for left, x, force, couple, moment in clamps.tolist()
    )
    return {
        "contacts": tuple(contacts),
        "clamp_reactions": reactions,
        "_point_forces": tuple(map(tuple, ground.tolist())),
    }


def clamp_reaction(c) -> ClampReaction:
    """The :class:`ClampReaction` of the kernel's clamp forces ``c``
    (:class:`~piezocrawl._beam.ClampForces`)."""
    return new_frozen(
        ClampReaction,
        side="left" if c.left else "right",
        force=float(c.force),
        moment=float(c.couple),
        bending_moment=float(c.bending_moment),
        position=float(c.position),
    )


def rest_equilibrium(shape: PPoly, topology, min_height: float, inputs: dict) -> Equilibrium:
    """The result of the rest position without gravity (status 4): the free ``shape`` on
    its supporting contacts ``topology``, lowest at ``min_height``; ``inputs`` the
    solve's input fields (voltages, robot, ...). Nothing weighs anything: no moment
    anywhere (M = 0), every force and both balance sums zero."""
    contacts = tuple(Contact(CONTACT_KINDS[f.kind], f.a, f.b, 0.0) for f in topology)
    return Equilibrium(
        contacts=contacts,
        clamp_reactions=(),
        pieces=(shape.x, shape.c, np.zeros((1, shape.c.shape[1]))),
        success=True,
        message=STATUS_MESSAGES[SolveStatus.REST_WITHOUT_GRAVITY],
        topology=tuple(topology),
        status=SolveStatus.REST_WITHOUT_GRAVITY,
        certificate=Certificate(0.0, 0.0, min_height, 0.0),
        **inputs,
    )


CONTACT_KINDS = {POINT: ContactKind.POINT, TIP: ContactKind.TIP, FLAT: ContactKind.FLAT}
"""Contact kind of a feature kind (a dict: calling the enum costs a microsecond)."""


def ground_contacts(tab: PieceTable, table, feats, forces, width: float) -> tuple[Contact, ...]:
    """The ground contacts of a solved topology (``feats``, on the piece table ``tab``;
    ``table`` the robot's segment table), with their forces: ``forces`` are the
    kernel's point forces (x, F), the weights come from the strip and the payloads."""
    fmap: dict[float, float] = {}
    for x, f in forces:
        fmap[x] = fmap.get(x, 0.0) + f
    clamped = None
    contacts = []
    for f in feats:
        kind = f.kind
        if kind == FLAT:
            if clamped is None:
                clamped = {g.a for g in feats if g.kind == CLAMPED}
            contacts.append(flat_contact(tab, table, f, fmap, clamped, width))
        elif kind == POINT or kind == TIP:
            F = float(fmap.get(f.a, 0.0))
            a = float(f.a)
            contact = object.__new__(Contact)  # new_frozen's work, without its call
            contact.__dict__.update(
                kind=CONTACT_KINDS[kind],
                x_start=a,
                x_end=a,
                force=F,
                distributed_force=0.0,
                edge_forces=(0.0, 0.0),
                force_per_width=F / width,
            )
            contacts.append(contact)
    return tuple(contacts)


def flat_contact(tab: PieceTable, table, f: Feature, fmap, clamped, width: float) -> Contact:
    """A flat region's contact: its distributed weight plus the point forces at its edges."""
    dist = strip_weight(table, tab.g, f.a, f.b)
    dist += sum(tab.g * m for xm, m in zip(tab.x, tab.mass, strict=True) if f.a < xm < f.b)
    left = fmap.get(f.a, 0.0) if f.a > tab.x0 else 0.0
    right = fmap.get(f.b, 0.0) if f.b < tab.x1 else 0.0
    # a payload sitting exactly on a free-end flat adds to the distributed part
    # (on a clamped end the clamp carries it: see ClampReaction)
    if f.a <= tab.x0 and tab.x0 not in clamped:
        dist += tab.g * tab.mass[0]
    if f.b >= tab.x1 and tab.x1 not in clamped:
        dist += tab.g * tab.mass[-1]
    total = float(dist + left + right)
    return new_frozen(
        Contact,
        kind=ContactKind.FLAT,
        x_start=float(f.a),
        x_end=float(f.b),
        force=total,
        distributed_force=float(dist),
        edge_forces=(float(left), float(right)),
        force_per_width=total / width,
    )


def _slope_sign_changes(c: list, width: float) -> list[float]:
    """Where the slope of one piece's quartic y = c[0] + c[1] t + ... + c[4] t^4 falls
    through zero for 0 < t < width, from + to - (its interior maxima), each to the last
    bit. y' is monotone between the roots of y'' (a quadratic), so each stretch where
    it changes sign holds one root (:func:`_falling_root`). Plain floats and no inner
    functions: a sweep asks this of every piece of every result."""
    d0, d1, d2, d3 = c[1], 2 * c[2], 3 * c[3], 4 * c[4]  # y' = d0 + d1 t + d2 t^2 + d3 t^3
    cuts = [0.0]
    if d3 != 0.0:  # y'' = d1 + 2 d2 t + 3 d3 t^2
        disc = d2 * d2 - 3 * d3 * d1
        if disc > 0:
            q = -(d2 + math.copysign(math.sqrt(disc), d2))  # no cancellation; q != 0
            t1, t2 = sorted((q / (3 * d3), d1 / q))
            cuts += [t for t in (t1, t2) if 0 < t < width]
    elif d2 != 0.0 and 0 < -d1 / (2 * d2) < width:
        cuts.append(-d1 / (2 * d2))
    cuts.append(width)
    out = []
    lo, v_lo = 0.0, d0
    for hi in cuts[1:]:
        v_hi = d0 + hi * (d1 + hi * (d2 + hi * d3))
        if v_lo > 0 > v_hi:
            out.append(_falling_root((d0, d1, d2, d3), lo, hi))
        lo, v_lo = hi, v_hi
    return out


def _falling_root(d: tuple, lo: float, hi: float) -> float:
    """The root of the cubic d[0] + d[1] t + d[2] t^2 + d[3] t^3, decreasing on [lo, hi]
    from > 0 to < 0: Newton steps while they stay inside the bracket, bisection
    otherwise, until a step or the bracket is a few ulps."""
    d0, d1, d2, d3 = d
    t = 0.5 * (lo + hi)
    for _ in range(200):
        v = d0 + t * (d1 + t * (d2 + t * d3))
        if v == 0.0:
            return t
        if v > 0:
            lo = t
        else:
            hi = t
        if hi - lo <= 4 * math.ulp(max(abs(lo), abs(hi))):
            break
        slope = d1 + t * (2 * d2 + 3 * d3 * t)
        step = t - v / slope if slope < 0 else math.nan
        if lo < step < hi:
            if abs(step - t) <= 2 * math.ulp(t):  # converged (Newton, from one side)
                return step
            t = step
        else:
            t = 0.5 * (lo + hi)
    return t


def _ppoly(coefficients: np.ndarray, breaks: np.ndarray) -> PPoly:
    """A scipy PPoly of a solution's own arrays, without the constructor's checks (a
    solution's breakpoints ascend and its coefficients are float; the checks cost more
    than a sweep's observables otherwise do). Contiguous copies: PPoly's compiled
    evaluation needs them."""
    c = np.ascontiguousarray(coefficients, dtype=float)
    return PPoly.construct_fast(c, np.ascontiguousarray(breaks, dtype=float))


_SLOPE_FACTORS = np.array([[4.0], [3.0], [2.0], [1.0]])
"""d/dt of t^4, t^3, t^2, t over their powers: a quartic's coefficients to its slope's."""
_UNIT_NODES = 0.5 * (_GAUSS16[0] + 1)
"""The 16 Gauss-Legendre nodes mapped to [0, 1]."""
_UNIT_WEIGHTS = 0.5 * _GAUSS16[1]
"""Their weights on [0, 1]."""


def _deficits(slope: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """int_0^w (1 - cos(atan y'(t))) dt for each row: y' the cubic ``slope[i]`` (highest
    power first) in the local coordinate t, w = ``widths[i]`` (Gauss-Legendre, 16
    points: the integrand is smooth and, at these slopes, nearly y'^2/2, a sextic, so
    the rule agrees with adaptive quadrature to ~1e-15 m, tests/test_solver.py). The
    weighted sum is added node after node, as the compiled projection kernel adds it
    (:func:`piezocrawl._projection_kernel._deficit`): a BLAS product adds in an order a
    loop cannot follow, so horizontal positions, displacements and the gait's friction
    increments share these bits."""
    t = widths[:, None] * _UNIT_NODES
    yp = ((slope[:, :1] * t + slope[:, 1:2]) * t + slope[:, 2:3]) * t + slope[:, 3:4]
    q = yp * yp
    # 1 - cos(atan s) = s^2 / (sqrt(1 + s^2) (1 + sqrt(1 + s^2))): no cancellation
    r = np.sqrt(1 + q)
    f = q / (r * (1 + r))
    acc = f[:, 0] * _UNIT_WEIGHTS[0]
    for j in range(1, _UNIT_WEIGHTS.size):
        acc = acc + f[:, j] * _UNIT_WEIGHTS[j]
    return widths * acc


def _piece_index(br: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The piece of breakpoints ``br`` holding each ``x``, the end pieces beyond the ends:
    ``clip(searchsorted(br, x, "right") - 1, 0, br.size - 2)`` (PPoly's choice, ties to
    the right) with one array operation instead of three (the gait asks twice per
    friction increment)."""
    return np.searchsorted(br[1:-1], x, side="right")


def horizontal_displacement(before: Equilibrium, after: Equilibrium, s) -> np.ndarray:
    """``after.horizontal_position(s) - before.horizontal_position(s)``, m: how far the
    material points at strip positions ``s`` move horizontally from one shape to the
    other (the shape's part of a friction increment), both integrals in one pass."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    x = np.append(s, 0.0)  # each shape's centre, as horizontal_position takes it
    rows, bases, starts = [], [], []
    for eq in (after, before):
        br, cum, slope = eq.projection_table
        k = _piece_index(br, x)
        rows.append(slope[k])
        bases.append(cum[k])
        starts.append(x - br[k])
    deficit = np.concatenate(bases) + _deficits(np.concatenate(rows), np.concatenate(starts))
    d_after, d_before = deficit[: x.size], deficit[x.size :]
    return (s - (d_after[:-1] - d_after[-1])) - (s - (d_before[:-1] - d_before[-1]))


_BUILT_ON_ACCESS = frozenset(
    {"shape", "moment_poly", "projection_table", "_slope_coefficients", "_point_forces"}
    | {"_highest", "_quartic_coefficients", "_scalar_pieces"}
)
"""What :class:`Equilibrium` builds on first access and leaves out of its pickle."""


def point_forces(contacts, payloads, clamp_reactions, g: float, x_range) -> list:
    """(x, F) of every concentrated ground force (:meth:`Equilibrium.point_forces`)."""
    out = []
    free_ends = None
    for c in contacts:
        if c.kind == ContactKind.FLAT:
            if free_ends is None:  # only a flat region asks (touch points alone: none)
                # a payload on a free end lying flat rests on the ground; on a clamped
                # end the clamp carries it
                lo, hi = x_range
                free_ends = {lo, hi} - {r.position for r in clamp_reactions}
            out += [(c.x_start, c.edge_forces[0]), (c.x_end, c.edge_forces[1])]
            out += [
                (p, m * g)
                for p, m in payloads
                if c.x_start < p < c.x_end or (p in free_ends and c.x_start <= p <= c.x_end)
            ]
        else:
            out.append((c.x_start, c.force))
    return [(x, f) for x, f in out if f != 0.0]


@dataclass(frozen=True)
class BalanceSums:
    """Sum of vertical forces (N), of moments about the centre (N m, counterclockwise),
    and their scales: the sum of the force magnitudes, and that times the length plus
    the clamp couples' magnitudes."""

    force: float
    moment: float
    force_scale: float
    moment_scale: float

    def errors(self) -> tuple[float, float]:
        """(force, moment) balance errors: each sum over its scale (0 when nothing acts)."""
        return (
            abs(self.force) / self.force_scale if self.force_scale > 0 else 0.0,
            abs(self.moment) / self.moment_scale if self.moment_scale > 0 else 0.0,
        )


def weight_sums(table, g: float, payloads) -> tuple[float, float, float]:
    """(force, moment about the centre, magnitude) of the weights alone: the strip
    (``table``, the robot's segment table) and the payloads, N and N m. Where
    :func:`balance_sums` starts; it depends only on the loads, so a continuation
    computes it once (the same sums in the same order, so the same bits)."""
    force = moment = magnitude = 0.0
    for w, a, b in strip_weight_pieces(table, g, -math.inf, math.inf):
        force -= w * (b - a)
        moment -= w * 0.5 * (b * b - a * a)
        magnitude += abs(w) * (b - a)
    for p, m in payloads:
        force -= g * m
        moment -= g * m * p
        magnitude += g * m
    return force, moment, magnitude


def balance_sums(
    table, g: float, payloads, contacts, clamp_reactions, forces, x_range, weights=None
) -> BalanceSums:
    """Force and moment sums of every load on the strip: the weights of strip
    (``table``, the robot's segment table) and payloads, the ground's densities and
    point ``forces``, clamp forces and couples. ``weights``: :func:`weight_sums` of
    these ``table``, ``g`` and ``payloads`` if already computed."""
    return BalanceSums(
        *_load_sums(table, g, payloads, contacts, clamp_reactions, forces, x_range, weights)
    )


def balance_errors(sums: tuple[float, float, float, float]) -> tuple[float, float]:
    """:meth:`BalanceSums.errors` of the sums (force, moment, force scale, moment
    scale), without building the object (every certified result computes them)."""
    force, moment, force_scale, moment_scale = sums
    return (
        abs(force) / force_scale if force_scale > 0 else 0.0,
        abs(moment) / moment_scale if moment_scale > 0 else 0.0,
    )


def _load_sums(table, g, payloads, contacts, clamp_reactions, forces, x_range, weights):
    """The fields of :func:`balance_sums`' result, as a tuple."""
    lo, hi = x_range
    force, moment, magnitude = weight_sums(table, g, payloads) if weights is None else weights
    couples = 0.0
    for c in contacts:
        if c.kind == ContactKind.FLAT:
            for w, a, b in strip_weight_pieces(table, g, c.x_start, c.x_end):
                force += w * (b - a)
                moment += w * 0.5 * (b * b - a * a)
                magnitude += abs(w) * (b - a)
    for x, f in forces:
        force += f
        moment += f * x
        magnitude += abs(f)
    for r in clamp_reactions:
        force += r.force
        moment += r.force * r.position + r.moment
        magnitude += abs(r.force)
        couples += abs(r.moment)
    return force, moment, magnitude, magnitude * (hi - lo) + couples


def strip_weight_pieces(table, g: float, lo: float, hi: float) -> list:
    """(w, a, b) for every segment's part [a, b] of [lo, hi] (a < b), w = q g its
    weight per length, N/m: the one place the integral of q g is cut into segments
    (for the balance, :meth:`Equilibrium.force_in` and a flat contact's force)."""
    out = []
    for q, ea, eb in table.piece_spans:
        a, b = max(lo, ea), min(hi, eb)
        if b > a:
            out.append((g * q, a, b))
    return out


def strip_weight(table, g: float, lo: float, hi: float) -> float:
    """Weight of the strip alone on [lo, hi], N: int q g dx (the sum of
    :func:`strip_weight_pieces`, without building its list: force_in calls this
    for every flat contact of every friction sample)."""
    total = 0
    for q, ea, eb in table.piece_spans:
        a, b = max(lo, ea), min(hi, eb)
        if b > a:
            total += (g * q) * (b - a)
    return total


def strip_mass(table) -> float:
    """Mass of the strip alone (no payloads) from a segment table, kg: the sum of
    :attr:`~piezocrawl._segments.SegmentTable.piece_masses`, as :attr:`Robot.strip_mass`."""
    return float(np.sum(table.piece_masses))
