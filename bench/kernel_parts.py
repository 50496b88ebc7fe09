"""Where the lean warm path's compiled call spends its time, measured inside it (issue #10).

Run: python bench/kernel_parts.py [--repeat 200]. Captures the arguments of every
``_lean_call.solve_lean_one`` call of two workloads: the paper robot's ramp of
bench_solve.py through ``Prepared.solve`` (each solve warm-started from the two
before) and one Coulomb cycle of the paper's forward gait (4 steps x 20 substeps,
mu = 0.3). Then, on those captured inputs, it times the call and its parts each in a
compiled loop (``--repeat`` calls per input, so numba's dispatch from Python is not
in any row): the whole call; the table (voltages to curvatures, the start's check);
Newton; a residual evaluation; a Jacobian; LAPACK's solve; the shape pieces and point
forces; the lowest point; the certificate. It also counts, per call, Newton's
iterations, Jacobians and residual evaluations (by an instrumented copy of
``_kernel.newton``'s loop, checked to end on the same iterate). Prints per workload
the median per call of each row (us) and its share of the whole call.

Measured on the kernel branch (2 shared cores, load 1.4-5; absolute times drift by
~15 % between runs, compare rows of one run). Main at 8b20515, per call:

| part | ramp | gait |
| --- | --- | --- |
| the whole call | 23.6 us | 36.0 us |
| Newton | 13.6 (58 %) | 25.2 (70 %) |
| a residual evaluation | 1.60 | 1.67 |
| a Jacobian | 4.59 | 6.01 |
| LAPACK's solve | 0.85 | 0.94 |
| shape pieces and point forces | 2.93 | 3.32 |
| the lowest point | 2.66 | 2.87 |
| the certificate | 1.18 | 1.23 |

with n = 2 (ramp) and 3 (gait) unknowns at the median, 2.89 and 4.79 Newton
iterations, 1.06 and 0.98 Jacobians and 6.34 and 8.48 residual evaluations a call
(the gait's substeps move the shape further: chord steps). After the branch's two
kernel changes, in one run: a Jacobian that keeps the iterate's spans 5.01 against
5.94 us for one that solves them all (ramp), 5.84 against 7.39 (gait); the lowest
point 1.15 and 1.21 us. What is left: Newton's residual evaluations (~60 % of it)
and per-call overheads of numba's calls with many array arguments (a residual
evaluation's parts sum to ~1.0 of its 1.65 us).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from numba import njit

from piezocrawl import _kernel as K
from piezocrawl import _lean, load_robot
from piezocrawl import _warm as W
from piezocrawl._certify import certify
from piezocrawl._lean_call import solve_lean_one
from piezocrawl._lowest import lowest_kernel


def capture(run):
    """The argument tuples of every solve_lean_one call ``run()`` makes."""
    from piezocrawl import _lean_call

    seen = []

    class Spy:
        FRONT, WARM_HEADER, REFERENCE = _lean_call.FRONT, _lean_call.WARM_HEADER, K.REFERENCE

        @staticmethod
        def solve_lean_one(*args):
            seen.append(tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args))
            return _lean_call.solve_lean_one(*args)

    old = _lean._lean_call()
    _lean._CALL = Spy
    try:
        run()
    finally:
        _lean._CALL = old
    return seen


def ramp_run(n=120):
    from piezocrawl.solver import Prepared, warm_start

    robot = load_robot("paper")
    v3 = np.linspace(0.0, 1000.0, n)
    ramp = np.column_stack([np.full(n, 300.0), 0.3 * v3, v3, 0.3 * v3, np.zeros(n)])
    prepared = Prepared(robot)
    older = prev = None
    for v in ramp:
        eq = prepared.solve(v, initial=warm_start(older, prev))
        older, prev = prev, eq


def gait_run():
    from piezocrawl.gait import paper_gait, simulate_gait

    robot = load_robot("paper")
    simulate_gait(robot, paper_gait(robot, "forward"), mode="coulomb", mu=0.3, cycles=1,
                  substeps=20, tolerance=None)


@njit
def _table(template, volts, vdata, allow):
    npc = int(vdata[1])
    table = template.copy()
    W._lean_kappa(volts, vdata, allow, table[2 * npc + 2 : 3 * npc + 2])
    return table


@njit
def _topo(ints):
    nf, n = ints[0], ints[1]
    return (ints[4 : 4 + nf], ints[4 + nf : 4 + nf + n], ints[4 + nf + n : 4 + nf + 2 * n])


@njit
def _work(nf):
    m = nf + 1
    return (np.empty(m), np.empty(m), np.empty((m, 2), np.int64), np.empty((m, K.N_SPAN_VALUES)))


@njit
def t_call(reps, template, volts, vdata, allow, ints, floats, params, cert):
    s = 0.0
    for _ in range(reps):
        s += solve_lean_one(template, volts, vdata, allow, ints, floats, params, cert)[0]
    return s


@njit
def t_table(reps, template, volts, vdata, allow, ints, floats):
    s = 0.0
    nf = ints[0]
    for _ in range(reps):
        t = _table(template, volts, vdata, allow)
        s += t[0] + W.is_normal(ints[4 : 4 + nf], floats[:nf], floats[nf : 2 * nf], t[1],
                                t[int(vdata[1]) + 1], vdata[3], vdata[4])
    return s


@njit
def _newton(table, ints, floats, params):
    nf, max_iter, colour = ints[0], ints[2], ints[3] != 0
    topo = _topo(ints)
    fa, fb, z = floats[:nf].copy(), floats[nf : 2 * nf].copy(), floats[2 * nf :].copy()
    rules = (params[4], params[5], params[6])
    st, it, zf, ns, work = K.newton(K.unpack_table(table), topo, fa, fb, z, params[0], params[1],
                                    max_iter, params[2], params[3], rules, colour)
    return st, it, z, fa, fb, ns, work


@njit
def t_newton(reps, table, ints, floats, params):
    s = 0.0
    for _ in range(reps):
        s += _newton(table, ints, floats, params)[1]
    return s


@njit
def t_residual(reps, table, ints, floats):
    nf, n = ints[0], ints[1]
    topo = _topo(ints)
    fa, fb, z = floats[:nf].copy(), floats[nf : 2 * nf].copy(), floats[2 * nf :].copy()
    work, r, tab = _work(nf), np.empty(n), K.unpack_table(table)
    s = 0.0
    for _ in range(reps):
        s += K._evaluate(tab, topo, fa, fb, z, work, r)[1]
    return s


@njit
def t_jacobian(reps, table, ints, floats, params):
    nf, n = ints[0], ints[1]
    topo = _topo(ints)
    fa, fb, z = floats[:nf].copy(), floats[nf : 2 * nf].copy(), floats[2 * nf :].copy()
    work, r, tab = _work(nf), np.empty(n), K.unpack_table(table)
    K._evaluate(tab, topo, fa, fb, z, work, r)
    r /= params[0]
    J, zf = np.empty((n, n)), z.copy()
    s = 0.0
    for _ in range(reps):
        s += K.jacobian_coloured(tab, topo, fa, fb, z, r, params[0], params[3], work, J, zf)
    return s, J


@njit
def t_jacobian_kept(reps, table, ints, floats, params):
    nf, n = ints[0], ints[1]
    topo = _topo(ints)
    fa, fb, z = floats[:nf].copy(), floats[nf : 2 * nf].copy(), floats[2 * nf :].copy()
    work, base, r, tab = _work(nf), _work(nf), np.empty(n), K.unpack_table(table)
    K._evaluate(tab, topo, fa, fb, z, work, r)
    r /= params[0]
    n_base = K._keep_spans(tab, topo[0], fa, fb, work, base)
    J, zf = np.empty((n, n)), z.copy()
    s = 0.0
    for _ in range(reps):
        s += K.jacobian_reusing(tab, topo, fa, fb, z, r, params[0], params[3], work, base,
                                n_base, J, zf, True)
    return s


@njit
def t_solve(reps, J, r):
    step = np.empty(r.shape[0])
    s = 0.0
    for _ in range(reps):
        s += K._solve(J, r, step)
    return s


@njit
def t_parts(reps, table, kinds, fa, fb, work, ns):
    s = 0.0
    for _ in range(reps):
        s += W._solution_parts(table, kinds, fa, fb, work, ns)[1][0]
    return s


@njit
def t_lowest(reps, breaks, yc):
    s = 0.0
    for _ in range(reps):
        s += lowest_kernel(breaks, yc)[1]
    return s


@njit
def t_certify(reps, table, kinds, fa, fb, y_low, forces, clamps, lo, hi, cert):
    s = 0.0
    tab = K.unpack_table(table)
    for _ in range(reps):
        s += certify(tab, kinds, fa, fb, y_low, forces, clamps, lo, hi, cert)[0]
    return s


@njit
def counts(table, ints, floats, params):
    """(iterations, Jacobians, residual evaluations, final z) of newton's loop, copied
    with counters (the coloured Jacobian: 3 evaluations for n > 3, else n)."""
    nf, n, max_iter = ints[0], ints[1], ints[2]
    topo = _topo(ints)
    fa, fb, z = floats[:nf].copy(), floats[nf : 2 * nf].copy(), floats[2 * nf :].copy()
    tab = K.unpack_table(table)
    scale, rtol, gap, h = params[0], params[1], params[2], params[3]
    rules = (params[4], params[5], params[6])
    work, r = _work(nf), np.empty(n)
    K._evaluate(tab, topo, fa, fb, z, work, r)
    r /= scale
    nfev, njac = 1, 0
    norm = K.max_abs(r, n)
    if norm < rtol:
        return 0, 0, nfev, z
    J, zf = np.empty((n, n)), z.copy()
    step, zt, rt = np.empty(n), np.empty(n), np.empty(n)
    have = False
    for it in range(1, max_iter + 1):
        if not have:
            K.jacobian_coloured(tab, topo, fa, fb, z, r, scale, h, work, J, zf)
            njac += 1
            nfev += 3 if n > 3 else n
            have = True
        K._solve(J, r, step)
        st, t, new = K.damped_step(tab, topo, fa, fb, z, step, norm, scale, gap, rules, work,
                                   zt, rt)
        nfev += int(round(-np.log2(t))) + 1
        z[:] = zt
        r[:] = rt
        if new < rtol:
            return it, njac, nfev, z
        if not (t == 1.0 and new < 0.1 * norm):
            have = False
        norm = new
    return -1, njac, nfev, z


def timed(fn, reps, *args):
    fn(1, *args)
    t0 = time.process_time()
    fn(reps, *args)
    return (time.process_time() - t0) / reps * 1e6


def profile(calls, reps):
    rows = {k: [] for k in ("call", "table", "newton", "residual", "jacobian",
                            "jacobian, spans kept", "lapack solve",
                            "shape pieces + point forces", "lowest point", "certify")}
    stats = []
    for template, volts, vdata, allow, ints, floats, params, cert in calls:
        table = _table(template, volts, vdata, allow)
        st, it, z, fa, fb, ns, work = _newton(table, ints, floats, params)
        if st != K.OK:
            continue
        n = int(ints[1])
        nit, njac, nfev, zc = counts(table, ints, floats, params)
        assert np.array_equal(zc, z), "the counting copy left newton's path"
        stats.append((n, nit, njac, nfev))
        rows["call"].append(timed(t_call, reps, template, volts, vdata, allow, ints, floats,
                                  params, cert))
        rows["table"].append(timed(t_table, reps, template, volts, vdata, allow, ints, floats))
        rows["newton"].append(timed(t_newton, reps, table, ints, floats, params))
        rows["residual"].append(timed(t_residual, reps, table, ints, floats))
        t_jacobian(1, table, ints, floats, params)
        t0 = time.process_time()
        _, J = t_jacobian(reps, table, ints, floats, params)
        rows["jacobian"].append((time.process_time() - t0) / reps * 1e6)
        rows["jacobian, spans kept"].append(timed(t_jacobian_kept, reps, table, ints, floats,
                                                  params))
        rows["lapack solve"].append(timed(t_solve, reps, J, np.ones(n)))
        kinds = ints[4 : 4 + int(ints[0])]
        rows["shape pieces + point forces"].append(timed(t_parts, reps, table, kinds, fa, fb,
                                                         work, ns))
        _, breaks, yc, mc, forces, clamps = W._solution_parts(table, kinds, fa, fb, work, ns)
        rows["lowest point"].append(timed(t_lowest, reps, breaks, yc))
        y_low = lowest_kernel(breaks, yc)[1]
        rows["certify"].append(timed(t_certify, reps, table, kinds, fa, fb, y_low, forces,
                                     clamps, breaks[0], breaks[-1], cert))
    return rows, np.array(stats)


def report(name, calls, reps):
    rows, stats = profile(calls, reps)
    whole = np.median(rows["call"])
    print(f"\n{name}: {len(calls)} calls, {len(stats)} converged; unknowns n median "
          f"{np.median(stats[:, 0]):.0f} (max {stats[:, 0].max()}); per call mean: "
          f"iterations {stats[:, 1].mean():.2f}, Jacobians {stats[:, 2].mean():.2f}, "
          f"residual evaluations {stats[:, 3].mean():.2f}")
    print(f"{'part':32s} {'median us':>10s} {'mean us':>9s} {'of call':>8s}")
    for key, vals in rows.items():
        med = np.median(vals)
        print(f"{key:32s} {med:10.2f} {np.mean(vals):9.2f} {med / whole:8.0%}")
    jac_share = np.median(np.array(rows["jacobian"]) * stats[:, 2] / np.array(rows["newton"]))
    print(f"(Jacobians x their count / newton, median: {jac_share:.0%})")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=200, help="calls per input per row")
    args = parser.parse_args()
    for name, run in (("ramp (Prepared.solve, 120 steps)", ramp_run),
                      ("gait (Coulomb, 4 x 20, 1 cycle)", gait_run)):
        report(name, capture(run), args.repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
