"""Benchmark of the QP start (issue #10): the banded QP against Clarabel's.

Run: python bench/bench_qp.py [--n 300] [--seed 1] [--fine]

The solver's first QP (length / 50) is solved by the banded interior-point kernel
(``piezocrawl._obstacle``); ``solve_qp(..., banded=False)`` is the same cached QP
solved by Clarabel with the lean settings (what the solver used before the kernel),
and ``solve_qp(..., reference=True)`` the QP as it was before the cache, its mesh,
stiffness, constraints and Clarabel solver built afresh on every call with
Clarabel's full settings (tolerance 1e-11, equilibration, iterative refinement).
Configurations: both presets, voltages drawn over the ratings (30 %
exactly zero, 20 % scaled down to a few volts), a third with end masses, a fifth
clamped, 5 % without gravity. Each configuration is solved by both paths back to
back (which one first rotates), so the machine's drifting load affects them
alike; times are process CPU time. Prints:

* the QP on the solver's first mesh (length / 50), per call, banded against lean
  Clarabel and against the reference, and the ratios; how often the banded kernel
  reported a failure (Clarabel then solves it) and its iterations;
* the topologies the banded and the lean Clarabel QP propose: in how many
  configurations they differ, and for those whether the exact search still certifies
  the same equilibrium (contact kinds, and every feature end to 1 nm);
* the whole cold ``solve`` with each first QP (banded, lean Clarabel), median / p90 /
  mean, and the ratios; the topologies tried and the certified count of each, and in
  how many configurations the two certified a different contact topology;
* with ``--fine``: only the finer QPs (length / 200 and / 800, where the solver's
  later QP starts solve them), banded (``solve_qp`` with ``_qp.FINE_BANDED`` on)
  against Clarabel's full settings (``banded=False``, the solver's path with it off),
  per call, the order rotated; the kernel's failures (Clarabel then solves it) and iterations; and
  the proposals compared (:func:`fine_proposals`): the same features bit for bit, the
  same kinds and flats with touch points moved, or another topology;
* with ``--first-meshes 25,35``: the cold solve with a coarser first QP mesh
  (``solve(..., mesh_size=length / N)``, its fallbacks N/4 and N/16 finer), against
  the default length / 50 in the same run.
"""

from __future__ import annotations

import argparse
import math
import time
from functools import partial

import numpy as np

import piezocrawl._qp as qp_module
import piezocrawl.solver as solver_module
from piezocrawl import load_robot, solve
from piezocrawl._problem import setup
from piezocrawl._proposal import topology_from_qp
from piezocrawl._qp import (
    MM,
    NEAR_FLAT_HEIGHT,
    element_size,
    qp_structure,
    solve_qp,
)

PRESETS = ("paper", "datasheet")


def configurations(robots: dict, n: int, seed: int) -> list[tuple]:
    """(preset, voltages, masses, clamp, g) for n random configurations."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        preset = PRESETS[i % 2]
        robot = robots[preset]
        k = range(robot.n_actuators)
        lo = np.array([robot.actuator_type(j).voltage_min for j in k])
        hi = np.array([robot.actuator_type(j).voltage_max for j in k])
        v = lo + (hi - lo) * rng.random(lo.size)
        if rng.random() < 0.2:
            v = np.sign(v) * np.clip(np.abs(v) * rng.random(lo.size) * 0.02, 0.1, None)
        v[rng.random(lo.size) < 0.3] = 0.0
        masses = []
        if rng.random() < 0.3:
            masses = [
                (-0.25, float(rng.uniform(0.001, 0.01))),
                (0.25, float(rng.uniform(0.001, 0.01))),
            ]
        u = rng.random()
        clamp = "left" if u < 0.1 else "right" if u < 0.15 else "both" if u < 0.2 else None
        g = 0.0 if rng.random() < 0.05 else None
        out.append((preset, v.tolist(), masses, clamp, g))
    return out


def _cpu(f):
    t0 = time.process_time()
    out = f()
    return time.process_time() - t0, out


def time_qp(robots, configs) -> dict[str, np.ndarray]:
    """CPU seconds of the first-mesh QP per configuration: banded, lean Clarabel and
    the reference, the order rotated from one configuration to the next."""
    times: dict[str, list[float]] = {"banded": [], "lean": [], "ref": []}
    for i, (preset, v, m, clamp, g) in enumerate(configs):
        p = setup(robots[preset], v, None, m, clamp, g, False)
        args = (p.tab, p.clamp_left, p.clamp_right, p.tol.length / 50)
        runs = [
            ("banded", partial(solve_qp, *args)),
            ("lean", partial(solve_qp, *args, banded=False)),
            ("ref", partial(solve_qp, *args, reference=True)),
        ]
        k = i % 3
        for name, f in runs[k:] + runs[:k]:
            times[name].append(_cpu(f)[0])
    return {k: np.array(v) for k, v in times.items()}


def banded_record(robots, configs) -> tuple[int, int, int, list[int]]:
    """(QPs given to the kernel, its failures, its solutions lower than
    NEAR_FLAT_HEIGHT, which Clarabel solves again, its iteration counts)."""
    given, failed, flat, iterations = 0, 0, 0, []
    for preset, v, m, clamp, g in configs:
        p = setup(robots[preset], v, None, m, clamp, g, False)
        tab = p.tab
        st = qp_structure(tab.x, tab.EI, p.clamp_left, p.clamp_right, p.tol.length / 50)
        c = st.linear_term(tab)
        load = float(np.max(np.abs(c)))
        if load == 0.0:
            continue  # no QP: the strip lies flat
        obj = 1.0 / (load * MM)  # solve_qp's scaling
        res = st.solve_banded(MM * MM * obj, c * (MM * obj))
        given += 1
        failed += not res.converged
        flat += res.converged and float(np.max(res.u[0::2])) * MM < NEAR_FLAT_HEIGHT
        iterations.append(res.iterations)
    return given, failed, flat, iterations


def _features(eq):
    return [(f.kind, f.a, f.b) for f in eq.topology] if eq.success else None


def _same_equilibrium(a, b, tol: float = 1e-9) -> bool:
    fa, fb = _features(a), _features(b)
    if fa is None or fb is None or len(fa) != len(fb):
        return fa == fb
    return all(
        x[0] == y[0] and abs(x[1] - y[1]) <= tol and abs(x[2] - y[2]) <= tol
        for x, y in zip(fa, fb, strict=True)
    )


def compare_proposals(robots, configs) -> tuple[int, int, int]:
    """(configurations whose first QP went to the kernel, proposals that differ from
    lean Clarabel's, of those the ones whose certified equilibrium differs too)."""
    banded, differ, certified_differ = 0, 0, 0
    for preset, v, m, clamp, g in configs:
        p = setup(robots[preset], v, None, m, clamp, g, False)
        args = (p.tab, p.clamp_left, p.clamp_right, p.tol.length / 50)
        new, lean = solve_qp(*args), solve_qp(*args, banded=False)
        if new.method != "banded":
            continue
        banded += 1
        flags = (p.clamp_left, p.clamp_right, p.tol)
        got = [(f.kind, f.a, f.b) for f in topology_from_qp(p.tab, new, *flags)]
        want = [(f.kind, f.a, f.b) for f in topology_from_qp(p.tab, lean, *flags)]
        same = [k for k, _, _ in got] == [k for k, _, _ in want] and all(
            abs(x[1] - y[1]) <= 1e-6 and abs(x[2] - y[2]) <= 1e-6
            for x, y in zip(got, want, strict=True)
        )
        if same:
            continue
        differ += 1
        eqs = []
        for use_banded in (True, False):
            solver_module.solve_qp = _forced(use_banded)
            try:
                eqs.append(
                    solve(robots[preset], v, masses=m, clamp=clamp, g=g, raise_on_failure=False)
                )
            finally:
                solver_module.solve_qp = solve_qp
        certified_differ += not _same_equilibrium(*eqs)
    return banded, differ, certified_differ


def proposal_key(features):
    """A proposal as (kinds, flats' and tips' ends, touch points' positions)."""
    kinds = tuple(f.kind for f in features)
    ends = tuple((f.a, f.b) for f in features if f.kind != "point")
    points = tuple(f.a for f in features if f.kind == "point")
    return kinds, ends, points


def fine_proposals(tab, new, old, flags) -> tuple[str, float]:
    """How the proposal of the banded fine QP ``new`` compares with Clarabel's ``old``:
    'same' (bit for bit), 'points' (the same kinds and flats, only touch points moved,
    by the returned largest distance, m) or 'other'."""
    a = proposal_key(topology_from_qp(tab, new, *flags))
    b = proposal_key(topology_from_qp(tab, old, *flags))
    if a == b:
        return "same", 0.0
    if a[:2] == b[:2]:
        return "points", max(abs(x - y) for x, y in zip(a[2], b[2], strict=True))
    return "other", math.inf


def _fine_banded(*args):
    """solve_qp with the finer meshes on the banded kernel (qp_module.FINE_BANDED)."""
    previous, qp_module.FINE_BANDED = qp_module.FINE_BANDED, True
    try:
        return solve_qp(*args)
    finally:
        qp_module.FINE_BANDED = previous


def compare_fine(robots, configs, meshes=(200, 800)) -> None:
    """The finer QPs: banded against Clarabel's full settings (module docstring)."""
    for n in meshes:
        t = {"banded": [], "clarabel": []}
        count = {"same": 0, "points": 0, "other": 0}
        moved, fallback, its, prop = [], 0, [], []
        for i, (preset, v, m, clamp, g) in enumerate(configs):
            p = setup(robots[preset], v, None, m, clamp, g, False)
            if p.tab.g == 0.0:
                continue  # zero gravity stays on Clarabel
            args = (p.tab, p.clamp_left, p.clamp_right, p.tol.length / n)
            runs = [("banded", partial(_fine_banded, *args)),
                    ("clarabel", partial(solve_qp, *args, banded=False))]  # fmt: skip
            out = {}
            for name, f in runs[i % 2 :] + runs[: i % 2]:
                dt, out[name] = _cpu(f)
                t[name].append(dt)
            new = out["banded"]
            fallback += new.method == "clarabel"
            st = qp_structure(p.tab.x, p.tab.EI, p.clamp_left, p.clamp_right,
                              element_size(p.tab, args[3]))  # fmt: skip
            its.append(st.solve_fine(p.tab).iterations)
            flags = (p.clamp_left, p.clamp_right, p.tol)
            dt, (kind, dist) = _cpu(partial(fine_proposals, p.tab, new, out["clarabel"], flags))
            prop.append(dt)
            count[kind] += 1
            if kind == "points":
                moved.append(dist)
        tb, tc = np.array(t["banded"]) * 1e3, np.array(t["clarabel"]) * 1e3
        print(
            f"  length/{n}: {tb.size} QPs, banded median {np.median(tb):.2f} / mean "
            f"{np.mean(tb):.2f} / max {np.max(tb):.2f} ms, Clarabel full {np.median(tc):.2f} / "
            f"{np.mean(tc):.2f} / {np.max(tc):.2f} ms (ratio of means "
            f"{np.mean(tb) / np.mean(tc):.3f}); "
            f"kernel failed {fallback} (Clarabel solved them), iterations median "
            f"{np.median(its):.0f} max {max(its)}; proposals: {count['same']} the same, "
            f"{count['points']} only touch points moved (at most "
            f"{max(moved, default=0.0) * 1e3:.3g} mm), {count['other']} another topology; "
            f"the proposals' reading mean {np.mean(prop) * 1e3:.2f} / max "
            f"{np.max(prop) * 1e3:.2f} ms"
        )


def _forced(use_banded: bool):
    """solve_qp with ``banded`` fixed whatever the caller passes (the solver's proposal
    passes ``banded=True`` since 2026-12-25, which would override a partial's)."""

    def qp(tab, cl, cr, h, **kw):
        return solve_qp(tab, cl, cr, h, **{**kw, "banded": use_banded})

    return qp


def time_solves(robots, configs):
    """Per configuration and path: CPU seconds, success, topologies tried, equilibrium."""
    qp_new = solver_module.solve_qp
    qp_lean = _forced(False)
    rows = {"new": [], "lean": []}
    for i, (preset, v, m, clamp, g) in enumerate(configs):
        order = ("new", "lean") if i % 2 == 0 else ("lean", "new")
        for name in order:
            solver_module.solve_qp = qp_new if name == "new" else qp_lean
            try:
                dt, eq = _cpu(
                    partial(
                        solve, robots[preset], v, masses=m, clamp=clamp, g=g, raise_on_failure=False
                    )
                )
            finally:
                solver_module.solve_qp = qp_new
            rows[name].append((dt, eq.success, eq.topologies_tried, eq))
    return rows


def compare_first_meshes(robots, configs, elements: list[int]) -> None:
    """Cold solves with the first QP mesh at length / N for each N, against / 50."""
    rows = {n: [] for n in [50, *elements]}
    for i, (preset, v, m, clamp, g) in enumerate(configs):
        robot = robots[preset]
        order = list(rows) if i % 2 == 0 else list(rows)[::-1]
        for n in order:
            f = partial(
                solve,
                robot,
                v,
                masses=m,
                clamp=clamp,
                g=g,
                raise_on_failure=False,
                mesh_size=robot.total_length / n,
            )
            dt, eq = _cpu(f)
            kinds = tuple(f.kind for f in eq.topology) if eq.success else None
            rows[n].append((dt, eq.success, eq.topologies_tried, kinds))
    base = rows[50]
    t50 = np.array([r[0] for r in base])
    for n, r in rows.items():
        t = np.array([x[0] for x in r])
        more = sum(a[2] > b[2] for a, b in zip(r, base, strict=True))
        differ = sum(a[3] != b[3] for a, b in zip(r, base, strict=True))
        print(
            f"  first mesh length/{n}: median {np.median(t) * 1e3:.2f} ms (ratio to /50 "
            f"{np.median(t) / np.median(t50):.2f}), mean {np.mean(t) * 1e3:.2f} ms; "
            f"{sum(x[1] for x in r)} certified, {sum(x[2] for x in r)} topologies tried, "
            f"more than /50 in {more}, certified topology differs in {differ}"
        )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=300)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--first-meshes", default="", help="e.g. 25,35")
    parser.add_argument("--fine", action="store_true", help="only the finer QPs")
    args = parser.parse_args()
    robots = {p: load_robot(p) for p in PRESETS}
    configs = configurations(robots, args.n, args.seed)
    solve(robots["paper"], [300] * 5)  # imports, first structures
    if args.fine:
        print(f"finer QPs, n={args.n}, per call (ms):")
        compare_fine(robots, configs)
        return

    t = time_qp(robots, configs)
    med = {k: np.median(v) * 1e3 for k, v in t.items()}
    print(f"QP on the first mesh (length/50), n={args.n}, per call (ms, median / mean):")
    for name, label in (("banded", "banded"), ("lean", "lean Clarabel"), ("ref", "reference")):
        print(f"  {label:14s} {med[name]:.3f} / {np.mean(t[name]) * 1e3:.3f}")
    for other in ("lean", "ref"):
        print(
            f"  ratio banded/{other}: {med['banded'] / med[other]:.2f} (median), "
            f"{np.mean(t['banded']) / np.mean(t[other]):.2f} (mean)"
        )
    given, failed, flat, its = banded_record(robots, configs)
    print(
        f"  banded kernel: {given} QPs (the first QP at g = 0 too, since 2026-12-25), "
        f"{failed} reported failures, {flat} lower than {NEAR_FLAT_HEIGHT:g} m (Clarabel "
        f"solved those), iterations median {np.median(its):.0f}, max {max(its)}"
    )
    banded, differ, cert = compare_proposals(robots, configs)
    print(
        f"proposals: of {banded} banded first QPs, {differ} propose another topology than "
        f"lean Clarabel; of those, {cert} certify a different equilibrium"
    )

    time_solves(robots, configs[:20])  # warm-up: first calls load compiled kernels
    rows = time_solves(robots, configs)
    t = {k: np.array([r[0] for r in v]) * 1e3 for k, v in rows.items()}
    print(f"whole cold solve, n={args.n} (both presets, masses, clamps, g = 0):")
    for name, label in (("new", "banded first QP"), ("lean", "lean Clarabel QP")):
        ok = sum(r[1] for r in rows[name])
        tried = sum(r[2] for r in rows[name])
        print(
            f"  {label:17s} median {np.median(t[name]):.2f} ms, p90 "
            f"{np.percentile(t[name], 90):.2f} ms, mean {np.mean(t[name]):.2f} ms; "
            f"{ok}/{args.n} certified, {tried} topologies tried"
        )
    print(
        f"  ratio banded/lean: median {np.median(t['new']) / np.median(t['lean']):.2f}, "
        f"p90 {np.percentile(t['new'], 90) / np.percentile(t['lean'], 90):.2f}, "
        f"mean {np.mean(t['new']) / np.mean(t['lean']):.2f}"
    )
    pairs = list(zip(rows["new"], rows["lean"], strict=True))
    differ = sum(not _same_equilibrium(a[3], b[3]) for a, b in pairs)
    more = sum(a[2] > b[2] for a, b in pairs)
    fewer = sum(a[2] < b[2] for a, b in pairs)
    print(
        f"  certified equilibrium differs in {differ} configurations; the banded QP tried "
        f"more topologies in {more}, fewer in {fewer}"
    )
    if args.first_meshes:
        print("first QP mesh (cached + lean QP):")
        compare_first_meshes(robots, configs, [int(x) for x in args.first_meshes.split(",")])


if __name__ == "__main__":
    main()
