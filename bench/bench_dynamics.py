"""Benchmark of the dynamics (issue #12): one cycle, a frequency sweep, cost per simulated second.

Run: python bench/bench_dynamics.py [--quick] [--repeat 5] [--workers 2]. Paper robot,
forward gait, the defaults of :func:`piezocrawl.dynamics.simulate_dynamics` (ramp
waveform, mu = 0.3, 5 mm elements, the automatic time step). Prints

(a) one gait cycle at 10 Hz (``cycles=1, settle_cycles=0``): process CPU time, median
    of ``--repeat`` runs after one warm-up (compilation is not counted); target <= 2 s;
(b) a 20-frequency sweep, 0.05 to 40 Hz log-spaced, the defaults' 4 cycles (2 settling)
    at damping factor 1, on ``--workers`` processes (:func:`frequency_sweep`): wall time,
    the runs' summed CPU time and their ratio (the pool's speed-up, at most the worker
    count), with the quasi-static gait and the clamped modes included; target <= 3 min
    on 2 cores;
(c) the cost per simulated second at 10 Hz: (a) over the cycle's 0.1 s, beside the
    issue's figure for PyElastica (~10^6 explicit steps, ~2 minutes, to relax this
    strip to rest at 1 mm elements; quoted, not measured here).

``--quick``: (a) with 3 repeats, (b) over 6 frequencies from 0.2 to 40 Hz (the low
frequencies take the longest: a 0.05 Hz cycle is 20 s of simulated time). The
targets are printed beside the figures, never asserted. Absolute times drift with the
machine's load (2 cores shared): compare figures from one run.

Measured on the dyn-cli branch at dyn-core 4cd04b3 (2 shared cores, 23 Dec 2026): (a)
0.55 s CPU at load ~4 (median of 7), 2.37 s at load ~10 (median of 5); (b) 61.2 s wall,
the runs 79.9 s CPU, 0 of 20 failed, the slowest 0.05 Hz with 10.0 s; (c) 5.5 to 23.7 s
CPU per simulated second (the same two loads). A 10 Hz run has a fixed cost of about
0.26 s (the starting equilibrium) beside ~0.27 s per cycle (cycles=1 vs 3, quiet).

Contacts inside the elements (dyn-contact, 23 Dec 2026): (a) 0.43 s against main's
0.69 s at load ~7, ratio 0.61 (5 interleaved pairs: (a) run alternately on this tree
and on a copy of main, each the median of 3 runs).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from piezocrawl import load_robot
from piezocrawl.dynamics import simulate_dynamics
from piezocrawl.dynamics_sweep import frequency_sweep

CYCLE_TARGET_S = 2.0
SWEEP_TARGET_S = 180.0
PYELASTICA_RELAX = "~10^6 explicit steps, ~2 min (issue #12, quoted)"


def one_cycle(robot, repeat: int) -> tuple[float, object]:
    """Median CPU time of one 10 Hz cycle, and the last result."""
    simulate_dynamics(robot, "forward", 10.0, cycles=1, settle_cycles=0)  # warm-up
    times = []
    for _ in range(repeat):
        start = time.process_time()
        res = simulate_dynamics(robot, "forward", 10.0, cycles=1, settle_cycles=0)
        times.append(time.process_time() - start)
    return statistics.median(times), res


def sweep(robot, frequencies, workers: int):
    start = time.perf_counter()
    out = frequency_sweep(robot, frequencies, workers=workers, progress=False)
    return time.perf_counter() - start, out


def _sweep_verdict(wall: float, failed: int, quick: bool) -> str:
    if quick:
        return "  (quick: the target is for the full 20 frequencies from 0.05 Hz)"
    if failed:
        # a failed run stops early: the time is not that of the whole sweep
        return f"  target <= {SWEEP_TARGET_S:g} s: not judged ({failed} runs failed)"
    return f"  target <= {SWEEP_TARGET_S:g} s: {'met' if wall <= SWEEP_TARGET_S else 'NOT met'}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short version")
    ap.add_argument("--repeat", type=int, default=None, help="runs of (a) (default 5, quick 3)")
    ap.add_argument("--workers", type=int, default=2, help="processes of (b)")
    args = ap.parse_args()
    repeat = args.repeat or (3 if args.quick else 5)
    robot = load_robot("paper")

    cycle, res = one_cycle(robot, repeat)
    print(
        f"(a) one cycle at 10 Hz: {cycle:.3f} s CPU (median of {repeat}; {res.n_steps} steps "
        f"of {res.dt:.3g} s)  target <= {CYCLE_TARGET_S:g} s: "
        f"{'met' if cycle <= CYCLE_TARGET_S else 'NOT met'}"
    )

    freqs = np.geomspace(0.2, 40.0, 6) if args.quick else np.geomspace(0.05, 40.0, 20)
    wall, result = sweep(robot, freqs, args.workers)
    cpu = sum(r.cpu_s for r in result.runs)
    failed = len(result.failed)
    slowest = max(result.runs, key=lambda r: r.cpu_s)
    print(
        f"(b) {len(freqs)}-frequency sweep {freqs[0]:g}-{freqs[-1]:g} Hz on {args.workers} "
        f"worker(s): {wall:.1f} s wall, runs {cpu:.1f} s CPU (speed-up {cpu / wall:.2f}), "
        f"slowest {slowest.frequency_Hz:.3g} Hz {slowest.cpu_s:.1f} s, {failed} failed"
        + _sweep_verdict(wall, failed, args.quick)
    )

    per_second = cycle / 0.1
    print(
        f"(c) cost per simulated second at 10 Hz: {per_second:.2f} s CPU "
        f"({per_second / (res.n_steps * 10) * 1e6:.1f} us per time step); "
        f"PyElastica: {PYELASTICA_RELAX}"
    )


if __name__ == "__main__":
    main()
