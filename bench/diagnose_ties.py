"""Diagnose friction ties in a Coulomb gait: where does round-off pick the foot that holds?

Run: python bench/diagnose_ties.py [--curvature 0.13 0.14 0.15] [--all]. The paper robot's
forward gait (mu = mu_static = 0.3, two cycles, default ramp) with a uniform residual
curvature on every segment (as ``studies.parameters`` applies ``residual_curvature``).
For every friction increment the gait computes it logs the two outermost contact points'
normal forces and, where a group of contacts stuck before, the force that group needs
against its static capacity (``need / capacity``, :func:`piezocrawl.friction._still_sticking`);
it prints the increments that sit on a tie at round-off level (``|need/capacity - 1|``
or ``|N_left - N_right| / N`` below the solver's certified force accuracy,
:data:`piezocrawl.equilibrium.BALANCE_TOLERANCE`), and the sticking group's make-up.

What it showed on main at af4eadf (Dec 2026): with curvature 0.13-0.15 1/m the strip
stands on two interior points (the hump's feet, at +-0.13 m) with exactly W/2 on each
(linear beam theory: a symmetric mass on two symmetric points) through steps 3 and 4.
In step 3 (left end up) the shape change moves neither point (d = 0 at both), so both
stick as one group, and the code kept *one* of them as the group's representative: the
first largest normal force, a choice made by the last bit of N (N_left - N_right =
+-1e-16 N of 0.0896 N). In step 4 (middle off) the two points separate; the
representative's point kept holding with need/capacity = 1 +- 2.4e-15 (inside the old
1e-12 keep rule), so the round-off choice of step 3 set which foot held the whole
step, and the sign of the motion per cycle (0.13 1/m: -74.05 um, 0.14: +73.29 um).

With the tie rule (ties branch, piezocrawl.friction "Ties") the group of both feet is
remembered whole, led by "order" where the forces did not name its representative; at the
split of step 4 the parts tie (need/capacity - 1 = +-1e-15) and neither is preferred: the
last column says the rule decided, and 0.13 / 0.14 1/m give +0.0013 / +0.0017 um/cycle.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from piezocrawl import friction_rules, load_robot
from piezocrawl.equilibrium import BALANCE_TOLERANCE
from piezocrawl.gait import paper_gait, simulate_gait


def _ratio(d, n, mu_k, mu_s, push, held) -> float:
    """need / capacity of the group of ``held`` (the arithmetic of ``_still_sticking``)."""
    scale = 1e-15 + 1e-9 * float(np.max(np.abs(d)))
    mask = np.abs(d - d[held]) <= scale
    u = -float(np.mean(d[mask]))
    need = push + float(np.sum((mu_k * n)[~mask] * np.sign(u + d[~mask])))
    return abs(need) / float(np.sum((mu_s * n)[mask]))


def trace(curvature: float) -> tuple[object, list[dict]]:
    """Run the gait with every increment logged; restores the rule afterwards."""
    base = load_robot("paper")
    robot = base.with_residual_curvature([curvature] * len(base.segments))
    seen: dict = {}
    original_shift, original_increment = friction_rules.stick_slip_shift, (
        friction_rules.CoulombStickSlip.increment
    )

    def shift(d, n, mu_k, mu_s, push=0.0, held=None, at_rest=False, **more):
        seen.update(d=np.asarray(d), n=np.asarray(n), mu_k=mu_k, mu_s=mu_s, push=push, held=held)
        return original_shift(d, n, mu_k, mu_s, push, held, at_rest, **more)

    log: list[dict] = []

    def increment(self, step, prev, eq, held_at=None, at_rest=False):
        inc = original_increment(self, step, prev, eq, held_at, at_rest)
        s, n, d = inc.points.positions, seen["n"], seen["d"]
        held = seen["held"]
        rows = [held] if isinstance(held, int | np.integer) else list(held or [])
        ratio = (
            _ratio(d, n, seen["mu_k"], seen["mu_s"], seen["push"], int(rows[0]))
            if rows else np.nan
        )
        log.append(dict(
            step=step, voltages=np.asarray(eq.voltages), held_at=held_at, now=inc.held_at,
            ratio=ratio, n_left=float(n[np.argmin(s)]), n_right=float(n[np.argmax(s)]),
            kinds="".join(c.kind.value[0] for c in eq.contacts), shift=inc.shift,
            balance=max(eq.force_balance_error, eq.moment_balance_error),
            tie=getattr(inc, "tie", None),
        ))
        return inc

    friction_rules.stick_slip_shift = shift
    friction_rules.CoulombStickSlip.increment = increment
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = simulate_gait(robot, paper_gait(robot, "forward"), cycles=2, mode="coulomb",
                                mu=0.3, allow_out_of_rating=True)
    finally:
        friction_rules.stick_slip_shift = original_shift
        friction_rules.CoulombStickSlip.increment = original_increment
    return res, log


def _position(x) -> str:
    if x is None:
        return "none"
    if isinstance(x, tuple):  # a group; "order": its representative named by order
        return "(" + ", ".join("order" if v == np.inf else f"{v * 1e3:+.1f}" for v in x) + ") mm"
    return f"{x * 1e3:+.1f} mm"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--curvature", type=float, nargs="+", default=[0.13, 0.14, 0.15])
    ap.add_argument("--all", action="store_true", help="print every increment")
    args = ap.parse_args()
    print(f"certified force accuracy: balance error <= BALANCE_TOLERANCE = "
          f"{BALANCE_TOLERANCE:g} of the loads (exact solutions reach ~1e-14)")
    for k in args.curvature:
        res, log = trace(k)
        ratios = np.array([x["ratio"] for x in log])
        with_group = np.isfinite(ratios)
        near = with_group & (np.abs(ratios - 1) <= BALANCE_TOLERANCE)
        split = [abs(x["n_left"] - x["n_right"]) <= BALANCE_TOLERANCE * x["n_left"] for x in log]
        print(f"\nresidual curvature {k:g} 1/m: steady motion {res.steady_per_cycle * 1e6:+.4f} "
              f"um/cycle, anchors {[s.anchor for s in res.steps]}, tie decisions "
              f"{getattr(res, 'tie_decisions', 'n/a')}")
        largest = np.max(np.abs(ratios[near] - 1), initial=0)
        print(f"  {len(log)} increments, {int(with_group.sum())} with a held group, "
              f"{int(near.sum())} of them need/capacity within {BALANCE_TOLERANCE:g} of 1 "
              f"(largest |ratio - 1| among them {largest:.1e}); "
              f"{sum(split)} with N_left = N_right to {BALANCE_TOLERANCE:g}; largest balance "
              f"error of their equilibria {max(x['balance'] for x in log):.1e}")
        print("  step  voltages (V)                      held before -> now            "
              "need/cap-1   N_L (N)     N_L-N_R     contacts  shift (um)  tie")
        for x, nr, sp in zip(log, near, split, strict=True):
            if not (args.all or nr or (sp and x["now"] is not None and x["held_at"] is None)):
                continue
            v = " ".join(f"{u:6.1f}" for u in x["voltages"])
            print(f"  {x['step'] + 1:>4}  {v}  {_position(x['held_at']):>16} -> "
                  f"{_position(x['now']):<16} {x['ratio'] - 1:+.1e}  {x['n_left']:.5e} "
                  f"{x['n_left'] - x['n_right']:+.1e}  {x['kinds']:<9} {x['shift'] * 1e6:+.4f}"
                  f"  {x['tie']}")


if __name__ == "__main__":
    main()
