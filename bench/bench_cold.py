"""The cold solve and its first QP, this checkout against another (issue #10).

Run: python bench/bench_cold.py --base /tmp/base/src [--n 300] [--rounds 6]

Two worker processes, one on this checkout's ``src`` and one on ``--base`` (e.g. the
``src`` of a throwaway worktree of the unchanged main), each kept alive and asked in
turn (the order swapped every round) for one batch: ``--n`` cold solves of
bench_solve.py's random sets on the paper robot (voltages over the ratings, zeros,
small voltages, end masses), then the solver's first QP (``solve_qp`` on length / 50)
of the same sets alone. Times are process CPU time. Each round's ratios come from
back-to-back batches, so the machine's drifting load cancels; the medians over the
rounds are printed:

* cold solve: median, p90 and mean per solve, this / base;
* first QP alone: median and mean per call, this / base;
* how the first QPs were solved (the banded kernel, or Clarabel after it) and the
  banded kernel's iterations (its median, with the median time per iteration).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def serve(n: int, seed: int) -> None:
    """The worker: one line in, one batch's figures out as JSON."""
    warnings.simplefilter("ignore", RuntimeWarning)
    sys.path.insert(0, HERE)
    from bench_solve import random_sets
    from piezocrawl import load_robot, solve
    from piezocrawl._problem import setup
    from piezocrawl._qp import solve_qp

    robot = load_robot("paper")
    sets = random_sets(robot, n, np.random.default_rng(seed))
    problems = [setup(robot, v, None, m, None, None, False) for v, m in sets]
    for v, m in sets[:20]:  # compiled kernels loaded, caches warm
        solve(robot, v, masses=m, raise_on_failure=False)
    for line in sys.stdin:
        if not line.strip():
            break
        cold, qp, methods, its = [], [], [], []
        for v, m in sets:
            t0 = time.process_time()
            solve(robot, v, masses=m, raise_on_failure=False)
            cold.append(time.process_time() - t0)
        for p in problems:
            h = p.tol.length / 50
            t0 = time.process_time()
            res = solve_qp(p.tab, p.clamp_left, p.clamp_right, h)
            qp.append(time.process_time() - t0)
            methods.append(res.method)
        st_its = _banded_iterations(problems)
        cold_ms, qp_ms = np.array(cold) * 1e3, np.array(qp) * 1e3
        banded = [t for t, k in zip(qp_ms, methods, strict=True) if k == "banded"]
        out = {
            "cold median": float(np.median(cold_ms)),
            "cold p90": float(np.percentile(cold_ms, 90)),
            "cold mean": float(np.mean(cold_ms)),
            "qp median": float(np.median(qp_ms)),
            "qp mean": float(np.mean(qp_ms)),
            "banded qp median": float(np.median(banded)) if banded else float("nan"),
            "clarabel": int(sum(k == "clarabel" for k in methods)),
            "iterations": float(np.median(st_its)) if st_its else float("nan"),
        }
        its.append(out["iterations"])
        print(json.dumps(out), flush=True)


def _banded_iterations(problems) -> list[int]:
    """The banded kernel's iterations on each set's first QP, whichever API this
    checkout has (the fused ``solve_coarse`` or the older ``solve_banded``)."""
    from piezocrawl._qp import MM, qp_structure

    its = []
    for p in problems:
        tab = p.tab
        st = qp_structure(tab.x, tab.EI, p.clamp_left, p.clamp_right, p.tol.length / 50)
        if hasattr(st, "solve_coarse"):
            its.append(st.solve_coarse(tab).iterations)
            continue
        c = st.linear_term(tab)
        obj = 1.0 / (float(np.max(np.abs(c))) * MM)
        its.append(st.solve_banded(MM * MM * obj, c * (MM * obj)).iterations)
    return its


def compare(base: str, n: int, rounds: int, seed: int) -> None:
    here_src = os.path.join(os.path.dirname(HERE), "src")
    workers = {}
    for name, src in (("base", base), ("this", here_src)):
        workers[name] = subprocess.Popen(
            [sys.executable, __file__, "--n", str(n), "--seed", str(seed), "--worker"],
            env=dict(os.environ, PYTHONPATH=src),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
    got: dict[str, list[dict]] = {"base": [], "this": []}
    for r in range(rounds):
        for name in ("base", "this") if r % 2 == 0 else ("this", "base"):
            workers[name].stdin.write("go\n")
            workers[name].stdin.flush()
            got[name].append(json.loads(workers[name].stdout.readline()))
    for w in workers.values():
        w.stdin.close()
        w.wait()
    print(f"this checkout against {base}: {rounds} rounds of back-to-back batches, n = {n}")
    for key in ("cold median", "cold p90", "cold mean", "qp median", "qp mean",
                "banded qp median"):  # fmt: skip
        this = np.array([g[key] for g in got["this"]])
        ref = np.array([g[key] for g in got["base"]])
        ratios = this / ref
        print(
            f"  {key:17s} this {np.median(this):.3f} ms, base {np.median(ref):.3f} ms, "
            f"ratio {np.median(ratios):.3f} (rounds {ratios.min():.3f}-{ratios.max():.3f})"
        )
    for name in ("this", "base"):
        g = got[name][0]
        per = np.median([x["banded qp median"] for x in got[name]]) / g["iterations"] * 1e3
        print(
            f"  {name}: first QPs given to Clarabel {g['clarabel']} of {n}, banded "
            f"iterations median {g['iterations']:.0f}, ~{per:.1f} us per iteration "
            f"(the banded QP's median over its iterations, glue included)"
        )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--base", help="the package's src to compare with")
    parser.add_argument("--n", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        serve(args.n, args.seed)
    elif args.base:
        compare(args.base, args.n, args.rounds, args.seed)
    else:
        parser.error("--base SRC is required")


if __name__ == "__main__":
    main()
