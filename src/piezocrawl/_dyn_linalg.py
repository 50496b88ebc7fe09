"""The time loop's matrix-vector products, compiled (numba) and single-threaded.

The strip's mass, stiffness and kinematic matrices (``M``, ``K``, ``B``) are
FE-banded: 1-3 % of a 474-DOF matrix is non-zero, so they are kept in compressed
sparse rows (:func:`csr`, the exact non-zeros of the dense matrix: nothing is
dropped), and multiplied in O(non-zeros) (:func:`csr_mv`). The dense ones (``W^-1``,
modal damping's ``C``) are multiplied by plain loops along their rows (:func:`dense_tmv`):
numba's ``@`` calls the threaded BLAS, whose threads spin for a 474x474 product on
the shared machine and cost more CPU time than the product itself.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def csr(A):
    """(indptr, indices, data) of the non-zeros of the dense matrix A, row by row."""
    n, m = A.shape
    nnz = 0
    for i in range(n):
        for j in range(m):
            if A[i, j] != 0.0:
                nnz += 1
    indptr = np.zeros(n + 1, dtype=np.int64)
    indices = np.zeros(nnz, dtype=np.int64)
    data = np.zeros(nnz)
    k = 0
    for i in range(n):
        for j in range(m):
            if A[i, j] != 0.0:
                indices[k] = j
                data[k] = A[i, j]
                k += 1
        indptr[i + 1] = k
    return indptr, indices, data


@njit(cache=True)
def csr_mv(S, x):
    """S x for S = :func:`csr`'s triple."""
    indptr, indices, data = S
    n = indptr.size - 1
    out = np.empty(n)
    for i in range(n):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s += data[k] * x[indices[k]]
        out[i] = s
    return out


@njit(cache=True)
def dense_tmv(AT, x):
    """A x from AT = A^T (C-contiguous; for a symmetric A, A itself): the rows of AT
    added with weights x (axpy along contiguous rows, which the compiler vectorises
    without reassociating a sum)."""
    n, m = AT.shape
    out = np.zeros(m)
    for i in range(n):
        xi = x[i]
        if xi == 0.0:
            continue
        for j in range(m):
            out[j] += AT[i, j] * xi
    return out
