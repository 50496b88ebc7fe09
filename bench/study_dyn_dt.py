"""Time-step study of the dynamics at 10 Hz (issue #12): settling, step halving, sensitivity.

Run: python bench/study_dyn_dt.py [--cycles 110] [--settle 10] [--divisors 1,2,4,8]
[--workers 2] [--sensitivity]. Paper robot, forward gait, the defaults of
:func:`piezocrawl.dynamics.simulate_dynamics` (ramp waveform, mu = 0.3, modal damping
0.02, 5 mm elements), ``dt = 0.125 ms / d`` for each divisor ``d`` (d = 1 is the
automatic step at 10 Hz). Prints

(a) per run: the motion per cycle of every cycle (mm), then over the cycles from
    ``--settle`` on: the mean, its standard error (and that of 10-cycle batch means,
    which allows for correlation between cycles), the standard deviation of one cycle,
    the range, the lowest gap and the CPU time;
(b) the change of the settled mean at each halving of the step, in per cent and in
    units of the two means' combined standard error, and the observed order
    ``p = log2(|d1| / |d2|)`` from successive differences;
(c) ``--sensitivity``: two 2-cycle runs at the automatic step whose frequencies differ
    by 1e-7 relative (10 and 10.000001 Hz: the time grid and the drive shift smoothly by
    1e-7): the largest height difference between them, per millisecond of the first
    50 ms (log10 m), and the motion of each cycle in both.

Nothing is asserted: this is a study. A 110-cycle run takes ~14 s CPU at d = 1 and
about d times that at d (2 shared cores, quiet); the default set, ~200 s CPU in all.
The figures of 24 Dec 2026 are in docs/model.md ("Time-step convergence at 10 Hz";
with ``--ground-modulus``, "Dynamics on a Winkler foundation").
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np

from piezocrawl import load_robot
from piezocrawl.dynamics import simulate_dynamics

AUTO_DT_10HZ = 0.125e-3
"""The automatic step at 10 Hz (25 ms gait steps / 200)."""


def run(divisor: int, cycles: int, frequency: float = 10.0, frames_per_cycle: int = 10,
        modulus: float | None = None, beta: float | None = None):
    """One run at dt = 0.125 ms / divisor: (dt, motion per cycle (m), lowest gap, CPU s);
    on ``Foundation(modulus)`` if given, with Rayleigh ``beta`` damping if given."""
    from piezocrawl.damping import Damping
    from piezocrawl.ground import Foundation

    robot = load_robot("paper")
    start = time.process_time()
    extra = {}
    if modulus is not None:
        extra["ground"] = Foundation(modulus)
    if beta is not None:
        extra["damping"] = Damping(model="rayleigh", alpha=0.0, beta=beta)
    res = simulate_dynamics(robot, "forward", frequency, cycles=cycles, settle_cycles=0,
                            dt=AUTO_DT_10HZ / divisor, frames_per_cycle=frames_per_cycle,
                            **extra)
    return res.dt, np.asarray(res.per_cycle_each_m), res.min_gap_m, time.process_time() - start


def settled_stats(each: np.ndarray, settle: int) -> dict:
    """Mean, standard errors (plain and of 10-cycle batch means), sd, range of the
    cycles from ``settle`` on."""
    x = each[settle:]
    n = x.size
    out = {"n": n, "mean": float(np.mean(x)), "sd": float(np.std(x, ddof=1)),
           "min": float(np.min(x)), "max": float(np.max(x))}
    out["se"] = out["sd"] / math.sqrt(n)
    nb = n // 10
    if nb >= 2:
        b = x[: nb * 10].reshape(nb, 10).mean(axis=1)
        out["se_batch"] = float(np.std(b, ddof=1) / math.sqrt(nb))
    else:
        out["se_batch"] = float("nan")
    return out


def print_runs(results: dict, settle: int) -> dict:
    stats = {}
    for d, (dt, each, gap, cpu) in sorted(results.items()):
        s = settled_stats(each, settle)
        stats[d] = s
        print(f"dt/{d} = {dt * 1e3:.5f} ms: per cycle (mm) "
              + " ".join(f"{v * 1e3:.4f}" for v in each))
        print(f"    cycles {settle}..{each.size - 1} (n = {s['n']}): "
              f"mean {s['mean'] * 1e3:.5f} mm, "
              f"se {s['se'] * 1e3:.5f} (batch {s['se_batch'] * 1e3:.5f}), sd {s['sd'] * 1e3:.5f}"
              f" ({100 * s['sd'] / abs(s['mean']):.0f} %), range {s['min'] * 1e3:.5f} .. "
              f"{s['max'] * 1e3:.5f}; lowest gap {gap * 1e6:.1f} um; {cpu:.0f} s CPU")
    return stats


def print_halvings(stats: dict) -> None:
    ds = sorted(stats)
    diffs = []
    for a, b in zip(ds, ds[1:], strict=False):
        sa, sb = stats[a], stats[b]
        d = sb["mean"] - sa["mean"]
        diffs.append(d)
        se = math.hypot(sa["se"], sb["se"])
        print(f"dt/{a} -> dt/{b}: {d * 1e3:+.5f} mm ({100 * d / abs(sa['mean']):+.1f} %, "
              f"{d / se:+.1f} se)  criterion |change| < 2 %: "
              f"{'met' if abs(d) < 0.02 * abs(sa['mean']) else 'not met'}")
    for i in range(len(diffs) - 1):
        p = math.log2(abs(diffs[i]) / abs(diffs[i + 1])) if diffs[i + 1] else float("inf")
        same = diffs[i] * diffs[i + 1] > 0
        print(f"observed order from differences {i + 1}, {i + 2}: p = {p:.2f}"
              + ("" if same else " (differences change sign: not in the asymptotic range)"))


def sensitivity() -> None:
    robot = load_robot("paper")
    a, b = (simulate_dynamics(robot, "forward", f, cycles=2, settle_cycles=0,
                              frames_per_cycle=800) for f in (10.0, 10.000001))
    d = np.max(np.abs(a.heights - b.heights), axis=1)
    ms = np.round(a.times * 1e3).astype(int)
    line = []
    for t in range(0, 51, 2):
        i = int(np.argmax(ms >= t))
        line.append(f"{t}:{math.log10(max(d[i], 1e-16)):.1f}")
    print("(c) height difference, 10 vs 10.000001 Hz, log10 m at t (ms): " + " ".join(line))
    for name, r in (("10 Hz", a), ("10.000001 Hz", b)):
        print(f"    {name}: per cycle (mm) " + " ".join(f"{v * 1e3:.5f}"
                                                      for v in r.per_cycle_each_m))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=110, help="cycles per run")
    ap.add_argument("--settle", type=int, default=10, help="cycles left out of the means")
    ap.add_argument("--divisors", default="1,2,4,8", help="dt = 0.125 ms / each")
    ap.add_argument("--workers", type=int, default=2, help="processes")
    ap.add_argument("--sensitivity", action="store_true", help="also (c)")
    ap.add_argument("--ground-modulus", type=float, default=None,
                    help="on a Winkler foundation of this modulus, N/m^3 (the fifth pass: "
                    "1e9 with --cycles 12 --settle 8 --divisors 1,2,4,8)")
    ap.add_argument("--beta", type=float, default=None,
                    help="Rayleigh damping beta (s) instead of the robot's modal damping")
    args = ap.parse_args()
    divisors = [int(v) for v in args.divisors.split(",")]
    if not 0 <= args.settle < args.cycles - 1:
        raise SystemExit("--settle: allowed 0 .. cycles - 2")
    # the longest runs first, so that the pool's last task is a short one
    order = sorted(divisors, reverse=True)
    with ProcessPoolExecutor(max_workers=args.workers, mp_context=get_context("spawn")) as ex:
        futures = {d: ex.submit(run, d, args.cycles, modulus=args.ground_modulus,
                                beta=args.beta) for d in order}
        results = {d: f.result() for d, f in futures.items()}
    print(f"(a) paper robot, forward gait, 10 Hz, {args.cycles} cycles per run")
    stats = print_runs(results, args.settle)
    print("(b) the settled mean on halving the step")
    print_halvings(stats)
    if args.sensitivity:
        sensitivity()


if __name__ == "__main__":
    main()
