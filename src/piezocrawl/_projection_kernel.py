"""The compiled horizontal projection of a friction increment's shape slips (numba).

:func:`table` is a shape's projection table (each piece's slope as a cubic and the
cumulative deficit ``int (1 - cos(atan y'))`` at its breakpoints) and :func:`slips` the
motion of material points between two shapes' tables: what
:func:`piezocrawl.friction_rules.shape_slips` asks at every substep of a gait, one
compiled call each; :func:`positions` is a shape's horizontal positions from its pieces
(:meth:`piezocrawl.equilibrium.Equilibrium.horizontal_position` where the solver runs
compiled). Its numpy twins, :attr:`piezocrawl.equilibrium.Equilibrium.projection_table`
(which calls :func:`table` where the solver runs compiled) and
:func:`piezocrawl.equilibrium.horizontal_displacement`, are the same operations in the
same order (``tests/test_friction.py`` compares the bits), including the Gauss rule's
weighted sum, which both add node after node (:func:`_deficit`): a BLAS product adds in
an order a loop cannot follow, and differs from this in the last bits only (a relative
1e-16 of a deficit, far inside the friction tie tolerance;
``tests/test_friction_ties.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _deficit(c3, c2, c1, c0, w, nodes, weights):
    """``int_0^w (1 - cos(atan y'(t))) dt`` for the cubic slope ``y' = c3 t^3 + ... + c0``
    by the Gauss rule ``nodes``, ``weights`` on [0, 1]: each node's integrand (no
    cancellation: ``s^2 / (sqrt(1 + s^2) (1 + sqrt(1 + s^2)))``) times its weight, added
    in the nodes' order, then times ``w``."""
    acc = 0.0
    for j in range(nodes.shape[0]):
        t = w * nodes[j]
        yp = ((c3 * t + c2) * t + c1) * t + c0
        q = yp * yp
        r = math.sqrt(1.0 + q)
        f = (q / (r * (1.0 + r))) * weights[j]
        acc = f if j == 0 else acc + f
    return w * acc


@njit(cache=True)
def table(breaks, ycoef, nodes, weights):
    """A shape's projection table from its breakpoints (n + 1) and quartics ``ycoef``
    (5, n; highest power first): (slope (n, 4): y' of each piece as a cubic in the local
    coordinate, highest power first; deficit (n + 1): 0, then the pieces' deficits added
    in order, as numpy's cumsum)."""
    n = breaks.shape[0] - 1
    slope = np.empty((n, 4))
    deficit = np.empty(n + 1)
    deficit[0] = 0.0
    acc = 0.0
    for i in range(n):
        for p in range(4):
            slope[i, p] = ycoef[p, i] * (4.0 - p)
        part = _deficit(slope[i, 0], slope[i, 1], slope[i, 2], slope[i, 3],
                        breaks[i + 1] - breaks[i], nodes, weights)
        acc = part if i == 0 else acc + part
        deficit[i + 1] = acc
    return slope, deficit


@njit(cache=True)
def _position(breaks, slope, deficit, x, nodes, weights):
    """The deficit of a shape's table up to ``x`` (m from the strip's centre): its piece
    is the one whose left breakpoint is at or below ``x`` (numpy's searchsorted
    ``side="right"`` on the inner breakpoints: the end pieces continued beyond)."""
    k = np.searchsorted(breaks[1:-1], x, side="right")
    return deficit[k] + _deficit(slope[k, 0], slope[k, 1], slope[k, 2], slope[k, 3],
                                 x - breaks[k], nodes, weights)


@njit(cache=True)
def slips(s, new_breaks, new_slope, new_deficit, old_breaks, old_slope, old_deficit,
          nodes, weights):
    """How far the material points at ``s`` move horizontally from the old shape's table
    to the new one's: ``(s - (D_new(s) - D_new(0))) - (s - (D_old(s) - D_old(0)))``,
    each shape's position measured from its own centre."""
    c_new = _position(new_breaks, new_slope, new_deficit, 0.0, nodes, weights)
    c_old = _position(old_breaks, old_slope, old_deficit, 0.0, nodes, weights)
    out = np.empty(s.shape[0])
    for j in range(s.shape[0]):
        d_new = _position(new_breaks, new_slope, new_deficit, s[j], nodes, weights)
        d_old = _position(old_breaks, old_slope, old_deficit, s[j], nodes, weights)
        out[j] = (s[j] - (d_new - c_new)) - (s[j] - (d_old - c_old))
    return out


@njit(cache=True)
def positions(breaks, quartics, s, nodes, weights):
    """The horizontal positions of strip coordinates ``s`` (m from the centre) in the
    shape of breakpoints ``breaks`` and quartics ``quartics`` (:func:`table`'s input):
    ``s - (D(s) - D(0))``, its table built here
    (``Equilibrium.horizontal_position``: a gait asks it at the end of every step, for
    the tips and feet, where the numpy calls cost ~50 times the arithmetic)."""
    slope, deficit = table(breaks, quartics, nodes, weights)
    centre = _position(breaks, slope, deficit, 0.0, nodes, weights)
    out = np.empty(s.shape[0])
    for j in range(s.shape[0]):
        out[j] = s[j] - (_position(breaks, slope, deficit, s[j], nodes, weights) - centre)
    return out
