"""Beyond quasi-static: the strip's dynamics on the ground (issue #12).

The same strip as :func:`piezocrawl.solve` (piece table, payloads, natural curvature
from the voltages) as a dynamic small-slope Euler-Bernoulli beam: Hermite-cubic
elements (:mod:`piezocrawl.vibration`'s mesh and matrices), consistent mass, damping
from :func:`piezocrawl.damping.damping_matrix` (modal damping on the *free* strip's
modes), gravity and an incline. The unknowns are the vertical DOFs ``q`` (y, y' at the
nodes) and the horizontal position and velocity ``X_G``, ``V_G`` of the centre of
mass; material point ``s`` is at ``X_G + s - c(s) + cbar`` (:mod:`piezocrawl._dyn_model`),
so the horizontal motion comes out of Newton's law for the centre of mass,
``M dV_G/dt = -M g sin(theta) + sum of the friction forces``, not out of a rule.

Ground contact is unilateral at the nodes and at each element's lowest point
(:mod:`piezocrawl._dyn_points`, located every step), with Coulomb friction (static
coefficient on contacts that stuck in the previous step) and Newton's impact law,
integrated by
the Moreau-Jean time-stepping scheme (M. Jean, "The non-smooth contact dynamics
method", Comput. Methods Appl. Mech. Eng. 177, 1999; V. Acary & B. Brogliato,
"Numerical Methods for Nonsmooth Dynamical Systems", Springer 2008, ch. 10; Siconos'
``MoreauJeanOSI``): :mod:`piezocrawl._dyn_step` is the time loop,
:mod:`piezocrawl._dyn_contact` the per-step contact solve, :mod:`piezocrawl._dyn_drive`
the voltage waveforms. docs/model.md, section "Dynamics", gives the equations, their
assumptions and the checks.

>>> from piezocrawl import load_robot
>>> res = simulate_dynamics(load_robot("paper"), "forward", 10.0, cycles=1,
...                         settle_cycles=0)  # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ._dyn_drive import check_waveform, gait_voltages
from ._dyn_model import build_strip
from ._dyn_result import THETA, DynamicsResult, build_result
from ._dyn_setup import (
    foundation_element,
    initial_state,
    make_setup,
    one_blas_thread,
    run_setup,
)
from .damping import Damping
from .errors import ConfigError
from .vibration import cantilever_modes

__all__ = [
    "DynamicsResult",
    "THETA",
    "clamped_actuator_modes",
    "foundation_step",
    "model_nodes",
    "simulate_dynamics",
    "simulate_voltages",
]

DT_PER_STEP = 200
"""Automatic time step: at least this many time steps per gait step ..."""
DT_MAX = 1e-3
"""... and never longer than this, s (resolves the strip's bending modes up to ~100 Hz
with 10 steps per period; the implicit scheme stays stable beyond)."""


def clamped_actuator_modes(robot, n: int = 2) -> np.ndarray:
    """First ``n`` bending frequencies (Hz) of the first actuator clamped at one end
    (:func:`piezocrawl.vibration.cantilever_modes`, paper Fig. 24)."""
    return np.asarray(cantilever_modes(robot, n_modes=n).frequencies[:n])




def _positive_int(name, value, low=1):
    if not (isinstance(value, (int, np.integer)) and value >= low):
        raise ConfigError(f"{name}: allowed a whole number >= {low}, got {value!r}")
    return int(value)


UNVERIFIED_MOTION = (
    "unverified: on the rigid ground the motion per cycle and the speed do not converge "
    "to 2 % when the time step is halved at 10 Hz (the cycles scatter by 10-15 %: "
    "per_cycle_se_m is the standard error of their mean; impacts on a rigid ground have "
    "no time scale a step resolves); the low-frequency limit is met on a robot with "
    "decisive friction decisions, and the shapes and contact forces are checked (free "
    "vibration, static limit, energy balance; docs/model.md, Dynamics). On a "
    "Winkler foundation (ground=Foundation(k0), --ground-modulus) every check is met"
)
"""The note of every gait run on the rigid ground: issue #12's step-convergence check
is not met there (docs/model.md, "Time-step convergence at 10 Hz")."""

CHECKED_ON_FOUNDATION = (
    "checked on a Winkler foundation (measured: the paper robot on Foundation(1e9)): at "
    "the automatic step (1 / omega_c) the motion per cycle at 10 Hz is periodic and "
    "moves 0.3 % on halving the step, at 0.2 Hz it is the quasi-static gait's on the "
    "same ground within 1.2 % (at the automatic step and at 0.25 ms), at rest the shape "
    "is solve's within 0.5 um "
    "(docs/model.md, Dynamics on a Winkler foundation)"
)
"""The note of a gait run on a :class:`~piezocrawl.ground.Foundation` at the automatic
step or a shorter one: all of issue #12's checks are met there."""

UNVERIFIED_STEP_ON_FOUNDATION = (
    "unverified: the time step is longer than the foundation's 1 / omega_c, which the "
    "10 Hz step check needs (at 4 times it the cycles are irregular); give dt=None"
)
"""The note of a gait run on a foundation with a step longer than
:func:`foundation_step`."""


def motion_verified(notes) -> bool:
    """Whether a run's motion per cycle is verified: none of its notes says
    "unverified"."""
    return not any(n.startswith("unverified") for n in notes)


@one_blas_thread
def simulate_dynamics(
    robot,
    gait="forward",
    frequency: float = 10.0,
    *,
    cycles: int = 4,
    settle_cycles: int = 2,
    waveform: str = "ramp",
    ramp_fraction: float = 0.25,
    mu=0.3,
    mu_static=None,
    incline_deg: float = 0.0,
    ground=None,
    damping: Damping | None = None,
    restitution: float = 0.0,
    dt: float | None = None,
    max_element_length: float = 5e-3,
    frames_per_cycle: int = 50,
    allow_out_of_rating: bool = False,
    masses=(),
    theta: float = THETA,
) -> DynamicsResult:
    """Drive ``robot`` with ``gait`` at ``frequency`` (Hz) and integrate its dynamics.

    The run starts at rest in the quasi-static equilibrium of the gait's last state
    (where a cycle starts, as in :func:`piezocrawl.gait.simulate_gait`), runs
    ``cycles`` cycles and measures the motion of the centre of mass over the last
    ``cycles - settle_cycles``. ``dt=None``: the largest step with at least
    :data:`DT_PER_STEP` time steps per gait step and at most :data:`DT_MAX` (on a
    :class:`~piezocrawl.ground.Foundation`, at most ``1 / omega_c``, its bounce's
    angular frequency: :func:`foundation_step`), rounded so that every gait step has a
    whole number of them. The other parameters are as in
    :func:`piezocrawl.gait.simulate_gait` and the module docstring.
    """
    from .gait import Gait, load_gait

    if not (isinstance(frequency, (int, float)) and math.isfinite(frequency)
            and 0 < frequency <= 1000):
        raise ConfigError(f"frequency: allowed 0 < f <= 1000 Hz, got {frequency!r}")
    cycles = _positive_int("cycles", cycles)
    if not (isinstance(settle_cycles, (int, np.integer)) and 0 <= settle_cycles < cycles):
        raise ConfigError(f"settle_cycles: allowed 0 .. cycles - 1 = {cycles - 1}, got "
                          f"{settle_cycles!r}")
    frames_per_cycle = _positive_int("frames_per_cycle", frames_per_cycle)
    check_waveform(waveform, ramp_fraction)
    if not isinstance(gait, Gait):
        gait = load_gait(robot, gait, allow_out_of_rating=allow_out_of_rating)
    states = np.asarray(gait.states, dtype=float)
    n = len(states)
    step_time = 1.0 / (frequency * n)
    if dt is None:
        per_step = max(DT_PER_STEP, math.ceil(step_time / _dt_max(robot, ground)))
    else:
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 0 < dt <= step_time):
            raise ConfigError(f"dt: allowed 0 < dt <= the gait step {step_time:g} s, got {dt!r}")
        per_step = max(1, round(step_time / dt))
    spc = per_step * n
    h = 1.0 / (frequency * spc)
    setup = make_setup(robot, masses=masses, ground=ground, damping=damping,
                   restitution=restitution, incline_deg=incline_deg, mu=mu,
                   mu_static=mu_static, clamp=None, max_element_length=max_element_length,
                   theta=theta)
    times = np.arange(cycles * spc + 1) * h
    volts = gait_voltages(states, frequency, times, waveform, ramp_fraction)
    q0, v0 = initial_state(setup, robot, None, states[-1], masses, ground, None,
                            allow_out_of_rating)
    stride = max(1, spc // frames_per_cycle)
    out = run_setup(setup, volts, h, q0, v0, stride, spc)
    notes = [f"time step {h:.3g} s ({spc} per cycle), theta = {theta:g}",
             "damping: modal on the free strip's modes" if (damping or robot.damping).model
             == "modal" else "damping: Rayleigh",
             _motion_note(robot, ground, h, setup.foundation[2].size > 0)]
    return build_result(setup, out, volts, h, stride, spc, frequency, cycles, settle_cycles,
                   waveform, notes)


def _motion_note(robot, ground, h, on_foundation) -> str:
    if not on_foundation:
        return UNVERIFIED_MOTION
    if h <= foundation_step(robot, ground) * (1 + 1e-9):
        return CHECKED_ON_FOUNDATION
    return UNVERIFIED_STEP_ON_FOUNDATION


def foundation_step(robot, ground) -> float:
    """The longest step that resolves the strip's bounce on a Winkler foundation,
    ``1 / omega_c`` with ``omega_c = sqrt(k0 b / m')`` (the lightest piece's ``m'``):
    38 us for the paper robot on ``Foundation(1e9)``. At 10 Hz the motion per cycle
    is irregular with four times that step (its bounce unresolved, ``omega_c h = 3.3``)
    and changes by 0.3 % between this step and half of it (docs/model.md, "Dynamics on
    a Winkler foundation")."""
    m_line = float(np.min(np.asarray(robot.table.mass_per_length, dtype=float)))
    return 1.0 / math.sqrt(ground.modulus * robot.width / m_line)


def _dt_max(robot, ground) -> float:
    from .ground import Foundation

    if isinstance(ground, Foundation):
        return min(DT_MAX, foundation_step(robot, ground))
    return DT_MAX


@one_blas_thread
def simulate_voltages(
    robot,
    voltages: Callable[[float], np.ndarray] | np.ndarray,
    duration: float,
    dt: float,
    *,
    ground=None,
    clamp: str | None = None,
    initial=None,
    mu=0.3,
    mu_static=None,
    incline_deg: float = 0.0,
    damping: Damping | None = None,
    restitution: float = 0.0,
    max_element_length: float = 5e-3,
    frames: int = 1000,
    masses=(),
    theta: float = THETA,
    allow_out_of_rating: bool = True,
) -> DynamicsResult:
    """The same integrator under given voltages: constant (one value per actuator) or a
    function of time returning them, for ``duration`` s with step ``dt``.

    ``ground="none"`` removes the ground (free flight; with ``clamp="left"`` or
    ``"right"`` a cantilever); ``initial`` is an :class:`~piezocrawl.Equilibrium`, a
    pair ``(q, v)`` of arrays in the model's DOFs (y, y' at :func:`model_nodes`), or
    None (the equilibrium at the first voltages, at rest). The result has no cycles
    (``per_cycle_m`` is nan).
    """
    if not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"duration: allowed > 0 s, got {duration!r}")
    if not (math.isfinite(dt) and 0 < dt <= duration):
        raise ConfigError(f"dt: allowed 0 < dt <= duration, got {dt!r}")
    n_steps = max(1, round(duration / dt))
    times = np.arange(n_steps + 1) * dt
    if callable(voltages):
        volts = np.array([np.asarray(voltages(t), dtype=float) for t in times])
    else:
        volts = np.tile(np.asarray(voltages, dtype=float), (n_steps + 1, 1))
    if volts.ndim != 2 or volts.shape[1] != robot.n_actuators:
        raise ConfigError(f"voltages: allowed {robot.n_actuators} values per time, got shape "
                          f"{volts.shape[1:]}")
    setup = make_setup(robot, masses=masses, ground=ground, damping=damping,
                   restitution=restitution, incline_deg=incline_deg, mu=mu,
                   mu_static=mu_static, clamp=clamp, max_element_length=max_element_length,
                   theta=theta)
    if initial is None and isinstance(ground, str):
        q0, v0 = np.zeros(setup.model.ndof), np.zeros(setup.model.ndof)  # straight, at rest
    else:
        ground_solve = None if isinstance(ground, str) else ground
        q0, v0 = initial_state(setup, robot, initial, volts[0], masses, ground_solve, clamp,
                                allow_out_of_rating)
    q0[np.setdiff1d(np.arange(q0.size), setup.free)] = 0.0
    stride = max(1, n_steps // _positive_int("frames", frames))
    out = run_setup(setup, volts, dt, q0, v0, stride, n_steps)
    return build_result(setup, out, volts, dt, stride, n_steps, None, 0, 0, "given", [])


def model_nodes(robot, *, masses=(), max_element_length: float = 5e-3,
                ground=None) -> np.ndarray:
    """The nodes (m from the centre) of the model :func:`simulate_voltages` builds: its
    DOFs are (y, y') at each, in order (on a :class:`~piezocrawl.ground.Foundation` the
    elements are shortened to resolve its boundary layer, as the run does)."""
    from .ground import Foundation

    pm = [(p.position, p.mass) for p in robot.payloads] + [(float(a), float(b)) for a, b in masses]
    if isinstance(ground, Foundation):
        max_element_length = min(max_element_length, foundation_element(robot, ground))
    return build_strip(robot, pm, max_element_length).nodes
