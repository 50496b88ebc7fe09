"""The QP structure's Clarabel part is built on first use (``_qp.QPStructure._sparse``,
2026-12-25, issue #10), and the mesh is built for all pieces at once.

A new robot's first solve builds its QP structure; the banded kernel solves the first
QP, so the sparse stiffness, the constraint matrix and the cones that only Clarabel
reads were built for nothing in most solves (0.32 -> 0.074 ms per structure over the
first 400 stress rows' first meshes). Checked here: that a banded solve leaves them
unbuilt, that Clarabel's view built later is the one assembled directly from the
definitions (element stiffness EI / l^3 [[12, 6l, -12, 6l], ...]; -y <= 0 at every free
node and at every midpoint, the clamps' equalities first), and that the vectorised mesh
is, bit for bit, every piece's ``np.linspace`` as it was built before.
"""

from __future__ import annotations

import numpy as np
import pytest

from piezocrawl import load_robot
from piezocrawl._problem import setup
from piezocrawl._qp import QP_SOLVED, QPStructure, _mesh, qp_structure, solve_qp


def _problem(clamp=None):
    robot = load_robot("paper")
    return setup(robot, [300, 50, 1000, 50, 300], None, [(0.1, 0.004)], clamp, None, False)


def _dense_stiffness(nodes, EI):
    """The full stiffness matrix assembled element by element from its definition."""
    n = nodes.size
    K = np.zeros((2 * n, 2 * n))
    for e, (a, b) in enumerate(zip(nodes[:-1], nodes[1:], strict=True)):
        ell = b - a
        k = EI[e] / ell**3 * np.array([
            [12, 6 * ell, -12, 6 * ell],
            [6 * ell, 4 * ell**2, -6 * ell, 2 * ell**2],
            [-12, -6 * ell, 12, -6 * ell],
            [6 * ell, 2 * ell**2, -6 * ell, 4 * ell**2],
        ])  # fmt: skip
        K[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += k
    return K


@pytest.mark.parametrize("clamp", [None, "left", "both"])
def test_clarabels_view_is_built_on_first_use_and_is_the_assembled_qp(clamp):
    p = _problem(clamp)
    h = p.tol.length / 50
    qp_structure.cache_clear()
    banded = solve_qp(p.tab, p.clamp_left, p.clamp_right, h)  # the solver's first QP
    st = qp_structure(p.tab.x, p.tab.EI, p.clamp_left, p.clamp_right, h)
    assert banded.status == QP_SOLVED  # the banded kernel's answer
    assert "_sparse" not in st.__dict__  # nothing of Clarabel's built
    nodes, n = st.nodes, st.nodes.size
    # the upper triangle, in CSC order: the dense assembly's
    P = st._sparse[1].toarray()
    K = _dense_stiffness(nodes, np.asarray(p.tab.EI)[st.piece])
    assert np.allclose(P, np.triu(K), rtol=1e-13, atol=1e-13 * np.abs(K).max())
    assert not st.stiffness.flags.writeable  # shared with the kept pattern
    # the constraints: the clamps' equalities, then -y_i at every free node, then the
    # midpoints' -(y_a + y_b) / 2 - l (y'_a - y'_b) / 8
    A = st.A.toarray()
    held = [0, 1] * p.clamp_left + [2 * n - 2, 2 * n - 1] * p.clamp_right
    assert st.n_eq == len(held)
    assert np.array_equal(A[: st.n_eq], np.eye(2 * n)[held])
    free = [i for i in range(n) if not (i == 0 and p.clamp_left or i == n - 1 and p.clamp_right)]
    assert np.array_equal(st.bounded, free)
    assert np.array_equal(A[st.n_eq : st.n_eq + len(free)], -np.eye(2 * n)[[2 * i for i in free]])
    for e, row in enumerate(A[st.n_eq + len(free) :]):
        ell = nodes[e + 1] - nodes[e]
        expect = np.zeros(2 * n)
        expect[2 * e : 2 * e + 4] = [-0.5, -ell / 8, -0.5, ell / 8]
        assert np.allclose(row, expect, rtol=0, atol=1e-15)
    assert A.shape[0] == st.n_eq + len(free) + n - 1
    # and a Clarabel solve through this structure agrees with the banded kernel's
    lean = solve_qp(p.tab, p.clamp_left, p.clamp_right, h, banded=False)
    assert qp_structure(p.tab.x, p.tab.EI, p.clamp_left, p.clamp_right, h) is st
    assert np.max(np.abs(lean.y - banded.y)) < 1e-6 * np.max(np.abs(banded.y))
    # two clamps given as numpy bools: four equalities, not two
    both = QPStructure(p.tab.x, p.tab.EI, np.True_, np.True_, h)
    assert both.n_eq == 4 and both.A.shape[0] == 4 + (both.nodes.size - 2) + both.nodes.size - 1


def test_the_mesh_is_every_pieces_linspace_bit_for_bit():
    """The mesh as it was built until 2026-12-25, piece by piece, against the
    vectorised one over random piece boundaries and element sizes."""
    rng = np.random.default_rng(3)
    for _ in range(2000):
        length = rng.uniform(0.05, 2.0)
        x = np.unique(np.concatenate([[-length / 2, length / 2],
                                      rng.uniform(-length / 2, length / 2, rng.integers(0, 25))]))
        if rng.random() < 0.3:
            x = np.unique(np.round(x, 3))
        x = tuple(float(v) for v in x)
        h = length / rng.choice([7, 50, 200, 800, 1600])
        nodes, piece = [x[0]], []
        for j in range(len(x) - 1):
            k = max(1, int(np.ceil((x[j + 1] - x[j]) / h - 1e-9)))
            nodes.extend(np.linspace(x[j], x[j + 1], k + 1)[1:])
            piece.extend([j] * k)
        got_nodes, got_piece = _mesh(x, h)
        assert np.array_equal(got_nodes, nodes) and got_nodes.dtype == np.float64
        assert np.array_equal(got_piece, piece) and got_piece.dtype.kind == "i"
