"""A voltage sweep with ``solve_many``: contact force and lift-off against voltage.

The paper robot with all five actuators at one *model* voltage V (the paper's
P2-equivalent voltage; #3 is a P1 actuator, driven at the physical voltage that curls
it the same way) has one natural curvature along its whole length. Its ends curl up
and lift off over the paper's L_SUS = sqrt(2 EI gamma V / (q g)); the flat middle
carries q g per length and a point force q g L_SUS at each lift-off point.
``solve_many`` warm-starts each solve from the previous one.

Run:  python voltage_sweep.py [sweep.png]   (the figure only if a path is given)
"""

import sys

import numpy as np

from piezocrawl import load_robot, solve_many

robot = load_robot("paper")
volts = np.arange(25.0, 251.0, 25.0)
results = solve_many(robot, [[v] * 5 for v in volts], model=True)

print(f"weight: {results[0].weight * 1e3:.6f} mN")
print("model V | lift-off x (mm) | edge force (mN) | distributed (mN) | tip height (mm)")
rows = []
for v, eq in zip(volts, results, strict=True):
    flat = eq.contacts[0]
    rows.append((v, flat.x_start, flat.edge_forces[0], eq.end_clearance[0]))
    print(
        f"{v:7.1f} | {flat.x_start * 1e3:15.4f} | {flat.edge_forces[0] * 1e3:15.6f} | "
        f"{flat.distributed_force * 1e3:16.6f} | {eq.end_clearance[0] * 1e3:15.6f}"
    )

if len(sys.argv) > 1:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = np.array(rows)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(table[:, 0], table[:, 2] * 1e3, "o-")
    ax.set_xlabel("model voltage on every actuator (V)")
    ax.set_ylabel("point force at each lift-off (mN)")
    fig.tight_layout()
    fig.savefig(sys.argv[1], dpi=120)
    print(f"figure: {sys.argv[1]}")
