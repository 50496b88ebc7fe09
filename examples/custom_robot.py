"""A custom robot from a TOML file: its shape and where it pushes on the ground.

The robot (``custom_robot.toml`` beside this script) is three identical actuators of
one laminate with a 2 g payload at the centre. Driven at one voltage, the strip has
one natural curvature kappa0 everywhere, so its two ends curl up and the middle lies
flat. The closed form (the paper's single clamped actuator, at both ends): each end
lifts off over d = sqrt(2 EI kappa0 / (q g)), rises to kappa0 d^2 / 4 at its tip,
and presses a point force q g d onto the ground at the lift-off point; the flat part
carries its own weight and the payload.

Run:  python custom_robot.py [shape.png]   (the figure only if a path is given)
"""

import sys
from pathlib import Path

from piezocrawl import load_robot, solve

VOLTS = [40, 40, 40]

robot = load_robot(Path(__file__).with_name("custom_robot.toml"))
lam = robot.laminates["bimorph"].properties
print(f"EI per width: {lam.EI_per_width:.6e} N m")
print(f"mass per area: {lam.mass_per_area:.6e} kg/m^2")
print(f"curvature at {VOLTS[0]} V: {robot.natural_curvature(VOLTS)[0]:.6e} 1/m")

eq = solve(robot, VOLTS)
print(f"weight: {eq.weight * 1e3:.6f} mN")
for c in eq.contacts:
    print(
        f"contact {c.kind}: {c.x_start * 1e3:.4f} .. {c.x_end * 1e3:.4f} mm, "
        f"total {c.force * 1e3:.6f} mN, edges {c.edge_forces[0] * 1e3:.6f} "
        f"and {c.edge_forces[1] * 1e3:.6f} mN"
    )
print(f"tip heights: {eq.end_clearance[0] * 1e3:.6f} and {eq.end_clearance[1] * 1e3:.6f} mm")
print("force per actuator (mN):", " ".join(f"{f * 1e3:.6f}" for f in eq.actuator_contact_force))

if len(sys.argv) > 1:
    import matplotlib

    matplotlib.use("Agg")
    from piezocrawl.plotting import plot_equilibrium

    plot_equilibrium(eq).savefig(sys.argv[1], dpi=120)
    print(f"figure: {sys.argv[1]}")
