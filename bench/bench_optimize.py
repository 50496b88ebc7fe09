"""Benchmark of ``piezocrawl optimize`` (piezocrawl.studies.optimize): what a trial costs.

Run: python bench/bench_optimize.py [--rounds 6] [--trials 40]

Prints, as process CPU times and medians:

1. one design's nominal gait through the optimiser (:func:`evaluate_design`, no robust
   set: the study's robot built from the spec's TOML data, the paper's forward gait
   with the design's on-voltages, :func:`~piezocrawl.studies.outputs.gait_values`)
   against :func:`~piezocrawl.gait.simulate_gait` called directly on the same design,
   interleaved (order swapped every round, a new design every round), and their ratio:
   the study layer's overhead on a gait;
2. Optuna's own cost per trial (multivariate TPE ask and tell, 3 parameters, a cheap
   analytic objective), median over the trials after the start-up ones, beside the
   gait: what the optimiser adds to a trial.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import numpy as np

from piezocrawl import load_robot
from piezocrawl.gait import paper_gait, simulate_gait
from piezocrawl.studies.optimize import evaluate_design
from piezocrawl.studies.optimize_spec import optimize_spec_from_dict

VARY = {"drive.on_voltages[1]": {"min": 0, "max": 360},
        "drive.on_voltages[3]": {"min": 0, "max": 1500},
        "drive.on_voltages[5]": {"min": 0, "max": 360}}


def _direct(robot, v):
    gait = paper_gait(robot, "forward", on_voltages=[v[0], 300.0, v[1], 300.0, v[2]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_gait(robot, gait, cycles=2, mu=0.3).steady_per_cycle


def gait_overhead(rounds: int) -> None:
    spec = optimize_spec_from_dict({"trials": 1, "vary": VARY})
    robot = load_robot("paper")
    rng = np.random.default_rng(0)
    designs = rng.uniform([150, 900, 150], [360, 1500, 360], size=(rounds + 1, 3))
    evaluate_design(spec, dict(zip(VARY, designs[0], strict=True)))  # warm up both paths
    _direct(robot, designs[0])
    ratios, ours, theirs = [], [], []
    for k, v in enumerate(designs[1:]):
        params = dict(zip(VARY, v, strict=True))
        times = {}
        for which in (("ours", "direct") if k % 2 == 0 else ("direct", "ours")):
            t = time.process_time()
            if which == "ours":
                a = evaluate_design(spec, params).objective
            else:
                b = _direct(robot, v)
            times[which] = time.process_time() - t
        assert a == b or abs(a / b - 1) < 1e-12, (a, b)
        ours.append(times["ours"])
        theirs.append(times["direct"])
        ratios.append(times["ours"] / times["direct"])
    print(f"1. one nominal gait (2 cycles), {rounds} interleaved rounds: evaluate_design "
          f"{statistics.median(ours) * 1e3:.0f} ms, simulate_gait directly "
          f"{statistics.median(theirs) * 1e3:.0f} ms; ratio median "
          f"{statistics.median(ratios):.2f} (min {min(ratios):.2f}, max {max(ratios):.2f})")
    return statistics.median(theirs)


def optuna_overhead(trials: int, gait_seconds: float) -> None:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    from optuna.distributions import FloatDistribution

    dist = {name: FloatDistribution(r["min"], r["max"]) for name, r in VARY.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        study = optuna.create_study(direction="maximize", sampler=optuna.samplers.TPESampler(
            seed=0, multivariate=True, n_startup_trials=10))
        costs = []
        for _ in range(trials):
            t = time.process_time()
            trial = study.ask(dist)
            x = np.array([trial.params[n] for n in VARY]) / [360, 1500, 360]
            trial.set_constraint("robustness", float(x[2] - 0.5))
            study.tell(trial, float(-np.sum((x - 0.6) ** 2)))
            costs.append(time.process_time() - t)
    late = statistics.median(costs[10:]) if trials > 10 else statistics.median(costs)
    print(f"2. Optuna TPE (multivariate, constrained) ask + tell per trial after the 10 "
          f"start-up trials, {trials} trials: {late * 1e3:.1f} ms median, "
          f"{late / gait_seconds:.1%} of one gait")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--trials", type=int, default=40)
    args = parser.parse_args()
    gait_seconds = gait_overhead(args.rounds)
    optuna_overhead(args.trials, gait_seconds)


if __name__ == "__main__":
    main()
