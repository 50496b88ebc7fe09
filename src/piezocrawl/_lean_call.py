"""The lean warm path's compiled call with one array out: ``_warm.solve_lean``'s four
answers (status, model voltages, the solve's and the certificate's arrays) in one float
array that leads with every scalar the Python side reads (issue #10).

Private module, numba only (:mod:`piezocrawl._lean` calls :func:`solve_lean_one`). Why
one array: numba boxes every array it returns through a call into Python (its
``_numba_unpickle`` hook for the array's type) and builds a tuple; one array instead of
three and a tuple, read with one ``tolist`` of its front instead of three, was ~5 us of
a warm solve (bench/bench_solve.py --base). Its own module: the compiled cache of
``_warm`` is kept per source file, and is not invalidated by this one.

Layout: ``[status, out's WARM_HEADER entries, certify's CERT_HEADER entries, z (n), the
model voltages (na), out (all of it), certify's array (all of it)]``; where
``solve_lean`` did not solve (status other than ``LEAN_GO``) only the status; where
Newton failed or the certificate is empty, its header entries are NaN. ``n`` is the
topology's unknowns (``ints[1]``), ``na`` the actuators (``vdata[0]``). The duplicated
headers are copies of the same doubles, so every number read is the one
``solve_lean`` computed. (numba checks only this file for its cached code: an edit of
a kernel it calls, as ``_watch.watched_newton``'s creep stop of 2026-12-25, comes with an
edit here, so that a checkout's cache is rebuilt: the README's note on numba's cache.)
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kernel import REFERENCE
from ._warm import CERT_HEADER, LEAN_GO, MERGING, WARM_HEADER, solve_lean

__all__ = ["FRONT", "MERGING", "REFERENCE", "WARM_HEADER", "pack_answers", "solve_lean_one"]

FRONT = 1 + WARM_HEADER + CERT_HEADER
"""Entries of :func:`solve_lean_one`'s result before z: the status and the two headers."""


@njit(cache=True)
def solve_lean_one(template, volts, vdata, allow, ints, floats, params, cert, watch=False):
    """``_warm.solve_lean`` (the same arguments), its answers in one array (module
    docstring)."""
    status, model, out, certified = solve_lean(template, volts, vdata, allow, ints, floats,
                                               params, cert, watch)
    if status != LEAN_GO:
        res = np.empty(1)
        res[0] = status
        return res
    n, na, no, nc = ints[1], model.shape[0], out.shape[0], certified.shape[0]
    front = FRONT + n
    res = np.empty(front + na + no + nc)
    res[0] = status
    for i in range(WARM_HEADER):
        res[1 + i] = out[i]
    for i in range(CERT_HEADER):
        res[1 + WARM_HEADER + i] = certified[i] if nc else np.nan
    res[FRONT:front] = out[WARM_HEADER : WARM_HEADER + n]
    res[front : front + na] = model
    res[front + na : front + na + no] = out
    res[front + na + no :] = certified
    return res


def pack_answers(status, model, out, certified, n: int) -> np.ndarray:
    """:func:`solve_lean_one`'s array from ``solve_lean``'s four answers (``n``: the
    unknowns), in numpy: its Python twin, for tests that change an answer on its way."""
    if status != LEAN_GO:
        return np.array([float(status)])
    verdict = certified[:CERT_HEADER] if certified.size else np.full(CERT_HEADER, np.nan)
    return np.concatenate([[float(status)], out[:WARM_HEADER], verdict,
                           out[WARM_HEADER : WARM_HEADER + n], model, out, certified])
