"""CPU time of the uncertainty bands of ``reproduce --bands N``, printed.

    PYTHONPATH=src python bench/bench_bands.py [N] [REPEATS]

Runs the Monte Carlo of :mod:`piezocrawl.reproduce.bands` (N samples, the paper
preset) REPEATS times after one warm-up run (which pays any compilation and the fit
behind the spreads) and prints the median process CPU time, per evaluation (N + 1:
the nominal prediction too) and the failed samples.
"""

from __future__ import annotations

import statistics
import sys
import time

from piezocrawl.reproduce import bands, scenarios


def main(n: int = 16, repeats: int = 3) -> None:
    times = []
    for run in range(repeats + 1):
        scenarios.clear()
        t = time.process_time()
        mc = bands.bands("paper", n, seed=run)
        if run:
            times.append(time.process_time() - t)
    cpu = statistics.median(times)
    failed = max(b.failed for b in mc.bands().values())
    print(f"bands over {n} samples: median {cpu:.2f} s CPU of {repeats} runs "
          f"({min(times):.2f}-{max(times):.2f}), {cpu / (n + 1):.3f} s per evaluation; "
          f"at most {failed} failed samples per prediction")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
