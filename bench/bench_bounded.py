"""The bounded fallback of issue #10: why Newton needs it, and what the compiled one costs.

Run: python bench/bench_bounded.py [--n 400] [--actuators 40 --n-actuators 20]
[--stress 2000] [--seed 0]

Three sets of cold solves: bench/bench_solve.py's random sets on the paper robot
(``--n``), random voltages on a robot of ``--actuators`` actuators
(bench/bench_actuators.py's), and ``--stress`` configurations of bench/stress_solve.py.
For each:

1. why the fallback runs: the failure of the Newton call before each
   ``_beam.solve_bounded`` call (step rejected, budget, singular, degenerate), the
   fallback's outcome (solved, bound reached, unconverged) and, where it solved, how far
   the solution is from Newton's start (the largest move, in mm and as a fraction of
   the position's box, the midpoints to its neighbours); on the reference path, for the
   timed sets, the Newton iteration each step rejection ended and how far its full step
   overshoots the room to the neighbours;
2. the fallback calls replayed on both least-squares paths, interleaved: the compiled
   kernel (``_kernel.bounded_trf``) and scipy's TRF on the compiled residuals (the path
   before the kernel, ``_beam.set_compiled_fallback(False)``): the same outcome on
   every call (counted), CPU ms per call and the ratio; how often scipy still runs as
   the last resort;
3. (``--n`` set only) cold solves of the random sets with each path, interleaved:
   median and p90 per solve, certified solves, and the ratio.

Times are process CPU times; absolute figures drift with the machine's load, the
ratios of the same run much less.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_actuators  # noqa: E402
import bench_solve  # noqa: E402
import stress_solve  # noqa: E402
from piezocrawl import NoEquilibriumError, _beam, load_robot, solve  # noqa: E402


def paper_cases(n: int, rng):
    robot = load_robot("paper")
    return [(robot, v, {"masses": m}) for v, m in bench_solve.random_sets(robot, n, rng)]


def actuator_cases(k: int, n: int, rng):
    robot = load_robot("paper").with_segments([i % 5 for i in range(k)], name=f"paper-{k}")
    return [(robot, v, {}) for v in bench_actuators.random_voltages(robot, n, rng)]


def stress_cases(n: int, seed: int):
    out = []
    for i in range(n):
        cfg = stress_solve.configuration(seed, i, False)
        robot = stress_solve._robot(cfg["preset"], cfg["segments"])
        kw = {"masses": cfg["masses"], "clamp": cfg["clamp"], "g": cfg["g"]}
        out.append((robot, cfg["voltages"], kw))
    return out


def _positions(features, slots):
    return np.array([features[i].a if s == 0 else features[i].b for i, s in slots])


def record_fallbacks(cases):
    """Solve the cases; return the fallback calls (table, features, keywords) with the
    Newton failure before each, the outcome and the move from the start."""
    calls, last = [], {}
    newton, bounded = _beam.newton, _beam.solve_bounded

    def watched_newton(tab, features, **kw):
        try:
            out = newton(tab, features, **kw)
        except _beam.NewtonFailure as exc:
            last["failure"] = f"{type(exc).__name__}: {str(exc)[:40]}"
            raise
        last.pop("failure", None)
        return out

    def watched_bounded(tab, features, **kw):
        row = {"call": (tab, list(features), kw), "newton": last.get("failure", "-")}
        slots = _beam.unknowns(tab, features)
        z0, lo, hi = _beam._bounded_box(tab, features, slots)
        try:
            feats, spans, it = bounded(tab, features, **kw)
        except _beam.NewtonFailure as exc:
            row["outcome"] = type(exc).__name__
            raise
        else:
            move = np.abs(_positions(feats, slots) - z0)
            row.update(
                outcome="solved", move=float(move.max()), rel=float(np.max(move / (hi - lo)))
            )
            return feats, spans, it
        finally:
            calls.append(row)

    _beam.newton, _beam.solve_bounded = watched_newton, watched_bounded
    try:
        for robot, v, kw in cases:
            try:
                solve(robot, v, **kw)
            except NoEquilibriumError:
                pass
    finally:
        _beam.newton, _beam.solve_bounded = newton, bounded
    return calls


def newton_steps(cases) -> None:
    """On the reference path: at each step rejection, the Newton iteration it ended and
    the largest |step| over the room to the nearer neighbour (or end), the full step
    the halving (t = 1, 1/2, ... 1e-6) could not bring inside the order."""
    rejected, state = [], {"it": 0}
    damped, newton = _beam._damped_step, _beam._newton_reference

    def watched_step(tab, features, slots, z, step, *args):
        state["it"] += 1
        zs = np.concatenate([[tab.x0], z, [tab.x1]])
        room = np.minimum(zs[1:-1] - zs[:-2], zs[2:] - zs[1:-1])
        try:
            return damped(tab, features, slots, z, step, *args)
        except _beam.StepRejected:
            rejected.append((state["it"], float(np.max(np.abs(step) / room))))
            raise

    def watched_newton(*args, **kw):
        state["it"] = 0
        return newton(*args, **kw)

    previous = _beam.set_compiled(False)
    _beam._damped_step, _beam._newton_reference = watched_step, watched_newton
    try:
        for robot, v, kw in cases:
            solve(robot, v, raise_on_failure=False, **kw)
    finally:
        _beam._damped_step, _beam._newton_reference = damped, newton
        _beam.set_compiled(previous)
    if rejected:
        its = collections.Counter(min(it, 3) for it, _ in rejected)
        ratio = np.array([r for _, r in rejected])
        print(
            f"  step rejections (reference path): {len(rejected)}, at Newton iteration 1 / 2 / "
            f">2: {its[1]} / {its[2]} / {its[3]}; |step| / room p10 / p50 / p90 "
            f"{np.percentile(ratio, 10):.1e} / {np.median(ratio):.1e} / "
            f"{np.percentile(ratio, 90):.1e} (a near-singular Jacobian)"
        )


def why(name: str, rows) -> None:
    print(f"\n== {name}: {len(rows)} fallback calls; Newton's failure before -> fallback outcome")
    for (failure, outcome), k in collections.Counter(
        (r["newton"], r["outcome"]) for r in rows
    ).most_common():
        print(f"  {k:5d}  {failure:50s} -> {outcome}")
    solved = [r for r in rows if r["outcome"] == "solved"]
    if solved:
        mm = np.array([r["move"] for r in solved]) * 1e3
        rel = np.array([r["rel"] for r in solved])
        print(
            "  solved: largest move from Newton's start p50 / p90 / max "
            f"{np.median(mm):.2f} / {np.percentile(mm, 90):.2f} / {mm.max():.2f} mm, "
            f"{np.median(rel):.2f} / {np.percentile(rel, 90):.2f} / {rel.max():.2f} of its box"
        )


def _outcome(call):
    tab, features, kw = call
    try:
        feats, _, _ = _beam.solve_bounded(tab, features, **kw)
        return "solved", tuple((f.a, f.b) for f in feats)
    except _beam.NewtonFailure as exc:
        return type(exc).__name__, tuple((f.a, f.b) for f in exc.features or ())


def replay(rows) -> None:
    """The recorded calls on the kernel and on scipy, interleaved, two rounds."""
    import scipy.optimize

    calls = [r["call"] for r in rows]
    if not calls:
        return
    times = {True: [], False: []}
    outcomes = {}
    scipy_calls = []
    real = scipy.optimize.least_squares

    def counted(*a, **k):
        scipy_calls.append(1)
        return real(*a, **k)

    for _ in range(2):
        for kernel in (False, True):
            previous = _beam.set_compiled_fallback(kernel)
            scipy_calls.clear()
            scipy.optimize.least_squares = counted
            try:
                t0 = time.process_time()
                outcomes[kernel] = [_outcome(c) for c in calls]
                times[kernel].append((time.process_time() - t0) / len(calls))
            finally:
                scipy.optimize.least_squares = real
                _beam.set_compiled_fallback(previous)
            if kernel:
                last_resort = len(scipy_calls)
    same = sum(a == b for a, b in zip(outcomes[True], outcomes[False], strict=True))
    k, s = np.mean(times[True]) * 1e3, np.mean(times[False]) * 1e3
    print(
        f"  replayed: same outcome and positions on {same} of {len(calls)}; "
        f"kernel {k:.3f} ms per call, scipy TRF {s:.3f} ms, ratio {k / s:.3f}; "
        f"scipy as the last resort: {last_resort} calls"
    )


def cold(cases) -> None:
    """Cold solves with the kernel and with scipy's TRF, interleaved per case."""
    times = {True: [], False: []}
    certified = {True: 0, False: 0}
    for robot, v, kw in cases:
        for kernel in (False, True):
            previous = _beam.set_compiled_fallback(kernel)
            try:
                t0 = time.process_time()
                eq = solve(robot, v, raise_on_failure=False, **kw)
                times[kernel].append(time.process_time() - t0)
            finally:
                _beam.set_compiled_fallback(previous)
            certified[kernel] += bool(eq.success)
    k, s = np.array(times[True]) * 1e3, np.array(times[False]) * 1e3
    print(
        f"  cold solves: kernel median / p90 / mean {np.median(k):.3f} / "
        f"{np.percentile(k, 90):.3f} / {k.mean():.3f} ms, scipy TRF {np.median(s):.3f} / "
        f"{np.percentile(s, 90):.3f} / {s.mean():.3f} ms; ratios {np.median(k) / np.median(s):.3f}"
        f" / {np.percentile(k, 90) / np.percentile(s, 90):.3f} / {k.mean() / s.mean():.3f}; "
        f"certified {certified[True]} / {certified[False]} of {len(cases)}"
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=400, help="bench_solve random sets")
    parser.add_argument("--actuators", type=int, default=40)
    parser.add_argument("--n-actuators", type=int, default=20, help="solves of that robot")
    parser.add_argument("--stress", type=int, default=2000, help="stress configurations")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    solve(load_robot("paper"), [300, 300, 1000, 300, 300])  # load the kernels
    sets = [
        ("bench_solve random sets", paper_cases(args.n, rng), True),
        (
            f"{args.actuators} actuators",
            actuator_cases(args.actuators, args.n_actuators, rng),
            True,
        ),
        (f"stress (seed {args.seed})", stress_cases(args.stress, args.seed), False),
    ]
    for name, cases, timed in sets:
        if not cases:
            continue
        rows = record_fallbacks(cases)
        why(f"{name}, {len(cases)} cold solves", rows)
        if timed:
            newton_steps(cases)
        replay(rows)
        if timed:
            cold(cases)


if __name__ == "__main__":
    main()
