"""Benchmark of the QP start (issue #10): the cached, lean QP against the reference.

Run: python bench/bench_qp.py [--n 300] [--seed 1]

The reference is ``solve_qp(..., reference=True)``: the QP as it was before the
cache, its mesh, stiffness, constraints and Clarabel solver built afresh on every
call with Clarabel's full settings (tolerance 1e-11, equilibration, iterative
refinement). Configurations: both presets, voltages drawn over the ratings (30 %
exactly zero, 20 % scaled down to a few volts), a third with end masses, a fifth
clamped, 5 % without gravity. Each configuration is solved by both paths back to
back (which one first alternates), so the machine's drifting load affects both
alike; times are process CPU time. Prints:

* the QP on the solver's first mesh (length / 50), per call, and its ratio;
* the whole cold ``solve`` with each QP, median / p90 / mean, and the ratios;
* the topologies tried and the certified count of each, and in how many
  configurations the two certified a different contact topology;
* with ``--first-meshes 25,35``: the cold solve with a coarser first QP mesh
  (``solve(..., mesh_size=length / N)``, its fallbacks N/4 and N/16 finer), against
  the default length / 50 in the same run.
"""

from __future__ import annotations

import argparse
import time
from functools import partial

import numpy as np

import piezocrawl.solver as solver_module
from piezocrawl import load_robot, solve
from piezocrawl._problem import setup
from piezocrawl._qp import solve_qp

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


def time_qp(robots, configs) -> tuple[np.ndarray, np.ndarray]:
    """CPU seconds of the first-mesh QP per configuration: (cached, reference)."""
    new, ref = [], []
    for i, (preset, v, m, clamp, g) in enumerate(configs):
        p = setup(robots[preset], v, None, m, clamp, g, False)
        args = (p.tab, p.clamp_left, p.clamp_right, p.tol.length / 50)
        runs = [
            ("new", partial(solve_qp, *args)),
            ("ref", partial(solve_qp, *args, reference=True)),
        ]
        for name, f in runs if i % 2 == 0 else runs[::-1]:
            (new if name == "new" else ref).append(_cpu(f)[0])
    return np.array(new), np.array(ref)


def time_solves(robots, configs):
    """Per configuration and path: CPU seconds, success, topologies tried, topology."""
    qp_new = solver_module.solve_qp
    qp_ref = partial(solve_qp, reference=True)
    rows = {"new": [], "ref": []}
    for i, (preset, v, m, clamp, g) in enumerate(configs):
        order = ("new", "ref") if i % 2 == 0 else ("ref", "new")
        for name in order:
            solver_module.solve_qp = qp_new if name == "new" else qp_ref
            try:
                dt, eq = _cpu(
                    partial(
                        solve, robots[preset], v, masses=m, clamp=clamp, g=g, raise_on_failure=False
                    )
                )
            finally:
                solver_module.solve_qp = qp_new
            kinds = tuple(f.kind for f in eq.topology) if eq.success else None
            rows[name].append((dt, eq.success, eq.topologies_tried, kinds))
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
    args = parser.parse_args()
    robots = {p: load_robot(p) for p in PRESETS}
    configs = configurations(robots, args.n, args.seed)
    solve(robots["paper"], [300] * 5)  # imports, first structures

    new, ref = time_qp(robots, configs)
    print(f"QP on the first mesh (length/50), n={args.n}, per call:")
    print(
        f"  cached + lean {np.median(new) * 1e3:.3f} ms median, {np.mean(new) * 1e3:.3f} ms mean;"
        f" reference {np.median(ref) * 1e3:.3f} / {np.mean(ref) * 1e3:.3f} ms;"
        f" ratio {np.median(new) / np.median(ref):.2f} (median), {np.mean(new) / np.mean(ref):.2f}"
        " (mean)"
    )

    rows = time_solves(robots, configs)
    t = {k: np.array([r[0] for r in v]) * 1e3 for k, v in rows.items()}
    print(f"whole cold solve, n={args.n} (both presets, masses, clamps, g = 0):")
    for name, label in (("new", "cached + lean QP"), ("ref", "reference QP")):
        ok = sum(r[1] for r in rows[name])
        tried = sum(r[2] for r in rows[name])
        print(
            f"  {label:17s} median {np.median(t[name]):.2f} ms, p90 "
            f"{np.percentile(t[name], 90):.2f} ms, mean {np.mean(t[name]):.2f} ms; "
            f"{ok}/{args.n} certified, {tried} topologies tried"
        )
    print(
        f"  ratio new/reference: median {np.median(t['new']) / np.median(t['ref']):.2f}, "
        f"p90 {np.percentile(t['new'], 90) / np.percentile(t['ref'], 90):.2f}, "
        f"mean {np.mean(t['new']) / np.mean(t['ref']):.2f}"
    )
    differ = sum(a[3] != b[3] for a, b in zip(rows["new"], rows["ref"], strict=True))
    more = sum(a[2] > b[2] for a, b in zip(rows["new"], rows["ref"], strict=True))
    fewer = sum(a[2] < b[2] for a, b in zip(rows["new"], rows["ref"], strict=True))
    print(
        f"  certified topology differs in {differ} configurations; the new QP tried more "
        f"topologies in {more}, fewer in {fewer}"
    )
    if args.first_meshes:
        print("first QP mesh (cached + lean QP):")
        compare_first_meshes(robots, configs, [int(x) for x in args.first_meshes.split(",")])


if __name__ == "__main__":
    main()
