"""``piezocrawl optimize``: the fastest robust design within a spec's ranges (docs/optimize.md).

The spec extends a sweep's (:mod:`piezocrawl.studies.optimize_spec`); the run is
:func:`piezocrawl.studies.optimize.optimize`; the files it writes are
:mod:`piezocrawl.studies.optimize_files`'; the Pareto figure is drawn here.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from ..errors import PiezocrawlError
from .files import check_text_file
from .format import format_table, print_json
from .parser import Parser


def cmd_optimize(args) -> int:
    from ..studies.optimize import optimize
    from ..studies.optimize_files import check_out_dir, summary, write_results
    from ..studies.optimize_spec import load_optimize_spec

    check_text_file(args.spec, "SPEC", "TOML")
    if args.trials is not None and args.trials < 1:
        raise PiezocrawlError(f"--trials: allowed an integer >= 1, got {args.trials}")
    out = Path(args.out) if args.out else Path(f"{Path(args.spec).stem}_optimize")
    check_out_dir(out, args.force)
    spec = load_optimize_spec(args.spec)
    n = spec.trials if args.trials is None else args.trials
    tty = sys.stderr.isatty()

    def progress(trial):
        if tty:
            print(f"\rtrial {trial.number + 1}/{n}", end="", file=sys.stderr, flush=True)

    result = optimize(spec, trials=n, progress=progress)
    if tty:
        print(file=sys.stderr)
    written = write_results(result, out, force=args.force)
    if args.plot:
        _pareto(result, args.plot)
    if args.json:
        print_json({**summary(result), "files": {k: str(v) for k, v in written.items()},
                    "plot": args.plot})
        return 0
    _report(result, written, args.plot)
    return 0


def _report(result, written, plot) -> None:
    spec, best, base = result.spec, result.best, result.baseline
    unit, scale = ("um", 1e6) if spec.gait_objective else ("1/(m V)", 1.0)

    def show(x):
        return "-" if x is None or not math.isfinite(x) else f"{x * scale:.6g}"

    rows = [["base design", show(base.objective), show(base.margin),
             "yes" if base.feasible else "no"]]
    if best is not None:
        rows.append([f"best ({_which(best)})", show(best.objective), show(best.margin),
                     "yes"])
    print(format_table([f"design ({spec.objective})", f"objective, {unit}",
                        f"margin, {unit}", "feasible"], rows))
    if best is None:
        print(result.message)
    else:
        for name, value in best.params.items():
            print(f"  {name} = {value:.6g}")
    print(f"{len(result.trials)} trials ({sum(t.feasible for t in result.trials)} feasible, "
          f"{sum(t.failed for t in result.trials)} failed), {result.evaluations} evaluations, "
          f"{result.seconds:.1f} s CPU; optimizer {spec.optimizer}, seed {spec.seed}")
    files = ", ".join(str(p) for p in written.values())
    print(f"  written: {files}" + (f"; Pareto figure: {plot}" if plot else ""))


def _pareto(result, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.transforms import blended_transform_factory

    from ..studies.optimize import second

    spec = result.spec
    gait = spec.gait_objective
    if gait:
        xs = 1e6 if spec.pareto == "margin" else 1e3
        xlabel = ("margin: worst motion over the robust set, um per cycle" if
                  spec.pareto == "margin" else "energy per cycle, mJ")

        def x_of(t):
            return second(spec, t) * xs
    else:
        name = spec.names[0]
        xlabel = name

        def x_of(t):
            return t.params.get(name, math.nan)
    ys = 1e6 if gait else 1.0
    ylabel = "motion per cycle (nominal), um" if gait else spec.objective
    done = [t for t in result.trials if not t.failed and math.isfinite(x_of(t))]
    failed = [t for t in result.trials if t not in done]
    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    ax.scatter([x_of(t) for t in done if not t.feasible],
               [t.objective * ys for t in done if not t.feasible], s=18, facecolors="none",
               edgecolors="0.6", label="trial, not robust")
    ax.scatter([x_of(t) for t in done if t.feasible],
               [t.objective * ys for t in done if t.feasible], s=18, color="0.55",
               label="trial, robust (feasible)")
    if failed:
        rug = blended_transform_factory(ax.transAxes, ax.transAxes)
        k = [0.02 + 0.96 * (i + 0.5) / len(failed) for i in range(len(failed))]
        ax.scatter(k, [0.02] * len(failed), marker="x", color="tab:red", s=18,
                   transform=rug, label=f"failed ({len(failed)}: no number)")
    if gait:
        front = result.pareto_front()
        ax.plot([x_of(t) for t in front], [t.objective * ys for t in front], "-o",
                color="tab:blue", ms=4, lw=1.2, label="Pareto front")
        if spec.pareto == "margin":
            ax.axvline(0, color="k", lw=0.6)
        base = result.baseline
        if not base.failed and math.isfinite(x_of(base)):
            ax.scatter([x_of(base)], [base.objective * ys], marker="D", color="tab:green",
                       s=40, zorder=5, label="base design")
    if result.best is not None:
        ax.scatter([x_of(result.best)], [result.best.objective * ys], marker="*", s=180,
                   color="tab:orange", edgecolors="k", zorder=6,
                   label=f"best ({_which(result.best)})")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"piezocrawl optimize: {len(result.trials)} trials, {spec.optimizer}, "
                 f"seed {spec.seed}", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def add_command(parser: Parser) -> None:
    """The ``piezocrawl optimize`` sub-command and its options."""
    p = parser.add_command(
        "optimize", help="the fastest robust design within a spec's ranges (Optuna)"
    )
    p.add_argument("spec", metavar="SPEC.toml", help="the optimisation's spec (docs/optimize.md)")
    p.add_argument("--trials", type=int, metavar="N", help="trials (default: the spec's)")
    p.add_argument("--out", metavar="DIR",
                   help="directory of the best robot and gait files, trials table and "
                   "summary (default: SPEC_optimize)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--plot", metavar="PARETO.png",
                   help="figure of every trial, the Pareto front and the best (png, pdf, svg)")
    p.add_argument("--force", action="store_true",
                   help="overwrite the files of an earlier run in DIR and the figure")
    p.set_defaults(func=cmd_optimize)


def _which(trial) -> str:
    """``trial N``, or ``the base design`` (number -1) when no trial beat it."""
    return "the base design" if trial.number < 0 else f"trial {trial.number}"
