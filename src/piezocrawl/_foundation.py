"""The robot on a tensionless Winkler foundation (issue #11, item 1): a discretised
solver with a reported error bound.

Private module: :func:`solve_on_foundation` (``solve(..., ground=Foundation(k))`` at
the front door). The ground at ``y = 0`` pushes with the pressure ``k`` times the
penetration where the strip is below it and not at all where it is above
(:class:`piezocrawl.ground.Foundation`, ``k`` in N/m^3; per length of the strip the
force is ``k_w = k`` times the width). The beam minimises

    E[y] = 1/2 int EI (y'' - kappa0)^2 + int q g y + sum m g y(x_m) + 1/2 k_w int (y^-)^2,

y^- = min(y, 0), with no bound on y. Off the pressed set EI y'''' = -q g; on it
EI y'''' + k_w y = -q g, whose solutions are exponential-trigonometric
(e^(+-lambda x) cos / sin lambda x, lambda = (k_w / (4 EI))^(1/4)), and the pressed set's
edges are unknown. So the problem is not piecewise polynomial.

Method: why discretised, not an exact ODE solution. The exact route would need the
topology search of the rigid solver (pressed intervals, their edges as unknowns, a
4x4 exponential-trigonometric block per interval, ill-conditioned for lambda l >> 1).
The energy above is convex and, on a Hermite-cubic mesh, C^1 with a Lipschitz,
semismooth gradient: no topology, no search. On the mesh (every piece boundary, so
every segment edge and payload, a node: :func:`piezocrawl._qp.mesh`) the foundation's
integral is computed *exactly* for each element's cubic (:mod:`piezocrawl._winkler`:
its roots cut it, the pressed stretches' moments give energy, gradient k_w int N y^-
and Hessian k_w int_{y<0} N N^T). The integrand vanishes at a root, so a moving root
changes neither to first order: the Hessian is continuous where y crosses zero, and
Newton converges quadratically once the pressed stretches are resolved (no active-set
cycling, the failure :mod:`piezocrawl._obstacle` reports for the rigid obstacle
problem). Each step is one banded Cholesky (half-bandwidth 3); a line search on the
slope of the convex E along the step (its root by regula falsi, where the whole step
overshoots: slopes keep their digits where E's differences are round-off) makes it
globally convergent (E is convex and, with gravity or a clamp, coercive; a Hessian
that does not pin a free strip's rigid modes is replaced by the fully bonded one,
still a descent direction). It stops after a full step below
:data:`~piezocrawl._winkler.STEP_TOLERANCE` of the heights, or below 1e-7 of them and
no longer contracting (round-off), and fails (status 3, never returned as a solution)
without a descent or after :data:`~piezocrawl._winkler.MAX_NEWTON` steps. It starts
from the linear solution bonded next to the rigid-ground QP's contacts
(:func:`_start`). Measured on the paper
robot: 5-17 steps on the coarse mesh for two touch points over 1e7-1e11 N/m^3, 7-68
with a touching tip (a stiff bed's tiny pressed stretches shrink by a constant factor
per step, 1/3 at a touch point, 1/2 at a tip, until resolved), 2-4 on the fine mesh
started from the coarse solution; up to ~200 for a clamped strip without gravity on a
stiff bed, whose weak contacts wander (hence the limit of 400).

What is certified. The discrete solution is the exact minimiser of the discrete
energy: its gradient is round-off relative to the terms it sums
(:attr:`FoundationDetails.residual`, ~1e-16). Its pressure k_w (-y)^+ is >= 0 by
construction and zero where the strip is lifted (tensionless); its force and moment
balance against the weights, payloads and clamps is checked from the pressure
integrated exactly on the mesh, and ``success`` needs both errors within
:data:`~piezocrawl.equilibrium.BALANCE_TOLERANCE`. The rigid-body rows of the
stiffness vanish, so the balance holds whatever the mesh, but to the round-off of
terms that grow as EI y / h^3: ~1e-13 on the default meshes, ~1e-9 at 0.2 mm
elements on the paper robot; a mesh_size that fine fails honestly (status 1). A
strip held by one clamp bends from its stress-free shape
(:attr:`~piezocrawl._winkler.WinklerMesh.reference`), so its natural curvature's
large cancelling terms never meet in floats: clamped strips without gravity, whose
forces may be 1e-13 N, keep their balance (1.6e-9 -> 3e-11 on the worst measured).
Measured on 480 random configurations (bench/bench_foundation.py --stress 120, seeds
0 and 1: both presets, voltages over the ratings, end masses, clamps with and
without gravity, k = 1e6-1e11 N/m^3): all certified, worst balance 5.9e-10, solve
median 15 ms, p90 40-48 ms, max 0.4 s, at most 174 Newton steps. The
strip sinks into the ground: ``certificate.min_height_m`` is minus the deepest
penetration, not a check of y >= 0, and ``min_point_force_N`` is None.

Error bound. The solve runs on a mesh of element size h (``mesh_size``, default
:func:`default_mesh_size`: min(length / 50, 1 / (2 lambda))) and on its bisection h/2,
and returns the h/2 solution. Theory for Hermite cubics (the fourth derivative of y
is continuous across a pressed edge, so y is C^4 inside every element; the
nonlinearity is monotone and Lipschitz) gives errors O(h^4) in the heights and the
integrated forces (:data:`ORDER`; measured 3.9-4.1, tests/test_foundation.py,
bench/bench_foundation.py). The reported bound on each quantity Q (the shape's
sup-norm, each half's and each actuator's force) is |Q_h/2 - Q_h| itself: 15 times
the Richardson estimate of the h/2 error (2^4 - 1), so it holds while the error at
least halves per bisection; measured, it exceeds the error against a mesh 8 times
finer by 15-60 times. Below ~1e-9 of the heights (a stiff bed on a fine mesh) both
are round-off and the bound says nothing. :class:`FoundationError`, in the message
and in the summary's ``foundation`` entry.

The rigid limit. As k grows the solution tends to the rigid exact solver's at the
rate k^(-2/3), in the shape, the halves' and the actuators' forces (measured 0.66-0.67
per decade over 1e7-1e12 N/m^3): at a touch point of force F where the rigid shape has
curvature c, a stiff bed lets the strip sink by delta = (3 F / (4 k_w))^(2/3)
(c / 2)^(1/3) over a width 2 sqrt(2 delta / c) far below 1 / lambda (its beam bending
is negligible there: a Hertz-like contact), and everything else follows from the
contact shifted by delta. (The boundary layers' k^(-1/4) and the uniform sink's k^-1
are the soft and the flat-lying limits.)

Limits. Small slopes and the Euler-Bernoulli beam, as everywhere; a Winkler ground
has no shear coupling between neighbouring points (no Pasternak layer) and no
friction; a stiff foundation (lambda l >> 1) needs h ~ 1/(2 lambda) and so
~lambda l elements: :data:`MAX_ELEMENTS` caps the fine mesh. Without gravity and
without a clamp nothing presses the strip onto the ground and its height is not
determined: that input is refused (ConfigError).

The result is a :class:`FoundationEquilibrium`, an :class:`Equilibrium` whose ground
force is the pressure field: ``contacts`` are the pressed intervals (kind ``flat``,
their whole force distributed, no edge forces), ``pieces`` the mesh's cubics and
linear moments, and the force queries (:meth:`~Equilibrium.force_in`,
``half_contact_force``, ``actuator_contact_force``, the balance) integrate that
pressure instead of a rigid flat region's q g.

Why this module is long: it documents the method, its certificate, error bound and
limits (for docs/model.md), beside the result types and the driver that produce them;
the discrete problem itself is :mod:`piezocrawl._winkler`.

>>> from piezocrawl import load_robot
>>> from piezocrawl.ground import Foundation
>>> eq = solve_on_foundation(load_robot("paper"), [300, 300, 1000, 300, 300],
...                          foundation=Foundation(1e8))
>>> eq.success, [round(f * 1e3, 2) for f in eq.half_contact_force]  # mN
(True, [89.65, 89.65])
>>> [(round(c.x_start * 1e3, 1), round(c.x_end * 1e3, 1)) for c in eq.contacts]  # mm
[(-146.7, -137.2), (137.2, 146.7)]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._problem import setup
from ._qp import mesh, solve_qp
from ._winkler import (
    MAX_NEWTON,
    MeshSolution,
    PressureField,
    WinklerMesh,
    bonded_solution,
    build_mesh,
    cubic,
    full_gradient,
    newton,
    refined,
    residual,
)
from .equilibrium import (
    BALANCE_TOLERANCE,
    BalanceSums,
    Certificate,
    ClampReaction,
    Contact,
    ContactKind,
    Equilibrium,
    SolveStatus,
    weight_sums,
)
from .errors import ConfigError
from .ground import Foundation

__all__ = [
    "FoundationDetails",
    "FoundationEquilibrium",
    "FoundationError",
    "default_mesh_size",
    "solve_on_foundation",
]

QP_CONTACT = 1e-9
"""A rigid-ground QP node whose force exceeds this fraction of the weight is a
contact of the Newton start (:func:`_start`)."""
"""Iterations of the root finder (bisection alone would need 53 on [0, 1])."""
"""Step halvings of the line search before the step is taken as it is."""
ORDER = 4
"""Theoretical convergence order of heights and forces in h (Hermite cubics)."""
DEFAULT_DIVISIONS = 50
"""The default coarse mesh has at least length / DEFAULT_DIVISIONS resolution..."""
DECAY_RESOLUTION = 0.5
"""... and elements at most DECAY_RESOLUTION / lambda long (lambda h <= 1/2)."""
MAX_ELEMENTS = 20000
"""The fine mesh's element limit (a mesh_size that asks for more is refused)."""


def default_mesh_size(tab, kw: float) -> float:
    """The coarse element size h, m: min(length / DEFAULT_DIVISIONS, DECAY_RESOLUTION /
    lambda), lambda = (k_w / (4 EI))^(1/4) with the smallest EI (the shortest decay
    length of the pressed boundary layers)."""
    length = tab.x[-1] - tab.x[0]
    lam = (kw / (4 * min(tab.EI))) ** 0.25
    return min(length / DEFAULT_DIVISIONS, DECAY_RESOLUTION / lam)


@dataclass(frozen=True)
class FoundationError:
    """The reported error bound of a foundation solution: each quantity's difference
    between the solutions on the coarse mesh (h) and the fine one (h/2, the one
    returned). The Richardson estimate of the fine mesh's error is this over
    2^ORDER - 1 = 15 (module docstring)."""

    shape_m: float
    """Largest |y_h/2 - y_h| at the fine mesh's nodes and element midpoints, m."""
    half_contact_force_N: tuple[float, float]
    """|difference| of the left and right halves' ground forces, N."""
    actuator_contact_force_N: tuple[float, ...]
    """|difference| of every actuator's ground force, N."""
    coarse_mesh_size_m: float
    fine_mesh_size_m: float
    order: int = ORDER
    """The convergence order the bound's safety factor assumes (theory: 4)."""


@dataclass(frozen=True)
class FoundationDetails:
    """What a foundation solve adds to its :class:`FoundationEquilibrium`."""

    modulus: float
    """The foundation modulus, N/m^3 (pressure per penetration)."""
    stiffness_per_length: float
    """k_w = modulus x width, N/m^2 (force per length per penetration)."""
    decay_length_m: float
    """1 / lambda, lambda = (k_w / (4 EI))^(1/4) with the smallest EI, m."""
    error: FoundationError | None
    newton_steps: tuple[int, int]
    """Newton steps on the coarse and the fine mesh."""
    residual: float
    """Largest |gradient| of the discrete energy at free dofs over the largest load."""
    pressure: PressureField
    force_floor: float = 0.0
    """N: the balance's force scale is at least this, max |EI kappa0| / length (the
    force the natural curvature makes over the length), so that a strip nothing
    weighs (g = 0, clamped) is measured against its curvature's forces, not 0."""

    def summary(self) -> dict:
        err = self.error
        return {
            "modulus_N_m3": self.modulus,
            "stiffness_per_length_N_m2": self.stiffness_per_length,
            "decay_length_m": self.decay_length_m,
            "newton_steps": list(self.newton_steps),
            "residual": self.residual,
            "pressed_regions_m": [list(r) for r in self.pressure.regions()],
            "error_bound": None
            if err is None
            else {
                "shape_m": err.shape_m,
                "half_contact_force_N": list(err.half_contact_force_N),
                "actuator_contact_force_N": list(err.actuator_contact_force_N),
                "coarse_mesh_size_m": err.coarse_mesh_size_m,
                "fine_mesh_size_m": err.fine_mesh_size_m,
                "order": err.order,
            },
        }


@dataclass(frozen=True, repr=False)
class FoundationEquilibrium(Equilibrium):
    """An :class:`Equilibrium` on a Winkler foundation: the ground force is the pressure
    field :attr:`FoundationDetails.pressure` (the force queries integrate it), the
    contacts are its pressed intervals (kind ``flat``, all of their force distributed),
    and :attr:`foundation` holds the error bound and the solver's figures."""

    foundation: FoundationDetails | None = None

    def force_density(self, x) -> np.ndarray:
        """The foundation's pressure per length, N/m: k_w (-y)^+."""
        y = self.height(np.asarray(x, dtype=float))
        return self.foundation.stiffness_per_length * np.maximum(-y, 0.0)

    def force_in(self, lo: float, hi: float) -> float:
        """Ground force on [lo, hi], N: the pressure integrated exactly."""
        return self.foundation.pressure.force_between(lo, hi)

    def forces_on(self, edges) -> np.ndarray:
        """Ground force on every stretch [edges[k], edges[k + 1]], N: the pressure
        integrated exactly, all stretches at once."""
        return self.foundation.pressure.forces_on(edges)

    def point_forces(self) -> list[tuple[float, float]]:
        """None: a foundation pushes only with its pressure."""
        return []

    def balance_sums(self) -> BalanceSums:
        """Weights, payloads, the pressure (integrated exactly) and the clamps."""
        lo, hi = self.x_range
        pressure = self.foundation.pressure
        force, moment, magnitude = weight_sums(self.robot.table, self.g, self.payloads)
        f = pressure.force_between(lo, hi)
        force += f
        moment += pressure.moment_between(lo, hi)
        magnitude += abs(f)
        couples = 0.0
        for r in self.clamp_reactions:
            force += r.force
            moment += r.force * r.position + r.moment
            magnitude += abs(r.force)
            couples += abs(r.moment)
        magnitude = max(magnitude, self.foundation.force_floor)
        return BalanceSums(force, moment, magnitude, magnitude * (hi - lo) + couples)

    def summary(self) -> dict:
        out = super().summary()
        out["foundation"] = self.foundation.summary()
        return out


def solve_on_foundation(
    robot,
    voltages=None,
    *,
    model_voltages=None,
    masses=(),
    clamp=None,
    g=None,
    foundation: Foundation,
    mesh_size: float | None = None,
    allow_out_of_rating: bool = False,
) -> FoundationEquilibrium:
    """Quasi-static equilibrium of ``robot`` on the Winkler ``foundation``.

    The inputs are :func:`piezocrawl.solve`'s, checked the same way
    (:class:`~piezocrawl.errors.ConfigError`), with ``mesh_size`` the coarse element
    size h, m (default :func:`default_mesh_size`); the result is the solution on h/2
    with the bound of :class:`FoundationError`. A Newton that does not converge gives
    ``success=False`` (status 3), a balance error above ``BALANCE_TOLERANCE`` status
    1; neither raises.
    """
    problem = setup(robot, voltages, model_voltages, masses, clamp, g, allow_out_of_rating)
    if not isinstance(foundation, Foundation):
        raise ConfigError(
            f"foundation: expected a piezocrawl.ground.Foundation, got {foundation!r}"
        )
    tab = problem.tab
    if tab.g == 0.0 and not (problem.clamp_left or problem.clamp_right):
        raise ConfigError(
            "g: a strip on a foundation needs gravity or a clamp (with g = 0 and no "
            "clamp nothing presses it down and its height is not determined)"
        )
    kw = foundation.modulus * robot.width
    h = _checked_mesh_size(tab, kw, mesh_size)
    cl, cr = problem.clamp_left, problem.clamp_right
    nodes, piece = mesh(tab, h)
    coarse_mesh = build_mesh(tab, nodes, piece, cl, cr, kw)
    scale = _height_scale(tab, kw)
    coarse = MeshSolution(coarse_mesh, *newton(coarse_mesh, _start(problem, coarse_mesh), scale))
    fine_nodes = np.empty(2 * nodes.size - 1)
    fine_nodes[0::2] = nodes
    fine_nodes[1::2] = 0.5 * (nodes[:-1] + nodes[1:])
    fine_mesh = build_mesh(tab, fine_nodes, np.repeat(piece, 2), cl, cr, kw)
    fine = MeshSolution(fine_mesh, *newton(fine_mesh, refined(coarse), scale))
    return _result(problem, foundation, coarse, fine)


def _checked_mesh_size(tab, kw: float, mesh_size) -> float:
    length = tab.x[-1] - tab.x[0]
    if mesh_size is None:
        h = default_mesh_size(tab, kw)
    else:
        try:
            h = float(mesh_size)
        except (TypeError, ValueError):
            raise ConfigError(f"mesh_size: expected a length in m, got {mesh_size!r}") from None
        if not (math.isfinite(h) and 0 < h <= length):
            raise ConfigError(f"mesh_size: allowed 0 < h <= {length:g} m, got {mesh_size!r}")
    if 2 * length / h > MAX_ELEMENTS:
        raise ConfigError(
            f"mesh_size: {h:g} m asks for more than {MAX_ELEMENTS} fine elements over "
            f"{length:g} m (a larger mesh_size, or a softer foundation's default)"
        )
    return h


def _height_scale(tab, kw: float) -> float:
    """The uniform sink of the strip's mean weight, q g / k_w, m (Newton's scale)."""
    length = tab.x[-1] - tab.x[0]
    weight = tab.g * (
        sum(q * (b - a) for q, a, b in zip(tab.q, tab.x[:-1], tab.x[1:], strict=True))
        + sum(tab.mass)
    )
    return weight / (kw * length)


def _start(problem, m: WinklerMesh) -> np.ndarray:
    """The coarse Newton's start: the linear solution with the foundation bonded on the
    elements next to the rigid-ground QP's contacts (:func:`piezocrawl._qp.solve_qp` on
    the solver's first mesh, length / DEFAULT_DIVISIONS), everywhere if it finds none
    or fails. From it Newton needs 5-17 steps on the paper robot's two-contact shapes
    over 1e7-1e11 N/m^3, against 9-60+ from the fully bonded strip, whose lifted
    stretches come loose about one boundary layer per step. (The QP on the coarse mesh
    itself, its banded kernel, placed the contacts closer but needed more steps on
    stiff beds, up to the limit at 1e11 N/m^3, and a QP structure per mesh.)"""
    tab = problem.tab
    h_qp = (tab.x[-1] - tab.x[0]) / DEFAULT_DIVISIONS
    qp = solve_qp(tab, problem.clamp_left, problem.clamp_right, h_qp)
    weight = max(abs(float(np.sum(m.load[0::2]))), 1e-300)
    touch = qp.nodes[qp.force > QP_CONTACT * weight] if not qp.failed else qp.nodes
    mid = 0.5 * (m.nodes[:-1] + m.nodes[1:])
    near = np.zeros(mid.size, dtype=bool)
    for x in touch.tolist():
        near |= np.abs(mid - x) <= 0.5 * (h_qp + m.ell)
    if not near.any() and not m.fixed.any():
        near[:] = True
    return bonded_solution(m, near)


def _result(problem, foundation: Foundation, coarse: MeshSolution, fine: MeshSolution):
    """The :class:`FoundationEquilibrium` of the fine solution, its certificate and the
    error bound from the coarse one."""
    robot, m = problem.robot, fine.mesh
    pressure = fine.pressure
    lo, hi = float(m.nodes[0]), float(m.nodes[-1])
    contacts = tuple(
        Contact(ContactKind.FLAT, a, b, f, distributed_force=f, force_per_width=f / robot.width)
        for a, b in pressure.regions()
        for f in [pressure.force_between(a, b)]
    )
    reactions = _clamp_reactions(fine)
    converged = coarse.converged and fine.converged
    details = FoundationDetails(
        modulus=foundation.modulus,
        stiffness_per_length=m.kw,
        decay_length_m=(4 * min(problem.tab.EI) / m.kw) ** 0.25,
        error=_error_bound(robot, coarse, fine) if converged else None,
        newton_steps=(coarse.steps, fine.steps),
        residual=residual(fine),
        pressure=pressure,
        force_floor=max(map(abs, problem.tab.flat_moments)) / (hi - lo),
    )
    fields = dict(
        problem.result_fields(),
        contacts=contacts,
        clamp_reactions=reactions,
        pieces=_pieces(fine),
        iterations=coarse.steps + fine.steps,
        foundation=details,
    )
    if not converged:
        return FoundationEquilibrium(
            **fields,
            success=False,
            status=SolveStatus.NO_CONVERGENCE,
            message=f"not solved: Newton on the foundation did not converge in {MAX_NEWTON} "
            f"steps (coarse mesh: {coarse.converged}, fine mesh: {fine.converged})",
        )
    probe = FoundationEquilibrium(**fields, success=True, status=SolveStatus.CERTIFIED, message="")
    f_err, m_err = probe.balance_sums().errors()
    certified = max(f_err, m_err) <= BALANCE_TOLERANCE
    certificate = Certificate(f_err, m_err, float(np.min(_sample_heights(fine))), None)
    return FoundationEquilibrium(
        **fields,
        success=certified,
        status=SolveStatus.CERTIFIED if certified else SolveStatus.BALANCE,
        certificate=certificate,
        message=_message(foundation, details, certified),
    )


def _message(foundation: Foundation, details: FoundationDetails, certified: bool) -> str:
    err = details.error
    head = (
        "discretised solution on a Winkler foundation"
        if certified
        else "not certified: the discretised solution's balance error is above BALANCE_TOLERANCE"
    )
    return (
        f"{head} (k = {foundation.modulus:g} N/m^3, Hermite cubics on h = "
        f"{err.coarse_mesh_size_m * 1e3:.3g} mm and h/2, the h/2 solution; not an exact "
        "solution): pressure >= 0 and only where the strip is below the ground, force and "
        f"moment balance checked; error bound |h/2 - h|: shape {err.shape_m:.2g} m, half "
        f"forces {max(err.half_contact_force_N):.2g} N, actuator forces "
        f"{max(err.actuator_contact_force_N, default=0.0):.2g} N"
    )


def _pieces(sol: MeshSolution):
    """PPoly arrays: y per element (cubic in x - x_e) and M = EI (y'' - kappa0) (linear)."""
    m, a = sol.mesh, sol.coefficients
    ell = m.ell
    y = np.vstack([a[:, 3] / ell**3, a[:, 2] / ell**2, a[:, 1] / ell, a[:, 0]])
    moment = np.vstack([m.EI * 6 * a[:, 3] / ell**3, m.EI * (2 * a[:, 2] / ell**2 - m.kappa)])
    return m.nodes.copy(), y, moment


def _clamp_reactions(sol: MeshSolution) -> tuple[ClampReaction, ...]:
    """The clamps' force (up) and couple (counterclockwise) on the strip: the energy's
    gradient at the held dofs (what the clamp supplies for stationarity; converges as
    h^4, like the heights). The bending moment there is the couple's
    (:class:`ClampReaction`: -couple at a left clamp, +couple at a right one), not the
    end cubic's EI (y'' - kappa0), which converges as h^2 only."""
    m = sol.mesh
    if not m.fixed.any():
        return ()
    grad = full_gradient(sol)
    out = []
    for side, k, x in (("left", 0, m.nodes[0]), ("right", m.n_dof - 2, m.nodes[-1])):
        if m.fixed[k]:
            couple = float(grad[k + 1])
            bending = -couple if side == "left" else couple
            out.append(ClampReaction(side, float(grad[k]), couple, bending, float(x)))
    return tuple(out)


_SAMPLE_T = np.array([0.0, 0.25, 0.5, 0.75])


def _sample_heights(sol: MeshSolution, t=None) -> np.ndarray:
    """y at t = 0, 1/4, 1/2, 3/4 of every element and at the right end (left to right)."""
    a = sol.coefficients
    t = _SAMPLE_T if t is None else t
    inner = cubic(a[:, None, :], t[None, :]).ravel()
    return np.append(inner, a[-1].sum())


def _error_bound(robot, coarse: MeshSolution, fine: MeshSolution) -> FoundationError:
    """|Q_h/2 - Q_h| of the shape (at the fine mesh's nodes and midpoints, i.e. t = 0,
    1/4, 1/2, 3/4 of the coarse elements), the halves' and the actuators' forces."""
    shape = float(
        np.max(np.abs(_sample_heights(fine, np.array([0.0, 0.5])) - _sample_heights(coarse)))
    )
    lo, hi = float(fine.mesh.nodes[0]), float(fine.mesh.nodes[-1])
    edges = robot.table.segment_edges

    def forces(sol):
        p = sol.pressure
        return p.forces_on([lo, 0.0, hi]), p.forces_on(edges)[robot.actuator_indices]

    (hf, af), (hc, ac) = forces(fine), forces(coarse)
    return FoundationError(
        shape_m=shape,
        half_contact_force_N=tuple(np.abs(hf - hc).tolist()),
        actuator_contact_force_N=tuple(np.abs(af - ac).tolist()),
        coarse_mesh_size_m=float(np.max(coarse.mesh.ell)),
        fine_mesh_size_m=float(np.max(fine.mesh.ell)),
    )
