"""The driver of a solve on platforms or a profile: checks, springs, the result.

Private module. :func:`solve_ground` is what :func:`piezocrawl.solve` runs when given
``ground=`` :class:`~piezocrawl.ground.Platforms` or
:class:`~piezocrawl.ground.Profile`. Rigid grounds take one exact search
(:func:`piezocrawl._ground_search.solve_on_ground`). Spring-mounted platforms (scales)
take an outer iteration on their heights: each platform's top sits at
``h_i = height_i - F_i / k_i`` under the total force ``F_i`` on it, so Newton (a
difference Jacobian, backtracking on the residual) solves
``R_i(h) = k_i (height_i - h_i) - F_i(h) = 0``, every inner solve exact and certified,
until ``max |R_i| <= SPRING_TOLERANCE`` times the weight; the residual reached is
:attr:`~piezocrawl.equilibrium.Equilibrium.spring_residual`.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ._ground_qp import platform_of
from ._ground_search import solve_on_ground
from ._grounded import beam_features
from .equilibrium import (
    BALANCE_TOLERANCE,
    STATUS_MESSAGES,
    Equilibrium,
    SolveStatus,
    checked_result,
    with_ground,
)
from .errors import ConfigError, NoEquilibriumError
from .ground import Foundation, Platforms, Profile

SPRING_TOLERANCE = 1e-9
"""Relative to the weight: the spring iteration stops when every platform's spring
force k (height - h) equals the force on it to this (what the result reports as
``spring_residual``, N)."""
SPRING_MAX_ITER = 30
HEIGHT_STEP = 1e-8
"""Relative to the strip length: the difference step of a platform height."""
CARRY_MARGIN = 1e-9
"""Relative to the strip length: a centre of mass closer than this to the outer edge of
the platforms under the strip balances on it, a knife edge taken as not carried."""
MIN_STEP = 1e-3
"""The smallest fraction of a Newton step on the heights the line search tries."""


def check_ground(ground, problem) -> None:
    """Raise :class:`ConfigError` for a ground the exact solver cannot take, and
    :class:`NoEquilibriumError` for one that cannot carry the strip."""
    if isinstance(ground, Foundation):
        raise ConfigError(
            "ground: a Foundation (Winkler) is solved by solve(..., ground=Foundation(k)) "
            "alone (a discretised solution), not by Prepared.solve or solve_many"
        )
    if not isinstance(ground, Platforms | Profile):
        raise ConfigError(f"ground: expected None, Platforms or Profile, got {ground!r}")
    if isinstance(ground, Profile):
        ground.check_covers(problem.tab.x0, problem.tab.x1)
    if problem.clamp_left or problem.clamp_right:
        raise ConfigError("clamp: not supported with a ground other than the flat one")
    if problem.g == 0:
        raise ConfigError("g: 0 is not supported with a ground other than the flat one")
    if isinstance(ground, Platforms):
        _check_carried(ground, problem)


def _check_carried(ground: Platforms, problem) -> None:
    tab = problem.tab
    idx = platform_of(ground, tab.x0, tab.x1)
    if not idx:
        raise NoEquilibriumError(
            "no equilibrium: no platform lies under the strip "
            f"({tab.x0 * 1e3:g} .. {tab.x1 * 1e3:g} mm)"
        )
    lo = max(ground.platforms[idx[0]].start, tab.x0)
    hi = min(ground.platforms[idx[-1]].end, tab.x1)
    sums = problem.weight_sums
    # the weights' moment about the centre over their force: the centre of mass
    com = sums[1] / sums[0] if sums and sums[0] else 0.0
    margin = CARRY_MARGIN * (tab.x1 - tab.x0)
    if not lo + margin < com < hi - margin:
        raise NoEquilibriumError(
            f"no equilibrium: the platforms do not carry the strip (its centre of mass at "
            f"{com * 1e3:.4g} mm is not over {lo * 1e3:g} .. {hi * 1e3:g} mm, where the "
            "platforms under it reach): it would tip off"
        )


def solve_ground(problem, ground, mesh_size=None, raise_on_failure=True) -> Equilibrium:
    """The certified equilibrium of ``problem`` on ``ground`` (module docstring); a
    failure raises :class:`NoEquilibriumError` or, if not ``raise_on_failure``, has
    ``success=False`` (with a warning) and says why."""
    check_ground(ground, problem)
    if isinstance(ground, Platforms) and not ground.rigid:
        eq = _springs(problem, ground, mesh_size)
    else:
        eq = _rigid(problem, ground, None, mesh_size)
    if not eq.success:
        if raise_on_failure:
            raise NoEquilibriumError(eq.message)
        warnings.warn(eq.message, RuntimeWarning, stacklevel=4)
    return eq


def _rigid(problem, ground, heights, mesh_size, nit=0, tried=0) -> Equilibrium:
    sol, run = solve_on_ground(problem, ground, heights, mesh_size)
    tried += run["tried"]
    nit += run["nit"]
    if sol is None:
        return _failure(problem, ground, run, tried, nit)
    features = beam_features(sol.touches)
    eq = checked_result(problem, features, sol.check, tried, nit, BALANCE_TOLERANCE)
    forces = None
    if isinstance(ground, Platforms):
        forces = [0.0] * len(ground)
        owner = platform_of(ground, problem.tab.x0, problem.tab.x1)
        for t, c in zip(sol.touches, eq.contacts, strict=True):
            forces[owner[t.support]] += c.force
        if heights is None:
            heights = [p.height for p in ground]
    return with_ground(eq, ground, sol.touches, forces, heights, None)


def _failure(problem, ground, run, tried, nit) -> Equilibrium:
    tab = problem.tab
    status = SolveStatus.COMPLEMENTARITY
    eq = Equilibrium(
        contacts=(),
        clamp_reactions=(),
        pieces=(np.array([tab.x0, tab.x1]), np.zeros((1, 1)), np.zeros((1, 1))),
        success=False,
        message=f"{STATUS_MESSAGES[status]} (on the given ground, from every QP start; "
        f"last: {run['last'] or 'no topology solved'})",
        iterations=nit,
        status=status,
        topologies_tried=tried,
        **problem.result_fields(),
    )
    return with_ground(eq, ground, (), None, None, None)


def _springs(problem, ground: Platforms, mesh_size) -> Equilibrium:
    """The outer Newton iteration on the spring-mounted platforms' heights (module
    docstring): a fixed-point step from the rigid solution first, then Newton steps
    with a difference Jacobian, each halved until the residual falls."""
    tops = np.array([p.height for p in ground])
    k = np.array([np.inf if p.stiffness is None else p.stiffness for p in ground])
    springs = np.flatnonzero(np.isfinite(k))
    tol = SPRING_TOLERANCE * problem.g * problem.total_mass
    step = HEIGHT_STEP * (problem.tab.x1 - problem.tab.x0)
    counts = [0, 0]

    def state(h):
        """(result, residual) with the platform tops at ``h``."""
        eq = _rigid(problem, ground, h, mesh_size, *counts)
        counts[:] = [eq.iterations, eq.topologies_tried]
        if not eq.success:
            raise _InnerFailure(eq)
        F = np.array(eq.platform_forces)
        return eq, k[springs] * (tops[springs] - h[springs]) - F[springs]

    h = tops.copy()
    try:
        eq, r = state(h)
        h[springs] -= r / k[springs]  # the sink of the rigid solution's forces
        eq, r = state(h)
        for _ in range(SPRING_MAX_ITER):
            if np.max(np.abs(r)) <= tol:
                break
            J = np.empty((springs.size, springs.size))
            for j, s in enumerate(springs):
                hj = h.copy()
                hj[s] += step
                J[:, j] = (state(hj)[1] - r) / step
            dh, t = np.linalg.solve(J, -r), 1.0
            while True:
                trial = h.copy()
                trial[springs] += t * dh
                eq_t, r_t = state(trial)
                if np.max(np.abs(r_t)) < np.max(np.abs(r)) or t < MIN_STEP:
                    break
                t *= 0.5
            h, eq, r = trial, eq_t, r_t
    except _InnerFailure as failed:
        return failed.eq
    residual = float(np.max(np.abs(r)))
    if residual > tol:
        eq = _not_converged(eq, residual, tol)
    return with_ground(eq, ground, eq.topology, eq.platform_forces, h.tolist(), residual)


class _InnerFailure(Exception):
    """An inner solve of the spring iteration was not certified (``eq`` says why)."""

    def __init__(self, eq):
        super().__init__(eq.message)
        self.eq = eq


def _not_converged(eq: Equilibrium, residual: float, tol: float) -> Equilibrium:
    """``eq`` marked failed (status 1): the spring iteration did not converge."""
    status = SolveStatus.BALANCE
    failed = dataclasses.replace(
        eq,
        success=False,
        status=status,
        message=f"{STATUS_MESSAGES[status]} (the platforms' springs: residual "
        f"{residual:.3g} N after {SPRING_MAX_ITER} iterations, above {tol:.3g} N)",
    )
    return failed
