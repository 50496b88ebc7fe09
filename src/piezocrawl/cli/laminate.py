"""``piezocrawl laminate``: section properties of a robot's laminates and actuators."""

from __future__ import annotations

import numpy as np

from .format import format_number, format_table, print_json
from .options import add_robot_args, robot_from_args
from .parser import Parser


def laminate_report(robot) -> dict:
    """The numbers ``piezocrawl laminate`` prints (SI).

    A robot made only of passive strips has no actuators: its actuator lists
    are empty and the main laminate is the first segment's.
    """
    first = robot.segments[robot.actuator_indices[0] if robot.n_actuators else 0]
    main = robot.laminates[first.laminate].properties
    laminates = {}
    for name, lam in robot.laminates.items():
        p = lam.properties
        laminates[name] = {
            "EI_per_width_Nm": p.EI_per_width,
            "mass_per_area_kg_m2": p.mass_per_area,
            "neutral_axis_m": p.neutral_axis,
            "total_thickness_m": p.total_thickness,
            "modulus_model": lam.modulus_model,
        }
    # the model-voltage factor needs the reference actuator type, which a
    # passive-only robot need not define
    per_volt = (
        robot.physical_to_model(np.ones(robot.n_actuators)).tolist() if robot.n_actuators else []
    )
    return {
        "robot": robot.name,
        "laminate": first.laminate,
        "EI_per_width_Nm": main.EI_per_width,
        "mass_per_area_kg_m2": main.mass_per_area,
        "neutral_axis_m": main.neutral_axis,
        "gamma_per_V_m": robot.actuator_gammas().tolist(),
        "actuator_mass_kg": robot.actuator_masses().tolist(),
        "actuator_labels": robot.actuator_labels,
        "actuator_types": [robot.segments[i].type for i in robot.actuator_indices],
        "model_voltage_per_volt": per_volt,
        "width_m": robot.width,
        "total_mass_kg": robot.total_mass,
        "laminates": laminates,
    }


def cmd_laminate(args) -> int:
    """Print the section properties of the robot of ``args`` (text or JSON)."""
    robot = robot_from_args(args)
    rep = laminate_report(robot)
    if args.json:
        print_json(rep)
        return 0
    print(f"robot {robot.name}" + (f": {robot.description}" if robot.description else ""))
    print(f"laminate {rep['laminate']!r} ({robot.laminates[rep['laminate']].modulus_model})")
    print(f"  EI per width      {format_number(rep['EI_per_width_Nm'], 5)} N*m")
    print(f"  mass per area     {format_number(rep['mass_per_area_kg_m2'], 5)} kg/m^2")
    print(
        f"  neutral axis      {format_number(rep['neutral_axis_m'] * 1e6, 2)} um "
        "above the bottom face"
    )
    print(
        f"  width             {robot.width * 1e3:g} mm, total mass "
        f"{format_number(robot.total_mass * 1e3, 2)} g"
    )
    if len(rep["laminates"]) > 1:
        print("laminates")
        rows = [
            [
                name,
                # significant digits: a bare foil's EI is 200 times the stack's
                f"{d['EI_per_width_Nm']:.5g}",
                f"{d['mass_per_area_kg_m2']:.5g}",
                format_number(d["neutral_axis_m"] * 1e6, 2),
                format_number(d["total_thickness_m"] * 1e6, 2),
            ]
            for name, d in rep["laminates"].items()
        ]
        headers = ["name", "EI per width (N*m)", "mass per area (kg/m^2)", "neutral axis (um)"]
        print(format_table([*headers, "thickness (um)"], rows))
    if not robot.n_actuators:
        print("no actuators: the robot is passive strips only")
        return 0
    print("actuators")
    rows = [
        [lab, typ, f"{g:.5e}", format_number(m * 1e3, 3), format_number(f, 4)]
        for lab, typ, g, m, f in zip(
            rep["actuator_labels"],
            rep["actuator_types"],
            rep["gamma_per_V_m"],
            rep["actuator_mass_kg"],
            rep["model_voltage_per_volt"],
            strict=True,
        )
    ]
    print(format_table(["actuator", "type", "gamma (1/(m V))", "mass (g)", "model V per V"], rows))
    return 0


def add_command(parser: Parser) -> None:
    """The ``piezocrawl laminate`` sub-command and its options."""
    p = parser.add_command("laminate", help="section properties: EI, q, gamma, neutral axis")
    add_robot_args(p)
    p.add_argument("--json", action="store_true", help="print JSON (SI units)")
    p.set_defaults(func=cmd_laminate)
