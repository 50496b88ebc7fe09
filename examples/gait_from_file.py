"""A gait from a file: load it, walk it, and walk its mirror image.

``walk.toml`` beside this script is the paper's forward cycle written out. The paper
robot is mirror-symmetric (P2, P2, P1, P2, P2), so the same cycle with every state
mirrored (actuator k driven as actuator 6 - k was) must walk exactly the other way.
The quasi-static motion per cycle is printed for the paper's ideal anchoring (the
raised side's outermost ground contact holds) and for Coulomb friction (mu = 0.3)
on the exact contact forces, each converged in the substeps to 0.5 um.

Run:  python gait_from_file.py [steps.png]   (the figure only if a path is given)
"""

import sys
from pathlib import Path

from piezocrawl import load_robot
from piezocrawl.gait import Gait, load_gait, simulate_gait

robot = load_robot("paper")
gait = load_gait(robot, Path(__file__).with_name("walk.toml"))
swap = {"left": "right", "right": "left"}
labels = tuple(" ".join(swap.get(w, w) for w in label.split()) for label in gait.labels)
mirror = Gait(gait.name + ", mirrored", gait.states[:, ::-1].copy(), labels)
print(f"gait: {gait.name} ({gait.n_steps} steps)")

ideal = simulate_gait(robot, gait, mode="ideal")
ideal_mirror = simulate_gait(robot, mirror, mode="ideal")
coulomb = simulate_gait(robot, gait, mode="coulomb", mu=0.3, cycles=2)
print(f"ideal anchoring per cycle: {ideal.steady_per_cycle * 1e3:.6f} mm")
print(f"ideal anchoring, mirrored gait, per cycle: {ideal_mirror.steady_per_cycle * 1e3:.6f} mm")
print(f"Coulomb mu=0.3 per cycle: {coulomb.steady_per_cycle * 1e3:.6f} mm")
print(f"cycle time: {ideal.cycle_time:.3f} s")
print(f"Coulomb speed: {coulomb.speed * 1e6:.6f} um/s")
for step in coulomb.steps[-gait.n_steps :]:
    print(
        f"  {step.label:>13}: centre {step.centre * 1e3:+.6f} mm, "
        f"feet {step.left_foot * 1e3:+.6f} / {step.right_foot * 1e3:+.6f} mm"
    )

if len(sys.argv) > 1:
    import matplotlib

    matplotlib.use("Agg")
    from piezocrawl.plotting import plot_gait

    plot_gait(coulomb).savefig(sys.argv[1], dpi=120)
    print(f"figure: {sys.argv[1]}")
