"""A dynamic run's set-up: the checked inputs, the assembled model and its matrices
(:class:`Setup`), the initial state, and the call of the compiled time loop."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ._dyn_foundation import foundation_points
from ._dyn_model import StripModel, build_strip
from ._dyn_points import gather, shape_row
from ._dyn_step import STATUS_OK, run_loop
from .damping import Damping, damping_matrix
from .errors import ConfigError
from .friction import friction_at

_BLAS = None


def one_blas_thread(fn):
    """Run ``fn`` with the BLAS/LAPACK libraries on one thread (threadpoolctl).

    The strip's matrices are a few hundred rows: threaded BLAS gains nothing on them and
    its threads spin. On the shared two-core machine a 10 Hz cycle of the paper robot
    on the rigid ground took 1.07 s of CPU with OpenBLAS's default threads and 0.18 s
    with one (a cycle on ``Foundation(1e9)`` 8.5 s and 2.1 s). And it makes a run's
    bits independent of the machine's thread count: the rigid 10 Hz motion grows a
    round-off difference ~1e7-fold in a gait step, so a different summation order
    (threads split the products differently) gave another first cycle (-38.8 against
    -36.3 um). The whole run is on one thread, its quasi-static start included: that
    start's last bits depend on the threads too."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        global _BLAS
        if _BLAS is None:
            from threadpoolctl import ThreadpoolController

            _BLAS = ThreadpoolController()
        with _BLAS.limit(limits=1, user_api="blas"):
            return fn(*args, **kwargs)

    return wrapper


@dataclass(frozen=True)
class Setup:
    """What a run needs besides its voltages: the model and its matrices."""

    model: StripModel
    C: np.ndarray
    free: np.ndarray
    contact_node: np.ndarray
    mu_k: np.ndarray
    mu_s: np.ndarray
    gx: np.ndarray
    gh: np.ndarray
    g_normal: float
    g_tan: float
    restitution: float
    theta: float
    foundation: tuple = (np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0), np.zeros(0))
    """A Winkler foundation's (element, t, spring, dashpot) per slot
    (:func:`piezocrawl._dyn_foundation.foundation_points`); empty on a rigid ground."""


def make_setup(robot, *, masses, ground, damping, restitution, incline_deg, mu, mu_static,
           clamp, max_element_length, theta) -> Setup:
    if not (math.isfinite(max_element_length) and 0 < max_element_length <= 0.05):
        raise ConfigError(f"max_element_length: allowed 0 < h <= 0.05 m, got "
                          f"{max_element_length!r}")
    if not (math.isfinite(restitution) and 0 <= restitution <= 1):
        raise ConfigError(f"restitution: allowed 0 .. 1, got {restitution!r}")
    if not (math.isfinite(incline_deg) and abs(incline_deg) < 45):
        raise ConfigError(f"incline_deg: allowed -45 < theta < 45 degrees, got {incline_deg!r}")
    if not (math.isfinite(theta) and 0.5 <= theta <= 1):
        raise ConfigError(f"theta: allowed 0.5 .. 1, got {theta!r}")
    if clamp not in (None, "left", "right"):
        raise ConfigError(f"clamp: allowed None, 'left' or 'right', got {clamp!r}")
    damping = robot.damping if damping is None else damping
    if not isinstance(damping, Damping):
        raise ConfigError(f"damping: allowed a piezocrawl.damping.Damping, got {damping!r}")
    pm = [(p.position, p.mass) for p in robot.payloads] + [(float(a), float(b)) for a, b in masses]
    from .ground import Foundation, Profile

    if isinstance(ground, Foundation):
        max_element_length = min(max_element_length, foundation_element(robot, ground))
    model = build_strip(robot, pm, max_element_length)
    C = damping_matrix(model.K, model.M, damping)
    n = model.nodes.size
    free = np.arange(2 * n)
    contact = np.ones(n, dtype=bool)
    if clamp == "left":
        free, contact[0] = free[2:], False
    elif clamp == "right":
        free, contact[-1] = free[:-2], False
    gx, gh = np.zeros(1), np.zeros(1)
    foundation = Setup.foundation
    if isinstance(ground, str) and ground == "none":
        contact[:] = False
    elif isinstance(ground, Foundation):
        foundation = foundation_points(model, robot.table.mass_per_length, ground.modulus,
                                       robot.width, restitution, contact)
    elif ground is not None:
        if not isinstance(ground, Profile):
            raise ConfigError(f"ground: allowed None (rigid flat), 'none' (no ground), a "
                              f"piezocrawl.ground.Profile or a piezocrawl.ground.Foundation, "
                              f"got {type(ground).__name__}")
        gx, gh = np.asarray(ground.x, dtype=float), np.asarray(ground.height, dtype=float)
    # per contact slot: the nodes, then the elements' interior points (at their middles)
    slots = np.concatenate([model.nodes, 0.5 * (model.nodes[1:] + model.nodes[:-1])])
    mu_k = friction_at(mu, robot, slots, "mu")
    mu_s = mu_k if mu_static is None else friction_at(mu_static, robot, slots, "mu_static")
    if np.any(mu_s < mu_k):
        raise ConfigError("mu_static: allowed >= mu (the kinetic coefficient) everywhere")
    th = math.radians(incline_deg)
    g = robot.gravity
    return Setup(model, C, free, contact, mu_k, mu_s, gx, gh, g * math.cos(th),
                  g * math.sin(th), float(restitution), float(theta), foundation)


FOUNDATION_ELEMENTS = 3
"""Elements per length of the foundation's boundary layer ``(4 EI / (k0 b))^(1/4)``
(the decay length of the beam-on-foundation solution, Hetenyi 1946): 5 mm elements on
``Foundation(1e9)`` (a 6.4 mm layer under the paper robot) put its tip 16 um off the
exact ``solve``; 2.1 mm (three per layer) 1.8 um, and 1.25 mm 0.4 um."""


def foundation_element(robot, ground) -> float:
    """The longest element that resolves ``ground``'s boundary layer under ``robot``."""
    ei = float(np.min(np.asarray(robot.table.EI, dtype=float)))
    return (4 * ei / (ground.modulus * robot.width)) ** 0.25 / FOUNDATION_ELEMENTS


def run_setup(setup: Setup, volts: np.ndarray, dt: float, q0, v0, stride: int,
         steps_per_cycle: int):
    m = setup.model
    ndof = m.ndof
    W = m.M + dt * setup.theta * setup.C + (dt * setup.theta) ** 2 * m.K
    f = setup.free
    Winv = np.zeros((ndof, ndof))
    Winv[np.ix_(f, f)] = np.linalg.inv(W[np.ix_(f, f)])
    Winv = 0.5 * (Winv + Winv.T)
    n_steps = len(volts) - 1
    out = run_loop(
        Winv, m.M, np.ascontiguousarray(setup.C), m.K, setup.theta, dt, n_steps,
        m.f_gravity * setup.g_normal, m.f_residual, np.ascontiguousarray(m.F_V),
        np.ascontiguousarray(volts),
        m.A_local, m.B, m.centre_node, m.total_mass, m.nodes, setup.contact_node,
        setup.mu_k, setup.mu_s, setup.restitution, setup.g_tan, setup.gx, setup.gh,
        np.asarray(q0, dtype=float), np.asarray(v0, dtype=float), 0.0, 0.0, stride,
        steps_per_cycle, *setup.foundation,
    )
    if out[-1] != STATUS_OK:
        raise RuntimeError("dynamics: the contact LCP did not converge (Murty's pivoting)")
    return out


def initial_state(setup: Setup, robot, initial, volts0, masses, ground, clamp,
                   allow_out_of_rating):
    """(q, v): given, or the quasi-static equilibrium at ``volts0`` at rest."""
    m = setup.model
    if initial is not None and not hasattr(initial, "height"):
        q, v = (np.asarray(a, dtype=float) for a in initial)
        if q.shape != (m.ndof,) or v.shape != (m.ndof,):
            raise ConfigError(f"initial: allowed (q, v), two arrays of {m.ndof} DOFs "
                              f"(y, y' at the nodes), got shapes {q.shape}, {v.shape}")
        return q.copy(), v.copy()
    eq = initial
    if eq is None:
        from .solver import solve

        kw = {} if ground is None else {"ground": ground}
        eq = solve(robot, volts0, masses=masses, g=setup.g_normal, clamp=clamp,
                   allow_out_of_rating=allow_out_of_rating, **kw)
    q = np.zeros(m.ndof)
    q[0::2] = eq.height(m.nodes)
    q[1::2] = eq.slope(m.nodes)
    if setup.foundation[2].size:
        return foundation_equilibrium(setup, q, volts0), np.zeros(m.ndof)
    return mesh_equilibrium(setup, q, volts0), np.zeros(m.ndof)


def foundation_equilibrium(setup: Setup, q: np.ndarray, volts) -> np.ndarray:
    """The finite-element equilibrium on the foundation's springs nearest ``q``:
    ``(K + sum over the pressed slots of k_i H_i^T H_i) q = f``, the pressed set
    (``H_i q < 0``) found by iteration from ``q``'s (a tensionless spring bed: the set
    settles in a few rounds; a clamp's DOFs kept)."""
    m = setup.model
    fe, ft, fk, _ = setup.foundation
    fr = setup.free
    H = np.zeros((fe.size, m.ndof))
    row = np.zeros(4)
    for i in range(fe.size):
        e = fe[i]
        shape_row(ft[i], m.nodes[e + 1] - m.nodes[e], row)
        H[i, 2 * e: 2 * e + 4] = row
    f = m.f_gravity * setup.g_normal + m.f_residual + m.F_V @ np.asarray(volts, dtype=float)
    pressed = (H @ q < 0) & (fk > 0)
    fixed = np.setdiff1d(np.arange(m.ndof), fr)
    out = q.copy()
    for _ in range(4 * fe.size):
        Kt = m.K + (H[pressed].T * fk[pressed]) @ H[pressed]
        out = q.copy()
        out[fr] = np.linalg.solve(Kt[np.ix_(fr, fr)], f[fr] - Kt[np.ix_(fr, fixed)] @ q[fixed])
        new = (H @ out < 0) & (fk > 0)
        if np.array_equal(new, pressed):
            break
        pressed = new
    return out


TOUCH = 1e-9
"""A contact point of an exact equilibrium this close to the ground (m) is held."""


def _candidates(setup: Setup, q: np.ndarray) -> dict:
    """{slot: (element, t, gap)} of :func:`piezocrawl._dyn_points.gather` at rest at
    ``q`` (the horizontal positions taken as ``s``: the contraction moves a profile's
    heights by 0.1 mm at most)."""
    m = setup.model
    n = m.nodes.size + m.n_elements
    c_e, c_slot = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    c_t, c_gap, c_x = np.zeros(n), np.zeros(n), np.zeros(n)
    count, _ = gather(q, m.nodes, setup.contact_node, 0.0, np.zeros(m.nodes.size), 0.0,
                      setup.gx, setup.gh, c_e, c_t, c_slot, c_gap, c_x)
    return {int(c_slot[i]): (int(c_e[i]), float(c_t[i]), float(c_gap[i]))
            for i in range(count)}


def _held_solve(setup: Setup, f: np.ndarray, q: np.ndarray, held: dict):
    """K q = f + H^T lam with the held points on the ground (H q = ground), the clamped
    DOFs kept: (q, lam), by the saddle-point system."""
    m = setup.model
    fr = setup.free
    fixed = np.setdiff1d(np.arange(m.ndof), fr)
    H = np.zeros((len(held), m.ndof))
    g = np.zeros(len(held))
    row = np.zeros(4)
    for i, (e, t, ground) in enumerate(held.values()):
        shape_row(t, m.nodes[e + 1] - m.nodes[e], row)
        H[i, 2 * e: 2 * e + 4] = row
        g[i] = ground
    nf = fr.size
    A = np.zeros((nf + len(held), nf + len(held)))
    A[:nf, :nf] = m.K[np.ix_(fr, fr)]
    A[:nf, nf:] = -H[:, fr].T
    A[nf:, :nf] = H[:, fr]
    rhs = np.concatenate([f[fr] - m.K[np.ix_(fr, fixed)] @ q[fixed], g - H[:, fixed] @ q[fixed]])
    sol = np.linalg.solve(A, rhs)
    out = q.copy()
    out[fr] = sol[:nf]
    return out, sol[nf:]


def mesh_equilibrium(setup: Setup, q: np.ndarray, volts) -> np.ndarray:
    """The finite-element equilibrium nearest the exact one ``q``: the contact points
    (nodes and the elements' lowest points, :func:`piezocrawl._dyn_points.gather`)
    that touch the ground (within :data:`TOUCH`) held on it, the rest solved from
    ``K q = f + H^T lam``, then points that sink below the ground added to the held set
    (the deepest first) and held points the ground would pull released, until neither
    is left (an active-set solve of the mesh's static contact problem, started from
    the exact contacts; an interior point held keeps its t, the place it touched).
    The exact shape is not an equilibrium of the mesh; starting from it would ring the
    strip (and, on a slope, let it slip before it settles)."""
    m = setup.model
    if not setup.contact_node.any():
        return q
    clamped = m.ndof - setup.free.size
    ground = (lambda x: np.interp(x, setup.gx, setup.gh)) if setup.gx.size > 1 else \
        (lambda x: setup.gh[0] + 0.0 * x)
    held = {}
    for slot, (e, t, gap) in _candidates(setup, q).items():
        if gap <= TOUCH:
            held[slot] = (e, t, float(ground(m.nodes[e] + t * (m.nodes[e + 1] - m.nodes[e]))))
    if len(held) + clamped < 2:
        return q  # nothing holds the strip still: keep the given shape
    f = m.f_gravity * setup.g_normal + m.f_residual + m.F_V @ np.asarray(volts, dtype=float)
    out = q
    for _ in range(4 * m.nodes.size):
        out, lam = _held_solve(setup, f, q, held)
        cand = _candidates(setup, out)
        sunk = {k: c for k, c in cand.items() if k not in held and c[2] < -TOUCH}
        pulled = [k for k, lk in zip(held, lam, strict=True) if lk < 0]
        if not sunk and not pulled:
            break
        if sunk:
            k = min(sunk, key=lambda j: sunk[j][2])  # the deepest first
            e, t, _ = sunk[k]
            held[k] = (e, t, float(ground(m.nodes[e] + t * (m.nodes[e + 1] - m.nodes[e]))))
        else:
            del held[min(pulled, key=lambda j: lam[list(held).index(j)])]
    return out
